"""Abstract Cartesian TCP path parameterised by arc length."""

from __future__ import annotations

import numbers
from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import ArrayLike

from joulepath._validation import check_array
from joulepath.errors import InvalidInput
from joulepath.path._types import FloatArray
from joulepath.path.constant import ConstantOrientation
from joulepath.path.orientation import OrientationLaw

S_TOL = 1e-9
"""Arc lengths this far [m] outside ``[0, length]`` are accepted and clipped."""


class CartesianPath(ABC):
    """A TCP path ``p(s)``, ``R(s)`` parameterised by arc length ``s`` in ``[0, length]`` [m].

    Positions and their exact derivatives come from the geometry of the subclass;
    orientations from the :class:`OrientationLaw` given as ``orientation=`` (default: a
    :class:`ConstantOrientation` with the tool pointing down).

    Every evaluation method takes ``s`` as a scalar or an array of shape (N,) and returns
    arrays whose first axis has length N (N = 1 for a scalar). Arc lengths more than
    :data:`S_TOL` outside ``[0, length]`` raise :class:`InvalidInput`.

    Subclasses implement :attr:`length`, :meth:`_position`, :meth:`_d1` and :meth:`_d2` on
    validated 1-D arrays, and call :meth:`_attach_orientation` at the end of ``__init__``.
    """

    _orientation: OrientationLaw

    # ------------------------------------------------------------------ geometry interface
    @property
    @abstractmethod
    def length(self) -> float:
        """Total arc length [m]."""

    @abstractmethod
    def _position(self, s: FloatArray) -> FloatArray:
        """Positions at validated arc lengths, shape (N,) -> (N, 3) [m]."""

    @abstractmethod
    def _d1(self, s: FloatArray) -> FloatArray:
        """Unit tangents dp/ds at validated arc lengths, (N,) -> (N, 3)."""

    @abstractmethod
    def _d2(self, s: FloatArray) -> FloatArray:
        """Curvature vectors d2p/ds2 at validated arc lengths, (N,) -> (N, 3) [1/m]."""

    # ------------------------------------------------------------------ orientation plumbing
    def _attach_orientation(self, orientation: OrientationLaw | None) -> None:
        """Validate ``orientation`` against :attr:`length` and store the bound law."""
        law = ConstantOrientation() if orientation is None else orientation
        if not isinstance(law, OrientationLaw):
            raise InvalidInput(
                "orientation",
                "an OrientationLaw (ConstantOrientation, InterpolatedOrientation) or None",
                type(orientation).__name__,
            )
        self._orientation = law.bind(self.length)

    @property
    def orientation(self) -> OrientationLaw:
        """The orientation law in use, bound to this path's length."""
        return self._orientation

    @property
    def breakpoints(self) -> FloatArray:
        """Arc lengths where d2 (curvature) or the orientation law may jump, incl. 0 and length.

        Shape (M,), sorted, in metres. Finite differences and integrators should not step
        across these.
        """
        return np.array([0.0, self.length])

    # ------------------------------------------------------------------ public evaluation
    def _check_s(self, s: ArrayLike) -> FloatArray:
        a = check_array(s, "s")
        if a.ndim > 1:
            raise InvalidInput("s", "a scalar or an array of shape (N,)", f"shape {a.shape}")
        a = a.reshape(-1)
        length = self.length
        bad = (a < -S_TOL) | (a > length + S_TOL)
        if np.any(bad):
            raise InvalidInput(
                "s",
                f"arc lengths in [0, {length:.9g}] m",
                f"{a[bad][0]:.9g} m",
            )
        return np.clip(a, 0.0, length)

    def position(self, s: ArrayLike) -> FloatArray:
        """Return TCP positions in the base frame.

        Args:
            s: arc lengths [m], scalar or shape (N,).

        Returns:
            Positions [m], shape (N, 3).

        Raises:
            InvalidInput: s not finite, not 0-D/1-D, or outside ``[0, length]``.
        """
        return self._position(self._check_s(s))

    def d1(self, s: ArrayLike) -> FloatArray:
        """Return the unit tangent ``dp/ds``.

        Args:
            s: arc lengths [m], scalar or shape (N,).

        Returns:
            Unit tangents (dimensionless), shape (N, 3).
        """
        return self._d1(self._check_s(s))

    def d2(self, s: ArrayLike) -> FloatArray:
        """Return ``d2p/ds2`` (curvature times principal normal).

        Args:
            s: arc lengths [m], scalar or shape (N,).

        Returns:
            Curvature vectors [1/m], shape (N, 3); orthogonal to :meth:`d1`.
        """
        return self._d2(self._check_s(s))

    def rotation(self, s: ArrayLike) -> FloatArray:
        """Return the TCP orientation in the base frame.

        Args:
            s: arc lengths [m], scalar or shape (N,).

        Returns:
            Rotation matrices, shape (N, 3, 3).
        """
        return self._orientation.rotation(self._check_s(s))

    def omega(self, s: ArrayLike) -> FloatArray:
        """Return the angular rate per arc length in the base frame.

        Args:
            s: arc lengths [m], scalar or shape (N,).

        Returns:
            ``omega`` with ``dR/ds = skew(omega) @ R`` [rad/m], shape (N, 3).
        """
        return self._orientation.omega(self._check_s(s))

    def omega_d(self, s: ArrayLike) -> FloatArray:
        """Return ``d omega / ds``.

        Args:
            s: arc lengths [m], scalar or shape (N,).

        Returns:
            Angular acceleration per arc length squared [rad/m^2], shape (N, 3).
        """
        return self._orientation.omega_d(self._check_s(s))

    def grid(self, n: int) -> FloatArray:
        """Return ``n`` uniformly spaced arc lengths from 0 to :attr:`length` inclusive.

        Args:
            n: number of samples, >= 2.

        Returns:
            Arc lengths [m], shape (n,).

        Raises:
            InvalidInput: ``n`` is not an integer >= 2.
        """
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 2:
            raise InvalidInput("n", "an integer >= 2", repr(n))
        return np.linspace(0.0, self.length, int(n))

    @property
    def start_point(self) -> FloatArray:
        """Position at s = 0 [m], shape (3,)."""
        return self._position(np.zeros(1))[0]

    @property
    def end_point(self) -> FloatArray:
        """Position at s = length [m], shape (3,)."""
        return self._position(np.array([self.length]))[0]
