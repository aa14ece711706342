"""Orientation interpolated between knot rotations with a quintic smoothstep."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from joulepath._validation import check_array, check_rotation
from joulepath.errors import InvalidInput
from joulepath.path._so3 import exp_map, log_map, nearest_rotation
from joulepath.path._types import FloatArray
from joulepath.path.orientation import OrientationLaw, as_s_array

_LENGTH_RTOL = 1e-9


class InterpolatedOrientation(OrientationLaw):
    """Piecewise slerp between knot rotations, timed by a quintic smoothstep in s.

    Between knots ``s_k`` and ``s_{k+1}`` the rotation is
    ``R(s) = exp(sigma(tau) [w_k]x) @ R_k`` with ``w_k = log(R_{k+1} R_k^T)`` (the shortest
    rotation, angle <= pi), ``tau = (s - s_k) / (s_{k+1} - s_k)`` and
    ``sigma(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5``. Hence the orientation is C2 in s, and
    ``omega = w_k sigma'(tau) / (s_{k+1} - s_k)`` vanishes at every knot, as does ``omega_d``.

    Args:
        s_knots: knot arc lengths [m], shape (K,), K >= 2, strictly increasing, first 0; the
            last must equal the path length (checked when the law is given to a path). With
            ``fractions=True`` they are fractions of the path length, first 0, last 1.
        rotations: TCP orientations in the base frame at the knots, shape (K, 3, 3); each is
            re-orthonormalised after the check (tolerance 1e-6).
        fractions: interpret ``s_knots`` as fractions of the path length.

    Raises:
        InvalidInput: wrong shapes, knots not strictly increasing or not starting at 0, a
            matrix that is not a rotation.
    """

    def __init__(
        self, s_knots: ArrayLike, rotations: ArrayLike, *, fractions: bool = False
    ) -> None:
        k = check_array(s_knots, "s_knots", (None,))
        if k.shape[0] < 2:
            raise InvalidInput("s_knots", "at least 2 knots", f"{k.shape[0]}")
        r = check_array(rotations, "rotations", (k.shape[0], 3, 3))
        if not np.all(np.diff(k) > 0):
            raise InvalidInput("s_knots", "strictly increasing arc lengths", str(k.tolist()))
        if abs(k[0]) > 1e-12:
            raise InvalidInput("s_knots", "a first knot at 0", f"{k[0]:.6g}")
        if fractions and abs(k[-1] - 1.0) > 1e-12:
            raise InvalidInput("s_knots", "fractions ending at 1 (fractions=True)", f"{k[-1]:.6g}")
        k[0] = 0.0
        if fractions:
            k[-1] = 1.0
        self.fractions = bool(fractions)
        self.s_knots: FloatArray = k
        self.rotations: FloatArray = np.stack(
            [nearest_rotation(check_rotation(r[i], f"rotations[{i}]")) for i in range(len(k))]
        )
        # Base-frame rotation vectors from knot k to knot k+1.
        rel = np.einsum("kij,klj->kil", self.rotations[1:], self.rotations[:-1])
        self._w: FloatArray = log_map(rel)
        self._ds: FloatArray = np.diff(k)

    def bind(self, length: float) -> InterpolatedOrientation:
        """Check (or, for fractions, scale) the knots against a path of ``length`` metres.

        Raises:
            InvalidInput: the last knot differs from the path length.
        """
        if self.fractions:
            return InterpolatedOrientation(self.s_knots * length, self.rotations)
        last = self.s_knots[-1]
        if abs(last - length) > _LENGTH_RTOL * max(1.0, length):
            raise InvalidInput(
                "s_knots",
                f"a last knot equal to the path length {length:.12g} m "
                "(or pass fractions=True)",
                f"{last:.12g} m",
            )
        out = InterpolatedOrientation(self.s_knots, self.rotations)
        out.s_knots[-1] = length
        out._ds = np.diff(out.s_knots)
        return out

    def _locate(self, s: ArrayLike) -> tuple[np.ndarray, FloatArray, FloatArray]:
        sv = as_s_array(s)
        idx = np.clip(np.searchsorted(self.s_knots, sv, side="right") - 1, 0, len(self._ds) - 1)
        ds = self._ds[idx]
        tau = np.clip((sv - self.s_knots[idx]) / ds, 0.0, 1.0)
        return idx, tau, ds

    def rotation(self, s: ArrayLike) -> FloatArray:
        """Return the interpolated rotations, shape (N, 3, 3)."""
        idx, tau, _ = self._locate(s)
        sigma = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        out: FloatArray = exp_map(sigma[:, None] * self._w[idx]) @ self.rotations[idx]
        return out

    def omega(self, s: ArrayLike) -> FloatArray:
        """Return the base-frame angular rate per arc length [rad/m], shape (N, 3)."""
        idx, tau, ds = self._locate(s)
        dsigma = 30.0 * tau**2 * (1.0 - tau) ** 2
        out: FloatArray = self._w[idx] * (dsigma / ds)[:, None]
        return out

    def omega_d(self, s: ArrayLike) -> FloatArray:
        """Return ``d omega / ds`` [rad/m^2], shape (N, 3)."""
        idx, tau, ds = self._locate(s)
        ddsigma = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
        out: FloatArray = self._w[idx] * (ddsigma / ds**2)[:, None]
        return out

    def __repr__(self) -> str:
        return (
            f"InterpolatedOrientation(s_knots={self.s_knots.tolist()}, "
            f"<{len(self.s_knots)} rotations>, fractions={self.fractions})"
        )
