"""The cyclic end speed from one controllable-set pass against bisection and a closed form."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from joulepath import JointPath
from joulepath.robot import Robot
from joulepath.timelaw import CycleTime, Problem
from joulepath.timelaw.methods import time_optimal, topp
from joulepath.timelaw.solvers._topp_common import cyclic_speed, cyclic_speed_from_sets


def test_fixed_point_then_bisection_finds_the_closed_form() -> None:
    """K_0's top depends on the end speed: x = min(1, 0.5 + 0.4 x) has the root 5/6."""
    def start_top(lo: float, hi: float) -> float:
        return min(1.0, 0.5 + 0.4 * hi)

    def ok(x: float) -> bool:
        return x <= start_top(x, x)

    x = cyclic_speed_from_sets(start_top, ok, 2.0)
    assert x == pytest.approx(5.0 / 6.0, rel=1e-9)
    assert x <= 5.0 / 6.0 * (1 + 1e-15)  # from below: feasible


def test_independent_of_the_end_speed_it_is_one_pass() -> None:
    """The top of K_0 for a free end is the answer when feasible: two calls in all."""
    calls: list[str] = []

    def start_top(lo: float, hi: float) -> float:
        calls.append("set")
        return 0.7

    def ok(x: float) -> bool:
        calls.append("check")
        return x <= 0.7

    assert cyclic_speed_from_sets(start_top, ok, 3.0) == 0.7
    assert calls == ["set", "check"]
    assert cyclic_speed_from_sets(start_top, ok, 0.5) == 0.5  # the end nodes' cap
    assert cyclic_speed_from_sets(lambda lo, hi: None, ok, 0.5) == 0.0


@pytest.mark.parametrize("method", [topp, time_optimal])
def test_cyclic_time_optimal_equals_the_bisection(
        method: object, irb3: Robot, thesis_joint_path: Callable[[int], JointPath],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The one-pass speed gives the T_min of the bisection (to its 1e-10 tolerance)."""
    jp = thesis_joint_path(80)
    p = Problem.from_path(irb3, jp, boundary="cyclic", min_speed=0.01,
                          cycle_time=CycleTime.free())
    fast = method.solve(p)  # type: ignore[attr-defined]
    # the previous search: bisection on the end nodes' cap alone
    monkeypatch.setattr(method, "cyclic_speed_from_sets",
                        lambda top, ok, b_top, tol=1e-10: cyclic_speed(ok, b_top, tol))
    slow = method.solve(p)  # type: ignore[attr-defined]
    assert fast.ok and slow.ok
    assert fast.profile is not None and slow.profile is not None
    assert fast.cycle_time == pytest.approx(slow.cycle_time, rel=1e-8)
    # never slower than the bisection's speed, but for toppra's back-off of 1e-9 of the end
    # speed where its forward pass cannot pass the pinch at the exact largest speed
    assert fast.cycle_time <= slow.cycle_time * (1 + 1e-9)
    np.testing.assert_allclose(fast.profile.b[[0, -1]], slow.profile.b[[0, -1]], rtol=1e-8)


def test_a_pinch_that_fails_at_its_exact_top_backs_off_by_the_tolerance() -> None:
    """toppra at N = 4000: the sets from exactly the top cannot be computed (None)."""
    def start_top(lo: float, hi: float) -> float | None:
        return 0.7 if lo == 0.0 else None

    def ok(x: float) -> bool:
        return x < 0.7  # the exact top fails by rounding

    x = cyclic_speed_from_sets(start_top, ok, 3.0, tol=1e-10)
    assert 0.7 * (1 - 1e-10) * (1 - 1e-15) <= x < 0.7


def test_spliced_backward_pass_gives_the_full_passes_profile(
        irb3: Robot, thesis_joint_path: Callable[[int], JointPath],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A later backward pass copied from the first where they meet: the same law.

    Oracle: every pass run to the start (toppra's own ``compute_controllable_sets``).
    """
    jp = thesis_joint_path(120)
    p = Problem.from_path(irb3, jp, boundary="cyclic", min_speed=0.01,
                          cycle_time=CycleTime.free())
    calls: list[int] = []
    raw = time_optimal._spliced_sets

    def spy(*args: object) -> np.ndarray:
        calls.append(1)
        return raw(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(time_optimal, "_spliced_sets", spy)
    spliced = time_optimal.solve(p)
    assert calls  # the check's pass was spliced
    monkeypatch.setattr(time_optimal, "SPLICE_SETS", False)
    full = time_optimal.solve(p)
    assert spliced.ok and full.ok
    assert spliced.profile is not None and full.profile is not None
    np.testing.assert_allclose(spliced.profile.b, full.profile.b, rtol=1e-12, atol=1e-15)


def test_our_own_pass_splices_into_the_free_end_pass(
        irb3: Robot, thesis_joint_path: Callable[[int], JointPath],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Our own TOPP-RA pass: the spliced backward passes give the full passes' law."""
    from joulepath.timelaw.solvers import _reachability

    jp = thesis_joint_path(120)
    p = Problem.from_path(irb3, jp, boundary="cyclic", min_speed=0.01,
                          cycle_time=CycleTime.free())
    spliced_at: list[int] = []
    raw = _reachability.backward

    def spy(st: object, b_end: float, b_end_lo: float | None = None,
            ref: tuple[np.ndarray, np.ndarray] | None = None
            ) -> tuple[np.ndarray, np.ndarray, int]:
        if ref is not None:
            spliced_at.append(1)
        return raw(st, b_end, b_end_lo, ref)  # type: ignore[arg-type]

    monkeypatch.setattr(topp, "backward", spy)
    spliced = topp.solve(p)
    assert spliced_at
    monkeypatch.setattr(topp, "SPLICE_SETS", False)
    full = topp.solve(p)
    assert spliced.ok and full.ok
    assert spliced.profile is not None and full.profile is not None
    np.testing.assert_allclose(spliced.profile.b, full.profile.b, rtol=1e-12, atol=1e-15)
