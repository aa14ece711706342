"""Quintic Hermite interpolation of a function known with two derivatives at nodes."""

from __future__ import annotations

import numpy as np

# Rows: basis functions for (p0, h·v0, h²·a0, h²·a1, h·v1, p1); columns: powers t⁰..t⁵.
_BASIS = np.array([
    [1.0, 0.0, 0.0, -10.0, 15.0, -6.0],
    [0.0, 1.0, 0.0, -6.0, 8.0, -3.0],
    [0.0, 0.0, 0.5, -1.5, 1.5, -0.5],
    [0.0, 0.0, 0.0, 0.5, -1.0, 0.5],
    [0.0, 0.0, 0.0, -4.0, 7.0, -3.0],
    [0.0, 0.0, 0.0, 10.0, -15.0, 6.0],
])


def _powers(t: np.ndarray, order: int) -> np.ndarray:
    """Rows d^order/dt^order of [1, t, …, t⁵] at t, shape (M, 6)."""
    out = np.zeros((t.shape[0], 6))
    for p in range(order, 6):
        coef = float(np.prod(np.arange(p - order + 1, p + 1))) if order else 1.0
        out[:, p] = coef * t ** (p - order)
    return out


def quintic_hermite(
    x: np.ndarray, y: np.ndarray, dy: np.ndarray, ddy: np.ndarray, xq: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Evaluate the C² quintic Hermite interpolant and its first two derivatives.

    Args:
        x: strictly increasing nodes, (N,).
        y: values at the nodes, (N, d).
        dy: first derivatives at the nodes, (N, d).
        ddy: second derivatives at the nodes, (N, d).
        xq: query points inside [x[0], x[-1]], (M,).

    Returns:
        Values, first and second derivatives at xq, each (M, d).
    """
    k = np.clip(np.searchsorted(x, xq, side="right") - 1, 0, x.shape[0] - 2)
    h = (x[k + 1] - x[k])[:, None]
    t = (xq - x[k]) / h[:, 0]
    coeff = np.stack([y[k], h * dy[k], h**2 * ddy[k], h**2 * ddy[k + 1], h * dy[k + 1], y[k + 1]],
                     axis=1)  # (M, 6, d)
    out = []
    for order in range(3):
        w = _powers(t, order) @ _BASIS.T  # (M, 6) basis values
        out.append(np.einsum("mb,mbd->md", w, coeff) / h**order)
    return out[0], out[1], out[2]
