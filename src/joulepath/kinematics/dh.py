"""Denavit–Hartenberg tables and their forward kinematics (pure numpy).

Two conventions are supported, chosen by :attr:`DHTable.convention`:

* ``"standard"`` (Denavit–Hartenberg, Spong):
  ``A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)``.
* ``"modified"`` (Craig): ``A_i = Rx(α_{i-1}) Tx(a_{i-1}) Rz(θ_i) Tz(d_i)``; row ``i`` of the
  table then stores Craig's ``a_{i-1}`` and ``α_{i-1}`` in ``a[i]`` and ``alpha[i]``.

In both, the joint value is the controller's: ``q_i = θ_i − theta_offset_i``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from joulepath._validation import check_array
from joulepath.errors import InvalidInput

Convention = Literal["standard", "modified"]

__all__ = ["IRB1600_DH", "Convention", "DHTable", "dh_transforms"]


def _frozen(value: Any, name: str, n: int | None) -> np.ndarray:
    a = check_array(value, name, (n,))
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class DHTable:
    """A serial chain of revolute joints in Denavit–Hartenberg parameters.

    Equality is identity (the fields are arrays); compare the arrays to compare tables.

    Attributes:
        a: link lengths [m], shape (n,).
        alpha: link twists [rad], shape (n,).
        d: link offsets [m], shape (n,).
        theta_offset: joint-angle offsets [rad], shape (n,); ``θ_i = q_i + theta_offset_i``.
        convention: ``"standard"`` or ``"modified"`` (see the module docstring).
    """

    a: np.ndarray
    alpha: np.ndarray
    d: np.ndarray
    theta_offset: np.ndarray
    convention: Convention = "standard"

    def __post_init__(self) -> None:
        a = _frozen(self.a, "a", None)
        n = a.shape[0]
        if n == 0:
            raise InvalidInput("a", "at least one row", "an empty table")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "alpha", _frozen(self.alpha, "alpha", n))
        object.__setattr__(self, "d", _frozen(self.d, "d", n))
        object.__setattr__(self, "theta_offset", _frozen(self.theta_offset, "theta_offset", n))
        if self.convention not in ("standard", "modified"):
            raise InvalidInput("convention", "'standard' or 'modified'", repr(self.convention))

    @classmethod
    def from_rows(
        cls, rows: Iterable[Sequence[float]], convention: Convention = "standard"
    ) -> DHTable:
        """Build a table from rows ``(a [m], alpha [rad], d [m], theta_offset [rad])``.

        Args:
            rows: n rows of four numbers each.
            convention: ``"standard"`` or ``"modified"``.

        Returns:
            The table.

        Raises:
            InvalidInput: the rows do not form an (n, 4) array of finite numbers.
        """
        m = check_array(list(rows), "rows", (None, 4))
        return cls(m[:, 0], m[:, 1], m[:, 2], m[:, 3], convention)

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.a.shape[0])


def _rz(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0, 0, 0, 1.0]])


def _rx(alpha: float) -> np.ndarray:
    c, s = np.cos(alpha), np.sin(alpha)
    return np.array([[1.0, 0.0, 0.0, 0.0], [0.0, c, -s, 0.0], [0.0, s, c, 0.0], [0, 0, 0, 1.0]])


def _translate(x: float, z: float) -> np.ndarray:
    t = np.eye(4)
    t[0, 3] = x
    t[2, 3] = z
    return t


def dh_transforms(dh: DHTable, q: Any) -> np.ndarray:
    """Cumulative frames of a DH chain.

    Args:
        dh: the table.
        q: joint values [rad], shape (n,) (controller convention, ``θ = q + theta_offset``).

    Returns:
        Homogeneous transforms, shape (n + 1, 4, 4): element 0 is the identity (base frame),
        element ``i`` is the pose of frame ``i`` in the base frame [m].

    Raises:
        InvalidInput: ``q`` has the wrong shape or is not finite.
    """
    qv = check_array(q, "q", (dh.n,))
    theta = qv + dh.theta_offset
    out = np.empty((dh.n + 1, 4, 4))
    out[0] = np.eye(4)
    for i in range(dh.n):
        if dh.convention == "standard":
            # Rz(θ) Tz(d) Tx(a) Rx(α); Tz and Tx commute.
            a_i = _rz(theta[i]) @ _translate(dh.a[i], dh.d[i]) @ _rx(dh.alpha[i])
        else:
            a_i = _rx(dh.alpha[i]) @ _translate(dh.a[i], 0.0) @ _rz(theta[i])
            a_i = a_i @ _translate(0.0, dh.d[i])
        out[i + 1] = out[i] @ a_i
    return out


#: ABB IRB 1600-6/1.2, standard DH (thesis table 3.2). At q = 0 the flange is at
#: (0.815, 0, 0.9615) m with its z axis along base +x and its x axis along base −z.
IRB1600_DH = DHTable.from_rows(
    [
        (0.150, -np.pi / 2, 0.4865, 0.0),
        (0.475, 0.0, 0.0, -np.pi / 2),
        (0.0, -np.pi / 2, 0.0, 0.0),
        (0.0, np.pi / 2, 0.600, 0.0),
        (0.0, np.pi / 2, 0.0, np.pi),
        (0.0, 0.0, 0.065, 0.0),
    ]
)
