"""The industrial baseline: what a controller's MoveL/MoveC does by default (design §4).

A robot controller moves the TCP at the programmed speed (RAPID ``speeddata``: v100 is
0.1 m/s) along the path, with acceleration ramps at the start and the end, and slows down
where a joint would exceed a limit. This module is the stand-in for the thesis's
RobotStudio/RAPID trajectory. The path coordinate s is the TCP arc length for Cartesian
paths, so the path speed ṡ is the TCP speed; for joint-space paths (s in rad) "speed" is
in path units per second.

How the time law is built (all on the problem's grid, b = ṡ², constant path acceleration
per interval, see :class:`~joulepath.profile.Profile`):

1. **Speed caps** per grid point, independent of the time law: the joint-velocity bound
   (:meth:`Problem.b_max_velocity`, which includes the friction model's trusted range),
   and the largest b at which joint acceleration q'' b and torque c b + g + τ_f(q'√b)
   stay within their limits at zero path acceleration (the cost of moving at constant
   speed along a curved path).
2. **Ramps.** ``"trapezoid"``: constant path acceleration A, so b is linear in s and the
   ramp is exact on the grid; b = min(v², caps) is made consistent with the ramps by a
   forward pass (accelerate at most at A) and a backward pass (decelerate at most at A,
   the controller's look-ahead: it brakes ahead of a slow zone). ``"scurve"``: the
   jerk-limited ramp obtained by a moving average *in time*, of width τ = A / J, of the
   trapezoid time law: the path acceleration then rises and falls linearly with path
   jerk J (the classic 7-phase s-curve: for a start from rest to v, jerk J for τ,
   acceleration A for v/A − τ, jerk −J for τ). So that the averaged law stays below the
   caps, the trapezoid is planned against caps eroded over the distance covered in τ.
   If the trapezoid switches from +A to −A within τ (a short peak), τ is widened so that
   the jerk stays ≤ J. On the grid the s-curve is sampled exactly at the nodes; the grid
   law's acceleration is piecewise constant, the s-average of the continuous one over
   each interval, so |a_k| ≤ A and the finite difference of the interval accelerations
   over the time between interval midpoints stays ≤ J. The first and last interval (from
   and to rest) are traversed at constant acceleration (9/8 J h over their duration h),
   which makes the grid law slightly faster than the continuous s-curve.
3. **Acceleration and torque check** at both ends of every interval, with that interval's
   a_k = (b_{k+1} − b_k) / (2 Δs) (the project's convention, as in :mod:`.verify`). Where
   a_k is outside the range the limits allow, the path acceleration of that interval (for
   the s-curve: of the trapezoid intervals within the averaging window) is capped
   locally and the law is rebuilt; after many rounds without success the ramp
   acceleration is halved globally.
4. **Boundary** ``"cyclic"``: no ramps, steady circling at constant b (a = 0 at both
   ends); a speed the caps forbid anywhere is reduced globally to the lowest cap.

Speed selection: ``speed`` if given; otherwise, for a fixed (or maximal) cycle time, the
speed whose time law meets it, by bisection (the same speed-capped law at every speed,
so the cycle time is a continuous function of the programmed speed; with the default
ramp acceleration A(v), which falls as v rises, the iteration starts below the answer and
finds the smallest speed that meets the cycle time); for a free cycle
time, the fastest constant speed that no cap reduces anywhere inside the path. For a
maximal cycle time a given speed is kept when it is already fast enough; for a fixed
cycle time the speed is always the one that meets it (a given speed is recorded in
``info["speed_requested"]`` and otherwise ignored).

Default ramp acceleration: the largest A for which the ramps at the start and the end
meet the joint acceleration and torque limits, capped at :data:`MAX_DEFAULT_ACCELERATION`
(1 m/s², a typical TCP acceleration of a 6 kg robot's controller with the default
AccSet). Default path jerk for ``"scurve"``: J = A / :data:`DEFAULT_JERK_TIME`
(0.1 s to build up the acceleration).

Not modelled: joint jerk limits (``Problem.jerk_max``) are not enforced (the verification
still checks them, so a trapezoid fails it when they are set), zone blending and the
controller's own path interpolation. Slow zones of the cyclic law are not local (b is
constant by definition of steady circling).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from time import perf_counter
from typing import Any, Literal

import numpy as np
from scipy.ndimage import minimum_filter1d

from joulepath.errors import InvalidInput
from joulepath.profile import Profile
from joulepath.timelaw.problem import Problem
from joulepath.timelaw.solution import Solution, SolutionInfo, Status, evaluate, failed

METHOD = "industrial"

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
#: Speed samples per grid point when searching the torque cap at constant speed.
_TORQUE_SCAN = 256
#: Rounds of local acceleration capping before a global reduction.
_LOCAL_ROUNDS = 80
#: Global reductions (halving the ramp acceleration) before giving up.
_GLOBAL_ROUNDS = 6


class _Infeasible(Exception):
    """No industrial time law meets the requirements; carries the reason."""

    def __init__(self, reason: str, **info: Any) -> None:
        super().__init__(reason)
        self.reason = reason
        self.info = info


class _NotConverged(Exception):
    """The local/global limit corrections did not produce a law within the limits."""


@dataclass
class _Plan:
    """One built time law and how it was built."""

    b: np.ndarray
    tau: float  # s-curve averaging window [s] (0 for the trapezoid / cyclic)


def _runs(mask: np.ndarray, s: np.ndarray) -> list[tuple[float, float]]:
    """Maximal runs of True in a node mask (N,), as (s_start, s_end) pairs [m]."""
    out: list[tuple[float, float]] = []
    if not np.any(mask):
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
    tol = 1e-14 * max(float(np.max(np.abs(s))), 1.0)
    for _ in range(40):
        err = sigma(t) - target
        done = np.abs(err) <= tol
        if np.all(done):
            break
        lo = np.where(err < 0, t, lo)
        hi = np.where(err < 0, hi, t)
        step = t - err / np.maximum(speed(t), 1e-300)
        t = np.where(done, t, np.where((step >= lo) & (step <= hi), step, 0.5 * (lo + hi)))
    v = speed(t)
    out = np.zeros_like(b)
    out[1:-1] = v**2
    return out


class _Planner:
    """Builds industrial time laws on one problem and keeps the local corrections."""

    def __init__(self, problem: Problem, ramp: str, jerk: float | None) -> None:
        self.problem = problem
        dyn = problem.dynamics
        path = problem.path
        self.s = path.s
        self.ds = np.diff(self.s)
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
        self.in_dq, self.in_ddq = path.inside(INTERIOR)  # (N − 1, M, dof) each
        self.cap, self.cap_cause = self._static_caps()
        # Local caps on path acceleration/deceleration per interval [m/s²].
        self.up = np.full(self.n - 1, np.inf)
        self.dn = np.full(self.n - 1, np.inf)
        inner = self.cap[1:-1] if self.rest and self.n > 2 else self.cap
        if np.min(inner) < max(self.delta2, 1e-12):
            k = int(np.argmin(inner)) + (1 if self.rest and self.n > 2 else 0)
            if self.delta2 > 0 and self.cap[k] > 1e-12:
                raise _Infeasible(
                    f"min_speed {problem.min_speed:.4g} m/s is above what the "
                    f"{self.cap_cause[k]} allows at s = {self.s[k]:.4g} m "
                    f"({math.sqrt(self.cap[k]):.4g} m/s)")
            raise _Infeasible(f"the {self.cap_cause[k]} is exceeded at s = {self.s[k]:.4g} m "
                              "even at creep speed")

    # ------------------------------------------------------------------ caps
    def _static_caps(self) -> tuple[np.ndarray, list[str]]:
        """Largest b per grid point at zero path acceleration, (N,), and what binds."""
        names = self.robot.joint_names
        dof = self.robot.dof
        adq, addq = np.abs(self.dq), np.abs(self.ddq)
        vmax = self.problem.velocity_bounds()
        with np.errstate(divide="ignore"):
            b_vel = np.where(adq > 1e-12, (vmax / np.maximum(adq, 1e-300)) ** 2, np.inf)
            b_acc = np.where(addq > 1e-12, self.qdd_lim / np.maximum(addq, 1e-300), np.inf)
            # q'' b inside the intervals next to a node, at constant speed.
            inner = np.min(np.where(np.abs(self.in_ddq) > 1e-12,
                                    self.qdd_lim / np.maximum(np.abs(self.in_ddq), 1e-300),
                                    np.inf), axis=1)  # (N − 1, dof)
            # and |q'| √b inside them (b lies between its two node values there).
            fast = np.max(np.abs(self.in_dq), axis=1)  # (N − 1, dof)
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
        tau = self._static_torque(np.repeat(u[:, :, None], dof, axis=2),
                                  self.c[:, None, :], self.g[:, None, :],
                                  self.dq[:, None, :])
        bad = np.abs(tau) > self.tau_lim
        any_bad = bad.any(axis=1)
        first = np.argmax(bad, axis=1)
        rows = np.arange(self.n)[:, None]
        u_hi = u[rows, first]
        u_lo = np.where(first > 0, u[rows, np.maximum(first - 1, 0)], 0.0)
        for _ in range(60):
            mid = 0.5 * (u_lo + u_hi)
            ok = np.abs(self._static_torque(mid, self.c, self.g, self.dq)) <= self.tau_lim
            u_lo = np.where(ok, mid, u_lo)
            u_hi = np.where(ok, u_hi, mid)
        b_tau = np.where(any_bad, u_lo**2, _B_CEILING)
        kinds = np.concatenate([b_vel, b_acc, b_tau], axis=1)  # (N, 3 dof)
        which = np.argmin(kinds, axis=1)
        labels = ["velocity", "acceleration at constant speed", "torque at constant speed"]
        cause = [f"{labels[w // dof]} limit of '{names[w % dof]}'" for w in which]
        return kinds[np.arange(self.n), which], cause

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
            eps = 1e-12 * max(float(np.max(np.abs(p))), 1e-300)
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
        eps = 1e-12 * max(float(np.max(np.abs(p))), 1e-300)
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
        return acc / self.jerk if self.jerk is not None else DEFAULT_JERK_TIME

    def jerk_for(self, acc: float) -> float:
        """Path jerk of the s-curve for a ramp acceleration [m/s³]."""
        return self.jerk if self.jerk is not None else acc / DEFAULT_JERK_TIME

    def build(self, v: float, acc: float, *, local: bool = True, caps: bool = True) -> _Plan:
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
            return _Plan(np.full(n, max(min(v * v, float(cap.min())), self.delta2)), 0.0)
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
                reach = tau * math.sqrt(float(np.max(w))) + float(np.max(self.ds))
                half = int(math.ceil(reach / float(np.min(self.ds))))
                we = minimum_filter1d(w, size=2 * half + 1, mode="nearest")
                we[[0, -1]] = 0.0
                b_trap = _passes(we, up, dn, self.ds)
                swing = self._swing(b_trap, tau)
                if swing <= jerk * tau * (1 + 1e-9):
                    break
                tau = swing / jerk if attempt == 0 else 2.0 * float(max(up.max(),
                                                                        dn.max())) / jerk
            b = _moving_average(self.s, b_trap, tau)
        if self.delta2 > 0 and n > 2:
            b[1:-1] = np.maximum(b[1:-1], self.delta2)
        return _Plan(b, tau)

    def _swing(self, b: np.ndarray, tau: float) -> float:
        """max_t |a(t) − a(t − τ)| of a constant-acceleration-per-interval law [m/s²]."""
        law = _TimeLaw(self.s, b)
        eps = 1e-9 * tau
        t = np.concatenate([law.t, law.t + tau]) + eps
        return float(np.max(np.abs(law.acceleration(t) - law.acceleration(t - tau))))

    def correct(self, plan: _Plan) -> bool:
        """Cap the path acceleration where the law breaks a limit; True if it did."""
        over, under, a_lo, a_hi = self.violations(plan.b)
        if not (np.any(over) or np.any(under)):
            return False
        if self.rest and self.delta2 > 0 and self.n > 3:
            # b = δ² at the second (last but one) node is forced: its interval's
            # acceleration δ²/(2 Δs) cannot be lowered.
            bad = over | under
            for k, node in ((0, 1), (self.n - 2, self.n - 2)):
                if bad[k] and plan.b[node] <= self.delta2 * (1 + 1e-12):
                    a_k = self.delta2 / (2 * self.ds[k])
                    raise _Infeasible(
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
            reach = plan.tau * float(np.sqrt(np.max(plan.b))) + 2 * float(np.max(self.ds))
            half = int(math.ceil(reach / float(np.min(self.ds))))
            new_up = minimum_filter1d(new_up, size=2 * half + 1, mode="nearest")
            new_dn = minimum_filter1d(new_dn, size=2 * half + 1, mode="nearest")
        self.up = np.minimum(self.up, new_up)
        self.dn = np.minimum(self.dn, new_dn)
        return True

    def settle(self, v: float, acc: float) -> tuple[_Plan, float]:
        """Build the law and correct it until it meets the limits.

        Returns:
            The plan and the ramp acceleration finally used (lower than ``acc`` after a
            global reduction).

        Raises:
            _NotConverged: no law within the limits after the global reductions.
        """
        for _ in range(_GLOBAL_ROUNDS):
            for _ in range(_LOCAL_ROUNDS):
                plan = self.build(v, acc)
                if not self.correct(plan):
                    return plan, acc
            acc *= 0.5
        raise _NotConverged()

    def ramp_ok(self, v: float, acc: float) -> bool:
        """Whether the uniform-A ramps at both ends meet the limits."""
        plan = self.build(v, acc, local=False)
        over, under, _, _ = self.violations(plan.b)
        a = np.diff(plan.b)
        bad = over | under
        # the ramps: the run of accelerating intervals from the start, decelerating at the end
        start = int(np.argmax(a <= 0)) if np.any(a <= 0) else a.shape[0]
        end = a.shape[0] - (int(np.argmax(a[::-1] >= 0)) if np.any(a >= 0) else a.shape[0])
        return not (np.any(bad[:max(start, 1)]) or np.any(bad[min(end, a.shape[0] - 1):]))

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
            raise _Infeasible("no path acceleration starts or stops the motion within the "
                              "joint acceleration and torque limits" + why)
        return lo

    def cycle_time(self, v: float, acc: float) -> float:
        """Cycle time of the law at speed v with the current corrections [s]."""
        return Profile(self.s, self.build(v, acc).b).cycle_time

    def top_speed(self) -> float:
        """A programmed speed above every cap inside the path [m/s]."""
        inner = self.cap[1:-1] if self.rest and self.n > 2 else self.cap
        return math.sqrt(float(np.max(inner)))

    def constant_speed(self) -> float:
        """The fastest speed no cap reduces anywhere inside the path [m/s]."""
        inner = self.cap[1:-1] if self.rest and self.n > 2 else self.cap
        return math.sqrt(float(np.min(inner)))

    def speed_for(self, target: float, acc: float) -> float:
        """Programmed speed whose law (current corrections) takes ``target`` seconds.

        Raises:
            _Infeasible: the target is shorter than the fastest law or longer than the
                slowest one min_speed allows.
        """
        v_top = self.top_speed()
        t_min = self.cycle_time(v_top, acc)
        if target < t_min * (1 - 1e-10):
            raise _Infeasible(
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
            raise _Infeasible(
                f"cycle time {target:.6g} s is too long for the industrial time law at "
                f"min_speed {self.problem.min_speed:.4g} m/s: the slowest achievable cycle "
                f"time is {t_max:.6g} s", slowest_cycle_time=t_max)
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


def _check_option(value: float | None, name: str) -> float | None:
    """A positive finite option as float, or None."""
    if value is None:
        return None
    try:
        x = float(value)
    except (TypeError, ValueError) as e:
        raise InvalidInput(name, "a positive number or None", repr(value)) from e
    if not math.isfinite(x) or x <= 0:
        raise InvalidInput(name, "a positive finite number or None", repr(value))
    return x


def solve(
    problem: Problem,
    *,
    speed: float | None = None,
    ramp: Literal["trapezoid", "scurve"] = "trapezoid",
    acceleration: float | None = None,
    jerk: float | None = None,
) -> Solution:
    """The controller's default time law: constant TCP speed with ramps, limit-capped.

    Args:
        problem: the time-law problem (path dynamics, limits, boundary, cycle time).
        speed: programmed path (TCP) speed v [m/s]; default: chosen from the cycle time
            (fixed or maximal), or the fastest constant speed the limits allow (free).
        ramp: ``"trapezoid"`` (constant path acceleration) or ``"scurve"`` (path
            acceleration rising/falling linearly with path jerk J; see the module notes).
            Ignored for ``boundary="cyclic"`` (no ramps).
        acceleration: ramp path acceleration A [m/s²]; default: the largest the ramps
            allow, at most :data:`MAX_DEFAULT_ACCELERATION`.
        jerk: path jerk J [m/s³] of the s-curve; default A / :data:`DEFAULT_JERK_TIME`.
            Only with ``ramp="scurve"``.

    Returns:
        A solution with method ``"industrial"``: status ``feasible`` (verified), with
        ``info`` keys ``speed`` (programmed v [m/s]), ``speed_requested``, ``peak_speed``
        [m/s], ``ramp``, ``ramp_acceleration`` A [m/s²] (None for cyclic), ``ramp_jerk``
        J [m/s³] (s-curve), ``ramp_time`` and ``ramp_distance`` (nominal ramp from rest
        to v [s], [m]), ``slowdowns`` (list of (s_start, s_end) [m] where the law runs
        below the nominal one), ``slowdown_causes`` (one line per slowdown) and
        ``acceleration_limited`` ((s_start, s_end) [m] where the path acceleration was
        capped locally); ``infeasible`` when the cycle time cannot be met (the reason
        states the fastest achievable cycle time) or a limit is broken at any speed.

    Raises:
        InvalidInput: a non-positive option, an unknown ramp, or ``jerk`` with a
            trapezoid ramp.
    """
    t0 = perf_counter()
    if ramp not in ("trapezoid", "scurve"):
        raise InvalidInput("ramp", "'trapezoid' or 'scurve'", repr(ramp))
    v_req = _check_option(speed, "speed")
    a_req = _check_option(acceleration, "acceleration")
    j_req = _check_option(jerk, "jerk")
    if j_req is not None and ramp != "scurve":
        raise InvalidInput("jerk", "no jerk with ramp='trapezoid' (use ramp='scurve')",
                           repr(jerk))
    try:
        planner = _Planner(problem, ramp, j_req)
        v, acc, plan = _choose(planner, problem, v_req, a_req)
    except _Infeasible as e:
        return failed(METHOD, Status.INFEASIBLE, e.reason, solve_time=perf_counter() - t0,
                      **e.info)
    except _NotConverged:
        return failed(METHOD, Status.FAILED, "the local and global speed reductions did not "
                      "bring the law within the joint acceleration and torque limits",
                      solve_time=perf_counter() - t0)
    info = _info(planner, v, v_req, acc, plan, ramp)
    reason = _reason(planner, v, acc, plan)
    return evaluate(problem, Profile(planner.s, plan.b), METHOD, Status.FEASIBLE,
                    solve_time=perf_counter() - t0, reason=reason, **info)


def _choose(planner: _Planner, problem: Problem, v_req: float | None,
            a_req: float | None) -> tuple[float, float, _Plan]:
    """Programmed speed, ramp acceleration and the settled law."""
    ct = problem.cycle_time
    length = problem.path.length
    if not planner.rest:
        return _choose_cyclic(planner, problem, v_req)
    target: float | None = None
    if ct.kind == "fixed":
        target = ct.value
    elif ct.kind == "max":
        assert ct.value is not None
        if v_req is not None:
            acc = a_req if a_req is not None else planner.default_acceleration(v_req)
            plan, acc = planner.settle(v_req, acc)
            if Profile(planner.s, plan.b).cycle_time <= ct.value * (1 + 1e-9):
                return v_req, acc, plan
        target = ct.value
    if target is None:
        v = v_req if v_req is not None else planner.constant_speed()
        acc = a_req if a_req is not None else planner.default_acceleration(v)
        plan, acc = planner.settle(v, acc)
        return v, acc, plan
    # Cycle time to meet: bisection on the speed at a fixed ramp acceleration, then
    # tighten and repeat until the law at that speed needs no further correction
    # (corrections only ever tighten). With the default acceleration A(v), which falls
    # as v rises, starting below the answer (v = L/T) makes the speeds increase
    # monotonically to the smallest root of T(v, A(v)) = target, or shows there is none.
    v = min(length / target, planner.top_speed())
    for _ in range(_LOCAL_ROUNDS):
        acc = a_req if a_req is not None else planner.default_acceleration(v)
        try:
            v = planner.speed_for(target, acc)
        except _Infeasible as e:
            if a_req is not None or "fastest_cycle_time" not in e.info:
                raise
            t_min = _fastest_default(planner)
            if t_min <= target:  # A(v) not monotone after all: no root found from below
                raise _Infeasible(f"no programmed speed found that gives the cycle time "
                                  f"{target:.6g} s (fastest achievable {t_min:.6g} s)",
                                  fastest_cycle_time=t_min) from None
            raise _Infeasible(
                f"cycle time {target:.6g} s is impossible for the industrial time law under "
                f"the joint limits: the fastest achievable cycle time is {t_min:.6g} s",
                fastest_cycle_time=t_min) from None
        plan = planner.build(v, acc)
        if planner.correct(plan):
            continue
        if a_req is None and planner.default_acceleration(v) < acc * (1 - 1e-9):
            continue
        t = Profile(planner.s, plan.b).cycle_time
        if abs(t - target) > 1e-8 * target:
            raise _Infeasible(f"no programmed speed gives the cycle time {target:.6g} s "
                              f"(closest {t:.6g} s)")
        return v, acc, plan
    raise _NotConverged()


def _fastest_default(planner: _Planner) -> float:
    """Shortest cycle time over programmed speeds with the default ramp acceleration [s].

    Minimises φ(v) = T(v, A(v)) by golden-section search on log v (φ is unimodal when
    A(v) falls with v: L/v falls, the ramp time v/A(v) rises).
    """
    def phi(v: float) -> float:
        return planner.cycle_time(v, planner.default_acceleration(v))

    hi = math.log(planner.top_speed())
    lo = hi - math.log(100.0)
    r = (math.sqrt(5.0) - 1) / 2
    x1, x2 = hi - r * (hi - lo), lo + r * (hi - lo)
    f1, f2 = phi(math.exp(x1)), phi(math.exp(x2))
    for _ in range(30):
        if f1 <= f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - r * (hi - lo)
            f1 = phi(math.exp(x1))
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + r * (hi - lo)
            f2 = phi(math.exp(x2))
    return min(f1, f2, phi(planner.top_speed()))


def _choose_cyclic(planner: _Planner, problem: Problem,
                   v_req: float | None) -> tuple[float, float, _Plan]:
    """Steady circling: b constant, the speed reduced globally to the lowest cap."""
    ct = problem.cycle_time
    length = problem.path.length
    v_cap = planner.constant_speed()
    if ct.kind == "free":
        v = v_req if v_req is not None else v_cap
    else:
        assert ct.value is not None
        v_t = length / ct.value
        v = v_t if ct.kind == "fixed" or v_req is None else max(v_req, v_t)
        if v_t > v_cap * (1 + 1e-12):
            t_min = length / v_cap
            raise _Infeasible(
                f"cycle time {ct.value:.6g} s is impossible for the industrial time law "
                f"under the joint limits: the fastest achievable cycle time is {t_min:.6g} s",
                fastest_cycle_time=t_min)
        if v_t < problem.min_speed:
            raise _Infeasible(
                f"cycle time {ct.value:.6g} s is too long at min_speed "
                f"{problem.min_speed:.4g} m/s: the slowest achievable cycle time is "
                f"{length / problem.min_speed:.6g} s")
        if ct.kind == "fixed":
            v = min(v, v_cap)
    return v, float("nan"), planner.build(v, 0.0)


def _info(planner: _Planner, v: float, v_req: float | None, acc: float, plan: _Plan,
          ramp: str) -> SolutionInfo:
    """The diagnostics of :func:`solve` (see its Returns)."""
    s, b = planner.s, plan.b
    nominal = planner.build(v, acc if planner.rest else 0.0, local=False, caps=False).b
    slow = b < nominal * (1 - 1e-6) - 1e-15
    slowdowns = _runs(slow, s)
    causes: list[str] = []
    reach = plan.tau * math.sqrt(float(b.max())) + float(np.max(planner.ds))
    for lo, hi in slowdowns:
        # The binding cap: one below the nominal law in the run, else (s-curve: the law is
        # kept below caps eroded over the averaging reach) one below v² near the run.
        run = np.flatnonzero((s >= lo) & (s <= hi))
        near = np.flatnonzero((s >= lo - reach) & (s <= hi + reach))
        cause = "path acceleration capped by joint acceleration/torque limits"
        for idx, ref in ((run, nominal[run]), (near, np.full(near.shape[0], v * v))):
            ratio = planner.cap[idx] / np.maximum(ref, 1e-300)
            if idx.shape[0] and ratio.min() < 1 - 1e-6:
                k = int(idx[np.argmin(ratio)])
                cause = f"{planner.cap_cause[k]} at s = {s[k]:.4g} m"
                break
        causes.append(cause)
    limited = np.concatenate([planner.up < acc * (1 - 1e-9), [False]]) | np.concatenate(
        [[False], planner.dn < acc * (1 - 1e-9)]) if planner.rest else np.zeros(planner.n,
                                                                             bool)
    info: SolutionInfo = {
        "speed": v,
        "speed_requested": v_req,
        "peak_speed": float(np.sqrt(b.max())),
        "ramp": ramp if planner.rest else "none",
        "ramp_acceleration": acc if planner.rest else None,
        "ramp_jerk": planner.jerk_for(acc) if planner.rest and planner.scurve else None,
        "slowdowns": slowdowns,
        "slowdown_causes": causes,
        "acceleration_limited": _runs(limited, s),
    }
    if planner.rest:
        tau = plan.tau if planner.scurve else 0.0
        info["ramp_time"] = v / acc + tau
        info["ramp_distance"] = 0.5 * v * (v / acc + tau)
    else:
        info["ramp_time"] = 0.0
        info["ramp_distance"] = 0.0
    return info


def _reason(planner: _Planner, v: float, acc: float, plan: _Plan) -> str:
    """Why the programmed speed is nowhere reached, or "" when it is."""
    peak = math.sqrt(float(plan.b.max()))
    if peak >= v * (1 - 1e-6):
        return ""
    nominal = planner.build(v, acc if planner.rest else 0.0, local=False, caps=False).b
    top = math.sqrt(float(nominal.max()))
    if peak >= top * (1 - 1e-6):
        return (f"programmed speed {v:.4g} m/s is not reached anywhere: the path is too short "
                f"for ramps of {acc:.4g} m/s² (peak {peak:.4g} m/s)")
    return (f"programmed speed {v:.4g} m/s is not reached anywhere on the path: the joint "
            f"limits hold the path speed to at most {peak:.4g} m/s")
