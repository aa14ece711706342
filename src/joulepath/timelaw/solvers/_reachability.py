"""The reachability passes of our TOPP-RA on stage polygons: pure linear algebra.

Stage k is written in the two node values (x, y) = (b_k, b_{k+1}); every constraint is a
row lo ≤ P x + Q y ≤ hi. :func:`stages` prepares the polygons (each stage's own row
pairs combined once, vectorised), :func:`backward` computes the controllable sets by
Fourier–Motzkin elimination of y and :func:`forward` takes the greedy largest step. The
rows come from :mod:`joulepath.timelaw.methods.topp` (joint limits, friction linearisation);
nothing here knows about robots or paths.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Finite stand-in for "no limit" (keeps inf − inf out of the elimination).
BIG = 1e20
#: A row coefficient below this fraction of the other counts as zero.
_REL_ZERO = 1e-10
#: Relative tolerance of the pass on empty sets (rounding only).
TOL = 1e-11


@dataclass(frozen=True)
class Stages:
    """The stage polygons of one pass, prepared for the backward and forward loops.

    Attributes:
        r: number R of rows in both variables (columns used by some stage; void
            elsewhere).
        x_lo, x_hi: static bounds on x = b_k of stage k (rows in x only, the stage's own
            polygon, node bounds), (S,).
        y_lo, y_hi: static bounds on y = b_{k+1} of stage k, (S,).
        coupling: candidates for x bounds from y ∈ [y_lo, y_hi]: ``coupling[k] @ (1,
            y_hi, y_lo)`` gives R upper bounds on x, then R negated lower bounds, (S, 2R, 3).
        forward: ``forward[k] @ (1, x)`` gives R upper bounds on y, then R negated lower
            bounds, (S, 2R, 2).
        bad_stage: first stage whose rows contradict each other on their own, or −1.
    """

    r: int
    x_lo: np.ndarray
    x_hi: np.ndarray
    y_lo: np.ndarray
    y_hi: np.ndarray
    coupling: np.ndarray
    forward: np.ndarray
    bad_stage: int


def _intrinsic_bounds(f: np.ndarray, e_up: np.ndarray, e_lo: np.ndarray, x_lo: np.ndarray,
                      x_hi: np.ndarray, max_iter: int = 50) -> tuple[np.ndarray, np.ndarray]:
    """The x for which a stage's own rows leave some y, within [x_lo, x_hi], (S,) each.

    With U(x) = min_r (e_up_r − f_r x) and L(x) = max_s (e_lo_s − f_s x), the gap
    h = U − L is concave and piecewise linear, and the set is {h ≥ 0}. Its upper end is
    found by Newton steps from x_hi (each step to the root of the active upper and lower
    lines; concavity makes the steps monotone and they end on the right piece), its lower
    end likewise from x_lo: a few vectorised steps instead of all row pairs. Stages that
    have not converged after ``max_iter`` steps fall back to :func:`_pair_bounds`.
    Returns (lo, hi); an empty set has lo > hi.
    """
    s = f.shape[0]
    found = []
    for x0, side in ((x_hi, -1.0), (x_lo, 1.0)):
        x = np.array(x0, dtype=float)
        res = x.copy()
        idx = np.arange(s)
        for _ in range(max_iter):
            if idx.size == 0:
                break
            fx = f[idx]
            xs = x[idx, None]
            with np.errstate(invalid="ignore", over="ignore"):
                u = e_up[idx] - fx * xs
                low = e_lo[idx] - fx * xs
            r = np.argmin(u, axis=1)
            q = np.argmax(low, axis=1)
            rows = np.arange(idx.size)
            up_val, lo_val = u[rows, r], low[rows, q]
            with np.errstate(invalid="ignore"):
                gap = up_val - lo_val
                ok = gap >= -1e-12 * (np.abs(up_val) + np.abs(lo_val))
            slope = fx[rows, q] - fx[rows, r]
            empty = ~ok & (slope * side <= 0.0)  # h < 0 and falling towards the interior
            res[idx[ok]] = x[idx[ok]]
            res[idx[empty]] = -side * np.inf
            go = ~(ok | empty)
            with np.errstate(divide="ignore", invalid="ignore"):
                x[idx[go]] -= gap[go] / slope[go]
            idx = idx[go]
        if idx.size:
            lo_p, hi_p = _pair_bounds(f[idx], e_up[idx], e_lo[idx])
            res[idx] = np.clip(hi_p if side < 0 else lo_p, x_lo[idx], x_hi[idx])
        found.append(res)
    return found[1], found[0]


def _pair_bounds(f: np.ndarray, e_up: np.ndarray, e_lo: np.ndarray,
                 chunk: int = 256) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on x from every pair of a stage's rows (Fourier–Motzkin), (S,) each.

    Upper line r (y ≤ e_up_r − f_r x) and lower line s (y ≥ e_lo_s − f_s x) are compatible
    iff (f_r − f_s) x ≤ e_up_r − e_lo_s. Sorting each stage's rows by f makes the sign of
    f_r − f_s that of r − s, so upper bounds come from one triangle of pairs and lower
    bounds from the other, without masks. Exactly parallel pairs divide by ±0: a
    contradiction gives an impossible bound (the stage is found empty), agreement gives
    ±inf or NaN, which the NaN-ignoring reductions skip. Void rows (e_up = inf,
    e_lo = −inf) are sorted last and cut off, stages grouped by their number of rows.
    """
    s = f.shape[0]
    lo = np.full(s, -np.inf)
    hi = np.full(s, np.inf)
    void = np.isinf(e_up) & np.isinf(e_lo)
    order = np.argsort(np.where(void, np.inf, f), axis=1)
    f = np.take_along_axis(f, order, 1) + 0.0  # −0.0 → +0.0: ties must differ by +0
    e_up = np.take_along_axis(e_up, order, 1)
    e_lo = np.take_along_axis(e_lo, order, 1)
    count = np.sum(~void, axis=1)
    for r in np.unique(count):
        if r < 2:
            continue
        stages = np.flatnonzero(count == r)
        below, above = np.tril_indices(int(r), -1)  # pairs (row, col) with row > col
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            for i in range(0, stages.shape[0], chunk):
                c = stages[i:i + chunk, None]
                fb, fa = f[c, below], f[c, above]
                # Upper line `below` (larger f), lower line `above`: x ≤ e / (f_r − f_s ≥ 0).
                hi[c[:, 0]] = np.fmin.reduce((e_up[c, below] - e_lo[c, above]) / (fb - fa),
                                             axis=1)
                # Upper line `above` (smaller f), lower line `below`: x ≥ e / (f_r − f_s ≤ 0),
                # written as −e / (f_s − f_r) so that a tie divides by −0.
                lo[c[:, 0]] = np.fmax.reduce(-((e_up[c, above] - e_lo[c, below]) / (fb - fa)),
                                             axis=1)
    return lo, hi


