"""Joint friction along the path as a function of the path speed, with two derivatives.

Moving forward along the path (ṡ = v ≥ 0), joint j turns at q̇_j = q'_j v, so its
friction torque is τ_f = d · |τ_f|(|q'_j| v) with d = sign(q̇_j) known from the path
(the one-sided direction at rest, as in :mod:`joulepath.timelaw._nlp`). The fast solver
needs τ_f, dτ_f/dv and d²τ_f/dv² in NumPy: each friction class writes its magnitude
and the magnitude's first two derivatives itself
(:meth:`~joulepath.friction.FrictionModel.magnitude_derivatives`, next to the law the
CasADi reference writes, :meth:`~joulepath.friction.FrictionModel.magnitude`), so a new
model is one file in ``friction/``; this module applies them along the path. A class
without them is not supported by the fast solver (it then falls back to the reference).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from joulepath.friction import CoulombViscous, FrictionModel, NoFriction

#: (magnitude, d/dw, d²/dw²) of the friction torque at joint speed w ≥ 0, direction d.
Law = tuple[np.ndarray, np.ndarray, np.ndarray]
MagnitudeFn = Callable[[FrictionModel, np.ndarray, float], Law]


class UnsupportedFriction(Exception):
    """A friction model without its own magnitude derivatives (see FrictionModel)."""


def magnitude_law(model: FrictionModel) -> MagnitudeFn:
    """The model's own magnitude law with its derivatives.

    :meth:`~joulepath.friction.FrictionModel.magnitude_derivatives` of its class.

    Raises:
        UnsupportedFriction: the model's class does not write them.
    """
    if model.magnitude_derivatives(np.zeros(1), 1.0) is None:
        raise UnsupportedFriction(type(model).__name__)

    def law(m: FrictionModel, w: np.ndarray, d: float) -> Law:
        out = m.magnitude_derivatives(w, d)
        assert out is not None  # checked above for this model
        return out

    return law


class PathFriction:
    """Friction of every joint at a set of nodes, as a function of the path speed there.

    Args:
        models: the joints' friction models, (dof,).
        dq: q' at the nodes, (M, dof).
        direction: sign of q̇ at the nodes, (M, dof) in {−1, 0, 1}.

    Raises:
        UnsupportedFriction: a model has no magnitude law here.
    """

    def __init__(self, models: tuple[FrictionModel, ...], dq: np.ndarray,
                 direction: np.ndarray) -> None:
        self.abs_dq = np.abs(dq)
        self.direction = np.asarray(direction, dtype=float)
        self.models = models
        self.laws = [magnitude_law(m) for m in models]
        self.zero = all(isinstance(m, NoFriction) for m in models)
        cv = all(type(m) is CoulombViscous for m in models)
        # Coulomb + viscous on every joint (the default robot): one vectorised expression.
        self._fc = np.array([m.fc for m in models]) if cv else None  # type: ignore[attr-defined]
        self._fv = np.array([m.fv for m in models]) if cv else None  # type: ignore[attr-defined]
        if cv:
            self._const = self.direction * self._fc
            self._slope = self.direction * self.abs_dq * self._fv

    def affine(self) -> tuple[np.ndarray, np.ndarray] | None:
        """τ_f = const + slope · v when it is affine in v, else None.

        Returns:
            (const, slope), (M, dof) each, with Coulomb + viscous friction on every
            joint; None for any other law.
        """
        if self._fc is None:
            return None
        return self._const, self._slope

    def __call__(self, v: np.ndarray) -> Law:
        """τ_f, dτ_f/dv, d²τ_f/dv² at path speeds v (M,), each (M, dof)."""
        shape = self.abs_dq.shape
        if self.zero:
            z = np.zeros(shape)
            return z, z, z
        if self._fc is not None:
            return self._const + self._slope * v[:, None], np.broadcast_to(self._slope, shape), \
                np.zeros(shape)
        f, f1, f2 = np.zeros(shape), np.zeros(shape), np.zeros(shape)
        for j, (model, law) in enumerate(zip(self.models, self.laws, strict=True)):
            a = self.abs_dq[:, j]
            w = a * v
            for d in (1.0, -1.0):
                mask = self.direction[:, j] == d
                if not mask.any():
                    continue
                m0, m1, m2 = law(model, w[mask], d)
                f[mask, j] = d * m0
                f1[mask, j] = np.where(a[mask] > 0, d * a[mask] * m1, 0.0)
                f2[mask, j] = np.where(a[mask] > 0, d * a[mask] ** 2 * m2, 0.0)
        return f, f1, f2
