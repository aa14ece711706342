"""Robot model: kinematics and dynamics against independent oracles."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pinocchio as pin
import pytest

from helpers import arm_urdf
from joulepath.errors import InvalidInput, LimitViolation, ModelError, UnreachablePoint
from joulepath.kinematics import Configuration
from joulepath.robot import ImplausibleInertiaWarning, JointLimits, LinkInertial, Payload, Robot
from joulepath.robots import irb1600
from joulepath.robots.irb1600 import THESIS_COMS, THESIS_MASSES

# Thesis table 3.2, typed in again here as the oracle: a [mm], alpha [deg], d [mm], offset [deg].
_DH_ROWS = [(150, -90, 486.5, 0), (475, 0, 0, -90), (0, -90, 0, 0), (0, 90, 600, 0),
            (0, 90, 0, 180), (0, 0, 65, 0)]


def dh_fk(q: np.ndarray) -> np.ndarray:
    """Thesis eq. 3.2–3.4: T = A1 … A6 with A = Rz(θ) Tz(d) Tx(a) Rx(α)."""
    t = np.eye(4)
    for (a, alpha, d, off), qi in zip(_DH_ROWS, q, strict=True):
        th, al = qi + np.radians(off), np.radians(alpha)
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(al), np.sin(al)
        a_i = np.array([[ct, -st * ca, st * sa, a / 1e3 * ct],
                        [st, ct * ca, -ct * sa, a / 1e3 * st],
                        [0, sa, ca, d / 1e3], [0, 0, 0, 1]])
        t = t @ a_i
    return t


def random_q(robot: Robot, rng: np.random.Generator, n: int) -> np.ndarray:
    lo = np.maximum(robot.limits.q_min, -np.pi)
    hi = np.minimum(robot.limits.q_max, np.pi)
    return rng.uniform(lo, hi, size=(n, robot.dof))


def rot_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(pin.log3(a.T @ b)))


# ---------------------------------------------------------------- forward kinematics
def test_fk_calibration_pose_matches_datasheet(irb6: Robot) -> None:
    t = irb6.fk(np.zeros(6))
    np.testing.assert_allclose(t[:3, 3], [0.815, 0.0, 0.9615], atol=1e-12)
    # ROS-Industrial tool0 at q = 0: z along base +x, x along base −z.
    np.testing.assert_allclose(t[:3, 2], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(t[:3, 0], [0, 0, -1], atol=1e-12)


def test_fk_random_against_dh_product(irb6: Robot) -> None:
    rng = np.random.default_rng(1)
    for q in random_q(irb6, rng, 200):
        np.testing.assert_allclose(irb6.fk(q), dh_fk(q), atol=1e-12)


def test_joint_signs_follow_the_controller(irb6: Robot) -> None:
    p0 = irb6.fk(np.zeros(6))[:3, 3]
    d = np.radians(10.0)
    # q1 > 0 turns the arm towards +y; q2 > 0 leans the lower arm forward; q3 > 0 tips the
    # forearm down.
    assert irb6.fk([d, 0, 0, 0, 0, 0])[1, 3] > p0[1] + 0.1
    assert irb6.fk([0, d, 0, 0, 0, 0])[0, 3] > p0[0] + 0.05
    assert irb6.fk([0, 0, d, 0, 0, 0])[2, 3] < p0[2] - 0.1


def test_simplified_is_the_locked_full_model(irb6: Robot, irb3: Robot) -> None:
    rng = np.random.default_rng(2)
    for q in random_q(irb3, rng, 50):
        full = np.concatenate([q, np.zeros(3)])
        np.testing.assert_allclose(irb3.fk(q)[:3, 3], irb6.fk(full)[:3, 3], atol=1e-12)
        qd, qdd = rng.normal(size=3), rng.normal(size=3)
        tau_full = irb6.rnea(full, np.concatenate([qd, np.zeros(3)]),
                             np.concatenate([qdd, np.zeros(3)]))
        np.testing.assert_allclose(irb3.rnea(q, qd, qdd), tau_full[:3], rtol=1e-10, atol=1e-9)


def test_lumped_link_has_the_thesis_mass_and_centre_of_mass(irb3: Robot) -> None:
    inertia = irb3.model.inertias[3]  # joint 3 carries links 3-6
    assert inertia.mass == pytest.approx(THESIS_MASSES[2], rel=1e-12)
    # Joint-3 frame -> DH frame 3 is Rx(-90°) (alpha_3); the thesis gives the CoM in frame 3.
    com_frame3 = pin.utils.rotate("x", np.radians(-90.0)).T @ inertia.lever
    np.testing.assert_allclose(com_frame3, THESIS_COMS[2], atol=1e-12)
    assert irb3.model.inertias[1].mass == pytest.approx(THESIS_MASSES[0])
    assert irb3.model.inertias[2].mass == pytest.approx(THESIS_MASSES[1])


def test_jacobian_against_finite_differences(irb6: Robot) -> None:
    rng = np.random.default_rng(3)
    q = random_q(irb6, rng, 1)[0]
    j = irb6.jacobian(q)
    h = 1e-6
    for i in range(6):
        e = np.zeros(6)
        e[i] = h
        tp, tm = irb6.fk(q + e), irb6.fk(q - e)
        np.testing.assert_allclose((tp[:3, 3] - tm[:3, 3]) / (2 * h), j[:3, i], atol=1e-8)
        w = pin.log3(tp[:3, :3] @ tm[:3, :3].T) / (2 * h)
        np.testing.assert_allclose(w, j[3:, i], atol=1e-8)


def test_task_drift_against_finite_differences(irb6: Robot) -> None:
    rng = np.random.default_rng(4)
    q = random_q(irb6, rng, 1)[0]
    v = rng.normal(size=6)
    h = 1e-6
    jd = (irb6.jacobian(q + h * v) - irb6.jacobian(q - h * v)) / (2 * h)
    np.testing.assert_allclose(irb6.task_drift(q, v), jd @ v, atol=1e-6)


# ---------------------------------------------------------------- inverse kinematics
def test_ik_round_trip_1000_poses(irb6: Robot) -> None:
    rng = np.random.default_rng(5)
    qs = rng.uniform(irb6.limits.q_min, irb6.limits.q_max, size=(1000, 6))
    qs[:, 3] = np.clip(qs[:, 3], -np.pi, np.pi)
    qs[:, 5] = np.clip(qs[:, 5], -np.pi, np.pi)
    checked = 0
    for q in qs:
        if abs(np.sin(q[4])) < 1e-3:
            continue  # wrist singularity: a continuum of solutions
        target = irb6.fk(q)
        sols = irb6.ik_all(target)
        assert irb6.within_position_limits(sols).all()
        for sol in sols:
            t = irb6.fk(sol)
            assert np.linalg.norm(t[:3, 3] - target[:3, 3]) < 1e-9
            assert rot_err(t[:3, :3], target[:3, :3]) < 1e-9
        assert np.min(np.max(np.abs(sols - q), axis=1)) < 1e-7
        checked += 1
    assert checked > 990


def test_position_only_ik_round_trip(irb3: Robot) -> None:
    rng = np.random.default_rng(6)
    for q in rng.uniform(irb3.limits.q_min, irb3.limits.q_max, size=(300, 3)):
        p = irb3.fk(q)[:3, 3]
        sols = irb3.ik_all(p)
        for sol in sols:
            assert np.linalg.norm(irb3.fk(sol)[:3, 3] - p) < 1e-9
        assert np.min(np.max(np.abs(sols - q), axis=1)) < 1e-7


def test_ik_nearest_to_seed(irb6: Robot) -> None:
    q = np.array([0.3, 0.2, -0.4, 0.5, 0.6, -0.7])
    assert np.allclose(irb6.ik(irb6.fk(q), seed=q + 0.05), q, atol=1e-9)


def test_named_configurations(irb6: Robot) -> None:
    q = np.array([0.3, 0.2, -0.4, 0.5, 0.6, -0.7])
    target = irb6.fk(q)
    seen = set()
    for front in (True, False):
        for elbow_up in (True, False):
            for flip in (True, False):
                conf = Configuration(front=front, elbow_up=elbow_up, wrist_flip=flip)
                try:
                    sol = irb6.ik(target, configuration=conf)
                except UnreachablePoint:
                    continue  # that branch is outside the joint limits
                assert np.linalg.norm(irb6.fk(sol)[:3, 3] - target[:3, 3]) < 1e-9
                seen.add((front, elbow_up, flip))
    assert (True, True, False) in seen and len(seen) >= 4
    # Elbow down is the mirror image: its joint 3 differs from elbow up's.
    up = irb6.ik(target, configuration=Configuration(True, True, False))
    down = irb6.ik(target, configuration=Configuration(True, False, False))
    assert abs(up[2] - down[2]) > 0.5


def test_numeric_ik_without_closed_form(irb6: Robot) -> None:
    numeric = dataclasses.replace(irb6, analytic_ik=None)
    q = np.array([0.3, 0.2, -0.4, 0.5, 0.6, -0.7])
    target = irb6.fk(q)
    sol = numeric.ik(target, seed=q + 0.1)
    t = irb6.fk(sol)
    assert np.linalg.norm(t[:3, 3] - target[:3, 3]) < 1e-10
    assert rot_err(t[:3, :3], target[:3, :3]) < 1e-10


def test_tool_offset_moves_the_tcp(irb6: Robot) -> None:
    tool = np.eye(4)
    tool[:3, 3] = [0.0, 0.02, 0.1]
    robot = irb6.with_tool(tool)
    q = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    np.testing.assert_allclose(robot.fk(q), dh_fk(q) @ tool, atol=1e-12)
    sol = robot.ik(robot.fk(q), seed=q)
    np.testing.assert_allclose(sol, q, atol=1e-9)


def test_unreachable_point_is_named(irb6: Robot, irb3: Robot) -> None:
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.5]
    with pytest.raises(UnreachablePoint, match=r"\(3\.0000, 0\.0000, 0\.5000\).*unreachable"):
        irb6.ik(far)
    with pytest.raises(UnreachablePoint, match="unreachable"):
        irb3.ik(np.array([0.0, 0.0, 3.0]))


def test_position_limit_violation_is_named(irb6: Robot) -> None:
    with pytest.raises(LimitViolation, match=r"joint 'joint_2' position 2\.5"):
        irb6.check_position([0.0, 2.5, 0.0, 0.0, 0.0, 0.0])


# ---------------------------------------------------------------- dynamics
def test_mass_matrix_symmetric_positive_definite(irb6: Robot) -> None:
    rng = np.random.default_rng(7)
    for q in random_q(irb6, rng, 50):
        m = irb6.mass_matrix(q)
        np.testing.assert_allclose(m, m.T, atol=1e-12)
        assert np.linalg.eigvalsh(m).min() > 0
        # M q̈ = rnea(q, 0, q̈) − g: the mass matrix and RNEA agree.
        qdd = rng.normal(size=6)
        np.testing.assert_allclose(m @ qdd, irb6.rnea(q, np.zeros(6), qdd) - irb6.gravity(q),
                                   atol=1e-9)


def test_forward_dynamics_inverts_rnea(irb6: Robot) -> None:
    rng = np.random.default_rng(8)
    q, qd, qdd = random_q(irb6, rng, 1)[0], rng.normal(size=6), rng.normal(size=6)
    tau = irb6.rnea(q, qd, qdd)
    np.testing.assert_allclose(irb6.forward_dynamics(q, qd, tau), qdd, atol=1e-9)


def test_coriolis_matrix_gives_the_velocity_torque(irb6: Robot) -> None:
    rng = np.random.default_rng(9)
    q, qd = random_q(irb6, rng, 1)[0], rng.normal(size=6)
    c = irb6.coriolis(q, qd)
    np.testing.assert_allclose(c @ qd, irb6.rnea(q, qd, np.zeros(6)) - irb6.gravity(q),
                               atol=1e-9)


def test_pendulum_closed_form(write_urdf) -> None:
    m, length, izz = 2.0, 0.5, 0.01
    text = f"""<?xml version="1.0"?><robot name="pendulum">
    <link name="base"/><link name="bob"><inertial><origin xyz="{length} 0 0"/>
    <mass value="{m}"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="{izz}" iyz="0" izz="{izz}"/>
    </inertial></link><link name="tip"/>
    <joint name="hinge" type="revolute"><parent link="base"/><child link="bob"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="50" velocity="5"/></joint>
    <joint name="tip_joint" type="fixed"><parent link="bob"/><child link="tip"/>
    <origin xyz="{length} 0 0"/></joint></robot>"""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = Robot.from_urdf(write_urdf(text), tcp_frame="tip")
    for q, qd, qdd in [(0.3, 1.0, -2.0), (-1.2, -0.5, 4.0)]:
        # Rotation about +y moves the bob (at +x) down: V = −m g l sin q, τ = I q̈ + dV/dq.
        expected = (izz + m * length**2) * qdd - m * 9.81 * length * np.cos(q)
        assert robot.rnea([q], [qd], [qdd])[0] == pytest.approx(expected, rel=1e-12)


def test_urdf_robot_matches_pinocchio(write_urdf) -> None:
    path = write_urdf(arm_urdf())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = Robot.from_urdf(path, tcp_frame="tool0")
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    rng = np.random.default_rng(10)
    for _ in range(20):
        q, qd, qdd = rng.uniform(-2, 2, 3), rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(robot.rnea(q, qd, qdd), pin.rnea(model, data, q, qd, qdd),
                                   atol=1e-12)


def test_payload_equals_a_payload_link_in_the_urdf(write_urdf) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        bare = Robot.from_urdf(write_urdf(arm_urdf(), "a.urdf"), tcp_frame="tool0")
        loaded = Robot.from_urdf(write_urdf(arm_urdf(payload=1.5), "b.urdf"), tcp_frame="tool0")
    robot = bare.with_tool(payload=Payload(1.5, np.array([0.0, 0.0, 0.05]), np.eye(3) * 0.001))
    rng = np.random.default_rng(11)
    for _ in range(20):
        q, qd, qdd = rng.uniform(-2, 2, 3), rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(robot.rnea(q, qd, qdd), loaded.rnea(q, qd, qdd), atol=1e-10)
    assert robot.total_mass() == pytest.approx(bare.total_mass() + 1.5)


def test_sidecar_adds_limits_friction_drives(write_urdf, tmp_path) -> None:
    side = tmp_path / "arm.yaml"
    side.write_text(
        "flange_frame: tool0\nsample_time: 0.004032\n"
        "limits:\n" + "".join(f"  joint_{i}: {{acceleration: 12.0, torque: 150}}\n"
                              for i in (1, 2, 3))
        + "friction:\n  joint_1: {type: coulomb_viscous, fc: 2.0, fv: 1.5}\n"
        "  joint_2: {type: coulomb_viscous, fc: 3.0, fv: 1.0}\n"
        "  joint_3: {type: none}\n"
        "drives:\n" + "".join(f"  joint_{i}: {{gear_ratio: 100, torque_constant: 0.5, "
                              "resistance: 1.0}\n" for i in (1, 2, 3))
    )
    robot = Robot.from_urdf(write_urdf(arm_urdf()), sidecar=side)
    assert robot.sample_time == 0.004032
    np.testing.assert_allclose(robot.limits.tau_max, 150.0)
    np.testing.assert_allclose(robot.limits.qdd_max, 12.0)
    assert robot.friction_torque(np.array([1.0, -1.0, 1.0])).tolist() == [3.5, -4.0, 0.0]
    assert robot.drives is not None and robot.drives[0].gear_ratio == 100


def test_sidecar_unknown_key_is_refused(write_urdf, tmp_path) -> None:
    side = tmp_path / "bad.yaml"
    side.write_text("limits:\n  joint_1: {torq: 5}\n")
    with pytest.raises(InvalidInput, match=r"bad.yaml: limits.joint_1.torq"):
        Robot.from_urdf(write_urdf(arm_urdf()), sidecar=side)
    side.write_text("limits:\n  elbow: {torque: 5}\n")
    with pytest.raises(InvalidInput, match=r"limits.elbow.*joint name"):
        Robot.from_urdf(write_urdf(arm_urdf()), sidecar=side)


def test_urdf_without_inertials_is_refused(write_urdf) -> None:
    with pytest.raises(ModelError, match=r"link 'link_1'.*moves no mass"), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore")
        Robot.from_urdf(write_urdf(arm_urdf(with_inertials=False)), tcp_frame="tool0")


def test_urdf_zero_effort_is_refused(write_urdf) -> None:
    with pytest.raises(ModelError, match=r'joint_1.*effort="0".*limits.joint_1.torque'):
        Robot.from_urdf(write_urdf(arm_urdf(effort=0.0)), tcp_frame="tool0")


def test_urdf_missing_file_or_frame(write_urdf, tmp_path) -> None:
    with pytest.raises(InvalidInput, match=r"urdf: expected an existing URDF file.*not found"):
        Robot.from_urdf(tmp_path / "nope.urdf")
    with pytest.raises(ModelError, match=r"frame 'gripper' is not in the URDF"), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore")
        Robot.from_urdf(write_urdf(arm_urdf()), tcp_frame="gripper")
    bad = write_urdf("<robot name='x'><link name='a'></robot>", "bad.urdf")
    with pytest.raises(InvalidInput, match="a URDF file Pinocchio can parse"):
        Robot.from_urdf(bad)


def test_urdf_without_acceleration_limits_warns(write_urdf) -> None:
    with pytest.warns(UserWarning, match="no acceleration limit"):
        Robot.from_urdf(write_urdf(arm_urdf()), tcp_frame="tool0")


# ---------------------------------------------------------------- consistency checks
def _one_link(mass: float, inertia: np.ndarray) -> Robot:
    limits = JointLimits(np.array([-3.0]), np.array([3.0]), np.array([2.0]), np.array([5.0]),
                         np.array([50.0]))
    return Robot.from_dh([(0.5, 0.0, 0.0, 0.0)], [LinkInertial(mass, [-0.25, 0, 0], inertia)],
                         limits, joint_names=["j"])


def test_negative_mass_names_the_link() -> None:
    with pytest.raises(ModelError, match=r"link 'link1': mass -1 kg is not positive"):
        _one_link(-1.0, np.eye(3) * 0.1)


def test_non_positive_definite_inertia() -> None:
    with pytest.raises(ModelError, match=r"link 'link1'.*not positive semi-definite"):
        _one_link(1.0, np.diag([0.1, 0.1, -0.1]))


def test_triangle_inequality() -> None:
    with pytest.raises(ModelError, match=r"link 'link1'.*triangle inequality"):
        _one_link(1.0, np.diag([0.01, 0.01, 0.5]))


def test_thesis_inertias_are_flagged() -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        irb1600(simplified=True, inertias="thesis")
    flagged = [str(w.message) for w in caught if w.category is ImplausibleInertiaWarning]
    assert any("'link1'" in m and "least a 104.4 kg body" in m for m in flagged)
    assert any("'link3'" in m and "least a 50.59 kg body" in m for m in flagged)
    with pytest.raises(InvalidInput, match="inertias"):
        irb1600(inertias="thesis")


def test_default_irb1600_is_plausible() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", ImplausibleInertiaWarning)
        irb1600()
        irb1600(simplified=True)


def test_from_dh_modified_convention_matches_standard() -> None:
    # A planar 2R arm: standard rows (a_i, α_i) equal modified rows shifted by one.
    limits = JointLimits(np.full(2, -3.0), np.full(2, 3.0), np.ones(2), np.ones(2),
                         np.full(2, 10.0))
    links = [LinkInertial(1.0, [0, 0, 0], np.eye(3) * 0.01) for _ in range(2)]
    std = Robot.from_dh([(0.4, 0, 0, 0), (0.3, 0, 0, 0)], links, limits, flange_frame="flange")
    # Modified: the flange is frame 2 at the second joint; add the last link as a tool.
    tool = np.eye(4)
    tool[0, 3] = 0.3
    mod = Robot.from_dh([(0.0, 0, 0, 0), (0.4, 0, 0, 0)], links, limits, convention="modified",
                        tool=tool)
    for q in ([0.3, -0.2], [1.0, 0.5]):
        np.testing.assert_allclose(std.fk(q)[:3, 3], mod.fk(q)[:3, 3], atol=1e-12)
        p = std.fk(q)[:2, 3]
        assert p[0] == pytest.approx(0.4 * np.cos(q[0]) + 0.3 * np.cos(q[0] + q[1]))


def test_robot_is_immutable(irb6: Robot) -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        irb6.sample_time = 0.001  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        irb6.limits.q_max[0] = 10.0
    assert irb6.dof == 6 and irb6.joint_names[0] == "joint_1"


def test_bad_limits_are_refused() -> None:
    with pytest.raises(InvalidInput, match=r"q_min\[0\]: expected below q_max"):
        JointLimits(np.array([1.0]), np.array([0.0]), np.ones(1), np.ones(1), np.ones(1))
    with pytest.raises(InvalidInput, match=r"tau_max\[0\]: expected a positive limit"):
        JointLimits(np.array([0.0]), np.array([1.0]), np.ones(1), np.ones(1), np.zeros(1))


def test_threads_do_not_share_a_pinocchio_workspace(irb6: Robot) -> None:
    """An in-process Dask worker runs placements in threads of one process: each thread's
    forward kinematics must equal the single-threaded result (one shared ``pin.Data``
    interleaved FK and the frame read, and gave other threads' poses)."""
    import threading

    qs = [np.full(6, 0.05 * i) for i in range(8)]
    ref = [irb6.fk(q) for q in qs]
    wrong: list[int] = []

    def work(i: int) -> None:
        for _ in range(1500):
            if not np.array_equal(irb6.fk(qs[i]), ref[i]):
                wrong.append(i)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert wrong == []


@pytest.mark.parametrize("kind", ["coulomb_viscous", "stribeck"])
def test_friction_torque_is_each_joints_own_model(kind: str) -> None:
    """All joints at once (Coulomb + viscous everywhere) or joint by joint: each column is
    that joint's model, to the bit, at q̇ = 0, ±0, NaN and any shape."""
    from joulepath.robots import irb1600

    robot = irb1600(friction=kind)  # type: ignore[arg-type]
    qd = np.random.default_rng(3).normal(size=(4, 50, robot.dof))
    qd[0, ::7, 2] = 0.0
    qd[1, ::5, 4] = -0.0
    qd[2, 3, 1] = np.nan
    got = robot.friction_torque(qd)
    assert got.shape == qd.shape
    for j, f in enumerate(robot.friction):
        want = f.torque(qd[..., j])
        assert np.array_equal(got[..., j], want, equal_nan=True)
        assert np.array_equal(np.signbit(got[..., j]), np.signbit(want))


@pytest.mark.parametrize("kind", ["coulomb_viscous", "stribeck"])
def test_friction_bound_holds_at_every_speed_up_to_it(kind: str) -> None:
    """``friction_bound(v)`` (Coulomb + viscous joints: f_c + f_v |v|) is at least the
    friction's magnitude at every speed of either sign up to |v|, and equal to it at
    ±v; None where a joint's model is another family (no bound is claimed)."""
    from joulepath.robots import irb1600

    robot = irb1600(friction=kind)  # type: ignore[arg-type]
    v = np.abs(np.random.default_rng(5).normal(size=(30, robot.dof))) * 2.0
    bound = robot.friction_bound(v)
    if kind != "coulomb_viscous":
        assert bound is None
        return
    assert bound is not None and bound.shape == v.shape
    for frac in np.linspace(-1.0, 1.0, 41):
        assert np.all(np.abs(robot.friction_torque(frac * v)) <= bound)
    np.testing.assert_allclose(np.abs(robot.friction_torque(v)), bound, rtol=1e-15)
