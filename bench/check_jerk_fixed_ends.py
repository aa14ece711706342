"""A synthetic fly-by: the 3-DOF circle rest to rest, its ends fixed at the industrial law.

IRB 1600 (simplified) circle of bench_jerk.py, N points, rest ends, jerk on; the
industrial S-curve law at ``speed`` fixes b (lo = hi) on the first and last m nodes (a
kept part's law, as a fly-by's box does). Runs the jerk stage with the settings before
jstage (budget 25, start clipped), the budget alone and the default, and IPOPT's post-pass
from the same TOPP-RA profile.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/check_jerk_fixed_ends.py 100 10 0.5
"""

from __future__ import annotations

import sys
import time
import warnings

import numpy as np

from joulepath import JointPath
from joulepath.path import Circle
from joulepath.robots import irb1600
from joulepath.timelaw import CycleTime, Problem
from joulepath.timelaw.methods import _topp_finish, industrial, topp
from joulepath.timelaw.path_box import PathBox
from joulepath.timelaw.solvers import _time_ipm
from joulepath.timelaw.verify import verify

CIRCLE = Circle(center=(0.60, 0.0, 0.13), radius=0.15, start=(0.75, 0.0, 0.13))


def main(n: int, m: int, speed: float) -> None:
    warnings.filterwarnings("ignore")
    robot = irb1600(simplified=True)
    jp = JointPath.from_cartesian(robot, CIRCLE, n=n)
    base = Problem.from_path(robot, jp, boundary="rest", min_speed=0.01)
    pr = base.with_(jerk_max=robot.limits.jerk, cycle_time=CycleTime.free())
    ind = industrial.solve(pr, speed=speed)
    assert ind.profile is not None, ind.reason
    fixed = np.zeros(n, dtype=bool)
    fixed[:m] = fixed[n - m:] = True
    b = ind.profile.b
    p = pr.with_(path_box=PathBox(b_lo=np.where(fixed, b, 0.0),
                                  b_hi=np.where(fixed, b, np.inf)))
    print(f"industrial law T = {ind.cycle_time:.6f} s, verified on the boxed problem: "
          f"{verify(p, ind.profile).passed}")
    start = topp.solve(p.with_(jerk_max=None)).profile
    assert start is not None
    for join, budget in ((False, None), (False, 60), (True, 60)):
        _time_ipm.JOIN_START, _time_ipm.MU_BUDGET = join, budget
        c0 = time.process_time()
        prof, info = _time_ipm.jerk_time_optimal(p, start)
        print(f"join {join}, budget {budget}: T = "
              f"{'-' if prof is None else f'{prof.cycle_time:.10f}'} s, "
              f"{info.get('jerk_ipm_iterations')} it {info.get('jerk_round_iterations')}, "
              f"CPU {time.process_time() - c0:.2f} s "
              + ("" if prof is not None else str(info.get("jerk"))))
    _topp_finish.JERK_FAST = False
    c0 = time.process_time()
    ref, _ = _topp_finish.jerk_post_pass(p, start)
    assert ref is not None
    print(f"IPOPT post-pass: T = {ref.cycle_time:.10f} s, CPU {time.process_time() - c0:.2f} s")


if __name__ == "__main__":
    main(int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]))
