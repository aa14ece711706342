"""The jerk stage's per-level budget (``_time_ipm.MU_BUDGET``) on the programs' moves.

Every jerk-on move of both shipped programs (own time, grid 100) but the seam (its rows
hold at TOPP-RA's profile): the stage's T and iterations ("FAIL": the stage gave up and
the IPOPT post-pass would answer) for budgets 25 (the solver's own), 35, 45, 60 (the
default), 100, the other settings as they are.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/check_jerk_budget.py
"""

from __future__ import annotations

import warnings

from bench_jerk_stage_moves import moves

from joulepath.timelaw.methods import topp
from joulepath.timelaw.solvers import _time_ipm


def main() -> None:
    warnings.filterwarnings("ignore")
    cases = []
    for name, pr in moves(None):
        start = topp.solve(pr.with_(jerk_max=None)).profile
        if start is not None and not name.startswith("pSeam20"):
            cases.append((name, pr, start))
    for budget in (25, 35, 45, 60, 100):
        _time_ipm.MU_BUDGET = budget
        out = []
        for name, pr, start in cases:
            prof, info = _time_ipm.jerk_time_optimal(pr, start)
            t = "FAIL" if prof is None else f"{prof.cycle_time:.9f}"
            out.append(f"{name}:{t}/{info.get('jerk_ipm_iterations')}")
        print(budget, *out, flush=True)


if __name__ == "__main__":
    main()
