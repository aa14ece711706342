"""Boundary checks: convert user input to float arrays and say what was wrong."""

from __future__ import annotations

from typing import Any

import numpy as np

from joulepath.errors import InvalidInput


def _describe(a: np.ndarray) -> str:
    return f"an array of shape {a.shape}"


def check_array(
    value: Any,
    name: str,
    shape: tuple[int | None, ...] | None = None,
    *,
    finite: bool = True,
) -> np.ndarray:
    """Return ``value`` as a float array after checking its shape and finiteness.

    Args:
        value: anything ``np.asarray`` accepts.
        name: the argument's name, for the message.
        shape: expected shape; ``None`` entries match any length.
        finite: reject NaN and inf.

    Returns:
        A new float64 array.

    Raises:
        InvalidInput: wrong shape, not numeric, or not finite.
    """
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise InvalidInput(name, "numbers", repr(value)[:80]) from e
    if shape is not None:
        ok = a.ndim == len(shape) and all(
            want is None or want == got for want, got in zip(shape, a.shape, strict=True)
        )
        if not ok:
            want = "(" + ", ".join("any" if n is None else str(n) for n in shape) + ")"
            raise InvalidInput(name, f"an array of shape {want}", _describe(a))
    if finite and not np.isfinite(a).all():
        raise InvalidInput(name, "finite numbers", "NaN or inf")
    return a


def check_positive(value: Any, name: str, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float after checking it is positive and finite.

    Raises:
        InvalidInput: not a finite number, or not positive.
    """
    try:
        x = float(value)
    except (TypeError, ValueError) as e:
        raise InvalidInput(name, "a number", repr(value)[:80]) from e
    if not np.isfinite(x) or (x < 0 if allow_zero else x <= 0):
        raise InvalidInput(name, "a non-negative number" if allow_zero else "a positive number",
                           repr(x))
    return x


def check_transform(value: Any, name: str) -> np.ndarray:
    """Return a (4, 4) homogeneous transform after checking its rotation is proper.

    Raises:
        InvalidInput: wrong shape, non-finite, or rotation not orthonormal with det +1.
    """
    t = check_array(value, name, (4, 4))
    r = t[:3, :3]
    if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
        raise InvalidInput(name, "a rotation part that is orthonormal with det +1",
                           "a matrix that is not a rotation")
    if not np.allclose(t[3], [0.0, 0.0, 0.0, 1.0]):
        raise InvalidInput(name, "last row [0, 0, 0, 1]", str(t[3]))
    return t


def check_rotation(value: Any, name: str) -> np.ndarray:
    """Return a (3, 3) rotation matrix after checking it is proper orthonormal.

    Raises:
        InvalidInput: wrong shape, non-finite, or not a rotation.
    """
    r = check_array(value, name, (3, 3))
    if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
        raise InvalidInput(name, "a rotation matrix (orthonormal, det +1)",
                           "a matrix that is not a rotation")
    return r
