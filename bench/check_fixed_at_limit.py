"""toppra with speeds fixed (lo = hi) on the first nodes of the thesis circle.

The 3-DOF thesis circle (the IRB 1600's friction, N = 41 … 101), b fixed on its first
m nodes to ``scale`` × b* (b* our own pass's unboxed time-optimal law): the status of
``time_optimal.solve`` with toppra's rounding-reversed point sets joined (the fix of
issue 17/18) and without (``SET_ROUNDING`` < 0, as before), and ``topp.solve``. Scale
0.8 is a law inside the limits; scale 1.0 fixes a law that rides on a joint-acceleration
limit (within rounding, which ``verify`` accepts).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/check_fixed_at_limit.py
"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

import numpy as np

from joulepath import JointPath
from joulepath.path import Circle
from joulepath.robots import irb1600
from joulepath.timelaw import Problem
from joulepath.timelaw.methods import time_optimal, topp
from joulepath.timelaw.path_box import PathBox

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from helpers import THESIS_CENTER, THESIS_START  # noqa: E402


def main() -> None:
    robot = irb1600(simplified=True)
    circle = Circle(center=THESIS_CENTER, radius=0.15, start=THESIS_START)
    tally: Counter[tuple[float, str, str, str]] = Counter()
    for n in (41, 61, 81, 101):
        free = Problem.from_path(robot, JointPath.from_cartesian(robot, circle, n))
        fastest = topp.solve(free)
        assert fastest.profile is not None
        for frac in (0.2, 0.35, 0.5, 0.65, 0.8):
            for scale in (1.0, 0.8):
                m = int(frac * n)
                lo, hi = np.zeros(n), np.full(n, np.inf)
                lo[:m] = hi[:m] = scale * fastest.profile.b[:m]
                boxed = free.with_(path_box=PathBox(lo, hi))
                time_optimal.SET_ROUNDING = -1.0
                before = time_optimal.solve(boxed)
                time_optimal.SET_ROUNDING = 1e-12
                after = time_optimal.solve(boxed)
                own = topp.solve(boxed)
                tally[(scale, before.status.value, after.status.value, own.status.value)] += 1
                print(f"N = {n}, m = {m}, scale {scale}: unjoined {before.status.value}, "
                      f"joined {after.status.value} {after.cycle_time:.9f} s, own "
                      f"{own.status.value} {own.cycle_time:.9f} s")
    for (scale, b, a, o), k in sorted(tally.items()):
        print(f"scale {scale}: {k} boxes unjoined {b}, joined {a}, own {o}")


if __name__ == "__main__":
    main()
