"""Stribeck friction: Coulomb and viscous friction with a static peak at low speed."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.optimize import least_squares

from joulepath.errors import InvalidInput
from joulepath.friction.base import FrictionModel, real, register_friction
from joulepath.friction.fitting import FitResult, FitSamples, parameter_stderr
from joulepath.friction.smooth import (
    FloatArray,
    Ops,
    abs_pow,
    dsmooth_abs_pow,
    dsmooth_sign,
    smooth_abs_pow,
    smooth_sign,
)

_EXPONENT_BOUNDS = (0.2, 10.0)


@register_friction
@dataclass(frozen=True)
class Stribeck(FrictionModel):
    """Stribeck friction law.

    ``tau(qd) = (fc + (fs - fc) exp(-|qd / vs|^a)) sign(qd) + fv qd``, ``sign(0) = 0``.

    The friction level falls from the static (breakaway) value ``fs`` at rest to
    the Coulomb value ``fc`` over a few Stribeck velocities ``vs``, on top of the
    viscous term of thesis eq. (4.3), which it reduces to for ``fs = fc``.

    The smooth form uses ``tanh(qd / eps)`` for the sign and
    ``(qd² + eps²)^(a/2) / vs^a`` for ``|qd / vs|^a`` (exactly ``(qd / vs)²`` for
    the default ``a = 2``).

    Attributes:
        fc: Coulomb level [N·m], >= 0.
        fs: static (breakaway) level [N·m], >= fc.
        vs: Stribeck velocity [rad/s], > 0.
        fv: viscous coefficient [N·m·s/rad], >= 0.
        exponent: shape exponent ``a`` (dimensionless), > 0; usually 0.5 to 2.
        velocity_range: trusted velocities [rad/s] (keyword-only).
    """

    type_name = "stribeck"

    fc: float
    fs: float
    vs: float
    fv: float
    exponent: float = 2.0

    def _validate(self) -> None:
        fc = real(self.fc, "fc", minimum=0.0)
        fs = real(self.fs, "fs", minimum=0.0)
        if fs < fc:
            raise InvalidInput("fs", f"a static level >= fc = {fc!r}", repr(fs))
        self._set("fc", fc)
        self._set("fs", fs)
        self._set("vs", real(self.vs, "vs", minimum=0.0, strict=True))
        self._set("fv", real(self.fv, "fv", minimum=0.0))
        self._set("exponent", real(self.exponent, "exponent", minimum=0.0, strict=True))

    def _torque(self, x: FloatArray) -> FloatArray:
        level = self.fc + (self.fs - self.fc) * np.exp(-abs_pow(x / self.vs, self.exponent))
        return np.asarray(level * np.sign(x) + self.fv * x)

    def _torque_smooth(self, x: Any, eps: float, ops: Ops) -> Any:
        u = smooth_abs_pow(x, self.exponent, eps) / self.vs**self.exponent
        level = self.fc + (self.fs - self.fc) * ops.exp(-u)
        return level * smooth_sign(x, eps, ops) + self.fv * x

    def _dtorque_smooth(self, x: FloatArray, eps: float) -> FloatArray:
        scale = self.vs**self.exponent
        u = smooth_abs_pow(x, self.exponent, eps) / scale
        du = dsmooth_abs_pow(x, self.exponent, eps) / scale
        e = np.exp(-u)
        level = self.fc + (self.fs - self.fc) * e
        dlevel = -(self.fs - self.fc) * e * du
        return np.asarray(
            dlevel * smooth_sign(x, eps) + level * dsmooth_sign(x, eps) + self.fv
        )

    def _magnitude(self, w: Any, direction: float, ops: Ops) -> Any:
        return self.fc + (self.fs - self.fc) * ops.exp(-((w / self.vs) ** self.exponent)) \
            + self.fv * w


    def _magnitude_derivatives(self, w: FloatArray, direction: float
                               ) -> tuple[FloatArray, FloatArray, FloatArray] | None:
        p, vs = self.exponent, self.vs
        x = w / vs
        e = np.exp(-(x**p))
        with np.errstate(divide="ignore", invalid="ignore"):
            g1 = np.where(x > 0, p * x ** (p - 1.0) / vs, 0.0 if p > 1 else np.inf)
            g2 = np.where(x > 0, p * (p - 1.0) * x ** (p - 2.0) / vs**2,
                          0.0 if p > 2 else np.inf)
        drop = self.fs - self.fc
        return (self.fc + drop * e + self.fv * w, -drop * g1 * e + self.fv,
                drop * e * (g1**2 - g2))

    def with_static_peak(self, ratio: float, stribeck_velocity: float) -> FrictionModel:
        """This model with its static level replaced by ratio · fc."""
        import dataclasses

        return dataclasses.replace(self, fs=ratio * self.fc)

    def _limit(self, direction: int) -> float:
        return self.fs * direction

    def viscous_slope(self) -> float:
        """The viscous coefficient ``fv`` (the level falls from ``fs`` to ``fc``)."""
        return self.fv

    @classmethod
    def fit(
        cls,
        qd: npt.ArrayLike,
        tau: npt.ArrayLike,
        *,
        exponent: float = 2.0,
        fit_exponent: bool = False,
        min_speed: float = 0.0,
        velocity_range: tuple[float, float] | None = None,
    ) -> FitResult[Stribeck]:
        """Identify ``fc, fs, vs, fv`` (and optionally the exponent) by nonlinear least squares.

        Uses :func:`scipy.optimize.least_squares` (trust-region reflective) in the
        parameters ``(fc, fs - fc, log vs, fv[, a])`` with ``fc, fs - fc, fv >= 0``,
        started from a Coulomb-viscous fit of the faster half of the samples, at
        several Stribeck velocities spread over the measured speeds; the best
        solution is kept. The Stribeck velocity is only determined when the data
        show a peak (``fs > fc``) and contain speeds near ``vs``.

        Args:
            qd: measured joint velocities [rad/s], shape (n,).
            tau: measured friction torques [N·m], shape (n,).
            exponent: the exponent ``a`` (fixed), or its initial value if
                ``fit_exponent``.
            fit_exponent: also fit ``a`` (bounded to [0.2, 10]).
            min_speed: ignore samples with ``|qd| <= min_speed`` [rad/s] (samples at
                rest are always ignored).
            velocity_range: ``velocity_range`` of the result; default: the span of
                the samples used.

        Returns:
            The model, residual RMS [N·m] and standard errors with keys ``"fc"``,
            ``"fs"``, ``"vs"``, ``"fv"`` (and ``"exponent"`` if fitted).

        Raises:
            InvalidInput: bad shapes or values, or too few samples in motion.
        """
        data = FitSamples.of(qd, tau, min_speed)
        v, t = data.qd, data.tau
        a0 = real(exponent, "exponent", minimum=0.0, strict=True)
        if fit_exponent and not _EXPONENT_BOUNDS[0] <= a0 <= _EXPONENT_BOUNDS[1]:
            raise InvalidInput("exponent", f"a start value in {_EXPONENT_BOUNDS}", repr(a0))
        n_par = 5 if fit_exponent else 4
        data.need(n_par)
        vr = data.velocity_range(velocity_range)
        speed = np.abs(v)
        sgn = np.sign(v)

        # Start: Coulomb-viscous on the faster half, static level from the slowest 10 %.
        fast = speed >= np.median(speed)
        if np.count_nonzero(fast) < 3:
            fast = np.ones_like(speed, dtype=bool)
        cv, *_ = np.linalg.lstsq(np.column_stack([sgn[fast], v[fast]]), t[fast], rcond=None)
        fc0, fv0 = max(float(cv[0]), 0.0), max(float(cv[1]), 0.0)
        slow = speed <= np.quantile(speed, 0.1)
        fs0 = float(np.mean(sgn[slow] * (t[slow] - fv0 * v[slow])))
        df0 = max(fs0 - fc0, 0.05 * fc0 + 1e-9)

        def unpack(p: FloatArray) -> tuple[float, float, float, float, float]:
            a = float(p[4]) if fit_exponent else a0
            return float(p[0]), float(p[1]), float(p[2]), float(p[3]), a

        def residual(p: FloatArray) -> FloatArray:
            fc, df, logvs, fv, a = unpack(p)
            level = fc + df * np.exp(-((speed / math.exp(logvs)) ** a))
            return np.asarray(level * sgn + fv * v - t)

        lo = [0.0, 0.0, -np.inf, 0.0] + ([_EXPONENT_BOUNDS[0]] if fit_exponent else [])
        hi = [np.inf, np.inf, np.inf, np.inf] + ([_EXPONENT_BOUNDS[1]] if fit_exponent else [])
        smin, smax = float(np.min(speed)), float(np.max(speed))
        starts = np.geomspace(max(smin, 1e-3 * smax), smax, 7)
        best = None
        for vs0 in starts:
            p0 = [fc0, df0, math.log(vs0), fv0] + ([a0] if fit_exponent else [])
            sol = least_squares(residual, np.array(p0), bounds=(lo, hi), method="trf",
                                x_scale="jac")
            if best is None or sol.cost < best.cost:
                best = sol
        assert best is not None
        fc, df, logvs, fv, a = unpack(best.x)
        vs = math.exp(logvs)
        model = cls(fc=fc, fs=fc + df, vs=vs, fv=fv, exponent=a, velocity_range=vr)
        r = residual(best.x)

        # (fc, df, log vs, fv[, a]) -> (fc, fs, vs, fv[, a]) by the delta method.
        jt = np.eye(n_par)
        jt[1, 0] = 1.0
        jt[2, 2] = vs
        names = ["fc", "fs", "vs", "fv"] + (["exponent"] if fit_exponent else [])
        return data.result(model, r, parameter_stderr(names, np.asarray(best.jac, dtype=float),
                                                      r, transform=jt))
