"""Joint paths: exact derivatives against finite differences of the IK, and path errors."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from helpers import TILTED_DOWN
from joulepath import JointPath, SingularityLimits
from joulepath.errors import (
    InvalidInput,
    JoulepathError,
    LimitViolation,
    SingularityError,
    UnreachablePoint,
)
from joulepath.path import (
    TOOL_DOWN,
    CartesianPath,
    Circle,
    InterpolatedOrientation,
    Line,
    Polyline,
)
from joulepath.robot import Robot


def _target(robot: Robot, path: CartesianPath, s: float) -> np.ndarray:
    p = path.position(s)[0]
    if robot.position_only:
        return p
    t = np.eye(4)
    t[:3, :3] = path.rotation(s)[0]
    t[:3, 3] = p
    return t


def _fd_check(robot: Robot, path: CartesianPath, n: int = 60, h: float = 1e-4) -> None:
    jp = JointPath.from_cartesian(robot, path, n=n)
    # p'' jumps where a blend arc meets a line, ω'' at orientation knots: a central
    # difference across them is inaccurate, the exact derivative is not.
    kinks = np.concatenate([path.breakpoints, getattr(path.orientation, "s_knots", [])])
    for k in range(1, n - 1):
        s = jp.s[k]
        if np.min(np.abs(kinks - s)) < 2 * h:
            continue
        qm = robot.ik(_target(robot, path, s - h), seed=jp.q[k])
        q0 = robot.ik(_target(robot, path, s), seed=jp.q[k])
        qp = robot.ik(_target(robot, path, s + h), seed=jp.q[k])
        np.testing.assert_allclose(q0, jp.q[k], atol=1e-12)
        d1 = (qp - qm) / (2 * h)
        d2 = (qp - 2 * q0 + qm) / h**2
        scale1 = max(np.abs(jp.dq[k]).max(), 1e-3)
        scale2 = max(np.abs(jp.ddq[k]).max(), 1e-3)
        assert np.abs(d1 - jp.dq[k]).max() / scale1 < 1e-5, (k, d1, jp.dq[k])
        assert np.abs(d2 - jp.ddq[k]).max() / scale2 < 1e-5, (k, d2, jp.ddq[k])


def test_derivatives_3dof_thesis_circle(irb3: Robot, thesis_circle: Circle) -> None:
    _fd_check(irb3, thesis_circle)


def test_derivatives_6dof_circle(irb6: Robot, tilted_circle: Circle) -> None:
    _fd_check(irb6, tilted_circle)


def test_derivatives_6dof_blended_polyline_with_turning_tool(irb6: Robot) -> None:
    pts = [(0.75, -0.2, 0.35), (0.85, 0.0, 0.30), (0.70, 0.2, 0.40)]
    length = Polyline(pts, blend_radius=0.04).length
    rots = [TILTED_DOWN, pin.utils.rotate("z", 0.3) @ TILTED_DOWN,
            pin.utils.rotate("x", -0.2) @ TILTED_DOWN]
    orient = InterpolatedOrientation([0.0, 0.5 * length, length], rots)
    _fd_check(irb6, Polyline(pts, blend_radius=0.04, orientation=orient), n=45)


def test_joint_path_reproduces_the_cartesian_path(irb6: Robot, tilted_circle: Circle) -> None:
    jp = JointPath.from_cartesian(irb6, tilted_circle, n=500)
    for k in range(0, 500, 37):
        t = irb6.fk(jp.q[k])
        np.testing.assert_allclose(t[:3, 3], tilted_circle.position(jp.s[k])[0], atol=1e-10)
        np.testing.assert_allclose(t[:3, :3], TILTED_DOWN, atol=1e-10)
    # Continuity: no branch flips between neighbours.
    assert np.abs(np.diff(jp.q, axis=0)).max() < 0.05


def test_interpolation_between_nodes_is_accurate(irb3: Robot, thesis_circle: Circle) -> None:
    jp = JointPath.from_cartesian(irb3, thesis_circle, n=200)
    s = np.linspace(0, jp.length, 777)
    q, dq, _ = jp.interpolate(s)
    for k in range(0, 777, 50):
        exact = irb3.ik(thesis_circle.position(s[k])[0], seed=q[k])
        np.testing.assert_allclose(q[k], exact, atol=1e-8)
    np.testing.assert_allclose(jp.interpolate(jp.s)[0], jp.q, atol=1e-14)
    # q' from the interpolant maps to the unit tangent.
    for k in range(0, 777, 97):
        v = irb3.task_jacobian(q[k]) @ dq[k]
        np.testing.assert_allclose(v, thesis_circle.d1(s[k])[0], atol=1e-6)


def test_inside_matches_finite_differences_of_the_interpolant(irb3: Robot,
                                                               thesis_circle: Circle) -> None:
    """The shared-fraction fast path of ``inside``: q', q'' of the interpolant at s_k + σΔs_k.

    Oracle: central differences of the interpolated q (an independent route through
    ``interpolate``), accurate to O(h²) with h = 1e-5 Δs.
    """
    jp = JointPath.from_cartesian(irb3, thesis_circle, n=60)
    sigma = np.array([0.0, 0.125, 0.5, 0.9])
    dq, ddq = jp.inside(sigma)
    ds = np.diff(jp.s)
    at = (jp.s[:-1, None] + sigma * ds[:, None]).ravel()
    h = 1e-5 * float(ds.min())
    qp, qm = jp.interpolate(np.clip(at + h, 0, jp.length))[0], jp.interpolate(
        np.clip(at - h, 0, jp.length))[0]
    q0 = jp.interpolate(at)[0]
    inner = (at - h >= 0) & (at + h <= jp.length)
    fd1 = ((qp - qm) / (2 * h))[inner]
    fd2 = ((qp - 2 * q0 + qm) / h**2)[inner]
    np.testing.assert_allclose(dq.reshape(-1, 3)[inner], fd1, atol=1e-6)
    np.testing.assert_allclose(ddq.reshape(-1, 3)[inner], fd2, atol=2e-2 * np.abs(fd2).max())
    # σ = 0 are the exact nodes
    np.testing.assert_allclose(dq[:, 0], jp.dq[:-1], atol=1e-12)
    np.testing.assert_allclose(ddq[:, 0], jp.ddq[:-1], atol=1e-7 * np.abs(jp.ddq).max())


def test_from_waypoints_derivatives() -> None:
    w = np.array([[0.0, 0.0, 0.0], [0.5, -0.3, 0.2], [1.0, 0.1, -0.4], [1.2, 0.6, 0.0]])
    jp = JointPath.from_waypoints(w, n=101)
    np.testing.assert_allclose(jp.q[0], w[0])
    np.testing.assert_allclose(jp.q[-1], w[-1])
    h = 1e-5
    q, _, _ = jp.interpolate(np.clip(jp.s[1:-1, None] + [-h, 0.0, h], 0, jp.length).ravel())
    q = q.reshape(-1, 3, 3)
    np.testing.assert_allclose((q[:, 2] - q[:, 0]) / (2 * h), jp.dq[1:-1], atol=1e-6)


def test_unreachable_path_names_the_arc_length(irb3: Robot) -> None:
    line = Line((0.8, 0.0, 0.3), (1.9, 0.0, 0.3))
    with pytest.raises(UnreachablePoint, match=r"at s = 0\.\d+ m is unreachable") as e:
        JointPath.from_cartesian(irb3, line, n=200)
    assert e.value.s is not None and 0.3 < e.value.s < 0.7


def test_joint_limit_crossed_mid_path(irb6: Robot, thesis_circle: Circle) -> None:
    # With a long tool pointing down, joint 3 runs into its +55° stop along the circle.
    tool = np.eye(4)
    tool[2, 3] = 0.2
    robot = irb6.with_tool(tool)
    with pytest.raises(LimitViolation, match=r"joint 'joint_3' position .* at s = 0\.3\d+ m"):
        JointPath.from_cartesian(robot, thesis_circle, n=300,
                                 singularity=SingularityLimits(0.0, np.inf))


def test_singularity_on_the_path(irb6: Robot, thesis_circle: Circle) -> None:
    # Tool exactly vertical: the wrist passes through q5 = 0 on the thesis circle.
    with pytest.raises(SingularityError, match=r"singularity at s = 0\.\d+ m: manipulability"):
        JointPath.from_cartesian(irb6, thesis_circle, n=300)


def test_branch_switch_is_reported(irb3: Robot, thesis_circle: Circle) -> None:
    with pytest.raises(JoulepathError, match=r"branch switch at s = 0\.31\d+ m.*more grid"):
        # A grid far too coarse for the prediction to hold.
        JointPath.from_cartesian(irb3, thesis_circle, n=4, max_joint_step=0.01)


def test_bad_arguments(irb3: Robot, thesis_circle: Circle) -> None:
    with pytest.raises(InvalidInput, match="at least 2 grid points"):
        JointPath.from_cartesian(irb3, thesis_circle, n=1)
    with pytest.raises(InvalidInput, match=r"q_seed: expected an array of shape \(3\)"):
        JointPath.from_cartesian(irb3, thesis_circle, n=10, q_seed=[0.0, 0.0])
    with pytest.raises(InvalidInput, match="distinct consecutive waypoints"):
        JointPath.from_waypoints([[0.0, 0.0], [0.0, 0.0]])
    jp = JointPath.from_cartesian(irb3, thesis_circle, n=10)
    with pytest.raises(InvalidInput, match=r"s: expected values in \[0"):
        jp.interpolate([2.0])


def test_default_orientation_is_tool_down(irb6: Robot, thesis_circle: Circle) -> None:
    tool = np.eye(4)
    tool[2, 3] = 0.1  # keeps this circle clear of the wrist singularity
    robot = irb6.with_tool(tool)
    jp = JointPath.from_cartesian(robot, thesis_circle, n=50)
    for q in jp.q[::7]:
        np.testing.assert_allclose(robot.fk(q)[:3, :3], TOOL_DOWN, atol=1e-10)
        assert robot.fk(q)[2, 2] == pytest.approx(-1.0)  # tool z axis points down


@pytest.mark.parametrize("seed", range(5))
def test_three_waypoints_give_scipys_natural_spline(seed: int) -> None:
    """The closed form through three waypoints against SciPy's natural CubicSpline."""
    from scipy.interpolate import CubicSpline

    rng = np.random.default_rng(seed)
    w = rng.normal(size=(3, 6)) * rng.uniform(0.01, 3.0)
    jp = JointPath.from_waypoints(w, n=77)
    u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))])
    ref = CubicSpline(u, w, axis=0, bc_type="natural")
    for order, got in enumerate((jp.q, jp.dq, jp.ddq)):
        want = ref(jp.s, order)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())
    # through the waypoints, zero curvature at both ends
    np.testing.assert_allclose(jp.q[[0, -1]], w[[0, -1]], rtol=0, atol=1e-12)
    np.testing.assert_allclose(jp.ddq[[0, -1]], 0.0, atol=1e-12 * np.abs(jp.ddq).max())
