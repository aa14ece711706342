r"""Time-optimal time law by our own TOPP-RA pass, in NumPy, with the full friction model.

This is the reachability analysis of Pham & Pham (2018, "A new approach to time-optimal
path parameterization based on reachability analysis", IEEE T-RO) on joulepath's
discretisation (:mod:`joulepath.profile`): unknowns b_k = ṡ² ≥ 0 on the nodes, a constant
path acceleration a_k = (b_{k+1} − b_k) / (2Δs_k) per interval, and every constraint
imposed at *both* ends of every interval with that interval's a_k — at node k with
(a_k, b_k) and at node k+1 with (a_k, b_{k+1}) (toppra's "interpolation" scheme):

* joint velocity     |q'_j| √b ≤ v_max,j                 (a bound on b per node)
* joint acceleration |q'_j a + q''_j b| ≤ q̈_max,j
* joint torque       |m_j a + c_j b + g_j + τ_f,j(q'_j √b)| ≤ τ_max,j
* path speed         b ≥ δ² inside the path (``problem.min_speed``).

Where friction jumps inside an interval — joint j reverses between two nodes, or the
robot stands still at a rest-to-rest end — the torque rows of the two nodes take the
envelope of the friction values of the interval
(:func:`~joulepath.timelaw._topp_common.friction_envelope`), so that the trajectory
between the nodes keeps the limit too.

Stage k is written in the two node values (x, y) = (b_k, b_{k+1}); every constraint is
then a row lo ≤ P x + Q y ≤ hi. The backward pass computes the controllable sets
K_k = [x_lo, x_hi] by projecting the stage polygon intersected with {y ∈ K_{k+1}} onto x
— a two-variable LP solved in closed form by Fourier–Motzkin elimination of y. The
pairs of a stage's own rows are combined once for all stages, vectorised (rows sorted by
slope, so that the sign of every pair is known without masks); only the coupling with
K_{k+1} is left to the stage loop, as one small matrix–vector product and one reduction
per stage. The forward pass then takes, stage by stage, the largest y that keeps the
motion controllable — the greedy step that makes the profile time-optimal on the grid.

Friction. τ_f(q'√b) is not linear in b (viscous friction grows with √b, Stribeck friction
falls off near rest), so the torque rows are linearised around the previous pass's
profile — φ(b) ≈ φ(b⁰) + φ'(b⁰)(b − b⁰), φ' by central differences of the exact friction
law — and the passes are repeated until the profile settles:

1. pass 0 takes friction at its moving-side value at rest (the Coulomb/breakaway level;
   for Coulomb-only models that is the whole friction and one pass is exact). If no
   torque comes within 0.1 % of its limit, the profile is fixed by the velocity and
   acceleration limits alone and the method stops here;
2. every further pass re-linearises at the last profile. On the torque side that
   viscous friction makes harder (driving) the tangent of the concave φ lies above φ,
   so it is conservative; on the braking side it overestimates the help of friction by
   a term of second order in the change of b. Where a pass's exact friction exceeds its
   linearisation on the harmful side, the next pass tightens that node's limit by twice
   the gap (the margin decays by 10× per pass once it is not needed);
3. every pass's profile is checked with the exact friction law at both ends of every
   interval, and the fastest one that meets all limits is returned.

The returned profile thus meets the exact constraints at the nodes (to 1e-9 relative);
it is exactly time-optimal on the grid for Coulomb-only friction, and otherwise optimal
for the settled linearisation, which agrees with the exact friction to first order at
the profile.

Boundary ``"cyclic"``: a = 0 on the first and last interval (so that a(0) = a(L)), and
the common end speed is the largest for which the start is controllable, by bisection on
backward passes with the rows of the pass.

Public API: :func:`topp` (the pass pair between given end speeds) and :func:`solve` (the
time-law method ``"topp_own"``, with the problem's boundary and cycle time).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from joulepath.errors import InvalidInput
from joulepath.friction.at_rest import stationary
from joulepath.profile import Profile
from joulepath.timelaw._topp_common import (
    INTERIOR,
    MAX_REFINE,
    b_caps,
    cyclic_speed,
    diagnose_infeasible,
    friction_envelope,
    interior_rows,
    refine_interior,
    static_friction,
    torque_excess,
)
from joulepath.timelaw._topp_finish import finish
from joulepath.timelaw.problem import Problem
from joulepath.timelaw.solution import Solution, SolutionInfo, Status, failed

METHOD = "topp_own"

#: Finite stand-in for "no limit" (keeps inf − inf out of the elimination).
_BIG = 1e20
#: Largest b considered [m²/s²] when no velocity limit bounds it (ṡ = 10⁶ m/s).
_B_CAP = 1e12
#: A row coefficient below this fraction of the other counts as zero.
_REL_ZERO = 1e-10
#: Relative tolerance of the pass on empty sets (rounding only).
_TOL = 1e-11
#: The exact torque may exceed the limit by this fraction of it (rounding; verify allows 1e-6).
_TORQUE_TOL = 1e-9
#: Torque rows this far (fraction of the limit) from binding everywhere count as inactive.
_SLACK = 1e-3
#: Friction-linearisation passes at most.
_MAX_PASSES = 25


#: Node rows (α, β, γ, lo, hi), each (N, F): lo ≤ α a + β b + γ ≤ hi.
_Rows = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class _Stages:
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


def _stages(alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray, lo: np.ndarray,
            hi: np.ndarray, ds: np.ndarray, b_min: np.ndarray, b_max: np.ndarray,
            flat_ends: bool, inner: tuple[np.ndarray, ...] | None = None) -> _Stages:
    """Stage rows from node rows lo ≤ α a + β b + γ ≤ hi, each (N, F).

    ``inner`` adds stage rows (P, Q, lo, hi), each (N − 1, R): lo ≤ P x + Q y ≤ hi
    (:func:`~joulepath.timelaw._topp_common.interior_rows`).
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
        flo, fhi = np.full((s, 1), -_BIG), np.full((s, 1), _BIG)
        for k in {0, s - 1}:
            fp[k], fq[k], flo[k], fhi[k] = -1.0, 1.0, 0.0, 0.0
        p, q = np.hstack([p, fp]), np.hstack([q, fq])
        lo_r, hi_r = np.hstack([lo_r, flo]), np.hstack([hi_r, fhi])
    np.clip(lo_r, -_BIG, _BIG, out=lo_r)
    np.clip(hi_r, -_BIG, _BIG, out=hi_r)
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
    return _Stages(r, x_lo, x_hi, y_lo, y_hi, coupling, forward, bad_stage)


