"""The shape of an air move: its joint path is free, so choose the one that costs least.

The controller's MoveJ runs the straight line in joint space. Here the path is a C²
cubic spline (:meth:`JointPath.from_waypoints`) through the start, ``knots``
interior waypoints and the target; waypoint k sits at the fraction u_k = k / (knots + 1)
of the straight line plus an offset x_k (dof,) [rad] — the unknowns (joints left out by
``joints`` keep offset 0). Each candidate is priced by the energy-optimal time law at the
move's allotted time (rest to rest), the way it will run; a candidate whose spline
leaves the joint ranges, enters a keep-out box, or cannot be run in that time (slower
than the limits allow) is refused with a penalty. Nelder–Mead (scipy) from the straight
line (offset 0, evaluated first, so the answer is never worse than the straight line)
with a small budget of evaluations.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from joulepath.dynamics import PathDynamics
from joulepath.errors import JoulepathError
from joulepath.joint_path import JointPath
from joulepath.placement.keepout import Box
from joulepath.program.sticky import gave_up
from joulepath.robot.robot import Robot
from joulepath.timelaw.methods import energy_optimal
from joulepath.timelaw.problem import CycleTime, Problem
from joulepath.timelaw.solution import Solution

#: Initial simplex step of the offsets [rad].
STEP = 0.05

#: Once the fast solver fell back to IPOPT on :data:`joulepath.program.sticky.STICKY_AFTER`
#: candidates in a row, price the next ones with IPOPT directly (the neighbouring shapes
#: are alike; the fallback would run it anyway).
STICKY_FALLBACK = True


@dataclass(frozen=True, eq=False)
class AirShape:
    """The best shape found.

    Attributes:
        waypoints: start, interior waypoints, target, (knots + 2, dof) [rad].
        path: the joint path through them.
        problem: its time-law problem.
        solution: its energy-optimal law at the allotted time.
        straight_energy: the straight line's energy at the same time [J].
        evaluations: candidates priced.
    """

    waypoints: np.ndarray
    path: JointPath
    problem: Problem
    solution: Solution
    straight_energy: float
    evaluations: int

    @property
    def energy(self) -> float:
        """Energy of the best shape [J]."""
        return float(self.solution.energy)


def _inside_boxes(robot: Robot, q: np.ndarray, boxes: Sequence[Box]) -> bool:
    if not boxes:
        return False
    tcp = np.array([robot.fk(qk)[:3, 3] for qk in q])
    links_needed = any(b.links for b in boxes)
    frames = np.array([robot.frame_poses(qk)[:, :3, 3] for qk in q]) if links_needed else None
    for b in boxes:
        if np.any(b.contains(tcp)):
            return True
        if b.links and frames is not None and np.any(b.contains(frames.reshape(-1, 3))):
            return True
    return False


def _candidate(robot: Robot, w: np.ndarray, grid: int, fixed: Problem,
               boxes: Sequence[Box]) -> tuple[JointPath, Problem] | float:
    """The candidate's path and problem through waypoints ``w`` (knots + 2, dof) [rad].

    A candidate whose spline cannot be built, leaves the joint ranges or enters a
    keep-out box is refused: its penalty is returned instead (inf, or 1e12 growing
    with the excess over the ranges [rad]). ``fixed``: the straight move's problem at
    the allotted time (energy model, limits, δ are taken from it).
    """
    try:
        jp = JointPath.from_waypoints(w, n=grid)
    except JoulepathError:
        return math.inf
    lo, hi = robot.limits.q_min, robot.limits.q_max
    excess = float(np.max(np.maximum(jp.q - hi, lo - jp.q)))
    if excess > 0 or _inside_boxes(robot, jp.q, boxes):
        return 1e12 * (1.0 + max(excess, 0.0))
    prob = Problem(PathDynamics.from_joint_path(robot, jp),
                   energy_model=fixed.energy_model, cycle_time=fixed.cycle_time,
                   boundary="rest", min_speed=fixed.min_speed, limits=fixed.limits,
                   friction_range=fixed.friction_range, jerk_max=fixed.jerk_max)
    return jp, prob


def optimise_air(robot: Robot, q0: np.ndarray, q1: np.ndarray, duration: float,
                 base: Problem, *, knots: int = 1, joints: Sequence[int] | None = None,
                 boxes: Sequence[Box] = (), budget: int = 40, n: int | None = None,
                 pricer: Callable[[Problem], Solution] | None = None) -> AirShape:
    """The least-energy joint path from q0 to q1 run in ``duration`` seconds.

    Args:
        robot: the robot with the move's tool and payload.
        q0: start joints (dof,) [rad].
        q1: target joints (dof,) [rad].
        duration: the allotted time [s].
        base: the straight move's problem (energy model, limits, δ are taken from it).
        knots: interior waypoints.
        joints: joint indices whose offsets are free (default all).
        boxes: keep-out boxes (TCP, and the joint frames for ``links`` boxes).
        budget: most candidates priced (the straight line included).
        n: grid points (default the base problem's).
        pricer: prices a candidate's problem (its fixed cycle time set) instead of the
            energy-optimal solve (e.g. a cheaper bound); the returned shape's solution
            is then the pricer's.

    Returns:
        The best shape (the straight line if nothing better was found).
    """
    dof = robot.dof
    free = list(range(dof)) if joints is None else [int(j) for j in joints]
    grid = base.path.n if n is None else int(n)
    u = np.arange(1, knots + 1) / (knots + 1)
    line = q0[None, :] + u[:, None] * (q1 - q0)[None, :]
    fixed = base.with_(cycle_time=CycleTime.fixed(float(duration)))
    best: dict[str, object] = {}
    count = [0]
    backend = ["fast"]
    run = [0]  # fallbacks in a row (joulepath.program.sticky)

    def waypoints(x: np.ndarray) -> np.ndarray:
        off = np.zeros((knots, dof))
        off[:, free] = x.reshape(knots, len(free))
        return np.vstack([q0, line + off, q1])

    def price(x: np.ndarray) -> float:
        count[0] += 1
        w = waypoints(np.asarray(x, dtype=float))
        cand = _candidate(robot, w, grid, fixed, boxes)
        if isinstance(cand, float):
            return cand
        jp, prob = cand
        sol = (pricer(prob) if pricer is not None
               else energy_optimal.solve(prob, backend=backend[0]))
        if pricer is None and not sol.ok and backend[0] == "ipopt":  # the full chain
            sol = energy_optimal.solve(prob)
        if gave_up(sol, run) and STICKY_FALLBACK:
            backend[0] = "ipopt"  # the fast solver gave up on neighbours: skip it
        if not sol.ok:
            return 1e12
        e = float(sol.energy)
        if "energy" not in best or e < float(best["energy"]):  # type: ignore[arg-type]
            best.update(energy=e, w=w, path=jp, problem=prob, solution=sol)
        return e

    x0 = np.zeros(knots * len(free))
    e0 = price(x0)
    if not math.isfinite(e0) or e0 >= 1e12:
        raise JoulepathError("the straight air move cannot be run in its allotted time "
                             f"{duration:.6g} s, or it enters a keep-out box")
    if budget > 1 and x0.size:
        simplex = np.vstack([x0] + [x0 + STEP * np.eye(x0.size)[i] for i in range(x0.size)])
        minimize(price, x0, method="Nelder-Mead",
                 options={"maxfev": max(budget - 1, 1), "initial_simplex": simplex,
                          "xatol": 1e-3, "fatol": 1e-6 * abs(e0) + 1e-9})
    return AirShape(np.asarray(best["w"]), best["path"], best["problem"],  # type: ignore[arg-type]
                    best["solution"], e0, count[0])  # type: ignore[arg-type]


#: Finite-difference step of the majorant's model in :func:`descend_air` [rad].
MM_STEP = 0.02

#: Largest change of one offset in one round of :func:`descend_air` [rad].
MM_RADIUS = 0.1

#: Smallest offset :func:`descend_air` makes [rad]; smaller ones are 0.
MM_RESOLUTION = 1e-4


def descend_air(robot: Robot, q0: np.ndarray, q1: np.ndarray, duration: float,
                base: Problem, *, start: Solution,
                solve: Callable[[Problem, Solution], Solution],
                bound: Callable[[Problem, Solution], float], knots: int = 1,
                joints: Sequence[int] | None = None, boxes: Sequence[Box] = (),
                budget: int = 8, n: int | None = None, rtol: float = 1e-4) -> AirShape:
    r"""The least-energy joint path from q0 to q1 by majorise–minimise rounds.

    The law of the current shape x_k, carried over to a neighbouring shape y with its
    progress σ(t) kept (``bound``), runs y in the same time; where it keeps y's limits
    its energy f_k(y) bounds y's energy-optimal energy E*(y) from above, with
    f_k(x_k) = E*(x_k). So any y with f_k(y) < f_k(x_k) is cheaper when solved: a
    round minimises the majorant, which costs no solve, and solves once, at its
    minimiser (:math:`E^*(x_{k+1}) \le f_k(x_{k+1}) < E^*(x_k)`).

    The majorant is minimised on a separable quadratic model (central differences of
    step :data:`MM_STEP` per offset, a diagonal Newton step clipped to
    :data:`MM_RADIUS`, halved while it does not lower f_k; the best sampled point is a
    candidate too). Where the carried law breaks one of a neighbour's limits (a law at
    its limits, close to T_min, is no bound there) that neighbour is solved instead
    and its energy taken into the model (a solve of the budget; the best such
    neighbour may be the round's answer). The rounds stop when the majorant promises
    less than ``rtol`` × |E*(x_k)| (a solve would buy no more than the fronts' model
    error), when a solved round gains less than that, or after ``budget`` solves.

    Args:
        robot: the robot with the move's tool and payload.
        q0: start joints (dof,) [rad].
        q1: target joints (dof,) [rad].
        duration: the allotted time [s].
        base: the straight move's problem (energy model, limits, δ are taken from it).
        start: a law of the straight line at ``duration`` (any grid) that its first
            solve starts from.
        solve: the energy-optimal law of a candidate's problem (cycle time set),
            started from a neighbour's law (the current shape's, or ``start``).
        bound: the energy [J] of a solved law carried over to a candidate's problem
            (inf where it breaks a limit).
        knots: interior waypoints.
        joints: joint indices whose offsets are free (default all).
        boxes: keep-out boxes (TCP, and the joint frames for ``links`` boxes).
        budget: most solves (the straight line's not counted).
        n: grid points (default the base problem's).
        rtol: the relative gain below which a round is not worth its solve.

    Returns:
        The best shape (the straight line if nothing better was found);
        ``evaluations`` counts the solves, the straight line's included.
    """
    dof = robot.dof
    free = list(range(dof)) if joints is None else [int(j) for j in joints]
    grid = base.path.n if n is None else int(n)
    u = np.arange(1, knots + 1) / (knots + 1)
    line = q0[None, :] + u[:, None] * (q1 - q0)[None, :]
    fixed = base.with_(cycle_time=CycleTime.fixed(float(duration)))

    def waypoints(x: np.ndarray) -> np.ndarray:
        off = np.zeros((knots, dof))
        # an offset below MM_RESOLUTION is a model step's noise, not a shape: a joint
        # the straight line keeps still would move by less than the path's resolution
        # and be held at the middle of that motion, off its ends (JointPath)
        off[:, free] = np.where(np.abs(x) < MM_RESOLUTION, 0.0, x).reshape(knots, len(free))
        return np.vstack([q0, line + off, q1])

    x = np.zeros(knots * len(free))
    first = _candidate(robot, waypoints(x), grid, fixed, boxes)
    if isinstance(first, float):
        raise JoulepathError("the straight air move leaves the joint ranges or enters a "
                             "keep-out box")
    sol0 = solve(first[1], start)
    if not sol0.ok:
        raise JoulepathError("the straight air move cannot be run in its allotted time "
                             f"{duration:.6g} s")
    e0 = energy = float(sol0.energy)
    cur = (x, first[0], first[1], sol0)
    solves = 1

    Solved = tuple[np.ndarray, JointPath, Problem, Solution]

    def probe(y: np.ndarray, law: Solution) -> tuple[float, Solved | None]:
        """The majorant at y; where the carried law breaks a limit there, a solve."""
        nonlocal solves
        cand = _candidate(robot, waypoints(y), grid, fixed, boxes)
        if isinstance(cand, float):
            return math.inf, None
        f = float(bound(cand[1], law))
        if math.isfinite(f) or solves > budget:
            return f, None
        # the law is at a limit that y's path tightens: only a solve says what y costs
        sol = solve(cand[1], law)
        solves += 1
        if not sol.ok:
            return math.inf, None
        return float(sol.energy), (y, cand[0], cand[1], sol)

    while solves <= budget:
        x, _, _, law = cur
        gate = rtol * abs(energy)
        h = MM_STEP
        trial: list[tuple[float, np.ndarray, Solved | None]] = []
        step = np.zeros_like(x)
        for i in range(x.size):
            e_i = np.eye(x.size)[i] * h
            (fp, sp), (fm, sm) = probe(x + e_i, law), probe(x - e_i, law)
            trial += [(fp, x + e_i, sp), (fm, x - e_i, sm)]
            if not (math.isfinite(fp) and math.isfinite(fm)):
                continue  # refused along this offset (ranges, boxes): leave it
            g = (fp - fm) / (2 * h)
            c = (fp + fm - 2 * energy) / h**2
            step[i] = -g / c if c > 0 else -math.copysign(MM_RADIUS, g)
        step = np.clip(step, -MM_RADIUS, MM_RADIUS)
        for _ in range(4):
            if not np.any(step):
                break
            f, sf = probe(x + step, law)
            trial.append((f, x + step, sf))
            if f < energy - gate or sf is not None:  # a gain, or a solved value: done
                break
            step = 0.5 * step
        f_best, y, done = min(trial, key=lambda p: p[0])
        if not f_best < energy - gate:
            break  # the model promises no gain worth a solve
        if done is None:
            if solves > budget:
                break
            cand = _candidate(robot, waypoints(y), grid, fixed, boxes)
            if isinstance(cand, float):
                break
            sol = solve(cand[1], law)
            solves += 1
            if not sol.ok:
                break
            done = (y, cand[0], cand[1], sol)
        new = float(done[3].energy)
        if not new < energy:
            break
        gain = energy - new
        cur, energy = done, new
        if gain < gate:
            break
    y, path, prob, sol = cur
    return AirShape(waypoints(y), path, prob, sol, e0, solves)
