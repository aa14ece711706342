"""T_min, the shortest cycle time a problem's path and limits allow, computed once.

Several consumers need T_min: the energy-optimal solve (a cycle time below it is refused
before the NLP is built), the Pareto front (its cycle times start there), ``joulepath
check`` and the scenario runner. They all ask :func:`minimum_time` (or
:func:`minimum_time_of` for the status and reason of a failure), which runs our own
TOPP-RA pass (:func:`joulepath.timelaw.methods.topp.solve`, the full friction law) once per path,
dynamics and limits and keeps the answer. The cache is keyed on everything T_min depends
on — the path dynamics object (robot and joint path), the joint limits, the boundary,
``min_speed``, ``friction_range`` and the jerk limits — and *not* on the cycle time or the
energy model, so the points of a Pareto front and the problems that differ only in T or
in what is minimised share one pass. toppra (:mod:`joulepath.timelaw.methods.time_optimal`)
stays a method of its own and the tests' oracle for this pass.
"""

from __future__ import annotations

import threading
import weakref
from dataclasses import dataclass

import numpy as np

from joulepath.dynamics.path_dynamics import PathDynamics
from joulepath.errors import InfeasibleProblem, MethodFailed
from joulepath.profile import Profile
from joulepath.timelaw.methods import topp
from joulepath.timelaw.problem import CycleTime, Problem
from joulepath.timelaw.solution import Status


@dataclass(frozen=True)
class MinimumTime:
    """The outcome of the time-optimal pass behind T_min.

    Attributes:
        t_min: T_min [s], or ``None`` when the pass found no time law.
        status: the pass's status (optimal when ``t_min`` is set).
        reason: why there is no T_min (empty otherwise).
        profile: the time-optimal profile behind ``t_min`` (None without one); the
            energy-optimal fast call starts from it, slowed to T, when its own start
            failed (:data:`joulepath.timelaw.methods.energy_optimal.TIME_OPTIMAL_START`).
    """

    t_min: float | None
    status: Status
    reason: str = ""
    profile: Profile | None = None


_Key = tuple[object, ...]
_CACHE: weakref.WeakKeyDictionary[PathDynamics, dict[_Key, MinimumTime]] = (
    weakref.WeakKeyDictionary())
_LOCK = threading.Lock()


def _key(problem: Problem, jerk_max: np.ndarray | None) -> _Key:
    """What T_min depends on besides the path dynamics (limits as exact bytes)."""
    lim = problem.joint_limits
    arrays = tuple(np.asarray(a, dtype=float).tobytes()
                   for a in (lim.q_min, lim.q_max, lim.qd_max, lim.qdd_max, lim.tau_max))
    jerk = None if jerk_max is None else np.asarray(jerk_max, dtype=float).tobytes()
    box = problem.path_box
    boxed = None if box is None else (box.b_lo.tobytes(), box.b_hi.tobytes(), box.a_max)
    return (arrays, problem.boundary, float(problem.min_speed), bool(problem.friction_range),
            jerk, boxed)


def minimum_time_of(problem: Problem, *, jerk: bool = True) -> MinimumTime:
    """T_min of the problem's path and limits, with the status behind it (cached).

    Args:
        problem: the problem; its cycle time and energy model are ignored.
        jerk: include the problem's jerk limits (the jerk post-pass,
            :func:`joulepath.timelaw.methods._topp_finish.jerk_post_pass`). ``False`` gives the
            second-order minimum, a lower bound of the jerk-limited one that needs no NLP.

    Returns:
        The T_min of our TOPP-RA pass on ``problem`` with a free cycle time, computed on the
        first call for these dynamics and limits and reused after that.
    """
    jerk_max = problem.jerk_max if jerk else None
    key = _key(problem, jerk_max)
    with _LOCK:
        hit = _CACHE.get(problem.dynamics, {}).get(key)
    if hit is not None:
        return hit
    sol = topp.solve(problem.with_(cycle_time=CycleTime.free(), jerk_max=jerk_max))
    out = (MinimumTime(sol.cycle_time, sol.status, profile=sol.profile) if sol.ok else
           MinimumTime(None, sol.status, sol.reason))
    with _LOCK:
        _CACHE.setdefault(problem.dynamics, {})[key] = out
    return out


def remember_minimum_time(problem: Problem, outcome: MinimumTime, *, jerk: bool = True
                          ) -> None:
    """Keep ``outcome``, :func:`minimum_time_of` of ``problem`` computed elsewhere.

    A forked worker's pass (:func:`joulepath.program.parallel.fork_map`) is lost with the
    worker; its outcome, pickled back, is the same as this process's pass would be, and
    later calls here (and :func:`known_minimum_time`) find it.
    """
    key = _key(problem, problem.jerk_max if jerk else None)
    with _LOCK:
        _CACHE.setdefault(problem.dynamics, {})[key] = outcome


def known_minimum_time(problem: Problem, *, jerk: bool = True) -> MinimumTime | None:
    """The cached outcome of :func:`minimum_time_of` for this problem, or None if not run yet.

    Never runs the pass: a caller for whom the pass would cost more than it saves (the
    energy-optimal fast solve, whose own cost is of the pass's order) asks this instead.
    """
    key = _key(problem, problem.jerk_max if jerk else None)
    with _LOCK:
        return _CACHE.get(problem.dynamics, {}).get(key)


def minimum_time(problem: Problem, *, jerk: bool = True) -> float:
    """T_min [s] of the problem's path and limits (see :func:`minimum_time_of`).

    Raises:
        InfeasibleProblem: no time law meets the limits (the reason says which).
        MethodFailed: the time-optimal pass failed without proving infeasibility.
    """
    m = minimum_time_of(problem, jerk=jerk)
    if m.t_min is not None:
        return m.t_min
    if m.status == Status.INFEASIBLE:
        raise InfeasibleProblem(f"no time-optimal law, so no T_min: {m.reason}")
    raise MethodFailed("time-optimal pass (T_min)", m.reason)
