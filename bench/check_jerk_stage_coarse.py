"""The jerk stage on a program's moves at a coarser part grid, three settings (jstage).

Builds the program's baseline as ``bench_flyby_tmin.py`` does but with ``n`` points per
part, and runs the jerk stage (``_time_ipm.jerk_time_optimal``) from our pass's profile
without jerk with the settings before this branch (``MU_BUDGET`` None = the solver's 25,
``JOIN_START`` off; the industrial start skipped either way), the budget alone, and the
default, then IPOPT's post-pass from the same profile. Prints per move: name, N, fixed
nodes, then T, iterations, CPU [s] and the failure of each setting, then IPOPT's T and CPU.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/check_jerk_stage_coarse.py \
        scenarios/programs/weld_cell_program.yaml 40
"""

from __future__ import annotations

import sys
import tempfile
import time
import warnings
from pathlib import Path

from bench_program_jerk import variant

from joulepath.commands.program import program_baseline
from joulepath.timelaw import CycleTime
from joulepath.timelaw.methods import _topp_finish, topp
from joulepath.timelaw.solvers import _time_ipm

SETTINGS = {"before": (False, None), "budget": (False, 60), "default": (True, 60)}


def main(path: str, n: int) -> None:
    warnings.filterwarnings("ignore")
    with tempfile.TemporaryDirectory() as tmp:
        _, bl = program_baseline(variant(path, Path(tmp), True, False), grid=n)
    _time_ipm.INDUSTRIAL_BAND_ONLY = True
    for m in bl.moves:
        pr = m.problem.with_(cycle_time=CycleTime.free())
        box = pr.path_box
        fixed = 0 if box is None else int((box.b_lo == box.b_hi).sum())
        start = topp.solve(pr.with_(jerk_max=None)).profile
        assert start is not None
        out: list[object] = [m.move.name, pr.path.n, fixed]
        for label, (join, budget) in SETTINGS.items():
            _time_ipm.JOIN_START, _time_ipm.MU_BUDGET = join, budget
            c0 = time.process_time()
            prof, info = _time_ipm.jerk_time_optimal(pr, start)
            out += [f"{label}:", "-" if prof is None else f"{prof.cycle_time:.9f}",
                    info.get("jerk_ipm_iterations"), f"{time.process_time() - c0:.2f}",
                    "" if prof is not None else str(info.get("jerk"))[:40]]
        _time_ipm.JOIN_START, _time_ipm.MU_BUDGET = True, 60
        _topp_finish.JERK_FAST = False
        c0 = time.process_time()
        ref, _ = _topp_finish.jerk_post_pass(pr, start)
        _topp_finish.JERK_FAST = True
        out += ["IPOPT:", "-" if ref is None else f"{ref.cycle_time:.9f}",
                f"{time.process_time() - c0:.2f}"]
        print(*out, flush=True)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
