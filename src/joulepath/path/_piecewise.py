"""Evaluation of paths made of consecutive pieces, and their joint orientation law."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from joulepath.errors import InvalidInput
from joulepath.path._types import FloatArray
from joulepath.path.orientation import OrientationLaw, as_s_array

if TYPE_CHECKING:
    from joulepath.path.base import CartesianPath


def offsets_of(pieces: Sequence[CartesianPath]) -> FloatArray:
    """Return the global arc length at which each piece starts, shape (K,) [m]."""
    lengths = np.array([p.length for p in pieces])
    return np.concatenate([[0.0], np.cumsum(lengths)[:-1]])


def merge_breakpoints(values: Sequence[FloatArray], total: float) -> FloatArray:
    """Sort, clip to ``[0, total]`` and de-duplicate (within 1e-12 m) breakpoint arrays."""
    pts = np.sort(np.clip(np.concatenate([np.asarray(v, dtype=float) for v in values]), 0, total))
    keep = np.concatenate([[True], np.diff(pts) > 1e-12])
    out: FloatArray = pts[keep]
    out[0], out[-1] = 0.0, total
    if out.shape[0] >= 2 and out[-1] - out[-2] <= 1e-12:
        out = np.delete(out, -2)
    return out


def evaluate(
    pieces: Sequence[CartesianPath],
    offsets: FloatArray,
    s: FloatArray,
    fn: Callable[[CartesianPath, FloatArray], FloatArray],
    tail: tuple[int, ...],
) -> FloatArray:
    """Evaluate ``fn(piece, local_s)`` piece by piece and assemble the result.

    A point exactly on a joint belongs to the later piece (the last piece at the very end).

    Args:
        pieces: the pieces, in order.
        offsets: global start arc length of each piece [m], shape (K,).
        s: global arc lengths [m], shape (N,).
        fn: the per-piece evaluation, returning shape (n,) + tail.
        tail: trailing shape of ``fn``'s result.

    Returns:
        Shape (N,) + tail.
    """
    idx = np.clip(np.searchsorted(offsets, s, side="right") - 1, 0, len(pieces) - 1)
    out = np.empty((s.shape[0], *tail))
    for k in np.unique(idx):
        mask = idx == k
        piece = pieces[int(k)]
        local = np.clip(s[mask] - offsets[k], 0.0, piece.length)
        out[mask] = fn(piece, local)
    return out


class PiecewiseOrientation(OrientationLaw):
    """The orientation of consecutive paths, each from its own law, on global arc length.

    Args:
        pieces: the paths, in order.
    """

    def __init__(self, pieces: Sequence[CartesianPath]) -> None:
        self.pieces = tuple(pieces)
        self.offsets = offsets_of(self.pieces)
        self.total = float(sum(p.length for p in self.pieces))

    def bind(self, length: float) -> PiecewiseOrientation:
        """Check that ``length`` is the total length of the pieces."""
        if abs(length - self.total) > 1e-9 * max(1.0, length):
            raise InvalidInput("length", f"{self.total:.12g} m", f"{length:.12g} m")
        return self

    def rotation(self, s: ArrayLike) -> FloatArray:
        """Return the rotations of the pieces, shape (N, 3, 3)."""
        return evaluate(
            self.pieces, self.offsets, np.clip(as_s_array(s), 0.0, self.total),
            lambda p, t: p.rotation(t), (3, 3),
        )

    def omega(self, s: ArrayLike) -> FloatArray:
        """Return the angular rates of the pieces [rad/m], shape (N, 3)."""
        return evaluate(
            self.pieces, self.offsets, np.clip(as_s_array(s), 0.0, self.total),
            lambda p, t: p.omega(t), (3,),
        )

    def omega_d(self, s: ArrayLike) -> FloatArray:
        """Return the angular rate derivatives of the pieces [rad/m^2], shape (N, 3)."""
        return evaluate(
            self.pieces, self.offsets, np.clip(as_s_array(s), 0.0, self.total),
            lambda p, t: p.omega_d(t), (3,),
        )
