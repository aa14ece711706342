"""The fast back end's retries before the IPOPT fallback, IPOPT as oracle.

Random 3-DOF waypoint paths with min_speed 0 near T_min: from the constant-speed start
the banded solve failed on 7 of 8 such cases at N = 60 (a line search from a start
that violates the limits); from T_min's profile slowed to T, which meets every limit,
all 8 converged. Since that start is scaled (banded_ipm.scaled_start) 3 of 6 seeds at
1.3 T_min still need the second start (seeds 2, 3, 5). The 6-DOF thesis circle a hair
above T_min ends at the error floor of an optimum on the kinks of |P| (acceptable only
at μ_min = 1e-11); ending the barrier at ``FLOOR_MU_MIN`` converges.
"""

from __future__ import annotations

import numpy as np
import pytest

from joulepath.joint_path import JointPath
from joulepath.path import Circle
from joulepath.robot import Robot
from joulepath.timelaw import CycleTime, Problem, energy_optimal
from joulepath.timelaw.tmin import minimum_time


def _random_path(robot: Robot, seed: int, n: int) -> JointPath:
    lim = robot.limits
    rng = np.random.default_rng(seed)
    q = lim.q_min + (lim.q_max - lim.q_min) * (0.25 + 0.5 * rng.random((4, robot.dof)))
    return JointPath.from_waypoints(q, n=n)


@pytest.mark.parametrize("seed", [2, 3])
def test_random_path_near_t_min_is_answered_fast(seed: int, irb3: Robot) -> None:
    # Seeds whose constant-speed start breaks the cycle-time row's domain at 1.3 T_min
    # (seeds 0 and 1 are answered from that start since it is scaled: banded_ipm.
    # scaled_start); the time-optimal second start must answer them.
    base = Problem.from_path(irb3, _random_path(irb3, seed, 60), boundary="cyclic",
                             min_speed=0.0)
    problem = base.with_(cycle_time=CycleTime.fixed(1.3 * minimum_time(base)))
    fast = energy_optimal.solve(problem)
    ref = energy_optimal.solve(problem, backend="ipopt")
    assert ref.ok
    assert fast.ok and fast.info["backend"] == "fast", fast.info.get("fallback_reason")
    assert fast.info["fast_start"] == "time_optimal", fast.info["fast_stage"]
    assert fast.cycle_time == pytest.approx(problem.cycle_time.value, rel=1e-9)
    assert abs(fast.energy - ref.energy) <= 1e-6 * ref.energy


def test_no_second_start_for_a_free_cycle_time(irb3: Robot) -> None:
    """A free T has no time to slow the time-optimal profile to: no such start."""
    base = Problem.from_path(irb3, _random_path(irb3, 0, 40), boundary="cyclic",
                             min_speed=0.01)
    assert energy_optimal._time_optimal_start(base) is None
    fixed = base.with_(cycle_time=CycleTime.fixed(1.5 * minimum_time(base)))
    v = energy_optimal._time_optimal_start(fixed)
    assert v is not None
    # slowed uniformly to T: the grid's cycle time is the requested one
    t = float(np.sum(2.0 * np.diff(fixed.s) / (v[:-1] + v[1:])))
    assert t == pytest.approx(1.5 * minimum_time(base), rel=1e-12)


def test_circle_at_t_min_is_answered_fast(irb6_tool: Robot, thesis_circle: Circle) -> None:
    """6-DOF thesis circle (100 mm tool), N = 100, 1.001 T_min: acceptable only at
    μ_min = 1e-11 (FLOOR_MU_MIN off: IPOPT fallback), converged at 1e-10."""
    robot = irb6_tool
    base = Problem.from_path(robot, JointPath.from_cartesian(robot, thesis_circle, 100),
                             boundary="cyclic", min_speed=0.01)
    problem = base.with_(cycle_time=CycleTime.fixed(1.001 * minimum_time(base)))
    fast = energy_optimal.solve(problem)
    ref = energy_optimal.solve(problem, backend="ipopt")
    assert ref.ok
    assert fast.ok and fast.info["backend"] == "fast", fast.info.get("fallback_reason")
    # the barrier ends at 1e-10, not 1e-11: a little above IPOPT's energy, and the
    # answer says so
    assert fast.info["fast_mu_min"] == energy_optimal.FLOOR_MU_MIN
    assert "mu_min" in fast.info["fast_stage"]
    assert abs(fast.energy - ref.energy) <= 1e-6 * ref.energy
