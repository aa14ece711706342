"""A friction model scaled by a constant factor (a plant with more or less friction)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from joulepath.errors import InvalidInput
from joulepath.friction.base import FloatArray, FrictionModel, Ops, real, register_friction


@register_friction
@dataclass(frozen=True)
class Scaled(FrictionModel):
    """``factor`` times another model's torque at every velocity.

    ``tau(qd) = factor · base(qd)``; the smooth form, derivative, breakaway levels and
    viscous slope scale the same way, so the law itself stays in ``base``'s class.

    Attributes:
        base: the underlying friction model.
        factor: the factor (dimensionless), > 0.
        velocity_range: trusted velocities [rad/s] (keyword-only); default ``base``'s.
    """

    type_name = "scaled"

    base: FrictionModel
    factor: float

    def _validate(self) -> None:
        if not isinstance(self.base, FrictionModel):
            raise InvalidInput("base", "a FrictionModel", type(self.base).__name__)
        self._set("factor", real(self.factor, "factor", minimum=0.0, strict=True))
        lo = max(self.velocity_range[0], self.base.velocity_range[0])
        hi = min(self.velocity_range[1], self.base.velocity_range[1])
        self._set("velocity_range", (lo, hi))

    def _torque(self, x: FloatArray) -> FloatArray:
        return np.asarray(self.factor * self.base.torque(x))

    def _torque_smooth(self, x: Any, eps: float, ops: Ops) -> Any:
        return self.factor * self.base.torque_smooth(x, eps)

    def _magnitude(self, w: Any, direction: float, ops: Ops) -> Any:
        return self.factor * self.base.magnitude(w, direction)


    def _magnitude_derivatives(self, w: FloatArray, direction: float
                               ) -> tuple[FloatArray, FloatArray, FloatArray] | None:
        base = self.base.magnitude_derivatives(w, direction)
        if base is None:
            return None
        return (self.factor * base[0], self.factor * base[1], self.factor * base[2])

    def _dtorque_smooth(self, x: FloatArray, eps: float) -> FloatArray:
        return np.asarray(self.factor * self.base.dtorque_smooth(x, eps))

    def _limit(self, direction: int) -> float:
        return self.factor * self.base._limit(direction)

    def viscous_slope(self) -> float:
        """``factor`` times the base model's slope."""
        return self.factor * self.base.viscous_slope()

    def has_constant_levels(self) -> bool:
        """As the base model."""
        return self.base.has_constant_levels()

    @classmethod
    def _decode_fields(cls, given: dict[str, Any], where: str) -> dict[str, Any]:
        from joulepath.friction.serialization import friction_from_dict

        out = dict(given)
        out["base"] = friction_from_dict(given["base"], f"{where}.base")
        return out
