"""Low-speed penalty on top of a friction model (thesis §6.2)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from joulepath.errors import InvalidInput
from joulepath.friction.base import FrictionModel, friction_from_dict, real, register_friction
from joulepath.friction.smooth import FloatArray, Ops, dsmooth_sign, smooth_sign


@register_friction
@dataclass(frozen=True)
class LowSpeedPenalty(FrictionModel):
    """A friction model with extra torque near standstill (thesis §6.2).

    ``tau(qd) = base(qd) + gain * sign(qd) * exp(-(qd / v0)²)``

    Identified friction models are not trusted near ``qd = 0``: stiction and
    stick-slip are not modelled, and a time-law optimiser can exploit the
    (falsely cheap) slow creeping they predict. Following the modification of
    thesis §6.2, this wrapper raises ``|tau|`` close to zero velocity by up to
    ``gain`` (the added torque has the sign of ``qd``, so it always costs energy:
    moving a joint by ``Δq`` at speed ``|qd|`` costs an extra
    ``gain · exp(-(qd/v0)²) · |Δq|``) and leaves the model unchanged for
    ``|qd| >> v0`` (below 2 % of ``gain`` beyond ``2 v0``). The smooth form uses
    ``base.torque_smooth`` and ``tanh(qd / eps)`` for the sign.

    Attributes:
        base: the underlying friction model.
        v0: width of the penalised band [rad/s], > 0.
        gain: extra torque as ``qd -> 0`` [N·m], >= 0.
        velocity_range: trusted velocities [rad/s] (keyword-only); stored as its
            intersection with ``base.velocity_range``.
    """

    type_name = "low_speed_penalty"

    base: FrictionModel
    v0: float
    gain: float

    def _validate(self) -> None:
        if not isinstance(self.base, FrictionModel):
            raise InvalidInput("base", "a FrictionModel", type(self.base).__name__)
        self._set("v0", real(self.v0, "v0", minimum=0.0, strict=True))
        self._set("gain", real(self.gain, "gain", minimum=0.0))
        lo = max(self.velocity_range[0], self.base.velocity_range[0])
        hi = min(self.velocity_range[1], self.base.velocity_range[1])
        if not lo < hi:
            raise InvalidInput(
                "velocity_range",
                f"an interval overlapping base.velocity_range {self.base.velocity_range}",
                repr(self.velocity_range),
            )
        self._set("velocity_range", (lo, hi))

    def _torque(self, x: FloatArray) -> FloatArray:
        return np.asarray(
            self.base.torque(x) + self.gain * np.sign(x) * np.exp(-((x / self.v0) ** 2))
        )

    def _torque_smooth(self, x: Any, eps: float, ops: Ops) -> Any:
        bump = ops.exp(-((x / self.v0) ** 2))
        return self.base.torque_smooth(x, eps) + self.gain * smooth_sign(x, eps, ops) * bump

    def _dtorque_smooth(self, x: FloatArray, eps: float) -> FloatArray:
        bump = np.exp(-((x / self.v0) ** 2))
        dbump = -2.0 * x / self.v0**2 * bump
        s = smooth_sign(x, eps)
        return np.asarray(
            self.base.dtorque_smooth(x, eps)
            + self.gain * (dsmooth_sign(x, eps) * bump + s * dbump)
        )

    def _magnitude(self, w: Any, direction: float, ops: Ops) -> Any:
        return self.base.magnitude(w, direction) + self.gain * ops.exp(-((w / self.v0) ** 2))


    def _magnitude_derivatives(self, w: FloatArray, direction: float
                               ) -> tuple[FloatArray, FloatArray, FloatArray] | None:
        base = self.base.magnitude_derivatives(w, direction)
        if base is None:
            return None
        m0, m1, m2 = base
        x = w / self.v0
        bump = self.gain * np.exp(-(x**2))
        return (m0 + bump, m1 - 2.0 * x / self.v0 * bump,
                m2 + (4.0 * x**2 - 2.0) / self.v0**2 * bump)

    def _limit(self, direction: int) -> float:
        return self.base._limit(direction) + self.gain * direction

    def viscous_slope(self) -> float:
        """The base model's slope (the penalty is part of the level)."""
        return self.base.viscous_slope()

    @classmethod
    def _decode_fields(cls, given: dict[str, Any], where: str) -> dict[str, Any]:
        out = dict(given)
        out["base"] = friction_from_dict(given["base"], f"{where}.base")
        return out
