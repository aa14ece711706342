"""Fast energy solves with jerk rows on a MoveJ whose tail speeds a band pins (a fly-by).

The IRB 1600 MoveJ of tests/test_jerk_movej_fast.py (axes 1–3 by 40°, 10°, 5°) on N
grid points, rest to rest, the robot's jerk limits; a band pins the speeds of the nodes
from ``FRAC`` · N on to the jerk-limited time-optimal law's own (so that law is also the
banded problem's T_min law, handed to the solver as a program's front has it cached),
with a floor of 1 % of its top speed elsewhere. For T = 1.3, 2 and 3 × T_min: the jerk
rows' utilisation at the warped start (energy_optimal._jerk_start) and at the
second-order law slowed to T, then the fast solve (``fallback=False``) with and
without JERK_START, and IPOPT on the fast answer's rows where it answers.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/check_jerk_pinned_start.py 40 0.8
"""

from __future__ import annotations

import sys
import time

import numpy as np

from joulepath import JointPath
from joulepath.robots import irb1600
from joulepath.timelaw import CycleTime, Problem
from joulepath.timelaw.jerk import jerk_utilisation
from joulepath.timelaw.methods import energy_optimal as eo
from joulepath.timelaw.methods.tmin import minimum_time_of
from joulepath.timelaw.path_box import PathBox
from joulepath.timelaw.solvers._nlp import PathNLP


def main(n: int, frac: float) -> None:
    robot = irb1600()
    q0 = np.radians([0.0, 0.0, 0.0, 0.0, 30.0, 0.0])
    q1 = np.radians([40.0, 10.0, 5.0, 0.0, 30.0, 0.0])
    jp = JointPath.from_waypoints(np.array([q0, q1]), n=n)
    free = Problem.from_path(robot, jp, boundary="rest", jerk_max=robot.limits.jerk)
    law = minimum_time_of(free, jerk=True)
    assert law.t_min is not None and law.profile is not None
    b = law.profile.b
    pinned = np.arange(n) >= int(frac * n)
    lo = np.where(pinned, b, (0.01 * np.sqrt(np.max(b))) ** 2)
    hi = np.where(pinned, b, np.inf)
    lo[0] = hi[0] = 0.0
    banded = free.with_(path_box=PathBox(lo, hi, band_min=np.sqrt(lo), band_max=np.sqrt(hi)))
    real = eo.known_minimum_time
    eo.known_minimum_time = lambda p, jerk=True: law if jerk else real(p, jerk=False)
    print(f"N {n}, pinned from node {int(frac * n)}; jerk-limited T_min {law.t_min:.4f} s")
    for factor in (1.3, 2.0, 3.0):
        p = banded.with_(cycle_time=CycleTime.fixed(factor * law.t_min))
        v_lo, v_hi = PathNLP.speed_box(p)
        warped, slowed = eo._jerk_start(p, v_lo, v_hi), eo._time_optimal_start(p)
        print(f"  {factor} T_min: rows at the warped start "
              f"{np.max(jerk_utilisation(p, warped)) if warped is not None else float('nan'):.2f}"
              f" ×, at the second-order law slowed "
              f"{np.max(jerk_utilisation(p, slowed)) if slowed is not None else float('nan'):.2f}"
              " ×")
        for flag in (False, True):
            eo.JERK_START = flag
            c0 = time.process_time()
            sol = eo.solve(p, fallback=False)
            cpu = time.process_time() - c0
            gap = ""
            if sol.ok:
                st = sol.info["ipm_state"]
                rows = ((set(st["jerk_joints"].tolist()), st["jerk_scale"])
                        if "jerk_scale" in st
                        else (set(range(p.robot.dof)), np.ones((p.path.n, p.robot.dof))))
                ref = eo._solve_ipopt(p, jerk_fixed=rows)
                gap = (f", IPOPT same rows {(sol.energy - ref.energy) / ref.energy:+.1e}"
                       if ref.ok else ", IPOPT: no answer")
            print(f"    JERK_START {flag!s:5}: {sol.status.name} {cpu:.2f} s CPU, start "
                  f"{sol.info.get('fast_start')}{gap}; "
                  f"{(sol.info.get('fast_stage') or sol.reason)[:90]}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 40,
         float(sys.argv[2]) if len(sys.argv) > 2 else 0.8)
