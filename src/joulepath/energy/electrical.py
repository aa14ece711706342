"""Electrical energy: motor copper losses and what happens to braking energy."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

import numpy as np

from joulepath.energy.base import (
    EnergyModel,
    ObjectiveTerms,
    copper_coefficients,
    copper_factors,
)
from joulepath.errors import InvalidInput, ModelError

if TYPE_CHECKING:
    from joulepath.robot.robot import Robot

Regeneration = Literal["brake_resistor", "dc_bus", "regen"]


class Electrical(EnergyModel):
    """Electrical input power of the drives.

    Per joint, P_j = τ_j q̇_j + R_j i_j² + P0_j with the motor current
    i_j = τ_j / (k_t,j n_j) (arm-side torque, gear ratio n_j) and a constant drive loss
    P0_j. Negative (braking) power is handled by ``regeneration``:

    * ``"brake_resistor"``: every axis burns its own braking power; the supply pays
      Σ_j max(P_j, 0).
    * ``"dc_bus"``: the axes share a DC bus, so one axis's braking powers another; only
      the net surplus is burned: max(Σ_j P_j, 0).
    * ``"regen"``: shared bus and a regenerative supply that returns the net surplus
      with efficiency η: P⁺ − η P⁻ of P = Σ_j P_j.

    Args:
        regeneration: one of the three modes above.
        efficiency: η in [0, 1] for ``"regen"``.
    """

    mechanical = False

    def __init__(self, regeneration: Regeneration = "dc_bus", efficiency: float = 0.9) -> None:
        if regeneration not in ("brake_resistor", "dc_bus", "regen"):
            raise InvalidInput("regeneration", "'brake_resistor', 'dc_bus' or 'regen'",
                               repr(regeneration))
        if not (0.0 <= float(efficiency) <= 1.0):
            raise InvalidInput("efficiency", "a number in [0, 1]", repr(efficiency))
        self.regeneration: Regeneration = regeneration
        self.efficiency = float(efficiency)
        self.name = "electrical"

    def __repr__(self) -> str:
        return f"Electrical(regeneration={self.regeneration!r}, efficiency={self.efficiency})"

    def supports(self, robot: Robot) -> bool:
        """The model needs the robot's drive data."""
        return robot.drives is not None

    def joint_power(self, tau: np.ndarray, qd: np.ndarray, robot: Robot) -> np.ndarray:
        """Electrical input power per drive, (M, dof) [W]."""
        if robot.drives is None:
            raise ModelError(f"robot '{robot.name}' has no drive data (gear ratio, torque "
                             "constant, resistance): the electrical model needs it")
        tau = np.asarray(tau, dtype=float)
        qd = np.asarray(qd, dtype=float)
        ratio = np.array([d.torque_constant * d.gear_ratio for d in robot.drives])
        res = np.array([d.resistance for d in robot.drives])
        p0 = np.array([d.constant_loss for d in robot.drives])
        current = tau / ratio
        return tau * qd + res * current**2 + p0

    def supply_power(self, joint_power: np.ndarray) -> np.ndarray:
        """Power drawn from the supply, (M,) [W]."""
        if self.regeneration == "brake_resistor":
            return np.maximum(joint_power, 0.0).sum(axis=-1)
        net = joint_power.sum(axis=-1)
        if self.regeneration == "dc_bus":
            return np.maximum(net, 0.0)
        return np.maximum(net, 0.0) - self.efficiency * np.maximum(-net, 0.0)

    def joint_share(self, joint_power: np.ndarray) -> np.ndarray:
        """Per-joint share: clipped for brake resistors, net otherwise, (M, dof) [W]."""
        if self.regeneration == "brake_resistor":
            return np.maximum(joint_power, 0.0)
        return np.asarray(joint_power)

    def objective_terms(self, robot: Robot) -> ObjectiveTerms | None:
        """P_j = τ q̇ + ρ τ² + p0 in the time domain; hinges per mode (None without drives)."""
        if robot.drives is None:
            return None
        dof = robot.dof
        rho = copper_coefficients(robot)
        cu = copper_factors(robot)
        p0 = np.array([d.constant_loss for d in robot.drives])
        everyone = (tuple(range(dof)),)
        if self.regeneration == "brake_resistor":
            return ObjectiveTerms("time", True, rho, p0, np.zeros(dof),
                                  tuple(((j,), 1.0) for j in range(dof)), cu)
        if self.regeneration == "dc_bus":
            return ObjectiveTerms("time", True, rho, p0, np.zeros(dof), ((everyone[0], 1.0),),
                                  cu)
        # P⁺ − η P⁻ = (1 − η) max(P, 0) + η P.
        eta = self.efficiency
        return ObjectiveTerms("time", True, rho, p0, np.full(dof, eta),
                              ((everyone[0], 1.0 - eta),), cu)
