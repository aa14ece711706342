"""What the two time-optimal methods share: stage rows, friction envelope, reports.

The toppra wrapper (:mod:`joulepath.timelaw.methods.time_optimal`) and our own TOPP-RA pass
(:mod:`joulepath.timelaw.methods.topp`) both impose the velocity and acceleration limits inside
every interval (:func:`interior_rows`), take the envelope of friction where it jumps
inside an interval (:func:`friction_envelope`), check exact interval-end torques
(:func:`torque_excess`), report the active limits (:func:`active_constraints`), explain
an infeasible problem (:func:`diagnose_infeasible`) and find the largest cyclic end
speed (:func:`cyclic_speed_from_sets`, bisection in :func:`cyclic_speed` as a fallback).
Both import this module; neither imports the other.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from joulepath.friction.at_rest import path_friction
from joulepath.profile import Profile
from joulepath.timelaw.problem import Problem
from joulepath.timelaw.solvers._path_friction import friction_of

#: Relative distance to a bound within which a constraint counts as active.
ACTIVE_TOL = 1e-6


#: Interior points of every interval (fractions of it) where the time-optimal methods
#: also impose the velocity and acceleration limits. Between two nodes the executed
#: trajectory follows the path's C² quintic Hermite interpolant, on which
#: q̈ = q'(s) a + q''(s) b(s) varies although a is constant and b linear; on a coarse grid
#: (or where the joint path turns sharply) limits held only at the nodes are broken in
#: between (by 0.6 % on a circle at 40 points, by 370 % on a 37-point spline near the
#: wrist singularity).
INTERIOR = np.arange(1, 8) / 8.0
#: Points per interval of the dense check that places further interior rows.
DENSE = 64
#: Run the dense check's arithmetic in the memory order of the interpolant's tables
#: (True) or on their (N − 1, M, dof) views (False, before; the same numbers, bit for bit).
DENSE_NATIVE_ORDER = True
#: Dense-check excess [fraction of the limit] that triggers another round with a row at
#: the worst point of every interval (verify allows 1e-6 at nodes, 5e-3 between).
REFINE_TOL = 1e-6
#: Rounds of interior rows at most (each adds one row per interval and limit).
MAX_REFINE = 4


def _interior(problem: Problem, sigma: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """q', q'' at s_k + σ Δs_k, (S, M, dof) each, with σ (S, M) and 0.5/Δs (S, 1, 1)."""
    ds = np.diff(problem.s)
    dq, ddq = problem.path.inside(sigma)
    sg = np.broadcast_to(sigma, dq.shape[:2])
    return dq, ddq, sg, (0.5 / ds)[:, None, None]


