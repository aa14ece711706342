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
(0.1 s to build up the acceleration), with jerk limits at most what they allow.

The planner for one speed and ramp acceleration (steps 1–4) is
:mod:`joulepath.timelaw.methods._industrial_planner`; this module picks the speed and ramp and
returns the :class:`~joulepath.timelaw.solution.Solution`.

Joint jerk limits (``Problem.jerk_max``, issue 17): the default ramp is then the
s-curve, with its path jerk at most min_j J_j / max|q'_j| (what the limits allow through
q' s⃛); the static caps include the sampled jerk at constant speed (q'' ṡ² changing over
one sample's travel: q''' ṡ³, or ṡ² Δq'' / Δt_c at a curvature step); the ramps from and
to rest are built on the grid so that no sample window sees an acceleration step beyond
J Δt_c (the step from rest included, no step in the last, shorter, sample window); and
the law is re-sampled at the controller rate, the trapezoid's acceleration capped (or
the speed cap lowered) where a window still exceeds a limit. docs/industrial_and_tracking.md
has the details and numbers.

Not modelled: zone blending and the controller's own path interpolation. Slow zones of
the cyclic law are not local (b is constant by definition of steady circling).
"""

from __future__ import annotations

import math
from time import perf_counter
from typing import Literal

import numpy as np

from joulepath.errors import InvalidInput, InvalidValue
from joulepath.profile import Profile
from joulepath.timelaw.methods._industrial_planner import (
    DEFAULT_JERK_TIME,
    INTERIOR,
    LIMIT_MARGIN,
    LOCAL_ROUNDS,
    MAX_DEFAULT_ACCELERATION,
    NotConverged,
    Plan,
    PlanInfeasible,
    Planner,
    runs,
)
from joulepath.timelaw.problem import Problem
from joulepath.timelaw.solution import Solution, SolutionInfo, Status, evaluate, failed
from joulepath.trajectory import MAX_SAMPLES

METHOD = "industrial"

__all__ = [
    "DEFAULT_JERK_TIME", "INTERIOR", "LIMIT_MARGIN", "MAX_DEFAULT_ACCELERATION", "METHOD", "solve",
]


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
    ramp: Literal["trapezoid", "scurve"] | None = None,
    acceleration: float | None = None,
    jerk: float | None = None,
) -> Solution:
    """The controller's default time law: constant TCP speed with ramps, limit-capped.

    Args:
        problem: the time-law problem (path dynamics, limits, boundary, cycle time).
        speed: programmed path (TCP) speed v [m/s]; default: chosen from the cycle time
            (fixed or maximal), or the fastest constant speed the limits allow (free).
        ramp: ``"trapezoid"`` (constant path acceleration) or ``"scurve"`` (path
            acceleration rising/falling linearly with path jerk J; see the module notes);
            default (None) ``"scurve"`` when the problem has jerk limits, else
            ``"trapezoid"``. Ignored for ``boundary="cyclic"`` (no ramps).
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
    if ramp is None:
        ramp = "scurve" if problem.jerk_max is not None else "trapezoid"
    if ramp not in ("trapezoid", "scurve"):
        raise InvalidInput("ramp", "'trapezoid' or 'scurve'", repr(ramp))
    v_req = _check_option(speed, "speed")
    a_req = _check_option(acceleration, "acceleration")
    j_req = _check_option(jerk, "jerk")
    _check_slowest(problem, v_req)
    _check_band(problem, v_req)
    if j_req is not None and ramp != "scurve":
        raise InvalidInput("jerk", "no jerk with ramp='trapezoid' (use ramp='scurve')",
                           repr(jerk))
    try:
        planner = Planner(problem, ramp, j_req)
        v, acc, plan = _choose(planner, problem, v_req, a_req)
    except PlanInfeasible as e:
        return failed(METHOD, Status.INFEASIBLE, e.reason, solve_time=perf_counter() - t0,
                      **e.info)
    except NotConverged as e:
        limits = "jerk, acceleration and torque" if planner.jerk_lim is not None else (
            "acceleration and torque")
        why = f": {e.reason}" if e.reason else ""
        return failed(METHOD, Status.FAILED, "the local and global speed reductions did not "
                      f"bring the law within the joint {limits} limits{why}",
                      solve_time=perf_counter() - t0)
    info = _info(planner, v, v_req, acc, plan, ramp)
    reason = _reason(planner, v, acc, plan)
    if v_req is not None and v_req < problem.min_speed:
        lifted = (f"programmed speed {v_req:.4g} m/s is below the path's min_speed "
                  f"{problem.min_speed:.4g} m/s: the law runs at min_speed instead")
        reason = f"{lifted}; {reason}" if reason else lifted
    return evaluate(problem, Profile(planner.s, plan.b), METHOD, Status.FEASIBLE,
                    solve_time=perf_counter() - t0, reason=reason, **info)


def _check_slowest(problem: Problem, v: float | None) -> None:
    """Refuse a programmed speed too slow for a trajectory to sample.

    At it one pass takes more controller samples than a trajectory may have
    (:data:`joulepath.trajectory.MAX_SAMPLES`): such a law could not be verified or
    exported (and below ~1e-9 m/s its b underflows to standstill): the speed is named
    instead of the profile's symptom.

    Raises:
        InvalidInput: ``v`` (or the path's min_speed, where the law runs instead of a
            slower ``v``) below L / (MAX_SAMPLES Δt_c).
    """
    if v is None:
        return
    slowest = problem.path.length / (MAX_SAMPLES * problem.robot.sample_time)
    if max(v, problem.min_speed) < slowest:
        raise InvalidInput(
            "speed", f"at least {slowest:.4g} m/s on this {problem.path.length:.4g} m path "
            f"(slower, one pass takes more than {MAX_SAMPLES:.0e} controller samples of "
            f"{problem.robot.sample_time * 1e3:g} ms)", f"{v:.4g} m/s")


