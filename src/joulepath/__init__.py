"""joulepath: energy-optimal time laws along fixed robot paths.

The pipeline: :class:`Robot` → Cartesian path (:mod:`joulepath.path`) →
:class:`JointPath` → :class:`PathDynamics` → a time law (:class:`Profile`) →
energy (:mod:`joulepath.energy`) and a sampled :class:`Trajectory`.
"""

from joulepath.dynamics.path_dynamics import PathDynamics
from joulepath.errors import (
    InfeasibleProblem,
    InvalidInput,
    JoulepathError,
    LimitViolation,
    ModelError,
    SingularityError,
    UnreachablePoint,
)
from joulepath.joint_path import JointPath, SingularityLimits
from joulepath.profile import Profile
from joulepath.robot import Drive, JointLimits, Payload, Robot
from joulepath.trajectory import Trajectory, sample_trajectory

__version__ = "0.1.0"

__all__ = [
    "Drive",
    "InfeasibleProblem",
    "InvalidInput",
    "JointLimits",
    "JointPath",
    "JoulepathError",
    "LimitViolation",
    "ModelError",
    "PathDynamics",
    "Payload",
    "Profile",
    "Robot",
    "SingularityError",
    "SingularityLimits",
    "Trajectory",
    "UnreachablePoint",
    "__version__",
    "sample_trajectory",
]