def _one_variable_bounds(mask: np.ndarray, coef: np.ndarray, lo: np.ndarray,
                         hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on a variable from the rows lo ≤ coef · v ≤ hi selected by mask, (S,) each."""
    s = mask.shape[0]
    if not np.any(mask):
        return np.full(s, -np.inf), np.full(s, np.inf)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        va, vb = lo / coef, hi / coef
    return (np.max(np.where(mask, np.minimum(va, vb), -np.inf), axis=1),
            np.min(np.where(mask, np.maximum(va, vb), np.inf), axis=1))


def stages(alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray, lo: np.ndarray,
            hi: np.ndarray, ds: np.ndarray, b_min: np.ndarray, b_max: np.ndarray,
            flat_ends: bool, inner: tuple[np.ndarray, ...] | None = None) -> Stages:
    """Stage rows from node rows lo ≤ α a + β b + γ ≤ hi, each (N, F).

    ``inner`` adds stage rows (P, Q, lo, hi), each (N − 1, R): lo ≤ P x + Q y ≤ hi
    (:func:`~joulepath.timelaw.solvers._topp_common.interior_rows`).
    """
    inv = (0.5 / ds)[:, None]
    # Node k of stage k: a = (y − x)/(2Δs), b = x.  Node k+1: b = y.
    q_x = alpha[:-1] * inv
    p_x = beta[:-1] - q_x
    q_y = alpha[1:] * inv + beta[1:]
    p_y = -alpha[1:] * inv
    p = np.concatenate([p_x, p_y], axis=1)
    q = np.concatenate([q_x, q_y], axis=1)
    lo_r = np.concatenate([lo[:-1] - gamma[:-1], lo[1:] - gamma[1:]], axis=1)
    hi_r = np.concatenate([hi[:-1] - gamma[:-1], hi[1:] - gamma[1:]], axis=1)
    if inner is not None:
        p, q = np.hstack([p, inner[0]]), np.hstack([q, inner[1]])
        lo_r, hi_r = np.hstack([lo_r, inner[2]]), np.hstack([hi_r, inner[3]])
    s = p.shape[0]
    if flat_ends:  # y = x on the first and last interval: a(0) = a(L) = 0
        col = np.zeros((s, 1))
        fp, fq = col.copy(), col.copy()
        flo, fhi = np.full((s, 1), -BIG), np.full((s, 1), BIG)
        for k in {0, s - 1}:
            fp[k], fq[k], flo[k], fhi[k] = -1.0, 1.0, 0.0, 0.0
        p, q = np.hstack([p, fp]), np.hstack([q, fq])
        lo_r, hi_r = np.hstack([lo_r, flo]), np.hstack([hi_r, fhi])
    np.clip(lo_r, -BIG, BIG, out=lo_r)
    np.clip(hi_r, -BIG, BIG, out=hi_r)
    ap, aq = np.abs(p), np.abs(q)
    size = ap + aq
    degenerate = size <= 1e-13 * np.maximum(np.max(size, axis=0), 1e-300)
    pure_x = ~degenerate & (aq <= _REL_ZERO * ap)
    pure_y = ~degenerate & ~pure_x & (ap <= _REL_ZERO * aq)
    general = ~(degenerate | pure_x | pure_y)
    bad = degenerate & ((lo_r > 1e-12 * np.abs(lo_r)) | (hi_r < -1e-12 * np.abs(hi_r)))

    x_lo, x_hi = _one_variable_bounds(pure_x, p, lo_r, hi_r)  # rows in x only
    y_lo, y_hi = _one_variable_bounds(pure_y, q, lo_r, hi_r)  # rows in y only
    # General rows: y ≤ e_up − f x and y ≥ e_lo − f x with f = P/Q; the others inert.
    keep = np.any(general, axis=0)
    general, p, q, lo_r, hi_r = general[:, keep], p[:, keep], q[:, keep], lo_r[:, keep], \
        hi_r[:, keep]
    r = p.shape[1]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inv_q = np.where(general, 1.0 / q, 0.0)
        f = np.where(general, p * inv_q, 0.0)
        up_first = q > 0
        e_up = np.where(general, np.where(up_first, hi_r, lo_r) * inv_q, np.inf)
        e_lo = np.where(general, np.where(up_first, lo_r, hi_r) * inv_q, -np.inf)

    x_lo, x_hi = _intrinsic_bounds(f, e_up, e_lo, np.maximum(x_lo, b_min[:-1]),
                                   np.minimum(x_hi, b_max[:-1]))
    y_lo = np.maximum(y_lo, b_min[1:])
    y_hi = np.minimum(y_hi, b_max[1:])

    # Coupling with y ∈ [y_lo, y_hi] (K of the next stage): bounds on x affine in (y_hi, y_lo).
    # Upper bounds: f > 0 from y ≥ y_lo on the upper line, f < 0 from y ≤ y_hi on the lower
    # line; lower bounds the other way round (stored negated: both halves are minimised).
    pos, neg = f > 0, f < 0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        w = np.where(pos | neg, 1.0 / f, 0.0)
        a_up = e_up * w
        a_lo = e_lo * w
    w_pos = np.where(pos, w, 0.0)
    w_neg = np.where(neg, w, 0.0)
    coupling = np.empty((s, 2 * r, 3))
    coupling[:, :r, 0] = np.where(pos, a_up, np.where(neg, a_lo, np.inf))
    coupling[:, :r, 1] = -w_neg
    coupling[:, :r, 2] = -w_pos
    coupling[:, r:, 0] = np.where(pos, -a_lo, np.where(neg, -a_up, np.inf))
    coupling[:, r:, 1] = w_pos
    coupling[:, r:, 2] = w_neg
    # Forward lines: (y_hi, −y_lo) candidates = forward[k] @ (1, x).
    forward = np.empty((s, 2 * r, 2))
    forward[:, :r, 0] = e_up
    forward[:, r:, 0] = -e_lo
    forward[:, :r, 1] = -f
    forward[:, r:, 1] = f

    stage_bad = np.any(bad, axis=1)
    bad_stage = int(np.argmax(stage_bad)) if np.any(stage_bad) else -1
    return Stages(r, x_lo, x_hi, y_lo, y_hi, coupling, forward, bad_stage)


def backward(st: Stages, b_end: float, b_end_lo: float | None = None,
             ref: tuple[np.ndarray, np.ndarray] | None = None
             ) -> tuple[np.ndarray, np.ndarray, int]:
    """Controllable sets K_k = [lo_k, hi_k], (N,) each, and the first empty stage or −1.

    The end set is {b_end}, or [b_end_lo, b_end] when ``b_end_lo`` is given [m²/s²].
    ``ref``: the sets (lo, hi) of an earlier pass over the same stages without an empty
    stage; where this pass's set equals ref's at a node, K_k depends on K_{k+1} alone,
    so the rest is ref's (copied, not computed).
    """
    s = st.x_lo.shape[0]
    k_lo = np.full(s + 1, np.nan)
    k_hi = np.full(s + 1, np.nan)
    x_lo, x_hi, y_lo, y_hi = (a.tolist() for a in (st.x_lo, st.x_hi, st.y_lo, st.y_hi))
    coupling = list(st.coupling)
    split = np.array([0, st.r])
    reduce = np.minimum.reduceat
    v = np.ones(3)
    lows, highs = [0.0] * (s + 1), [0.0] * (s + 1)
    lows[s] = highs[s] = hi = lo = b_end
    if b_end_lo is not None:
        lows[s] = lo = b_end_lo
    ref_lo, ref_hi = (ref[0].tolist(), ref[1].tolist()) if ref is not None else ([], [])
    scale = b_end
    for k in range(s - 1, -1, -1):
        yh = hi if hi < y_hi[k] else y_hi[k]
        yl = lo if lo > y_lo[k] else y_lo[k]
        if yl > yh:
            if yl - yh > TOL * (yl + 1e-2 * scale) + 1e-300:
                return k_lo, k_hi, k + 1
            yl = yh
        v[1] = yh
        v[2] = yl
        hi, neg_lo = reduce(coupling[k].dot(v), split).tolist()
        if hi > x_hi[k]:
            hi = x_hi[k]
        lo = -neg_lo
        if lo < x_lo[k]:
            lo = x_lo[k]
        if lo < 0.0:
            lo = 0.0
        if lo > hi:
            if lo - hi > TOL * (abs(lo) + 1e-2 * scale) + 1e-300:
                return k_lo, k_hi, k
            lo = hi
        lows[k], highs[k] = lo, hi
        if hi > scale:
            scale = hi
        if ref is not None and lo == ref_lo[k] and hi == ref_hi[k]:
            out_lo, out_hi = np.array(lows), np.array(highs)
            out_lo[:k], out_hi[:k] = ref[0][:k], ref[1][:k]
            return out_lo, out_hi, -1
    return np.array(lows), np.array(highs), -1


def forward(st: Stages, k_lo: np.ndarray, k_hi: np.ndarray,
             b_start: float) -> tuple[np.ndarray, int]:
    """Greedy forward pass: the largest controllable b at every node; (b (N,), failed stage)."""
    s = st.x_lo.shape[0]
    y_lo = np.maximum(st.y_lo, k_lo[1:]).tolist()
    y_hi = np.minimum(st.y_hi, k_hi[1:]).tolist()
    forward = list(st.forward)
    split = np.array([0, st.r])
    reduce = np.minimum.reduceat
    scale = float(np.max(k_hi))
    v = np.ones(2)
    b = [0.0] * (s + 1)
    b[0] = x = b_start
    for k in range(s):
        v[1] = x
        yh, neg_yl = reduce(forward[k].dot(v), split).tolist()
        if yh > y_hi[k]:
            yh = y_hi[k]
        yl = -neg_yl
        if yl < y_lo[k]:
            yl = y_lo[k]
        if yh < yl:
            if yl - yh > TOL * (abs(yl) + 1e-2 * scale) + 1e-300:
                return np.array(b), k
            # Sets pinched to a point (within rounding): their midpoint, kept inside the
            # next controllable set [y_lo, y_hi] — a midpoint above it left the next
            # stage's reachable set empty by rounding (placement study, 6 of 1005
            # cyclic paths).
            yh = min(max(0.5 * (yh + yl), y_lo[k]), y_hi[k])
        x = yh if yh > 0.0 else 0.0
        b[k + 1] = x
    return np.array(b), -1
