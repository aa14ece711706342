"""Test helpers importable from test modules (conftest.py holds the fixtures)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from joulepath.joint_path import JointPath
from joulepath.path import TOOL_DOWN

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
    from joulepath.timelaw import banded_ipm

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
