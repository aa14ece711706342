r"""Jerk-limited minimum time on the banded interior-point method.

Time-optimal with jerk limits used to be a post-pass: TOPP-RA (second order), then an
IPOPT NLP minimising T with the jerk rows (:func:`joulepath.timelaw.methods._topp_finish.
jerk_post_pass`, ~10–30 s at N = 1000). Here the same NLP goes to the banded solver
(:mod:`joulepath.timelaw.solvers.banded_ipm`), whose jerk rows are a row block of three-node
rows (:mod:`joulepath.timelaw.solvers._banded_jerk`): the objective is the cycle time

.. math::  T = Σ_k 2Δs_k / (\sqrt{b_k} + \sqrt{b_{k+1}}),

written as an energy model whose power is 1 W (:class:`CycleTimeObjective`: its
:class:`~joulepath.energy.ObjectiveTerms` are a constant power in the time domain, so the
solver's quadrature of it is exactly Σ Δt_k), under every torque, acceleration, speed and
jerk row, with a free cycle time. It starts from the TOPP-RA profile slowed uniformly
until every jerk row holds (slowing scales the jumps of q̈ by λ² and its rate by λ³, so
a bisection on the cycle time finds it): a feasible interior start. Where the trajectory
sampled at the controller rate still exceeds a limit, the rows are tightened there
(:func:`joulepath.timelaw.jerk.tighten`) and the problem solved again from the
uniform slow-down that meets the tightened rows.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any, NamedTuple

import numpy as np

from joulepath.energy import EnergyModel, ObjectiveTerms
from joulepath.profile import Profile
from joulepath.robot import Robot
from joulepath.timelaw import jerk
from joulepath.timelaw.problem import CycleTime, Problem
from joulepath.timelaw.solvers import banded_ipm

__all__ = ["CycleTimeObjective", "ScaledJerkRows", "jerk_time_optimal", "slowed_to_rows"]

#: Jerk rows of joints used beyond this fraction at the start (the slowed TOPP-RA
#: profile) are written; the others are added when an answer comes within 0.1 % of them
#: or the sampled check tightens them. 6-DOF circle N = 1000: 2 of 6 joints.
SCREEN = 0.5
#: After a tightening round, restart from the last answer slowed uniformly until the
#: tightened rows hold (True), not from the TOPP-RA profile slowed again (False, the
#: first version).
RESTART_FROM_ANSWER = True
#: Solver settings of the rounds after a tightening (None: the defaults). The restart
#: is near the new optimum: a lower first barrier skips levels the first solve needed.
RESTART_OPTIONS: banded_ipm.Options | None = None

#: Torque and acceleration rows written: those of joints used beyond this fraction by
#: the TOPP-RA profile (None: all, the first version); a left-out row is added where an
#: answer comes within 0.1 % of it. 6-DOF circle N = 1000: 3 of 12 (the acceleration
#: rows of joints 1–3; the torques peak at 42 %).
ROW_SCREEN: float | None = 0.5

#: Spread each sampled-jerk tightening over this many nodes on either side (0: only
#: the nodes :func:`joulepath.timelaw.jerk.tighten` names).
TIGHTEN_SPREAD = 0

#: Start from the fastest smoothed TOPP-RA profile slowed to the jerk rows
#: (:func:`smoothed_start`, True) or from TOPP-RA's own profile slowed (False, the first
#: version).
SMOOTHED_START = True


#: Write the acceleration rows inside the intervals from the first solve for the joints
#: whose rows TOPP-RA's profile uses beyond this fraction (None: the banded solver adds
#: them after a nodes-only solve, and solves again from its answer). TOPP-RA meets the
#: same rows, so where it rides them the jerk-limited optimum nearby does too. 6-DOF
#: circle N = 1000: joints 1 and 3 at 100 %, 36 → 24 iterations, T equal to 1e-10.
INTERIOR_PRESET: float | None = 0.9

#: Barrier update exponent of the jerk-limited minimum-time solves (μ ← μ^p, the
#: banded solver's default 1.5 otherwise; None: the solver's own). 6-DOF circle
#: N = 1000: 1.5 → 1.8 saved 6 of 36 iterations at equal T (to 3e-11).
MU_POWER: float | None = None

#: Iterations one barrier level of the jerk-limited minimum-time solves may take
#: (:attr:`banded_ipm.Options.mu_budget`, the solver's 25 otherwise; None: the
#: solver's own). The stall rule (the error not halved over 8 iterations with a flat
#: objective) still ends a level that makes no progress; this only lets one that does
#: go on. The shipped programs' fly-bys start far from their optimum (the uniform
#: slow-down of TOPP-RA's profile, 1.2–2 × the answer's T) and their first level, at
#: μ = 1e-5, takes 31–42 iterations of steps cut to 0.04–0.3 by the rows, the error
#: falling all the way: with 25 the solve stopped there ("stagnated (25 iterations at
#: mu 1.0e-05 …)") and IPOPT answered, 0.6–6 s CPU a move (docs/jerk_time_optimal.md,
#: "The jerk stage on the programs' moves"). The thesis circles never spend 25 at one
#: level: their T and iterations are unchanged bit for bit.
MU_BUDGET: int | None = 60


def _solve(free: Problem, st: banded_ipm.Structure, v0: np.ndarray, lo: np.ndarray,
           hi: np.ndarray, options: banded_ipm.Options | None, preset: np.ndarray | None
           ) -> banded_ipm.Result:
    """One banded solve, the interior rows of the joints TOPP-RA rides written from the start.

    ``preset``: TOPP-RA's b (N,) [m²/s²], or None for :func:`banded_ipm.solve` as it is.
    Uses the banded solver's interior-row block (``_interior_rows``, ``_solve_rows``);
    where the answer comes near a row left out, the solver's own loop takes over from
    that answer (the interior rows it adds are then those of every joint it needs).
    """
    if MU_POWER is not None:
        options = replace(options or banded_ipm.Options(), mu_power=MU_POWER)
    if MU_BUDGET is not None:
        options = replace(options or banded_ipm.Options(), mu_budget=MU_BUDGET)
    if preset is None or INTERIOR_PRESET is None:
        return banded_ipm.solve(free, st, v0, lo, hi, smoothing=0.0, options=options)
    inner = banded_ipm._interior_rows(free, st)
    if not inner.joints.size:
        return banded_ipm.solve(free, st, v0, lo, hi, smoothing=0.0, options=options)
    cols = np.flatnonzero(inner.utilisation(preset) > INTERIOR_PRESET)
    if st.limit_rows is not None:
        # only joints whose node rows are written (the solver's own rule)
        cols = cols[np.isin(inner.joints[cols], st.row_acc_joints)]
    if not cols.size:
        return banded_ipm.solve(free, st, v0, lo, hi, smoothing=0.0, options=options)
    res = banded_ipm._solve_rows(free, st, v0, lo, hi, smoothing=0.0, options=options,
                                 interior=(inner, cols))
    if res.success:
        util = inner.utilisation(np.maximum(res.v, 0.0) ** 2)
        util[cols] = 0.0
        if not (util > banded_ipm.INTERIOR_NEAR).any():
            return res
    # another joint's interior rows came close (or the solve failed): the solver's loop
    again = banded_ipm.solve(free, st, res.v if res.success else v0, lo, hi,
                             smoothing=0.0, options=options)
    again.iterations += res.iterations
    return again


class CycleTimeObjective(EnergyModel):
    """1 W of constant power: its energy over a time law is the cycle time T [J = s].

    Only the banded solver's objective (:meth:`objective_terms`); never reported.
    """

    name = "cycle_time"
    mechanical = False

    def joint_power(self, tau: np.ndarray, qd: np.ndarray, robot: Robot) -> np.ndarray:
        """1/dof W per joint, (M, dof)."""
        tau = np.asarray(tau, dtype=float)
        return np.full(tau.shape, 1.0 / tau.shape[-1])

    def supply_power(self, joint_power: np.ndarray) -> np.ndarray:
        """Σ_j P_j, (M,) [W]."""
        return np.asarray(joint_power.sum(axis=-1))

    def joint_share(self, joint_power: np.ndarray) -> np.ndarray:
        """P_j, (M, dof) [W]."""
        return np.asarray(joint_power)

    def objective_terms(self, robot: Robot) -> ObjectiveTerms:
        """A constant power of 1 W in the time domain, no hinges."""
        dof = robot.dof
        return ObjectiveTerms(domain="time", velocity=False, resistance=np.zeros(dof),
                              constant=np.full(dof, 1.0 / dof), linear=np.ones(dof),
                              groups=())


#: Jerk-row utilisation the uniform slow-down of :func:`slowed_to_rows` stops at.
SLOW_TARGET = 0.99
#: Relative precision of the uniform slow-down's cycle time in :func:`slowed_to_rows`.
SLOW_TOL = 1e-4
#: Bracket the slow-down by the scaling law of the jerk rows (see :func:`slowed_to_rows`)
#: instead of doubling T from TOPP-RA's (False: the first version).
SLOW_BRACKET = True


#: Evaluate the trial slow-downs of :func:`slowed_to_rows` from the jerk rows' parts
#: (:class:`ScaledJerkRows`, True) instead of writing every row again for each trial
#: (:func:`joulepath.timelaw.jerk.jerk_utilisation` on the scaled profile, False).
SCALED_ROWS = True


class ScaledJerkRows:
    r"""The jerk rows of :func:`joulepath.timelaw.jerk.jerk_rows` under a uniform slow-down.

    Speeding the path speeds v up to c v (cycle time T/c) scales b and the path
    acceleration a by c², 1/Δt_k and x = Δt_c/Δt_k by c, so each row of
    :func:`~joulepath.timelaw.jerk.jerk_rows` is

    .. math::  c^3 R + c^2 w(c x̄) J

    with R the rate part (the interval rows' r_k, the window rows' Δt_c r̄), J the jump
    part (j_{k+1}; a rest end's q̈) and w the row's window count
    (:func:`~joulepath.timelaw.jerk.window_low`, :func:`~joulepath.timelaw.jerk.
    window_high`; 1 at a rest end): the parts are computed once at c = 1 and every trial
    c costs a few vector operations instead of writing the rows again (6-DOF circle,
    N = 1000: ~65 trials per jerk-limited call). The bounds and nodes are the rows' own.
    """

    def __init__(self, problem: Problem, v: np.ndarray, scale: np.ndarray | None = None,
                 layout: list[jerk.JerkRow] | None = None) -> None:
        """Parts of the rows at path speeds v (N,) [m/s]; ``scale`` as in ``jerk_rows``.

        ``layout``: ``jerk_rows(problem, …, scale=scale)`` at any speeds (their kinds,
        joints, nodes and bounds do not depend on v), to skip writing the rows here.
        """
        v = np.asarray(v, dtype=float)
        jp = problem.path
        ds = np.diff(jp.s)
        dt_c = float(problem.robot.sample_time)
        b = v**2
        a = (b[1:] - b[:-1]) / (2.0 * ds)
        inv_dt = (v[:-1] + v[1:]) / (2.0 * ds)
        x = dt_c * inv_dt
        acc_r = jp.dq[:-1] * a[:, None] + jp.ddq[:-1] * b[:-1, None]   # (N−1, dof)
        acc_l = jp.dq[1:] * a[:, None] + jp.ddq[1:] * b[1:, None]
        rate = (acc_l - acc_r) * inv_dt[:, None]
        jump = acc_r[1:] - acc_l[:-1]
        if jp.n > 2:
            last, d_rate = jerk.window_rates(jp.ddq, a[:, None], b[:, None], v[:, None], ds,
                                             rate, dt_c, problem.boundary == "rest")
            rate = np.vstack([rate[:-1], last])  # the interval row's (last interval)
        else:
            d_rate = 0.5 * dt_c * (rate[:-1] + rate[1:])
        x_mid = 0.5 * (x[:-1] + x[1:])
        parts: dict[str, list[tuple[np.ndarray, ...]]] = {
            "interval": [], "window_low": [], "window_high": [], "rest": []}
        for row in layout if layout is not None else jerk.jerk_rows(problem, v, scale=scale):
            j, node = row.joint, np.asarray(row.node)
            bound = np.broadcast_to(np.asarray(row.bound, dtype=float), node.shape)
            if row.kind == "interval":
                parts["interval"].append((rate[node, j], bound))
            elif row.kind in ("window_low", "window_high"):
                # x̄ is every joint's: its window count is evaluated once per trial
                parts[row.kind].append((d_rate[node - 1, j], jump[node - 1, j], node - 1,
                                        bound))
            elif row.kind == "rest":
                parts["rest"].append((np.array([acc_r[0, j], acc_l[-1, j]]), bound))
            else:  # pragma: no cover - a row kind this class does not know
                raise NotImplementedError(row.kind)
        self._parts = {k: tuple(np.concatenate(c) for c in zip(*rows, strict=True))
                       for k, rows in parts.items() if rows}
        self._x_mid = x_mid

    def utilisation(self, c: float) -> float:
        """Largest |row| / bound at speeds c v (cycle time T/c); 0 without rows."""
        out = 0.0
        with np.errstate(invalid="ignore", over="ignore"):
            for kind, p in self._parts.items():
                if kind == "interval":
                    val = c**3 * p[0]
                elif kind == "rest":
                    val = c**2 * p[0]
                else:
                    x = c * self._x_mid
                    w = jerk.window_low(x) if kind == "window_low" else jerk.window_high(x)
                    val = c**3 * p[0] + c**2 * w[p[2]] * p[1]
                u = np.abs(val) / p[-1]
                if np.isnan(u).any():
                    return float("nan")
                out = max(out, float(u.max(initial=0.0)))
        return out


def slowed_to_rows(problem: Problem, profile: Profile, scale: np.ndarray | None = None,
                   tol: float | None = None, layout: list[jerk.JerkRow] | None = None
                   ) -> Profile | None:
    """The profile slowed uniformly until every jerk row holds (bisection on T), or None.

    Slowing to T = T₀/c scales the rate terms of the jerk rows by c³ and the jumps by c²
    (the window factors stay near theirs while the intervals outlast a controller
    period), so the utilisation u(T) ≈ u₀ c² … u₀ c³ and the slow-down lies near
    T₀ (u₀/0.99)^(1/3) … T₀ (u₀/0.99)^(1/2): that bracket is checked and bisected
    (:data:`SLOW_BRACKET`), else T is doubled from T₀ until the rows hold.

    Args:
        problem: the problem with ``jerk_max``.
        profile: a profile that meets the other limits.
        scale: the jerk rows' per-node scales (N, dof) (:func:`joulepath.timelaw.jerk.
            tighten`); default ones.
        tol: relative precision of T; default :data:`SLOW_TOL`.
        layout: the jerk rows at any speeds for this problem and scale (see
            :class:`ScaledJerkRows`), when the caller slows several profiles.
    """
    rel = SLOW_TOL if tol is None else tol
    t_fast = profile.cycle_time
    if SCALED_ROWS:
        # the rows' parts once, then each trial slow-down by the scaling law exactly
        rows = ScaledJerkRows(problem, np.sqrt(profile.b), scale, layout)

        def util(t: float) -> float:
            return rows.utilisation(t_fast / t)
    else:
        def util(t: float) -> float:
            return float(jerk.jerk_utilisation(problem, np.sqrt(profile.scaled_to(t).b),
                                               scale=scale).max())

    # a margin below the limit: the interior-point start must be strictly inside
    target = SLOW_TARGET
    u0 = util(t_fast)
    if u0 <= target:
        return profile
    lo, hi = t_fast, 2.0 * t_fast
    guess = (t_fast * (u0 / target) ** (1 / 3) * (1 - rel),
             t_fast * (u0 / target) ** 0.5 * (1 + rel))
    if SLOW_BRACKET and np.isfinite(u0) and util(guess[1]) <= target:
        hi = guess[1]
        lo = guess[0] if util(guess[0]) > target else t_fast
    else:
        while util(hi) > target:
            lo, hi = hi, 2.0 * hi
            if hi > 1e3 * t_fast:
                return None
    while hi - lo > rel * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if util(mid) > target else (lo, mid)
    return profile.scaled_to(hi)


#: Start windows of :func:`smoothed_start` [fraction of the grid's intervals]; 0 is the
#: TOPP-RA profile itself. 6-DOF circle N = 1000: the uniform slow-down of TOPP-RA's
#: profile meets the jerk rows at T = 4.20 s, of its smoothed versions at 1.14–1.41 s
#: (T_min with jerk 0.989 s).
START_WINDOWS = (0.0, 1 / 64, 1 / 32, 1 / 16, 1 / 8)
#: Passes of the moving average in :func:`smoothed_start`.
START_PASSES = 3
#: Relative precision of the candidates' slow-downs in :func:`smoothed_start`; the
#: chosen one is then slowed to :data:`SLOW_TOL` (6-DOF circle N = 1000: 5 candidates,
#: ~80 → ~45 jerk-row evaluations).
START_TOL = 1e-2


def _running(fn: Any, x: np.ndarray, left: int, right: int, wrap: bool) -> np.ndarray:
    """Apply fn over the window [i − left, i + right] of every entry of x (N,), (N,).

    ``wrap``: periodic; else the ends repeat the first and last entry.
    """
    if wrap:
        ext = np.concatenate([x[-left:] if left else x[:0], x, x[:right]])
    else:
        ext = np.concatenate([np.full(left, x[0]), x, np.full(right, x[-1])])
    win = np.lib.stride_tricks.sliding_window_view(ext, left + right + 1)
    return np.asarray(fn(win, axis=1))


def _used_rows(st: banded_ipm.Structure, b: np.ndarray, threshold: float
               ) -> set[tuple[str, int]]:
    """(kind, joint) of the structure's torque/acceleration rows used beyond threshold at b.

    The structure's row block is, per interval end, the torque rows of
    ``row_tau_joints`` then the acceleration rows of ``row_acc_joints``
    (:class:`~joulepath.timelaw.solvers.banded_ipm.Structure`).
    """
    val = np.abs(st.row_values(b))
    tj, aj = st.row_tau_joints, st.row_acc_joints
    nr = tj.size + aj.size
    peak = np.maximum(val[:, :nr].max(axis=0), val[:, nr:2 * nr].max(axis=0))
    out = {("torque", int(j)) for j, u in zip(tj, peak[:tj.size], strict=True)
           if u > threshold}
    out |= {("acceleration", int(j)) for j, u in zip(aj, peak[tj.size:], strict=True)
            if u > threshold}
    return out


def smoothed_start(problem: Problem, profile: Profile, st: banded_ipm.Structure
                   ) -> tuple[Profile | None, float, bool]:
    """The fastest of the TOPP-RA profile's smoothed versions slowed to the jerk rows.

    TOPP-RA's profile switches between its limits at single nodes: where it does, its
    jerk rows exceed the limit most, and slowing the whole profile uniformly until the
    worst of them holds costs a factor 4 in T (6-DOF circle). Rounding those corners
    first costs little: b is replaced by a moving average (:data:`START_PASSES` passes
    over a window of w intervals) of its running minimum over 2w + 1 nodes, which lies
    nowhere above b (every window of the average contains the node; cyclic: wrapped;
    rest to rest: the average of b itself, capped by b, so the ends stay at rest), then
    slowed uniformly until every jerk row holds (:func:`slowed_to_rows`). A candidate
    whose torque or acceleration rows (the banded structure's) exceed 0.99 of their
    bounds is dropped; the fastest of the rest is returned with its window. With a
    process band's floor the uniform slow-downs leave the band (IPOPT took 27–56 s on
    the glue bead from there, the banded solver stagnated), so the industrial baseline's
    law at the band's top (S-curve ramps; its jerk rows hold, possibly at the limit at a
    rest end) is a candidate too, window −1: glue bead with jerk 12 iterations.

    Args:
        problem: the problem with ``jerk_max``.
        profile: the TOPP-RA profile, (N,) nodes.
        st: the banded structure (its limit rows check the candidates).

    Returns:
        (the start or None when no candidate meets the rows, its window fraction;
        −1 for the industrial law, whether it is TOPP-RA's profile capped by ramps from
        the rests, :data:`RAMPED_START`).
    """
    b = np.asarray(profile.b, dtype=float)
    n = b.shape[0]
    cyclic = problem.boundary == "cyclic"
    # the rows' kinds, nodes and bounds, the same for every candidate
    layout = jerk.jerk_rows(problem, np.sqrt(b)) if SCALED_ROWS else None
    bases = [b]
    ramped = _ramped(problem, b) if RAMPED_START and not cyclic else None
    if ramped is not None:
        bases.append(ramped)
    coarse: list[_Candidate] = []
    for base, frac in ((x, f) for x in bases for f in START_WINDOWS):
        w = int(round(frac * (n - 1)))
        if frac > 0 and (w < 2 or 2 * w + 1 >= n):
            continue
        cand = _smoothed(base, w, cyclic)
        if cand is None:
            continue
        ramp = base is not b
        slowed = slowed_to_rows(problem, Profile(profile.s, cand), tol=START_TOL,
                                layout=layout)
        if slowed is None or not _inside(problem, st, slowed.b, strict=bool(w) or ramp):
            continue
        coarse.append(_Candidate(slowed, frac, cand, ramp))
    best = min(coarse, key=lambda c: c.slowed.cycle_time, default=None)
    if best is not None and START_TOL > SLOW_TOL:
        # Every candidate whose slow-down could beat the best at full precision
        # (within START_TOL of it: the coarse T lies at most that much above the fine).
        t_best = best.slowed.cycle_time
        fine_best: _Candidate | None = None
        for c in coarse:
            if c.slowed.cycle_time > t_best * (1.0 + START_TOL):
                continue
            fine = slowed_to_rows(problem, Profile(profile.s, c.b), layout=layout)
            if fine is None or not _inside(problem, st, fine.b,
                                           strict=bool(c.window) or c.ramped):
                fine = c.slowed
            if fine_best is None or fine.cycle_time < fine_best.slowed.cycle_time:
                fine_best = c._replace(slowed=fine)
        best = fine_best
    box = problem.path_box
    if box is not None and (box.b_lo > 0).any() and (box.has_band or not INDUSTRIAL_BAND_ONLY):
        # A process band's floor: a uniform slow-down leaves the band, and the start
        # clipped back into it has a corner at every node it touches. The industrial
        # baseline (S-curve ramps, nominal speed inside the band) meets every limit.
        law = _industrial_start(problem)
        if law is not None and _inside(problem, st, law.b, strict=True) and \
                float(jerk.jerk_utilisation(problem, np.sqrt(law.b)).max()) <= 1.0 and \
                (best is None or law.cycle_time < best.slowed.cycle_time or
                 not _inside(problem, st, best.slowed.b, strict=False, floor=True)):
            best = _Candidate(law, -1.0, np.asarray(law.b), False)
    if best is None:
        return None, 0.0, False
    return best.slowed, best.window, best.ramped


class _Candidate(NamedTuple):
    """A start of :func:`smoothed_start`: slowed to the jerk rows, from b before that."""

    slowed: Profile
    window: float  # fraction of the intervals; −1: the industrial law
    b: np.ndarray  # (N,) before the slow-down
    ramped: bool  # from TOPP-RA's profile capped by ramps from the rests (_ramped)


def _smoothed(base: np.ndarray, w: int, cyclic: bool) -> np.ndarray | None:
    """The candidate b (N,) [m²/s²] of base rounded over w intervals (:func:`smoothed_start`).

    A moving average (:data:`START_PASSES` passes) of the running minimum over 2w + 1
    nodes (cyclic: wrapped) or of base itself (rest to rest, the ends kept at rest),
    capped by base; base itself for w = 0; None where a free node falls to 0.
    """
    if not w:
        return base.copy()
    if cyclic:
        # wrapped over the N − 1 distinct nodes (b_0 = b_{N−1})
        sm = _running(np.min, base[:-1], w, w, True)
        for _ in range(START_PASSES):
            sm = _running(np.mean, sm, w // 2, w - w // 2, True)
        cand = np.append(sm, sm[0])
    else:
        cand = base.copy()
        for _ in range(START_PASSES):
            cand = _running(np.mean, cand, w // 2, w - w // 2, False)
    cand = np.minimum(cand, base)
    if not cyclic:
        cand[[0, -1]] = 0.0
    inner = cand if cyclic else cand[1:-1]
    return None if (inner <= 0.0).any() else cand


#: Rest to rest, without a speed floor, also start from TOPP-RA's profile capped by
#: jerk-limited ramps from both rests (:func:`_ramped`): its rests jump to TOPP-RA's full
#: acceleration, whose rest rows (the jump over one controller sample) miss by ~25×, so
#: every smoothed candidate was slowed to 2-3× T_min by them. The bench cycle's four air
#: moves (N = 300): starts at 2.0-3.8 s → 1.5-2.0 s, 37-43 → 19-24 iterations, T_min
#: the same to 3e-9 (docs/jerk_time_optimal.md, "Rest to rest: ramps in the start").
RAMPED_START = True


def _ramped(problem: Problem, b: np.ndarray) -> np.ndarray | None:
    """TOPP-RA's b (N,) capped by jerk-limited ramps from both rest ends, or None.

    The ramps are the industrial planner's (:func:`~joulepath.timelaw.methods.
    _industrial_grid.ramp_from_rest`: the acceleration rising by at most the path jerk
    over each controller sample) to b's top, at b's largest acceleration (deceleration
    from the end) and the path jerk min_j J_j / |q'_j| of each node; None where a speed
    floor (a path box) holds the law up, or no joint has a jerk limit.
    """
    from joulepath.timelaw.methods._industrial_grid import path_jerk_at, ramp_from_rest

    box = problem.path_box
    if problem.jerk_max is None or (box is not None and (box.b_lo > 0).any()):
        return None
    s = problem.s
    ds = np.diff(s)
    path_jerk = path_jerk_at(np.asarray(problem.jerk_max, dtype=float),
                             np.abs(np.asarray(problem.path.dq, dtype=float)))
    if not np.isfinite(path_jerk).any():
        return None
    slope = np.diff(b) / (2.0 * ds)
    up, down = float(slope.max(initial=0.0)), float((-slope).max(initial=0.0))
    top = float(b.max())
    if not (top > 0 and up > 0 and down > 0):
        return None
    dt_c = float(problem.robot.sample_time)
    start = ramp_from_rest(ds, top, np.full(ds.shape, up), path_jerk, dt_c)
    end = ramp_from_rest(ds[::-1], top, np.full(ds.shape, down), path_jerk[::-1], dt_c)
    return np.minimum(b, np.minimum(start, end[::-1]))


def _inside(problem: Problem, st: banded_ipm.Structure, b: np.ndarray, *, strict: bool,
            floor: bool = True) -> bool:
    """Whether b (N,) [m²/s²] lies in the speed box, and strictly inside the rows.

    ``floor``: above the box's floor too; ``strict``: within 0.99 of every
    torque/acceleration row of st.
    """
    from joulepath.timelaw.solvers._nlp import PathNLP

    lo, hi = PathNLP.speed_box(problem)
    if floor and (b < lo**2 * (1.0 - 1e-9)).any():
        return False
    if (b > hi**2 * (1.0 + 1e-9)).any():
        return False
    return not strict or float(np.abs(st.row_values(b)).max()) <= 0.99


#: Try the industrial law as a start (:func:`_industrial_start`) only where the path
#: box's floor is a process band's (False: wherever the box has a floor, the first
#: version). A fly-by's box has a floor without a band (its kept parts fixed, lo = hi,
#: and its process parts' floor): on every jerk-on fly-by of the two shipped programs
#: the industrial planner ran 244+ builds with their sampled-jerk checks and then failed
#: (NaN ramp targets, a division by zero, "did not bring the law within the limits"),
#: 2.8–19.6 s CPU of a stage that otherwise takes 0.1–0.4 s, and the joined start
#: (:func:`joined_start`) converges there. On the glue bead's band it is the start
#: taken (9–10 iterations, planner < 0.05 s).
INDUSTRIAL_BAND_ONLY = True

#: Join a start that the speed box's floor lifts (fixed nodes, lo = hi, or a floor)
#: to its free neighbours (:func:`joined_start`) instead of clipping it alone (False:
#: the first version).
JOIN_START = True


def joined_start(b: np.ndarray, lo: np.ndarray, hi: np.ndarray, top: np.ndarray
                 ) -> np.ndarray:
    """Start speeds v0 (N,) [m/s] from a start b (N,) [m²/s²] in the box [lo, hi] (N,).

    A uniform slow-down leaves every node of the box's floor below it (a fly-by's kept
    part, lo = hi, all of it); clipped back, the start drops from the floor to the
    slowed law at the run's last node, a step in b whose acceleration and jerk rows miss
    by 10–40 times their bounds (the fly-bys of the shipped programs) and from which the
    banded solver's steps are cut to ~1e-3. Here each lifted run's edge speed is held
    on its free neighbours instead — b_k = min(b_edge, top_k), top the TOPP-RA profile
    (feasible under the second-order rows, inside the box) — until the start reaches
    that level, so the join is a corner, not a step.
    """
    b = np.asarray(b, dtype=float)
    floor, ceil = lo**2, hi**2
    out = np.clip(b, floor, ceil)
    # the fixed nodes the start lies below (a floor's runs stay clipped: on the glue
    # bead's band, N = 200, the join made the solve from the slowed start stall)
    raised = (b < floor) & (lo >= hi)
    if not raised.any():
        return np.sqrt(out)
    n = b.shape[0]
    edges = np.flatnonzero(np.diff(raised.astype(np.int8)))
    for e in edges:
        # e, e + 1 straddle a run's edge: walk from the lifted node into the free ones
        src, step = (e, 1) if raised[e] else (e + 1, -1)
        level = floor[src]
        k = src + step
        while 0 <= k < n and not raised[k]:
            target = min(level, float(top[k]), float(ceil[k]))
            if out[k] >= target:
                break
            out[k] = target
            k += step
    return np.sqrt(out)


def _industrial_start(problem: Problem) -> Profile | None:
    """The industrial baseline's law (fastest constant speed inside the band), or None."""
    from joulepath.errors import JoulepathError
    from joulepath.timelaw.methods import industrial

    box = problem.path_box
    assert box is not None
    speed = float(box.band_max.min()) if np.isfinite(box.band_max).all() else None
    try:
        sol = industrial.solve(problem.with_(cycle_time=CycleTime.free()), speed=speed)
    except (JoulepathError, ArithmeticError, ValueError):
        # only a start candidate: a band whose slowest cap is ~0 (1e-16 m/s on a shipped
        # fly-by) leaves the planner's ramps with a target of 1e-32 m²/s² and NaN speeds
        return None
    return sol.profile if sol.ok else None


def jerk_time_optimal(problem: Problem, profile: Profile
                      ) -> tuple[Profile | None, dict[str, Any]]:
    """The minimum-time profile under the jerk rows, by the banded interior-point method.

    Args:
        problem: the problem with ``jerk_max`` (its cycle time and energy model are not
            used: T is free here, the caller applies the requirement).
        profile: the time-optimal profile without jerk limits (TOPP-RA), (N,) nodes.

    Returns:
        The profile, or None when the solver did not converge (the caller falls back to
        the IPOPT post-pass), and diagnostics: ``jerk`` (what was done), ``jerk_ipm_
        iterations``, ``jerk_ipm_time_s`` [s], ``jerk_rounds``, ``t_jerk_slowed`` [s].
    """
    from joulepath.timelaw.solvers._nlp import PathNLP

    t0 = time.perf_counter()
    info: dict[str, Any] = {"t_min_no_jerk_s": profile.cycle_time}
    if float(jerk.jerk_utilisation(problem, np.sqrt(profile.b)).max()) <= 1.0 and \
            jerk.tighten(problem, np.sqrt(profile.b)) is None:
        info["jerk"] = "jerk rows already hold at the time-optimal profile"
        return profile, info
    free = problem.with_(cycle_time=CycleTime.free(), energy_model=CycleTimeObjective())
    lo, hi = PathNLP.speed_box(free)
    lim = free.joint_limits
    all_rows = ({("torque", int(j)) for j in np.flatnonzero(np.isfinite(lim.tau_max))}
                | {("acceleration", int(j)) for j in np.flatnonzero(np.isfinite(lim.qdd_max))})
    joints: set[int] = set()
    scale: np.ndarray | None = None
    try:
        # every torque and acceleration row: the start's and each answer's check
        st_all = banded_ipm.Structure(free, all_rows)
    except banded_ipm.Unsupported as e:
        info["jerk"] = f"not supported by the banded solver: {e}"
        return None, info
    node_rows = all_rows
    if ROW_SCREEN is not None:
        # TOPP-RA's profile is the fastest; rows it uses little bind nowhere nearby
        node_rows = _used_rows(st_all, profile.b, ROW_SCREEN)

    def structure(scale: np.ndarray | None) -> banded_ipm.Structure:
        st = banded_ipm.Structure(free, node_rows | {("jerk", j) for j in joints})
        return st if scale is None else st.with_jerk_scale(free, scale)

    if SMOOTHED_START:
        start, info["jerk_start_window"], info["jerk_start_ramped"] = smoothed_start(
            free, profile, st_all)
    else:
        start = None
    if start is None:
        # the first version's start (clipped into the speed box by the solver)
        start = slowed_to_rows(free, profile)
        info["jerk_start_window"] = 0.0
    if start is None:
        info["jerk"] = "no uniform slow-down meets the jerk rows"
        return None, info
    info["t_jerk_slowed"] = start.cycle_time
    # Jerk rows screened per joint (SCREEN): the others are added where an answer comes
    # close to them or the sampled check tightens them.
    joints = jerk.screen(free, np.sqrt(start.b), SCREEN)
    st = structure(None)
    iterations = rounds = 0
    other_start = False  # a failed round retried from TOPP-RA's slowed profile
    per_round: list[int] = []
    res: banded_ipm.Result | None = None
    join = JOIN_START  # off for the rest of the solve once a joined start failed
    while rounds < jerk.ROUNDS + 2:
        rounds += 1
        v0 = np.clip(np.sqrt(start.b), lo, hi)
        joined = False
        if join:
            v_join = joined_start(start.b, lo, hi, profile.b)
            joined = bool((v_join != v0).any())
            v0 = v_join
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            try:
                res = _solve(free, st, v0, lo, hi,
                             None if rounds == 1 else RESTART_OPTIONS, profile.b)
            except (ArithmeticError, ValueError, np.linalg.LinAlgError) as e:
                info["jerk"] = f"banded solver: numerical failure ({type(e).__name__})"
                return None, info
        iterations += res.iterations
        per_round.append(res.iterations)
        if not res.success and "screened out" in res.message and node_rows != all_rows:
            # interior rows of a joint whose node rows were left out: write them all
            node_rows = all_rows
            st = structure(scale)
            continue
        if not (res.success or res.message.startswith("converged to the acceptable")) \
                and joined:
            # the joined start failed: this round again from the start clipped alone
            # (weld cell fly-by air11+pGrip on a 40-point part grid: from the joined
            # start the error stays at 1.6, from the clipped one it converges)
            join = False
            rounds -= 1
            continue
        if not (res.success or res.message.startswith("converged to the acceptable")) \
                and scale is not None and RESTART_FROM_ANSWER and not other_start:
            # a round after a tightening failed from the last answer slowed: once more
            # from TOPP-RA's profile slowed to the same rows (3-DOF circle, N = 30: the
            # third round stalls at an error of 5e-2 from one start on one CPU's
            # rounding and converges from the other)
            other = slowed_to_rows(free, profile, scale)
            if other is not None:
                other_start = True
                start = other
                rounds -= 1
                continue
        if not (res.success or res.message.startswith("converged to the acceptable")):
            info.update(jerk_ipm_iterations=iterations, jerk_rounds=rounds,
                        jerk_ipm_time_s=time.perf_counter() - t0)
            info["jerk"] = f"banded solver: {res.message}"
            return None, info
        more = _used_rows(st_all, np.maximum(res.v, 0.0) ** 2, 1.0 - 1e-3) - node_rows
        if more:
            # a left-out torque or acceleration row came close: again with it
            node_rows |= more
            st = structure(scale)
            continue
        near = jerk.screen(free, res.v, 1.0 - 1e-3) - joints
        if near:
            # a left-out joint's rows came close: solve again with them (same round)
            joints |= near
            if scale is not None:
                scale[:, sorted(near)] = 1.0
            st = structure(scale)
            continue
        scale = jerk.tighten(free, res.v, scale)
        if scale is None:
            break
        if TIGHTEN_SPREAD:
            # the tightened nodes' neighbours too: the next answer's excess tends to move
            # to the windows next to the tightened ones
            scale = np.column_stack([_running(np.min, scale[:, j], TIGHTEN_SPREAD,
                                              TIGHTEN_SPREAD, False)
                                     for j in range(scale.shape[1])])
        tightened = {int(j) for j in np.flatnonzero((scale < 1.0).any(axis=0))}
        if not tightened <= joints:
            joints |= tightened
        st = structure(scale)
        again = None
        if RESTART_FROM_ANSWER:
            # the last answer slowed until the tightened rows hold: near the new optimum
            v_last = np.maximum(res.v, 0.0)
            if problem.boundary == "rest":
                v_last[[0, -1]] = 0.0
            again = slowed_to_rows(free, Profile(problem.s, v_last**2), scale)
        if again is None:
            again = slowed_to_rows(free, profile, scale)
        if again is None:
            info["jerk"] = "no uniform slow-down meets the tightened jerk rows"
            return None, info
        start = again
        other_start = False
    info.update(jerk_ipm_iterations=iterations, jerk_rounds=rounds,
                jerk_ipm_time_s=time.perf_counter() - t0, jerk_round_iterations=per_round)
    if scale is not None or res is None:
        info["jerk"] = f"sampled jerk still above a limit after {rounds} rounds"
        return None, info
    v = np.maximum(res.v, 0.0)
    if problem.boundary == "rest":
        v[[0, -1]] = 0.0
    out = Profile(problem.s, v**2)
    w = info.get("jerk_start_window")
    begun = ("the uniform slow-down of the TOPP-RA profile" if not w else
             "the industrial baseline's law inside the process band" if w < 0 else
             "the uniform slow-down of the smoothed TOPP-RA profile")
    if info.get("jerk_start_ramped"):
        begun += " with jerk-limited ramps from the rests"
    info["jerk"] = f"jerk-limited minimum time (banded interior point, from {begun})"
    return out, info
