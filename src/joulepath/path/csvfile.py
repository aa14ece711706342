"""Reading waypoint paths from CSV files."""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path

import numpy as np

from joulepath.errors import InvalidInput
from joulepath.path.orientation import OrientationLaw
from joulepath.path.polyline import Polyline
from joulepath.path.spline import Spline

_SCALE = {"m": 1.0, "mm": 1e-3}


def from_csv(
    path: str | os.PathLike[str],
    kind: str = "spline",
    blend_radius: float = 0.0,
    units: str = "m",
    orientation: OrientationLaw | None = None,
) -> Spline | Polyline:
    """Read waypoints from a CSV file with a header row containing x, y, z.

    Column names are matched case-insensitively after stripping blanks; other columns are
    ignored, and so are empty rows.

    Args:
        path: the CSV file.
        kind: "spline" (:class:`Spline` through the points) or "polyline"
            (:class:`Polyline` with ``blend_radius``).
        blend_radius: corner blend distance for ``kind="polyline"``, always in metres [m]
            whatever ``units`` says.
        units: unit of the coordinates in the file, "m" or "mm".
        orientation: orientation law; default tool pointing down.

    Returns:
        The path, coordinates in metres.

    Raises:
        InvalidInput: an unknown ``kind`` or ``units``, an unreadable or empty file, missing
            x/y/z columns, a non-numeric or non-finite value (the message gives the line),
            fewer than 2 points, or any error the path class raises.
    """
    if kind not in ("spline", "polyline"):
        raise InvalidInput("kind", "'spline' or 'polyline'", repr(kind))
    if units not in _SCALE:
        raise InvalidInput("units", "'m' or 'mm'", repr(units))
    name = str(path)
    try:
        with Path(path).open(newline="", encoding="utf-8-sig") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise InvalidInput(name, "a readable CSV text file", f"{type(e).__name__}: {e}") from e
    numbered = [(k + 1, r) for k, r in enumerate(rows) if any(c.strip() for c in r)]
    if not numbered:
        raise InvalidInput(name, "a CSV file with a header row x,y,z and points", "an empty file")
    header_line, header = numbered[0]
    cols = [c.strip().lower() for c in header]
    missing = [c for c in ("x", "y", "z") if c not in cols]
    if missing:
        raise InvalidInput(
            name, "a header row with columns x, y, z",
            f"header {header!r} (line {header_line}) without {', '.join(missing)}",
        )
    idx = [cols.index(c) for c in ("x", "y", "z")]
    points = []
    for line, row in numbered[1:]:
        vals = []
        for c, i in zip("xyz", idx, strict=True):
            cell = row[i].strip() if i < len(row) else ""
            try:
                v = float(cell)
            except ValueError:
                raise InvalidInput(
                    f"{name} line {line}", f"a number in column {c}", repr(cell)
                ) from None
            if not math.isfinite(v):
                raise InvalidInput(f"{name} line {line}", f"a finite number in column {c}",
                                   repr(cell))
            vals.append(v)
        points.append(vals)
    if len(points) < 2:
        raise InvalidInput(name, "at least 2 points", f"{len(points)}")
    pts = np.array(points) * _SCALE[units]
    if kind == "spline":
        return Spline(pts, orientation=orientation)
    return Polyline(pts, blend_radius=blend_radius, orientation=orientation)
