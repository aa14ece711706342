"""The jerk rows' rates: secant over the interval against the rate at the node.

``jerk.ONE_SIDED_RATES`` (default True) writes each interval's rate of q̈ at the node a
window row sits at, ṡ (3 q'' a + q''' b) (``jerk.node_rates``), where the rows before
used the interval's secant Δq̈/Δt; at a rest end the moving end's rate is the
interval's own. Both models, alternated in one run, on:

* the 6-DOF thesis circle (IRB 1600, 100 mm tool, N = 1000, cyclic, the robot's jerk
  estimates): time-optimal with jerk, and energy-optimal with jerk at T = 1.226 s;
* COPP's 7-DOF suite case 0 (``bench_copp3.suite_case(0)``, rest to rest, 1001
  stations; needs copp-py, the ``bench`` extra): time-optimal with jerk;
* the 3-DOF thesis circle rest to rest (``bench_copp3.thesis_case``, N = 250 and
  1000): time-optimal with jerk.

Per case: T or E, tightening rounds, IPM iterations, peak sampled jerk / limit, whether
``verify`` passes, CPU time (median of ``--repeats``). Writes
bench/results/bench_jerk_rates.json.

Run: PYTHONPATH=src OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/bench_jerk_rates.py
     [--repeats 3] [--no-suite]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_jerk import problem  # noqa: E402

from joulepath.timelaw import CycleTime, Problem, jerk  # noqa: E402
from joulepath.timelaw.methods import energy_optimal, time_optimal  # noqa: E402
from joulepath.timelaw.verify import verify  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "bench" / "results"


def cases(suite: bool) -> dict[str, tuple[Problem, str]]:
    base = problem(False, 1000)
    lim = base.with_(jerk_max=base.robot.limits.jerk)
    out = {"6-DOF circle N=1000 cyclic, min T": (lim.with_(cycle_time=CycleTime.free()), "T"),
           "6-DOF circle N=1000 cyclic, E at 1.226 s":
               (lim.with_(cycle_time=CycleTime.fixed(1.226)), "E")}
    import bench_copp3 as bc
    for n in (250, 1000):
        out[f"3-DOF circle N={n} rest, min T"] = (bc.jerk_problem(bc.thesis_case(n, ()), 0.0),
                                                  "T")
    if suite:
        out["COPP suite #0 (7-DOF) rest, min T"] = (bc.jerk_problem(bc.suite_case(0), 0.0), "T")
    return out


def run(p: Problem, what: str) -> dict[str, Any]:
    sol = (time_optimal.solve(p) if what == "T" else energy_optimal.solve(p))
    assert sol.profile is not None
    ratio, _ = jerk.sampled_jerk_ratio(p, sol.profile)
    info = sol.info
    return {"T_s": sol.cycle_time, "E_J": sol.energy, "status": str(sol.status),
            "verify": bool(verify(p, sol.profile).passed),
            "sampled_jerk_over_limit": float(ratio.max()),
            "rounds": info.get("jerk_rounds", info.get("nlp_rounds")),
            "iterations": info.get("jerk_ipm_iterations", sol.iterations)}


def timed(fn: Callable[[], dict[str, Any]], repeats: int) -> dict[str, Any]:
    cpu = []
    out: dict[str, Any] = {}
    for _ in range(repeats):
        t0 = time.process_time()
        out = fn()
        cpu.append(time.process_time() - t0)
    return {**out, "cpu_s": statistics.median(cpu), "cpu_s_all": cpu}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-suite", action="store_true", help="leave out COPP's suite case")
    args = ap.parse_args()
    rows = []
    for name, (p, what) in cases(not args.no_suite).items():
        row: dict[str, Any] = {"case": name}
        for label, flag in (("secant", False), ("node", True)):
            jerk.ONE_SIDED_RATES = flag
            row[label] = timed(partial(run, p, what), args.repeats)
        jerk.ONE_SIDED_RATES = True
        key = "T_s" if what == "T" else "E_J"
        a, b = row["secant"], row["node"]
        row["change"] = b[key] / a[key] - 1.0
        rows.append(row)
        print(f"{name:42} {key[0]} {a[key]:.7g} -> {b[key]:.7g} ({row['change']:+.2%}); rounds "
              f"{a['rounds']} -> {b['rounds']}; iterations {a['iterations']} -> "
              f"{b['iterations']}; sampled jerk {a['sampled_jerk_over_limit']:.4f} -> "
              f"{b['sampled_jerk_over_limit']:.4f}; verify {a['verify']} / {b['verify']}; "
              f"CPU {a['cpu_s']:.2f} -> {b['cpu_s']:.2f} s", flush=True)
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / "bench_jerk_rates.json"
    path.write_text(json.dumps({"bench": "jerk_rates", "repeats": args.repeats,
                                "rows": rows}, indent=2, default=float))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
