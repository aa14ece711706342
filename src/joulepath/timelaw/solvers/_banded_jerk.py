r"""The jerk rows of :mod:`joulepath.timelaw.jerk` as a row block of the banded solver.

The banded interior-point method (:mod:`joulepath.timelaw.solvers.banded_ipm`) works in b = ṡ²
at the nodes. Every jerk row of :func:`joulepath.timelaw.jerk.jerk_rows` involves at
most three neighbouring nodes; each is *anchored* at the first of them, interval k, and
written in u = (b_k, b_{k+1}, b_{k+2}), w = √u as

.. math::

    r = \big((P·u)(S·w) + (P_2·u)(S_2·w) + (L·u)\, G(Δt_c\, S_x·w)\big) / J_{row},

with three coefficients per vector: the accelerations q̈⁺_k = q'_k a_k + q''_k b_k and
q̈⁻_{k+1} = q'_{k+1} a_k + q''_{k+1} b_{k+1} are linear in b (L), and so are the rates'
factors 3 q'' a + q''' b (P, P_2; :func:`~joulepath.timelaw.jerk.node_rates`), the speed
ṡ_{k+1} they multiply and the inverse interval times 1/Δt_k = (ṡ_k + ṡ_{k+1})/(2Δs_k)
linear in √b (S, S_2; S_x), and G is the jump count of the family. Per joint the
families are

* ``window_low`` / ``window_high`` (node k+1, anchors k = 0 … M−2): P·u S·w + P_2·u S_2·w
  = Δt_c times the mean of the two intervals' rates at node k+1 (with
  ``jerk.ONE_SIDED_RATES`` off: their secants, S = 1/Δt), L·u = the jump j_{k+1}, G = c_lo or c_hi
  (:func:`~joulepath.timelaw.jerk.window_low`, :func:`~joulepath.timelaw.jerk.window_high`)
  of x̄ = Δt_c (1/Δt_k + 1/Δt_{k+1})/2; at the last anchor ``window_low``'s column holds
  the last interval's rate (the family ``interval`` of jerk_rows: the secant r_{M−1},
  at a rest end the rate at its start);
* ``rest`` (rest to rest only; anchors 0 and M−1): L = q̈⁺_0 and q̈⁻_N, G = 1.

A family with fewer anchors than M is padded with zero rows (value 0 within |r| ≤ 1, so
their slacks and duals stay central and never bind; :attr:`JerkBlock.real` marks the
rows that are jerk_rows'). The block has M anchors and R columns; its values and
derivatives (gradient 3-vectors and the six entries of the symmetric 3×3 Hessian) are
(M, R) arrays. The rows are the same formula as :func:`~joulepath.timelaw.jerk.jerk_rows`
(checked against it, and the derivatives against central differences, in
tests/test_jerk_fast.py).

Derivatives with respect to a node at rest (√b = 0, a fixed boundary node) are set to
0: such a node is not an unknown.

The values, the gradients and the weighted Hessian sum run compiled where the optional
extension ``_jerk_native`` was built at install time (``_jerk_native.c``: the same
operations in the same order, so the same bits; ``bench/bench_jerk_native.py`` measures
it); without it, or with ``JOULEPATH_NO_NATIVE=1``, they run in NumPy (:data:`NATIVE`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from joulepath.timelaw import jerk

if TYPE_CHECKING:
    from joulepath.timelaw.problem import Problem

__all__ = ["NATIVE", "JerkBlock", "JerkValues"]

#: The extension's version this module was written for (``_jerk_native.VERSION``): a build
#: left over from another version is not used.
NATIVE_VERSION = 6


def _load_native() -> ModuleType | None:
    """The compiled jerk rows, or None (not built, stale, or ``JOULEPATH_NO_NATIVE`` set)."""
    if os.environ.get("JOULEPATH_NO_NATIVE", "") not in ("", "0"):
        return None
    try:
        from joulepath.timelaw.solvers import _jerk_native  # type: ignore[attr-defined]
    except ImportError:
        return None
    return _jerk_native if getattr(_jerk_native, "VERSION", None) == NATIVE_VERSION else None


#: The compiled kernels in use (None: NumPy). Tests set it to None to compare both.
NATIVE: ModuleType | None = _load_native()


@dataclass
class JerkValues:
    """The jerk rows at one iterate, each (M, R): value and derivatives in u.

    ``g`` = (g0, g1, g2), ``h`` = (h00, h01, h02, h11, h12, h22); derivatives are None
    when only values were asked for.
    """

    f: np.ndarray
    g: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    h: tuple[np.ndarray, ...] | None = None


def _counts(code: int, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The jump count c(x) of a row family and its first two derivatives in x.

    Codes: 1 :func:`~joulepath.timelaw.jerk.window_low`, 2
    :func:`~joulepath.timelaw.jerk.window_high`. Integer powers only (a float power
    costs several times more per element).
    """
    if code == 1:  # (x − 1) − (x − 1) / (1 + x²)
        x2 = x * x
        iq = 1.0 / (1.0 + x2)
        t = (1.0 + 2.0 * x - x2) * iq * iq
        return ((x - 1.0) * x2 * iq, 1.0 - t, (2.0 * x - 2.0) * iq * iq + 4.0 * x * t * iq)
    whole = np.floor(x)
    f = x - whole
    if code == 2:  # 1 + ⌊x⌋ + frac(x)^p, p = 12
        f2 = f * f
        f4 = f2 * f2
        f10 = f4 * f4 * f2
        return 1.0 + whole + f10 * f2, 12.0 * f10 * f, 132.0 * f10
    raise ValueError(f"unknown jump-count code {code}")


