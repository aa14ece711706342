"""The industrial baseline (constant TCP speed with ramps) against independent oracles."""

from __future__ import annotations

import dataclasses
import re
from typing import Literal

import numpy as np
import pytest

from helpers import JointPathOfN
from joulepath import JointPath, sample_trajectory
from joulepath.errors import InvalidInput
from joulepath.path import Line
from joulepath.robot import Robot
from joulepath.timelaw import CycleTime, Problem, Solution, Status
from joulepath.timelaw.methods import industrial
from joulepath.trajectory import MAX_SAMPLES

Ramp = Literal["trapezoid", "scurve"]


@pytest.fixture(scope="module")
def circle(irb3: Robot, thesis_joint_path: JointPathOfN) -> Problem:
    return Problem.from_path(irb3, thesis_joint_path(1000))


@pytest.fixture(scope="module")
def slow_joint1(circle: Problem) -> Problem:
    """Joint 1 limited to 1 rad/s: at 0.8 m/s it would need up to 1.8 rad/s on this circle."""
    lim = circle.joint_limits
    return circle.with_(limits=dataclasses.replace(lim, qd_max=np.r_[1.0, lim.qd_max[1:]]))


def tcp_speed(sol: Solution, problem: Problem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """|J(q) q̇| on the controller-rate trajectory: an independent route to the TCP speed."""
    assert sol.profile is not None
    traj = sample_trajectory(problem.dynamics, sol.profile)
    robot = problem.robot
    v = np.array([np.linalg.norm(robot.jacobian(q)[:3] @ qd)
                  for q, qd in zip(traj.q, traj.qd, strict=True)])
    return traj.t, traj.s, v


def check_ok(sol: Solution) -> None:
    assert sol.status is Status.FEASIBLE, sol.reason
    assert sol.verification is not None and sol.verification.passed
    assert sol.method == "industrial"


def test_trapezoid_cycle_time_closed_form(circle: Problem) -> None:
    # Ramp distance v²/(2A) exactly 10 grid intervals: b = 2 A s is exact on the grid,
    # and every interval's time is exact under constant acceleration.
    v, ds, L = 0.1, float(np.diff(circle.s)[0]), circle.path.length
    acc = v**2 / (2 * 10 * ds)
    sol = industrial.solve(circle, speed=v, acceleration=acc)
    check_ok(sol)
    assert sol.cycle_time == pytest.approx(L / v + v / acc, rel=1e-10)
    assert sol.info["ramp_distance"] == pytest.approx(10 * ds, rel=1e-12)
    assert sol.info["slowdowns"] == []
    # A ramp ending inside an interval: the corner is cut by one chord.
    sol = industrial.solve(circle, speed=0.25, acceleration=0.7)
    check_ok(sol)
    assert sol.cycle_time == pytest.approx(L / 0.25 + 0.25 / 0.7, rel=1e-5)


def test_cruise_runs_at_programmed_tcp_speed(circle: Problem) -> None:
    v, acc = 0.1, 1.0
    sol = industrial.solve(circle, speed=v, acceleration=acc)
    check_ok(sol)
    assert sol.profile is not None
    cruise = (circle.s > v**2 / (2 * acc) + 0.002) & (circle.s < circle.path.length - 0.007)
    np.testing.assert_allclose(sol.profile.sd[cruise], v, rtol=1e-12)
    t, _, speed = tcp_speed(sol, circle)
    inside = (t > v / acc + 0.02) & (t < sol.cycle_time - v / acc - 0.02)
    assert inside.sum() > 1000
    np.testing.assert_allclose(speed[inside], v, rtol=1e-6)
    assert np.all(speed <= v * (1 + 1e-6))


@pytest.mark.parametrize("ramp", ["trapezoid", "scurve"])
def test_speed_chosen_for_fixed_cycle_time(circle: Problem, ramp: Ramp) -> None:
    sol = industrial.solve(circle.with_(cycle_time=CycleTime.fixed(10.0)), ramp=ramp)
    check_ok(sol)
    assert abs(sol.cycle_time - 10.0) <= 1e-6 * 10.0
    v = sol.info["speed"]
    assert circle.path.length / 10.0 < v < 0.1  # faster than L/T, to make up for the ramps


def test_max_cycle_time_keeps_a_fast_enough_speed(circle: Problem) -> None:
    bound = circle.with_(cycle_time=CycleTime.at_most(10.0))
    fast = industrial.solve(bound, speed=0.2)
    check_ok(fast)
    assert fast.info["speed"] == 0.2 and fast.cycle_time < 10.0
    slow = industrial.solve(bound, speed=0.05)  # would take ~19 s: sped up to meet 10 s
    check_ok(slow)
    assert slow.info["speed"] > 0.05
    assert slow.cycle_time == pytest.approx(10.0, rel=1e-6)


def constant_speed_utilisation(problem: Problem, v: float) -> float:
    """Largest |value|/limit of joint velocity, acceleration and torque over the inner grid
    points when moving at constant path speed v (full RNEA plus friction), and of joint
    velocity and acceleration between the grid points."""
    robot, jp, lim = problem.robot, problem.path, problem.joint_limits
    worst = 0.0
    for k in range(1, jp.n - 1):
        qd, qdd = jp.dq[k] * v, jp.ddq[k] * v**2
        tau = robot.rnea(jp.q[k], qd, qdd) + robot.friction_torque(qd)
        worst = max(worst, float(np.max(np.abs(qd) / problem.velocity_bounds())),
                    float(np.max(np.abs(qdd) / lim.qdd_max)),
                    float(np.max(np.abs(tau) / lim.tau_max)))
    # Between the nodes, on the path's interpolant that the trajectory follows.
    s_in = (jp.s[:-1, None] + np.arange(1, 64)[None, :] / 64 * np.diff(jp.s)[:, None])
    _, dq, ddq = jp.interpolate(s_in.ravel())
    return max(worst, float(np.max(np.abs(dq * v) / problem.velocity_bounds())),
               float(np.max(np.abs(ddq * v**2) / lim.qdd_max)))


def test_free_cycle_time_uses_fastest_unreduced_speed(circle: Problem) -> None:
    sol = industrial.solve(circle)
    check_ok(sol)
    v = sol.info["speed"]
    # the speed at which a joint limit becomes active at constant speed
    assert constant_speed_utilisation(circle, v) == pytest.approx(1.0, abs=1e-6)
    assert sol.info["slowdowns"] == []
    assert sol.info["peak_speed"] == pytest.approx(v, rel=1e-12)
    acc = sol.info["ramp_acceleration"]
    assert acc is not None
    assert 0 < acc < industrial.MAX_DEFAULT_ACCELERATION  # limited by the ramps here
    # the default ramp acceleration is the largest whose ramps fit: 5 % more needs capping
    more = industrial.solve(circle, speed=v, acceleration=1.05 * acc)
    check_ok(more)
    assert more.info["acceleration_limited"] and not sol.info["acceleration_limited"]


def test_six_axis_robot_verifies(irb6: Robot, tilted_joint_path: JointPathOfN) -> None:
    problem = Problem.from_path(irb6, tilted_joint_path(600))
    for kwargs in ({}, {"ramp": "scurve"}, {"speed": 0.5, "acceleration": 8.0}):
        sol = industrial.solve(problem, **kwargs)
        check_ok(sol)


@pytest.mark.parametrize("ramp", ["trapezoid", "scurve"])
def test_slow_zone_where_a_joint_velocity_limit_binds(slow_joint1: Problem, ramp: Ramp) -> None:
    v = 0.8
    sol = industrial.solve(slow_joint1, speed=v, acceleration=5.0, ramp=ramp)
    check_ok(sol)
    zones = sol.info["slowdowns"]
    assert zones and all("joint_1" in c for c in sol.info["slowdown_causes"])
    t, s, speed = tcp_speed(sol, slow_joint1)
    # independent bound: the TCP speed may not exceed qd_max / |q1'(s)| anywhere
    _, dq, _ = slow_joint1.path.interpolate(s)
    allowed = 1.0 / np.abs(dq[:, 0])
    assert np.all(speed <= allowed * (1 + 5e-3))
    # where the limit is below the programmed speed, the robot is slower than programmed
    need = allowed < 0.95 * v
    assert need.any() and np.all(speed[need] < v)
    for lo, hi in zones:  # every slow zone is reported where the speed is really reduced
        assert np.any(speed[(s >= lo) & (s <= hi)] < v * (1 - 1e-3))
    if ramp == "trapezoid":  # reaches the programmed speed between the zones
        assert np.max(speed) == pytest.approx(v, rel=1e-4)
    # look-ahead: the law brakes before each zone, never harder than the ramp acceleration
    assert sol.profile is not None
    assert np.all(np.abs(sol.profile.a) <= 5.0 * (1 + 1e-9))


def test_cyclic_boundary_is_constant_speed(circle: Problem, slow_joint1: Problem) -> None:
    cyc = circle.with_(boundary="cyclic")
    sol = industrial.solve(cyc, speed=0.2)
    check_ok(sol)
    assert sol.profile is not None
    assert np.ptp(sol.profile.b) == 0.0 and sol.profile.b[0] == pytest.approx(0.04)
    np.testing.assert_allclose(sol.profile.a, 0.0, atol=1e-15)
    assert sol.cycle_time == pytest.approx(circle.path.length / 0.2, rel=1e-12)
    fixed = industrial.solve(cyc.with_(cycle_time=CycleTime.fixed(4.0)))
    check_ok(fixed)
    assert fixed.cycle_time == pytest.approx(4.0, rel=1e-9)
    # a joint limit below the programmed speed somewhere: reduced everywhere (global)
    reduced = industrial.solve(slow_joint1.with_(boundary="cyclic"), speed=0.8)
    check_ok(reduced)
    assert reduced.profile is not None and np.ptp(reduced.profile.b) == 0.0
    # The lowest velocity cap on the nodes and on the interior check points of the
    # interpolant (where |q'| can exceed its node values).
    jp = slow_joint1.path
    s_in = jp.s[:-1, None] + industrial.INTERIOR[None, :] * np.diff(jp.s)[:, None]
    dq_in = np.abs(jp.interpolate(s_in.ravel())[1])
    cap_in = np.min((slow_joint1.velocity_bounds() / np.max(dq_in, axis=0)) ** 2)
    assert reduced.profile.b[0] == pytest.approx(
        min(slow_joint1.b_max_velocity().min(), cap_in), rel=1e-12)
    assert "not reached anywhere" in reduced.reason


def test_impossible_cycle_time_is_infeasible(circle: Problem) -> None:
    sol = industrial.solve(circle.with_(cycle_time=CycleTime.fixed(0.3)))
    assert sol.status is Status.INFEASIBLE and sol.profile is None
    assert re.search(r"cycle time 0\.3 s is impossible .* the fastest achievable cycle time "
                     r"is \d+\.\d+ s", sol.reason), sol.reason
    t_min = sol.info["fastest_cycle_time"]
    assert f"{t_min:.6g} s" in sol.reason
    # the stated fastest cycle time is (just about) achievable
    near = industrial.solve(circle.with_(cycle_time=CycleTime.fixed(1.01 * t_min)))
    check_ok(near)
    bound = industrial.solve(circle.with_(cycle_time=CycleTime.at_most(0.5)), speed=0.3)
    assert bound.status is Status.INFEASIBLE
    assert re.search(r"impossible .* fastest achievable cycle time is", bound.reason)
    cyc = industrial.solve(circle.with_(boundary="cyclic", cycle_time=CycleTime.fixed(0.3)))
    assert cyc.status is Status.INFEASIBLE
    t_cyc = circle.path.length / np.sqrt(circle.b_max_velocity().min())  # velocity binds
    assert cyc.info["fastest_cycle_time"] >= t_cyc * (1 - 1e-9)
    assert re.search(r"fastest achievable cycle time is \d", cyc.reason)


def test_scurve_ramps_have_bounded_path_jerk(circle: Problem) -> None:
    v, acc, jerk = 0.3, 1.0, 5.0
    sol = industrial.solve(circle, speed=v, acceleration=acc, ramp="scurve", jerk=jerk)
    check_ok(sol)
    prof = sol.profile
    assert prof is not None
    a, h = prof.a, prof.durations
    # path jerk as the change of the interval accelerations over the time between the
    # interval midpoints
    j = np.diff(a) / np.diff(prof.times[:-1] + h / 2)
    assert np.max(np.abs(j)) <= jerk * (1 + 1e-3)
    assert np.max(np.abs(j)) == pytest.approx(jerk, rel=1e-2)  # the jerk phases use J
    # from and to rest the grid has one constant-acceleration interval: its step is
    # 9/8 J h (continuous s-curve sampled at the first node)
    assert a[0] <= 1.2 * jerk * h[0] and -a[-1] <= 1.2 * jerk * h[-1]
    assert np.max(np.abs(a)) <= acc * (1 + 1e-9)
    assert np.max(np.abs(a)) == pytest.approx(acc, rel=1e-2)
    trap = industrial.solve(circle, speed=v, acceleration=acc)
    assert trap.profile is not None
    j_trap = np.diff(trap.profile.a) / np.diff(trap.profile.times[:-1] + trap.profile.durations / 2)
    assert np.max(np.abs(j_trap)) > 20 * jerk  # the trapezoid jumps in acceleration
    # classic 3-phase ramps (v/A ≥ A/J) take v/A + A/J: T = L/v + v/A + A/J for the
    # continuous law; the grid's first/last interval (constant acceleration from rest)
    # takes h instead of the s-curve's t1 = (6 Δs / J)^(1/3)
    L, ds = circle.path.length, float(np.diff(circle.s)[0])
    t_cont = L / v + v / acc + acc / jerk
    t1 = (6 * ds / jerk) ** (1 / 3)
    assert sol.cycle_time == pytest.approx(t_cont - (t1 - h[0]) - (t1 - h[-1]), rel=5e-4)
    assert sol.info["ramp_jerk"] == jerk
    assert sol.info["ramp_time"] == pytest.approx(v / acc + acc / jerk)


def test_speed_beyond_the_limits_everywhere(slow_joint1: Problem) -> None:
    sol = industrial.solve(slow_joint1, speed=3.0)
    check_ok(sol)
    assert "3 m/s is not reached anywhere" in sol.reason
    assert sol.info["peak_speed"] < 3.0


def test_large_ramp_acceleration_is_capped_locally(circle: Problem) -> None:
    sol = industrial.solve(circle, speed=0.5, acceleration=40.0)
    check_ok(sol)
    assert sol.info["acceleration_limited"]
    assert sol.info["ramp_acceleration"] == 40.0
    util = sol.utilisation
    assert max(float(util["acceleration"].max()), float(util["torque"].max())) == pytest.approx(
        1.0, abs=1e-5)


def test_min_speed_inside_the_path(circle: Problem) -> None:
    sol = industrial.solve(circle.with_(min_speed=0.05), speed=0.2, ramp="scurve")
    check_ok(sol)
    assert sol.profile is not None and np.sqrt(sol.profile.b[1:-1].min()) >= 0.05 * (1 - 1e-9)
    # δ = 0.2 m/s at the second grid point needs ~21 m/s² over the first interval
    sol = industrial.solve(circle.with_(min_speed=0.2), speed=0.3)
    assert sol.status is Status.INFEASIBLE
    assert re.search(r"min_speed 0\.2 m/s forces a path acceleration", sol.reason)


@pytest.mark.parametrize("boundary", ["rest", "cyclic"])
def test_a_speed_too_slow_to_sample_is_refused_by_name(circle: Problem, boundary: str) -> None:
    """Below L / (MAX_SAMPLES Δt_c) one pass outlasts any trajectory (at 1e-9 m/s its b
    underflowed to standstill and the message named b, not the speed)."""
    problem = circle.with_(boundary=boundary, min_speed=0.0)
    slowest = problem.path.length / (MAX_SAMPLES * problem.robot.sample_time)
    for v in (1e-16, 1e-9, 0.5 * slowest):
        with pytest.raises(InvalidInput, match=r"speed: expected at least .* m/s on this"):
            industrial.solve(problem, speed=v)


def test_a_speed_below_min_speed_says_the_law_runs_at_min_speed(circle: Problem) -> None:
    sol = industrial.solve(circle.with_(boundary="cyclic", min_speed=0.01), speed=1e-16)
    check_ok(sol)
    assert "below the path's min_speed 0.01 m/s" in sol.reason
    assert sol.profile is not None
    assert np.sqrt(sol.profile.b).min() == pytest.approx(0.01, rel=1e-9)


def test_path_too_short_for_the_programmed_speed(irb3: Robot) -> None:
    line = Line((0.7, -0.05, 0.3), (0.7, 0.05, 0.3))
    problem = Problem.from_path(irb3, JointPath.from_cartesian(irb3, line, 200))
    sol = industrial.solve(problem, speed=1.0, acceleration=1.0)
    check_ok(sol)
    assert "path is too short" in sol.reason
    assert sol.info["peak_speed"] == pytest.approx(np.sqrt(2 * 1.0 * 0.05), rel=1e-2)  # √(2 A L/2)
    assert sol.cycle_time == pytest.approx(2 * np.sqrt(2 * 0.05 / 1.0), rel=1e-3)  # 2 √(L/A)


@pytest.mark.parametrize("kwargs", [{"speed": -1.0}, {"acceleration": 0.0},
                                    {"jerk": 5.0}, {"ramp": "linear"},
                                    {"speed": float("nan")}])
def test_bad_options(circle: Problem, kwargs: dict[str, object]) -> None:
    with pytest.raises(InvalidInput):
        industrial.solve(circle, **kwargs)  # type: ignore[arg-type]


def test_limits_hold_between_nodes_on_a_blended_polyline() -> None:
    """Fuzz case (seed 5): at constant speed through a 2 cm blend, joint 3's q'' peaks
    between two nodes; caps from the nodes only gave 113 % of its acceleration limit
    in the independent check."""
    from joulepath.scenario.load import build, parse_scenario

    sc = {"name": "fuzz", "robot": {"builtin": "irb1600", "simplified": False},
          "path": {"segments": [{"polyline": {"points": [
              [0.544, -0.002, 0.333], [0.793, -0.151, 0.4], [0.514, -0.25, 0.295],
              [0.701, -0.25, 0.333]], "blend_radius": 0.02}}],
              "orientation": {"tilt": "30 deg"}},
          "boundary": "rest", "grid": 49, "limits": {"velocity": 0.43, "torque": 0.99},
          "methods": ["industrial"]}
    problem = build(parse_scenario(sc)).problem
    sol = industrial.solve(problem)
    check_ok(sol)
    assert sol.verification is not None
    assert sol.verification.utilisation["acceleration"].max() <= 1.0 + 1e-6


def test_resting_joints_leave_no_numpy_warning(irb3: Robot) -> None:
    """A joint held at rest along the path (q' = 0 exactly): its caps are infinite, and
    no RuntimeWarning (overflow in a square) reaches the user's terminal."""
    import warnings

    q = np.array([[0.0, 0.1, 0.2], [0.4, 0.3, 0.2], [0.8, 0.2, 0.2]])  # joint 3 still
    jp = JointPath.from_waypoints(q, n=60)
    assert np.all(jp.dq[:, 2] == 0.0)  # the case this tests
    problem = Problem.from_path(irb3, jp)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        sol = industrial.solve(problem)
    assert sol.ok, sol.reason
