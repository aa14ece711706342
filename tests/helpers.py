"""Test helpers importable from test modules (conftest.py holds the fixtures)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from joulepath.joint_path import JointPath
from joulepath.path import TOOL_DOWN
from joulepath.program.allocate import Front
from joulepath.program.baseline import Baseline
from joulepath.program.model import Source
from joulepath.program.optimize import MovePlan, ProgramPlan, WaitPlan
from joulepath.timelaw import Problem

#: A conftest fixture's builder: the joint path of a shared circle with n grid points.
JointPathOfN = Callable[[int], JointPath]

#: The thesis circle (design §7): centre (0.60, 0, 0.13) m, radius 0.15 m, from (0.75, 0, 0.13).
THESIS_CENTER = (0.60, 0.0, 0.13)
THESIS_START = (0.75, 0.0, 0.13)

#: Tool pointing down, tilted 30° about base y: keeps the 6-DOF IRB 1600 away from the
#: wrist singularity (q5 = 0) that the exactly-vertical tool crosses on this circle.
TILTED_DOWN = pin.utils.rotate("y", np.radians(30.0)) @ TOOL_DOWN


def _inertial(mass: float, com: tuple[float, float, float], ixx: float, iyy: float,
              izz: float) -> str:
    return (f'<inertial><origin xyz="{com[0]} {com[1]} {com[2]}" rpy="0 0 0"/>'
            f'<mass value="{mass}"/><inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" '
            f'iyz="0" izz="{izz}"/></inertial>')


def arm_urdf(*, with_inertials: bool = True, effort: float = 200.0,
             payload: float | None = None) -> str:
    """A 3-DOF elbow arm (yaw, pitch, pitch), link lengths 0.4 and 0.3 m, tool0 at the end."""
    def inert(*args: float | tuple[float, float, float]) -> str:
        return _inertial(*args) if with_inertials else ""  # type: ignore[arg-type]

    links = [
        ("base_link", _inertial(5.0, (0, 0, 0.05), 0.05, 0.05, 0.05)),
        ("link_1", inert(4.0, (0.0, 0.0, 0.1), 0.03, 0.03, 0.02)),
        ("link_2", inert(3.0, (0.2, 0.0, 0.0), 0.005, 0.045, 0.045)),
        ("link_3", inert(2.0, (0.15, 0.0, 0.0), 0.002, 0.017, 0.017)),
        ("tool0", ""),
    ]
    joints = [
        ("joint_1", "base_link", "link_1", "0 0 0.3", "0 0 1"),
        ("joint_2", "link_1", "link_2", "0 0 0.2", "0 1 0"),
        ("joint_3", "link_2", "link_3", "0.4 0 0", "0 1 0"),
    ]
    parts = ['<?xml version="1.0"?>', '<robot name="test_arm">']
    parts += [f'<link name="{n}">{i}</link>' for n, i in links]
    for name, parent, child, xyz, axis in joints:
        parts.append(
            f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>'
            f'<limit lower="-3.0" upper="3.0" effort="{effort}" velocity="3.0"/></joint>'
        )
    parts.append('<joint name="tool0_joint" type="fixed"><parent link="link_3"/>'
                 '<child link="tool0"/><origin xyz="0.3 0 0" rpy="0 0 0"/></joint>')
    if payload is not None:
        inertial = _inertial(payload, (0.0, 0.0, 0.05), 0.001, 0.001, 0.001)
        parts.append(f'<link name="payload">{inertial}</link>')
        parts.append('<joint name="payload_joint" type="fixed"><parent link="tool0"/>'
                     '<child link="payload"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>')
    parts.append("</robot>")
    return "\n".join(parts)



def banded_fd(ev: Callable[[np.ndarray], Any], b: np.ndarray, idx: np.ndarray,
              h: float = 1e-7) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The banded solver's gradient and Hessian at b, and their central differences.

    Args:
        ev: b ↦ the solver's ``_Eval`` at b (``f``, ``grad_f``, ``hess_f``).
        b: the point, (N,).
        idx: the unknowns to differentiate along, (K,).
        h: the difference step.

    Returns:
        ``(e0, g, hess, g_fd, h_fd)``: the evaluation at b, its gradient (N,) and dense
        Hessian (N, N) (expanded from the lower band), the differenced gradient (K,) and
        Hessian rows (K, N).
    """
    from joulepath.timelaw.solvers import banded_ipm

    n = b.size
    e0 = ev(b)
    g = e0.grad_f(n)
    band = banded_ipm._Band(n)
    e0.hess_f(band)
    hess = (np.diag(band.ab[0]) + np.diag(band.ab[1, :-1], -1) + np.diag(band.ab[1, :-1], 1)
            + np.diag(band.ab[2, :-2], -2) + np.diag(band.ab[2, :-2], 2))
    eye = np.eye(n)
    pairs = [(ev(b + h * eye[i]), ev(b - h * eye[i])) for i in idx]
    g_fd = np.array([(p.f - m.f) / (2 * h) for p, m in pairs])
    h_fd = np.array([(p.grad_f(n) - m.grad_f(n)) / (2 * h) for p, m in pairs])
    return e0, g, hess, g_fd, h_fd


