"""The energy-optimal and Fourier methods against closed forms and other profiles."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from helpers import JointPathOfN
from joulepath import JointPath, PathDynamics, Profile
from joulepath.energy import Absolute, Electrical, EnergyModel, NoRegen, profile_energy
from joulepath.path import Circle
from joulepath.robot import JointLimits, LinkInertial, Robot
from joulepath.timelaw import CycleTime, Problem, Status, evaluate
from joulepath.timelaw.methods import energy_optimal, fourier, industrial, time_optimal


def turntable(inertia: float, acc: float) -> Robot:
    """One horizontal revolute joint (axis along gravity): pure inertia, no gravity torque."""
    limits = JointLimits(np.array([-3.0]), np.array([3.0]), np.array([10.0]),
                         np.array([acc]), np.array([1e4]))
    # A slender rod of length 0.5 m about its end: I = m l²/3 at the joint.
    m = 3.0 * inertia / 0.25
    link = LinkInertial(m, [-0.25, 0.0, 0.0], np.diag([1e-9, m * 0.25 / 12, m * 0.25 / 12]))
    return Robot.from_dh([(0.5, 0.0, 0.0, 0.0)], [link], limits)


def test_inertia_only_closed_form() -> None:
    # Rest to rest over L rad in T s with |q̈| ≤ a, absolute energy of pure inertia:
    # every unit of kinetic energy is paid twice (speed up, slow down), so the optimum
    # keeps the peak speed least: a trapezoid with full acceleration, E = I v_p²,
    # v_p = (a T − √(a² T² − 4 a L)) / 2. The grid can only approach it from above.
    inertia, acc, length, t = 0.8, 2.0, 1.0, 2.0
    robot = turntable(inertia, acc)
    assert robot.mass_matrix([0.0])[0, 0] == pytest.approx(inertia, rel=1e-9)
    jp = JointPath.from_waypoints([[0.0], [length]], n=400)
    problem = Problem.from_path(robot, jp, cycle_time=CycleTime.fixed(t))
    sol = energy_optimal.solve(problem)
    assert sol.status is Status.OPTIMAL, sol.reason
    v_peak = (acc * t - np.sqrt(acc**2 * t**2 - 4 * acc * length)) / 2
    e_star = inertia * v_peak**2
    assert e_star * (1 - 1e-9) <= sol.energy <= e_star * (1 + 1e-2)
    assert sol.cycle_time == pytest.approx(t, rel=1e-8)


@pytest.fixture(scope="module")
def circle_problem(irb3: Robot, thesis_joint_path: JointPathOfN) -> Problem:
    jp = thesis_joint_path(200)
    return Problem.from_path(irb3, jp, cycle_time=CycleTime.fixed(10.0), min_speed=0.01)


@pytest.mark.parametrize("model", [Absolute(), NoRegen(), Electrical()], ids=lambda m: m.name)
def test_beats_random_feasible_profiles(circle_problem: Problem, model: EnergyModel) -> None:
    problem = circle_problem.with_(energy_model=model)
    sol = energy_optimal.solve(problem)
    assert sol.status is Status.OPTIMAL, sol.reason
    assert sol.verification is not None and sol.verification.passed
    rng = np.random.default_rng(3)
    s = problem.s
    length = s[-1] - s[0]
    tried = 0
    for _ in range(6):
        # Random smooth rest-to-rest speed shapes, scaled to the same cycle time.
        c = rng.uniform(0.2, 1.0, 4)
        shape = sum(ci * np.sin((i + 1) * np.pi * s / length) ** 2 for i, ci in enumerate(c))
        b = (shape + 0.3) * np.sin(np.pi * s / length)
        b[[0, -1]] = 0.0
        prof = Profile(s, b).scaled_to(10.0)
        # Respect the least path speed δ inside the path, then re-time.
        b = prof.b.copy()
        b[1:-1] = np.maximum(b[1:-1], 1.2 * problem.min_speed**2)
        prof = Profile(s, b).scaled_to(10.0)
        other = evaluate(problem, prof, "random")
        assert other.ok or "below δ" not in other.reason, other.reason
        if other.ok:
            tried += 1
            assert sol.energy <= other.energy * (1 + 1e-9)
    assert tried >= 3


def test_cyclic_optimum_beats_the_thesis_fourier(circle_problem: Problem) -> None:
    problem = circle_problem.with_(boundary="cyclic")
    best = energy_optimal.solve(problem)
    assert best.status is Status.OPTIMAL, best.reason
    e = []
    for order in (3, 5, 7):
        f = fourier.solve(problem, order=order)
        assert f.status is Status.OPTIMAL, f.reason
        assert best.energy <= f.energy * (1 + 1e-9)
        assert f.cycle_time == pytest.approx(10.0, rel=1e-8)
        e.append(f.energy)
    # Richer series cannot be worse (the orders are nested).
    assert e[0] >= e[1] * (1 - 1e-7) >= e[2] * (1 - 1e-7)


def test_fourier_drifts_slow_without_time_bound(circle_problem: Problem) -> None:
    # The thesis (§6.2): without a time bound and without the low-speed penalty the
    # optimum creeps along at the least speed allowed; the penalty brings it back.
    free = circle_problem.with_(boundary="cyclic", cycle_time=CycleTime.free())
    creep = fourier.solve(free, order=7)
    assert creep.ok, creep.reason
    penalised = fourier.solve(free, order=7, low_speed_penalty=True)
    assert penalised.ok, penalised.reason
    assert creep.cycle_time > 5 * penalised.cycle_time
    assert creep.profile is not None
    assert np.sqrt(creep.profile.b).min() == pytest.approx(0.01, rel=1e-3)


def test_fourier_needs_cyclic_boundary(circle_problem: Problem) -> None:
    sol = fourier.solve(circle_problem)
    assert sol.status is Status.FAILED and "cyclic" in sol.reason and sol.profile is None


def test_torque_limit_too_low_is_infeasible(irb3: Robot,
                                            thesis_joint_path: JointPathOfN) -> None:
    # 60 points: IPOPT proves infeasibility in ~1 s there (26 s at 200)
    problem = Problem.from_path(irb3, thesis_joint_path(60), cycle_time=CycleTime.fixed(10.0),
                                min_speed=0.01)
    weak = dataclasses.replace(problem.joint_limits, tau_max=np.array([600.0, 50.0, 450.0]))
    sol = energy_optimal.solve(problem.with_(limits=weak))
    assert sol.status is Status.INFEASIBLE and sol.profile is None
    assert "limit" in sol.reason


def test_evaluate_refuses_a_profile_that_breaks_a_limit(circle_problem: Problem) -> None:
    s = circle_problem.s
    fast = Profile(s, 3.0**2 * np.sin(np.pi * s / s[-1]))
    sol = evaluate(circle_problem.with_(cycle_time=CycleTime.free()), fast, "too_fast")
    assert sol.status is Status.FAILED
    assert "velocity of 'joint_1'" in sol.reason


def test_objective_is_the_reported_energy(circle_problem: Problem) -> None:
    sol = energy_optimal.solve(circle_problem)
    assert sol.profile is not None
    again = profile_energy(circle_problem.dynamics, sol.profile, Absolute()).total
    assert sol.energy == pytest.approx(again, rel=1e-12)
    dyn = PathDynamics.from_joint_path(circle_problem.robot, circle_problem.path)
    assert profile_energy(dyn, sol.profile, Absolute()).total == pytest.approx(sol.energy)


@settings(max_examples=6, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 10_000), factor=st.floats(1.3, 3.0))
def test_not_worse_than_any_baseline_on_random_paths(irb3: Robot, seed: int,
                                                     factor: float) -> None:
    rng = np.random.default_rng(seed)
    home = np.array([0.0, 0.9, 0.3])
    waypoints = home + rng.uniform(-0.4, 0.4, size=(3, 3))
    jp = JointPath.from_waypoints(waypoints, n=120)
    base = Problem.from_path(irb3, jp, min_speed=0.0)
    fastest = time_optimal.solve(base)
    assert fastest.ok, fastest.reason
    problem = base.with_(cycle_time=CycleTime.fixed(factor * fastest.cycle_time))
    best = energy_optimal.solve(problem)
    assert best.status is Status.OPTIMAL, best.reason
    for other in (industrial.solve(problem, speed=None), time_optimal.solve(problem)):
        if other.ok:
            assert best.energy <= other.energy * (1 + 1e-7), (other.method, other.energy)


def test_cycle_time_below_minimum_is_infeasible(circle_problem: Problem) -> None:
    fastest = time_optimal.solve(circle_problem.with_(cycle_time=CycleTime.free()))
    sol = energy_optimal.solve(circle_problem.with_(
        cycle_time=CycleTime.fixed(0.5 * fastest.cycle_time)))
    assert sol.status is Status.INFEASIBLE and sol.profile is None
    assert "below the time-optimal minimum" in sol.reason


def test_free_cycle_time_without_min_speed_says_the_optimum_stands_still(
        irb3: Robot, thesis_circle: Circle) -> None:
    """Fuzz case: free cycle time, min_speed 0, absolute energy. The energy keeps falling
    as the motion slows (checked on verified solutions at two floors δ), so IPOPT drives
    the speed to zero; the method must say so, not report an 'unusable profile'."""
    jp = JointPath.from_cartesian(irb3, thesis_circle, 40)
    slow, slower = (energy_optimal.solve(Problem.from_path(irb3, jp, min_speed=d))
                    for d in (0.01, 0.005))
    for sol in (slow, slower):
        assert sol.ok and sol.verification is not None and sol.verification.passed
    assert slower.energy < slow.energy and slower.cycle_time > slow.cycle_time
    sol = energy_optimal.solve(Problem.from_path(irb3, jp, min_speed=0.0))
    assert sol.status == Status.FAILED
    assert sol.reason == energy_optimal.STANDSTILL


def test_acceleration_holds_between_nodes() -> None:
    """Fuzz case (seed 5): a 40-point spline where q'' peaks between nodes; rows at the
    nodes only gave 102–108 % of the acceleration limit in the independent check."""
    from joulepath.scenario.load import build, parse_scenario

    sc = {"name": "fuzz", "robot": {"builtin": "irb1600", "simplified": True},
          "path": {"segments": [{"spline": {"points": [
              [0.644, -0.047, 0.296], [0.5, 0.081, 0.05], [0.573, -0.211, 0.239]]}}]},
          "boundary": "rest", "grid": 40, "limits": {"velocity": 1.0, "torque": 1.0},
          "methods": ["energy_optimal"]}
    problem = build(parse_scenario(sc)).problem
    t_ind = industrial.solve(problem).cycle_time
    sol = energy_optimal.solve(problem.with_(cycle_time=CycleTime.fixed(t_ind)))
    assert sol.ok and sol.verification is not None and sol.verification.passed, sol.reason
    # Rows at 7 fixed interior points (no refinement): between them the sampled
    # trajectory may exceed by a little (0.23 % here), within verify's 0.5 % slack.
    assert sol.verification.utilisation["acceleration"].max() <= 1.0 + 5e-3
