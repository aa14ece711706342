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


#: d^order/dt^order t^p = _FALLING[order][p] t^(p − order): p (p − 1) … (p − order + 1).
_FALLING = tuple(tuple(float(np.prod(np.arange(p - order + 1, p + 1))) if order else 1.0
                       for p in range(6)) for order in range(3))


def _powers(t: np.ndarray, order: int) -> np.ndarray:
    """Rows d^order/dt^order of [1, t, …, t⁵] at t, shape (M, 6)."""
    out = np.zeros((t.shape[0], 6))
    coef = _FALLING[order]
    for p in range(order, 6):
        out[:, p] = coef[p] * t ** (p - order)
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


def quintic_hermite_inside(x: np.ndarray, y: np.ndarray, dy: np.ndarray, ddy: np.ndarray,
                           sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and second derivatives of the interpolant at the same fractions of every interval.

    The interpolant of :func:`quintic_hermite` at x_k + σ_m h_k for every interval k:
    with σ shared by all intervals the basis values are one (M, 6) table, and the
    evaluation is one matrix product over all intervals and dimensions (the general
    routine builds an (M·(N − 1), 6, d) stack per derivative).

    Args:
        x: strictly increasing nodes, (N,).
        y: values at the nodes, (N, d) (unused: only the derivatives are returned).
        dy: first derivatives at the nodes, (N, d).
        ddy: second derivatives at the nodes, (N, d).
        sigma: fractions of the interval in [0, 1], (M,).

    Returns:
        First and second derivatives, each (N − 1, M, d).
    """
    h = np.diff(x)[:, None]  # (N-1, 1)
    coeff = np.stack([y[:-1], h * dy[:-1], h**2 * ddy[:-1], h**2 * ddy[1:], h * dy[1:],
                      y[1:]], axis=0)  # (6, N-1, d)
    flat = coeff.reshape(6, -1)
    t = np.asarray(sigma, dtype=float)
    out = []
    for order in (1, 2):
        w = _powers(t, order) @ _BASIS.T  # (M, 6)
        val = (w @ flat).reshape(t.shape[0], h.shape[0], -1)  # (M, N-1, d)
        out.append(np.transpose(val, (1, 0, 2)) / h[:, :, None] ** order)
    return out[0], out[1]