def ur5_like_urdf() -> str:
    """A 6-DOF arm with UR5 geometry (DH: d1 0.0892, a2 0.425, a3 0.392, d4 0.109,
    d5 0.0947, d6 0.0823 m) and UR5-like masses, without meshes; ``tool0`` at the flange."""
    links = [
        ("base_link", _inertial(4.0, (0, 0, 0), 0.0044, 0.0044, 0.0072)),
        ("shoulder_link", _inertial(3.7, (0, 0, 0), 0.015, 0.015, 0.0104)),
        ("upper_arm_link", _inertial(8.393, (-0.2125, 0.0, 0.136), 0.0151, 0.134, 0.134)),
        ("forearm_link", _inertial(2.275, (-0.196, 0.0, 0.0165), 0.0041, 0.0312, 0.0312)),
        ("wrist_1_link", _inertial(1.219, (0, 0, 0), 0.002, 0.002, 0.0022)),
        ("wrist_2_link", _inertial(1.219, (0, 0, 0), 0.0018, 0.0018, 0.0022)),
        ("wrist_3_link", _inertial(0.1879, (0, 0, -0.0153), 8.1e-5, 8.1e-5, 1.3e-4)),
        ("tool0", ""),
    ]
    half_pi = "1.5707963267948966"
    joints = [
        ("shoulder_pan_joint", "base_link", "shoulder_link", "0 0 0.089159", "0 0 0", 150),
        ("shoulder_lift_joint", "shoulder_link", "upper_arm_link", "0 0 0",
         f"{half_pi} 0 0", 150),
        ("elbow_joint", "upper_arm_link", "forearm_link", "-0.425 0 0", "0 0 0", 150),
        ("wrist_1_joint", "forearm_link", "wrist_1_link", "-0.39225 0 0.10915", "0 0 0", 28),
        ("wrist_2_joint", "wrist_1_link", "wrist_2_link", "0 -0.09465 0", f"{half_pi} 0 0",
         28),
        ("wrist_3_joint", "wrist_2_link", "wrist_3_link", "0 0.0823 0",
         f"{half_pi} 3.141592653589793 3.141592653589793", 28),
    ]
    parts = ['<?xml version="1.0"?>', '<robot name="ur5_like">']
    parts += [f'<link name="{n}">{i}</link>' for n, i in links]
    for name, parent, child, xyz, rpy, effort in joints:
        parts.append(
            f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="0 0 1"/>'
            f'<limit lower="-6.283" upper="6.283" effort="{effort}" velocity="3.1416"/>'
            '</joint>')
    parts.append('<joint name="tool0_joint" type="fixed"><parent link="wrist_3_link"/>'
                 '<child link="tool0"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>')
    parts.append("</robot>")
    return "\n".join(parts)


#: UR5 torque limits scaled by 0.28 (150 → 42, 28 → 7.84 N·m), so that RNEA plus
#: friction binds; viscous friction large enough to matter at those speeds.
UR5_SIDECAR = """
limits:
  shoulder_pan_joint: {torque: 42.0}
  shoulder_lift_joint: {torque: 42.0}
  elbow_joint: {torque: 42.0}
  wrist_1_joint: {torque: 7.84}
  wrist_2_joint: {torque: 7.84}
  wrist_3_joint: {torque: 7.84}
friction:
  shoulder_pan_joint: {type: coulomb_viscous, fc: 3.0, fv: 10.0}
  shoulder_lift_joint: {type: coulomb_viscous, fc: 3.0, fv: 10.0}
  elbow_joint: {type: coulomb_viscous, fc: 3.0, fv: 10.0}
  wrist_1_joint: {type: coulomb_viscous, fc: 0.8, fv: 2.0}
  wrist_2_joint: {type: coulomb_viscous, fc: 0.8, fv: 2.0}
  wrist_3_joint: {type: coulomb_viscous, fc: 0.8, fv: 2.0}
"""

