r"""Instructions of one optimisation of the 10-move bench cycle, under valgrind (issue 18).

On this shared 2-core machine the wall clock of one code drifts by a third within an
hour, so small savings hide in the noise of timed runs. The count of executed
instructions does not drift: valgrind's cachegrind (``--cache-sim=no``) counts them for
one run of what ``bench/bench_program.py --jerk --regeneration regen --air-budget 15``
times, on one worker (``resolve`` at N = 300, the baseline at the takt, ``optimise``),
and separately for the imports alone, which are subtracted. ``--against REV`` also
counts a git revision (checked out into a temporary ``git worktree``, removed after)
and prints the ratio.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/count_program_instructions.py \
        --against ab688ba

Prints a table, writes ``bench/results/count_program_instructions.json``. Each count
takes ~1.5 min (valgrind runs the interpreter ~40x slower). Needs valgrind on PATH.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"
#: The bench cycle's own controller cycle time with jerk limits at N = 300 [s] plus
#: bench_program's default --takt-extra of 1.5 s (fixed here, so that the counted run
#: builds the baseline once, at the takt, as bench_program's end-to-end timing does; the
#: plan is then 381.5913... J).
TAKT = 11.80040807480137 + 1.5


def run_once(imports_only: bool) -> None:
    """The measured work: one resolve, baseline and optimise (or the imports alone)."""
    sys.path.insert(0, str(ROOT / "bench"))
    import bench_program as bp

    from joulepath.energy import Electrical
    from joulepath.program.baseline import baseline
    from joulepath.program.optimize import Options, optimise
    from joulepath.program.resolve import resolve
    from joulepath.robots import irb1600

    robot = irb1600()
    if imports_only:
        return
    res = resolve(bp.program(), robot, n=300)
    bl = baseline(res, Electrical("regen"), cycle_time=TAKT, jerk=robot.limits.jerk,
                  workers=1)
    plan = optimise(bl, Options(air_budget=15, process="programmed", search_grid=40,
                                workers=1))
    print(repr(plan.energy))


def count(src: Path, imports_only: bool) -> tuple[int, str]:
    """Instructions (and the plan's energy, printed by the run) of one run on ``src``.

    The imports run once natively first, so that neither count includes compiling the
    bytecode of a fresh tree.
    """
    env = dict(os.environ, PYTHONPATH=str(src), OPENBLAS_NUM_THREADS="1")
    subprocess.run([sys.executable, str(Path(__file__).resolve()), "--run-once",
                    "--imports-only"], env=env, check=True)
    cmd = ["valgrind", "--tool=cachegrind", "--cache-sim=no", "--cachegrind-out-file=/dev/null",
           sys.executable, str(Path(__file__).resolve()), "--run-once"]
    if imports_only:
        cmd.append("--imports-only")
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    found = re.search(r"I\s+refs:\s+([\d,]+)", out.stderr)
    if out.returncode != 0 or found is None:
        raise SystemExit(f"valgrind run failed (exit {out.returncode}):\n{out.stderr[-2000:]}")
    return int(found.group(1).replace(",", "")), out.stdout.strip()


def measure(label: str, src: Path) -> dict[str, Any]:
    total, energy = count(src, imports_only=False)
    imports, _ = count(src, imports_only=True)
    row = {"code": label, "instructions": total, "imports": imports,
           "work": total - imports, "plan_energy_J": energy}
    print(f"| {label} | {total / 1e9:.2f} G | {imports / 1e9:.2f} G | "
          f"{(total - imports) / 1e9:.2f} G | {energy} |", flush=True)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", metavar="REV", help="also count this git revision")
    ap.add_argument("--run-once", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--imports-only", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.run_once:
        run_once(a.imports_only)
        return
    if shutil.which("valgrind") is None:
        raise SystemExit("valgrind is not on PATH (apt install valgrind); nothing counted")
    print("| code | instructions | of them imports | the work | plan [J] |")
    print("| --- | ---: | ---: | ---: | ---: |")
    rows = [measure("this tree", ROOT / "src")]
    if a.against:
        tmp = Path(tempfile.mkdtemp(prefix="joulepath-count-"))
        tree = tmp / "tree"
        try:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q",
                            str(tree), a.against], check=True)
            rows.append(measure(a.against, tree / "src"))
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(tree)], check=False)
            shutil.rmtree(tmp, ignore_errors=True)
        ratio = rows[0]["work"] / rows[1]["work"]
        print(f"\nthis tree / {a.against}: {ratio:.3f} of the instructions (imports excluded)")
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / "count_program_instructions.json"
    path.write_text(json.dumps({"bench": "count_program_instructions", "takt_s": TAKT,
                                "rows": rows}, indent=2))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
