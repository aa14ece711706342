"""Every joint's friction law evaluated for all joints at once (NumPy), for the plant."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

import numpy as np

from joulepath.errors import InvalidInput
from joulepath.friction.base import FloatArray, FrictionModel


class JointFriction:
    """One friction model per joint, evaluated for all joints at once (NumPy).

    What a simulated plant needs of its joints' laws: the exact torque, the implicit
    viscous slopes and the friction levels of an implicit step with stiction. Joints
    whose models share a class with only number fields (Coulomb-viscous, Stribeck,
    none) are evaluated together by that class's own ``_torque`` on arrays of their
    parameters (it is elementwise in them; checked once against the models one by one);
    the others (polynomials, nested models) model by model.

    Args:
        models: one model per joint.

    Attributes:
        slope: viscous slopes K, (dof,) [N·m·s/rad] (:meth:`FrictionModel.viscous_slope`).
        static_pos: breakaway levels ``coulomb(+1)``, (dof,) [N·m].
        static_neg: breakaway levels ``coulomb(-1)``, (dof,) [N·m].
        varying: the joints whose level depends on the speed.

    Raises:
        InvalidInput: an entry is not a :class:`FrictionModel`.
    """

    def __init__(self, models: Iterable[FrictionModel]) -> None:
        self.models = tuple(models)
        for j, m in enumerate(self.models):
            if not isinstance(m, FrictionModel):
                raise InvalidInput(f"friction[{j}]", "a FrictionModel", type(m).__name__)
        n = len(self.models)
        self.slope = np.array([m.viscous_slope() for m in self.models], dtype=float).reshape(n)
        self.static_pos = np.array([m.coulomb(1) for m in self.models], dtype=float).reshape(n)
        self.static_neg = np.array([m.coulomb(-1) for m in self.models], dtype=float).reshape(n)
        self.varying = [j for j, m in enumerate(self.models) if not m.has_constant_levels()]
        self._groups: list[tuple[np.ndarray, FrictionModel]] = []
        self._single: list[int] = []
        by_class: dict[type[FrictionModel], list[int]] = {}
        for j, m in enumerate(self.models):
            by_class.setdefault(type(m), []).append(j)
        for cls, idx in by_class.items():
            names = [f.name for f in dataclasses.fields(cls) if f.name != "velocity_range"]
            if all(isinstance(getattr(self.models[j], k), float) for j in idx for k in names):
                stacked = object.__new__(cls)
                for k in names:
                    object.__setattr__(stacked, k, np.array([getattr(self.models[j], k)
                                                             for j in idx]))
                if _same_as_each(stacked, [self.models[j] for j in idx]):
                    self._groups.append((np.array(idx), stacked))
                    continue
            self._single.extend(idx)

    def torque(self, qd: FloatArray) -> FloatArray:
        """Exact friction torque of every joint at velocities ``qd``, (dof,) [N·m]."""
        out = np.empty(len(self.models))
        for idx, stacked in self._groups:
            out[idx] = stacked._torque(qd[idx])
        for j in self._single:
            out[j] = float(self.models[j].torque(qd[j]))
        return out

    def slip_levels(self, qd: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Friction levels opposing motion in each direction at velocities ``qd``.

        While a joint moves forward (``qd > 0``) the level against forward motion is
        ``L⁺ = torque(qd) - K qd`` (the level at its speed); at rest or moving backward
        it is the breakaway level ``coulomb(+1)``; ``L⁻`` likewise backward. A joint at
        rest sticks while the torque that holds it lies in ``[-L⁻, L⁺]``.

        Args:
            qd: joint velocities, (dof,) [rad/s].

        Returns:
            ``(L⁺, L⁻)``, (dof,) each [N·m], >= 0.
        """
        if not self.varying:
            return self.static_pos, self.static_neg
        tau = self.torque(qd)
        lp = np.where(qd > 0.0, np.maximum(tau - self.slope * qd, 0.0), self.static_pos)
        ln = np.where(qd < 0.0, np.maximum(self.slope * qd - tau, 0.0), self.static_neg)
        fixed = np.ones(len(self.models), dtype=bool)
        fixed[self.varying] = False
        lp[fixed] = self.static_pos[fixed]
        ln[fixed] = self.static_neg[fixed]
        return lp, ln


def _same_as_each(stacked: FrictionModel, models: list[FrictionModel]) -> bool:
    """Whether a stacked evaluation equals the models' own, at a few test velocities."""
    try:
        for v in (-2.0, -0.03, 0.0, 0.01, 0.7):
            x = np.full(len(models), v)
            got = np.asarray(stacked._torque(x), dtype=float)
            want = np.array([float(m.torque(v)) for m in models])
            if got.shape != want.shape or not np.array_equal(got, want):
                return False
    except (TypeError, ValueError, ArithmeticError):
        return False
    return True
