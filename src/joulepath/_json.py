"""JSON as every reader accepts it: no bare NaN or Infinity, numpy scalars as numbers.

Python's ``json`` writes ``NaN`` and ``Infinity`` by default, which ``JSON.parse``, jq
and most other parsers refuse. Everything joulepath writes as JSON goes through
:func:`dumps`: a missing or non-finite number is ``null``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np


def jsonable(value: Any) -> Any:
    """``value`` with non-finite floats as None, numpy scalars and arrays as Python ones."""
    if isinstance(value, Mapping):
        return {str(k) if not isinstance(k, str) else k: jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [jsonable(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value: Any, **kwargs: Any) -> str:
    """``json.dumps`` of :func:`jsonable` (``value``), refusing NaN (``allow_nan=False``)."""
    import json

    kwargs.setdefault("allow_nan", False)
    return json.dumps(jsonable(value), **kwargs)
