r"""Joint jerk of a piecewise-constant-acceleration time law, as the controller samples it.

Between grid points the path acceleration s̈ = a_k is constant (:mod:`joulepath.profile`),
so the joint acceleration q̈ = q' s̈ + q'' ṡ² is continuous inside an interval and *jumps*
at node k by j_k = q'_k (a_k − a_{k−1}). The controller samples q̈ every Δt_c
(``robot.sample_time``); the jerk it sees is the difference quotient
(q̈(t + Δt_c) − q̈(t)) / Δt_c (what :func:`~joulepath.timelaw.verify.verify` checks). With
q̈ linear in time inside interval k, at the rate

    r_k = (q̈⁻_{k+1} − q̈⁺_k) / Δt_k,   Δt_k = 2 Δs_k / (ṡ_k + ṡ_{k+1}),

(q̈⁺_k = q'_k a_k + q''_k b_k from the right, q̈⁻_{k+1} = q'_{k+1} a_k + q''_{k+1} b_{k+1}
from the left), the change over a window is its share of the rates plus the jumps it
holds. Its extremes lie where one end of the window sits at a node, just before or just
after a jump; with x = Δt_c / Δt (intervals of about one length) such a window holds
either ⌊x⌋ or ⌊x⌋ + 1 jumps. So per joint and inner node k+1 (anchor interval k):

* ``window_low``: |Δt_c r̄ + c_lo(x̄) j_{k+1}| ≤ J Δt_c and ``window_high``:
  |Δt_c r̄ + c_hi(x̄) j_{k+1}| ≤ J Δt_c, with r̄ the mean of the two intervals' rates
  at node k+1 (:func:`node_rates`, :data:`ONE_SIDED_RATES`; before 2026-12-25 the mean
  of their secants (r_k + r_{k+1})/2) and x̄ the mean x of the two intervals around the
  node, c_lo ≤ ⌊x⌋ and c_hi ≥ ⌊x⌋ + 1 continuous
  (:func:`window_low`, :func:`window_high`); by convexity every count in between, so
  every window, is bounded. For intervals longer than Δt_c (x < 1) they are the
  interval row |r| ≤ J and the one-jump row |j + Δt_c r| ≤ J Δt_c; for short intervals
  (fine grids, fast motion: N = 1000 on the thesis circle at 1.25 T_min has x ≈ 3…4)
  they count the 3–5 jumps a window holds, which the rows before did not (they bounded
  |q̈⁺_{k+1} − q̈⁺_k| ≤ J Δt_k per interval and underestimated the samples by up to 1.7×);
* ``interval``: the last interval's rate |r| ≤ J (no jump after it inside the path;
  where it ends at rest, its rate at the moving start).

The model is exact where r and j are the same over the intervals a window spans (the
pairing with the mean rate of the two intervals around the node keeps the error second
order where they change along the path); it is not a proof for every profile, so the
verification still samples the trajectory and :func:`tighten` scales the rows where a
sample exceeds a limit (the safety net; on the thesis circle the first solve passes).
At a rest-to-rest end the robot stands still before t = 0 and after T: the first and
last accelerations are jumps from 0, rows ``|q̈⁺_0| ≤ J Δt_c`` and ``|q̈⁻_N| ≤ J Δt_c``.
Every row couples at most three neighbouring nodes (k, k+1, k+2), so the banded solver
keeps its pentadiagonal Newton matrix (:mod:`joulepath.timelaw.solvers._banded_jerk`). The rows
are written once here for numpy arrays (evaluation, screening) and CasADi expressions
(the IPOPT reference), so both use the same formula.

Limitation: with piecewise-constant s̈ the acceleration changes by at most about J Δt_c
per node, so where an interval lasts longer than a controller period (slow motion, rest
ends on a coarse grid) the acceleration builds up more slowly than the jerk limit
allows. A piecewise-linear s̈ would remove this; it is not implemented.
"""

from __future__ import annotations

from collections.abc import Set as AbstractSet
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from joulepath.profile import Profile
from joulepath.timelaw.problem import Problem
from joulepath.trajectory import sample_trajectory

__all__ = ["JerkRow", "jerk_rows", "jerk_utilisation", "node_rates", "sampled_jerk_ratio",
           "screen", "tighten", "window_high", "window_low", "window_rates"]

#: Sampled jerk above this fraction of the limit triggers a tightening round: just
#: inside what the verification accepts (1 + SAMPLE_TOL = 1.005), so that the safety net
#: runs only where the rows' model missed (it was 1.001; answers the rows shaped sit at
#: up to 1.0036 on the thesis circle, which then cost a full re-solve for nothing).
TIGHTEN_ABOVE = 1.004
#: Target fraction of the limit for the sampled jerk after tightening a node's rows.
TIGHTEN_TARGET = 0.99
#: Most tightening rounds (NLP re-solves) a method spends on the sampled jerk.
ROUNDS = 8
#: The window rows and a rest end's interval row take each interval's rate of q̈ at
#: the node (:func:`node_rates`) instead of its secant over the interval (False: the
#: secant, the rows before 2026-12-25; bench/bench_jerk_rates.py compares the two).
ONE_SIDED_RATES = True


