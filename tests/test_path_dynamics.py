"""Path dynamics, profiles, energy and sampled trajectories against independent routes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from helpers import JointPathOfN
from joulepath import JointPath, PathDynamics, Profile, sample_trajectory
from joulepath.energy import (
    Absolute,
    Electrical,
    EnergyModel,
    NoRegen,
    energy_model,
    profile_energy,
    trajectory_energy,
)
from joulepath.errors import InvalidInput, ModelError
from joulepath.path import Circle, Line
from joulepath.robot import Robot


@pytest.fixture(scope="module")
def circle3(irb3: Robot, thesis_joint_path: JointPathOfN) -> PathDynamics:
    return PathDynamics.from_joint_path(irb3, thesis_joint_path(1000))


@pytest.fixture(scope="module")
def circle6(irb6: Robot, tilted_joint_path: JointPathOfN) -> PathDynamics:
    return PathDynamics.from_joint_path(irb6, tilted_joint_path(1000))


def rest_to_rest(dyn: PathDynamics, v: float) -> Profile:
    """b = v² sin(π s / L): starts and stops with finite acceleration."""
    s = dyn.path.s
    b = v**2 * np.sin(np.pi * (s - s[0]) / dyn.path.length)
    b[[0, -1]] = 0.0  # sin(π) is 1e-16, not 0
    return Profile(s, b)


def test_torque_decomposition_equals_full_rnea(circle6: PathDynamics) -> None:
    rng = np.random.default_rng(0)
    robot, jp = circle6.robot, circle6.path
    a = rng.normal(size=jp.n)
    b = rng.uniform(0.01, 0.2, size=jp.n)
    tau = circle6.torque(a, b)
    for k in range(0, jp.n, 97):
        qd = jp.dq[k] * np.sqrt(b[k])
        qdd = jp.dq[k] * a[k] + jp.ddq[k] * b[k]
        np.testing.assert_allclose(tau[k], robot.inverse_dynamics(jp.q[k], qd, qdd),
                                   rtol=1e-10, atol=1e-9)


def test_energy_balance_frictionless_rest_to_rest(irb3: Robot) -> None:
    robot = dataclasses.replace(irb3, friction=())  # frictionless: work = ΔV exactly
    line = Line((0.7, -0.2, 0.3), (0.6, 0.25, 0.7))
    jp = JointPath.from_cartesian(robot, line, n=1000)
    dyn = PathDynamics.from_joint_path(robot, jp)
    prof = rest_to_rest(dyn, 0.5)
    data = robot.model.createData()
    dv = (pin.computePotentialEnergy(robot.model, data, jp.q[-1])
          - pin.computePotentialEnergy(robot.model, data, jp.q[0]))
    assert dv > 10.0
    t0, t1 = dyn.interval_torques(prof)
    work_s = 0.5 * np.sum(prof.ds[:, None] * (t0 * jp.dq[:-1] + t1 * jp.dq[1:]))
    traj = sample_trajectory(dyn, prof, dt=1e-4)
    work_t = np.trapezoid(traj.power.sum(axis=1), traj.t)
    assert abs(work_s - dv) / dv < 1e-6
    assert abs(work_t - dv) / dv < 1e-6


@pytest.mark.parametrize("model", [Absolute(), NoRegen(), Electrical("dc_bus"),
                                   Electrical("brake_resistor"), Electrical("regen", 0.7)],
                         ids=repr)
@pytest.mark.parametrize("which", ["circle3", "circle6"])
def test_energy_two_ways(model: EnergyModel, which: str, request: pytest.FixtureRequest) -> None:
    dyn: PathDynamics = request.getfixturevalue(which)
    prof = rest_to_rest(dyn, 0.2)
    traj = sample_trajectory(dyn, prof, dt=2e-4)
    e_s = profile_energy(dyn, prof, model)
    e_t = trajectory_energy(traj, model, dyn.robot)
    assert abs(e_s.total - e_t.total) / abs(e_t.total) < 1e-4
    np.testing.assert_allclose(e_s.per_joint, e_t.per_joint, rtol=1e-3,
                               atol=1e-4 * abs(e_t.total))


def test_closed_loop_net_work_is_friction_work(circle3: PathDynamics) -> None:
    # Round trip on a closed path at rest at both ends: gravity and inertia do no net
    # work, so the net mechanical work is what friction took: ∫ τ_f(q̇)·q̇ dt.
    prof = rest_to_rest(circle3, 0.2)
    traj = sample_trajectory(circle3, prof, dt=2e-4)
    net = np.trapezoid(traj.power.sum(axis=1), traj.t)
    tau_f = circle3.robot.friction_torque(traj.qd)
    friction_work = np.trapezoid((tau_f * traj.qd).sum(axis=1), traj.t)
    assert net == pytest.approx(friction_work, rel=1e-5)


def test_slow_limit(circle3: PathDynamics) -> None:
    # As T → ∞ inertia and viscous friction vanish (design §3):
    # E∞ = Σ_j ∫ |(g_j + F_c,j sgn q'_j) q'_j| ds.
    jp, robot = circle3.path, circle3.robot
    fc = np.array([f.coulomb(+1) for f in robot.friction])
    integrand = np.abs((circle3.g + fc * np.sign(jp.dq)) * jp.dq).sum(axis=1)
    e_inf = np.trapezoid(integrand, jp.s)
    slow = rest_to_rest(circle3, 0.2).scaled_to(2000.0)
    assert profile_energy(circle3, slow, Absolute()).total == pytest.approx(e_inf, rel=2e-3)
    fast = rest_to_rest(circle3, 0.2)
    assert profile_energy(circle3, fast, Absolute()).total > e_inf


def test_regeneration_modes_are_ordered(circle6: PathDynamics) -> None:
    prof = rest_to_rest(circle6, 0.3)
    e = {m: profile_energy(circle6, prof, Electrical(m, 0.8)).total
         for m in ("brake_resistor", "dc_bus", "regen")}
    assert e["brake_resistor"] >= e["dc_bus"] >= e["regen"]
    zero = profile_energy(circle6, prof, Electrical("regen", 0.0)).total
    assert zero == pytest.approx(e["dc_bus"], rel=1e-12)
    assert profile_energy(circle6, prof, NoRegen()).total <= \
        profile_energy(circle6, prof, Absolute()).total


def test_electrical_copper_loss_closed_form(irb3: Robot) -> None:
    # One joint turning at constant speed against friction only (gravity-free base
    # axis): P = τ ω + R (τ / (k_t n))² with τ = F_c + F_v ω.
    robot = irb3
    jp = JointPath.from_waypoints([[0.0, 0.9, 0.3], [1.0, 0.9, 0.3]], n=50)
    dyn = PathDynamics.from_joint_path(robot, jp)
    omega = 0.5
    prof = Profile(jp.s, np.full(jp.n, omega**2))
    drive = robot.drives[0] if robot.drives else None
    assert drive is not None
    fric = robot.friction[0]
    tau = float(fric.torque(omega))
    power = tau * omega + drive.resistance * (tau / (drive.torque_constant * drive.gear_ratio))**2
    e = profile_energy(dyn, prof, Electrical("brake_resistor"))
    assert e.per_joint[0] == pytest.approx(power * prof.cycle_time, rel=1e-9)
    assert prof.cycle_time == pytest.approx(1.0 / omega)


# ------------------------------------------------------------------ profiles
def test_constant_acceleration_profile_times() -> None:
    s = np.linspace(0.0, 0.8, 101)
    acc = 0.5
    prof = Profile(s, 2 * acc * s)
    assert prof.cycle_time == pytest.approx(np.sqrt(2 * 0.8 / acc), rel=1e-12)
    np.testing.assert_allclose(prof.a, acc)
    t = np.linspace(0.0, prof.cycle_time, 33)
    ss, sd, sdd = prof.state_at(t)
    np.testing.assert_allclose(ss, 0.5 * acc * t**2, atol=1e-12)
    np.testing.assert_allclose(sd, acc * t, atol=1e-12)
    np.testing.assert_allclose(sdd, acc)


def test_scaling_a_profile() -> None:
    s = np.linspace(0.0, 1.0, 50)
    prof = Profile(s, np.full(50, 0.25))
    assert prof.cycle_time == pytest.approx(2.0)
    slow = prof.scaled_to(8.0)
    assert slow.cycle_time == pytest.approx(8.0)
    np.testing.assert_allclose(slow.sd, 0.125)


def test_bad_profiles() -> None:
    s = np.linspace(0.0, 1.0, 5)
    with pytest.raises(InvalidInput, match=r"b: expected ṡ² >= 0.*at s = 0\.5"):
        Profile(s, np.array([0.1, 0.1, -0.1, 0.1, 0.1]))
    with pytest.raises(InvalidInput, match=r"no interval at standstill.*\[0\.25, 0\.5\]"):
        Profile(s, np.array([0.1, 0.0, 0.0, 0.1, 0.1]))
    with pytest.raises(InvalidInput, match="finite"):
        Profile(s, np.array([0.1, np.nan, 0.1, 0.1, 0.1]))
    with pytest.raises(InvalidInput, match="cycle_time"):
        Profile(s, np.full(5, 0.1)).scaled_to(-1.0)


def test_profile_on_another_grid_is_refused(circle3: PathDynamics) -> None:
    with pytest.raises(InvalidInput, match="profile on the path's grid of 1000 points"):
        profile_energy(circle3, Profile(np.linspace(0, 1, 10), np.ones(10)), Absolute())


def test_electrical_needs_drive_data(circle3: PathDynamics) -> None:
    robot = dataclasses.replace(circle3.robot, drives=None)
    dyn = dataclasses.replace(circle3, robot=robot)
    with pytest.raises(ModelError, match="no drive data"):
        profile_energy(dyn, rest_to_rest(dyn, 0.2), Electrical())
    with pytest.raises(InvalidInput, match="regeneration"):
        Electrical("flywheel")  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match="energy_model"):
        energy_model("kinetic")


# ------------------------------------------------------------------ trajectories
def test_sampled_trajectory_follows_the_path(circle6: PathDynamics, tilted_circle: Circle) -> None:
    prof = rest_to_rest(circle6, 0.2)
    traj = sample_trajectory(circle6, prof)
    robot = circle6.robot
    assert traj.t[-1] == pytest.approx(prof.cycle_time, rel=1e-12)
    np.testing.assert_allclose(np.diff(traj.t[:-1]), robot.sample_time, rtol=1e-9)
    for i in range(0, traj.t.shape[0], 157):
        np.testing.assert_allclose(robot.fk(traj.q[i])[:3, 3],
                                   tilted_circle.position(traj.s[i])[0], atol=1e-8)
    # q̇ and q̈ are the time derivatives of q (central differences on the uniform part).
    dt = robot.sample_time
    qd_fd = (traj.q[2:-1] - traj.q[:-3]) / (2 * dt)
    np.testing.assert_allclose(qd_fd, traj.qd[1:-2], atol=2e-4)
    np.testing.assert_allclose(traj.qd[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(traj.qd[-1], 0.0, atol=1e-9)


def test_sampled_torque_is_inverse_dynamics(circle3: PathDynamics) -> None:
    traj = sample_trajectory(circle3, rest_to_rest(circle3, 0.2))
    robot = circle3.robot
    for i in range(1, traj.t.shape[0], 211):
        np.testing.assert_allclose(traj.tau[i],
                                   robot.inverse_dynamics(traj.q[i], traj.qd[i], traj.qdd[i]),
                                   rtol=1e-12, atol=1e-9)


def test_path_coefficients_are_rnea_point_by_point(circle6: PathDynamics) -> None:
    """m = RNEA(q, 0, q') − g, c = RNEA(q, q', q'') − g, g = RNEA(q, 0, 0) at every node
    (Pinocchio's per-point rnea; the batch that builds them gives the same bits)."""
    robot, jp = circle6.robot, circle6.path
    model, data = robot.model, robot.model.createData()
    zero = np.zeros(robot.dof)
    for k in range(jp.n):
        g = pin.rnea(model, data, jp.q[k], zero, zero)
        assert np.array_equal(circle6.g[k], g)
        assert np.array_equal(circle6.m[k], pin.rnea(model, data, jp.q[k], zero, jp.dq[k]) - g)
        assert np.array_equal(circle6.c[k], pin.rnea(model, data, jp.q[k], jp.dq[k],
                                                     jp.ddq[k]) - g)
    assert not (circle6.m.flags.writeable or circle6.c.flags.writeable
                or circle6.g.flags.writeable)