def _check_band(problem: Problem, v: float | None) -> None:
    """Refuse a programmed speed outside the path's process speed band.

    Raises:
        InvalidValue: the nominal speed is below the band's minimum or above its maximum
            somewhere (the message names the band's source and the arc length).
    """
    box = problem.path_box
    if v is None or box is None or not box.has_band:
        return
    low = box.band_min > v * (1 + 1e-12)
    high = box.band_max < v * (1 - 1e-12)
    bad = low | high
    if bad.any():
        k = int(np.argmax(bad))
        where = box.labels[k] if box.labels else "path"
        raise InvalidValue("industrial.speed", f"the programmed speed {v:.4g} m/s is outside "
                           f"the process speed band [{box.band_min[k]:.4g}, "
                           f"{box.band_max[k]:.4g}] m/s of the {where} at s = "
                           f"{problem.s[k]:.4g} m; program a speed inside the band")


def _choose(planner: Planner, problem: Problem, v_req: float | None,
            a_req: float | None) -> tuple[float, float, Plan]:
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
    last: Plan | None = None
    for _ in range(LOCAL_ROUNDS):
        acc = a_req if a_req is not None else planner.default_acceleration(v)
        try:
            v = planner.speed_for(target, acc)
        except PlanInfeasible as e:
            if a_req is not None or "fastest_cycle_time" not in e.info:
                raise
            t_min = _fastest_default(planner)
            if t_min <= target:  # A(v) not monotone after all: no root found from below
                raise PlanInfeasible(f"no programmed speed found that gives the cycle time "
                                  f"{target:.6g} s (fastest achievable {t_min:.6g} s)",
                                  fastest_cycle_time=t_min) from None
            raise PlanInfeasible(
                f"cycle time {target:.6g} s is impossible for the industrial time law under "
                f"the joint limits: the fastest achievable cycle time is {t_min:.6g} s "
                f"({planner.binding_note()})", fastest_cycle_time=t_min) from None
        plan = planner.build(v, acc)
        last = plan
        if planner.correct(plan):
            continue
        if a_req is None and planner.default_acceleration(v) < acc * (1 - 1e-9):
            continue
        t = Profile(planner.s, plan.b).cycle_time
        if abs(t - target) > 1e-8 * target:
            raise PlanInfeasible(f"no programmed speed gives the cycle time {target:.6g} s "
                              f"(closest {t:.6g} s)")
        return v, acc, plan
    raise NotConverged(planner.describe(last) if last is not None else "")


def _fastest_default(planner: Planner) -> float:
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


def _choose_cyclic(planner: Planner, problem: Problem,
                   v_req: float | None) -> tuple[float, float, Plan]:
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
            k = int(np.argmin(planner.cap))
            raise PlanInfeasible(
                f"cycle time {ct.value:.6g} s is impossible for the industrial time law "
                f"under the joint limits: the fastest achievable cycle time is {t_min:.6g} s "
                f"(steady circling at {v_cap:.4g} m/s, held by the {planner.cap_cause[k]} at "
                f"s = {planner.s[k]:.4g} m)", fastest_cycle_time=t_min)
        if v_t < problem.min_speed:
            raise PlanInfeasible(
                f"cycle time {ct.value:.6g} s is too long at min_speed "
                f"{problem.min_speed:.4g} m/s: the slowest achievable cycle time is "
                f"{length / problem.min_speed:.6g} s")
        if ct.kind == "fixed":
            v = min(v, v_cap)
    return v, float("nan"), planner.build(v, 0.0)


def _info(planner: Planner, v: float, v_req: float | None, acc: float, plan: Plan,
          ramp: str) -> SolutionInfo:
    """The diagnostics of :func:`solve` (see its Returns)."""
    s, b = planner.s, plan.b
    nominal = planner.build(v, acc if planner.rest else 0.0, local=False, caps=False).b
    slow = b < nominal * (1 - 1e-6) - 1e-15
    slowdowns = runs(slow, s)
    causes: list[str] = []
    reach = plan.tau * math.sqrt(float(b.max())) + float(planner.ds.max())
    for lo, hi in slowdowns:
        # The binding cap: one below the nominal law in the run, else (s-curve: the law is
        # kept below caps eroded over the averaging reach) one below v² near the run.
        run = np.flatnonzero((s >= lo) & (s <= hi))
        near = np.flatnonzero((s >= lo - reach) & (s <= hi + reach))
        cause = "path acceleration capped by joint acceleration/torque limits"
        ks = np.clip(run, 0, planner.n - 2)
        soft = ks[planner.jerk_soft[ks]]
        if soft.shape[0]:
            joint = planner.robot.joint_names[int(planner.jerk_joint[soft[0]])]
            cause = f"path acceleration softened for the jerk limit of '{joint}'"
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
        "acceleration_limited": runs(limited, s),
    }
    if planner.rest:
        tau = plan.tau if planner.scurve else 0.0
        info["ramp_time"] = v / acc + tau
        info["ramp_distance"] = 0.5 * v * (v / acc + tau)
    else:
        info["ramp_time"] = 0.0
        info["ramp_distance"] = 0.0
    return info


def _reason(planner: Planner, v: float, acc: float, plan: Plan) -> str:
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