def interior_rows(problem: Problem, sigma: np.ndarray = INTERIOR
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Velocity and acceleration limits inside every interval as stage rows.

    At s = s_k + σ Δs_k with a = (b_{k+1} − b_k)/(2Δs_k) and
    b(σ) = (1 − σ) b_k + σ b_{k+1}: |q'(s) a + q''(s) b(σ)| ≤ q̈_max and
    q'(s)² b(σ) ≤ v_max², with q', q'' of the interpolant the trajectory follows
    (:meth:`~joulepath.joint_path.JointPath.interpolate`).

    Args:
        problem: the problem.
        sigma: fractions of the interval, (M,) for all intervals or (N − 1, M).

    Returns:
        (P, Q, lo, hi), each (N − 1, R): lo ≤ P b_k + Q b_{k+1} ≤ hi for interval k,
        R = 2 M dof (acceleration rows, then velocity rows; infinite limits give ±inf).
    """
    dq, ddq, sg, inv = _interior(problem, sigma)
    sg = sg[:, :, None]
    acc = np.broadcast_to(problem.joint_limits.qdd_max, dq.shape)
    vel = np.broadcast_to(problem.velocity_bounds() ** 2, dq.shape)
    flat = (dq.shape[0], dq.shape[1] * dq.shape[2])
    p = np.hstack([(-dq * inv + (1.0 - sg) * ddq).reshape(flat),
                   ((1.0 - sg) * dq**2).reshape(flat)])
    q = np.hstack([(dq * inv + sg * ddq).reshape(flat), (sg * dq**2).reshape(flat)])
    lo = np.hstack([-acc.reshape(flat), np.full(flat, -np.inf)])
    hi = np.hstack([acc.reshape(flat), vel.reshape(flat)])
    return p, q, lo, hi


def interior_worst(problem: Problem, profile: Profile,
                   m: int = DENSE) -> tuple[np.ndarray, float]:
    """Where a profile comes closest to its velocity/acceleration limits inside intervals.

    Returns:
        σ of the largest utilisation per interval (of m interior points), (N − 1,), and
        the largest utilisation (|q̇| / v_max or |q̈| / q̈_max) over all of them.
    """
    sigma = np.arange(1, m) / m
    dq, ddq, sg, _ = _interior(problem, sigma)
    if not DENSE_NATIVE_ORDER:
        b = (1.0 - sg) * profile.b[:-1, None] + sg * profile.b[1:, None]
        qdd = dq * profile.a[:, None, None] + ddq * b[:, :, None]
        qd = dq * np.sqrt(np.maximum(b, 0.0))[:, :, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.maximum(np.abs(qdd) / problem.joint_limits.qdd_max,
                           np.abs(qd) / problem.velocity_bounds())
        u = np.nan_to_num(np.max(u, axis=2), nan=0.0)
        k = np.argmax(u, axis=1)
        return sg[np.arange(sg.shape[0]), k], float(u.max())
    # The interpolant's tables are (N − 1, M, dof) views of (M, N − 1, dof) arrays
    # (:func:`joulepath._hermite.quintic_hermite_inside`): the arithmetic runs in that
    # memory order (3× faster at N = 1000, M = 63 than on the strided views).
    dq_t, ddq_t = np.transpose(dq, (1, 0, 2)), np.transpose(ddq, (1, 0, 2))
    sg_t = sigma[:, None]
    b = (1.0 - sg_t) * profile.b[None, :-1] + sg_t * profile.b[None, 1:]   # (M, N − 1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        qdd = dq_t * profile.a[None, :, None] + ddq_t * b[:, :, None]
        qd = dq_t * np.sqrt(np.maximum(b, 0.0))[:, :, None]
        u = np.maximum(np.abs(qdd) / problem.joint_limits.qdd_max,
                       np.abs(qd) / problem.velocity_bounds())
    u = np.nan_to_num(np.max(u, axis=2), nan=0.0).T                         # (N − 1, M)
    k = np.argmax(u, axis=1)
    return sg[np.arange(sg.shape[0]), k], float(u.max())


def refine_interior(problem: Problem, sigma: np.ndarray,
                    profile: Profile) -> np.ndarray | None:
    """σ with one more point per interval (its worst), or None if none is needed.

    None when the profile keeps the limits inside every interval (to :data:`REFINE_TOL`).
    """
    worst, u = interior_worst(problem, profile)
    if u <= 1.0 + REFINE_TOL:
        return None
    sigma = np.broadcast_to(sigma, (worst.shape[0], np.shape(sigma)[-1]))
    return np.hstack([sigma, worst[:, None]])


def static_friction(problem: Problem) -> np.ndarray:
    """Friction at standstill from the moving side (direction of q'), (N, dof) [N·m].

    This is what the drive must overcome to start or keep creeping along the path, and
    the convention of the independent check (:mod:`joulepath.timelaw.verify`).
    """
    return friction_of(problem.dynamics).static  # computed once per problem


def b_caps(problem: Problem) -> np.ndarray:
    """``problem.b_max_velocity()`` (N,) [m²/s²], quiet about overflow where q' ≈ 0 (inf)."""
    with np.errstate(over="ignore"):
        return problem.b_max_velocity()


def node_friction(problem: Problem, b: np.ndarray) -> np.ndarray:
    """Exact friction torque at every node, (N, dof); the moving-side limit where b = 0."""
    return friction_of(problem.dynamics).at_nodes(np.sqrt(np.maximum(b, 0.0)))


def interval_end_torques(problem: Problem, profile: Profile) -> tuple[np.ndarray, np.ndarray]:
    """Exact torques at the start and end of every interval, with that interval's a.

    Rigid-body part m a + c b + g from the path dynamics, friction from the robot's full
    friction law at q'√b (moving-side limit at b = 0).

    Returns:
        (τ at s_k with a_k, τ at s_{k+1} with a_k), each (N−1, dof) [N·m].
    """
    dyn = problem.dynamics
    b = profile.b
    rigid_b = dyn.c * b[:, None] + dyn.g + node_friction(problem, b)
    a = profile.a[:, None]
    return dyn.m[:-1] * a + rigid_b[:-1], dyn.m[1:] * a + rigid_b[1:]


def friction_envelope(problem: Problem, p: np.ndarray, s: np.ndarray, phi_at: np.ndarray,
                      rest_start: bool, rest_end: bool) -> tuple[np.ndarray, ...]:
    r"""Friction to use above and below at each node, from a linear model φ ≈ p + s b.

    At most nodes friction is φ itself. Where the motion makes friction jump between
    two nodes, the torque limit must hold for every friction value of the interval, not
    only for the two node values, or the trajectory between the nodes breaks it:

    * where q'_j changes sign between two nodes (joint j reverses), both nodes take
      τ_rigid + |φ| ≤ τ_max and τ_rigid − |φ| ≥ −τ_max, with |φ| at least the
      breakaway level (Stribeck friction peaks at standstill);
    * at a rest-to-rest end (b = 0) the limit must hold with the moving-side friction,
      with none (the robot at standstill) and with the friction of the neighbouring
      node (viscous friction grows like √b, fastest right at rest, so inside the first
      and last interval it is well above the linear interpolation of its end values).

    Args:
        problem: the problem.
        p: friction model p + s b at each node and joint: intercept, (N, dof) [N·m].
        s: its slope, (N, dof) [N·m/(m²/s²)].
        phi_at: friction at the linearisation point, (N, dof) [N·m] (the breakaway
            deficit is taken there).
        rest_start: the first node is at rest.
        rest_end: the last node is at rest.

    Returns:
        (p_up, s_up, p_lo, s_lo), each (N, dof): friction p_up + s_up b on the upper
        limit and p_lo + s_lo b on the lower one.
    """
    dq = problem.path.dq
    sgn = np.sign(dq)
    n = dq.shape[0]
    cross = np.zeros(dq.shape, dtype=bool)
    flips = sgn[:-1] != sgn[1:]
    cross[:-1] |= flips
    cross[1:] |= flips
    rest = np.zeros(dq.shape, dtype=bool)
    if rest_start:
        rest[0] = True
    if rest_end:
        rest[n - 1] = True
    rest &= ~cross
    level = friction_of(problem.dynamics).level
    deficit = np.where(cross, np.maximum(level - np.abs(phi_at), 0.0), 0.0)
    # Reversals: |φ| + deficit above, −|φ| − deficit below.
    c_up = np.where(cross, sgn, 1.0)
    c_lo = np.where(cross, -sgn, 1.0)
    p_up, s_up = c_up * p + deficit, c_up * s
    p_lo, s_lo = c_lo * p - deficit, c_lo * s
    # Rest ends (b = 0 there, so constants): every friction value of the end interval.
    for k, nb in ((0, 1), (n - 1, n - 2)):
        at_rest = rest[k]
        if np.any(at_rest):
            values = np.stack([p[k], np.zeros_like(p[k]), phi_at[nb]])
            p_up[k] = np.where(at_rest, values.max(axis=0), p_up[k])
            p_lo[k] = np.where(at_rest, values.min(axis=0), p_lo[k])
            s_up[k] = np.where(at_rest, 0.0, s_up[k])
            s_lo[k] = np.where(at_rest, 0.0, s_lo[k])
    return p_up, s_up, p_lo, s_lo


def torque_excess(problem: Problem, profile: Profile, tau_lo: np.ndarray | None = None,
                  tau_hi: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """How far the exact torque leaves the limits at each node, (N, dof) each [N·m].

    Both intervals meeting at a node count, each with its own acceleration; friction is
    the exact law with the envelope of :func:`friction_envelope` (reversals, rest ends).

    Args:
        problem: the problem.
        profile: a profile on its grid.
        tau_lo: lower limits (dof,) [N·m]; default −τ_max.
        tau_hi: upper limits (dof,) [N·m]; default τ_max.

    Returns:
        (excess above the upper limit, excess below the lower limit); ≤ 0 where met.
    """
    dyn = problem.dynamics
    b = profile.b
    tau_max = problem.joint_limits.tau_max
    hi = tau_max if tau_hi is None else tau_hi
    lo = -tau_max if tau_lo is None else tau_lo
    phi = node_friction(problem, b)
    p_up, _, p_lo, _ = friction_envelope(problem, phi, np.zeros_like(phi), phi,
                                         bool(b[0] <= 0), bool(b[-1] <= 0))
    rigid_b = dyn.c * b[:, None] + dyn.g
    a = profile.a[:, None]
    start = dyn.m[:-1] * a + rigid_b[:-1]
    end = dyn.m[1:] * a + rigid_b[1:]
    upper = np.full(phi.shape, -np.inf)
    lower = upper.copy()
    upper[:-1] = start + p_up[:-1] - hi
    upper[1:] = np.maximum(upper[1:], end + p_up[1:] - hi)
    lower[:-1] = lo - (start + p_lo[:-1])
    lower[1:] = np.maximum(lower[1:], lo - (end + p_lo[1:]))
    return upper, lower


def utilisation(problem: Problem, profile: Profile,
                tau_max: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """|value| / limit at every node, worst of the two intervals meeting there.

    Args:
        problem: the problem (limits, path, dynamics).
        profile: a profile on its grid.
        tau_max: torque limits to compare with (default the problem's), (dof,).

    Returns:
        ``{"velocity", "acceleration", "torque"}`` → (N, dof) arrays.
    """
    lim = problem.joint_limits
    jp = problem.path
    b = profile.b
    a = profile.a
    with np.errstate(divide="ignore", invalid="ignore"):
        vel = np.abs(jp.dq) * np.sqrt(b)[:, None] / problem.velocity_bounds()
    acc = np.zeros_like(vel)
    acc[:-1] = np.abs(jp.dq[:-1] * a[:, None] + jp.ddq[:-1] * b[:-1, None])
    acc[1:] = np.maximum(acc[1:], np.abs(jp.dq[1:] * a[:, None] + jp.ddq[1:] * b[1:, None]))
    tau_r, tau_l = interval_end_torques(problem, profile)
    tau = np.zeros_like(vel)
    tau[:-1] = np.abs(tau_r)
    tau[1:] = np.maximum(tau[1:], np.abs(tau_l))
    t_lim = lim.tau_max if tau_max is None else tau_max
    with np.errstate(divide="ignore", invalid="ignore"):
        return {"velocity": np.nan_to_num(vel), "acceleration": acc / lim.qdd_max,
                "torque": tau / t_lim}


def active_constraints(problem: Problem, profile: Profile, *, tol: float = ACTIVE_TOL,
                       tau_max: np.ndarray | None = None) -> list[tuple[float, float, str, str]]:
    """Where the profile rides on a limit.

    A constraint is active at a node when |value| ≥ (1 − tol) · limit there (with either
    adjacent interval's acceleration). Consecutive active nodes form one run.

    Args:
        problem: the problem.
        profile: a profile on its grid.
        tol: relative distance to the bound that counts as active.
        tau_max: torque limits to compare with (default the problem's), (dof,).

    Returns:
        Runs (s_from [m], s_to [m], joint name, kind), kind ``"velocity"``,
        ``"acceleration"``, ``"torque"`` or, with joint name ``""``, ``"min_speed"``,
        ``"speed_cap"`` (the path box's cap on b: band top, v_tcp, v_ori),
        ``"speed_floor"`` (the band's minimum) and ``"tcp_acceleration"``, ordered by
        kind, joint and s.
    """
    s = profile.s
    names = problem.robot.joint_names
    runs: list[tuple[float, float, str, str]] = []
    masks: list[tuple[str, str, np.ndarray]] = []
    for kind, u in utilisation(problem, profile, tau_max).items():
        for j, name in enumerate(names):
            masks.append((kind, name, u[:, j] >= 1.0 - tol))
    if problem.min_speed > 0:
        inner = np.ones(profile.n, dtype=bool)
        if problem.boundary == "rest":
            inner[[0, -1]] = False
        masks.append(("min_speed", "", inner & (profile.sd <= problem.min_speed * (1 + tol))))
    box = problem.path_box
    if box is not None:  # the path box: band/Cartesian caps on b, its floor, |s̈| ≤ A
        b = profile.b
        finite = np.isfinite(box.b_hi)
        masks.append(("speed_cap", "", finite & (b >= np.where(finite, box.b_hi, 0.0)
                                                  * (1 - 2 * tol))))
        inner = np.ones(profile.n, dtype=bool)
        if problem.boundary == "rest":
            inner[[0, -1]] = False
        raised = box.b_lo > problem.min_speed**2
        masks.append(("speed_floor", "", inner & raised & (b <= box.b_lo * (1 + 2 * tol))))
        if np.isfinite(box.a_max):
            acc = np.zeros(profile.n, dtype=bool)
            on = np.abs(profile.a) >= box.a_max * (1 - tol)
            acc[:-1] |= on
            acc[1:] |= on
            masks.append(("tcp_acceleration", "", acc))
    for kind, name, mask in masks:
        if not np.any(mask):
            continue
        edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
        for i0, i1 in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1,
                          strict=True):
            runs.append((float(s[i0]), float(s[i1]), name, kind))
    return runs


def _span(s: np.ndarray, mask: np.ndarray) -> str:
    idx = np.flatnonzero(mask)
    lo, hi = float(s[idx[0]]), float(s[idx[-1]])
    return f"s = {lo:.4g} m" if idx.size == 1 else f"s in [{lo:.4g}, {hi:.4g}] m"


def diagnose_infeasible(problem: Problem, reason: str,
                        fastest: Callable[[Problem], Profile | None] | None = None) -> str:
    """Say why no time law exists, naming the limit, the joint and where along s.

    Checks first what no path speed can fix: the torque needed to hold the robot at
    standstill on the path (gravity plus breakaway friction, b = 0, a = 0) against the
    torque limits, and ``min_speed`` against the velocity limits and the first and last
    interval. Then, with ``min_speed`` set, where the fastest profile without it is
    slower than δ (the time-optimal profile is the fastest at every point, so no time
    law can be faster there).

    Args:
        problem: the problem.
        reason: what the solver reported (used when no other cause is found).
        fastest: the time-optimal profile of a problem, or None (for the δ check).
    """
    s = problem.s
    hold = problem.dynamics.g + static_friction(problem)
    tau_max = problem.joint_limits.tau_max
    over = np.abs(hold) > tau_max
    if np.any(over):
        j = int(np.argmax(np.max(np.abs(hold) / tau_max, axis=0)))
        worst = float(np.max(np.abs(hold[:, j])))
        return (f"torque limit of '{problem.robot.joint_names[j]}' ({tau_max[j]:.4g} N·m) is "
                f"below the torque that holds the robot on the path (gravity + friction, "
                f"up to {worst:.4g} N·m) at {_span(s, over[:, j])}")
    if problem.min_speed > 0:
        slow = np.sqrt(b_caps(problem)) < problem.min_speed
        if problem.boundary == "rest":
            slow[[0, -1]] = False
        if np.any(slow):
            return (f"min_speed {problem.min_speed:.4g} m/s exceeds what the joint velocity "
                    f"limits allow at {_span(s, slow)}")
        if problem.boundary == "rest":
            why = _rest_end_speed_jump(problem)
            if why:
                return why
        free = fastest(problem.with_(min_speed=0.0)) if fastest is not None else None
        if free is not None:
            inner = np.ones(problem.path.n, dtype=bool)
            if problem.boundary == "rest":
                inner[[0, -1]] = False
            slow = inner & (free.sd < problem.min_speed)
            if np.any(slow):
                return (f"min_speed {problem.min_speed:.4g} m/s is above the fastest possible "
                        f"path speed (down to {float(np.min(free.sd[slow])):.4g} m/s) at "
                        f"{_span(s, slow)}")
    return f"no time law meets the limits: {reason}"


def _rest_end_speed_jump(problem: Problem) -> str:
    """Why ``min_speed`` cannot be reached within the first or last interval, or ""."""
    jp = problem.path
    lim = problem.joint_limits
    dyn = problem.dynamics
    d2 = problem.min_speed**2
    n = jp.n
    names = problem.robot.joint_names
    for k0, b0, b1, where in ((0, 0.0, d2, "start"), (n - 2, d2, 0.0, "end")):
        a = (b1 - b0) / (2.0 * (jp.s[k0 + 1] - jp.s[k0]))
        for k, b in ((k0, b0), (k0 + 1, b1)):
            acc = np.abs(jp.dq[k] * a + jp.ddq[k] * b)
            fric = path_friction(problem.robot, jp.dq[k], jp.ddq[k], np.sqrt(b))
            tau = np.abs(dyn.m[k] * a + dyn.c[k] * b + dyn.g[k] + fric)
            for kind, val, limit in (("acceleration", acc, lim.qdd_max),
                                     ("torque", tau, lim.tau_max)):
                over = val > limit
                if np.any(over):
                    j = int(np.argmax(val / limit))
                    return (f"min_speed {problem.min_speed:.4g} m/s cannot be reached within "
                            f"the {where} interval of the rest-to-rest path (Δs = "
                            f"{jp.s[k0 + 1] - jp.s[k0]:.3g} m needs s̈ = {abs(a):.3g} m/s²): "
                            f"{kind} of '{names[j]}' at {100 * val[j] / limit[j]:.0f} % of its "
                            "limit")
    return ""


def cyclic_speed(feasible: Callable[[float], bool], b_top: float,
                 tol: float = 1e-10) -> float:
    """Largest common end speed² x in (0, b_top] with ``feasible(x)``, by bisection.

    Returns b_top when it is feasible, 0 when no x down to 1e-12 b_top is; else x to
    ``tol`` relative, from below.
    """
    if b_top <= 0:
        return 0.0
    if feasible(b_top):
        return b_top
    hi, lo = b_top, 0.0
    x = b_top
    for _ in range(12):  # a feasible x first: slow enough is feasible when anything is
        x *= 0.1
        if feasible(x):
            lo = x
            break
        hi = x
    if lo == 0.0:
        return 0.0
    while hi - lo > tol * hi:
        x = 0.5 * (lo + hi)
        if feasible(x):
            lo = x
        else:
            hi = x
    return lo


#: Fixed-point steps of :func:`cyclic_speed_from_sets` before it falls back to bisection.
FIXED_POINT_STEPS = 6
#: Search the cyclic end speed from the controllable sets (True) or by bisection on the
#: end nodes' cap alone (False: the first version, for comparison in bench/).
CYCLIC_FROM_SETS = True


def cyclic_speed_from_sets(start_top: Callable[[float, float], float | None],
                           feasible: Callable[[float], bool], b_top: float,
                           tol: float = 1e-10) -> float:
    """Largest common end speed² x in (0, b_top] with ``feasible(x)``, from one set each way.

    ``start_top(lo, hi)`` is the top of the controllable set at the first node, K_0, for
    the end speed² anywhere in [lo, hi] (None when K_0 is empty). A cyclic law with
    b_0 = b_N = x has x ∈ K_0({x}) ⊆ K_0([0, b_top]), so x₁ = min(b_top, top of
    K_0([0, b_top])) bounds every common speed from above: one backward pass. If x₁ is
    feasible it is the answer (exactly, no bisection tolerance); where the sets pinch at
    it and rounding fails the exact value, x₁ (1 − tol), x₁ (1 − 10 tol) or
    x₁ (1 − 100 tol) is (toppra at N = 4000: its controllable sets from exactly x₁
    cannot be computed, the bisection's answer was x₁ (1 − 5e-11)). Otherwise
    x_{k+1} = top of K_0({x_k}) (a decreasing sequence of upper bounds: with a lower end
    speed the start can be no faster, the sets' lattice property) for
    :data:`FIXED_POINT_STEPS` steps, then the bisection of :func:`cyclic_speed` on
    (0, x_k]. On a path longer than the braking distance K_0 does not depend on the end
    speed at all, and one backward pass plus one check replaces the ~37 of the
    bisection (6-DOF thesis circle, N = 1000).

    Args:
        start_top: top of K_0 [m²/s²] for end speeds² in [lo, hi].
        feasible: whether the common speed² x is feasible (controllable and the forward
            pass gets through).
        b_top: the largest speed² the end nodes allow [m²/s²].
        tol: relative precision of the bisection fallback.

    Returns:
        The speed² [m²/s²]; 0 when none is feasible.
    """
    if not CYCLIC_FROM_SETS:
        return cyclic_speed(feasible, b_top, tol)
    if b_top <= 0:
        return 0.0
    top = start_top(0.0, b_top)
    if top is None or top <= 0:
        return 0.0
    x = min(b_top, top)
    for _ in range(FIXED_POINT_STEPS):
        if feasible(x):
            return x
        # the sets pinch at x, where rounding can fail the exact value: just below it
        if feasible(x * (1.0 - tol)):
            return x * (1.0 - tol)
        nxt = start_top(x, x)
        if nxt is None or nxt >= x * (1.0 - tol):
            # x is the top (or the sets cannot be computed from exactly there)
            for back in (10.0 * tol, 100.0 * tol):
                if feasible(x * (1.0 - back)):
                    return x * (1.0 - back)
            break
        x = nxt
    return cyclic_speed(feasible, x, tol)
