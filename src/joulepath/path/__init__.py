"""Cartesian TCP paths parameterised by arc length, with exact first and second derivatives.

Geometry (:class:`Line`, :class:`Circle`, :class:`Arc`, :class:`Polyline`, :class:`Spline`,
:class:`Composite`, :func:`from_csv`) gives ``p(s)``, ``p'(s)`` (unit) and ``p''(s)``; an
orientation law (:class:`ConstantOrientation`, :class:`InterpolatedOrientation`) gives
``R(s)``, ``omega(s)`` with ``dR/ds = skew(omega) R`` and ``omega'(s)``. SI units throughout.
"""

from joulepath.path.arc import Arc
from joulepath.path.base import S_TOL, CartesianPath
from joulepath.path.circle import Circle
from joulepath.path.composite import Composite
from joulepath.path.constant import TOOL_DOWN, ConstantOrientation
from joulepath.path.csvfile import from_csv
from joulepath.path.interpolated import InterpolatedOrientation
from joulepath.path.line import Line
from joulepath.path.orientation import OrientationLaw
from joulepath.path.polyline import Polyline
from joulepath.path.spline import Spline

__all__ = [
    "S_TOL",
    "TOOL_DOWN",
    "Arc",
    "CartesianPath",
    "Circle",
    "Composite",
    "ConstantOrientation",
    "InterpolatedOrientation",
    "Line",
    "OrientationLaw",
    "Polyline",
    "Spline",
    "from_csv",
]
