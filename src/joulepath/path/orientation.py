"""Abstract orientation law: the TCP rotation as a function of arc length."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import ArrayLike

from joulepath.path._types import FloatArray


def as_s_array(s: ArrayLike) -> FloatArray:
    """Return arc length(s) as a 1-D float array (a scalar becomes shape (1,))."""
    return np.atleast_1d(np.asarray(s, dtype=float)).reshape(-1)


class OrientationLaw(ABC):
    """TCP orientation ``R(s)`` along a path, with its exact first and second derivatives.

    The angular rate is expressed per metre of arc length in the base frame:
    ``dR/ds = skew(omega(s)) @ R(s)``.

    A law is given to a path with ``orientation=``; the path calls :meth:`bind` with its
    length, which validates the law against the path (and may return a new law).
    """

    @abstractmethod
    def rotation(self, s: ArrayLike) -> FloatArray:
        """Return the TCP orientation in the base frame.

        Args:
            s: arc lengths [m], shape (N,) or scalar.

        Returns:
            Rotation matrices, shape (N, 3, 3).
        """

    @abstractmethod
    def omega(self, s: ArrayLike) -> FloatArray:
        """Return the angular rate per arc length in the base frame.

        Args:
            s: arc lengths [m], shape (N,) or scalar.

        Returns:
            ``omega`` with ``dR/ds = skew(omega) @ R`` [rad/m], shape (N, 3).
        """

    @abstractmethod
    def omega_d(self, s: ArrayLike) -> FloatArray:
        """Return the derivative of :meth:`omega` with respect to arc length.

        Args:
            s: arc lengths [m], shape (N,) or scalar.

        Returns:
            ``d omega / ds`` [rad/m^2], shape (N, 3).
        """

    def bind(self, length: float) -> OrientationLaw:
        """Check the law against a path of the given length and return the law to use.

        Args:
            length: the path's arc length [m].

        Returns:
            The law to evaluate on ``[0, length]`` (``self`` unless overridden).

        Raises:
            InvalidInput: the law does not fit a path of that length.
        """
        return self