@dataclass(frozen=True)
class JerkRow:
    """One family of jerk rows of one joint: ``|expr| ≤ bound`` elementwise.

    Attributes:
        kind: ``"window_low"``, ``"window_high"``, ``"interval"`` or ``"rest"`` (until
            2026-12 also ``"node_left"``, ``"node_right"``, ``"secant"``: replaced by the
            window rows).
        joint: joint index.
        expr: the row values, numpy (M,) or CasADi SX (M,) [rad/s² or rad/s³·s].
        bound: the bound per row (M,) (numpy), or a scalar.
        node: the grid node each row belongs to, (M,).
    """

    kind: str
    joint: int
    expr: Any
    bound: Any
    node: np.ndarray


def jerk_rows(problem: Problem, v: Any, jerk_max: np.ndarray | None = None,
              scale: np.ndarray | None = None, joints: AbstractSet[int] | None = None
              ) -> list[JerkRow]:
    """The jerk rows of the module docstring for path speeds v at the grid points.

    Args:
        problem: the problem (path, grid, boundary, ``robot.sample_time``).
        v: path speeds ṡ at the grid points, numpy (N,) [m/s] or CasADi SX (N,).
        jerk_max: the jerk limits (dof,) [rad/s³]; default ``problem.jerk_max``.
        scale: factors ≤ 1 on the limit per node and joint, (N, dof), from
            :func:`tighten`; default all ones.
        joints: only these joints' rows (see :func:`screen`); default all.

    Returns:
        One :class:`JerkRow` per (kind, joint) with a finite limit; empty without limits.
    """
    limits = problem.jerk_max if jerk_max is None else jerk_max
    if limits is None:
        return []
    symbolic = isinstance(v, (ca.SX, ca.MX))
    const = ca.DM if symbolic else np.asarray
    jp = problem.path
    n = jp.n
    ds = np.diff(jp.s)
    dt_c = float(problem.robot.sample_time)
    b = v**2
    a = (b[1:] - b[:-1]) / const(2.0 * ds)
    # 1 / Δt_k = (ṡ_k + ṡ_{k+1}) / (2 Δs_k): polynomial in v, no division by a speed.
    inv_dt = (v[:-1] + v[1:]) / const(2.0 * ds)
    rows: list[JerkRow] = []
    nodes = np.arange(n)
    fac = np.ones((n, jp.dof)) if scale is None else np.asarray(scale, dtype=float)
    x = dt_c * inv_dt                                    # x_k = Δt_c / Δt_k
    for j in range(jp.dof):
        if not np.isfinite(limits[j]) or (joints is not None and j not in joints):
            continue
        lim = float(limits[j]) * fac[:, j]
        dq, ddq = jp.dq[:, j], jp.ddq[:, j]
        acc_r = const(dq[:-1]) * a + const(ddq[:-1]) * b[:-1]      # q̈⁺_k, k = 0..N−2
        acc_l = const(dq[1:]) * a + const(ddq[1:]) * b[1:]         # q̈⁻_{k+1}
        rate = (acc_l - acc_r) * inv_dt                              # r_k
        if n == 2:
            rows.append(JerkRow("interval", j, rate, lim[:-1], nodes[:-1]))
        else:
            # the last interval has no jump after it inside the path: its rate alone (at
            # a rest end its largest one); the window rows take Δt_c times the mean rate
            # of the two intervals around node k+1
            last, d_rate = window_rates(ddq, a, b, v, ds, rate, dt_c,
                                        problem.boundary == "rest", const)
            rows.append(JerkRow("interval", j, last, lim[-2:-1], nodes[-2:-1]))
            jump = acc_r[1:] - acc_l[:-1]                            # j_{k+1}, k = 0..N−3
            x_mid = 0.5 * (x[:-1] + x[1:])
            pair = np.minimum(np.minimum(lim[:-2], lim[1:-1]), lim[2:]) * dt_c
            rows.append(JerkRow("window_low", j, d_rate + window_low(x_mid) * jump, pair,
                                nodes[1:-1]))
            rows.append(JerkRow("window_high", j, d_rate + window_high(x_mid, symbolic)
                                * jump, pair, nodes[1:-1]))
        if problem.boundary == "rest":
            ends = ca.vertcat(acc_r[0], acc_l[-1]) if symbolic else np.array(
                [acc_r[0], acc_l[-1]])
            rows.append(JerkRow("rest", j, ends, lim[[0, -1]] * dt_c, np.array([0, n - 1])))
    return rows


