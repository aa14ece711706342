"""Closed-loop simulation: plant, controller, path progress, mismatch — against oracles."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from joulepath import JointPath, Payload, Profile
from joulepath.errors import InvalidInput
from joulepath.friction import CoulombViscous, NoFriction, Stribeck
from joulepath.path import Circle
from joulepath.robot import JointLimits, LinkInertial, Robot
from joulepath.robots import irb1600
from joulepath.scenario.runner import path_reference
from joulepath.simulation import (
    ControllerConfig,
    PathReference,
    Plant,
    SensorNoise,
    TimeReference,
    perturbed_robot,
    simulate,
)
from joulepath.timelaw import CycleTime, Problem, Solution
from joulepath.timelaw.methods import industrial


def turntable(inertia: float, friction: object) -> Robot:
    """One revolute joint about the vertical (no gravity torque), inertia ``inertia``."""
    limits = JointLimits(np.array([-50.0]), np.array([50.0]), np.array([20.0]),
                         np.array([50.0]), np.array([1e4]))
    m = 3.0 * inertia / 0.25  # slender rod of 0.5 m about its end: I = m l² / 3
    link = LinkInertial(m, [-0.25, 0.0, 0.0], np.diag([1e-9, m * 0.25 / 12, m * 0.25 / 12]))
    return Robot.from_dh([(0.5, 0.0, 0.0, 0.0)], [link], limits, friction=(friction,))


@pytest.fixture(scope="module")
def circle_path(irb3: Robot, thesis_circle: Circle) -> JointPath:
    return JointPath.from_cartesian(irb3, thesis_circle, n=250)


@pytest.fixture(scope="module")
def rest10(irb3: Robot, circle_path: JointPath) -> tuple[Problem, Solution]:
    problem = Problem.from_path(irb3, circle_path, cycle_time=CycleTime.fixed(10.0),
                                min_speed=0.01)
    sol = industrial.solve(problem)
    assert sol.ok, sol.reason
    return problem, sol


@pytest.fixture(scope="module")
def rest_ref(rest10: tuple[Problem, Solution]) -> PathReference:
    return path_reference(*rest10)


# ------------------------------------------------------------------------------ plant


@pytest.mark.parametrize("substeps", [2, 4])
def test_frictionless_plant_conserves_energy(irb3: Robot, substeps: int) -> None:
    # No friction, no torque: the arm falls and swings; kinetic + potential energy is
    # constant up to RK4's error, which falls by ~2⁴ when the step halves.
    robot = dataclasses.replace(irb3, friction=(NoFriction(),) * 3)
    def drift(n: int) -> float:
        plant = Plant(robot, robot.sample_time, n)
        q, v = np.array([0.2, 0.3, -0.4]), np.array([0.5, -0.2, 0.3])
        e0 = plant.mechanical_energy(q, v)
        worst = 0.0
        for _ in range(500):  # 2 s
            q, v, _ = plant.advance(q, v, np.zeros(3))
            worst = max(worst, abs(plant.mechanical_energy(q, v) - e0))
        return worst
    coarse, fine = drift(substeps), drift(2 * substeps)
    assert coarse < 1e-5  # J, for swings with several J of kinetic energy
    assert coarse / fine > 10.0  # fourth order: 16 in the limit


def test_coulomb_viscous_spin_up_matches_closed_form() -> None:
    # I v̇ = τ − fc − fv v from rest: v(t) = (τ − fc)/fv · (1 − exp(−fv t / I)).
    inertia, fc, fv, tau = 0.8, 2.0, 0.5, 5.0
    robot = turntable(inertia, CoulombViscous(fc, fv))
    plant = Plant(robot, robot.sample_time, 4)
    q, v = np.zeros(1), np.zeros(1)
    t = 0.0
    while t < 1.0 - 1e-12:
        q, v, _ = plant.advance(q, v, np.array([tau]))
        t += robot.sample_time
    exact = (tau - fc) / fv * (1.0 - math.exp(-fv * t / inertia))
    assert v[0] == pytest.approx(exact, rel=2e-3)


def test_coast_down_stops_and_sticks() -> None:
    # From v0 with no torque: v(t) = (v0 + fc/fv) e^{−fv t / I} − fc/fv until it stops at
    # t* = I/fv ln(1 + fv v0 / fc); then static friction holds it at exactly zero speed.
    inertia, fc, fv, v0 = 0.8, 2.0, 0.5, 3.0
    robot = turntable(inertia, Stribeck(fc, 1.5 * fc, 0.05, fv))
    plant = Plant(robot, robot.sample_time, 2)
    t_stop = inertia / fv * math.log(1.0 + fv * v0 / fc)
    q, v = np.zeros(1), np.array([v0])
    ts = robot.sample_time
    speeds = []
    for _ in range(int(1.5 * t_stop / ts)):
        q, v, _ = plant.advance(q, v, np.zeros(1))
        speeds.append(v[0])
    stopped = int(np.argmax(np.array(speeds) == 0.0))
    assert abs((stopped + 1) * ts - t_stop) < 2 * ts
    assert np.all(np.array(speeds[stopped:]) == 0.0)
    # A torque inside the breakaway band does not move it; one above it does.
    q1, v1, _ = plant.advance(q, np.zeros(1), np.array([2.9]))
    assert v1[0] == 0.0 and q1[0] == q[0]
    _, v2, _ = plant.advance(q, np.zeros(1), np.array([3.1]))
    assert v2[0] > 0.0


# ------------------------------------------------------------------------------ controller


def test_tracks_exactly_when_plant_is_the_model(irb3: Robot, rest_ref: PathReference,
                                                rest10: tuple[Problem, Solution]) -> None:
    # No delay, no noise, plant = model (incl. friction, fed forward): after the ramp the
    # only error left is the zero-order hold of the torque, which vanishes as Ts → 0.
    _, sol = rest10
    q0 = rest_ref.state(0.0)[0] + np.array([0.02, -0.01, 0.015])
    ctrl = ControllerConfig(delay=0)
    res = simulate(rest_ref, irb3, controller=ctrl, q0=q0)
    assert res.completed and res.ramp_time == pytest.approx(0.5, abs=irb3.sample_time)
    after = res.tracking & (res.t > res.ramp_time + 0.5)
    assert np.max(res.path_error[after]) < 5e-6
    assert res.cycle_time == pytest.approx(sol.cycle_time, abs=2e-3)
    # The joint error against the reference at the robot's own path coordinate: for the
    # thesis's PD+ (no schedule hold, no integral). With the schedule hold the robot
    # arrives on the plan's clock and comes to rest ~2e-5 m past the end point (stopped
    # by friction) instead of the same distance short of it, which this measure (the
    # reference is clamped at the end) sees and a shortfall it does not.
    pd = simulate(rest_ref, irb3, controller=dataclasses.replace(ctrl, schedule_gain=0.0,
                                                                  ki=0.0), q0=q0)
    after_pd = pd.tracking & (pd.t > pd.ramp_time + 0.5)
    assert np.max(np.abs(pd.joint_error[after_pd])) < 1e-5
    for name, planned in sol.energies.items():
        assert res.energies[name].total == pytest.approx(planned.total, rel=2e-3), name
    # What is left is discretisation: without friction (whose sign switch at a joint
    # reversal falls between samples) it shrinks like Ts² when the controller runs faster.
    smooth = dataclasses.replace(irb3, friction=(NoFriction(),) * 3)
    errs = []
    for div in (1, 4):
        fast = dataclasses.replace(smooth, sample_time=irb3.sample_time / div)
        r = simulate(PathReference(fast, rest_ref.path, rest_ref.profile), fast,
                     controller=ctrl)
        errs.append(float(np.median(r.path_error[r.tracking])))
    assert errs[1] < errs[0] / 8


def test_delay_compensation_helps(irb3: Robot, rest_ref: PathReference) -> None:
    errs = {}
    for mode in ("none", "kinematic", "model"):
        res = simulate(rest_ref, irb3, controller=ControllerConfig(delay=3, prediction=mode))
        assert res.completed
        errs[mode] = float(np.max(np.abs(res.joint_error[res.tracking])))
    assert errs["kinematic"] < errs["none"] / 3
    assert errs["model"] < errs["none"] / 3


def test_feedforward_reduces_path_error(irb3: Robot, rest_ref: PathReference) -> None:
    # The true robot has stiction the planning model lacks; feeding the model's friction
    # forward still removes most of the path error.
    plant = irb1600(simplified=True, friction="stribeck")
    err = {}
    for ff in ("none", "model"):
        res = simulate(rest_ref, irb3, plant=plant, substeps=1,
                       controller=ControllerConfig(friction_ff=ff, indexing="time"))
        assert res.completed
        err[ff] = res.path_error_rms
    assert err["model"] < 0.5 * err["none"]
    # The thesis's pure path progress: without feed-forward friction slows the robot
    # down along the path instead of dragging it behind the reference (the cycle time
    # grows). The schedule hold (default) keeps the plan's cycle time regardless.
    slow = simulate(rest_ref, irb3, controller=ControllerConfig(
        friction_ff="none", schedule_gain=0.0, ki=0.0), substeps=1)
    assert slow.cycle_time > 12.0 and slow.path_error_max > 100 * 4e-6
    held = simulate(rest_ref, irb3, controller=ControllerConfig(friction_ff="none"),
                    substeps=1)
    assert held.completed
    assert abs(held.cycle_time / rest_ref.duration - 1.0) < 0.01


def test_cyclic_reference_repeats(irb3: Robot, circle_path: JointPath) -> None:
    problem = Problem.from_path(irb3, circle_path, cycle_time=CycleTime.fixed(10.0),
                                boundary="cyclic", min_speed=0.01)
    sol = industrial.solve(problem)
    assert sol.ok, sol.reason
    ref = path_reference(problem, sol)
    assert ref.cyclic
    res = simulate(ref, irb3, cycles=2, substeps=1)
    assert res.completed and res.ramp_time > 0
    assert res.cycle_times.shape == (2,)
    assert res.cycle_times[-1] == pytest.approx(10.0, abs=0.02)
    assert res.cycle_energies["absolute"][-1] == pytest.approx(sol.energy, rel=5e-3)
    # The path coordinate from atan2 keeps counting over the revolutions.
    assert res.s[-1] == pytest.approx(2 * ref.length, abs=1e-3)


def test_general_path_uses_nearest_point(irb3: Robot) -> None:
    # A joint-space path has no Cartesian twin: the reference TCP path is the FK of q(s)
    # and the path coordinate is found by a local nearest-point search.
    jp = JointPath.from_waypoints([[0.0, 0.3, 0.2], [0.4, 0.5, 0.0], [0.6, 0.2, 0.3]], n=120)
    b = 0.05 * np.sin(np.pi * jp.s / jp.length) ** 2 + 0.0
    b[0] = b[-1] = 0.0
    ref = PathReference(irb3, jp, Profile(jp.s, b))
    res = simulate(ref, irb3, substeps=1)
    assert res.completed
    assert res.path_error_max < 1e-4
    assert np.max(np.abs(res.s[res.tracking] - res.s_ctrl[res.tracking])) < 0.05


def test_single_joint_sine_with_feedforward(irb3: Robot) -> None:
    plant = irb1600(simplified=True, friction="stribeck")
    ref = TimeReference.joint_sine(irb3, 1, 0.5, pose=[0.0, 0.3, 0.2], period=4.0, periods=1)
    err = {}
    for ff in ("none", "model"):
        res = simulate(ref, irb3, plant=plant, substeps=1,
                       controller=ControllerConfig(friction_ff=ff))
        assert res.completed
        err[ff] = res.tcp_error_rms
    assert err["model"] < 0.6 * err["none"]


def test_mismatch_and_saturation(irb3: Robot, rest_ref: PathReference) -> None:
    heavy = perturbed_robot(irb3, mass_scale=[1.1, 0.9, 1.1], friction_scale=1.2, stiction=1.5,
                            payload=Payload(2.0))
    masses = [irb3.bare_model.inertias[j].mass for j in (1, 2, 3)]
    assert heavy.total_mass() == pytest.approx(1.1 * masses[0] + 0.9 * masses[1]
                                               + 1.1 * masses[2] + 2.0)
    f0, f1 = irb3.friction[0], heavy.friction[0]
    assert isinstance(f0, CoulombViscous)
    # 1.2 x Stribeck with fs = 1.5 fc, vs = 0.05 rad/s, written out here.
    v = np.array([-1.0, -0.04, -1e-3, 0.0, 2e-3, 0.05, 0.7])
    level = f0.fc * (1.0 + 0.5 * np.exp(-((v / 0.05) ** 2)))
    assert np.allclose(f1.torque(v), 1.2 * (level * np.sign(v) + f0.fv * v), rtol=1e-13)
    assert (f1.coulomb(1), f1.coulomb(-1)) == pytest.approx((1.8 * f0.fc, 1.8 * f0.fc))
    assert f1.viscous_slope() == pytest.approx(1.2 * f0.fv)
    # A torque limit below what joint 2 needs against gravity saturates every sample.
    weak = dataclasses.replace(irb3, limits=dataclasses.replace(
        irb3.limits, tau_max=np.array([600.0, 150.0, 450.0])))
    res = simulate(rest_ref, irb3, plant=weak, max_time=1.0, substeps=1)
    assert res.saturation is not None and res.saturation.per_joint[1] == res.t.shape[0]
    assert np.all(np.abs(res.tau[:, 1]) <= 150.0 + 1e-12)
    assert not res.completed and "not finished" in res.reason


def test_noise_is_measured_not_simulated(irb3: Robot, rest_ref: PathReference) -> None:
    noise = SensorNoise(encoder=1e-5, velocity=1e-3, torque=0.5, seed=1)
    res = simulate(rest_ref, irb3, noise=noise, substeps=1)
    assert res.completed
    assert np.std(res.q_meas - res.q) == pytest.approx(1e-5, rel=0.1)
    assert np.std(res.tau_meas - res.tau) == pytest.approx(0.5, rel=0.1)
    assert res.path_error_max < 1e-3


def test_bad_inputs_are_refused(irb3: Robot, irb6: Robot, rest_ref: PathReference,
                                circle_path: JointPath) -> None:
    with pytest.raises(InvalidInput, match="cycles"):
        simulate(rest_ref, irb3, cycles=2)
    with pytest.raises(InvalidInput, match="plant"):
        simulate(rest_ref, irb3, plant=irb6)
    with pytest.raises(InvalidInput, match="delay"):
        ControllerConfig(delay=-1)
    with pytest.raises(InvalidInput, match="prediction"):
        ControllerConfig(prediction="smith")  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match="friction_ff"):
        simulate(rest_ref, irb3, controller=ControllerConfig(friction_ff=(NoFriction(),)))
    with pytest.raises(InvalidInput, match="mass_scale"):
        perturbed_robot(irb3, mass_scale=[1.0, 2.0])
    with pytest.raises(InvalidInput, match="profile"):
        PathReference(irb3, circle_path, Profile(circle_path.s[:10], np.ones(10)))
    with pytest.raises(InvalidInput, match="peak_velocity"):
        TimeReference.joint_sine(irb3, 1, 5.0, period=10.0)
    with pytest.raises(InvalidInput, match="noise.encoder"):
        SensorNoise(encoder=-1.0)


# ------------------------------------------------------------------ issue 8: stalls, T, URDF


def test_stall_is_a_failed_simulation(irb3: Robot, rest_ref: PathReference) -> None:
    # A torque limit below what joint 2 needs against gravity: the arm cannot follow and
    # the path coordinate stops; the run is "failed", says where, and reports no energy.
    weak = dataclasses.replace(irb3, limits=dataclasses.replace(
        irb3.limits, tau_max=np.array([600.0, 150.0, 450.0])))
    res = simulate(rest_ref, irb3, plant=weak, max_time=1.5, substeps=1)
    assert not res.completed and res.status == "failed"
    assert "stalled" in res.reason
    assert 0.0 <= res.stopped_at < 0.5 * rest_ref.length
    assert res.stopped_at == pytest.approx(res.s[-1])
    summary = res.summary()
    assert summary["status"] == "failed" and summary["stopped_at"] == res.stopped_at
    assert all(v is None for v in summary["energy_J"].values())


def _urdf_arm_with_friction(write_urdf, tmp_path) -> Robot:
    import warnings

    from helpers import arm_urdf

    side = tmp_path / "arm.yaml"
    side.write_text("flange_frame: tool0\nsample_time: 0.004032\nfriction:\n"
                    "  joint_1: {type: coulomb_viscous, fc: 8.0, fv: 3.0}\n"
                    "  joint_2: {type: coulomb_viscous, fc: 10.0, fv: 3.0}\n"
                    "  joint_3: {type: coulomb_viscous, fc: 6.0, fv: 2.0}\n")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = Robot.from_urdf(write_urdf(arm_urdf()), sidecar=side)
    return dataclasses.replace(robot, position_only=True)  # 3 joints: a position task


def test_urdf_arm_without_rotor_inertia_completes(write_urdf, tmp_path) -> None:
    # A URDF arm has no reflected rotor inertia: the light forearm (M33 ≈ 0.06 kg·m²) has
    # a PD torque stiffness M33·Kp ≈ 25 N·m/rad, and 20 % more friction than the model
    # (1.2 N·m on joint 3) costs the thesis's PD+ ~0.05 rad; with pure path progress the
    # run stalls. The schedule hold and the integral complete both cycles on the plan's
    # time with a bounded path error.
    robot = _urdf_arm_with_friction(write_urdf, tmp_path)
    assert np.all(robot.model.armature == 0.0)
    circle = Circle(center=(0.45, 0.0, 0.35), radius=0.1, start=(0.55, 0.0, 0.35))
    jp = JointPath.from_cartesian(robot, circle, n=200)
    problem = Problem.from_path(robot, jp, cycle_time=CycleTime.fixed(4.0), min_speed=0.01,
                                boundary="cyclic")
    sol = industrial.solve(problem)
    assert sol.ok, sol.reason
    ref = path_reference(problem, sol)
    plant = perturbed_robot(robot, mass_scale=1.1, friction_scale=1.2)
    thesis = simulate(ref, robot, plant=plant, cycles=2, max_time=12.0,
                      controller=ControllerConfig(ki=0.0, schedule_gain=0.0))
    assert not thesis.completed and thesis.status == "failed"
    res = simulate(ref, robot, plant=plant, cycles=2)
    assert res.completed
    assert res.cycle_times[-1] == pytest.approx(4.0, rel=0.01)
    assert res.path_error_max < 0.025  # m, a quarter of the radius at worst
    assert res.energies["absolute"].total > 0.0


def test_irb1600_without_rotor_inertia_completes_thesis_circle(tilted_circle: Circle) -> None:
    # The 6-DOF IRB 1600 without n² J_m (a URDF of it would have none): the wrist's
    # M55 ≈ 0.016 kg·m² against 2.8 N·m of unmodelled friction stalled the thesis PD+.
    robot = irb1600(rotor_inertia=False)
    jp = JointPath.from_cartesian(robot, tilted_circle, n=250)
    problem = Problem.from_path(robot, jp, cycle_time=CycleTime.fixed(10.0), min_speed=0.01,
                                boundary="cyclic")
    sol = industrial.solve(problem)
    assert sol.ok, sol.reason
    plant = perturbed_robot(robot, mass_scale=1.1, friction_scale=1.2)
    res = simulate(path_reference(problem, sol), robot, plant=plant, cycles=2,
                   substeps=1)
    assert res.completed
    assert res.cycle_times[-1] == pytest.approx(10.0, rel=0.01)
    assert res.path_error_max < 0.015
    # The TCP orientation error (6-DOF: the tool's axis is part of the task) is reported
    # beside the position error: the angle of R_ref(s)ᵀ R, checked here at the worst
    # sample against the rotation angle from the trace.
    assert res.orientation_error is not None and res.orientation_error_max is not None
    assert 0.0 < res.orientation_error_max < math.pi  # 0.24 rad: the light wrist lags
    i = int(np.argmax(np.where(res.tracking, res.orientation_error, -1.0)))
    import pinocchio as pin

    def rot(r: Robot, q: np.ndarray) -> np.ndarray:
        data = r.model.createData()
        pin.framesForwardKinematics(r.model, data, q)
        return data.oMf[r.tcp_frame_id].rotation.copy()

    rel = rot(robot, res.q_ref[i]).T @ rot(plant, res.q[i])
    angle = math.acos(min(1.0, (np.trace(rel) - 1.0) / 2.0))
    assert res.orientation_error[i] == pytest.approx(angle, rel=1e-6)


@pytest.mark.parametrize("name", ["irb1600_circle", "irb1600_circle_6dof"])
def test_shipped_thesis_scenarios_hold_planned_cycle_time(name: str) -> None:
    # Closed loop on the scenario's true robot (+10 % mass, +20 % friction): the steady
    # cycle takes the planned time to 1 % (before the schedule hold: +6.6 % and −8.6 %),
    # so simulated and planned energies compare at equal cycle time.
    from pathlib import Path

    import joulepath
    from joulepath.scenario import build, load_scenario
    from joulepath.scenario.runner import comparison_problem, simulate_solution

    folder = Path(joulepath.__file__).parent / "scenarios"
    sc = load_scenario(folder / f"{name}.yaml")
    built = build(sc.model_copy(update={"grid": 200}), folder)
    problem, ind = comparison_problem(built)
    out = simulate_solution(problem, ind, sc)
    assert out["status"] == "completed", out["reason"]
    assert out["cycle_time_s"] == pytest.approx(ind.cycle_time, rel=0.01)
    assert out["energy_vs_plan_pct"] is not None


def test_runner_prices_closed_loop_with_the_scenario_energy_model() -> None:
    # The same industrial law, closed loop, priced with brake resistors and with a shared
    # DC bus: a brake resistor burns every joint's braking power, so it costs more; the
    # runner used to price both with a default DC-bus model (equal figures).
    from pathlib import Path

    import joulepath
    from joulepath.scenario import build, load_scenario
    from joulepath.scenario.runner import comparison_problem, simulate_solution

    folder = Path(joulepath.__file__).parent / "scenarios"
    base = load_scenario(folder / "irb1600_circle.yaml")
    energy = {}
    for mode in ("brake_resistor", "dc_bus"):
        sc = base.model_copy(update={
            "grid": 150, "energy_model": "electrical", "boundary": "rest",
            "industrial": base.industrial.model_copy(update={"speed": 0.6}),
            "electrical": base.electrical.model_copy(update={"regeneration": mode})})
        problem, ind = comparison_problem(build(sc, folder))
        out = simulate_solution(problem, ind, sc)
        assert out["status"] == "completed", out["reason"]
        energy[mode] = out["energy_J"]
    assert energy["brake_resistor"] > energy["dc_bus"] * 1.001


def test_torque_lag_step_response_is_first_order() -> None:
    # A frictionless turntable under a torque step through a first-order current loop:
    # τ(t) = τ_c (1 − e^{−t/T}), so ω(t) = τ_c/I (t − T (1 − e^{−t/T})), exactly at the
    # period ends (the lag hands the plant each period's exact impulse).
    from joulepath.simulation import TorqueLag

    inertia, tau_c, f = 0.8, 5.0, 20.0
    robot = turntable(inertia, NoFriction())
    ts = robot.sample_time
    plant = Plant(robot, ts, 1)
    lag = TorqueLag(f, ts, np.zeros(1))
    tc = 1.0 / (2.0 * math.pi * f)
    q, v = np.zeros(1), np.zeros(1)
    worst = 0.0
    for k in range(1, 60):
        q, v, _ = plant.advance(q, v, lag.step(np.array([tau_c])))
        t = k * ts
        exact = tau_c / inertia * (t - tc * (1.0 - math.exp(-t / tc)))
        worst = max(worst, abs(v[0] - exact) / exact)
    assert worst < 1e-9
    assert lag.tau[0] == pytest.approx(tau_c * (1.0 - math.exp(-59 * ts / tc)), rel=1e-12)
    with pytest.raises(InvalidInput, match="drive_bandwidth"):
        TorqueLag(0.0, ts, np.zeros(1))


@pytest.mark.needs_tune
def test_tune_finds_gains_the_simulator_reproduces(irb3: Robot) -> None:
    # CMA-ES over per-joint Kp, Kd on the mismatched plant; the reported figures of the
    # tuned gains are reproduced by an independent simulation with those gains, the gains
    # respect the Routh bound, and they load back through the scenario's simulation section.
    from joulepath.scenario.load import parse_scenario
    from joulepath.scenario.runner import controller_config
    from joulepath.simulation.tune import tune

    jp = JointPath.from_waypoints([[0.0, 0.3, 0.2], [0.4, 0.5, 0.0]], n=80)
    problem = Problem.from_path(irb3, jp, cycle_time=CycleTime.fixed(1.5), min_speed=0.0)
    sol = industrial.solve(problem)
    ref = path_reference(problem, sol)
    plant = perturbed_robot(irb3, mass_scale=1.1, friction_scale=1.2)
    res = tune({"industrial": (ref, sol.energy)}, irb3, plant, evals=8, mass_scale=1.1,
               friction_scale=1.2)
    assert len(res.trials) >= 9 and res.best.cost <= res.default.cost
    # The stability constraint: the chosen gains × 2 still run (default min_margin = 2).
    assert res.best is res.default or res.margin_tuned >= 2.0
    assert np.all(res.ki < res.kp * res.kd)
    again = simulate(ref, irb3, plant=plant, substeps=1, controller=ControllerConfig(
        kp=res.kp.tolist(), kd=res.kd.tolist(), ki=res.ki.tolist()))
    assert again.path_error_rms == pytest.approx(res.best.path_error_rms, rel=1e-12)
    assert set(res.corners) == {f"mass x{m:.2f}, friction x{f:.2f}"
                                for m in (0.99, 1.21) for f in (0.96, 1.44)}
    raw = {"robot": {"builtin": "irb1600", "simplified": True},
           "path": {"segments": [{"line": {"start": [0.6, 0, 0.1], "end": [0.7, 0, 0.1]}}]},
           **res.gains_yaml(irb3.joint_names)}
    raw.pop("joints")
    ctrl = controller_config(parse_scenario(raw))
    kp, kd, ki = ctrl.pid_gains(3)
    np.testing.assert_allclose(kp, res.kp)
    np.testing.assert_allclose(ki, res.ki)


def test_friction_eval_asks_the_models() -> None:
    """Levels and slopes of the implicit step, against the laws written out here."""
    from joulepath.friction import AsymmetricPolynomial, LowSpeedPenalty, Scaled, friction_from_dict
    from joulepath.simulation import FrictionEval

    fc, fs, vs, fv = 2.0, 3.0, 0.1, 0.5
    models = [Scaled(LowSpeedPenalty(Stribeck(fc, fs, vs, fv), 0.05, 1.0), 2.0),
              AsymmetricPolynomial([1.0, 0.4, 0.1], [-1.5, 0.3]),
              CoulombViscous(fc, fv), NoFriction()]
    ev = FrictionEval(models)
    qd = np.array([0.08, -0.3, -0.2, 0.4])
    lp, ln, k = ev.levels(qd)
    lsp = fc + (fs - fc) * np.exp(-((0.08 / vs) ** 2)) + np.exp(-((0.08 / 0.05) ** 2))
    assert lp[0] == pytest.approx(2.0 * lsp, rel=1e-13)
    assert ln[0] == pytest.approx(2.0 * (fs + 1.0), rel=1e-13)  # breakaway, other way
    assert (lp[1], ln[1]) == pytest.approx((1.0, 1.5 + 0.3 * 0.3))  # -(n0 + n1 v)
    assert (lp[2], ln[2], lp[3], ln[3]) == (fc, fc, 0.0, 0.0)
    assert k.tolist() == [2.0 * fv, 0.0, fv, 0.0]
    tau = ev.torque(qd)
    assert tau[0] == pytest.approx(2.0 * (lsp * 0.08 / abs(0.08) + fv * 0.08), rel=1e-13)
    assert tau[2] == pytest.approx(-fc - 0.2 * fv, rel=1e-15)
    # A scaled model survives its file form.
    again = friction_from_dict(models[0].to_dict())
    assert np.allclose(again.torque(qd), models[0].torque(qd), rtol=0, atol=0)


def test_cli_simulate_switches_the_section_on_without_a_file(tmp_path: Path) -> None:
    """`simulate` on a file without a simulation section: closed-loop figures, no temp YAML."""
    import json

    from typer.testing import CliRunner

    from joulepath.cli import app

    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        "name: override\nrobot: {builtin: irb1600, simplified: true}\n"
        "path: {segments: [{circle: {center: [0.60, 0.0, 0.13], radius: 0.15, "
        "start: [0.75, 0.0, 0.13]}}]}\n"
        "grid: 40\nmethods: [industrial]\ncertificate: {enabled: false}\n"
        "pareto: {enabled: false}\n")
    res = CliRunner().invoke(app, ["--quiet", "simulate", str(scenario), "--out",
                                   str(tmp_path / "o"), "--json", "--no-report"])
    assert res.exit_code == 0, res.output
    sim = json.loads(res.stdout[res.stdout.index("{"):])["simulation"]["industrial"]
    # The plant is the planning model: the closed loop draws the planned energy.
    assert sim["completed"] and abs(sim["energy_vs_plan_pct"]) < 0.5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o", "s.yaml"]
