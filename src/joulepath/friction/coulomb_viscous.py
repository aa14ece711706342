"""Coulomb plus viscous friction (thesis eq. 4.3)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.optimize import lsq_linear

from joulepath.friction.base import FrictionModel, real, register_friction
from joulepath.friction.fitting import FitResult, FitSamples, parameter_stderr
from joulepath.friction.smooth import FloatArray, Ops, dsmooth_sign, smooth_sign


@register_friction
@dataclass(frozen=True)
class CoulombViscous(FrictionModel):
    """Coulomb and viscous friction, thesis eq. (4.3).

    ``tau(qd) = fc * sign(qd) + fv * qd``, with ``sign(0) = 0``; the smooth form
    replaces ``sign(qd)`` by ``tanh(qd / eps)``.

    Attributes:
        fc: Coulomb friction level [N·m], >= 0.
        fv: viscous coefficient [N·m·s/rad], >= 0.
        velocity_range: trusted velocities [rad/s] (keyword-only).

    Example:
        >>> float(CoulombViscous(fc=2.0, fv=0.5).torque(-2.0))
        -3.0
    """

    type_name = "coulomb_viscous"

    fc: float
    fv: float

    def _validate(self) -> None:
        self._set("fc", real(self.fc, "fc", minimum=0.0))
        self._set("fv", real(self.fv, "fv", minimum=0.0))

    def _torque(self, x: FloatArray) -> FloatArray:
        return np.asarray(self.fc * np.sign(x) + self.fv * x)

    def _torque_smooth(self, x: Any, eps: float, ops: Ops) -> Any:
        return self.fc * smooth_sign(x, eps, ops) + self.fv * x

    def _dtorque_smooth(self, x: FloatArray, eps: float) -> FloatArray:
        return np.asarray(self.fc * dsmooth_sign(x, eps) + self.fv)

    def _magnitude(self, w: Any, direction: float, ops: Ops) -> Any:
        return self.fc + self.fv * w


    def _magnitude_derivatives(self, w: FloatArray, direction: float
                               ) -> tuple[FloatArray, FloatArray, FloatArray] | None:
        return (self.fc + self.fv * w, np.full_like(w, self.fv), np.zeros_like(w))

    def with_static_peak(self, ratio: float, stribeck_velocity: float) -> FrictionModel:
        """Stribeck friction with fs = ratio · fc, the same fc, fv and range."""
        from joulepath.friction.stribeck import Stribeck

        return Stribeck(self.fc, ratio * self.fc, stribeck_velocity, self.fv,
                        velocity_range=self.velocity_range)

    def _limit(self, direction: int) -> float:
        return self.fc * direction

    def viscous_slope(self) -> float:
        """The viscous coefficient ``fv`` (the level is ``fc``)."""
        return self.fv

    def has_constant_levels(self) -> bool:
        """``True``: the level is ``fc`` at every speed."""
        return True

    @classmethod
    def fit(
        cls,
        qd: npt.ArrayLike,
        tau: npt.ArrayLike,
        *,
        min_speed: float = 0.0,
        velocity_range: tuple[float, float] | None = None,
    ) -> FitResult[CoulombViscous]:
        """Identify ``fc`` and ``fv`` by linear least squares.

        Minimises ``sum (fc sign(qd_i) + fv qd_i - tau_i)²`` subject to
        ``fc, fv >= 0`` (a bounded linear least-squares problem; with both bounds
        inactive it is the ordinary solution).

        Args:
            qd: measured joint velocities [rad/s], shape (n,).
            tau: measured friction torques [N·m], shape (n,).
            min_speed: ignore samples with ``|qd| <= min_speed`` [rad/s] (samples at
                rest are always ignored).
            velocity_range: ``velocity_range`` of the result; default: the span of
                the samples used.

        Returns:
            The model, residual RMS [N·m] and standard errors ``{"fc", "fv"}``.

        Raises:
            InvalidInput: bad shapes or values, or at most 2 samples in motion.
        """
        data = FitSamples.of(qd, tau, min_speed)
        v, t = data.qd, data.tau
        data.need(2)
        a = np.column_stack([np.sign(v), v])
        sol = lsq_linear(a, t, bounds=(0.0, np.inf), method="bvls")
        fc, fv = (max(float(c), 0.0) for c in sol.x)
        model = cls(fc=fc, fv=fv, velocity_range=data.velocity_range(velocity_range))
        r = t - a @ np.array([fc, fv])
        return data.result(model, r, parameter_stderr(["fc", "fv"], a, r))