def node_rates(ddq: np.ndarray, a: Any, b: Any, v: Any, ds: np.ndarray,
               const: Any = np.asarray) -> tuple[Any, Any]:
    r"""The rate of q̈ at the start and at the end of every interval, (N − 1,) each.

    Inside interval k the path acceleration a_k is constant, so
    d q̈/dt = ṡ (3 q'' a_k + q''' ṡ²): at the ends

        ṡ_k (3 q''_k a_k + q'''_k b_k),   ṡ_{k+1} (3 q''_{k+1} a_k + q'''_k b_{k+1}),

    with q'''_k = (q''_{k+1} − q''_k)/Δs_k. Where speed and curvature change little
    along an interval both are its secant Δq̈_k/Δt_k; in an interval that starts or ends
    at rest the moving end's rate is at least twice the secant (the q''ṡ² term is
    quadratic in time there), and where q'' changes fast along the path the ends differ
    from the secant by the q''' term. The secant rows missed both: on COPP's 7-DOF suite
    case 0 the first and last intervals sampled 2.0–2.5× the limit and the tightening
    rounds slowed the law by 3.7 % (docs/jerk.md, "Rates at the nodes").

    Args:
        ddq: q'' of one joint at the nodes, (N,).
        a: path acceleration per interval, (N − 1,) (numpy or CasADi).
        b: ṡ² at the nodes, (N,).
        v: ṡ at the nodes, (N,).
        ds: interval lengths, (N − 1,) [m].
        const: how a numpy constant enters the arithmetic (``ca.DM`` for CasADi).
    """
    d3 = np.diff(ddq, axis=0) / ds.reshape((-1,) + (1,) * (np.ndim(ddq) - 1))
    start = v[:-1] * (const(3.0 * ddq[:-1]) * a + const(d3) * b[:-1])
    end = v[1:] * (const(3.0 * ddq[1:]) * a + const(d3) * b[1:])
    return start, end


def window_rates(ddq: np.ndarray, a: Any, b: Any, v: Any, ds: np.ndarray, rate: Any,
                 dt_c: float, rest: bool, const: Any = np.asarray) -> tuple[Any, Any]:
    """The rate terms of one joint's rows (N ≥ 3): interval row and window rows.

    The last interval's interval row, (1,), and Δt_c times the mean of the two
    intervals' rates at every inner node, the window rows', (N − 2,): the rates at the
    node (:func:`node_rates`; at a rest end the last interval's at its moving start) or,
    with :data:`ONE_SIDED_RATES` off, the secants.

    Args:
        ddq: q'' of the joint at the nodes, (N,).
        a: path acceleration per interval, (N − 1,).
        b: ṡ² at the nodes, (N,).
        v: ṡ at the nodes, (N,).
        ds: interval lengths, (N − 1,) [m].
        rate: the secants Δq̈_k/Δt_k, (N − 1,).
        dt_c: the controller period [s].
        rest: whether the path ends at rest.
        const: as in :func:`node_rates`.
    """
    if not ONE_SIDED_RATES:
        return rate[-1:], 0.5 * dt_c * (rate[:-1] + rate[1:])
    start, end = node_rates(ddq, a, b, v, ds, const)
    return (start[-1:] if rest else rate[-1:]), 0.5 * dt_c * (end[:-1] + start[1:])


def window_low(x: Any, symbolic: bool = False) -> Any:
    r"""c_lo(x) = (x − 1) x² / (1 + x²): a smooth lower bound of ⌊x⌋, the fewest jumps.

    A window of Δt_c holds at least ⌊x⌋ jumps; the bound is ≤ 0 for x < 1 (within 0.11
    of 0 there), x − 1 − O(1/x) beyond. Smooth on purpose: it bounds the windows whose
    jumps oppose the rate, rarely the binding ones, and a kinked (sawtooth) version,
    max(0, ⌊x⌋ − (1 − frac x)¹²), made the interior-point method stall at N = 1000
    (docs/jerk.md). x = Δt_c / Δt_k; ``symbolic`` is unused (the same formula for CasADi).
    """
    return (x - 1.0) * x**2 / (1.0 + x**2)


def window_high(x: Any, symbolic: bool = False) -> Any:
    r"""c_hi(x) = 1 + min(x¹², x): a continuous upper bound of ⌊x⌋ + 1, the most jumps.

    A window of Δt_c holds at most one node while the intervals last longer than Δt_c
    (x < 1) and up to ⌊x⌋ + 1 beyond; the bound is within 3 % of 1 up to x = 0.75 and
    reaches 2 at x = 1 (continuity: the IPM needs no jump in a row), 1 + x beyond.
    x = Δt_c / Δt_k.
    """
    whole = ca.floor(x) if symbolic else np.floor(x)
    return 1.0 + whole + (x - whole) ** 12