def _backward(st: _Stages, b_end: float) -> tuple[np.ndarray, np.ndarray, int]:
    """Controllable sets K_k = [lo_k, hi_k], (N,) each, and the first empty stage or −1."""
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
    scale = b_end
    for k in range(s - 1, -1, -1):
        yh = hi if hi < y_hi[k] else y_hi[k]
        yl = lo if lo > y_lo[k] else y_lo[k]
        if yl > yh:
            if yl - yh > _TOL * (yl + 1e-2 * scale) + 1e-300:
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
            if lo - hi > _TOL * (abs(lo) + 1e-2 * scale) + 1e-300:
                return k_lo, k_hi, k
            lo = hi
        lows[k], highs[k] = lo, hi
        if hi > scale:
            scale = hi
    return np.array(lows), np.array(highs), -1


def _forward(st: _Stages, k_lo: np.ndarray, k_hi: np.ndarray,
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
            if yl - yh > _TOL * (abs(yl) + 1e-2 * scale) + 1e-300:
                return np.array(b), k
            yh = 0.5 * (yh + yl)
        x = yh if yh > 0.0 else 0.0
        b[k + 1] = x
    return np.array(b), -1


def _node_rows(problem: Problem, fric: tuple[np.ndarray, ...], mu_hi: np.ndarray,
               mu_lo: np.ndarray) -> _Rows:
    """Node rows lo ≤ α a + β b + γ ≤ hi, (N, 4 dof): acceleration, torque, torque again.

    ``fric`` is the friction envelope (p_up, s_up, p_lo, s_lo) of
    :func:`~joulepath.timelaw._topp_common.friction_envelope`. Where the upper and lower
    friction coincide the first torque row is two-sided and the second void; elsewhere
    the first carries the upper limit and the second the lower one.
    """
    dyn = problem.dynamics
    lim = problem.joint_limits
    jp = problem.path
    p_up, s_up, p_lo, s_lo = fric
    qdd = np.broadcast_to(lim.qdd_max, jp.dq.shape)
    tau = np.broadcast_to(np.minimum(lim.tau_max, _BIG), jp.dq.shape)
    split = (p_up != p_lo) | (s_up != s_lo)
    zero = np.zeros_like(jp.dq)
    alpha = np.hstack([jp.dq, dyn.m, np.where(split, dyn.m, 0.0)])
    beta = np.hstack([jp.ddq, dyn.c + s_up, np.where(split, dyn.c + s_lo, 0.0)])
    gamma = np.hstack([zero, dyn.g + p_up, np.where(split, dyn.g + p_lo, 0.0)])
    lo = np.hstack([-qdd, np.where(split, -_BIG, -tau + mu_lo), np.where(split, -tau + mu_lo,
                                                                          -_BIG)])
    hi = np.hstack([qdd, tau - mu_hi, np.full(zero.shape, _BIG)])
    return alpha, beta, gamma, lo, hi


def _friction_linearisation(problem: Problem,
                            b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tangent φ(b) ≈ p + s b of the friction torque at every node and joint, (N, dof) each.

    Returns (p, s, φ(b)); at b = 0 the slope is 0 and p is the moving-side friction at rest.
    """
    robot = problem.robot
    dq = problem.path.dq
    moving = b > 0
    root = np.sqrt(np.maximum(b, 0.0))[:, None]
    v = dq * root
    still = stationary(dq, problem.path.ddq)  # no friction, no slope (friction.at_rest)
    phi = np.where(moving[:, None], robot.friction_torque(v), static_friction(problem))
    phi = np.where(still, 0.0, phi)
    h = 1e-6 * np.abs(v)
    nz = moving[:, None] & (h > 0) & ~still
    h = np.where(nz, h, 1.0)
    dphi = (robot.friction_torque(v + h) - robot.friction_torque(v - h)) / (2.0 * h)
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.where(nz, dphi * v / (2.0 * np.where(moving, b, 1.0))[:, None], 0.0)
    return phi - slope * b[:, None], slope, phi


def _node_caps(problem: Problem, b_start: float, b_end: float,
               flat_ends: bool) -> tuple[np.ndarray, np.ndarray]:
    caps = np.minimum(b_caps(problem), _B_CAP)
    floor = np.zeros(problem.path.n)
    delta2 = problem.min_speed**2
    if delta2 > 0:
        if problem.boundary == "cyclic" or flat_ends:
            floor[:] = delta2
        else:
            floor[1:-1] = delta2
    floor[0] = min(floor[0], b_start)
    floor[-1] = min(floor[-1], b_end)
    return floor, caps


def _one_pass(problem: Problem, rows: _Rows, b_start: float, b_end: float,
              flat_ends: bool, cyclic: bool = False,
              inner: tuple[np.ndarray, ...] | None = None) -> tuple[np.ndarray | None, str]:
    """Backward and forward pass for fixed rows (``inner``: stage rows, see :func:`_stages`).

    With ``cyclic`` the common end speed² is the largest for which the start is
    controllable (bisection on backward passes; b_start and b_end are ignored).
    """
    s = problem.s
    if cyclic:
        caps = np.minimum(b_caps(problem), _B_CAP)
        b_start = b_end = float(min(caps[0], caps[1], caps[-2], caps[-1]))
    floor, caps = _node_caps(problem, b_start, b_end, flat_ends)
    st = _stages(*rows, np.diff(s), floor, caps, flat_ends, inner)
    if st.bad_stage >= 0:
        k = st.bad_stage
        return None, (f"the limits cannot be met on [{s[k]:.6g}, {s[k + 1]:.6g}] m at any "
                      "path speed")

    def start_ok(x: float, k_lo: np.ndarray, k_hi: np.ndarray) -> bool:
        tol = _TOL * (x + 1e-2 * float(np.max(k_hi))) + 1e-300
        return bool(k_lo[0] - tol <= x <= k_hi[0] + tol)

    if cyclic:
        def ok(x: float) -> bool:
            # The forward pass too: where the sets pinch to a point at the largest speed,
            # rounding in the (many, nearly parallel) interior rows can stop it there.
            k_lo, k_hi, empty = _backward(st, x)
            if empty >= 0 or not start_ok(x, k_lo, k_hi):
                return False
            return _forward(st, k_lo, k_hi, min(max(x, k_lo[0]), k_hi[0]))[1] < 0

        b_start = b_end = cyclic_speed(ok, b_start)
        if b_start <= 0:
            return None, "no common end speed allows a cyclic motion"
    k_lo, k_hi, empty = _backward(st, b_end)
    if empty >= 0:
        return None, f"no controllable path speed at s = {s[empty]:.6g} m (backward pass)"
    if not start_ok(b_start, k_lo, k_hi):
        return None, (f"start speed² {b_start:.6g} m²/s² is outside the controllable set "
                      f"[{k_lo[0]:.6g}, {k_hi[0]:.6g}] m²/s²")
    b, stuck = _forward(st, k_lo, k_hi, min(max(b_start, k_lo[0]), k_hi[0]))
    if stuck >= 0:
        return None, f"forward pass lost controllability at s = {s[stuck]:.6g} m"
    b[-1] = b_end
    b[0] = b_start
    return b, ""


def topp(problem: Problem, b_start: float = 0.0, b_end: float = 0.0, *,
         flat_ends: bool = False) -> tuple[Profile | None, str]:
    """Time-optimal profile on the problem's grid between given end speeds.

    The problem's velocity, acceleration and torque limits (with its full friction
    model) and its ``min_speed`` are enforced at both ends of every interval; its
    ``boundary`` and ``cycle_time`` are ignored here (see :func:`solve`).

    Args:
        problem: the time-law problem.
        b_start: ṡ² at the first node [m²/s²].
        b_end: ṡ² at the last node [m²/s²].
        flat_ends: also impose a = 0 on the first and last interval (the seam of a
            cyclic motion, so that a(0) = a(L)).

    Returns:
        (profile, "") on success, or (None, why not).

    Raises:
        InvalidInput: a negative or non-finite end speed.
    """
    for name, val in (("b_start", b_start), ("b_end", b_end)):
        if not np.isfinite(val) or val < 0:
            raise InvalidInput(name, "ṡ² >= 0 and finite", repr(val))
    prof, reason, _ = _topp(problem, float(b_start), float(b_end), flat_ends)
    return prof, reason


def _topp(problem: Problem, b_start: float, b_end: float, flat_ends: bool,
          cyclic: bool = False) -> tuple[Profile | None, str, int]:
    """:func:`topp` with the number of passes it took; ``cyclic``: see :func:`_one_pass`.

    Velocity and acceleration also hold inside the intervals: at the fixed
    :data:`~joulepath.timelaw._topp_common.INTERIOR` points, and where a dense check of
    the result still finds an excess, at that interval's worst point (a few rounds).
    """
    sigma: np.ndarray | None = INTERIOR
    passes = 0
    prof: Profile | None = None
    reason = ""
    for _ in range(MAX_REFINE):
        assert sigma is not None
        prof, reason, k = _topp_rows(problem, b_start, b_end, flat_ends, cyclic,
                                     interior_rows(problem, sigma))
        passes += k
        if prof is None:
            break
        sigma = refine_interior(problem, sigma, prof)
        if sigma is None:
            break
    return prof, reason, passes


def _topp_rows(problem: Problem, b_start: float, b_end: float, flat_ends: bool,
               cyclic: bool, inner: tuple[np.ndarray, ...]) -> tuple[Profile | None, str, int]:
    """:func:`_topp` for fixed interior rows."""
    n, dof = problem.path.n, problem.robot.dof
    rest = (not cyclic and b_start <= 0.0, not cyclic and b_end <= 0.0)
    p, s, phi = _friction_linearisation(problem, np.zeros(n))
    fric = friction_envelope(problem, p, s, phi, *rest)
    tau_max = problem.joint_limits.tau_max
    tol = _TORQUE_TOL * np.where(np.isfinite(tau_max), tau_max, 1.0)
    mu_hi = np.zeros((n, dof))
    mu_lo = np.zeros((n, dof))
    best: Profile | None = None
    last_reason = ""
    t_prev = np.inf
    passes = 0
    while passes < _MAX_PASSES:
        passes += 1
        b, reason = _one_pass(problem, _node_rows(problem, fric, mu_hi, mu_lo), b_start,
                              b_end, flat_ends, cyclic, inner)
        if b is None:
            last_reason = reason
            break
        try:
            prof = Profile(problem.s, b)
        except InvalidInput as e:
            last_reason = f"the fastest profile stalls: {e}"
            break
        over_hi, over_lo = torque_excess(problem, prof)
        feasible = bool(np.all(over_hi <= tol) and np.all(over_lo <= tol))
        t = prof.cycle_time
        if feasible and (best is None or t < best.cycle_time):
            best = prof
        if feasible and passes == 1 and _torque_slack(problem, over_hi, over_lo):
            break  # torque never limits: friction cannot change the profile
        p, s, phi = _friction_linearisation(problem, b)
        new = friction_envelope(problem, p, s, phi, *rest)
        settled = all(np.allclose(x, y, rtol=0, atol=1e-12) for x, y in zip(new, fric,
                                                                           strict=True))
        if feasible and (settled or abs(t - t_prev) <= 1e-9 * t):
            break
        if passes > 1:  # pass 0 → 1 changes the friction model; that gap is no error
            # Exact minus linearised friction at this pass's result, on either limit.
            gap_hi = (new[0] - fric[0]) + (new[1] - fric[1]) * b[:, None]
            gap_lo = (new[2] - fric[2]) + (new[3] - fric[3]) * b[:, None]
            mu_hi = np.maximum(0.1 * mu_hi, 2.0 * np.maximum(gap_hi, 0.0))
            mu_lo = np.maximum(0.1 * mu_lo, 2.0 * np.maximum(-gap_lo, 0.0))
        fric = new
        t_prev = t
    if best is None:
        return None, last_reason or ("no pass met the torque limits with the exact friction "
                                     "law (the linearisation did not settle)"), passes
    return best, "", passes


def _torque_slack(problem: Problem, over_hi: np.ndarray, over_lo: np.ndarray) -> bool:
    """Whether every exact torque stays below 99.9 % of its limit (excesses (N, dof)).

    Then no torque row is active along the profile, which is therefore fixed by the
    velocity and acceleration limits alone, and re-linearising friction cannot move it.
    """
    margin = -_SLACK * problem.joint_limits.tau_max
    return bool(np.all(over_hi < margin) and np.all(over_lo < margin))


def solve(problem: Problem) -> Solution:
    """Time-optimal time law by our own TOPP-RA pass (method ``"topp_own"``).

    Boundary ``"rest"``: b = 0 at both ends. Boundary ``"cyclic"``: the largest common
    end speed (bisection) with a = 0 on the first and last interval, so that b(0) = b(L)
    and a(0) = a(L) hold exactly. Cycle time: ``free`` returns the time-optimal profile
    (status optimal); ``max`` returns it too when T_min ≤ the bound; ``fixed`` slows it
    uniformly to T (status feasible); a required T below T_min is infeasible.

    Args:
        problem: the time-law problem.

    Returns:
        The verified solution (status infeasible, with the limit, joint and place, when
        no time law exists; failed when the friction iteration does not settle within
        the limits). ``info``: ``t_min_s`` [s], ``active`` (see
        :func:`joulepath.timelaw._topp_common.active_constraints`), ``passes``,
        ``friction`` and, for cyclic motions, ``seam``.
    """
    t0 = time.perf_counter()
    info: SolutionInfo = {"friction": "exact law, linearised per pass (see topp.py)"}
    if problem.boundary == "cyclic":
        info["seam"] = "a(0) = a(L) = 0 (first and last interval at constant speed)"
        prof, reason, passes = _topp(problem, 0.0, 0.0, True, cyclic=True)
    else:
        prof, reason, passes = _topp(problem, 0.0, 0.0, False)
    info["passes"] = passes
    elapsed = time.perf_counter() - t0
    if prof is None and passes > 1:
        # Pass 0 (friction at its breakaway level) found a profile; the exact friction
        # law did not let the linearisation settle within the limits. That is this
        # method's failure, not proof that no time law exists.
        return failed(METHOD, Status.FAILED,
                      f"friction linearisation did not end within the limits after {passes} "
                      f"passes: {reason}", solve_time=elapsed, iterations=passes, **info)
    if prof is None:
        return failed(METHOD, Status.INFEASIBLE,
                      diagnose_infeasible(problem, reason, lambda p: solve(p).profile),
                      solve_time=elapsed, iterations=passes, **info)
    return finish(problem, prof, METHOD, solve_time=elapsed, iterations=passes, info=info)
