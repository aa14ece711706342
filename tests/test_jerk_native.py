"""The compiled jerk rows (``_jerk_native.c``) against their NumPy original.

The jerk block's kernels do the NumPy code's operations in the same order (no FMA
contraction), so there the oracle is exact: the same bits for the values, the gradients
and the dual-weighted Hessian sum, on every row family and boundary. The row block's
Newton kernels (Jᵀw, J dv, the band) sum each row left to right where NumPy calls BLAS
(whose order depends on the BLAS kernel): J dv is the same bits, the sums agree to
round-off, and whole solves agree within the solver's tolerance. The NumPy code itself
is checked against :func:`joulepath.timelaw.jerk.jerk_rows` and finite differences in
tests/test_jerk_fast.py.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
import pytest

from joulepath.timelaw import CycleTime, Problem
from joulepath.timelaw.methods import energy_optimal, time_optimal
from joulepath.timelaw.solvers import _banded_jerk, banded_ipm
from joulepath.timelaw.solvers._banded_eval import Q, _Band
from joulepath.timelaw.solvers._banded_jerk import JerkBlock, _column_view

NATIVE = _banded_jerk.NATIVE
needs_native = pytest.mark.skipif(NATIVE is None, reason="JOULEPATH_NO_NATIVE is set")


@pytest.fixture(scope="module")
def circle(jerk_circle: Problem) -> Problem:
    return jerk_circle


class _Switch:
    """Run a callable once with the compiled kernels and once with NumPy's."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.mp = monkeypatch

    def both(self, fn: Callable[[], Any]) -> tuple[Any, Any]:
        self.mp.setattr(_banded_jerk, "NATIVE", NATIVE)
        native = fn()
        self.mp.setattr(_banded_jerk, "NATIVE", None)
        numpy = fn()
        self.mp.setattr(_banded_jerk, "NATIVE", NATIVE)
        return native, numpy


def test_native_kernels_are_built() -> None:
    # setup.py builds them with the package (`make` installs it); without a C compiler
    # the install goes on and NumPy runs the same arithmetic. JOULEPATH_NO_NATIVE=1 asks
    # for NumPy on purpose (make test-kernels runs the jerk tests so once).
    if os.environ.get("JOULEPATH_NO_NATIVE", "") not in ("", "0"):
        assert NATIVE is None
        return
    assert NATIVE is not None, (
        "joulepath.timelaw.solvers._jerk_native was not built: install a C compiler "
        "(gcc) and the Python headers, then `pip install -e .` again (make does it), or "
        "set JOULEPATH_NO_NATIVE=1 to run the NumPy kernels")
    assert NATIVE.VERSION == _banded_jerk.NATIVE_VERSION


@needs_native
@pytest.mark.parametrize(("boundary", "speed", "joints", "tight"), [
    ("cyclic", 0.3, None, False), ("rest", 0.3, None, False),
    ("cyclic", 12.0, None, True), ("rest", 12.0, {0, 2}, True), ("rest", 2.0, {1}, False)])
def test_native_rows_give_numpys_bits(circle: Problem, monkeypatch: pytest.MonkeyPatch,
                                      boundary: str, speed: float, joints: set[int] | None,
                                      tight: bool) -> None:
    # 0.3 m/s: intervals far longer than Δt_c; 12 m/s: Δt_c / Δt_k from 0.5 to 2, where
    # the window rows' jump counts bend; rest ends have √b = 0 (derivatives set to 0)
    p = circle.with_(boundary=boundary)
    rng = np.random.default_rng(11)
    scale = rng.uniform(0.6, 1.0, (p.path.n, p.robot.dof)) if tight else None
    block = JerkBlock(p, joints, scale)
    sw = _Switch(monkeypatch)
    for _ in range(3):
        v = rng.uniform(speed / 6.0, speed, p.path.n)
        if boundary == "rest":
            v[[0, -1]] = 0.0
        b = v**2
        f_nat, f_np = sw.both(partial(block.values, b))
        assert np.array_equal(f_nat, f_np)
        e_nat, e_np = sw.both(partial(block.evaluate, b, hessian=False))
        assert np.array_equal(e_nat.f, e_np.f)
        assert e_nat.g is not None and e_np.g is not None
        for g_nat, g_np in zip(e_nat.g, e_np.g, strict=True):
            assert np.array_equal(g_nat, np.broadcast_to(g_np, g_nat.shape))
        # the duals as the solver passes them: a column slice of every row's duals
        duals = rng.standard_normal((p.path.n - 1, 4 + block.r))
        for wts in (duals[:, 4:], np.ascontiguousarray(duals[:, 4:]), duals[:, 4:].T.T):
            h_nat, h_np = sw.both(partial(block.hessian_sum, b, wts))
            for x, y in zip(h_nat, h_np, strict=True):
                assert np.array_equal(x, y)


def test_column_view_reads_a_slice_in_place_and_copies_otherwise() -> None:
    owner = np.arange(30.0)
    a = owner[3:27].reshape(4, 6)
    for view in (a[:, 2:5], a[1:, 2:5], np.zeros((5, 7))[:, 4:]):
        base, ld, off = _column_view(view)
        assert np.shares_memory(base, view)
        k, j = np.arange(view.shape[0])[:, None], np.arange(view.shape[1])
        assert np.array_equal(base.ravel()[k * ld + off + j], view)
    t = a.T[:3]  # (3, 4), Fortran order: copied
    base, ld, off = _column_view(t)
    assert not np.shares_memory(base, a) and (ld, off) == (4, 0) and np.array_equal(base, t)
    every_other = a[:, ::2]
    base, ld, off = _column_view(every_other)
    assert (ld, off) == (3, 0) and np.array_equal(base, every_other)


