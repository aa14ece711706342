"""The banded jerk stage's first barrier level: stagnation at mu = 1e-5 (issue 17/18 notes).

On every jerk-on move of the two shipped programs (own time, grid 100) the banded
jerk-limited minimum-time solve (``_time_ipm.jerk_time_optimal``) stopped with
"stagnated (25 iterations at mu 1.0e-05 …)" and the IPOPT post-pass answered. This runs
the jerk stage alone from TOPP-RA's profile (our own pass, no jerk) with the banded
solver's options for its solves replaced (``mu_budget``, ``mu_init``), on those moves and
on the thesis circles of docs/jerk_time_optimal.md, and prints success, T, iterations,
CPU per variant, the CPU of the industrial start candidate (``_industrial_start``, tried
where the path box has a floor) and the start chosen (window −1: the industrial law).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/check_jerk_first_level.py [--circles-only]
"""

from __future__ import annotations

import dataclasses
import sys
import time
from typing import Any

from bench_flyby_tmin import program_baseline
from bench_jerk import problem as circle_problem

from joulepath.timelaw import CycleTime, Problem
from joulepath.timelaw.methods import topp
from joulepath.timelaw.solvers import _time_ipm, banded_ipm

VARIANTS: dict[str, dict[str, Any]] = {
    "default": {},
    "mu_budget=60": {"mu_budget": 60},
    "mu_init=1e-4": {"mu_init": 1e-4},
    "mu_init=1e-3": {"mu_init": 1e-3},
}
_solve = _time_ipm._solve
_industrial = _time_ipm._industrial_start
INDUSTRIAL_CPU: list[float] = []


def _timed_industrial(problem: Problem) -> Any:
    c0 = time.process_time()
    out = _industrial(problem)
    INDUSTRIAL_CPU.append(time.process_time() - c0)
    return out


def cases(circles_only: bool) -> list[tuple[str, Problem]]:
    out: list[tuple[str, Problem]] = []
    for n in (250, 1000):
        base = circle_problem(False, n)
        out.append((f"6-DOF circle N = {n}", base.with_(jerk_max=base.robot.limits.jerk,
                                                          cycle_time=CycleTime.free())))
    base = circle_problem(True, 60)
    out.append(("3-DOF circle N = 60", base.with_(jerk_max=base.robot.limits.jerk,
                                                    cycle_time=CycleTime.free())))
    if circles_only:
        return out
    for path in ("scenarios/programs/pick_place_program.yaml",
                 "scenarios/programs/weld_cell_program.yaml"):
        bl = program_baseline(path, jerk_off=False)
        out += [(m.move.name, m.problem) for m in bl.moves]
    return out


def main(circles_only: bool) -> None:
    # the variants' budgets as written (since jstage the stage's MU_BUDGET overrides it;
    # its joined start and band-only industrial start stay on)
    _time_ipm.MU_BUDGET = None
    for name, pr in cases(circles_only):
        start = topp.solve(pr.with_(jerk_max=None)).profile
        assert start is not None
        print(f"{name} (N = {pr.path.n}, TOPP-RA T = {start.cycle_time:.6f} s):")
        for label, kw in VARIANTS.items():
            def solve(free: Problem, st: Any, v0: Any, lo: Any, hi: Any, options: Any,
                      preset: Any, kw: dict[str, Any] = kw) -> banded_ipm.Result:
                if kw:
                    options = dataclasses.replace(options or banded_ipm.Options(), **kw)
                return _solve(free, st, v0, lo, hi, options, preset)

            _time_ipm._solve = solve  # type: ignore[assignment]
            _time_ipm._industrial_start = _timed_industrial
            INDUSTRIAL_CPU.clear()
            c0 = time.process_time()
            prof, info = _time_ipm.jerk_time_optimal(pr, start)
            cpu = time.process_time() - c0
            t = "-" if prof is None else f"{prof.cycle_time:.9f} s"
            print(f"  {label:>13}: T = {t}, {info.get('jerk_ipm_iterations')} iterations, "
                  f"{info.get('jerk_rounds')} rounds, CPU {cpu:.2f} s (industrial start "
                  f"{sum(INDUSTRIAL_CPU):.2f} s, start window {info.get('jerk_start_window')})"
                  + ("" if prof is not None else f" ({info.get('jerk')})"), flush=True)
        _time_ipm._solve = _solve
        _time_ipm._industrial_start = _industrial


if __name__ == "__main__":
    main("--circles-only" in sys.argv)
