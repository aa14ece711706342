"""Are a fly-by's 40-point search-grid front points infeasible under the jerk rows?

docs/program_speed.md ("Jerk rows in programs", measured at e94265b) counted 3
search-grid solves (N = 40) on pick_place_program.yaml (own time, jerk on) that were
infeasible. Since 0476517 a fly-by is searched per part (40 points x its parts), which
its grid (223 / 346 points) is not 5 times finer than, so the program no longer runs
them. This script runs the fronts stage as before 0476517 (``optimize._parts`` = 1: each
fly-by searched on 40 points), logs every energy-optimal solve, and for each one that
fails gives the evidence: the 40-point problem's own minimum time with and without jerk
rows (``topp.solve``, ``time_optimal.solve``), IPOPT's answer at the same T, and the
40-point problem without jerk rows at that T.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/check_flyby_search_grid.py
"""

from __future__ import annotations

import sys
import time
from typing import Any

from bench_flyby_tmin import program_baseline

from joulepath.program import optimize
from joulepath.timelaw.methods import energy_optimal, time_optimal, topp
from joulepath.timelaw.problem import CycleTime, Problem
from joulepath.timelaw.solution import Solution

_solve = energy_optimal.solve


def _evidence(problem: Problem, t: float) -> None:
    free = problem.with_(cycle_time=CycleTime.free())
    for name, method in (("topp_own", topp), ("time_optimal", time_optimal)):
        for label, p in (("jerk", free), ("no jerk", free.with_(jerk_max=None))):
            c0 = time.process_time()
            s = method.solve(p)
            print(f"      {name} ({label}): {s.status.value}, T_min = {s.cycle_time:.6f} s "
                  f"(asked T = {t:.6f} s), CPU {time.process_time() - c0:.2f} s", flush=True)
    c0 = time.process_time()
    s = _solve(problem, backend="ipopt")
    print(f"      IPOPT at T: {s.status.value} ({s.reason[:100]}), CPU "
          f"{time.process_time() - c0:.2f} s", flush=True)
    s = _solve(problem.with_(jerk_max=None))
    print(f"      no jerk rows at T: {s.status.value}, E = {s.energy:.4f} J", flush=True)


def logged(problem: Problem, **kw: Any) -> Solution:
    c0 = time.process_time()
    sol = _solve(problem, **kw)
    t = float(problem.cycle_time.value or float("nan"))
    print(f"  solve N = {problem.path.n}, T = {t:.6f} s: {sol.status.value}, CPU "
          f"{time.process_time() - c0:.2f} s {sol.reason[:100]}", flush=True)
    if not sol.ok:
        _evidence(problem, t)
    return sol


def main(path: str) -> None:
    bl = program_baseline(path, jerk_off=False)
    optimize._parts = lambda mb: 1  # type: ignore[assignment]  # as before 0476517
    energy_optimal.solve = logged  # type: ignore[assignment]
    c0 = time.process_time()
    work = optimize._working_moves(bl, 5, "programmed", 40)
    for w, mb in zip(work, bl.moves, strict=True):
        print(f"{mb.move.name}: N = {mb.problem.path.n}, T_min = {w.t_min:.6f} s, front "
              f"times {[round(float(x), 4) for x in w.front.times]}, search grid kept: "
              f"{w.coarse is not None}")
    print(f"fronts stage CPU {time.process_time() - c0:.1f} s")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "scenarios/programs/pick_place_program.yaml")
