"""The dense check inside the intervals (``_topp_common.interior_worst``) against the interpolant.

Oracle: :meth:`JointPath.interpolate` (the general quintic Hermite evaluation) at every
check point, with q̇ = q' √b(σ) and q̈ = q' a + q'' b(σ), b linear inside an interval.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from joulepath import JointPath
from joulepath.profile import Profile
from joulepath.robot import Robot
from joulepath.timelaw import CycleTime, Problem
from joulepath.timelaw.solvers._topp_common import interior_worst


def test_interior_worst_matches_the_interpolant_point_by_point(
        irb3: Robot, thesis_joint_path: Callable[[int], JointPath]) -> None:
    jp = thesis_joint_path(30)
    p = Problem.from_path(irb3, jp, boundary="cyclic", min_speed=0.01,
                          cycle_time=CycleTime.free())
    rng = np.random.default_rng(3)
    prof = Profile(jp.s, rng.uniform(0.05, 0.6, jp.n))
    m = 16
    sigma, u = interior_worst(p, prof, m=m)
    sg = np.arange(1, m) / m
    ds = np.diff(jp.s)
    _, dq, ddq = jp.interpolate((jp.s[:-1, None] + sg[None, :] * ds[:, None]).ravel())
    shape = (jp.n - 1, m - 1, jp.dof)
    dq, ddq = dq.reshape(shape), ddq.reshape(shape)
    b = (1 - sg)[None, :] * prof.b[:-1, None] + sg[None, :] * prof.b[1:, None]
    qdd = dq * prof.a[:, None, None] + ddq * b[:, :, None]
    qd = dq * np.sqrt(b)[:, :, None]
    ref = np.maximum(np.abs(qdd) / p.joint_limits.qdd_max,
                     np.abs(qd) / p.velocity_bounds()).max(axis=2)
    assert abs(u - ref.max()) <= 1e-9 * ref.max()
    # the worst point of every interval (where it is not a near tie)
    top2 = np.sort(ref, axis=1)[:, -2:]
    clear = top2[:, 1] - top2[:, 0] > 1e-9 * top2[:, 1]
    assert np.all(sigma[clear] == sg[np.argmax(ref, axis=1)][clear])
    assert clear.sum() >= jp.n // 2


def test_native_order_is_the_strided_evaluation_bit_for_bit(
        irb3: Robot, thesis_joint_path: Callable[[int], JointPath],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The same arithmetic per element in either memory order: equal, not close."""
    from joulepath.timelaw.solvers import _topp_common

    jp = thesis_joint_path(30)
    p = Problem.from_path(irb3, jp, boundary="cyclic", min_speed=0.01,
                          cycle_time=CycleTime.free())
    prof = Profile(jp.s, np.random.default_rng(4).uniform(0.05, 0.6, jp.n))
    fast = interior_worst(p, prof)
    monkeypatch.setattr(_topp_common, "DENSE_NATIVE_ORDER", False)
    ref = interior_worst(p, prof)
    assert fast[1] == ref[1]
    assert np.array_equal(fast[0], ref[0])
