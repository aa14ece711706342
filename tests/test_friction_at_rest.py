"""Friction at rest, defined once (joulepath.friction.at_rest), against closed forms.

Oracles: the Coulomb + viscous closed form for the helper; Pinocchio's RNEA and the
drive's R i² for the holding loss of a joint that does not move; the trapezoid rule on
the sampled trajectory for the energy by a second route.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from joulepath.energy import Absolute, Electrical, profile_energy
from joulepath.friction import CoulombViscous
from joulepath.friction.at_rest import (
    REST_TOL,
    friction_direction,
    path_friction,
    stationary,
    trajectory_friction,
)
from joulepath.profile import Profile
from joulepath.scenario.load import build, load_scenario
from joulepath.timelaw import Problem
from joulepath.trajectory import sample_trajectory

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


class _Arm:
    """Two joints with Coulomb + viscous friction (F_c = 3, 5 N·m; F_v = 0.5, 2 N·m·s)."""

    friction = (CoulombViscous(3.0, 0.5), CoulombViscous(5.0, 2.0))

    def friction_torque(self, qd: np.ndarray) -> np.ndarray:
        qd = np.asarray(qd, dtype=float)
        out = np.empty_like(qd)
        for j, f in enumerate(self.friction):
            out[..., j] = f.torque(qd[..., j])
        return out


def test_helper_closed_form() -> None:
    arm = _Arm()
    rng = np.random.default_rng(3)
    noise = 1e-14 * rng.standard_normal(200)  # IK rounding noise of a locked joint
    dq = np.column_stack([noise, np.full(200, -0.8)])
    ddq = np.column_stack([1e-13 * rng.standard_normal(200), np.zeros(200)])
    sd = np.linspace(0.0, 0.5, 200)
    tau = path_friction(arm, dq, ddq, sd)
    np.testing.assert_array_equal(tau[:, 0], 0.0)  # holds within stiction: no ±F_c
    moving = sd > 0
    np.testing.assert_allclose(tau[moving, 1], -(5.0 + 2.0 * 0.8 * sd[moving]), rtol=1e-12)
    # ṡ = 0: the one-sided limit, direction q' + side h q'' (breakaway level F_c).
    rest = path_friction(arm, np.array([[0.0, 0.0]]), np.array([[2.0, -1.0]]), np.zeros(1),
                         side=+1, h=1e-8)
    np.testing.assert_allclose(rest, [[3.0, -5.0]], rtol=1e-9)
    back = path_friction(arm, np.array([[0.0, 0.0]]), np.array([[2.0, -1.0]]), np.zeros(1),
                         side=-1, h=1e-8)
    np.testing.assert_allclose(back, [[-3.0, 5.0]], rtol=1e-9)
    assert stationary(np.array([REST_TOL, 2 * REST_TOL])).tolist() == [True, False]
    np.testing.assert_array_equal(friction_direction(dq[:3], ddq[:3], +1, 1e-8)[:, 0], 0.0)
    # From the trajectory alone (q̇ and ṡ): the same rule.
    sdd = np.full(200, 0.3)
    qdd = dq * sdd[:, None] + ddq * (sd**2)[:, None]
    from_traj = trajectory_friction(arm, dq * sd[:, None], qdd, sd, sdd)
    np.testing.assert_array_equal(from_traj[moving, 0], 0.0)
    np.testing.assert_allclose(from_traj[moving, 1], tau[moving, 1], rtol=1e-12)


@pytest.fixture(scope="module")
def six_dof() -> Problem:
    """The 6-DOF thesis circle (tool pointing down): joint 4 does not move (|q'| ~ 1e-14)."""
    sc = load_scenario(SCENARIOS / "irb1600_circle_6dof.yaml").model_copy(update={"grid": 120})
    built = build(sc, SCENARIOS)
    return Problem.from_path(built.robot, built.joint_path, boundary="cyclic", min_speed=0.01,
                             energy_model=Electrical("brake_resistor"))


def test_six_dof_joint_at_rest_has_no_phantom_friction(six_dof: Problem) -> None:
    jp = six_dof.path
    still = np.all(stationary(jp.dq, jp.ddq), axis=0)
    assert still.tolist() == [False, False, False, True, False, False]
    # IK leaves noise in q4 (< 1e-12 rad over the path); the joint path holds the joint
    # (friction.at_rest.resting_joints): q', q'' exactly 0, no sign to take friction from
    assert np.ptp(jp.q[:, 3]) < 1e-12
    assert np.all(jp.dq[:, 3] == 0.0) and np.all(jp.ddq[:, 3] == 0.0)
    # A smooth cyclic time law with T = 9.4 s: ṡ = v (1 + 0.3 cos 2πs/L).
    s = jp.s
    shape = 1.0 + 0.3 * np.cos(2 * np.pi * s / s[-1])
    profile = Profile(s, shape**2)
    profile = Profile(s, shape**2 * (profile.cycle_time / 9.4) ** 2)
    robot = six_dof.robot
    traj = sample_trajectory(six_dof.dynamics, profile)
    rigid = np.array([robot.rnea(q, v, a) for q, v, a in zip(traj.q, traj.qd, traj.qdd,
                                                              strict=True)])
    friction = traj.tau - rigid
    np.testing.assert_array_equal(friction[:, 3], 0.0)  # no ±F_c flips at |q̇| ≈ 1e-14
    flips = np.count_nonzero(np.diff(np.sign(friction), axis=0), axis=0)
    assert flips[3] == 0 and np.all(flips[[0, 1, 2, 4, 5]] <= 4)  # one reversal or so each
    # Joint 4 is charged exactly its holding loss: ∫ (R (τ/(k_t n))² + P0) dt, τ = RNEA
    # (~5e-7 J here: the tool's centre of mass is on axis 4; phantom ±F_c charged 3.1 J).
    assert robot.drives is not None
    d = robot.drives[3]
    hold = d.resistance * (rigid[:, 3] / (d.torque_constant * d.gear_ratio)) ** 2 + d.constant_loss
    oracle = float(np.sum(0.5 * np.diff(traj.t) * (hold[1:] + hold[:-1])))
    planned = profile_energy(six_dof.dynamics, profile, six_dof.energy_model).per_joint[3]
    assert planned == pytest.approx(oracle, rel=2e-3, abs=1e-9)
    # Energy by two routes (grid quadrature vs the sampled trajectory) agrees.
    absolute = profile_energy(six_dof.dynamics, profile, Absolute()).total
    sampled = np.sum(np.abs(traj.power), axis=1)
    by_samples = float(np.sum(0.5 * np.diff(traj.t) * (sampled[1:] + sampled[:-1])))
    assert absolute == pytest.approx(by_samples, rel=5e-3)


# ------------------------------------------------------- a URDF that rounds its angles
def _ur5(tmp_path: Path, half_pi: str) -> object:
    import warnings

    from helpers import UR5_SIDECAR, ur5_like_urdf
    from joulepath.robot import Robot

    folder = tmp_path / half_pi
    folder.mkdir()
    (folder / "arm.urdf").write_text(ur5_like_urdf().replace("1.5707963267948966", half_pi))
    (folder / "arm.yaml").write_text(UR5_SIDECAR)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Robot.from_urdf(folder / "arm.urdf", tcp_frame="tool0",
                               sidecar=folder / "arm.yaml")


def _vertical_line(robot: object) -> object:
    from helpers import UR5_Q0
    from joulepath.joint_path import JointPath
    from joulepath.path import ConstantOrientation, Line

    pose = robot.fk(UR5_Q0)  # type: ignore[attr-defined]
    c = pose[:3, 3]
    line = Line(start=tuple(c), end=tuple(c + [0.0, 0.0, 0.25]),
                orientation=ConstantOrientation(pose[:3, :3]))
    return JointPath.from_cartesian(robot, line, 200, q_seed=UR5_Q0)  # type: ignore[arg-type]


def test_rounded_urdf_joints_below_resolution_get_no_friction(tmp_path: Path) -> None:
    """π/2 written as 1.5708 in a UR5-like URDF: on a vertical line at constant
    orientation the pan and wrist joints "move" ~1e-6 rad (the exact URDF: 1e-15) while
    joint 3 turns 0.67 rad. They rest: q' = q'' = 0, no friction in the exported torque
    (the torque is RNEA alone, by Pinocchio), and the energy is the exact URDF's."""
    import pinocchio as pin

    from helpers import UR5_Q0

    rounded, exact = _ur5(tmp_path, "1.5708"), _ur5(tmp_path, "1.5707963267948966")
    jp_r, jp_e = _vertical_line(rounded), _vertical_line(exact)
    # The case this tests: IK of the rounded arm at the line's two ends (point by point,
    # outside the joint path) differs by 1e-8..1e-5 rad in joints that the exact arm
    # holds to 1e-12: a drift far above IK noise, far below any joint's real motion.
    line = jp_r.cartesian  # type: ignore[attr-defined]
    ends = []
    for x in (0.0, line.length):
        target = np.eye(4)
        target[:3, :3] = line.rotation([x])[0]
        target[:3, 3] = line.position([x])[0]
        ends.append(rounded.ik(target, seed=UR5_Q0))  # type: ignore[attr-defined]
    drift = np.abs(ends[1] - ends[0])
    drifting = np.ptp(jp_e.q, axis=0) < 1e-12  # type: ignore[attr-defined]
    assert drifting.sum() >= 2 and np.all(drift[drifting] > 1e-8)
    assert np.all(drift[drifting] < 1e-5)
    still = (np.all(jp_r.dq == 0.0, axis=0)  # type: ignore[attr-defined]
             & np.all(jp_r.ddq == 0.0, axis=0))  # type: ignore[attr-defined]
    assert np.all(still[drifting]) and not np.any(still[~drifting])
    profiles = []
    for robot, jp in ((rounded, jp_r), (exact, jp_e)):
        problem = Problem.from_path(robot, jp, boundary="rest")  # type: ignore[arg-type]
        s = problem.s
        shape = np.sin(np.pi * s / s[-1]) ** 0.5
        shape[[0, -1]] = 0.0  # at rest at both ends
        prof = Profile(s, 0.1**2 * shape)
        traj = sample_trajectory(problem.dynamics, prof)
        model = robot.model  # type: ignore[attr-defined]
        data = model.createData()
        rigid = np.array([pin.rnea(model, data, q, v, a)
                          for q, v, a in zip(traj.q, traj.qd, traj.qdd, strict=True)])
        friction = traj.tau - rigid
        if robot is rounded:
            assert np.all(np.abs(friction[:, drifting]) < 1e-9)  # no ±f_c, no flips
        profiles.append(profile_energy(problem.dynamics, prof, Absolute()).total)
    assert profiles[0] == pytest.approx(profiles[1], rel=1e-4)


def test_first_and_last_sample_of_a_rest_to_rest_law_agree(tmp_path: Path) -> None:
    """At both rest ends ṡ = 0 exactly (not the last interval's round-off), so the
    exported friction is the same there: none, the state's q̇ = 0."""
    robot = _ur5(tmp_path, "1.5707963267948966")
    jp = _vertical_line(robot)
    problem = Problem.from_path(robot, jp, boundary="rest")  # type: ignore[arg-type]
    s = problem.s
    shape = np.sin(np.pi * s / s[-1]) ** 0.5
    shape[[0, -1]] = 0.0  # at rest at both ends
    traj = sample_trajectory(problem.dynamics, Profile(s, 0.1**2 * shape))
    assert traj.sd[0] == 0.0 and traj.sd[-1] == 0.0
    assert np.all(traj.qd[[0, -1]] == 0.0)
    moving = np.ptp(jp.q, axis=0) > 1e-2  # type: ignore[attr-defined]
    f = np.array([f_.coulomb(1) for f_ in robot.friction])  # type: ignore[attr-defined]
    assert np.all(f[moving] > 0)  # friction that would show if q̇ had a sign
    import pinocchio as pin

    model = robot.model  # type: ignore[attr-defined]
    data = model.createData()
    for i in (0, -1):
        rigid = pin.rnea(model, data, traj.q[i], traj.qd[i], traj.qdd[i])
        assert np.allclose(traj.tau[i], rigid, atol=1e-9), i
