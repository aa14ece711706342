"""Build a Pinocchio model from a Denavit–Hartenberg table."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from joulepath.errors import InvalidInput
from joulepath.kinematics.dh import DHTable
from joulepath.robot.inertia import LinkInertial, check_inertial


def _rz(theta: float) -> pin.SE3:
    return pin.SE3(pin.utils.rotate("z", theta), np.zeros(3))


def _rx(alpha: float) -> pin.SE3:
    return pin.SE3(pin.utils.rotate("x", alpha), np.zeros(3))


def _tz(d: float) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([0.0, 0.0, d]))


def _tx(a: float) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([a, 0.0, 0.0]))


def model_from_dh(
    dh: DHTable,
    links: Sequence[LinkInertial],
    joint_names: Sequence[str] | None = None,
    gravity: Sequence[float] = (0.0, 0.0, -9.81),
) -> pin.Model:
    """Pinocchio model of a revolute chain described by a DH table.

    Joint i turns about the z axis of DH frame i−1 (standard) or of frame i (modified);
    its value is q_i = θ_i − θ_offset_i. Each link's inertial data is given in DH
    frame i (the frame that moves with link i). Frames named ``link{i}`` (DH frame i)
    and ``flange`` (the last DH frame) are added as operational frames.

    Args:
        dh: the DH table (n rows) and its convention.
        links: n inertial records, each in DH frame i.
        joint_names: n names; default ``joint_1`` … ``joint_n``.
        gravity: gravity vector in the base frame [m/s²].

    Returns:
        The model, with n revolute joints.
    """
    n = len(dh.a)
    if len(links) != n:
        raise InvalidInput("links", f"{n} inertial records (one per DH row)", f"{len(links)}")
    names = list(joint_names) if joint_names is not None else [f"joint_{i + 1}" for i in range(n)]
    if len(names) != n:
        raise InvalidInput("joint_names", f"{n} names", f"{len(names)}")
    model = pin.Model()
    model.name = "dh_robot"
    model.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
    parent = 0
    parent_frame = 0
    tail = pin.SE3.Identity()  # joint frame i-1 -> DH frame i-1
    modified = dh.convention == "modified"
    for i in range(n):
        a, alpha, d, off = (float(dh.a[i]), float(dh.alpha[i]), float(dh.d[i]),
                            float(dh.theta_offset[i]))
        if modified:
            # A_i = Rx(α_{i-1}) Tx(a_{i-1}) Rz(θ_i) Tz(d_i); Rz and Tz commute.
            placement = tail * _rx(alpha) * _tx(a) * _tz(d) * _rz(off)
            link_frame = pin.SE3.Identity()
        else:
            # A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i): the joint turns first.
            placement = tail * _rz(off)
            link_frame = _tz(d) * _tx(a) * _rx(alpha)
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, names[i])
        # Pinocchio's algorithms (buildReducedModel among them) expect a JOINT frame per
        # joint and frames parented to it.
        jframe = model.addJointFrame(jid, parent_frame)
        li = links[i]
        if li.mass != 0.0 or np.any(li.inertia != 0.0):
            # Pinocchio refuses some of these with a bare RuntimeError: say which link.
            # The plausibility warning comes once, from the Robot built on this model.
            check_inertial(f"link{i + 1}", li.mass, li.com, li.inertia, plausibility=False)
        inertia = pin.Inertia(li.mass, li.com, li.inertia)
        model.appendBodyToJoint(jid, link_frame.act(inertia), pin.SE3.Identity())
        parent_frame = model.addFrame(
            pin.Frame(f"link{i + 1}", jid, jframe, link_frame, pin.FrameType.BODY))
        tail = link_frame
        parent = jid
    model.addFrame(pin.Frame("flange", parent, parent_frame, pin.SE3.Identity() * tail,
                             pin.FrameType.OP_FRAME))
    return model
