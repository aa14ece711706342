"""The jerk stage on every jerk-on move of the two shipped programs (issue 17/18, jstage).

Per move (own time, grid 100, as ``bench_flyby_tmin.py``): our pass without jerk
(``topp.solve``, the jerk stage's input), then the jerk stage alone
(``_time_ipm.jerk_time_optimal``: T, iterations, rounds, CPU, the CPU of the industrial
start candidate and the start chosen), the IPOPT post-pass from the same profile
(``_topp_finish.JERK_FAST = False``, the oracle: T and CPU) and, unless ``--no-full``,
the whole ``topp.solve`` with jerk (the programs' T_min: CPU, T, which back end answered,
``verify``). CPU is ``time.process_time``.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/bench_jerk_stage_moves.py \
        [--no-ipopt] [--no-full] [--only NAME]
"""

from __future__ import annotations

import sys
import time

from bench_flyby_tmin import program_baseline
from check_jerk_first_level import INDUSTRIAL_CPU, _industrial, _timed_industrial

from joulepath.timelaw import CycleTime, Problem
from joulepath.timelaw.methods import _topp_finish, topp
from joulepath.timelaw.solvers import _time_ipm
from joulepath.timelaw.verify import verify

PROGRAMS = ("scenarios/programs/pick_place_program.yaml",
            "scenarios/programs/weld_cell_program.yaml")


def moves(only: str | None) -> list[tuple[str, Problem]]:
    out: list[tuple[str, Problem]] = []
    for path in PROGRAMS:
        bl = program_baseline(path, jerk_off=False)
        out += [(m.move.name, m.problem.with_(cycle_time=CycleTime.free()))
                for m in bl.moves if only is None or m.move.name == only]
    return out


def main(argv: list[str]) -> None:
    only = argv[argv.index("--only") + 1] if "--only" in argv else None
    for name, pr in moves(only):
        sol0 = topp.solve(pr.with_(jerk_max=None))
        start = sol0.profile
        if start is None:
            print(f"{name}: no profile without jerk ({sol0.reason})")
            continue
        print(f"{name} (N = {pr.path.n}, no-jerk T = {start.cycle_time:.6f} s):", flush=True)
        _time_ipm._industrial_start = _timed_industrial
        INDUSTRIAL_CPU.clear()
        c0 = time.process_time()
        prof, info = _time_ipm.jerk_time_optimal(pr, start)
        cpu = time.process_time() - c0
        _time_ipm._industrial_start = _industrial
        t_fast = None if prof is None else prof.cycle_time
        print(f"  banded: T = {'-' if t_fast is None else f'{t_fast:.9f}'} s, "
              f"{info.get('jerk_ipm_iterations')} it, {info.get('jerk_rounds')} rounds "
              f"{info.get('jerk_round_iterations', '')}, CPU {cpu:.2f} s (industrial start "
              f"{sum(INDUSTRIAL_CPU):.2f} s, window {info.get('jerk_start_window')}); "
              f"{info.get('jerk')}", flush=True)
        if "--no-ipopt" not in argv:
            _topp_finish.JERK_FAST = False
            c0 = time.process_time()
            ref, rinfo = _topp_finish.jerk_post_pass(pr, start)
            cpu = time.process_time() - c0
            _topp_finish.JERK_FAST = True
            t_ref = None if ref is None else ref.cycle_time
            rel = (None if t_fast is None or t_ref is None else (t_fast - t_ref) / t_ref)
            print(f"  IPOPT:  T = {'-' if t_ref is None else f'{t_ref:.9f}'} s, CPU "
                  f"{cpu:.2f} s ({rinfo.get('jerk_ipopt_status')}); banded − IPOPT = "
                  f"{'-' if rel is None else f'{rel:+.2e}'} relative", flush=True)
        if "--no-full" not in argv:
            c0 = time.process_time()
            sol = topp.solve(pr)
            cpu = time.process_time() - c0
            back = ("IPOPT post-pass" if sol.info.get("jerk_fast_failed") else
                    "banded" if "banded" in str(sol.info.get("jerk", "")) else
                    str(sol.info.get("jerk", "")))
            ok = verify(pr, sol.profile).passed if sol.ok else None
            print(f"  topp.solve: {sol.status.value}, T = {sol.cycle_time:.9f} s, CPU "
                  f"{cpu:.2f} s, {back}, verify {ok}"
                  + (f" (fast: {sol.info.get('jerk_fast_failed')})"
                     if sol.info.get("jerk_fast_failed") else ""), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
