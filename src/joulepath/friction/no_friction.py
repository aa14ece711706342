"""The frictionless joint."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from joulepath.friction.base import FrictionModel, register_friction
from joulepath.friction.smooth import FloatArray, Ops


@register_friction
@dataclass(frozen=True)
class NoFriction(FrictionModel):
    """No friction: ``tau(qd) = 0`` for every velocity.

    Useful as a reference case (the energy then is the rigid-body and motor-loss
    part only) and as the default for joints without identified friction.

    Example:
        >>> float(NoFriction().torque(1.5))
        0.0
    """

    type_name = "none"

    def _torque(self, x: FloatArray) -> FloatArray:
        return np.zeros_like(x)

    def _torque_smooth(self, x: Any, eps: float, ops: Ops) -> Any:
        return 0.0 * x

    def _dtorque_smooth(self, x: FloatArray, eps: float) -> FloatArray:
        return np.zeros_like(x)

    def _magnitude(self, w: Any, direction: float, ops: Ops) -> Any:
        return 0.0 * w


    def _magnitude_derivatives(self, w: FloatArray, direction: float
                               ) -> tuple[FloatArray, FloatArray, FloatArray] | None:
        z = np.zeros_like(w)
        return z, z, z

    def _limit(self, direction: int) -> float:
        return 0.0

    def has_constant_levels(self) -> bool:
        """``True``: the levels are 0."""
        return True
