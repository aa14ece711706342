"""Exports (CSV, ROS JointTrajectory YAML, RAPID) and the independent limit re-check."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from joulepath.errors import InvalidInput, JoulepathError, LimitViolation
from joulepath.report.export import (
    _ros_times,
    csv_header,
    rapid_plan,
    read_csv,
    write_csv,
    write_exports,
    write_rapid,
    write_ros_yaml,
)
from joulepath.report.recheck import recheck, require_within_limits
from joulepath.robot.robot import Robot
from joulepath.run import RunResult
from joulepath.trajectory import Trajectory, sample_trajectory


@pytest.fixture(scope="module")
def result(example_run: RunResult) -> RunResult:
    return example_run


@pytest.fixture(scope="module")
def traj(result: RunResult) -> Trajectory:
    tr = result.methods["energy_optimal"].trajectory
    assert tr is not None
    return tr


def _limited(robot: Robot, **changes: np.ndarray) -> Robot:
    return dataclasses.replace(robot, limits=dataclasses.replace(robot.limits, **changes))


def _writers(traj: Trajectory, robot: Robot, folder: Path) -> dict[str, tuple[object, Path]]:
    return {
        "csv": (lambda: write_csv(traj, robot, folder / "t.csv"), folder / "t.csv"),
        "ros": (lambda: write_ros_yaml(traj, robot, folder / "t.yaml"), folder / "t.yaml"),
        "rapid": (lambda: write_rapid(traj, robot, folder / "t.mod"), folder / "t.mod"),
    }


# ---------------------------------------------------------------------------- recheck
def test_every_planned_trajectory_passes_the_recheck(result: RunResult) -> None:
    runs = [(n, r) for n, r in result.methods.items() if r.trajectory is not None]
    assert {"industrial", "fourier", "energy_optimal"} <= {n for n, _ in runs}
    for name, run in runs:
        assert run.trajectory is not None
        assert recheck(run.trajectory, result.robot) == [], name


def test_recheck_catches_torques_above_lowered_limits(result: RunResult, traj: Trajectory) -> None:
    robot = result.robot
    peak = np.max(np.abs(traj.tau), axis=0)
    weak = _limited(robot, tau_max=np.where(np.arange(robot.dof) == 1, 0.8 * peak,
                                            robot.limits.tau_max))
    found = recheck(traj, weak)
    assert len(found) == 1
    assert "torque" in found[0] and robot.joint_names[1] in found[0]


def test_recheck_recomputes_torques_instead_of_trusting_the_stored_ones(
        result: RunResult, traj: Trajectory) -> None:
    robot = result.robot
    weak = _limited(robot, tau_max=0.5 * np.max(np.abs(traj.tau), axis=0))
    fake = dataclasses.replace(traj, tau=np.zeros_like(traj.tau))  # claims zero torque
    found = recheck(fake, weak)
    assert sum("torque of" in f and "stored" not in f for f in found) == robot.dof
    assert any(f.startswith("stored torque") for f in found)
    # a stored τ that disagrees with RNEA + friction, limits otherwise fine
    with pytest.raises(InvalidInput, match="RNEA"):
        require_within_limits(fake, robot)


@pytest.mark.parametrize("kind", ["position", "velocity", "acceleration"])
def test_recheck_catches_each_kinematic_limit(result: RunResult, traj: Trajectory,
                                               kind: str) -> None:
    robot, lim = result.robot, result.robot.limits
    if kind == "position":
        weak = _limited(robot, q_max=np.where(np.arange(robot.dof) == 2,
                                              np.max(traj.q[:, 2]) - 0.01, lim.q_max))
    elif kind == "velocity":
        weak = _limited(robot, qd_max=0.9 * np.max(np.abs(traj.qd), axis=0))
    else:
        weak = _limited(robot, qdd_max=0.9 * np.max(np.abs(traj.qdd), axis=0))
    found = recheck(traj, weak)
    assert found and all(f.startswith(kind) for f in found)


def test_recheck_catches_velocities_that_do_not_match_the_positions(
        result: RunResult, traj: Trajectory) -> None:
    qd = traj.qd.copy()
    qd[100:, 0] += 0.1  # rad/s, far inside the limit, but not what q does
    found = recheck(dataclasses.replace(traj, qd=qd), result.robot)
    assert any(f.startswith("stored velocity of 'joint_1'") for f in found)


def test_recheck_tolerance_is_small(result: RunResult, traj: Trajectory) -> None:
    # 1 % above the limit is a violation; at the limit exactly it is not
    robot = result.robot
    peak = np.max(np.abs(traj.qd), axis=0)
    assert recheck(traj, _limited(robot, qd_max=peak)) == []
    assert len(recheck(traj, _limited(robot, qd_max=peak / 1.01))) == robot.dof


def test_recheck_rejects_malformed_trajectories(result: RunResult, traj: Trajectory) -> None:
    q = traj.q.copy()
    q[5, 0] = np.nan
    with pytest.raises(InvalidInput, match="finite"):
        recheck(dataclasses.replace(traj, q=q), result.robot)
    t = traj.t.copy()
    t[3] = t[2]
    with pytest.raises(InvalidInput, match="increasing"):
        recheck(dataclasses.replace(traj, t=t), result.robot)
    with pytest.raises(InvalidInput, match="shape"):
        recheck(dataclasses.replace(traj, qd=traj.qd[:, :2]), result.robot)


@pytest.mark.parametrize("kind", ["csv", "ros", "rapid"])
def test_export_writes_nothing_when_the_recheck_fails(result: RunResult, traj: Trajectory,
                                                       tmp_path: Path, kind: str) -> None:
    weak = _limited(result.robot, tau_max=0.5 * np.max(np.abs(traj.tau), axis=0))
    write, target = _writers(traj, weak, tmp_path)[kind]
    with pytest.raises(LimitViolation) as info:
        write()  # type: ignore[operator]
    assert isinstance(info.value, JoulepathError)
    assert info.value.quantity == "torque"
    assert len(info.value.violations) == result.robot.dof  # type: ignore[attr-defined]
    assert list(tmp_path.iterdir()) == []  # neither the file nor a temporary one


def test_failed_export_leaves_an_existing_file_alone(result: RunResult, traj: Trajectory,
                                                     tmp_path: Path) -> None:
    path = write_csv(traj, result.robot, tmp_path / "t.csv")
    before = path.read_bytes()
    weak = _limited(result.robot, qd_max=0.5 * np.max(np.abs(traj.qd), axis=0))
    with pytest.raises(LimitViolation):
        write_csv(traj, weak, path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]


# ---------------------------------------------------------------------------- CSV
def test_csv_header_and_round_trip(result: RunResult, traj: Trajectory, tmp_path: Path) -> None:
    path = write_csv(traj, result.robot, tmp_path / "traj.csv")
    first = path.read_text().splitlines()[0]
    assert first == "t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3,tau1,tau2,tau3,power_W"
    assert first.split(",") == csv_header(3)
    back = read_csv(path)
    assert back["t"].shape == traj.t.shape
    for key in ("t", "q", "qd", "qdd", "tau"):
        np.testing.assert_allclose(back[key], getattr(traj, key), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(back["power_W"], traj.power.sum(axis=1), rtol=1e-10, atol=1e-12)
    steps = np.diff(back["t"])
    np.testing.assert_allclose(steps[:-1], result.robot.sample_time, rtol=1e-9)
    assert 0 < steps[-1] <= result.robot.sample_time * (1 + 1e-9)
    assert back["t"][-1] == pytest.approx(traj.duration, rel=1e-12)


def test_csv_requires_the_controller_rate(result: RunResult, tmp_path: Path) -> None:
    run = result.methods["fourier"]
    assert run.solution.profile is not None
    slow = sample_trajectory(result.problem.dynamics, run.solution.profile, dt=0.01)
    with pytest.raises(InvalidInput, match="controller sample time"):
        write_csv(slow, result.robot, tmp_path / "slow.csv")
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------- ROS
def test_ros_yaml_is_a_joint_trajectory(result: RunResult, traj: Trajectory,
                                        tmp_path: Path) -> None:
    path = write_ros_yaml(traj, result.robot, tmp_path / "traj.yaml", comment="a\nb")
    # libyaml's safe loader where PyYAML has it (the same YAML, parsed ~10x faster)
    msg = yaml.load(path.read_text(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    assert set(msg) == {"header", "joint_names", "points"}
    assert msg["header"]["stamp"] == {"sec": 0, "nanosec": 0}
    assert msg["joint_names"] == result.robot.joint_names
    points = msg["points"]
    assert len(points) == traj.t.shape[0]
    t = np.array([p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"]
                  for p in points])
    assert np.all(np.diff(t) > 0)
    assert all(0 <= p["time_from_start"]["nanosec"] < 10**9 for p in points)
    np.testing.assert_allclose(t, traj.t, atol=1e-9)
    for key, attr in (("positions", "q"), ("velocities", "qd"), ("accelerations", "qdd"),
                      ("effort", "tau")):
        np.testing.assert_allclose([p[key] for p in points], getattr(traj, attr), rtol=1e-10,
                                   atol=1e-12)


def test_ros_times_stay_strictly_increasing_for_a_sub_nanosecond_last_step() -> None:
    t = np.array([0.0, 0.004, 0.008, 0.0080000002])  # the end 0.2 ns after a sample
    idx, ns = _ros_times(t)
    assert idx.tolist() == [0, 1, 3]  # the end state is kept, its neighbour dropped
    assert ns.tolist() == [0, 4_000_000, 8_000_000]
    idx, ns = _ros_times(np.array([0.0, 1.0000000001, 1.0000000002, 2.5]))
    assert idx.tolist() == [0, 1, 3] and np.all(np.diff(ns) > 0)


# ---------------------------------------------------------------------------- RAPID
_TARGET = re.compile(r"CONST jointtarget (jp\d+):=\[\[([^\]]*)\],\[([^\]]*)\]\];")
_SPEED = re.compile(r"CONST speeddata (sp\d+):=\[([^\]]*)\];")
_MOVE = re.compile(r"^\s*MoveAbsJ (jp\d+), (\w+)( \\T:=[\d.]+)?, (\w+), (\w+);", re.M)


def test_rapid_module_targets_speeds_and_moves(result: RunResult, traj: Trajectory,
                                               tmp_path: Path) -> None:
    robot = result.robot
    path = write_rapid(traj, robot, tmp_path / "path.mod", module="Jp Circle!", zone="z1")
    text = path.read_text()
    plan = rapid_plan(traj, robot, zone="z1")
    k = plan.indices.shape[0]
    assert text.startswith("MODULE Jp_Circle\n") and text.rstrip().endswith("ENDMODULE")
    moves = _MOVE.findall(text)
    assert len(moves) == k
    targets = {name: [float(v) for v in robax.split(",")] for name, robax, _ in
               _TARGET.findall(text)}
    assert len(targets) == k
    deg = np.array([targets[f"jp{n}"] for n in range(k)])
    assert deg.shape == (k, 6)
    np.testing.assert_allclose(deg[:, :3], np.degrees(traj.q[plan.indices]), atol=6e-6)
    np.testing.assert_array_equal(deg[:, 3:], 0.0)  # the simplified robot's locked axes
    speeds = {name: [float(v) for v in vals.split(",")] for name, vals in _SPEED.findall(text)}
    assert len(speeds) == k - 1
    # first move: approach at v100/fine; then one speeddata per segment, fine at the end
    assert moves[0][:2] == ("jp0", "v100") and moves[0][3] == "fine"
    assert [m[0] for m in moves] == [f"jp{n}" for n in range(k)]
    assert [m[1] for m in moves[1:]] == [f"sp{n}" for n in range(1, k)]
    assert all(m[3] == "z1" for m in moves[1:-1]) and moves[-1][3] == "fine"
    assert all(m[4] == "tool0" for m in moves)
    v_file = np.array([speeds[f"sp{n}"][0] for n in range(1, k)])
    np.testing.assert_allclose(v_file, plan.v_tcp, rtol=1e-6, atol=1e-3)
    # the header says how far it deviates, with the plan's numbers
    assert "DEVIATES FROM THE PLANNED OPTIMUM" in text
    assert f"deviate up to {1e3 * plan.max_time_dev:.2f} ms" in text
    assert f"up to\n    !   {1e3 * plan.max_path_dev:.3f} mm" in text
    assert [e.model for e in plan.estimates] == ["zone", "blended"]
    for est in plan.estimates:
        assert f"energy {est.energy:.3f} J vs {plan.energy_plan:.3f} J planned" in text
        assert f"cycle time {est.cycle_time:.4f} s" in text
    text.encode("ascii")  # RAPID source stays ASCII
    assert all(len(line) <= 100 or line.lstrip().startswith(("!", "CONST"))
               for line in text.splitlines())


@pytest.mark.parametrize("method", ["fourier", "energy_optimal"])
def test_rapid_segment_timing_matches_the_plan(result: RunResult, method: str) -> None:
    traj = result.methods[method].trajectory
    assert traj is not None
    plan = rapid_plan(traj, result.robot)
    assert plan.tolerances_met
    assert plan.indices[0] == 0 and plan.indices[-1] == traj.t.shape[0] - 1
    assert plan.max_time_dev <= plan.time_tol and plan.max_path_dev <= plan.path_tol
    assert np.sum(np.diff(plan.times)) == pytest.approx(traj.duration, rel=1e-12)
    assert np.all(plan.v_tcp > 0)
    for est in plan.estimates:
        assert est.cycle_time == pytest.approx(traj.duration, rel=0.05)
        assert est.energy == pytest.approx(plan.energy_plan, rel=0.05)
    if method == "fourier":  # a smooth law: RAPID's piecewise speeds barely change it
        for est in plan.estimates:
            assert est.findings == []
            assert est.energy == pytest.approx(plan.energy_plan, rel=1e-3)
            assert est.time_dev < 2 * plan.time_tol


def test_rapid_plan_of_constant_speed_is_exact(result: RunResult) -> None:
    # industrial: 100 mm/s TCP; constant speed needs no time splits and no speed changes
    tr = result.methods["industrial"].trajectory
    assert tr is not None
    plan = rapid_plan(tr, result.robot)
    assert plan.max_time_dev < 1e-9
    np.testing.assert_allclose(plan.v_tcp, 100.0, rtol=2e-3)
    for est in plan.estimates:
        assert est.cycle_time == pytest.approx(tr.duration, rel=1e-9)
        assert est.time_dev < 1e-6
        assert est.energy == pytest.approx(plan.energy_plan, rel=1e-5)
        assert est.findings == []


def test_rapid_time_argument_and_bad_options(result: RunResult, traj: Trajectory,
                                             tmp_path: Path) -> None:
    text = write_rapid(traj, result.robot, tmp_path / "a.mod", use_time_argument=True).read_text()
    durations = [float(m[2].split(":=")[1]) for m in _MOVE.findall(text)[1:]]
    plan = rapid_plan(traj, result.robot)
    np.testing.assert_allclose(durations, np.diff(plan.times), atol=6e-5)
    with pytest.raises(InvalidInput, match="zone"):
        write_rapid(traj, result.robot, tmp_path / "b.mod", zone="z7")
    with pytest.raises(InvalidInput, match="tool"):
        write_rapid(traj, result.robot, tmp_path / "c.mod", tool="my tool")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.mod"]


def test_write_exports_writes_every_method(result: RunResult, tmp_path: Path) -> None:
    files = write_exports(result, tmp_path)
    with_traj = [n for n, r in result.methods.items() if r.trajectory is not None]
    assert len(files) == 3 * len(with_traj)
    for path in files.values():
        assert path.parent == tmp_path / "trajectories" and path.stat().st_size > 0
    assert (tmp_path / "trajectories" / "fourier.csv").exists()


def test_rapid_ramps_from_and_to_rest_are_left_to_the_controller(result: RunResult) -> None:
    from joulepath.timelaw.methods import industrial
    from joulepath.timelaw.problem import Problem

    problem = Problem.from_path(result.robot, result.joint_path, boundary="rest")
    sol = industrial.solve(problem, speed=0.2)
    assert sol.ok and sol.profile is not None
    tr = sample_trajectory(problem.dynamics, sol.profile)
    plan = rapid_plan(tr, result.robot)
    ramps = plan.ramp_segments
    assert ramps[0] and ramps[-1] and not ramps[ramps.shape[0] // 2]
    # a ramp segment is programmed at the speed at its fast end, not at its mean speed
    mean = 1e3 * np.diff(tr.s[plan.indices]) / np.diff(plan.times)  # s is TCP arc length
    assert np.all(plan.v_tcp[ramps] >= mean[ramps] * (1 - 1e-6))
    assert plan.v_tcp[0] > 1.5 * mean[0] and plan.v_tcp[-1] > 1.5 * mean[-1]
    assert np.max(plan.v_tcp[ramps]) == pytest.approx(200.0, rel=1e-2)
    assert np.all(plan.v_tcp[ramps] <= 200.0 * (1 + 1e-2))
    np.testing.assert_allclose(plan.v_tcp[~ramps], 200.0, rtol=2e-3)
    assert np.sum(ramps) <= 4  # the ramps are not cut into many short moves
    for est in plan.estimates:
        assert est.findings == []
        assert est.cycle_time == pytest.approx(tr.duration, rel=1e-3)
        assert est.energy == pytest.approx(plan.energy_plan, rel=1e-3)


def test_a_resting_joint_may_hold_any_static_friction_but_no_more(result: RunResult) -> None:
    """At a stop q̇ is round-off (1e-33 rad/s with ṡ = 1e-17 m/s after a rest end), so the
    Coulomb friction there is static: the stored torque may lie anywhere between the
    friction law's values at ±QD_REST (its sign was the CPU's rounding), not beyond.
    Oracle: Pinocchio's RNEA at rest plus the Coulomb levels f_c of the robot's
    Coulomb + viscous laws (the thesis model's)."""
    import pinocchio as pin

    from joulepath.report.recheck import QD_REST, findings

    robot = result.robot
    q = np.asarray(robot.limits.q_min + robot.limits.q_max, dtype=float) / 2.0
    m = 5
    qs = np.tile(q, (m, 1))
    qd = np.where(np.arange(m)[:, None] % 2 == 0, 1e-33, -1e-33) * np.ones((m, robot.dof))
    zeros = np.zeros((m, robot.dof))
    g = pin.rnea(robot.model, robot.model.createData(), q, np.zeros(robot.dof),
                 np.zeros(robot.dof))
    f_c = np.array([f.fc for f in robot.friction])  # type: ignore[attr-defined]
    assert np.all(f_c > 0) and QD_REST < 1e-9

    def at_rest(tau: np.ndarray) -> Trajectory:
        return Trajectory(t=np.linspace(0.0, 0.04, m), s=np.zeros(m), sd=np.full(m, 1e-17),
                          sdd=np.zeros(m), q=qs, qd=qd, qdd=zeros, tau=tau,
                          power=zeros)

    # +F_c, −F_c or none on alternate joints: every one is static friction at rest
    sign = np.array([(-1.0) ** j * (j % 3 != 2) for j in range(robot.dof)])
    held = at_rest(np.tile(g + 0.99 * sign * f_c, (m, 1)))
    assert [f for f in findings(held, robot) if f.quantity == "stored torque"] == []
    # 1.5 F_c away from RNEA at rest is more than any static friction: still caught
    off = at_rest(np.tile(g + 1.5 * f_c * (np.arange(robot.dof) == 1), (m, 1)))
    bad = [f for f in findings(off, robot) if f.quantity == "stored torque"]
    assert [f.joint for f in bad] == [robot.joint_names[1]]
