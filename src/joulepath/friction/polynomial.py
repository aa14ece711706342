"""Direction-dependent polynomial friction fits (thesis §4.2)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from joulepath.errors import InvalidInput
from joulepath.friction.base import FrictionModel, real_sequence, register_friction
from joulepath.friction.fitting import FitResult, FitSamples, parameter_stderr
from joulepath.friction.smooth import FloatArray, Ops, dsmooth_sign, polyder, polyval, smooth_sign


@register_friction
@dataclass(frozen=True)
class AsymmetricPolynomial(FrictionModel):
    """One polynomial per direction of motion, as identified in thesis §4.2.

    ``tau(qd) = sum_k p_k qd^k`` for ``qd > 0``, ``sum_k n_k qd^k`` for ``qd < 0``
    and ``0`` at ``qd = 0``. The thesis fits orders 5 to 7 to constant-velocity
    measurements of each joint of the IRB 1600. ``p_0`` is the Coulomb level for
    positive motion, ``n_0`` (usually negative) the one for negative motion.

    Polynomials extrapolate badly: outside :attr:`velocity_range` the polynomial
    is still evaluated, but :meth:`in_range` reports ``False`` so callers can warn.

    The smooth form blends the two sides with ``s = (1 + tanh(qd / eps)) / 2``:
    ``s P(qd) + (1 - s) N(qd)``; at ``qd = 0`` it gives ``(p_0 + n_0) / 2``.

    Attributes:
        pos_coeffs: ``p_0 .. p_K`` [N·m·(s/rad)^k], lowest order first (stored as a
            tuple), at least one.
        neg_coeffs: ``n_0 .. n_L`` likewise, for ``qd < 0``.
        velocity_range: velocities [rad/s] covered by the identification data
            (keyword-only).
    """

    type_name = "asymmetric_polynomial"

    pos_coeffs: Sequence[float]
    neg_coeffs: Sequence[float]

    def _validate(self) -> None:
        self._set("pos_coeffs", real_sequence(self.pos_coeffs, "pos_coeffs"))
        self._set("neg_coeffs", real_sequence(self.neg_coeffs, "neg_coeffs"))

    def _torque(self, x: FloatArray) -> FloatArray:
        pos = polyval(self.pos_coeffs, x)
        neg = polyval(self.neg_coeffs, x)
        return np.asarray(np.where(x > 0, pos, np.where(x < 0, neg, 0.0)))

    def _torque_smooth(self, x: Any, eps: float, ops: Ops) -> Any:
        s = 0.5 * (1.0 + smooth_sign(x, eps, ops))
        return s * polyval(self.pos_coeffs, x) + (1.0 - s) * polyval(self.neg_coeffs, x)

    def _dtorque_smooth(self, x: FloatArray, eps: float) -> FloatArray:
        s = 0.5 * (1.0 + smooth_sign(x, eps))
        ds = 0.5 * dsmooth_sign(x, eps)
        p, n = polyval(self.pos_coeffs, x), polyval(self.neg_coeffs, x)
        dp, dn = polyval(polyder(self.pos_coeffs), x), polyval(polyder(self.neg_coeffs), x)
        return np.asarray(ds * (p - n) + s * dp + (1.0 - s) * dn)

    def _magnitude(self, w: Any, direction: float, ops: Ops) -> Any:
        coeffs = self.pos_coeffs if direction > 0 else self.neg_coeffs
        x = direction * w
        poly = 0.0 * w
        for k, c in enumerate(coeffs):
            poly = poly + float(c) * x**k
        return direction * poly


    def _magnitude_derivatives(self, w: FloatArray, direction: float
                               ) -> tuple[FloatArray, FloatArray, FloatArray] | None:
        coeffs = np.asarray(self.pos_coeffs if direction > 0 else self.neg_coeffs,
                            dtype=float)
        pp = np.polynomial.polynomial
        x = direction * w
        return (np.asarray(direction * pp.polyval(x, coeffs), dtype=float),
                np.asarray(pp.polyval(x, pp.polyder(coeffs)), dtype=float),
                np.asarray(direction * pp.polyval(x, pp.polyder(coeffs, 2)), dtype=float))

    def _limit(self, direction: int) -> float:
        return self.pos_coeffs[0] if direction > 0 else self.neg_coeffs[0]

    @classmethod
    def fit(
        cls,
        qd: npt.ArrayLike,
        tau: npt.ArrayLike,
        order: int | tuple[int, int],
        *,
        min_speed: float = 0.0,
        velocity_range: tuple[float, float] | None = None,
    ) -> FitResult[AsymmetricPolynomial]:
        """Least-squares polynomial fit of each direction separately.

        Samples with ``qd > min_speed`` determine ``p``, those with
        ``qd < -min_speed`` determine ``n``. The Vandermonde columns are scaled to
        unit norm before solving, so orders 5-7 over a few rad/s stay well
        conditioned.

        Args:
            qd: measured joint velocities [rad/s], shape (n,); both signs needed.
            tau: measured friction torques [N·m], shape (n,).
            order: polynomial order for both directions, or ``(positive, negative)``.
            min_speed: ignore samples with ``|qd| <= min_speed`` [rad/s] (samples at
                rest are always ignored).
            velocity_range: ``velocity_range`` of the result; default: the span of
                the samples used.

        Returns:
            The model, residual RMS over both directions [N·m] and standard errors
            with keys ``"p0" .. "pK"`` and ``"n0" .. "nL"``.

        Raises:
            InvalidInput: bad shapes, values or order, or a direction with no more
                samples than coefficients.
        """
        data = FitSamples.of(qd, tau, min_speed)
        v, t = data.qd, data.tau
        orders = order if isinstance(order, tuple) else (order, order)
        if len(orders) != 2:
            raise InvalidInput("order", "an int or a pair (positive, negative)", repr(order))
        for o in orders:
            if isinstance(o, bool) or not isinstance(o, (int, np.integer)) or o < 0:
                raise InvalidInput("order", "a non-negative integer", repr(o))
        vr = data.velocity_range(velocity_range)
        coeffs: list[tuple[float, ...]] = []
        stderr: dict[str, float] = {}
        residuals: list[FloatArray] = []
        for side, mask, o in (("p", v > 0, orders[0]), ("n", v < 0, orders[1])):
            vs, ts = v[mask], t[mask]
            data.need(int(o) + 1, mask, "qd > 0" if side == "p" else "qd < 0")
            a = np.vander(vs, int(o) + 1, increasing=True)
            norms = np.linalg.norm(a, axis=0)
            c, *_ = np.linalg.lstsq(a / norms, ts, rcond=None)
            c = c / norms
            r = ts - a @ c
            coeffs.append(tuple(float(x) for x in c))
            residuals.append(r)
            stderr.update(parameter_stderr([f"{side}{k}" for k in range(int(o) + 1)], a, r))
        model = cls(pos_coeffs=coeffs[0], neg_coeffs=coeffs[1], velocity_range=vr)
        return data.result(model, np.concatenate(residuals), stderr)
