"""Small vectorised helpers on rotation matrices (SO(3))."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from joulepath.path._types import FloatArray


def skew(w: FloatArray) -> FloatArray:
    """Return the skew-symmetric matrices of vectors.

    Args:
        w: vectors, shape (N, 3).

    Returns:
        ``[w]x`` with ``[w]x @ v == cross(w, v)``, shape (N, 3, 3).
    """
    out = np.zeros((w.shape[0], 3, 3))
    out[:, 0, 1] = -w[:, 2]
    out[:, 0, 2] = w[:, 1]
    out[:, 1, 0] = w[:, 2]
    out[:, 1, 2] = -w[:, 0]
    out[:, 2, 0] = -w[:, 1]
    out[:, 2, 1] = w[:, 0]
    return out


def exp_map(w: FloatArray) -> FloatArray:
    """Return the rotations ``exp([w]x)`` of rotation vectors.

    Args:
        w: rotation vectors (axis times angle) [rad], shape (N, 3).

    Returns:
        Rotation matrices, shape (N, 3, 3).
    """
    return np.asarray(Rotation.from_rotvec(w).as_matrix(), dtype=float).reshape(-1, 3, 3)


def log_map(r: FloatArray) -> FloatArray:
    """Return the rotation vectors of rotations (angle in [0, pi]).

    Args:
        r: rotation matrices, shape (N, 3, 3).

    Returns:
        Rotation vectors [rad], shape (N, 3).
    """
    return np.asarray(Rotation.from_matrix(r).as_rotvec(), dtype=float).reshape(-1, 3)


def nearest_rotation(r: FloatArray) -> FloatArray:
    """Return the proper rotation nearest (Frobenius norm) to a (3, 3) matrix.

    Args:
        r: an almost-orthonormal matrix with positive determinant, shape (3, 3).

    Returns:
        An exactly orthonormal matrix (to rounding) with det +1, shape (3, 3).
    """
    u, _, vt = np.linalg.svd(r)
    d = np.sign(np.linalg.det(u @ vt))
    out: FloatArray = u @ np.diag([1.0, 1.0, d]) @ vt
    return out


def angle_between(r1: FloatArray, r2: FloatArray) -> float:
    """Return the angle of the rotation ``r2 @ r1.T`` [rad].

    Args:
        r1: rotation, shape (3, 3).
        r2: rotation, shape (3, 3).
    """
    return float(np.linalg.norm(log_map((r2 @ r1.T)[None])[0]))
