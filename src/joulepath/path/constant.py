"""Constant TCP orientation."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from joulepath._validation import check_rotation
from joulepath.path._so3 import nearest_rotation
from joulepath.path._types import FloatArray
from joulepath.path.orientation import OrientationLaw, as_s_array

TOOL_DOWN: FloatArray = np.diag([-1.0, 1.0, -1.0])
"""Tool pointing down: tool z axis along base -z (ABB quaternion ``[0, 0, 1, 0]``), (3, 3)."""
TOOL_DOWN.setflags(write=False)


class ConstantOrientation(OrientationLaw):
    """The same TCP orientation everywhere on the path.

    Args:
        R: TCP orientation in the base frame, shape (3, 3); default :data:`TOOL_DOWN`.
            It is re-orthonormalised after the check (tolerance 1e-6).

    Raises:
        InvalidInput: ``R`` is not a rotation matrix.
    """

    def __init__(self, R: ArrayLike | None = None) -> None:
        r = TOOL_DOWN if R is None else check_rotation(R, "R")
        self.R: FloatArray = nearest_rotation(np.asarray(r, dtype=float))
        self.R.setflags(write=False)

    def rotation(self, s: ArrayLike) -> FloatArray:
        """Return ``R`` for each s, shape (N, 3, 3)."""
        n = as_s_array(s).shape[0]
        return np.broadcast_to(self.R, (n, 3, 3)).copy()

    def omega(self, s: ArrayLike) -> FloatArray:
        """Return zeros [rad/m], shape (N, 3)."""
        return np.zeros((as_s_array(s).shape[0], 3))

    def omega_d(self, s: ArrayLike) -> FloatArray:
        """Return zeros [rad/m^2], shape (N, 3)."""
        return np.zeros((as_s_array(s).shape[0], 3))

    def __repr__(self) -> str:
        return f"ConstantOrientation(R={self.R.tolist()})"
