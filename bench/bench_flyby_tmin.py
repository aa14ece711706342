"""Time-optimal T_min of a program's moves with jerk on and off (issue 17/18).

Loads a program scenario as ``bench_program_jerk.py --own-time`` does (the ``takt:`` line
dropped; jerk on, or off with ``--jerk-off``), builds its baseline at grid 100 and, for each
move, runs ``time_optimal.solve`` (toppra) and ``topp.solve`` (our own pass) on the
move's problem (free cycle time; a fly-by's kept process part fixed at the controller's
law, lo = hi). Prints the baseline law's time and whether it passes ``verify`` of that
problem (so T_min ≤ T_base is a check), each method's status, T_min and CPU seconds, and
where the jerk stage went (the banded solver, or IPOPT after it failed).

``--unjoined``: toppra's rounding-reversed controllable sets left as they are
(``time_optimal.SET_ROUNDING`` < 0), the behaviour before the fix of issue 17/18.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/bench_flyby_tmin.py \
        [--jerk-off] [--unjoined] [scenario]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from bench_program_jerk import variant

from joulepath.commands.program import program_baseline as scenario_baseline
from joulepath.program.baseline import Baseline
from joulepath.timelaw.methods import time_optimal, topp
from joulepath.timelaw.verify import verify


def program_baseline(path: str, jerk_off: bool) -> Baseline:
    """The scenario's baseline at its own time, grid 100 (jerk as asked)."""
    with tempfile.TemporaryDirectory() as tmp:
        return scenario_baseline(variant(path, Path(tmp), True, jerk_off))[1]


def main(path: str, jerk_off: bool) -> None:
    bl = program_baseline(path, jerk_off)
    print(f"{path}, jerk {'off' if jerk_off else 'on'}: baseline cycle {bl.cycle_time:.4f} s")
    for m in bl.moves:
        pr = m.problem
        box = pr.path_box
        fixed = 0 if box is None else int((box.b_lo == box.b_hi).sum())
        ok = verify(pr, m.solution.profile).passed
        print(f"  {m.move.name}: N = {pr.path.n}, {fixed} nodes lo = hi, baseline law "
              f"T = {m.time:.6f} s (verify of the move's problem: {ok})")
        for name, method in (("time_optimal", time_optimal), ("topp_own", topp)):
            c0 = time.process_time()
            sol = method.solve(pr)
            cpu = time.process_time() - c0
            stage = sol.info.get("jerk_fast_failed")
            print(f"    {name}: {sol.status.value}, T_min = {sol.cycle_time:.9f} s, "
                  f"CPU {cpu:.2f} s" + (f", {sol.reason[:90]}" if not sol.ok else "")
                  + (f"; jerk stage fell back to IPOPT ({stage})" if stage else ""))


if __name__ == "__main__":
    if "--unjoined" in sys.argv:
        time_optimal.SET_ROUNDING = -1.0
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    main(args[0] if args else "scenarios/programs/pick_place_program.yaml",
         "--jerk-off" in sys.argv)
