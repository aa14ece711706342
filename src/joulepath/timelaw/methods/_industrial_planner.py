"""The industrial baseline's planner: speed caps, ramps and local slow-downs on the grid.

:mod:`joulepath.timelaw.methods.industrial` documents the controller behaviour this builds
(steps 1–4 of its docstring) and chooses the programmed speed; this module builds the
time law for one speed and ramp acceleration (:class:`Planner`), private to it. One job
(the planner class and the helpers only it uses; the pure grid helpers are in
:mod:`joulepath.timelaw.methods._industrial_grid`), hence its length.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from joulepath.profile import Profile
from joulepath.timelaw.methods._industrial_grid import (
    inside,
    path_jerk_at,
    ramp_from_rest,
    spread_min,
)
from joulepath.timelaw.problem import Problem
from joulepath.trajectory import MAX_SAMPLES, MERGE_FRACTION

#: Cap on the default ramp acceleration [m/s²]: a typical controller value for a 6 kg
#: robot (ABB AccSet 100 %, TCP acceleration of the order of 1 m/s² on MoveL/MoveC).
MAX_DEFAULT_ACCELERATION = 1.0
#: Default time to build up the ramp acceleration in an s-curve [s]: J = A / 0.1 s.
DEFAULT_JERK_TIME = 0.1
#: Relative margin kept from the acceleration and torque limits at the grid points
#: (the verification accepts 1e-6 there).
LIMIT_MARGIN = 1e-7
#: Interior points per interval (fractions of it) where the joint-acceleration limit is
#: also checked: between the nodes the trajectory follows the path's quintic Hermite
#: interpolant, whose q'' can peak there (113 % of a limit on a blended polyline).
INTERIOR = np.arange(1, 32) / 32.0
#: Upper bound on b where no limit caps it [m²/s²] (1000 m/s: "unlimited").
_B_CEILING = 1e6

#: Share the static caps (:meth:`Planner._static_caps`: velocity, acceleration, torque
#: and jerk at constant speed) among the planners of one path: they depend on its
#: dynamics and limits only, not on the speed, the ramp or the path box (applied after
#: them), and they were most of the planner's cost where one path is planned many
#: times — each fly-by law tries six S-curve ramps, and the speed-data form bisects on
#: the air parts' speed: the weld cell's `joulepath program` ran 293 planners, their
#: static caps 15.4 s of 56 s under cProfile. The same caps, bit for bit.
SHARE_STATIC_CAPS = True
_STATIC_CAPS: weakref.WeakKeyDictionary[Any, dict[bytes, tuple[np.ndarray, list[str]]]] = (
    weakref.WeakKeyDictionary())
#: Speed samples per grid point when searching the torque cap at constant speed.
_TORQUE_SCAN = 256
#: Rounds of local acceleration capping before a global reduction.
LOCAL_ROUNDS = 80
#: Global reductions (halving the ramp acceleration) before giving up.
_GLOBAL_ROUNDS = 6
#: Fraction of a joint jerk limit a corrected place is brought to (the verification
#: accepts the sampled jerk up to 1.005 of the limit).
JERK_TARGET = 0.97
#: Sub-steps per interval at which the slope of the interpolant's q'' is taken for the
#: jerk cap at constant speed.
_JERK_SUBSTEPS = 16

#: Most ramp pairs a planner keeps (:meth:`Planner._ramps`; ~4.8 kB each at N = 300).
_RAMP_MEMO = 256


class PlanInfeasible(Exception):
    """No industrial time law meets the requirements; carries the reason."""

    def __init__(self, reason: str, **info: Any) -> None:
        super().__init__(reason)
        self.reason = reason
        self.info = info


class NotConverged(Exception):
    """The local/global limit corrections did not produce a law within the limits.

    ``reason`` names the worst limit still broken, the joint and the place ("" if the
    last law was within them).
    """

    def __init__(self, reason: str = "") -> None:
        super().__init__(reason)
        self.reason = reason


@dataclass
class Plan:
    """One built time law and how it was built."""

    b: np.ndarray
    tau: float  # s-curve averaging window [s] (0 for the trapezoid / cyclic)
    acc: float = 0.0  # ramp acceleration A it was built with [m/s²]


def runs(mask: np.ndarray, s: np.ndarray) -> list[tuple[float, float]]:
    """Maximal runs of True in a node mask (N,), as (s_start, s_end) pairs [m]."""
    out: list[tuple[float, float]] = []
    if not mask.any():
        return out
    m = np.concatenate([[False], mask, [False]]).astype(int)
    starts = np.flatnonzero(np.diff(m) == 1)
    ends = np.flatnonzero(np.diff(m) == -1) - 1
    for i, j in zip(starts, ends, strict=True):
        out.append((float(s[i]), float(s[j])))
    return out


def _passes(w: np.ndarray, up: np.ndarray, dn: np.ndarray, ds: np.ndarray) -> np.ndarray:
    """Largest b ≤ w with b_{k+1} − b_k ≤ 2 up_k Δs_k and b_k − b_{k+1} ≤ 2 dn_k Δs_k.

    Forward pass b_k = min_{j≤k} (w_j + X_k − X_j), X_k = Σ_{i<k} 2 up_i Δs_i, then the
    same backward with dn; both as cumulative minima.

    Args:
        w: upper bound on b, (N,) [m²/s²].
        up: largest path acceleration per interval, (N−1,) [m/s²], ≥ 0.
        dn: largest path deceleration per interval, (N−1,) [m/s²], ≥ 0.
        ds: interval lengths, (N−1,) [m].

    Returns:
        b, (N,) [m²/s²].
    """
    x = np.concatenate([[0.0], np.cumsum(2.0 * up * ds)])
    b = x + np.minimum.accumulate(w - x)
    y = np.concatenate([np.cumsum((2.0 * dn * ds)[::-1])[::-1], [0.0]])
    b = y + np.minimum.accumulate((b - y)[::-1])[::-1]
    return np.maximum(b, 0.0)


class _TimeLaw:
    """Piecewise constant-acceleration motion of a profile, with its time integral."""

    def __init__(self, s: np.ndarray, b: np.ndarray) -> None:
        prof = Profile(s, b)
        self.s = prof.s
        self.v = prof.sd
        self.a = prof.a
        self.h = prof.durations
        self.t = prof.times
        self.total = float(self.t[-1])
        f = self.s[:-1] * self.h + self.v[:-1] * self.h**2 / 2 + self.a * self.h**3 / 6
        self.f_nodes = np.concatenate([[0.0], np.cumsum(f)])

    def _locate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.h.shape[0] - 1)
        return k, np.clip(t - self.t[k], 0.0, self.h[k])

    def position(self, t: np.ndarray) -> np.ndarray:
        """s(t), held at the ends outside [0, T], same shape as t [m]."""
        k, x = self._locate(t)
        return np.minimum(self.s[k] + self.v[k] * x + self.a[k] * x**2 / 2, self.s[k + 1])

    def integral(self, t: np.ndarray) -> np.ndarray:
        """∫_0^t s(t') dt' with s held at the ends outside [0, T] [m·s]."""
        k, x = self._locate(t)
        f = self.f_nodes[k] + self.s[k] * x + self.v[k] * x**2 / 2 + self.a[k] * x**3 / 6
        f = np.where(t < 0, self.s[0] * t, f)
        return np.where(t > self.total, self.f_nodes[-1] + self.s[-1] * (t - self.total), f)

    def acceleration(self, t: np.ndarray) -> np.ndarray:
        """s̈(t), 0 outside [0, T] [m/s²]."""
        k, _ = self._locate(t)
        return np.where((t < 0) | (t >= self.total), 0.0, self.a[k])


def _moving_average(s: np.ndarray, b: np.ndarray, tau: float) -> np.ndarray:
    """Squared speed at the grid points of the time law averaged in time over τ.

    The averaged motion is σ(t) = (1/τ) ∫_{t−τ}^{t} s(t') dt' with speed
    (s(t) − s(t−τ)) / τ; it covers the same path in T + τ. Each grid point s_j is located
    on it by bisection in t.

    Args:
        s: path grid, (N,) [m].
        b: trapezoid law, (N,) [m²/s²], b = 0 at both ends.
        tau: averaging window [s].

    Returns:
        b of the averaged law at the grid points, (N,) [m²/s²].
    """
    law = _TimeLaw(s, b)
    target = s[1:-1]

    def sigma(t: np.ndarray) -> np.ndarray:
        return (law.integral(t) - law.integral(t - tau)) / tau

    def speed(t: np.ndarray) -> np.ndarray:
        return (law.position(t) - law.position(t - tau)) / tau

    # Bracket every node between samples of the (increasing) σ, then safeguarded Newton.
    grid = np.linspace(0.0, law.total + tau, 8 * s.shape[0])
    sig = sigma(grid)
    i = np.clip(np.searchsorted(sig, target), 1, grid.shape[0] - 1)
    lo, hi = grid[i - 1], grid[i]
    t = lo + (hi - lo) * np.clip((target - sig[i - 1]) / np.maximum(sig[i] - sig[i - 1],
                                                                       1e-300), 0.0, 1.0)
    tol = 1e-14 * max(float(np.abs(s).max()), 1.0)
    for _ in range(40):
        err = sigma(t) - target
        done = np.abs(err) <= tol
        if done.all():
            break
        lo = np.where(err < 0, t, lo)
        hi = np.where(err < 0, hi, t)
        step = t - err / np.maximum(speed(t), 1e-300)
        t = np.where(done, t, np.where((step >= lo) & (step <= hi), step, 0.5 * (lo + hi)))
    v = speed(t)
    out = np.zeros_like(b)
    out[1:-1] = v**2
    return out


class Planner:
    """Builds industrial time laws on one problem and keeps the local corrections."""

    def __init__(self, problem: Problem, ramp: str, jerk: float | None) -> None:
        self.problem = problem
        dyn = problem.dynamics
        path = problem.path
        self.s = path.s
        self.ds = np.diff(self.s)
        self.mid = 0.5 * (self.s[:-1] + self.s[1:])
        self.n = path.n
        self.dq, self.ddq = path.dq, path.ddq
        self.m, self.c, self.g = dyn.m, dyn.c, dyn.g
        self.robot = problem.robot
        self.rest = problem.boundary == "rest"
        self.scurve = ramp == "scurve"
        self.jerk = jerk
        lim = problem.joint_limits
        self.qdd_lim = np.asarray(lim.qdd_max, dtype=float) * (1.0 - LIMIT_MARGIN)
        self.tau_lim = np.asarray(lim.tau_max, dtype=float) * (1.0 - LIMIT_MARGIN)
        self.delta2 = problem.min_speed**2
        self.dt_c = float(problem.robot.sample_time)
        self.jerk_lim = (None if problem.jerk_max is None else
                         np.asarray(problem.jerk_max, dtype=float) * (1.0 - LIMIT_MARGIN))
        self.in_dq, self.in_ddq = inside(path, INTERIOR)  # (N − 1, M, dof) each
        self.cap, self.cap_cause = self._shared_static_caps()
        box = problem.path_box
        # The path box (process band, TCP/orientation speed, PathAccLim): its cap on b,
        # its floor (the band's minimum, relaxed over the shortest ramps at the stops)
        # and |s̈| ≤ A as the planner's first local acceleration caps.
        self.floor = problem.b_floor()
        if box is not None:
            lower = box.b_hi < self.cap
            self.cap = np.where(lower, box.b_hi, self.cap)
            self.cap_cause = [("process speed band / TCP or orientation speed limit"
                               if low else c) for low, c in zip(lower, self.cap_cause,
                                                               strict=True)]
        # Local caps on path acceleration/deceleration per interval [m/s²].
        self.up = np.full(self.n - 1, problem.a_max)
        self.dn = np.full(self.n - 1, problem.a_max)
        # Intervals whose trapezoid acceleration was capped for the sampled jerk.
        self.jerk_soft = np.zeros(self.n - 1, dtype=bool)
        # Scale on the ramps' path jerk (s-curve and rest-end ramps together), lowered
        # where the sampled jerk of a rest-end ramp exceeds a limit; and the extent of
        # those ramps in the last build, (s_up, s_down) [m].
        self.jerk_scale = 1.0
        self.ramp_extent = (-math.inf, math.inf)
        self._ramp_memo: dict[tuple[float, bytes, bytes, bytes], tuple[np.ndarray,
                                                                      np.ndarray]] = {}
        self.jerk_joint = np.zeros(self.n - 1, dtype=int)  # the joint that asked for it
        inner = self.cap[1:-1] if self.rest and self.n > 2 else self.cap
        if inner.min() < max(self.delta2, 1e-12):
            k = int(np.argmin(inner)) + (1 if self.rest and self.n > 2 else 0)
            if self.delta2 > 0 and self.cap[k] > 1e-12:
                raise PlanInfeasible(
                    f"min_speed {problem.min_speed:.4g} m/s is above what the "
                    f"{self.cap_cause[k]} allows at s = {self.s[k]:.4g} m "
                    f"({math.sqrt(self.cap[k]):.4g} m/s)")
            raise PlanInfeasible(f"the {self.cap_cause[k]} is exceeded at s = {self.s[k]:.4g} m "
                              "even at creep speed")

    # ------------------------------------------------------------------ caps
    def _shared_static_caps(self) -> tuple[np.ndarray, list[str]]:
        """:meth:`_static_caps`, computed once per path and limits (:data:`SHARE_STATIC_CAPS`).

        Returns copies: the planner lowers its caps in place.
        """
        if not SHARE_STATIC_CAPS:
            return self._static_caps()
        key = b"".join(np.ascontiguousarray(x, dtype=float).tobytes() for x in (
            self.problem.velocity_bounds(), self.qdd_lim, self.tau_lim,
            np.array([] if self.jerk_lim is None else self.jerk_lim), np.array([self.dt_c])))
        key += b"jerk" if self.jerk_lim is not None else b"none"
        per_path = _STATIC_CAPS.setdefault(self.problem.dynamics, {})
        if key not in per_path:
            per_path[key] = self._static_caps()
        cap, cause = per_path[key]
        return cap.copy(), list(cause)

    def _static_caps(self) -> tuple[np.ndarray, list[str]]:
        """Largest b per grid point at zero path acceleration, (N,), and what binds."""
        names = self.robot.joint_names
        dof = self.robot.dof
        adq, addq = np.abs(self.dq), np.abs(self.ddq)
        vmax = self.problem.velocity_bounds()
        # (v / 1e-300)² overflows where q' = 0 (a resting joint): masked by np.where, so
        # no warning reaches the user's terminal
        with np.errstate(divide="ignore", over="ignore"):
            b_vel = np.where(adq > 1e-12, (vmax / np.maximum(adq, 1e-300)) ** 2, np.inf)
            b_acc = np.where(addq > 1e-12, self.qdd_lim / np.maximum(addq, 1e-300), np.inf)
            # q'' b inside the intervals next to a node, at constant speed.
            inner = np.where(np.abs(self.in_ddq) > 1e-12,
                                    self.qdd_lim / np.maximum(np.abs(self.in_ddq), 1e-300),
                                    np.inf).min(axis=1)  # (N − 1, dof)
            # and |q'| √b inside them (b lies between its two node values there).
            fast = np.abs(self.in_dq).max(axis=1)  # (N − 1, dof)
            inner_v = np.where(fast > 1e-12, (vmax / np.maximum(fast, 1e-300)) ** 2, np.inf)
        for cap, cap_in in ((b_acc, inner), (b_vel, inner_v)):
            cap[:-1] = np.minimum(cap[:-1], cap_in)
            cap[1:] = np.minimum(cap[1:], cap_in)
        b_vel = np.minimum(b_vel, _B_CEILING)
        b_acc = np.minimum(b_acc, _B_CEILING)
        # Torque at a = 0 is c b + g + τ_f(q' √b): scan √b up to the other caps, then bisect
        # between the last sample within the limit and the first beyond it (per joint).
        u_top = np.sqrt(np.minimum(b_vel.min(axis=1), b_acc.min(axis=1)))
        frac = np.linspace(0.0, 1.0, _TORQUE_SCAN + 1)
        frac[0] = 1e-9
        u = u_top[:, None] * frac[None, :]
        # Scanned and bisected only at the nodes where a joint's torque can bind below
        # u_top (each node's numbers are its own: the same as scanning every node): where
        # |c| u² + |g| + a bound of |τ_f| stays below the limit it cannot (on the bench's
        # and the shipped programs' moves no node's torque binds at constant speed).
        peak = self.robot.friction_bound(self.dq * u_top[:, None])
        if peak is None:
            scan = np.arange(self.n)
        else:
            peak = peak + np.abs(self.c) * (u_top**2)[:, None] + np.abs(self.g)
            scan = np.flatnonzero((peak * (1.0 + 1e-9) >= self.tau_lim).any(axis=1))
        b_tau = np.full((self.n, dof), _B_CEILING)
        u_s = u[scan]
        tau = self._static_torque(np.repeat(u_s[:, :, None], dof, axis=2),
                                  self.c[scan, None, :], self.g[scan, None, :],
                                  self.dq[scan, None, :])
        bad = np.abs(tau) > self.tau_lim
        any_bad = bad.any(axis=1)
        hit = np.flatnonzero(any_bad.any(axis=1))
        if hit.size:
            at = scan[hit]
            first = np.argmax(bad[hit], axis=1)
            rows = np.arange(hit.size)[:, None]
            u_hi = u_s[hit][rows, first]
            u_lo = np.where(first > 0, u_s[hit][rows, np.maximum(first - 1, 0)], 0.0)
            c, g, dq = self.c[at], self.g[at], self.dq[at]
            for _ in range(60):
                mid = 0.5 * (u_lo + u_hi)
                ok = np.abs(self._static_torque(mid, c, g, dq)) <= self.tau_lim
                u_lo = np.where(ok, mid, u_lo)
                u_hi = np.where(ok, u_hi, mid)
            b_tau[at] = np.where(any_bad[hit], u_lo**2, _B_CEILING)
        columns = [b_vel, b_acc, b_tau]
        labels = ["velocity", "acceleration at constant speed", "torque at constant speed"]
        if self.jerk_lim is not None:
            top = np.min([c.min(axis=1) for c in columns], axis=0)
            columns.append(self._jerk_caps(top))
            labels.append("jerk at constant speed")
        kinds = np.concatenate(columns, axis=1)  # (N, kinds · dof)
        which = np.argmin(kinds, axis=1)
        cause = [f"{labels[w // dof]} limit of '{names[w % dof]}'" for w in which]
        return kinds[np.arange(self.n), which], cause

    def _jerk_caps(self, top: np.ndarray) -> np.ndarray:
        """Largest b per grid point and joint at which the sampled q⃛ at constant speed holds.

        At constant speed the controller samples q̈ = q''(s) b every Δt_c, so the jerk
        it sees over a sample is b (q''(x + d) − q''(x)) / Δt_c with d = √b Δt_c the
        distance travelled: q''' ṡ³ where q'' is smooth, b Δq'' / Δt_c where it changes
        within less than d (a curvature step at a blend's end, crossed by a grid
        interval shorter than one sample's travel). The cap is the largest b (by
        bisection) at which every window starting in an interval next to the node meets
        the limit, q'' taken on :data:`_JERK_SUBSTEPS` sub-steps of every interval.

        It is bisected only where the limit fails at ``top`` (the node's smallest other
        cap); elsewhere it cannot bind at the node and reads "unlimited". On the shipped
        programs no node's jerk cap binds, and the one check at ``top`` costs a sixtieth
        of the bisection.

        Args:
            top: the node's smallest other cap, (N,) [m²/s²].

        Returns:
            (N, dof) [m²/s²], at most the "unlimited" ceiling.
        """
        assert self.jerk_lim is not None
        frac = np.arange(_JERK_SUBSTEPS) / _JERK_SUBSTEPS
        path = self.problem.path
        _, ddq = inside(path, frac)  # (N − 1, K, dof)
        x = (self.s[:-1, None] + frac[None, :] * self.ds[:, None]).ravel()
        x = np.append(x, self.s[-1])
        q2 = np.concatenate([ddq.reshape(-1, self.robot.dof), path.ddq[-1:]])
        k = _JERK_SUBSTEPS
        # window starts of node i: the sub-steps of intervals i − 1 and i, (N, 2K + 1)
        idx = np.clip(np.arange(-k, k + 1)[None, :] + (np.arange(self.n) * k)[:, None],
                      0, x.shape[0] - 1)
        starts = x[idx]
        jerk_lim = self.jerk_lim

        def holds(b: np.ndarray, rows: np.ndarray, j: int) -> np.ndarray:
            """Whether joint j's windows of nodes ``rows`` meet its limit at b, (R,)."""
            ends = np.minimum(starts[rows] + (np.sqrt(b) * self.dt_c)[:, None], x[-1])
            step = np.abs(np.interp(ends, x, q2[:, j]) - q2[idx[rows], j]).max(axis=1)
            return np.asarray(b * step <= jerk_lim[j] * self.dt_c)

        out = np.full((self.n, self.robot.dof), _B_CEILING)
        top = np.minimum(top, _B_CEILING)
        for j in range(self.robot.dof):
            rows = np.arange(self.n)
            rows = rows[~holds(top, rows, j)]
            if rows.size == 0:
                continue
            lo = np.zeros(rows.size)
            hi = np.full(rows.size, _B_CEILING)
            for _ in range(60):
                mid = np.sqrt(np.maximum(lo, 1e-30) * hi)  # bisection in log b
                ok = holds(mid, rows, j)
                lo = np.where(ok, mid, lo)
                hi = np.where(ok, hi, mid)
            out[rows, j] = np.where(lo >= _B_CEILING * (1 - 1e-9), _B_CEILING, lo)
        return out

    def _static_torque(self, u: np.ndarray, c: np.ndarray, g: np.ndarray,
                       dq: np.ndarray) -> np.ndarray:
        """Torque c u² + g + τ_f(q' u), elementwise per joint (each column its own u) [N·m]."""
        return c * u**2 + g + self.robot.friction_torque(dq * u)

    # ------------------------------------------------------------------ ranges
    def accel_range(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Path accelerations the limits allow at each grid point at its b, (N,) each."""
        sd = np.sqrt(b)
        qd = self.dq * sd[:, None]
        moving = np.where(sd[:, None] > 0, qd, self.dq * 1e-12)
        r_tau = self.c * b[:, None] + self.g + self.robot.friction_torque(moving)
        r_acc = self.ddq * b[:, None]
        lo = np.full(self.n, -np.inf)
        hi = np.full(self.n, np.inf)
        for p, r, lim in ((self.dq, r_acc, self.qdd_lim), (self.m, r_tau, self.tau_lim)):
            eps = 1e-12 * max(float(np.abs(p).max()), 1e-300)
            fits = np.abs(r) <= lim
            with np.errstate(divide="ignore", invalid="ignore"):
                a1 = (-lim - r) / p
                a2 = (lim - r) / p
            pos, neg = p > eps, p < -eps
            lo_j = np.where(pos, a1, np.where(neg, a2, np.where(fits, -np.inf, np.inf)))
            hi_j = np.where(pos, a2, np.where(neg, a1, np.where(fits, np.inf, -np.inf)))
            lo = np.maximum(lo, lo_j.max(axis=1))
            hi = np.minimum(hi, hi_j.min(axis=1))
        return lo, hi

    def violations(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                  np.ndarray]:
        """Intervals whose acceleration breaks a limit at either end.

        Returns:
            over (N−1,) bool, under (N−1,) bool, and the allowed range a_lo, a_hi (N−1,).
        """
        a = np.diff(b) / (2.0 * self.ds)
        lo, hi = self.accel_range(b)
        a_hi = np.minimum(hi[:-1], hi[1:])
        a_lo = np.maximum(lo[:-1], lo[1:])
        # Joint acceleration q'(σ) a + q''(σ) b(σ) inside the intervals, b linear in s.
        sg = INTERIOR[None, :, None]
        b_in = (1.0 - sg) * b[:-1, None, None] + sg * b[1:, None, None]
        r, p, lim = self.in_ddq * b_in, self.in_dq, self.qdd_lim
        eps = 1e-12 * max(float(np.abs(p).max()), 1e-300)
        with np.errstate(divide="ignore", invalid="ignore"):
            a1, a2 = (-lim - r) / p, (lim - r) / p
        fits = np.abs(r) <= lim
        pos, neg = p > eps, p < -eps
        lo_in = np.where(pos, a1, np.where(neg, a2, np.where(fits, -np.inf, np.inf)))
        hi_in = np.where(pos, a2, np.where(neg, a1, np.where(fits, np.inf, -np.inf)))
        a_lo = np.maximum(a_lo, lo_in.max(axis=(1, 2)))
        a_hi = np.minimum(a_hi, hi_in.min(axis=(1, 2)))
        tol = 1e-12
        return a > a_hi + tol, a < a_lo - tol, a_lo, a_hi

    # ------------------------------------------------------------------ building
    def tau_for(self, acc: float) -> float:
        """S-curve averaging window for a ramp acceleration [s]."""
        return acc / self.jerk_for(acc)

    def jerk_for(self, acc: float) -> float:
        """Path jerk of the s-curve for a ramp acceleration [m/s³].

        The requested one; else A / :data:`DEFAULT_JERK_TIME`, and with joint jerk
        limits at most the path jerk no joint's q' s⃛ exceeds (:attr:`path_jerk`).
        """
        if self.jerk is not None:
            return self.jerk * self.jerk_scale
        return min(acc / DEFAULT_JERK_TIME, self.path_jerk) * self.jerk_scale

    @cached_property
    def node_jerk(self) -> np.ndarray:
        """min_j J_j / |q'_j| at each node and inside its intervals, (N,) [m/s³].

        The path jerk the joint jerk limits allow through q' s⃛ at each place (inf
        without limits); the rest-end ramps use it. Computed once (the path and limits
        are the planner's own): every build of the law asks for it.
        """
        if self.jerk_lim is None:
            return np.full(self.n, math.inf)
        fast = np.abs(self.dq).copy()
        inner = np.abs(self.in_dq).max(axis=1)  # (N − 1, dof)
        fast[:-1] = np.maximum(fast[:-1], inner)
        fast[1:] = np.maximum(fast[1:], inner)
        return path_jerk_at(self.jerk_lim, fast)

    @cached_property
    def path_jerk(self) -> float:
        """min_j J_j / max_s |q'_j| [m/s³] (inf without jerk limits or motion).

        On a path with q'' = 0 (a joint-space line) the joint jerk is q' s⃛ alone, so
        this is the largest path jerk the limits allow; elsewhere the q'' and q''' terms
        add to it and the sampled check softens the law where they do.
        """
        if self.jerk_lim is None:
            return math.inf
        fast = np.maximum(np.abs(self.dq).max(axis=0),
                          np.abs(self.in_dq).max(axis=(0, 1)))
        return float(path_jerk_at(self.jerk_lim, fast[None, :])[0])

    def build(self, v: float, acc: float, *, local: bool = True, caps: bool = True) -> Plan:
        """The industrial law for programmed speed v and ramp acceleration A.

        Args:
            v: programmed path speed [m/s].
            acc: ramp acceleration A [m/s²].
            local: apply the local acceleration caps found so far.
            caps: apply the speed caps (False: the nominal law of an unlimited robot).
        """
        n = self.n
        cap = self.cap if caps else np.full(n, _B_CEILING)
        if not self.rest:
            return Plan(np.full(n, max(min(v * v, float(cap.min())), self.delta2)), 0.0)
        up = np.minimum(acc, self.up) if local else np.full(n - 1, acc)
        dn = np.minimum(acc, self.dn) if local else np.full(n - 1, acc)
        w = np.minimum(v * v, cap)
        if not self.scurve:
            w[[0, -1]] = 0.0
            b = _passes(w, up, dn, self.ds)
            tau = 0.0
        else:
            jerk = self.jerk_for(acc)
            tau = self.tau_for(acc)
            for attempt in range(3):
                inner = w.copy()  # b = 0 at the ends whatever their caps
                inner[[0, -1]] = _B_CEILING
                we = self._cap_window(inner, tau)
                we[[0, -1]] = 0.0
                b_trap = _passes(we, up, dn, self.ds)
                swing = self._swing(b_trap, tau)
                if swing <= jerk * tau * (1 + 1e-9):
                    break
                tau = swing / jerk if attempt == 0 else 2.0 * float(max(up.max(),
                                                                        dn.max())) / jerk
            b = _moving_average(self.s, b_trap, tau)
            if self.jerk_lim is not None:
                b = self._sampled_ramps(b, self.node_jerk * (self.jerk_scale * (1.0 - 1e-6)),
                                        up, dn)
        if (self.delta2 > 0 or self.problem.has_floor) and n > 2:
            b[1:-1] = np.maximum(b[1:-1], self.floor[1:-1])
        return Plan(b, tau, acc)

    def _sampled_ramps(self, b: np.ndarray, jerk: np.ndarray, up: np.ndarray,
                       dn: np.ndarray) -> np.ndarray:
        """The s-curve law held below the sampled jerk-limited ramps at both rest ends.

        :func:`_ramp_from_rest` from the start (accelerations ≤ ``up``) and, mirrored,
        to the end (decelerations ≤ ``dn``), both to the law's peak; where they would
        meet before reaching it (a short path) the peak is lowered by bisection until
        they do not. Within the last Δt_c of the held end ramp the law is its chord
        to rest (constant deceleration, no jump in the last sample window).
        """
        peak = float(b.max())
        if peak <= 0:
            return b
        lo, hi = 0.0, peak
        for attempt in range(40):
            target = peak if attempt == 0 else 0.5 * (lo + hi)
            fwd, bwd = self._ramps(target, up, dn, jerk)
            i_up = int(np.argmax(~np.isfinite(fwd))) if not np.isfinite(fwd).all() else self.n
            i_dn = self.n - 1 - (int(np.argmax(~np.isfinite(bwd[::-1])))
                                 if not np.isfinite(bwd).all() else self.n)
            if i_up - 1 <= i_dn + 1:
                if attempt == 0:
                    break
                lo = target
            else:
                hi = target
            if attempt > 0 and hi - lo <= 1e-9 * peak:
                if lo <= 0 and not (self.delta2 > 0 or self.problem.has_floor):
                    # no peak lets the two ramps meet: each approaches its target over
                    # ~40 intervals whatever the target (its rounding step halves the
                    # gap per interval), more than the grid holds; without a speed
                    # floor to lift it (build) the law would stand still
                    raise PlanInfeasible(
                        f"the jerk-limited ramps from and to rest do not fit on the grid "
                        f"of {self.n} points (each takes about 40 intervals); use a finer "
                        "grid")
                target = lo
                fwd, bwd = self._ramps(target, up, dn, jerk)
                break
        out = np.minimum(np.minimum(b, fwd), bwd)
        # the ramps' extent: as far as they hold the law (beyond the first node where the
        # s-curve law is below them they are no longer what shapes it)
        up_end = np.flatnonzero(~np.isfinite(fwd) | (fwd > b))
        up_end = up_end[up_end > 0]
        dn_end = np.flatnonzero(np.isfinite(bwd) & (bwd <= b))
        self.ramp_extent = (float(self.s[up_end[0] - 1]) if up_end.shape[0] else math.inf,
                            float(self.s[dn_end[0]]) if dn_end.shape[0] else -math.inf)
        # The last sample window is the remainder of the cycle time over Δt_c, as short
        # as it comes: within the last Δt_c of the held ramp (the law, slower, covers
        # less in its last Δt_c) b is the chord to rest, without jumps.
        sd = np.sqrt(np.maximum(bwd, 0.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            dt = np.where(np.isfinite(sd[:-1] + sd[1:]),
                          2.0 * self.ds / (sd[:-1] + sd[1:]), np.inf)
        t_end = np.concatenate([np.cumsum(dt[::-1])[::-1], [0.0]])
        last = np.flatnonzero(t_end <= self.dt_c)
        if last.shape[0] > 1:
            z = int(last[0])
            out[z:] = out[z] * (self.s[-1] - self.s[z:]) / (self.s[-1] - self.s[z])
        return out

    def _ramps(self, target: float, up: np.ndarray, dn: np.ndarray, jerk: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
        """The ramps from rest at the start and to rest at the end to ``target``, (N,) each.

        :func:`ramp_from_rest` forward (accelerations ≤ ``up``) and mirrored (≤ ``dn``,
        the last Δt_c held). A pure function of its inputs, kept per planner: the
        bisection on the peak tries the same targets again in every build of a planner
        whose caps did not change, and ends on one it tried (the bench cycle's ten
        planners: 524 ramps, 232 of them distinct).
        """
        key = (target, up.tobytes(), dn.tobytes(), jerk.tobytes())
        hit = self._ramp_memo.get(key)
        if hit is None:
            if len(self._ramp_memo) >= _RAMP_MEMO:
                self._ramp_memo.clear()
            fwd = ramp_from_rest(self.ds, target, up, jerk, self.dt_c)
            bwd = ramp_from_rest(self.ds[::-1], target, dn[::-1], jerk[::-1], self.dt_c,
                                 hold=self.dt_c)[::-1]
            hit = self._ramp_memo[key] = (fwd, bwd)
        return hit[0].copy(), hit[1].copy()

    def _cap_window(self, w: np.ndarray, tau: float) -> np.ndarray:
        """The trapezoid's cap that keeps its average over τ below the caps ``w``, (N,).

        The S-curve law at σ(t) runs at the trapezoid's mean speed over [t − τ, t], and
        that stretch of path holds σ(t) and is τ v(t) long. So the law's speed stays
        within √w_k at node k if the trapezoid's does within τ √w_k (plus one interval)
        of it: if it ran faster somewhere there, the stretch would still have to cross
        a distance ≥ τ √w_k at speeds ≤ √w_k, taking ≥ τ. Each cap is spread over its
        own distance (:func:`spread_min`), not over τ times the path's top speed (which
        held a fly-by's whole air part at the speed of its tightest blend: 9.7 s against
        2.1 s without jerk limits on the pick-and-place program's second move).

        Args:
            w: caps on b at the nodes, (N,) [m²/s²].
            tau: the averaging window [s].
        """
        radius = tau * np.sqrt(np.maximum(w, 0.0)) + float(self.ds.max())
        return spread_min(self.s, w, radius)

    def _interval_reach(self, plan: Plan) -> np.ndarray:
        """Per interval, the path the averaged law covers in τ around it, (N − 1,) [m].

        τ times the interval's faster end (the averaged law's speed; its acceleration
        there is the trapezoid's mean over that stretch), plus two intervals; the
        corrections only slow the law, so the next build's stretches are no longer.
        """
        v = np.sqrt(np.maximum(plan.b, 0.0))
        return plan.tau * np.maximum(v[:-1], v[1:]) + 2 * float(self.ds.max())

    def _swing(self, b: np.ndarray, tau: float) -> float:
        """max_t |a(t) − a(t − τ)| of a constant-acceleration-per-interval law [m/s²]."""
        law = _TimeLaw(self.s, b)
        eps = 1e-9 * tau
        t = np.concatenate([law.t, law.t + tau]) + eps
        return float(np.abs(law.acceleration(t) - law.acceleration(t - tau)).max())

    def sampled_jerk(self, b: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """|q⃛| / J of the law as the controller samples it, per sample window.

        The samples are those of :func:`~joulepath.trajectory.sample_trajectory` (every
        ``robot.sample_time`` from 0, and the cycle time), q̈ = q' s̈ + q'' ṡ² on the
        path's interpolant; at rest-to-rest ends the robot stands still one sample before
        the start and after the end (q̈ = 0 there), so the step into the first interval's
        acceleration counts, as in :mod:`joulepath.timelaw.jerk`'s rest rows.

        Args:
            b: the law, (N,) [m²/s²].

        Returns:
            The ratios (M − 1, dof), the path coordinates of each window's two samples
            (M − 1,) each [m], and the ratios of the speed term q'' ṡ² alone (its
            change over the window / J), (M − 1, dof); empty without jerk limits or for
            a law longer than :data:`~joulepath.trajectory.MAX_SAMPLES` samples.
        """
        dof = self.robot.dof
        empty = np.zeros((0, dof)), np.zeros(0), np.zeros(0), np.zeros((0, dof))
        if self.jerk_lim is None:
            return empty
        prof = Profile(self.s, b)
        total = prof.cycle_time
        if not math.isfinite(total) or total / self.dt_c > MAX_SAMPLES:
            return empty
        t = np.arange(0.0, total, self.dt_c)
        if total - t[-1] > MERGE_FRACTION * self.dt_c:
            t = np.append(t, total)
        else:
            t[-1] = total
        s, sd, sdd = prof.state_at(t)
        _, dq, ddq = self.problem.path.interpolate(s)
        centripetal = ddq * (sd**2)[:, None]
        qdd = dq * sdd[:, None] + centripetal
        if self.rest:
            rest = np.zeros((1, dof))
            qdd = np.concatenate([rest, qdd, rest])
            centripetal = np.concatenate([rest, centripetal, rest])
            t = np.concatenate([[-self.dt_c], t, [total + self.dt_c]])
            s = np.concatenate([s[:1], s, s[-1:]])
        dt = np.diff(t)[:, None]
        jerk = np.abs(np.diff(qdd, axis=0)) / dt
        speed_term = np.abs(np.diff(centripetal, axis=0)) / dt
        return jerk / self.jerk_lim, s[:-1], s[1:], speed_term / self.jerk_lim

    def jerk_violation(self, b: np.ndarray) -> str:
        """The worst sampled jerk above its limit, in words, or "" when within."""
        ratio, s_lo, _, _ = self.sampled_jerk(b)
        if ratio.shape[0] == 0 or ratio.max() <= 1.0 + 1e-9:
            return ""
        i, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        return (f"jerk of '{self.robot.joint_names[j]}' at {100 * ratio[i, j]:.2f} % of its "
                f"limit at s = {s_lo[i]:.4g} m")

    def _correct_jerk(self, plan: Plan) -> bool:
        """Soften the law where its sampled jerk exceeds a limit; True if it did.

        Joint jerk q' s⃛ + 3 q'' ṡ s̈ + q''' ṡ³: in a ramp or a slow-down the first two
        terms scale with the path acceleration of the trapezoid under the s-curve (its
        jerk is that acceleration over the fixed window τ), so the trapezoid's
        acceleration is capped on every interval within reach of the offending sample
        window, by (target / ratio)^{3/2} (at a rest end the first interval's
        acceleration grows as that of the trapezoid to the power 2/3). Where the law
        already runs at constant speed the remaining term is q''' ṡ³: the speed cap
        there is lowered by (target / ratio)^{2/3}.
        """
        ratio, s_lo, s_hi, speed_ratio = self.sampled_jerk(plan.b)
        if ratio.shape[0] == 0:
            return False
        worst = ratio.max(axis=1)
        hot = np.flatnonzero(worst > 1.0 + 1e-9)
        if hot.shape[0] == 0:
            return False
        s_up, s_dn = self.ramp_extent
        in_ramp = (s_lo[hot] <= s_up) | (s_hi[hot] >= s_dn)
        if in_ramp.any():
            # A rest-end ramp (or the s-curve where they meet): soften both uniformly,
            # which keeps them consistent (local caps would make them cross).
            self.jerk_scale *= JERK_TARGET / float(worst[hot][in_ramp].max())
            joint = int(np.argmax(ratio[hot[in_ramp][int(np.argmax(worst[hot][in_ramp]))]]))
            ends = (self.s[:-1] <= s_up) | (self.s[1:] >= s_dn)
            self.jerk_soft |= ends
            self.jerk_joint[ends] = joint
            return True
        n_int = self.n - 1
        factor = np.ones(n_int)
        k_lo = np.clip(np.searchsorted(self.s, s_lo[hot], side="right") - 1, 0, n_int - 1)
        k_hi = np.clip(np.searchsorted(self.s, s_hi[hot], side="left"), k_lo + 1, n_int)
        f = JERK_TARGET / worst[hot]
        for lo, hi, fk in zip(k_lo, k_hi, f, strict=True):
            factor[lo:hi] = np.minimum(factor[lo:hi], fk)
        spread = spread_min(self.mid, factor, self._interval_reach(plan))
        acc = plan.acc if plan.acc > 0 else MAX_DEFAULT_ACCELERATION
        touched = spread < 1.0
        self.jerk_soft |= touched
        self.jerk_joint[touched] = int(np.argmax(ratio[hot[int(np.argmax(worst[hot]))]]))
        self.up = np.where(touched, np.minimum(self.up, acc) * spread, self.up)
        self.dn = np.where(touched, np.minimum(self.dn, acc) * spread, self.dn)
        # Where the speed term q'' ṡ² alone breaks the limit (q''' ṡ³ at constant speed,
        # a curvature step), the speed cap is lowered too.
        names = self.robot.joint_names
        for i, lo, hi in zip(hot, k_lo, k_hi, strict=True):
            nodes = np.arange(int(lo), int(hi) + 1)
            if speed_ratio[i].max() > 1.0 and (plan.b[nodes] > 0).all():
                g = JERK_TARGET / worst[i]
                self.cap[nodes] = np.minimum(self.cap[nodes], plan.b[nodes] * g ** (2 / 3))
                name = names[int(np.argmax(ratio[i]))]
                for k in nodes:
                    self.cap_cause[k] = f"jerk at constant speed limit of '{name}'"
        return True

    def correct(self, plan: Plan) -> bool:
        """Cap the path acceleration where the law breaks a limit; True if it did."""
        over, under, a_lo, a_hi = self.violations(plan.b)
        if not (over.any() or under.any()):
            return self.rest and self._correct_jerk(plan)
        if self.rest and self.delta2 > 0 and self.n > 3:
            # b = δ² at the second (last but one) node is forced: its interval's
            # acceleration δ²/(2 Δs) cannot be lowered.
            bad = over | under
            for k, node in ((0, 1), (self.n - 2, self.n - 2)):
                if bad[k] and plan.b[node] <= self.delta2 * (1 + 1e-12):
                    a_k = self.delta2 / (2 * self.ds[k])
                    raise PlanInfeasible(
                        f"min_speed {self.problem.min_speed:.4g} m/s needs a path "
                        f"acceleration of {a_k:.4g} m/s² over the first/last grid interval "
                        f"(s = {self.s[k]:.4g} m), beyond the joint acceleration/torque "
                        "limits; use a finer grid or a lower min_speed")
        shrink = 1.0 - 1e-6
        new_up = np.where(over, np.maximum(a_hi, 0.0) * shrink, np.inf)
        new_dn = np.where(under, np.maximum(-a_lo, 0.0) * shrink, np.inf)
        if plan.tau > 0:
            # The averaged law's acceleration is a mean of the trapezoid's over the window:
            # cap the trapezoid on every interval within reach of the offending one.
            reach = self._interval_reach(plan)
            new_up = spread_min(self.mid, new_up, reach)
            new_dn = spread_min(self.mid, new_dn, reach)
        self.up = np.minimum(self.up, new_up)
        self.dn = np.minimum(self.dn, new_dn)
        return True

    def settle(self, v: float, acc: float) -> tuple[Plan, float]:
        """Build the law and correct it until it meets the limits.

        Returns:
            The plan and the ramp acceleration finally used (lower than ``acc`` after a
            global reduction).

        Raises:
            NotConverged: no law within the limits after the global reductions.
        """
        for _ in range(_GLOBAL_ROUNDS):
            for _ in range(LOCAL_ROUNDS):
                plan = self.build(v, acc)
                if not self.correct(plan):
                    return plan, acc
            acc *= 0.5
        raise NotConverged(self.describe(plan))

    def describe(self, plan: Plan) -> str:
        """The worst limit the law still breaks (joint and place), or ""."""
        over, under, a_lo, a_hi = self.violations(plan.b)
        bad = over | under
        if bad.any():
            a = np.diff(plan.b) / (2.0 * self.ds)
            excess = np.where(over, a - a_hi, np.where(under, a_lo - a, 0.0))
            k = int(np.argmax(excess))
            return (f"path acceleration {a[k]:.4g} m/s² at s = {self.s[k]:.4g} m outside the "
                    f"range [{a_lo[k]:.4g}, {a_hi[k]:.4g}] m/s² the joint acceleration and "
                    "torque limits allow there")
        return self.jerk_violation(plan.b) if self.rest else ""

    def ramp_ok(self, v: float, acc: float) -> bool:
        """Whether the uniform-A ramps at both ends meet the limits."""
        plan = self.build(v, acc, local=False)
        over, under, _, _ = self.violations(plan.b)
        a = np.diff(plan.b)
        bad = over | under
        # the ramps: the run of accelerating intervals from the start, decelerating at the end
        start = int(np.argmax(a <= 0)) if (a <= 0).any() else a.shape[0]
        end = a.shape[0] - (int(np.argmax(a[::-1] >= 0)) if (a >= 0).any() else a.shape[0])
        return not (bad[:max(start, 1)].any() or bad[min(end, a.shape[0] - 1):].any())

    def default_acceleration(self, v: float) -> float:
        """Largest uniform ramp acceleration ≤ the default cap whose ramps fit [m/s²]."""
        top = MAX_DEFAULT_ACCELERATION
        if not self.rest or self.ramp_ok(v, top):
            return top
        lo, hi = 0.0, top
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if self.ramp_ok(v, mid):
                lo = mid
            else:
                hi = mid
        if lo <= 1e-9 * top:
            why = ""
            if self.delta2 > 0 and self.n > 2:
                why = (f" (min_speed {self.problem.min_speed:.4g} m/s forces a path "
                       f"acceleration of {self.delta2 / (2 * self.ds[0]):.4g} m/s² over the "
                       "first grid interval; use a finer grid or a lower min_speed)")
            raise PlanInfeasible("no path acceleration starts or stops the motion within the "
                              "joint acceleration and torque limits" + why)
        return lo

    def cycle_time(self, v: float, acc: float) -> float:
        """Cycle time of the law at speed v with the current corrections [s]."""
        return Profile(self.s, self.build(v, acc).b).cycle_time

    def top_speed(self) -> float:
        """A programmed speed above every cap inside the path [m/s]."""
        inner = self.cap[1:-1] if self.rest and self.n > 2 else self.cap
        return math.sqrt(float(inner.max()))

    def constant_speed(self) -> float:
        """The fastest speed no cap reduces anywhere inside the path [m/s]."""
        inner = self.cap[1:-1] if self.rest and self.n > 2 else self.cap
        return math.sqrt(float(inner.min()))

    def binding_note(self) -> str:
        """What holds the law back, in words.

        The lowest speed cap (limit, joint, place) and, where the ramps were softened
        for jerk, the joint that asked for it.
        """
        off = 1 if self.rest and self.n > 2 else 0
        inner = self.cap[off:self.n - off] if off else self.cap
        k = int(np.argmin(inner)) + off
        note = (f"the speed is held lowest by the {self.cap_cause[k]} at s = "
                f"{self.s[k]:.4g} m ({math.sqrt(float(self.cap[k])):.4g} m/s)")
        if self.jerk_soft.any():
            i = int(np.argmax(self.jerk_soft))
            name = self.robot.joint_names[int(self.jerk_joint[i])]
            note += f"; ramps softened for the jerk limit of '{name}' from s = {self.s[i]:.4g} m"
        return note

    def speed_for(self, target: float, acc: float) -> float:
        """Programmed speed whose law (current corrections) takes ``target`` seconds.

        Raises:
            PlanInfeasible: the target is shorter than the fastest law or longer than the
                slowest one min_speed allows.
        """
        v_top = self.top_speed()
        t_min = self.cycle_time(v_top, acc)
        if target < t_min * (1 - 1e-10):
            raise PlanInfeasible(
                f"cycle time {target:.6g} s is impossible for the industrial time law under "
                f"the joint limits: the fastest achievable cycle time is {t_min:.6g} s",
                fastest_cycle_time=t_min)
        if target <= t_min * (1 + 1e-12):
            return v_top
        v_lo = max(self.problem.min_speed, 1e-3 * v_top)
        for _ in range(60):
            if self.cycle_time(v_lo, acc) >= target or v_lo <= self.problem.min_speed:
                break
            v_lo = max(0.1 * v_lo, self.problem.min_speed)
        t_max = self.cycle_time(v_lo, acc)
        if t_max < target:
            box = self.problem.path_box
            floor = ("the process speed band's minimum" if box is not None
                     and (box.b_lo > self.delta2).any() else
                     f"min_speed {self.problem.min_speed:.4g} m/s")
            raise PlanInfeasible(
                f"cycle time {target:.6g} s is too long for the industrial time law at "
                f"{floor}: the slowest achievable cycle time is {t_max:.6g} s",
                slowest_cycle_time=t_max)
        lo, hi = v_lo, v_top
        best, best_err = hi, math.inf
        for _ in range(200):
            mid = math.sqrt(lo * hi)
            t = self.cycle_time(mid, acc)
            err = abs(t - target)
            if err < best_err:
                best, best_err = mid, err
            if err <= 1e-11 * target:
                break
            if t > target:
                lo = mid
            else:
                hi = mid
        return best