#: A pose of the UR5-like arm away from singularities (elbow up, tool down) [rad].
UR5_Q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])


def _frozen_torque_class() -> Any:
    import toppra.constraint as tc
    from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

    class FrozenTorque(tc.LinearConstraint):
        """Rows a u + b x + c ≤ 0 per node (N, F), on both ends of every interval."""

        def __init__(self, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> None:
            super().__init__()
            self.set_discretization_type(tc.DiscretizationType.Interpolation)
            self.identical = True
            self._rows = (a, b, c)

        def compute_constraint_params(self, path: Any, gridpoints: np.ndarray,
                                      *args: Any, **kwargs: Any) -> tuple[Any, ...]:
            a, b, c = self._rows
            f = a.shape[1]
            return canlinear_colloc_to_interpolate(a, b, c, np.eye(f), np.zeros(f), None,
                                                   None, gridpoints, identical=True)

    return FrozenTorque


def fixed_point_toppra_t_min(problem: Problem, iterations: int = 80
                             ) -> tuple[float, np.ndarray]:
    """T_min by toppra with the friction torque frozen per node, to a fixed point.

    An oracle independent of joulepath's time-optimal rows: toppra's own velocity
    constraint and solver; friction from the robot's exact law at the previous iterate's
    node speeds (damped iteration), with the requirement where friction jumps inside an
    interval written here on its own (a joint reversing between two nodes needs the limit
    with friction of either sign, a rest end with every friction value of its first
    interval). Rest-to-rest, no acceleration limits (the tests' sidecars set none).

    Returns:
        (T_min [s], b (N,) [m²/s²]).
    """
    import toppra.algorithm as talgo
    import toppra.constraint as tc

    from joulepath.timelaw.methods.time_optimal import _toppra_path

    _FrozenTorque = _frozen_torque_class()  # noqa: N806

    jp, dyn, lim, robot = problem.path, problem.dynamics, problem.joint_limits, problem.robot
    n, dof = jp.n, jp.dof
    grid = np.array(problem.s)
    flips = np.sign(jp.dq[:-1]) != np.sign(jp.dq[1:])
    reverse = np.zeros((n, dof), dtype=bool)
    reverse[:-1] |= flips
    reverse[1:] |= flips
    level = np.array([f.coulomb(1) for f in robot.friction])
    vel = tc.JointVelocityConstraint(np.column_stack([-lim.qd_max, lim.qd_max]))
    b = np.zeros(n)
    t_prev = np.inf
    for it in range(iterations):
        v = jp.dq * np.sqrt(b)[:, None]
        # at rest: the moving side's friction (the direction of q')
        phi = robot.friction_torque(np.where(v != 0.0, v, 1e-12 * np.sign(jp.dq)))
        up, down = phi.copy(), phi.copy()
        mag = np.maximum(np.abs(phi), level)
        up[reverse], down[reverse] = mag[reverse], -mag[reverse]
        for k, nb in ((0, 1), (n - 1, n - 2)):  # rest ends
            values = np.stack([phi[k], np.zeros(dof), phi[nb]])
            up[k] = np.where(reverse[k], up[k], values.max(axis=0))
            down[k] = np.where(reverse[k], down[k], values.min(axis=0))
        a = np.hstack([dyn.m, -dyn.m])
        bb = np.hstack([dyn.c, -dyn.c])
        c = np.hstack([dyn.g + up - lim.tau_max, -lim.tau_max - dyn.g - down])

        algo = talgo.TOPPRA([vel, _FrozenTorque(a, bb, c)], _toppra_path(jp), gridpoints=grid,
                            parametrizer="ParametrizeConstAccel")
        algo.compute_parameterization(0.0, 0.0)
        assert algo.problem_data.sd_vec is not None, (it, algo.problem_data.return_code)
        b_new = np.maximum(algo.problem_data.sd_vec ** 2, 0.0)
        t = float(np.sum(2.0 * np.diff(grid) / (np.sqrt(b_new[1:]) + np.sqrt(b_new[:-1]))))
        if abs(t - t_prev) <= 1e-10 * t:
            return t, b_new
        t_prev = t
        b = b + 0.5 * (b_new - b)  # damped: friction frozen at a faster profile can
        # leave no controllable speed at all
    raise AssertionError(f"the oracle's fixed point did not settle in {iterations} iterations")


def strict_json(path: Any) -> Any:
    """A JSON file parsed as JSON.parse would: a bare NaN or Infinity fails the test."""
    import json
    from pathlib import Path

    def refuse(token: str) -> None:
        raise AssertionError(f"{path}: {token} is not JSON (JSON.parse refuses it)")

    return json.loads(Path(path).read_text(encoding="utf-8"), parse_constant=refuse)


def panda_like_urdf() -> str:
    """A 7-DOF arm with Franka Panda kinematics (modified DH: d1 0.333, d3 0.316,
    a4 0.0825, a5 −0.0825, d5 0.384, a7 0.088, flange 0.107 m), Panda-like masses and
    joint limits, and a gripper: two prismatic fingers off the chain to ``flange``."""
    half = "1.5707963267948966"
    links = [
        ("link0", _inertial(2.9, (-0.025, 0, 0.06), 0.01, 0.01, 0.01)),
        ("link1", _inertial(4.97, (0.0, -0.04, -0.1), 0.70, 0.70, 0.01)),
        ("link2", _inertial(0.65, (0.0, -0.1, 0.03), 0.008, 0.003, 0.008)),
        ("link3", _inertial(3.23, (0.03, 0.04, -0.07), 0.037, 0.036, 0.011)),
        ("link4", _inertial(3.59, (-0.05, 0.1, 0.03), 0.026, 0.020, 0.028)),
        ("link5", _inertial(1.23, (-0.01, 0.04, -0.1), 0.036, 0.029, 0.009)),
        ("link6", _inertial(1.67, (0.06, -0.01, 0.01), 0.002, 0.004, 0.005)),
        ("link7", _inertial(0.74, (0.01, 0.01, 0.08), 0.013, 0.010, 0.006)),
        ("flange", ""),
        ("hand", _inertial(0.73, (0, 0, 0.03), 0.001, 0.0025, 0.0017)),
        ("left_finger", _inertial(0.015, (0, 0.01, 0.02), 2e-6, 2e-6, 1e-6)),
        ("right_finger", _inertial(0.015, (0, -0.01, 0.02), 2e-6, 2e-6, 1e-6)),
    ]
    # (name, parent, child, xyz, rpy, lower, upper, velocity, effort)
    joints = [
        ("joint1", "link0", "link1", "0 0 0.333", "0 0 0", -2.8973, 2.8973, 2.175, 87),
        ("joint2", "link1", "link2", "0 0 0", f"-{half} 0 0", -1.7628, 1.7628, 2.175, 87),
        ("joint3", "link2", "link3", "0 -0.316 0", f"{half} 0 0", -2.8973, 2.8973, 2.175, 87),
        ("joint4", "link3", "link4", "0.0825 0 0", f"{half} 0 0", -3.0718, -0.0698, 2.175,
         87),
        ("joint5", "link4", "link5", "-0.0825 0.384 0", f"-{half} 0 0", -2.8973, 2.8973,
         2.61, 12),
        ("joint6", "link5", "link6", "0 0 0", f"{half} 0 0", -0.0175, 3.7525, 2.61, 12),
        ("joint7", "link6", "link7", "0.088 0 0", f"{half} 0 0", -2.8973, 2.8973, 2.61, 12),
    ]
    parts = ['<?xml version="1.0"?>', '<robot name="panda_like">']
    parts += [f'<link name="{n}">{i}</link>' for n, i in links]
    for name, parent, child, xyz, rpy, lo, hi, vel, effort in joints:
        parts.append(
            f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="0 0 1"/>'
            f'<limit lower="{lo}" upper="{hi}" effort="{effort}" velocity="{vel}"/></joint>')
    parts.append('<joint name="flange_joint" type="fixed"><parent link="link7"/>'
                 '<child link="flange"/><origin xyz="0 0 0.107" rpy="0 0 0"/></joint>')
    parts.append('<joint name="hand_joint" type="fixed"><parent link="flange"/>'
                 '<child link="hand"/><origin xyz="0 0 0" rpy="0 0 -0.785398"/></joint>')
    for name, child, axis in (("finger_joint1", "left_finger", "0 1 0"),
                              ("finger_joint2", "right_finger", "0 -1 0")):
        parts.append(
            f'<joint name="{name}" type="prismatic"><parent link="hand"/>'
            f'<child link="{child}"/><origin xyz="0 0 0.0584" rpy="0 0 0"/>'
            f'<axis xyz="{axis}"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/>'
            '</joint>')
    parts.append("</robot>")
    return "\n".join(parts)


#: Panda-like sidecar: acceleration limits, friction and the fingers' opening.
PANDA_SIDECAR = """
flange_frame: flange
limits:
  joint1: {acceleration: 15.0}
  joint2: {acceleration: 7.5}
  joint3: {acceleration: 10.0}
  joint4: {acceleration: 12.5}
  joint5: {acceleration: 15.0}
  joint6: {acceleration: 20.0}
  joint7: {acceleration: 20.0}
friction:
  joint1: {type: coulomb_viscous, fc: 0.5, fv: 0.3}
  joint2: {type: coulomb_viscous, fc: 0.5, fv: 0.3}
  joint3: {type: coulomb_viscous, fc: 0.5, fv: 0.3}
  joint4: {type: coulomb_viscous, fc: 0.5, fv: 0.3}
  joint5: {type: coulomb_viscous, fc: 0.2, fv: 0.1}
  joint6: {type: coulomb_viscous, fc: 0.2, fv: 0.1}
  joint7: {type: coulomb_viscous, fc: 0.2, fv: 0.1}
  finger_joint1: {type: coulomb_viscous, fc: 1.0, fv: 1.0}
hold:
  finger_joint1: 0.02
  finger_joint2: 0.02
"""

#: The Panda's "ready" pose [rad].
PANDA_READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


# --- small robot programs (tests/test_program_zones.py, tests/test_program_flyby.py) ---

#: The programs' home joints [rad] (IRB 1600, wrist bent 30° off its singularity).
CELL_Q0 = np.radians([0.0, 0.0, 0.0, 0.0, 30.0, 0.0])
#: Above the part and at the part, tool down [m] (base frame).
CELL_ABOVE = np.array([0.65, -0.25, 0.45])
CELL_DOWN = np.array([0.65, -0.25, 0.33])


def cell_source(line: int) -> Source:
    """A step's source line in the test programs' module ``cell.mod``."""
    return Source("cell.mod", line, 5)


def controller_plan(bl: Baseline, idle: float = 0.0) -> ProgramPlan:
    """The baseline's own laws as a plan (what the exports write), ``idle`` [s] at the end."""
    return ProgramPlan(bl, [MovePlan(mb, mb.problem, mb.solution,
                                     Front(np.array([mb.time]), np.array([mb.energy])))
                            for mb in bl.moves],
                       [WaitPlan(w, w.duration, False, w.energy)
                        for w in [*bl.waits, dataclasses.replace(bl.idle, duration=idle)]])


#: ``joulepath program``'s two-station scenario (two air moves and a wait, takt 2.5 s),
#: shared by the command's tests (test_program_plan.py, test_program_parallel.py).
TWO_STATIONS_YAML = """\
name: two_stations
robot: {builtin: irb1600}
program:
  takt: 2.5 s
  start: [0 deg, 0 deg, 0 deg, 0 deg, 30 deg, 0 deg]
  steps:
    - air: {to: {joints: [40 deg, 10 deg, 5 deg, 0 deg, 30 deg, 0 deg]}, speed: 1 m/s}
    - wait: {duration: 0.2 s}
    - air: {to: {joints: [0 deg, 0 deg, 0 deg, 0 deg, 30 deg, 0 deg]}, speed: 1 m/s}
energy_model: electrical
electrical: {regeneration: regen}
cycle_time: {kind: industrial}
limits: {jerk: off}  # a 30-point grid's S-curves are slow (test_program_jerk.py)
"""
