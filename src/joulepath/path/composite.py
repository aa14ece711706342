"""Concatenation of paths end to end."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from joulepath.errors import InvalidInput
from joulepath.path import _piecewise
from joulepath.path._so3 import angle_between
from joulepath.path._types import FloatArray
from joulepath.path.base import CartesianPath

GAP_TOL = 1e-9
"""Largest accepted distance [m] between one segment's end and the next one's start."""
TANGENT_TOL = 1e-6
"""Largest accepted tangent direction change [rad] at a joint."""
ROTATION_TOL = 1e-6
"""Largest accepted orientation jump [rad] at a joint."""


class Composite(CartesianPath):
    """Paths joined end to end, on one global arc length.

    Each segment keeps its own orientation law; the composite's orientation is the
    segment's at the corresponding local arc length. At a joint the later segment is used.

    Args:
        segments: the paths, in order, at least one.

    Attributes:
        segments: the segments (tuple).
        offsets: global arc length at which each segment starts [m], shape (K,).

    Raises:
        InvalidInput: no segments, an element that is not a CartesianPath, a gap larger than
            1e-9 m between consecutive segments, a tangent discontinuity (sharp corner) larger
            than 1e-6 rad, or an orientation jump larger than 1e-6 rad at a joint.
    """

    def __init__(self, segments: Sequence[CartesianPath]) -> None:
        segs = tuple(segments)
        if not segs:
            raise InvalidInput("segments", "at least one path", "an empty sequence")
        for i, seg in enumerate(segs):
            if not isinstance(seg, CartesianPath):
                raise InvalidInput(f"segments[{i}]", "a CartesianPath", type(seg).__name__)
        for i in range(len(segs) - 1):
            a, b = segs[i], segs[i + 1]
            end_s = np.array([a.length])
            zero = np.zeros(1)
            gap = float(np.linalg.norm(a.position(end_s)[0] - b.position(zero)[0]))
            if gap > GAP_TOL:
                raise InvalidInput(
                    f"segments[{i + 1}]",
                    f"a start within {GAP_TOL:g} m of the end of segments[{i}]",
                    f"a gap of {gap:.6g} m",
                )
            t1, t2 = a.d1(end_s)[0], b.d1(zero)[0]
            turn = float(np.arctan2(np.linalg.norm(np.cross(t1, t2)), t1 @ t2))
            if turn > TANGENT_TOL:
                raise InvalidInput(
                    f"segments[{i + 1}]",
                    f"a start tangent equal to the end tangent of segments[{i}] (a sharp corner "
                    "has infinite curvature: the robot would have to stop there; blend it, e.g. "
                    "with Polyline(..., blend_radius=0.01) or an Arc)",
                    f"a corner of {np.degrees(turn):.6g} deg",
                )
            jump = angle_between(a.rotation(end_s)[0], b.rotation(zero)[0])
            if jump > ROTATION_TOL:
                raise InvalidInput(
                    f"segments[{i + 1}]",
                    f"a start orientation equal to the end orientation of segments[{i}]",
                    f"a jump of {np.degrees(jump):.6g} deg",
                )
        self.segments = segs
        self.offsets: FloatArray = _piecewise.offsets_of(segs)
        self._length = float(sum(seg.length for seg in segs))
        self._attach_orientation(_piecewise.PiecewiseOrientation(segs))

    @property
    def length(self) -> float:
        """Sum of the segment lengths [m]."""
        return self._length

    @property
    def breakpoints(self) -> FloatArray:
        """Segment joints and the segments' own breakpoints [m], sorted, shape (M,)."""
        pts = [seg.breakpoints + off for seg, off in zip(self.segments, self.offsets, strict=True)]
        return _piecewise.merge_breakpoints(pts, self._length)

    def _position(self, s: FloatArray) -> FloatArray:
        return _piecewise.evaluate(self.segments, self.offsets, s, lambda p, t: p.position(t), (3,))

    def _d1(self, s: FloatArray) -> FloatArray:
        return _piecewise.evaluate(self.segments, self.offsets, s, lambda p, t: p.d1(t), (3,))

    def _d2(self, s: FloatArray) -> FloatArray:
        return _piecewise.evaluate(self.segments, self.offsets, s, lambda p, t: p.d2(t), (3,))

    def __repr__(self) -> str:
        return f"Composite({list(self.segments)!r})"
