"""The shape of an air move: its joint path is free, so choose the one that costs least.

The controller's MoveJ runs the straight line in joint space. Here the path is a C²
cubic spline (:meth:`JointPath.from_waypoints`, not-a-knot) through the start, ``knots``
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
from joulepath.robot.robot import Robot
from joulepath.timelaw.methods import energy_optimal
from joulepath.timelaw.problem import CycleTime, Problem
from joulepath.timelaw.solution import Solution

#: Initial simplex step of the offsets [rad].
STEP = 0.05

#: Once the fast solver fell back to IPOPT on one candidate, price the next ones with
#: IPOPT directly (the neighbouring shapes are alike; the fallback would run it anyway).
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
    lo, hi = robot.limits.q_min, robot.limits.q_max
    fixed = base.with_(cycle_time=CycleTime.fixed(float(duration)))
    best: dict[str, object] = {}
    count = [0]
    backend = ["fast"]

    def waypoints(x: np.ndarray) -> np.ndarray:
        off = np.zeros((knots, dof))
        off[:, free] = x.reshape(knots, len(free))
        return np.vstack([q0, line + off, q1])

    def price(x: np.ndarray) -> float:
        count[0] += 1
        w = waypoints(np.asarray(x, dtype=float))
        try:
            jp = JointPath.from_waypoints(w, n=grid)
        except JoulepathError:
            return math.inf
        excess = float(np.max(np.maximum(jp.q - hi, lo - jp.q)))
        if excess > 0 or _inside_boxes(robot, jp.q, boxes):
            return 1e12 * (1.0 + max(excess, 0.0))
        prob = Problem(PathDynamics.from_joint_path(robot, jp),
                       energy_model=fixed.energy_model, cycle_time=fixed.cycle_time,
                       boundary="rest", min_speed=fixed.min_speed, limits=fixed.limits,
                       friction_range=fixed.friction_range, jerk_max=fixed.jerk_max)
        sol = (pricer(prob) if pricer is not None
               else energy_optimal.solve(prob, backend=backend[0]))
        if pricer is None and not sol.ok and backend[0] == "ipopt":  # the full chain
            sol = energy_optimal.solve(prob)
        if STICKY_FALLBACK and sol.info.get("fallback_reason"):
            backend[0] = "ipopt"  # the fast solver gave up on a neighbour: skip it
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
