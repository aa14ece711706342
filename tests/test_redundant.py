"""7-DOF arms with a gripper: joints off the chain held, a posture optimum along the path.

Oracles: the URDF's own link masses (the held fingers still weigh), forward kinematics
at every node, finite differences of the joint path (q', q'' converge like Δs²), the
null space of the task Jacobian from SciPy (the posture condition), and the independent
limit check of every method through the CLI.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg import null_space
from typer.testing import CliRunner

from helpers import PANDA_READY, PANDA_SIDECAR, panda_like_urdf, strict_json
from joulepath.cli import app
from joulepath.errors import InvalidInput
from joulepath.joint_path import JointPath
from joulepath.path import Circle, ConstantOrientation, Line
from joulepath.robot import Robot

#: The ready pose's tool orientation (pointing down, turned −45° about z).
DOWN = pin.rpy.rpyToMatrix(np.pi, 0.0, -np.pi / 4)


def _files(folder: Path, sidecar: str = PANDA_SIDECAR) -> tuple[Path, Path]:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "panda.urdf").write_text(panda_like_urdf())
    (folder / "panda.yaml").write_text(sidecar)
    return folder / "panda.urdf", folder / "panda.yaml"


@pytest.fixture(scope="module")
def panda(tmp_path_factory: pytest.TempPathFactory) -> Robot:
    urdf, side = _files(tmp_path_factory.mktemp("panda"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # no rotor inertia: said elsewhere
        return Robot.from_urdf(urdf, sidecar=side)


def test_gripper_joints_are_not_degrees_of_freedom(panda: Robot, tmp_path: Path) -> None:
    assert panda.dof == 7
    assert panda.joint_names == [f"joint{k}" for k in range(1, 8)]
    assert "finger_joint1" in panda.sources["model"]
    # The fingers ride on the hand: every moving link's mass is still there (the URDF's
    # masses less link0, the base).
    masses = [float(m) for m in re.findall(r'<mass value="([0-9.]+)"/>', panda_like_urdf())]
    assert panda.total_mass() == pytest.approx(sum(masses[1:]), rel=1e-12)
    # hold names a joint on the chain: refused, naming the joints that can be held
    urdf, side = _files(tmp_path / "bad", PANDA_SIDECAR + "  joint3: 0.1\n")
    with pytest.raises(InvalidInput, match="finger_joint1"):
        Robot.from_urdf(urdf, sidecar=side)


def _line(robot: Robot, n: int) -> JointPath:
    return JointPath.from_cartesian(
        robot, Line(start=(0.307, 0.0, 0.45), end=(0.40, 0.20, 0.35),
                    orientation=ConstantOrientation(DOWN)), n, q_seed=PANDA_READY)


def _circle(robot: Robot, n: int) -> JointPath:
    return JointPath.from_cartesian(
        robot, Circle(center=(0.45, 0.0, 0.45), radius=0.1, start=(0.35, 0.0, 0.45),
                      orientation=ConstantOrientation(DOWN)), n, q_seed=PANDA_READY)


def _fd_errors(jp: JointPath) -> tuple[float, float]:
    """Largest |central difference − exact| of q' and of q'' at the interior nodes."""
    h = np.diff(jp.s)
    assert np.allclose(h, h[0], rtol=1e-9)  # a uniform grid, so the formula holds
    d1 = (jp.q[2:] - jp.q[:-2]) / (2 * h[0])
    d2 = (jp.dq[2:] - jp.dq[:-2]) / (2 * h[0])
    return float(np.max(np.abs(d1 - jp.dq[1:-1]))), float(np.max(np.abs(d2 - jp.ddq[1:-1])))


@pytest.mark.parametrize("build", [_line, _circle], ids=["line", "circle"])
def test_redundant_joint_path_is_exact_and_continuous(panda: Robot, build: Any) -> None:
    coarse, fine = build(panda, 101), build(panda, 201)
    jp = fine
    cart = jp.cartesian
    assert cart is not None
    for k in range(0, jp.n, 20):
        pose = panda.fk(jp.q[k])
        assert np.allclose(pose[:3, 3], cart.position([jp.s[k]])[0], atol=1e-10)
        assert np.allclose(pose[:3, :3], DOWN, atol=1e-9)
        x1 = np.concatenate([cart.d1([jp.s[k]])[0], cart.omega([jp.s[k]])[0]])
        assert np.allclose(panda.task_jacobian(jp.q[k]) @ jp.dq[k], x1, atol=1e-9)
        # the posture optimum: the gradient of h has no null-space component
        lim = panda.limits
        grad_h = (jp.q[k] - 0.5 * (lim.q_min + lim.q_max)) / (lim.q_max - lim.q_min) ** 2
        assert np.abs(null_space(panda.task_jacobian(jp.q[k])).T @ grad_h).max() < 1e-9
    # exact derivatives: central differences converge to them like Δs²
    e1c, e2c = _fd_errors(coarse)
    e1f, e2f = _fd_errors(fine)
    assert e1f < 0.3 * e1c and e2f < 0.3 * e2c, (e1c, e1f, e2c, e2f)
    # continuous: no joint moves more between two nodes than its rate allows
    step = np.abs(np.diff(jp.q, axis=0))
    bound = np.max(np.abs(jp.dq), axis=0) * np.diff(jp.s)[:, None] * 1.05 + 1e-12
    assert np.all(step <= bound)


def test_redundant_circle_closes(panda: Robot) -> None:
    """The posture depends on the pose alone: a closed path returns to its start."""
    jp = _circle(panda, 121)
    assert np.abs(jp.q[-1] - jp.q[0]).max() < 1e-9
    assert np.abs(jp.dq[-1] - jp.dq[0]).max() < 1e-7


