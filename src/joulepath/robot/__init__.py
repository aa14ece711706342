"""The robot model: Pinocchio model, TCP, limits, friction and drive data."""

from joulepath.robot.inertia import ImplausibleInertiaWarning, LinkInertial, check_inertial
from joulepath.robot.limits import Drive, JointLimits
from joulepath.robot.robot import Payload, Robot

__all__ = [
    "Drive",
    "ImplausibleInertiaWarning",
    "JointLimits",
    "LinkInertial",
    "Payload",
    "Robot",
    "check_inertial",
]