@needs_native
def test_native_rows_refuse_buffers_of_the_wrong_size(circle: Problem) -> None:
    assert NATIVE is not None
    block = JerkBlock(circle)
    m, r = circle.path.n - 1, block.r
    c = block._c
    f = np.empty((m, r))
    with pytest.raises(ValueError, match="expected"):
        NATIVE.rows(0, np.ones(m), c["pc"], c["pc2"], c["lc"], c["sc"], c["sc2"], c["sx"],
                    block._codes64, block.dt_c, 1, m, r, f, f, f, f, r, 0)
    with pytest.raises(ValueError, match="too small"):
        NATIVE.rows(0, np.ones(m + 1), c["pc"], c["pc2"], c["lc"], c["sc"], c["sc2"],
                    c["sx"], block._codes64, block.dt_c, 1, m, r, f[:-1], f, f, f, r, 0)


@needs_native
@pytest.mark.parametrize("c0", [4, 0])
def test_native_newton_rows_are_numpys(circle: Problem, monkeypatch: pytest.MonkeyPatch,
                                       c0: int) -> None:
    # the row block as the solver holds it: c0 limit rows, then the jerk rows with their
    # third-node gradient g2; random weights, steps, slacks' Σ and curvature
    block = JerkBlock(circle)
    m, rj = circle.path.n - 1, block.r
    r = c0 + rj
    rng = np.random.default_rng(5)
    b = rng.uniform(0.01, 0.2, m + 1)
    rows = Q(rng.standard_normal((m, r)), rng.standard_normal((m, r)),
             rng.standard_normal((m, r)), rng.standard_normal((m, c0)), 0.0,
             rng.standard_normal((m, c0)))
    tail = banded_ipm._JerkTail(c0, rng.standard_normal((m, rj)), block, b)
    w, dv = rng.standard_normal((m, r)), rng.standard_normal(m + 1)
    sig, curv = rng.uniform(0.0, 3.0, (m, r)), rng.standard_normal((m, r))
    sw = _Switch(monkeypatch)
    jv_nat, jv_np = sw.both(partial(banded_ipm._rows_jv, rows, dv, tail))
    assert np.array_equal(jv_nat, jv_np)
    jt_nat, jt_np = sw.both(partial(banded_ipm._rows_t, m + 1, rows, w, tail))
    # two orders of summing r products: each within r ε Σ|terms| of the exact sum
    eps = np.finfo(float).eps
    terms = float((np.abs(w) * (np.abs(rows.g0) + np.abs(rows.g1))).sum(axis=1).max()
                  + (np.abs(w[:, c0:]) * np.abs(tail.g2)).sum(axis=1).max())
    assert np.abs(jt_nat - jt_np).max() <= 2 * (r + 2) * eps * terms

    def band() -> np.ndarray:
        out = _Band(m + 1)
        out.ab += 1.0  # the band holds the objective's part already
        banded_ipm._rows_band(out, rows, sig, curv, tail)
        return out.ab

    ab_nat, ab_np = sw.both(band)
    # each entry: 1 + sums of r products Σ g g of size ≤ 3 · 4² and the curvature terms
    bound = 1.0 + 2 * (np.abs(sig) * (np.abs(rows.g0) + np.abs(rows.g1) + np.abs(
        np.hstack([np.zeros((m, c0)), tail.g2]))) ** 2).sum(axis=1).max()
    bound += float(np.abs(np.stack(block.hessian_sum(b, curv[:, c0:]))).max())
    assert np.abs(ab_nat - ab_np).max() <= 4 * (r + 8) * eps * bound


@needs_native
@pytest.mark.parametrize("boundary", ["cyclic", "rest"])
def test_native_solves_are_numpys(circle: Problem, monkeypatch: pytest.MonkeyPatch,
                                  boundary: str) -> None:
    # the whole jerk-limited solves, time-optimal and energy-optimal at 1.3 T_min: the
    # row sums round differently (see the module docstring), so the answers agree
    # within the solvers' tolerances (1e-8 on the scaled optimality error), not bits
    p = circle.with_(boundary=boundary)
    sw = _Switch(monkeypatch)
    t_nat, t_np = sw.both(lambda: time_optimal.solve(p.with_(cycle_time=CycleTime.free())))
    assert t_nat.ok and t_np.ok
    assert t_nat.cycle_time == pytest.approx(t_np.cycle_time, rel=1e-8)
    fixed = p.with_(cycle_time=CycleTime.fixed(1.3 * t_np.cycle_time))
    e_nat, e_np = sw.both(lambda: energy_optimal.solve(fixed))
    assert e_nat.ok and e_np.ok and e_nat.info.get("backend") == "fast"
    assert e_nat.energy == pytest.approx(e_np.energy, rel=1e-8)
    assert e_nat.profile is not None and e_np.profile is not None
    np.testing.assert_allclose(np.sqrt(e_nat.profile.b), np.sqrt(e_np.profile.b), rtol=1e-4,
                               atol=1e-6)