def jerk_utilisation(problem: Problem, v: np.ndarray, jerk_max: np.ndarray | None = None,
                     scale: np.ndarray | None = None) -> np.ndarray:
    """Largest |row| / bound of every jerk row at each grid node, (N,) (0 without limits).

    Args:
        problem: the problem.
        v: path speeds at the grid points, (N,) [m/s].
        jerk_max: the limits (dof,) [rad/s³]; default ``problem.jerk_max``.
        scale: per-node factors on the limits (N, dof), see :func:`jerk_rows`.
    """
    out = np.zeros(problem.path.n)
    for row in jerk_rows(problem, np.asarray(v, dtype=float), jerk_max, scale):
        np.maximum.at(out, row.node, np.abs(np.asarray(row.expr)) / row.bound)
    return out


def screen(problem: Problem, v: np.ndarray, threshold: float,
           scale: np.ndarray | None = None) -> set[int]:
    """Joints whose jerk rows are used beyond ``threshold`` by speeds v, or tightened.

    Rows of the other joints cannot bind nearby and are left out of an NLP; the
    sampled check (:func:`tighten`) adds a joint back if its jerk comes close.

    Args:
        problem: the problem (without ``jerk_max`` the set is empty).
        v: path speeds at the grid points, (N,) [m/s].
        threshold: utilisation |row| / bound above which a joint is kept.
        scale: the current row scales (N, dof); joints tightened there are kept.
    """
    if problem.jerk_max is None:
        return set()
    out = set() if scale is None else {int(j) for j in np.flatnonzero(
        np.any(np.asarray(scale) < 1.0, axis=0))}
    for row in jerk_rows(problem, np.maximum(np.asarray(v, dtype=float), 0.0)):
        if np.max(np.abs(np.asarray(row.expr)) / row.bound) > threshold:
            out.add(row.joint)
    return out


def sampled_jerk_ratio(problem: Problem, profile: Profile) -> tuple[np.ndarray, np.ndarray]:
    """|q⃛| / J of the trajectory sampled at the controller rate, per sample window.

    The jerk is the difference quotient of the sampled joint accelerations, as in
    :func:`~joulepath.timelaw.verify.verify`.

    Returns:
        The ratios (M − 1, dof) and the window start and end times (M − 1, 2) [s].
    """
    assert problem.jerk_max is not None
    traj = sample_trajectory(problem.dynamics, profile)
    dt = np.diff(traj.t)
    jerk = np.abs(np.diff(traj.qdd, axis=0) / dt[:, None])
    return jerk / problem.jerk_max, np.column_stack([traj.t[:-1], traj.t[1:]])


def tighten(problem: Problem, v: np.ndarray, scale: np.ndarray | None = None
            ) -> np.ndarray | None:
    """Tighter per-node jerk rows where the sampled trajectory exceeds the limit.

    The rows model the sampled jerk; where several grid nodes fall into one controller
    period, or the interpolated q̈ bends inside an interval, the sample can exceed what
    the rows allow. Every sample window above :data:`TIGHTEN_ABOVE` of a joint's limit
    scales that joint's rows at the nodes around the window (the intervals holding its
    two ends and every node inside) by :data:`TIGHTEN_TARGET` / ratio.

    Args:
        problem: the problem with ``jerk_max``.
        v: path speeds at the grid points of the last solve, (N,) [m/s].
        scale: the row scales of the last solve, (N, dof); default all ones.

    Returns:
        The new scales (N, dof), or None when the sampled jerk is within the limits.
    """
    n, dof = problem.path.n, problem.robot.dof
    fac = np.ones((n, dof)) if scale is None else np.array(scale, dtype=float)
    b = np.maximum(np.asarray(v, dtype=float), 0.0) ** 2
    if problem.boundary == "rest":
        b[[0, -1]] = 0.0
    profile = Profile(problem.s, b)
    ratio, window = sampled_jerk_ratio(problem, profile)
    over = ratio > TIGHTEN_ABOVE
    if not np.any(over):
        return None
    times = profile.times
    lo = np.clip(np.searchsorted(times, window[:, 0], side="right") - 2, 0, n - 1)
    hi = np.clip(np.searchsorted(times, window[:, 1], side="left") + 1, 0, n - 1)
    for i, j in zip(*np.nonzero(over), strict=True):
        span = slice(int(lo[i]), int(hi[i]) + 1)
        fac[span, j] = np.minimum(fac[span, j], fac[span, j] * TIGHTEN_TARGET / ratio[i, j])
    return fac
