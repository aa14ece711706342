"""Every energy-optimal solve of a jerk-on program run, and the evidence for a failed one.

Plans a program scenario as ``bench_program_jerk.py --own-time`` does (the ``takt:`` line
dropped, jerk on) with ``joulepath program``'s defaults, and logs every
``energy_optimal.solve`` call: grid size, fixed T, status, CPU. For a call that fails on
a grid of at most 120 points (a search grid), the same problem's minimum time with and
without the jerk rows by both time-optimal methods (no law is faster than T_min, so
T < T_min means infeasible), IPOPT's answer at that T and the answer without jerk rows.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/check_program_jerk_solves.py [scenario]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from bench_program_jerk import variant
from check_flyby_search_grid import _evidence

from joulepath.commands.program import run_program
from joulepath.timelaw.methods import energy_optimal
from joulepath.timelaw.problem import Problem
from joulepath.timelaw.solution import Solution

_solve = energy_optimal.solve
LOG: list[tuple[int, float, str, bool, float]] = []


def logged(problem: Problem, **kw: Any) -> Solution:
    c0 = time.process_time()
    sol = _solve(problem, **kw)
    cpu = time.process_time() - c0
    n, t = problem.path.n, float(problem.cycle_time.value or float("nan"))
    print(f"  solve N = {n}, T = {t:.6f} s ({kw.get('backend', 'fast')}): "
          f"{sol.status.value}, CPU {cpu:.2f} s {sol.reason[:100]}", flush=True)
    if not sol.ok and n <= 120:
        _evidence(problem, t)
    LOG.append((n, t, sol.status.value, sol.ok, cpu))
    return sol


def main(path: str) -> None:
    energy_optimal.solve = logged  # type: ignore[assignment]
    with tempfile.TemporaryDirectory() as tmp:
        scenario = variant(path, Path(tmp), True, False)
        c0 = time.process_time()
        _, bl, plan = run_program(scenario)
        cpu = time.process_time() - c0
    print(f"CPU {cpu:.1f} s; baseline {bl.energy:.4f} J at {bl.cycle_time:.4f} s, "
          f"optimised {plan.energy:.4f} J at {plan.cycle_time:.4f} s")
    grids = sorted({n for n, *_ in LOG})
    bad = [row for row in LOG if not row[3]]
    print(f"{len(LOG)} energy-optimal solves on grids {grids}, {len(bad)} not ok")
    for row in bad:
        print("  ", row)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "scenarios/programs/pick_place_program.yaml")