SCENARIO = """
name: panda_{kind}
robot: {{urdf: panda.urdf, sidecar: panda.yaml}}
ik: {{seed: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]}}
path:
  orientation: {{rpy: [180 deg, 0 deg, -45 deg]}}
  segments:
    - {segment}
cycle_time: {{kind: industrial}}
industrial: {{speed: 0.25}}
boundary: {boundary}
min_speed: 0.01
grid: 80
methods: {methods}
certificate: {{enabled: false}}
pareto: {{enabled: false}}
simulation: {{enabled: false}}
"""


@pytest.mark.parametrize("kind", ["line", "circle"])
def test_seven_dof_arm_plans_with_every_method_verified(tmp_path: Path, kind: str) -> None:
    _files(tmp_path)
    if kind == "line":
        text = SCENARIO.format(kind=kind, boundary="rest",
                               segment="line: {start: [0.307, 0.0, 0.45], "
                                       "end: [0.40, 0.20, 0.35]}",
                               methods="[industrial, time_optimal, energy_optimal]")
    else:
        text = SCENARIO.format(kind=kind, boundary="cyclic",
                               segment="circle: {center: [0.45, 0.0, 0.45], radius: 0.1, "
                                       "start: [0.35, 0.0, 0.45]}",
                               methods="[industrial, time_optimal, fourier, energy_optimal]")
    (tmp_path / "s.yaml").write_text(text)
    # The 7-DOF report (seven joints in every plot) is written once, for the line.
    res = CliRunner().invoke(app, ["optimize", str(tmp_path / "s.yaml"), "--out",
                                   str(tmp_path / "out"),
                                   *([] if kind == "line" else ["--no-report"])])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "out" / "report.html").exists() == (kind == "line")
    methods = strict_json(tmp_path / "out" / "summary.json")["methods"]
    for name, m in methods.items():
        assert m["status"] in ("optimal", "feasible"), (name, m)
        assert m["verified"], (name, m)
    assert methods["energy_optimal"]["status"] == "optimal"
    assert methods["energy_optimal"]["energy_J"] <= min(
        m["energy_J"] for m in methods.values()) * (1 + 1e-7)
    # RAPID: six axes in robax, the seventh in eax_a (degrees), as the CSV has them
    traj = tmp_path / "out" / "trajectories"
    mod = (traj / "energy_optimal.mod").read_text()
    first = re.search(r"jointtarget jp0:=\[\[([^\]]*)\],\[([^,\]]*),", mod)
    assert first is not None
    robax = [float(v) for v in first.group(1).split(",")]
    row = np.loadtxt(traj / "energy_optimal.csv", delimiter=",", skiprows=1, max_rows=1)
    assert np.allclose(robax, np.degrees(row[1:7]), atol=1e-4)
    assert float(first.group(2)) == pytest.approx(np.degrees(row[7]), abs=1e-4)


def test_a_locked_joint_makes_the_arm_six_dof(tmp_path: Path) -> None:
    """robot.lock holds a joint (here joint 3 at 0): the arm is a 6-DOF one, its IK
    exact (square Jacobian), and the joint stays at the value given."""
    from joulepath.scenario import build, load_scenario

    _files(tmp_path)
    text = SCENARIO.format(kind="lock", boundary="rest",
                           segment="line: {start: [0.307, 0.0, 0.45], end: [0.40, 0.20, 0.35]}",
                           methods="[industrial, energy_optimal]")
    text = text.replace("robot: {urdf: panda.urdf, sidecar: panda.yaml}",
                        "robot: {urdf: panda.urdf, sidecar: panda.yaml, lock: {joint3: 0 deg}}")
    text = text.replace("[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]",
                        "[0.0, -0.785, -2.356, 0.0, 1.571, 0.785]")
    (tmp_path / "s.yaml").write_text(text)
    built = build(load_scenario(tmp_path / "s.yaml"), tmp_path)
    assert built.robot.dof == 6 and "joint3" not in built.robot.joint_names
    full = Robot.from_urdf(tmp_path / "panda.urdf", sidecar=tmp_path / "panda.yaml")
    q7 = np.insert(built.joint_path.q[-1], 2, 0.0)  # joint 3 at its locked value
    assert np.allclose(full.fk(q7), built.robot.fk(built.joint_path.q[-1]), atol=1e-12)
    # into tmp_path (the default --out is ./out, the working directory's), summary only
    res = CliRunner().invoke(app, ["optimize", str(tmp_path / "s.yaml"), "--out",
                                   str(tmp_path / "out"), "--no-report"])
    assert res.exit_code == 0, res.output
    # a seed of the wrong length is a clear error
    (tmp_path / "bad.yaml").write_text(text.replace("[0.0, -0.785, -2.356, 0.0, 1.571, 0.785]",
                                                    "[0.0, 1.0]"))
    res = CliRunner().invoke(app, ["optimize", str(tmp_path / "bad.yaml"), "--out",
                                   str(tmp_path / "bad")])
    assert res.exit_code == 2 and "ik.seed" in res.output and "6 joint angles" in " ".join(
        res.output.split())


def test_a_urdf_without_rotor_inertia_is_flagged(tmp_path: Path) -> None:
    urdf, side = _files(tmp_path / "a")
    with pytest.warns(UserWarning, match="no rotor inertia"):
        Robot.from_urdf(urdf, sidecar=side)
    rotor = "rotor_inertia:\n" + "".join(f"  joint{k}: 0.1\n" for k in range(1, 8))
    urdf, side = _files(tmp_path / "b", PANDA_SIDECAR + rotor)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = Robot.from_urdf(urdf, sidecar=side)
    assert np.allclose(robot.rotor_inertia, 0.1)