def _node_rate_factors(ddq: np.ndarray, ds: np.ndarray, rest: bool
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """P and P_2 of the rates at the nodes (:func:`joulepath.timelaw.jerk.node_rates`).

    Over anchor k's nodes (b_k, b_{k+1}, b_{k+2}), (3, M) each: the factor
    3 q''_{k+1} a_k + q'''_k b_{k+1} of interval k's rate at its end, and
    3 q''_{k+1} a_{k+1} + q'''_{k+1} b_{k+1} of interval k+1's at its start (both multiply
    ṡ_{k+1}); with ``rest`` the last interval's factor at its start, (3,), else None.

    Args:
        ddq: one joint's q'' at the nodes, (N,).
        ds: interval lengths, (M,) [m].
        rest: whether the path ends at rest.
    """
    m = ds.shape[0]
    inv = 0.5 / ds
    d3 = np.diff(ddq) / ds
    end = np.zeros((3, m))
    end[0], end[1] = -3.0 * ddq[1:] * inv, 3.0 * ddq[1:] * inv + d3
    start1 = np.zeros((3, m))
    start1[1, :-1] = -3.0 * ddq[1:-1] * inv[1:] + d3[1:]
    start1[2, :-1] = 3.0 * ddq[1:-1] * inv[1:]
    last = (np.array([-3.0 * ddq[-2] * inv[-1] + d3[-1], 3.0 * ddq[-2] * inv[-1], 0.0])
            if rest else None)
    return end, start1, last


def _column_view(a: np.ndarray) -> tuple[np.ndarray, int, int]:
    """(base, ld, off) of an (M, R) float64 array: a[k, j] = base.flat[k ld + off + j].

    An array whose rows are contiguous and evenly spaced inside a C-contiguous owner (a
    column slice of the solver's (M, L) duals) is read in place; any other layout is
    copied to a contiguous one (ld = R, off = 0).
    """
    m, r = a.shape
    base = a.base
    if (a.dtype == np.float64 and isinstance(base, np.ndarray) and base.dtype == np.float64
            and base.flags.c_contiguous and a.strides[1] == 8 and a.strides[0] % 8 == 0
            and a.strides[0] >= 8 * r):
        gap = a.__array_interface__["data"][0] - base.__array_interface__["data"][0]
        ld = a.strides[0] // 8
        if gap % 8 == 0 and gap >= 0 and gap // 8 + (m - 1) * ld + r <= base.size:
            return base, int(ld), int(gap // 8)
    return np.ascontiguousarray(a, dtype=float), r, 0


class JerkBlock:
    """The jerk rows of the chosen joints, anchored per interval (see the module doc).

    Args:
        problem: the problem with ``jerk_max`` (path, grid, boundary, sample time).
        joints: the joints whose rows are written (default every finite limit).
        scale: factors ≤ 1 on the limits per node and joint (N, dof), from
            :func:`joulepath.timelaw.jerk.tighten`; default ones.
    """

    def __init__(self, problem: Problem, joints: set[int] | None = None,
                 scale: np.ndarray | None = None) -> None:
        limits = problem.jerk_max
        assert limits is not None
        jp = problem.path
        n, dof = jp.n, jp.dof
        m = n - 1
        self.n = n
        ds = np.diff(jp.s)
        dt_c = float(problem.robot.sample_time)
        fac = np.ones((n, dof)) if scale is None else np.asarray(scale, dtype=float)
        self.scale = fac
        chosen = [j for j in range(dof) if np.isfinite(limits[j])
                  and (joints is None or j in joints)]
        self.joints = chosen
        inv = 0.5 / ds
        # per interval k: coefficients of (b_k, b_{k+1}) in q̈⁺_k, q̈⁻_{k+1}; 1/Δt_k in √b
        cols_l: list[np.ndarray] = []
        cols_p: list[np.ndarray] = []
        cols_p2: list[np.ndarray] = []
        bounds: list[np.ndarray] = []
        self.kinds: list[tuple[str, int]] = []
        s_k = np.zeros((3, m))
        s_k[0], s_k[1] = inv, inv
        s_k1 = np.zeros((3, m))
        s_k1[1, :-1], s_k1[2, :-1] = inv[1:], inv[1:]
        # the rates' speed factors S, S_2: the secants' 1/Δt (as x̄ keeps them), or with
        # each interval's rate at node k+1 (jerk.node_rates) ṡ_{k+1} for both, and the last
        # interval's rate at its start (ṡ_{M−1}) where the path ends at rest
        one_sided = jerk.ONE_SIDED_RATES and m > 1
        rest = problem.boundary == "rest"
        r_k, r_k1 = s_k, s_k1
        if one_sided:
            r_k, r_k1 = np.zeros((3, m)), np.zeros((3, m))
            r_k[1], r_k1[1, :-1] = 1.0, 1.0
            r_k[:, -1] = (1.0, 0.0, 0.0) if rest else s_k[:, -1]
        codes: list[int] = []
        real: list[np.ndarray] = []
        last = np.zeros(m, dtype=bool)
        last[-1] = True
        for j in chosen:
            dq, ddq = jp.dq[:, j], jp.ddq[:, j]
            lim = float(limits[j]) * fac[:, j]
            # q̈⁺_k over (k, k+1, k+2) of anchor k; q̈⁻_{k+1} likewise
            acc_r = np.zeros((3, m))
            acc_r[0], acc_r[1] = ddq[:-1] - dq[:-1] * inv, dq[:-1] * inv
            acc_l = np.zeros((3, m))
            acc_l[0], acc_l[1] = -dq[1:] * inv, dq[1:] * inv + ddq[1:]
            # the same quantities of interval k+1, written in anchor k's nodes
            acc_r1 = np.zeros((3, m))
            acc_r1[1, :-1], acc_r1[2, :-1] = acc_r[0, 1:], acc_r[1, 1:]
            acc_l1 = np.zeros((3, m))
            acc_l1[1, :-1], acc_l1[2, :-1] = acc_l[0, 1:], acc_l[1, 1:]
            pad = ~last  # anchors 0 … M−2 of the node families
            zero = np.zeros((3, m))
            jump = (acc_r1 - acc_l) * pad  # j_{k+1}
            big = np.full(m, 1.0)
            pair = np.concatenate([np.minimum(np.minimum(lim[:-2], lim[1:-1]), lim[2:]),
                                   [1.0]]) * dt_c
            if one_sided:
                end, start1, last_col = _node_rate_factors(ddq, ds, rest)
                rate_k = 0.5 * dt_c * end * pad
                rate_k[:, -1] = acc_l[:, -1] - acc_r[:, -1] if last_col is None else last_col
                rate_k1 = 0.5 * dt_c * start1 * pad
            else:
                rate_k = (acc_l - acc_r) * np.where(pad, 0.5 * dt_c, 1.0)
                rate_k1 = 0.5 * dt_c * (acc_l1 - acc_r1) * pad
            # window_low; at the last anchor the last interval's rate (kind interval)
            for kind, code in (("window_low", 1), ("window_high", 2)):
                if kind == "window_high" and n <= 2:
                    continue
                cols_l.append(jump)
                cols_p.append(rate_k if kind == "window_low" else rate_k * pad)
                cols_p2.append(rate_k1)
                bounds.append(np.where(pad, pair, lim[:-1] if kind == "window_low" else big))
                self.kinds.append((kind, j))
                codes.append(code)
                real.append(np.ones(m, dtype=bool) if kind == "window_low" else pad)
            if problem.boundary == "rest":
                ends = np.zeros((3, m))
                ends[:, 0] += acc_r[:, 0]
                ends[:, -1] += acc_l[:, -1]
                b_rest = np.ones(m)
                b_rest[0], b_rest[-1] = lim[0] * dt_c, lim[-1] * dt_c
                if m == 1:
                    # one interval: both ends on anchor 0 would add up; keep q̈⁺_0 only
                    ends = np.zeros((3, m))
                    ends[:, 0] = acc_r[:, 0]
                cols_l.append(ends)
                cols_p.append(zero)
                cols_p2.append(zero)
                bounds.append(b_rest)
                self.kinds.append(("rest", j))
                codes.append(0)
                ends_at = np.zeros(m, dtype=bool)
                ends_at[[0, -1]] = True
                real.append(ends_at)
        r = len(bounds)
        self.r = r
        # The inverse interval times S, S_2 are the same for every column (a row of a
        # family without a rate term has P = P_2 = 0, so its S does not matter), so they
        # are kept as (3, M, 1) and every S·w is an (M, 1) vector: bench/SOLVER_NOTES.md
        # (ipmspeed) — the jerk rows were a third of an iteration's work at N = 1000.
        self.sc = r_k[..., None]
        self.sc2 = r_k1[..., None]
        if r:
            bnd = np.stack(bounds, axis=1)  # (M, R)
            self.lc = np.stack(cols_l, axis=2) / bnd  # (3, M, R)
            self.pc = np.stack(cols_p, axis=2) / bnd
            self.pc2 = np.stack(cols_p2, axis=2) / bnd
            self.has_l = bool((self.lc != 0).any())
        else:
            self.lc = self.pc = self.pc2 = np.zeros((3, m, 0))
            self.has_l = False
        # the jump count's argument x = Δt_c σ_x, σ_x = the mean of 1/Δt_k and 1/Δt_{k+1}
        # where a second interval exists (the window rows), else 1/Δt_k; the same for
        # every column whose jump count depends on it (codes 1, 2), (3, M, 1)
        two = (s_k1 != 0).any(axis=0, keepdims=True)[..., None]
        self.sx = np.where(two, 0.5 * (s_k + s_k1)[..., None], s_k[..., None])
        self.dt_c = dt_c
        #: per column the jump count's code (0: c = 1; see :func:`_counts`), (R,)
        self.codes = np.array(codes, dtype=int)
        # the columns of each code, as strided slices where the pattern repeats per joint
        # (views, not copies, in the per-iteration evaluations)
        self._by_code: list[tuple[int, slice | np.ndarray]] = []
        for code in (1, 2):
            cols = np.flatnonzero(self.codes == code)
            if cols.size == 0:
                continue
            step = int(cols[1] - cols[0]) if cols.size > 1 else 1
            regular = step > 0 and np.array_equal(cols, np.arange(cols[0], cols[-1] + 1, step))
            self._by_code.append((code, slice(int(cols[0]), int(cols[-1]) + 1, step)
                                  if regular else cols))
        # which of the three nodes each coefficient block involves at all (P has no
        # b_{k+2} term, P_2 no b_k term): the products with zero blocks are skipped
        self._nz = {name: tuple(i for i in range(3) if (getattr(self, name)[i] != 0).any())
                    for name in ("pc", "pc2", "lc", "sc", "sc2", "sx")}
        #: which (anchor, column) entries are rows of :func:`jerk_rows` (others pad), (M, R)
        self.real = (np.stack(real, axis=1) if real else np.zeros((m, 0), dtype=bool))
        # The coefficient blocks a weighted sum of the rows' Hessians needs
        # (:meth:`hessian_sum`), stacked (K, M, R): the nonzero node blocks of P and P_2,
        # and per jump-count code with a curvature (1, 2) those of L on that code's
        # columns only (zero elsewhere).
        blocks: list[np.ndarray] = []
        self._agg: dict[tuple[str, int, int], int] = {}
        for t, name in enumerate(("pc", "pc2")):
            for i in self._nz[name]:
                self._agg[("p", t, i)] = len(blocks)
                blocks.append(getattr(self, name)[i])
        if self.has_l:
            for code, where in self._by_code:
                mask = np.zeros(r)
                mask[where] = 1.0
                for i in self._nz["lc"]:
                    self._agg[("l", code, i)] = len(blocks)
                    blocks.append(self.lc[i] * mask)
        # laid out (R, K, M): einsum's contraction over the leading axis is ~1.5× faster
        # than over the trailing short one
        self._agg_coef = (np.ascontiguousarray(np.stack(blocks).transpose(2, 0, 1))
                          if blocks else np.zeros((r, 0, m)))
        # for the compiled kernels: contiguous float64 blocks, and the aggregate's row of
        # each (term, node) (−1: none)
        self._c = {name: np.ascontiguousarray(getattr(self, name), dtype=float)
                   for name in ("pc", "pc2", "lc", "sc", "sc2", "sx")}
        self._codes64 = np.ascontiguousarray(self.codes, dtype=np.int64)
        slots = np.full((4, 3), -1, dtype=np.int64)
        for (kind, key, i), k in self._agg.items():
            slots[key if kind == "p" else 1 + key, i] = k
        self._slots = slots
        # (M, R, K): each anchor's coefficients together, for the compiled aggregation
        self._agg_coef_mrk = np.ascontiguousarray(self._agg_coef.transpose(2, 0, 1))

    def _nodes(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(u, √u) at every anchor, (3, M, 1) each (the node after the last is 0)."""
        m = self.n - 1
        u = np.zeros((3, m, 1))
        u[0, :, 0], u[1, :, 0] = b[:-1], b[1:]
        u[2, :-1, 0] = b[2:]
        u = np.maximum(u, 0.0)
        return u, np.sqrt(u)

    def _count(self, sw: np.ndarray, r: int, derivatives: bool
               ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """Jump counts G(x), x = Δt_c σ_x, and dG/dσ_x, d²G/dσ_x², each (M, R).

        ``sw`` = σ_x (M, 1), the same for every column; each code's count is computed
        once on it and broadcast into that code's columns.
        """
        m = sw.shape[0]
        g = np.ones((m, r))
        gp = np.zeros((m, r)) if derivatives else None
        gpp = np.zeros((m, r)) if derivatives else None
        for code, cols in self._by_code:
            c, c1, c2 = _counts(code, self.dt_c * sw)
            g[:, cols] = c
            if gp is not None and gpp is not None:
                gp[:, cols] = self.dt_c * c1
                gpp[:, cols] = self.dt_c**2 * c2
        return g, gp, gpp

    def _dot(self, name: str, u: np.ndarray) -> np.ndarray:
        """Σ_i c[i] u[i] over the nonzero node blocks i of coefficient ``name``."""
        c = getattr(self, name)
        nz = self._nz[name]
        if not nz:
            return np.zeros((c.shape[1], c.shape[2]))
        out = c[nz[0]] * u[nz[0]]
        for i in nz[1:]:
            out += c[i] * u[i]
        return np.asarray(out)

    def _native_rows(self, b: np.ndarray, gradients: bool) -> JerkValues:
        """:meth:`values` / :meth:`evaluate` without the Hessian, compiled."""
        assert NATIVE is not None
        m, r = self.n - 1, self.r
        c = self._c
        f = np.empty((m, r))
        g = (np.empty((m, r)), np.empty((m, r)), np.empty((m, r))) if gradients else (f, f, f)
        NATIVE.rows(1 if gradients else 0, np.ascontiguousarray(b, dtype=float), c["pc"],
                    c["pc2"], c["lc"], c["sc"], c["sc2"], c["sx"], self._codes64, self.dt_c,
                    int(self.has_l), m, r, f, *g, r, 0)
        return JerkValues(f, g if gradients else None)

    def _native_hessian(self, b: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """:meth:`hessian_sum`, compiled, as one (6, M) array.

        ``weights`` may be a column slice of a larger C-ordered block (the solver's
        duals of every row): the kernel reads it in place. −¼ w⁻³ per node comes from
        NumPy, whose power rounds differently from libm's.
        """
        assert NATIVE is not None
        m = self.n - 1
        b = np.ascontiguousarray(b, dtype=float)
        with np.errstate(divide="ignore"):
            bp = np.maximum(b, 0.0)
            iw = np.where(bp > 0, 1.0 / np.sqrt(bp), 0.0)
        quart = -0.25 * iw**3
        base, ld, off = _column_view(weights)
        h = np.empty((6, m))
        NATIVE.hessian(b, self._agg_coef_mrk, base, ld, off, self._slots, self._c["sc"],
                       self._c["sc2"], self._c["sx"], quart, self.dt_c, int(self.has_l), m,
                       self._agg_coef.shape[1], self.r, h)
        return h

    def values(self, b: np.ndarray) -> np.ndarray:
        """The rows' values r at b (N,), (M, R)."""
        if NATIVE is not None and self.r:
            return self._native_rows(b, False).f
        u, w = self._nodes(b)
        out = self._dot("pc", u) * self._dot("sc", w) + \
            self._dot("pc2", u) * self._dot("sc2", w)
        if self.has_l:
            cnt, _, _ = self._count(self._dot("sx", w), self.r, False)
            out = out + self._dot("lc", u) * cnt
        return np.asarray(out)

    def hessian_sum(self, b: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, ...]:
        """Σ_r weights_r ∇²r_r at b (N,): per anchor the symmetric 3×3 block in u.

        Its six entries (h00, h01, h02, h11, h12, h22), u = (b_k, b_{k+1}, b_{k+2}),
        (M,) each.
        What the Newton matrix needs of the rows' curvature (weights (M, R): the rows'
        duals z_U − z_L). The inverse interval times S, S_2, S_x are the same for every
        column and the jump count G the same for every column of one code, so the
        weighted sum of the rows is itself one row per anchor and code, with the
        coefficients P̄ = Σ_r w_r P_r, P̄_2, L̄_c aggregated once ((M, R) work for 10
        blocks); its Hessian, the formula of :meth:`evaluate`, is then (3, 3, M) arithmetic
        instead of six (M, R) arrays.
        """
        m = self.n - 1
        if NATIVE is not None and self.r:
            h = self._native_hessian(b, weights)
            return h[0], h[1], h[2], h[3], h[4], h[5]
        u, w = self._nodes(b)
        u1, w1 = u[..., 0], w[..., 0]  # (3, M)
        with np.errstate(divide="ignore"):
            iw = np.where(w1 > 0, 1.0 / w1, 0.0)
        half = 0.5 * iw
        quart = -0.25 * iw**3
        agg = np.einsum("rkm,rm->km", self._agg_coef,
                        np.ascontiguousarray(np.transpose(weights)))  # (K, M)

        def gather(kind: str, key: int) -> np.ndarray:
            """The aggregated coefficient of one term per node, (3, M) (0: no block)."""
            out = np.zeros((3, m))
            for i in range(3):
                k = self._agg.get((kind, key, i))
                if k is not None:
                    out[i] = agg[k]
            return out

        # The 3×3 blocks as (3, 3, M): a·dᵀ + d·aᵀ for the products, a diagonal for the
        # curvature of √b
        hm = np.zeros((3, 3, m))
        diag = np.zeros((3, m))
        for t, sn in enumerate(("sc", "sc2")):
            pbar = gather("p", t)
            sc = getattr(self, sn)[..., 0]  # (3, M), 0 where a node has no term
            dsw = sc * half
            hm += pbar[:, None] * dsw[None, :] + dsw[:, None] * pbar[None, :]
            diag += (pbar * u1).sum(axis=0) * (sc * quart)
        if self.has_l and self._by_code:
            sx = self.sx[..., 0]
            dsx = sx * half
            sigma = (sx * w1).sum(axis=0)
            a_bar = np.zeros((3, m))
            b_bar = np.zeros(m)
            c_bar = np.zeros(m)
            for code, _ in self._by_code:
                _, c1, c2 = _counts(code, self.dt_c * sigma)
                gp, gpp = self.dt_c * c1, self.dt_c**2 * c2
                lbar = gather("l", code)
                lu = (lbar * u1).sum(axis=0)
                a_bar += gp * lbar
                b_bar += lu * gpp
                c_bar += lu * gp
            hm += (a_bar[:, None] * dsx[None, :] + dsx[:, None] * a_bar[None, :]
                   + b_bar * (dsx[:, None] * dsx[None, :]))
            diag += c_bar * (sx * quart)
        for i in range(3):
            hm[i, i] += diag[i]
        return hm[0, 0], hm[0, 1], hm[0, 2], hm[1, 1], hm[1, 2], hm[2, 2]

    def evaluate(self, b: np.ndarray, hessian: bool = True) -> JerkValues:
        """Values, gradients and Hessians of the rows at b (N,), (M, R) each.

        ``hessian=False``: values and gradients only (``h`` None; the solver asks
        :meth:`hessian_sum` for the weighted sum it needs).

        f = Σ_t (P_t·u)(S_t·w) + (L·u) G(σ_x) over the two rate terms t, σ_x = S_x·w;
        with ∂σ/∂u_i = S_i / (2 w_i), ∂²σ/∂u_i² = −S_i / (4 w_i³):
        ∂f/∂u_i = Σ_t [P_ti σ_t + (P_t·u) ∂σ_ti] + L_i G + (L·u) G′ ∂σ_xi and
        ∂²f/∂u_i∂u_j = Σ_t [P_ti ∂σ_tj + P_tj ∂σ_ti + δ_ij (P_t·u) ∂²σ_ti]
        + G′ (L_i ∂σ_xj + L_j ∂σ_xi) + (L·u) (G″ ∂σ_xi ∂σ_xj + δ_ij G′ ∂²σ_xi).
        Zero blocks of the coefficients (:attr:`_nz`) are skipped; the S factors are
        (M, 1) columns shared by every row.
        """
        if NATIVE is not None and self.r and not hessian:
            return self._native_rows(b, True)
        u, w = self._nodes(b)
        with np.errstate(divide="ignore"):
            iw = np.where(w > 0, 1.0 / w, 0.0)  # (3, M, 1)
        half = [0.5 * iw[i] for i in range(3)]
        quart = [-0.25 * iw[i] ** 3 for i in range(3)]
        pairs = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
        shape = self.pc.shape[1:]
        f: np.ndarray = np.zeros(shape)
        g: list[np.ndarray | float] = [0.0, 0.0, 0.0]
        h: list[np.ndarray | float] = [0.0] * len(pairs)

        def add(acc: list[np.ndarray | float], q: int, term: np.ndarray) -> None:
            # every term is a fresh (M, R) product: the first is kept, the rest added in
            # place (no new array per term)
            a = acc[q]
            if isinstance(a, float):
                acc[q] = term
            else:
                a += term

        for pn, sn in (("pc", "sc"), ("pc2", "sc2")):
            pc, sc = getattr(self, pn), getattr(self, sn)
            pnz, snz = self._nz[pn], self._nz[sn]
            if not pnz:
                continue
            pu, sw = self._dot(pn, u), self._dot(sn, w)
            f += pu * sw
            dsw = {i: sc[i] * half[i] for i in snz}  # (M, 1) each
            for i in range(3):
                if i in pnz:
                    add(g, i, pc[i] * sw)
                if i in snz:
                    add(g, i, pu * dsw[i])
            for q, (i, jj) in enumerate(pairs if hessian else ()):
                if i == jj:
                    if i in pnz and i in snz:
                        add(h, q, pc[i] * (2.0 * dsw[i]))
                else:
                    if i in pnz and jj in snz:
                        add(h, q, pc[i] * dsw[jj])
                    if jj in pnz and i in snz:
                        add(h, q, pc[jj] * dsw[i])
                if i == jj and i in snz:
                    add(h, q, pu * (sc[i] * quart[i]))
        if self.has_l:
            lc, sx = self.lc, self.sx
            lnz, xnz = self._nz["lc"], self._nz["sx"]
            cnt, gp, gpp = self._count(self._dot("sx", w), self.r, True)
            assert gp is not None and gpp is not None
            lu = self._dot("lc", u)
            f += lu * cnt
            dsx = {i: sx[i] * half[i] for i in xnz}  # (M, 1) each
            lg = lu * gp
            for i in range(3):
                if i in lnz:
                    add(g, i, lc[i] * cnt)
                if i in xnz:
                    add(g, i, lg * dsx[i])
            if hessian:
                curv = lu * gpp
                gl = {i: gp * lc[i] for i in lnz}  # G′ L_i, (M, R)
                for q, (i, jj) in enumerate(pairs):
                    if i == jj:
                        if i in lnz and i in xnz:
                            add(h, q, gl[i] * (2.0 * dsx[i]))
                    else:
                        if i in lnz and jj in xnz:
                            add(h, q, gl[i] * dsx[jj])
                        if jj in lnz and i in xnz:
                            add(h, q, gl[jj] * dsx[i])
                    if i in xnz and jj in xnz:
                        add(h, q, curv * (dsx[i] * dsx[jj]))
                    if i == jj and i in xnz:
                        add(h, q, lg * (sx[i] * quart[i]))
        full = [np.broadcast_to(x, shape) if isinstance(x, np.ndarray) else np.zeros(shape)
                for x in (*g, *(h if hessian else ()))]
        return JerkValues(f, (full[0], full[1], full[2]), tuple(full[3:]) if hessian else None)
