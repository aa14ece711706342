"""Energy versus cycle time: the Pareto front of the energy-optimal method."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from joulepath.errors import InvalidInput
from joulepath.timelaw import energy_optimal
from joulepath.timelaw.problem import CycleTime, Problem
from joulepath.timelaw.solution import Solution
from joulepath.timelaw.tmin import minimum_time


@dataclass(frozen=True)
class ParetoFront:
    """Energy-optimal solutions over a range of cycle times.

    Attributes:
        cycle_times: the requested cycle times, (K,) [s].
        energies: energy of each point under the problem's model, (K,) [J] (NaN where
            the solve did not succeed).
        solutions: the solutions.
        t_min: the time-optimal cycle time [s].
        solve_time: total wall-clock time [s].
    """

    cycle_times: np.ndarray
    energies: np.ndarray
    solutions: list[Solution] = field(repr=False)
    t_min: float
    solve_time: float


def pareto_front(problem: Problem, *, points: int = 8, max_factor: float = 4.0,
                 backend: str = "fast") -> ParetoFront:
    """Energy-optimal points from T_min to ``max_factor`` · T_min.

    T_min is the problem's (:func:`joulepath.timelaw.tmin.minimum_time`, our TOPP-RA pass
    with the jerk limits, computed once per path and limits).

    The cycle times are spaced geometrically (the front bends most near T_min); each
    point is warm-started from its neighbour. With ``backend="fast"`` what does not
    change between the points is built once: the banded solver's structure (path
    dynamics, row layout, friction laws) is shared, and each point starts from its
    neighbour's profile scaled to the new time.

    Args:
        problem: the problem (its cycle-time field is replaced per point).
        points: number of points K ≥ 2.
        max_factor: the slowest point's cycle time relative to T_min (> 1).
        backend: the energy-optimal back end (see :func:`energy_optimal.solve`).

    Raises:
        InvalidInput: fewer than two points, or ``max_factor`` not above 1.
        InfeasibleProblem: no time law meets the limits (so there is no T_min).
        MethodFailed: the time-optimal pass behind T_min failed.
    """
    if points < 2:
        raise InvalidInput("points", "at least 2", repr(points))
    if not max_factor > 1.0:
        raise InvalidInput("max_factor", "a number above 1", repr(max_factor))
    t0 = time.perf_counter()
    t_min = minimum_time(problem)  # cached: shared with the points' own T_min checks
    # The very first point sits a hair above T_min: at T_min itself the feasible set is
    # a single profile, which IPOPT handles poorly.
    times = t_min * np.geomspace(1.0 + 1e-3, max_factor, points)
    sols: list[Solution] = []
    warm = None
    structure = None
    if backend == "fast":
        from joulepath.timelaw import banded_ipm

        try:
            structure = banded_ipm.Structure(problem)
        except banded_ipm.Unsupported:
            structure = None  # each solve falls back and says why
    for i in range(points - 1, -1, -1):  # slow to fast: the slow end is the easier start
        sol = energy_optimal.solve(problem.with_(cycle_time=CycleTime.fixed(float(times[i]))),
                                   warm_start=warm, backend=backend, structure=structure)
        sols.append(sol)
        if sol.ok and sol.profile is not None and i > 0:
            warm = sol.profile.scaled_to(float(times[i - 1]))
    sols.reverse()
    energies = np.array([s.energy if s.ok else np.nan for s in sols])
    return ParetoFront(times, energies, sols, float(t_min), time.perf_counter() - t0)
