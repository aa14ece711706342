"""The fast energy-optimal call with jerk at 1.25 T_min(jerk): iterations, CPU time, growth.

IRB 1600 6-DOF thesis circle (100 mm tool), cyclic, δ = 0.01 m/s, the robot's jerk
estimates, absolute model, T = 1.25 × T_MIN (the jerk-limited T_min of
``bench_jerk.py``, fixed here so that two code versions solve the same problem). For
each N: the whole ``energy_optimal.solve`` (median of ``--repeats`` after one warm-up)
and toppra's raw TOPP-RA pass in the same process, both in CPU time
(``time.process_time``) and wall time — on a shared machine the CPU times are the
comparable numbers — with iterations, solves, back end and energy. With ``--fast-only``
the fast path alone (``energy_optimal._solve_fast``, as ``bench_jerk.py --growth``):
where it fails, ``solve()`` would fall back to IPOPT (minutes at N ≥ 2000).

Compare two versions in the same minutes (bench/SOLVER_NOTES.md, ipmspeed):

    git archive <commit> src | tar -x -C /tmp/base
    PYTHONPATH=/tmp/base/src python bench/check_jerk_ipm.py --n 1000
    PYTHONPATH=src python bench/check_jerk_ipm.py --n 1000

Run: PYTHONPATH=src .venv/bin/python bench/check_jerk_ipm.py [--n 250,1000,4000]
     [--repeats 3] [--fast-only] [--cycle-time T]
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_jerk import problem  # noqa: E402
from bench_solver import toppra_raw  # noqa: E402

from joulepath.timelaw import CycleTime  # noqa: E402
from joulepath.timelaw.methods import energy_optimal  # noqa: E402

#: The jerk-limited T_min of the 6-DOF circle at N = 1000 [s] (bench_jerk.py, 2026-12-24).
T_MIN = 0.98078


def measure(n: int, repeats: int, fast_only: bool, cycle_time: float = 0.0
            ) -> dict[str, Any]:
    """One grid size: medians of CPU and wall time, and what the solve did.

    ``cycle_time`` [s]: the fixed T; 0 for 1.25 × :data:`T_MIN`.
    """
    base = problem(False, n)
    t_fix = cycle_time or 1.25 * T_MIN
    p = base.with_(jerk_max=base.robot.limits.jerk, cycle_time=CycleTime.fixed(t_fix))

    def call() -> Any:
        if fast_only:
            sol, why = energy_optimal._solve_fast(p, None, energy_optimal.SMOOTHING, None,
                                                   None)
            return sol, why
        return energy_optimal.solve(p), ""

    toppra_raw(base)  # warm-ups (imports, caches of the path)
    call()
    rows = []
    for _ in range(repeats):
        c0, w0 = time.process_time(), time.perf_counter()
        toppra_raw(base)
        c1, w1 = time.process_time(), time.perf_counter()
        sol, why = call()
        c2, w2 = time.process_time(), time.perf_counter()
        rows.append((c1 - c0, w1 - w0, c2 - c1, w2 - w1))
    tp_cpu, tp_wall, cpu, wall = (float(x) for x in np.median(np.array(rows), axis=0))
    out: dict[str, Any] = {"N": n, "T_s": t_fix, "toppra_cpu_s": tp_cpu, "toppra_wall_s": tp_wall,
                           "solve_cpu_s": cpu, "solve_wall_s": wall,
                           "ratio_cpu": cpu / tp_cpu, "ratio_wall": wall / tp_wall}
    if sol is None:
        out.update(status="fast path failed", reason=why)
    else:
        out.update(status=sol.status.value, backend=sol.info.get("backend", "fast"),
                   energy_J=sol.energy if sol.ok else None, iterations=sol.iterations,
                   solves=sol.info.get("nlp_rounds"), stage=sol.info.get("fast_stage"))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", default="1000", help="grid sizes, e.g. 250,500,1000,2000,4000")
    ap.add_argument("--repeats", type=int, default=3, help="timed repetitions (median)")
    ap.add_argument("--fast-only", action="store_true",
                    help="the fast path alone (no IPOPT fallback)")
    ap.add_argument("--cycle-time", type=float, default=0.0,
                    help="fixed cycle time [s] (default 1.25 T_MIN; docs/jerk.md uses "
                         "1.2259798037635594, bench_jerk.py's 1.25 T_min, and 10)")
    args = ap.parse_args()
    logging.getLogger("toppra").setLevel(logging.ERROR)
    rows = []
    for n in (int(x) for x in args.n.split(",")):
        row = measure(n, args.repeats, args.fast_only, args.cycle_time)
        rows.append(row)
        print(json.dumps(row, default=str), flush=True)
    ok = [(r["N"], r["solve_cpu_s"]) for r in rows if r.get("backend") == "fast"]
    if len(ok) >= 2:
        slope = float(np.polyfit(np.log([q[0] for q in ok]), np.log([q[1] for q in ok]), 1)[0])
        print(f"growth exponent (CPU time, fast answers): {slope:.3f}")


if __name__ == "__main__":
    main()
