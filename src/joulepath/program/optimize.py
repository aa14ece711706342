"""The whole program optimised at the baseline's cycle time, in three stages.

1. **Time allocation.** Every move gets its energy–time front (energy-optimal solves at
   a few times from :data:`FRONT_START` T_min, geometrically spaced, plus the
   baseline's own time); the cycle is split among the moves at equal marginal energy
   (:func:`joulepath.program.allocate.allocate`), the written waits kept, and slack
   may go to the standstill that holds at the lowest power (a wait under servo costs
   its holding power per second: a move is slowed only while that saves more). Each
   move is then solved at its time, and the split is made once more on fronts that
   hold these points (where the model matters most). The end-of-cycle idle (a takt longer than the
   program) is slack the moves may take. The controller's split (the baseline's times) with
   energy-optimal laws is the fallback candidate; the better of the two is kept.
2. **Air shapes.** Each air move's joint path is re-shaped at its allotted time
   (:func:`joulepath.program.air_shape.optimise_air`).
3. **Waits.** The brakes may engage: a standstill longer than the brake delay draws
   the braked power after the delay. Which short standstills to lengthen to the delay
   (at most :data:`MAX_EXTENDED` of them) and where the slack goes is chosen over the
   fronts (the shaped air moves' fronts recomputed), then the moves are re-solved.
   Last, every move that follows a standstill starts on a controller tick
   (:func:`joulepath.program.ticks.on_ticks`: the standstills' ends moved by less than
   one period), so the cycle's clock samples each law where its re-check did.

Each stage keeps the cycle time and is kept only where it does not cost more than the
one before, so the optimised energy is never above the baseline's.

The search (front points, air-shape candidates) runs on a subsample of each move's grid
(:attr:`Options.search_grid`) where that grid is fine enough to make it pay; every law
the plan keeps is solved on the move's own grid and passed its re-check, and every
energy the plan reports is such a law's (docs/program_speed.md).

Process bands (:attr:`Process.band`) are the move's path box
(:func:`joulepath.program.baseline.band_box`): every law of a banded move, its front's
included, keeps v_min ≤ ṡ ≤ v_max outside the ramps at its stops. With
``Options.process = "programmed"`` (the default) every process move without a band keeps
the controller's law at its speeddata (a RAPID weld seam has no band: its travel speed
is only its speeddata, and a saving only counts if the process can run it); with
``"free"`` an unbanded process move may run at any speed its limits allow.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from joulepath.dynamics import PathDynamics
from joulepath.energy.base import profile_energy
from joulepath.errors import JoulepathError, MethodFailed
from joulepath.joint_path import JointPath
from joulepath.placement.keepout import Box
from joulepath.profile import Profile
from joulepath.program.air_shape import AirShape, descend_air, optimise_air
from joulepath.program.allocate import Front, allocate
from joulepath.program.baseline import Baseline, MoveBaseline, SolvedMove, WaitBaseline
from joulepath.program.model import Process
from joulepath.program.parallel import fork_map
from joulepath.program.resolve import ResolvedMove
from joulepath.program.sticky import gave_up
from joulepath.program.ticks import on_ticks, starts_on_ticks, tick_reserve
from joulepath.timelaw.certificate.subgrid import subsample
from joulepath.timelaw.methods import energy_optimal
from joulepath.timelaw.methods.tmin import (
    known_minimum_time,
    minimum_time,
    minimum_time_of,
    remember_minimum_time,
)
from joulepath.timelaw.problem import CycleTime, Problem
from joulepath.timelaw.solution import Solution, Status
from joulepath.timelaw.verify import verify

#: Most short standstills lengthened to the brake delay in one plan (the search over
#: which ones is combinatorial).
MAX_EXTENDED = 2

#: The fastest front point, relative to T_min, unless the baseline is faster. Closer to
#: T_min the fast solver needs its retries: measured on the pick-and-place moves of
#: tests/test_program_plan.py (IRB 1600, N = 100, electrical): 2.6-5.3 s a point at
#: 1.02-1.2 T_min against 0.07-0.3 s at 1.5-4 T_min.
FRONT_START = 1.3

#: After the fast solver fell back to IPOPT on a move :data:`joulepath.program.sticky.
#: STICKY_AFTER` times in a row, solve the move's further points with IPOPT directly
#: (the answer the fallback gives, without the fast attempt first). Measured on
#: pick_place_program.yaml (grid 100, jerk off): its two descending process lines fell
#: back at every point (flat fronts: the fast solver stagnates on their degenerate
#: optimum), 1.1-4.5 s CPU a point, most of it the fast attempt.
STICKY_FALLBACK = True

#: With a search grid, price the air shapes' candidates by the straight line's law
#: carried over to them (:func:`_carried_law`, no solve) instead of an energy-optimal
#: solve on the search grid each; the best candidate is then solved on the full grid.
#: Off: the bound is blind to what a shape gains by a law of its own. Measured on
#: pick_place_program.yaml (grid 100): the first air move's best shape (a solve each,
#: 4.64 J against 7.40 J straight) costs 13.86 J with the straight law carried over,
#: so the search on the bound stayed at the straight line (the plan lost 2.8 J, 0.8 %
#: of the baseline); on bench/bench_program.py it found 0.79 J of the 1.09 J.
FROZEN_LAW_SEARCH = False

#: A move is searched on :attr:`Options.search_grid` only when its own grid has at least
#: this many times as many points. A solve's cost is mostly its iteration count (NumPy
#: overhead per iteration: 2-5 ms at 40 points, 4-7 ms at 300, the counts alike), so a
#: search grid pays only against a much finer grid: pick_place_program.yaml at grid 100
#: took 23.3 s CPU with the 40-point search against 21.1 s without (its air-shape
#: candidates and front points cost 0.34 s each at 40 points), the bench cycle at grid
#: 300 14.1 -> 4.9 s (medians at load average 11).
SEARCH_FACTOR = 5

#: With jerk rows (and :data:`JERK_FREE_SEARCH`) a move is searched already where its
#: grid has this many times the search grid's points. There a full-grid solve pays for
#: its sampled-jerk tightening rounds (4-11 rounds, 100-420 iterations, 0.3-2.1 s CPU at
#: the weld cell's N = 223 / 346 fly-bys) while a search-grid solve without the rows
#: takes 20-50 iterations; every law the plan keeps is still solved on the full grid with
#: the rows. weld_cell_program.yaml (grid 100, one worker): 15.3 -> 8.9 s CPU, the plan
#: 646.8431 -> 646.7546 J (docs/program_speed.md, "A search grid under jerk rows").
SEARCH_FACTOR_JERK = 2

#: With jerk rows, search without them: the search grid's problems (the fronts' points,
#: the air shapes' candidates) leave the jerk rows out, and every law the plan keeps is
#: solved on the full grid with them (and re-checked), as before. A coarse grid cannot
#: hold the jerk-limited laws of the full one: its piecewise-constant s̈ rises by at most
#: J Δt_c a node where an interval lasts longer than a controller sample
#: (docs/programs.md), so the 40-point grid's jerk-limited T_min of the bench's air moves
#: was 1.33-2.36 s against 0.80-1.40 s on their own 300-point grids; its fronts and shape
#: searches failed there, slowly (each failed solve 0.5-1.5 s, then the IPOPT fallback),
#: and the plan fell back to full-grid fronts and straight air moves. Such a search's
#: laws are no start for the jerk-limited solves (they break the jerk rows): those start
#: from the jerk-limited T_min law (energy_optimal.JERK_START). Measured in
#: docs/program_speed.md ("Jerk rows in programs: a search without them").
JERK_FREE_SEARCH = True

#: Start a full-grid solve from a law close to its answer where there is one (the
#: nearest search-grid law of the move, or the straight line's law carried over to a
#: shape) before the cold chain. Measured on the air moves of bench/bench_program.py
#: (N = 300, 1.7 T_min, from the 40-point law at the same T): 28-37 iterations against
#: 52-57 cold, the same energies; one move took 118 against 105.
WARM_START = True

#: Stage 3 solves the moves at its split only where the fronts predict it saves more
#: than this fraction of the plan's energy (a split that only moves the times by the
#: fronts' model error is not worth its solves: on bench/bench_program.py the stage
#: saved 1e-5 of the energy for four full-grid solves). A change of the brakes alone
#: moves no time and is always taken.
WAITS_MIN_GAIN = 1e-4

#: Model a shaped air move's front as its straight front shifted by the energy the
#: shape saves at its allotted time (:meth:`_Move.shaped`) instead of solving a front on
#: the shaped path (``points`` + 1 solves per shaped move). The waits stage splits on
#: that model and then solves each shaped move at its time, and is kept only where
#: those solved energies cost less.
SHIFTED_SHAPE_FRONT = True


#: The moves' solves take a fast answer at the solver's acceptable level where none
#: reaches its tolerance (``energy_optimal.solve(acceptable=True)``: stationarity at most
#: IPOPT's acceptable_tol, 1e-6, the limits and the cycle time held) instead of falling
#: back to IPOPT: pick_place_program.yaml's N = 223 fly-by ended so at 8 of its 14 solves,
#: IPOPT's answers 3.7-4.4 s each and within 1e-8 of the acceptable ones.
ACCEPTABLE_SOLVES = True

#: A move's solves without jerk rows start from its nearest solved point at or below
#: their time, slowed smoothly to it (``energy_optimal.Reuse.neighbour_start``), as the
#: solves with jerk rows do, not from the constant-speed guess (pick_place_program.yaml:
#: its 22 solves 39.4–41.9 → 25.2–25.5 s CPU on one worker, two runs).
NEIGHBOUR_STARTS = True

#: With workers, the moves' T_min passes (with their jerk stage: 0.1-0.2 s each at
#: N = 300) run on them before the fronts, their outcomes kept in this process's cache
#: (:func:`~joulepath.timelaw.methods.tmin.remember_minimum_time`: the later solves
#: start from their laws); they ran one after the other in the caller.
PARALLEL_T_MIN = True

#: A shaped air move's T_min (its own path's, with the jerk limits: a time-optimal pass
#: and its jerk stage, 0.1-0.2 s at N = 300) is computed only where the move is solved
#: again, as that solve's jerk-limited start; its shifted front keeps the straight
#: front's points from 1.3 T_min of the straight path on. The bench's 10-move cycle
#: with jerk rows computed four of them for nothing (no shaped move was solved again).
LAZY_SHAPED_T_MIN = True

#: Search the air shapes by majorise–minimise rounds
#: (:func:`joulepath.program.air_shape.descend_air`: each round prices its neighbours by
#: the current law carried over, no solve, and solves once) instead of Nelder–Mead (a
#: solve per candidate, :func:`joulepath.program.air_shape.optimise_air`).
#: ``Options.air_budget`` then caps the solves per air move. Measured in
#: docs/program_speed.md.
MAJORISED_SHAPES = True


@dataclass(frozen=True)
class Options:
    """How hard to optimise.

    Attributes:
        points: front points per move (≥ 2).
        process: ``"free"``: a process move may run at any speed its limits (and its
            band) allow; ``"programmed"``: every process move keeps the controller's law
            at its speeddata (a weld seam's travel speed).
        air_shapes: re-shape air moves (stage 2).
        air_budget: candidates priced per air move.
        air_knots: interior spline knots per air move.
        air_joints: joint indices an air shape may bend (default all).
        keep_out: keep-out boxes the air moves must not enter.
        brakes: allow the brakes at standstill (stage 3).
        search_grid: grid points of the search (each move's front points, the air
            shapes' candidates): the move's problem on that many of its own grid points
            (:func:`~joulepath.timelaw.certificate.subgrid.subsample`, the same numbers
            sampled), on moves whose grid has at least :data:`SEARCH_FACTOR` times
            as many points (:data:`SEARCH_FACTOR_JERK` with jerk rows). Only the
            slopes of a front steer the split; a 40-point front's slopes are 5-15 %
            off the full grid's near the split, and a split error costs only to second
            order (2.4e-5 of the energy on the bench cycle, docs/program_speed.md).
            Every law the plan keeps and prices is solved on the full grid. ``None``:
            search on the full grid (each front point and shape candidate a full
            solve, as before).
        workers: processes for the moves' independent work (fronts, shapes, the laws
            at a split; :func:`~joulepath.program.parallel.fork_map`, forked, POSIX
            only): the same plan on any number.
    """

    points: int = 5
    process: Literal["free", "programmed"] = "programmed"
    air_shapes: bool = True
    air_budget: int = 15
    air_knots: int = 1
    air_joints: tuple[int, ...] | None = None
    keep_out: tuple[Box, ...] = ()
    brakes: bool = True
    search_grid: int | None = 40
    workers: int = 1


@dataclass(frozen=True, eq=False)
class MovePlan(SolvedMove):
    """One move of the optimised program.

    Attributes:
        baseline: its baseline.
        problem: the problem its law is solved on (the shaped path for a shaped air move).
        solution: its energy-optimal law at :attr:`time`.
        front: its energy–time front.
        shape: the air shape (``None``: the straight line / a process path).
    """

    baseline: MoveBaseline
    problem: Problem
    solution: Solution
    front: Front
    shape: AirShape | None = None

    @property
    def move(self) -> ResolvedMove:
        """The resolved move."""
        return self.baseline.move



@dataclass(frozen=True)
class WaitPlan:
    """A standstill of the optimised program: duration [s], brakes on, energy [J]."""

    baseline: WaitBaseline
    duration: float
    brakes: bool
    energy: float


@dataclass(frozen=True)
class Stage:
    """The program after one stage: energy [J] and cycle time [s]."""

    name: str
    energy: float
    cycle_time: float


@dataclass(frozen=True, eq=False)
class ProgramPlan:
    """The optimised program.

    Attributes:
        baseline: the controller-like run.
        moves: the moves, in order.
        waits: the written waits, in order, then the end-of-cycle idle.
        stages: baseline, time allocation, air shapes, waits (energy and cycle time).
        multiplier: the equal marginal energy of the final split [J/s].
        split: which split stage 1 kept: ``"equal marginal"`` or ``"controller"`` (the
            baseline's times with energy-optimal laws, when that was cheaper).
    """

    baseline: Baseline
    moves: list[MovePlan]
    waits: list[WaitPlan]
    stages: list[Stage] = field(default_factory=list)
    multiplier: float = float("nan")
    split: str = ""

    @property
    def cycle_time(self) -> float:
        """[s]."""
        return sum(m.time for m in self.moves) + sum(w.duration for w in self.waits)

    @property
    def energy(self) -> float:
        """[J]."""
        return sum(m.energy for m in self.moves) + sum(w.energy for w in self.waits)

    @property
    def saving_split(self) -> dict[str, float]:
        """Energy saved by each stage [J] (time_allocation, air_shapes, waits)."""
        e = [s.energy for s in self.stages]
        names = ("time_allocation", "air_shapes", "waits")
        return {n: e[i] - e[i + 1] for i, n in enumerate(names) if i + 1 < len(e)}


class _Move:
    """A move's problem, its solver reuse and its front (the working state).

    A ``fixed`` move keeps the controller's law: its front is the one baseline point.
    """

    def __init__(self, base: MoveBaseline, problem: Problem, points: int, cap: float,
                 shape: AirShape | None = None, fixed: bool = False,
                 front: Front | None = None, search: int | None = None,
                 t_min: float | None = None, state: dict[str, object] | None = None,
                 lazy_t_min: bool = False) -> None:
        self.base = base
        self.problem = problem
        self.shape = shape
        self.fixed = fixed
        self.reuse = energy_optimal.Reuse(problem, neighbour_start=NEIGHBOUR_STARTS)
        self.solved: dict[float, Solution] = {}
        self.backend = "fast"
        self.fallbacks = [0]  # the full grid's fallbacks in a row (program.sticky)
        # a fixed move keeps the controller's law: no front, so no T_min needed
        if state is not None:
            kept = state["t_min"]
            t_min = None if kept is None else float(kept)  # type: ignore[arg-type]
            lazy_t_min = kept is None
        # lazy: computed where first needed (LAZY_SHAPED_T_MIN)
        self._t_min: float | None = (float("nan") if fixed else float(t_min)
                                     if t_min is not None else None if lazy_t_min
                                     else float(minimum_time(problem)))
        # the search grid (Options.search_grid): front points on the coarse problem
        self.coarse: Problem | None = None
        grid = searched(problem.path.n, None if search is None else search * _parts(base),
                        problem.jerk_max is not None)
        if state is not None:
            grid = grid if state["searched"] else None
        if not fixed and front is None and grid is not None:
            self.coarse = subsample(_searched_problem(problem), grid)
        self.coarse_solved: dict[float, Solution] = {}
        self.coarse_backend = "fast"
        self.coarse_fallbacks = [0]  # the search grid's
        # full-grid solves start from a search-grid law (WARM_START), not from one
        # without the jerk rows the full grid has (JERK_FREE_SEARCH)
        self.warm = [_searched_problem(problem) is problem]
        self.coarse_reuse = (energy_optimal.Reuse(self.coarse, neighbour_start=NEIGHBOUR_STARTS)
                             if self.coarse is not None else None)
        if state is not None:
            self.restore(state)
        elif front is not None:
            self.front = front
        elif fixed:
            self.front = Front(np.array([base.time]), np.array([base.energy]))
        else:
            self.front = self._front(points, cap)

    def state(self) -> dict[str, object]:
        """What solving changed in this move (picklable): its laws, front and switches.

        A worker process (:func:`joulepath.program.parallel.fork_map`) hands it back to
        the caller's copy of the move (:meth:`restore`).
        """
        return {"t_min": self._t_min, "searched": self.coarse is not None,
                "front": self.front, "solved": self.solved, "backend": self.backend,
                "warm": self.warm, "coarse_solved": self.coarse_solved,
                "coarse_backend": self.coarse_backend, "fallbacks": self.fallbacks,
                "coarse_fallbacks": self.coarse_fallbacks,
                "floor_hint": (self.reuse.floor_hint, None if self.coarse_reuse is None
                               else self.coarse_reuse.floor_hint),
                "neighbour_laws": (list(self.reuse.neighbour_laws),
                                   None if self.coarse_reuse is None
                                   else list(self.coarse_reuse.neighbour_laws)),
                "minimum_times": [{jerk: known_minimum_time(p, jerk=jerk) for jerk in (True, False)}
                                  if p is not None else {} for p in (self.problem, self.coarse)]}

    def restore(self, state: dict[str, object]) -> None:
        """Take over a worker's :meth:`state` of this move."""
        self.front = state["front"]  # type: ignore[assignment]
        self.solved = state["solved"]  # type: ignore[assignment]
        self.backend = str(state["backend"])
        self.warm = state["warm"]  # type: ignore[assignment]
        self.coarse_solved = state["coarse_solved"]  # type: ignore[assignment]
        self.coarse_backend = str(state["coarse_backend"])
        self.fallbacks = state["fallbacks"]  # type: ignore[assignment]
        self.coarse_fallbacks = state["coarse_fallbacks"]  # type: ignore[assignment]
        # the floor retry's hint (energy_optimal.Reuse.floor_hint): the next solve of
        # the move tries it first, as in a serial run
        hints: tuple[Any, Any] = state["floor_hint"]  # type: ignore[assignment]
        self.reuse.floor_hint = hints[0]
        if self.coarse_reuse is not None:
            self.coarse_reuse.floor_hint = hints[1]
        # the laws the fast solver answered with jerk rows (Reuse.neighbour_laws: the next
        # point's start) and the T_min passes the worker ran (the solves' starts and
        # refusals): without them the caller's next solves of the move started elsewhere
        # than a serial run's (the weld cell, jerk on: 646.8430628818 against
        # 646.8430628718 J on one worker)
        laws: tuple[Any, Any] = state["neighbour_laws"]  # type: ignore[assignment]
        self.reuse.neighbour_laws = list(laws[0])
        if self.coarse_reuse is not None and laws[1] is not None:
            self.coarse_reuse.neighbour_laws = list(laws[1])
        known: list[dict[bool, Any]] = state["minimum_times"]  # type: ignore[assignment]
        for prob, outcomes in zip((self.problem, self.coarse), known, strict=True):
            for jerk, outcome in outcomes.items():
                if prob is not None and outcome is not None:
                    remember_minimum_time(prob, outcome, jerk=jerk)
        if state["t_min"] is not None:
            self._t_min = state["t_min"]  # type: ignore[assignment]
        if not state["searched"]:
            self.coarse = self.coarse_reuse = None

    @property
    def t_min(self) -> float:
        """The move's minimum time [s] (with its jerk limits; nan for a fixed move)."""
        if self._t_min is None:
            self._t_min = float(minimum_time(self.problem))
        return self._t_min

    def needs_solve(self, t: float) -> bool:
        """Whether :meth:`solve` at ``t`` would run a solve (no law kept for it)."""
        if self.fixed:
            return False
        base = self.base
        if (self.shape is None and abs(t - base.time) <= 1e-12 * t
                and base.time < FRONT_START * self.t_min):
            return False
        return not any(abs(k - t) <= 1e-9 * t for k in self.solved)

    def solve(self, t: float) -> Solution:
        if self.fixed:
            return self.base.solution
        # A move the controller runs closer to T_min than the front starts keeps the
        # controller's law at the controller's time: there the law is all but unique
        # (a MoveJ at the joints' limits is time-optimal on its line), and the solver
        # needs its slow retries.
        base = self.base
        if (self.shape is None and abs(t - base.time) <= 1e-12 * t
                and base.time < FRONT_START * self.t_min):
            return base.solution
        key = float(t)
        # a time within 1e-9 of one solved is that one (a split made again on fronts
        # whose energies only shifted lands there up to round-off)
        key = next((k for k in self.solved if abs(k - key) <= 1e-9 * key), key)
        if key not in self.solved:  # the front's points are the fallback's and the split's
            if self.problem.jerk_max is not None:
                # the jerk-limited T_min law is the fast solve's start (JERK_START): a
                # lazy one is computed now
                _ = self.t_min
            fixed = self.problem.with_(cycle_time=CycleTime.fixed(key))
            start = self._start(key) if self.warm[0] else None
            sol = _solve_from(fixed, start, self.reuse, self.backend, self.warm)
            if gave_up(sol, self.fallbacks) and STICKY_FALLBACK:
                # the fast solver gave up on this move: its next points go to the
                # reference directly (what the fallback would run anyway)
                self.backend = "ipopt"
            self.solved[key] = sol
        return self.solved[key]

    def _front(self, points: int, cap: float) -> Front:
        t_base = self.base.time
        lo = FRONT_START * self.t_min
        hi = min(cap, max(3.0 * self.t_min, 2.0 * t_base))
        times = [t_base] if lo >= hi else list(np.geomspace(lo, hi, max(points, 2)))
        if lo <= t_base <= cap:
            times.append(t_base)
        times = sorted(set(float(x) for x in times))
        if self.coarse is not None:
            for t in times:
                if not self._solve_coarse(t).ok:
                    # a point the coarse grid cannot answer: the whole front on the
                    # full grid (one front, one grid: their slopes are comparable)
                    self.coarse = None
                    self.coarse_solved.clear()
                    break
        if self.coarse is None:
            for t in times:
                self.solve(t)
        return self._from_solved()

    def _start(self, t: float) -> Profile | None:
        """A start for the full-grid solve at ``t``: the nearest search-grid law, carried."""
        if not self.coarse_solved or self.shape is not None:
            return None
        near = min((v for v in self.coarse_solved.values() if v.ok and v.profile is not None),
                   key=lambda v: abs(float(v.cycle_time) - t), default=None)
        if near is None or near.profile is None:
            return None
        return carried(near.profile, self.problem.s, t)

    def _solve_coarse(self, t: float) -> Solution:
        """The law at ``t`` on the search grid (a front point; never a plan's law)."""
        assert self.coarse is not None
        fixed = self.coarse.with_(cycle_time=CycleTime.fixed(float(t)))
        sol = energy_optimal.solve(fixed, reuse=self.coarse_reuse, backend=self.coarse_backend,
                                   acceptable=ACCEPTABLE_SOLVES)
        if not sol.ok and self.coarse_backend == "ipopt":
            sol = energy_optimal.solve(fixed, reuse=self.coarse_reuse,
                                       acceptable=ACCEPTABLE_SOLVES)
        if gave_up(sol, self.coarse_fallbacks) and STICKY_FALLBACK:
            self.coarse_backend = "ipopt"
        self.coarse_solved[float(t)] = sol
        return sol

    def shaped(self, shape: AirShape, straight: Solution, points: int) -> _Move:
        """The move on its shaped path, its front the straight one's shifted.

        The shape was chosen at one time T (``shape.solution``); its front is modelled
        as the straight front plus the energy the shape saves at T (both solved), which
        spares the shaped path a front of its own (:data:`SHIFTED_SHAPE_FRONT`); points
        below the shaped path's :data:`FRONT_START` T_min are left out.
        """
        cap = self.front.t_hi
        if not SHIFTED_SHAPE_FRONT:
            return _Move(self.base, shape.problem, points, cap, shape)
        out = _Move(self.base, shape.problem, 0, cap, shape, front=self.front,
                    lazy_t_min=LAZY_SHAPED_T_MIN)
        t = float(shape.solution.cycle_time)
        out.solved[t] = shape.solution
        delta = float(shape.solution.energy) - float(straight.energy)
        # the straight front's points from 1.3 T_min of the shaped path on (of the
        # straight one, where that is not computed: LAZY_SHAPED_T_MIN)
        low = out._t_min if out._t_min is not None else self.t_min
        keep = self.front.times >= FRONT_START * low
        if self.coarse_solved and np.count_nonzero(keep) >= 2:
            # a search-grid front anchored at T already: shifted, its slopes unchanged
            out.front = Front(self.front.times[keep], self.front.energies[keep] + delta)
            return out
        times = np.append(self.front.times[keep], t)
        energies = np.append(self.front.energies[keep] + delta, float(shape.solution.energy))
        order = np.argsort(times)
        times, energies = times[order], energies[order]
        ok = np.concatenate([[True], np.diff(times) > 1e-9 * times[1:]])
        out.front = Front(times[ok], energies[ok])
        return out

    def refine(self) -> None:
        """Rebuild the front from every point solved so far (a split's points included)."""
        if not self.fixed:
            self.front = self._from_solved()

    def _from_solved(self) -> Front:
        if self.coarse_solved:
            return self._from_coarse()
        ts = [float(v.cycle_time) for v in self.solved.values() if v.ok]
        es = [float(v.energy) for v in self.solved.values() if v.ok]
        if not ts and self.base.time < FRONT_START * self.t_min:
            # no room above 1.3 T_min: the move keeps the controller's law and time
            return Front(np.array([self.base.time]), np.array([self.base.energy]))
        if not ts:
            raise MethodFailed("energy_optimal", f"{self.base.move.source}: no point of the "
                               "move's energy-time front could be solved")
        order = np.argsort(ts)
        t_arr, e_arr = np.array(ts)[order], np.array(es)[order]
        keep = np.concatenate([[True], np.diff(t_arr) > 1e-9 * t_arr[1:]])
        return Front(t_arr[keep], e_arr[keep])

    def _from_coarse(self) -> Front:
        """The search grid's front, shifted onto the full grid's energies.

        The coarse front's energies sit above the fine ones (the coarser quadrature:
        0.2-0.5 J on the bench's air moves at 40 points against 300, varying a little
        with T); the offset is the mean of (fine − coarse model) over
        the full-grid laws solved inside the front's range (0 before any). A constant
        shift leaves the slopes, and so every split, as they are: it only makes the
        model's energies comparable with the solved ones.
        """
        sols = sorted(self.coarse_solved.values(), key=lambda v: float(v.cycle_time))
        t_arr = np.array([float(v.cycle_time) for v in sols])
        e_arr = np.array([float(v.energy) for v in sols])
        keep = np.concatenate([[True], np.diff(t_arr) > 1e-9 * t_arr[1:]])
        front = Front(t_arr[keep], e_arr[keep])
        gaps = [float(v.energy) - front.energy(float(v.cycle_time))
                for v in self.solved.values()
                if v.ok and front.t_lo <= float(v.cycle_time) <= front.t_hi]
        delta = float(np.mean(gaps)) if gaps else 0.0
        return Front(front.times, front.energies + delta)


def _searched_problem(problem: Problem) -> Problem:
    """The problem a search grid samples: without its jerk rows (:data:`JERK_FREE_SEARCH`)."""
    if JERK_FREE_SEARCH and problem.jerk_max is not None:
        return problem.with_(jerk_max=None)
    return problem


def _fixed(mb: MoveBaseline, process: str) -> bool:
    """Whether a move keeps the controller's law: a process move at its speeddata.

    Under ``"programmed"`` a process move without a band keeps its law (the process
    dictates its speed); a banded one moves inside its band either way.
    """
    step = mb.move.step
    banded = isinstance(step, Process) and step.band is not None
    return mb.move.kind == "process" and process == "programmed" and not banded


def _working_moves(bl: Baseline, points: int, process: str = "free",
                   search: int | None = None, workers: int = 1) -> list[_Move]:
    """Every move's problem and front; each front ends where the others' T_min leave.

    The free moves' fronts are solved on ``workers`` processes (:func:`fork_map`).
    """
    moves_time = bl.cycle_time - sum(w.duration for w in bl.waits)  # the idle is free
    fixed = [_fixed(mb, process) for mb in bl.moves]
    # a fly-by move's problem depends on the process mode (MoveBaseline.problem_for)
    problems = [mb.problem_for(process) for mb in bl.moves]
    free = [i for i, f in enumerate(fixed) if not f]
    if PARALLEL_T_MIN and workers > 1 and len(free) > 1:
        # the T_min passes on the workers, their outcomes kept here (the solves' starts)
        found = fork_map(lambda i: minimum_time_of(bl.moves[i].problem), free, workers)
        for i, got in zip(free, found, strict=True):
            remember_minimum_time(bl.moves[i].problem, got)
    lows = [mb.time if f else float(minimum_time(mb.problem))
            for mb, f in zip(bl.moves, fixed, strict=True)]
    # decide T_min once: a move's own problem's is its low already
    t_mins = [lows[i] if problems[i] is mb.problem else None
              for i, mb in enumerate(bl.moves)]
    caps = [moves_time - (sum(lows) - lows[i]) for i in range(len(lows))]

    def build(i: int) -> _Move:
        return _Move(bl.moves[i], problems[i], points, caps[i], fixed=fixed[i],
                     search=search, t_min=None if fixed[i] else t_mins[i])

    if workers <= 1 or len(free) <= 1:
        return [build(i) for i in range(len(bl.moves))]
    states = dict(zip(free, fork_map(lambda i: build(i).state(), free, workers),
                      strict=True))
    return [_Move(mb, problems[i], points, caps[i], search=search, state=states[i])
            if i in states else build(i) for i, mb in enumerate(bl.moves)]


def segment_fronts(bl: Baseline, points: int = 5, process: str = "free",
                   search_grid: int | None = None) -> list[Front]:
    """The energy–time front of every move of the baseline (straight air moves).

    ``search_grid``: solve the points on that many of each move's grid points (see
    :attr:`Options.search_grid`; default the full grid).
    """
    return [m.front for m in _working_moves(bl, points, process, search_grid)]


def _standstills(bl: Baseline) -> list[WaitBaseline]:
    return [*bl.waits, bl.idle]


def optimise(bl: Baseline, options: Options | None = None) -> ProgramPlan:
    """Optimise the program at the baseline's cycle time (see the module).

    Raises:
        MethodFailed: a move's front or law could not be solved.
    """
    opt = options or Options()
    total = bl.cycle_time
    stills = _standstills(bl)
    work = _working_moves(bl, opt.points, opt.process, opt.search_grid, opt.workers)
    stages = [Stage("baseline", bl.energy, total)]

    # 1. time allocation, waits held under servo
    # with jerk limits every move starts on a controller tick (program.ticks): the idle
    # keeps the room that needs
    jerk = any(mb.problem.jerk_max is not None for mb in bl.moves)
    room = tick_reserve(bl.resolved.items, bl.moves[0].move.robot.sample_time) if jerk else 0.0
    held = _plan_waits(bl, stills, work, total, brakes=False, reserve=room)
    plan_a = _realise(bl, work, held, workers=opt.workers)
    # once more on fronts that now hold the solved split's points, where they matter
    for w in work:
        w.refine()
    refined = _realise(bl, work, _plan_waits(bl, stills, work, total, brakes=False,
                                             reserve=room), plan_a,
                       workers=opt.workers)
    plan_a = _best(plan_a, refined) if (plan_a or refined) else None
    # the controller's split with energy-optimal laws: its points are on the fronts
    fallback = _realise(bl, work, ([mb.time for mb in bl.moves],
                                   [WaitPlan(w, w.duration, False, w.energy) for w in stills],
                                   float("nan")), workers=opt.workers)
    if jerk and plan_a is not None and fallback is not None and not _alignable(fallback):
        # the controller's split keeps the baseline's idle, no room for the ticks: with
        # jerk limits a plan that can be laid on them comes first
        fallback = None
    plan = (_best(plan_a, fallback) if plan_a is not None or fallback is not None
            else _as_baseline(bl, work))
    if plan.energy > bl.energy:
        plan = _as_baseline(bl, work)
    split = "equal marginal" if plan is plan_a else "controller"
    stages.append(Stage("time_allocation", plan.energy, plan.cycle_time))

    # 2. air shapes at the allotted times
    if opt.air_shapes:
        shaped = list(plan.moves)
        air = [i for i, mp in enumerate(plan.moves) if mp.move.kind == "air"]
        found = fork_map(lambda i: _shape_found(plan.moves[i], opt), air, opt.workers)
        for i, got in zip(air, found, strict=True):
            mp = plan.moves[i]
            shape = None if got is None else _rebuilt(mp, got)
            if shape is not None and shape.solution.ok and shape.energy < mp.energy:
                shaped[i] = MovePlan(mp.baseline, shape.problem, shape.solution, mp.front,
                                     shape)
                work[i] = work[i].shaped(shape, mp.solution, opt.points)
        plan = ProgramPlan(bl, shaped, plan.waits, multiplier=plan.multiplier)
    stages.append(Stage("air_shapes", plan.energy, plan.cycle_time))

    # 3. waits: brakes, and where the slack goes
    if opt.brakes and bl.standstill.brakes:
        braked = _plan_waits(bl, stills, work, total, brakes=True, reserve=room)
        same = all(abs(t - m.time) <= 1e-9 * t for t, m in zip(braked[0], plan.moves,
                                                                strict=True))
        if same or _predicted_gain(work, plan, braked) > WAITS_MIN_GAIN * plan.energy:
            plan = _best(plan, _realise(bl, work, braked, plan, workers=opt.workers))
    # every move starts on a controller tick, where its re-check sampled it
    if jerk:
        plan = on_ticks(plan)
        if plan.energy > bl.energy:  # the ticks' standstills cost more than was saved
            plan = _as_baseline(bl, work)
    stages.append(Stage("waits", plan.energy, plan.cycle_time))
    return ProgramPlan(bl, plan.moves, plan.waits, stages, plan.multiplier, split)


def searched(n: int, search: int | None, jerk: bool = False) -> int | None:
    """The search grid used on a move of ``n`` grid points (``None``: its own grid).

    Only grids at least :data:`SEARCH_FACTOR` times finer than the search grid are
    searched on it; :data:`SEARCH_FACTOR_JERK` times for a problem with jerk rows
    (``jerk``), which the search leaves out (:data:`JERK_FREE_SEARCH`).
    """
    factor = SEARCH_FACTOR_JERK if jerk and JERK_FREE_SEARCH else SEARCH_FACTOR
    return search if search is not None and n >= factor * search else None


def _parts(mb: MoveBaseline) -> int:
    """The single moves a move is made of (a fly-by's parts, else 1).

    A fly-by's grid is its parts' grids joined (each at the program's grid, its blends
    a few points): it is searched on the search grid per part, and only where that is
    :data:`SEARCH_FACTOR` times coarser than its own. On pick_place_program.yaml at
    grid 100 its fly-bys (223 and 346 points, 3 parts each) were searched on 40 points
    in all: the 40-point laws broke a joint's acceleration limit between nodes (100.7 %
    at the sampled check), each fell back to IPOPT (0.9-2.2 s) and the front was solved
    on the full grid after all.
    """
    flyby = mb.move.flyby
    return 1 if flyby is None else len(flyby.parts)


def _predicted_gain(work: Sequence[_Move], plan: ProgramPlan, split: WaitSplit) -> float:
    """What the fronts say ``split`` saves against ``plan`` [J] (model against model)."""
    times, waits, _ = split
    now = sum(w.front.energy(m.time) for w, m in zip(work, plan.moves, strict=True))
    new = sum(w.front.energy(t) for w, t in zip(work, times, strict=True))
    return (now + sum(w.energy for w in plan.waits)) - (new + sum(w.energy for w in waits))


def _shape_found(mp: MovePlan, opt: Options) -> tuple[np.ndarray, Solution, float, int] | None:
    """:func:`_shape`'s answer in picklable parts (waypoints, law, straight energy, count)."""
    shape = _shape(mp, opt)
    if shape is None:
        return None
    return shape.waypoints, shape.solution, shape.straight_energy, shape.evaluations


def _rebuilt(mp: MovePlan, found: tuple[np.ndarray, Solution, float, int]) -> AirShape:
    """The shape of :func:`_shape_found`'s parts, its path and problem built again."""
    waypoints, sol, straight, count = found
    path = JointPath.from_waypoints(waypoints, n=mp.problem.path.n)
    return AirShape(waypoints, path, _shaped_problem(mp, path), sol, straight, count)


def _shaped_problem(mp: MovePlan, path: JointPath) -> Problem:
    """The air move's problem on a shaped joint path, at its allotted time."""
    base = mp.problem
    return Problem(PathDynamics.from_joint_path(mp.move.robot, path),
                   energy_model=base.energy_model, cycle_time=CycleTime.fixed(mp.time),
                   boundary="rest", min_speed=base.min_speed, limits=base.limits,
                   friction_range=base.friction_range, jerk_max=base.jerk_max)


def _shape(mp: MovePlan, opt: Options) -> AirShape | None:
    """The air move's best shape at its allotted time, its law on the full grid.

    With a search grid coarser than the move's the candidates are priced there and
    the best one is solved once on the full grid (its energy is that solve's; ``None``
    when the search found nothing better than the straight line on its grid).
    """
    n = mp.problem.path.n
    search = searched(n, opt.search_grid, mp.problem.jerk_max is not None)
    law = mp.solution.profile
    pricer: Callable[[Problem], Solution] | None = None
    base = mp.problem if search is None else _searched_problem(mp.problem)
    if MAJORISED_SHAPES and law is not None:
        try:
            shape = descend_air(mp.move.robot, np.asarray(mp.move.path.q[0]),
                                np.asarray(mp.move.path.q[-1]), mp.time, base,
                                start=mp.solution, solve=_neighbour_solver(mp.time),
                                bound=_carried_bound(mp.time), knots=opt.air_knots,
                                joints=opt.air_joints, boxes=opt.keep_out,
                                budget=opt.air_budget, n=search)
        except JoulepathError:
            if search is None or mp.problem.jerk_max is None:
                raise
            # with jerk rows a coarse search grid can leave no law at the allotted time
            # (its piecewise-constant s̈ rises by at most J Δt_c a node: jerk-limited laws
            # on coarse grids are slow, docs/programs.md), though the full grid has one,
            # the plan's: no shape is searched, the move keeps its straight line (a
            # 10-move cycle with jerk rows at grid 300 stopped here, search grid 40)
            return None
    elif search is not None and law is not None:
        pricer = (_carried_law(law, mp.time) if FROZEN_LAW_SEARCH
                  else _warm_pricer(law, mp.time))
    if not (MAJORISED_SHAPES and law is not None):
        shape = optimise_air(mp.move.robot, np.asarray(mp.move.path.q[0]),
                             np.asarray(mp.move.path.q[-1]), mp.time, base,
                             knots=opt.air_knots, joints=opt.air_joints,
                             boxes=opt.keep_out, budget=opt.air_budget, n=search,
                             pricer=pricer)
    if search is None:
        return shape
    if not shape.energy < shape.straight_energy:
        return None
    path = JointPath.from_waypoints(shape.waypoints, n=n)
    prob = _shaped_problem(mp, path)
    # the winner's law on the search grid: the start; after a search without the full
    # grid's jerk rows, the straight line's jerk-limited law carried over to the shape
    # (fresh shaped problems of the bench's four air moves, N = 300: 0.08-0.13 s from
    # it against 0.23-0.41 s cold, the same energies to 1e-9; one warm attempt
    # stagnated and cost 0.58 s with the cold chain after it)
    found = shape.solution.profile if base is mp.problem else law
    sol = _solve_from(prob, carried(found, path.s, mp.time) if found is not None else None)
    return AirShape(shape.waypoints, path, prob, sol, mp.energy, shape.evaluations + 1)


def _solve_from(fixed: Problem, start: Profile | None,
                reuse: energy_optimal.Reuse | None = None, backend: str = "fast",
                warm: list[bool] | None = None) -> Solution:
    """The energy-optimal law of ``fixed``, first tried fast from ``start`` (if any).

    A warm start that the fast solver does not answer costs only that attempt: the
    cold chain (its own retries, then the reference) follows as without it, and
    ``warm[0]`` (the caller's switch, if given) is set False so that the caller's next
    solves skip the warm attempt. Measured on pick_place_program.yaml (grid 100): the
    first air move's shape candidates failed warm at 12 of 13, each attempt 0.13-0.38 s
    before its cold solve.
    """
    if start is not None and WARM_START and backend == "fast":
        sol = energy_optimal.solve(fixed, warm_start=start, reuse=reuse, fallback=False,
                                   acceptable=ACCEPTABLE_SOLVES)
        if sol.ok:
            return sol
        if warm is not None:
            warm[0] = False  # this move's (or search's) next solves start cold
    sol = energy_optimal.solve(fixed, reuse=reuse, backend=backend,
                               acceptable=ACCEPTABLE_SOLVES)
    if not sol.ok and backend == "ipopt":  # the full chain, as before
        sol = energy_optimal.solve(fixed, reuse=reuse, acceptable=ACCEPTABLE_SOLVES)
    return sol


def carried(law: Profile, s: np.ndarray, duration: float) -> Profile:
    """A law carried over to another path of the same move: its progress σ = s / L kept.

    b is interpolated in σ and scaled by the length ratio², then the profile is
    rescaled to ``duration`` on the grid ``s`` (N,) (rest at both ends).
    """
    s0 = np.asarray(law.s, dtype=float)
    l0 = float(s0[-1] - s0[0])
    length = float(s[-1] - s[0])
    b = np.interp((s - s[0]) / length, (s0 - s0[0]) / l0, np.asarray(law.b, dtype=float))
    b = b * (length / l0) ** 2
    b[[0, -1]] = 0.0
    return Profile(s, b).scaled_to(duration)


def _warm_pricer(law: Profile, duration: float) -> Callable[[Problem], Solution]:
    """Solve a candidate from the plan's straight law carried over to it (:func:`carried`).

    The candidates are neighbours of the straight line: its law is a near start. A
    failed warm attempt is followed by the cold chain (:func:`_solve_from`); once that
    fell back to the reference (:func:`joulepath.program.sticky.gave_up`), the next
    candidates go to it directly (as :data:`joulepath.program.air_shape.STICKY_FALLBACK`).
    """
    backend = ["fast"]
    warm = [True]
    run = [0]

    def price(problem: Problem) -> Solution:
        start = carried(law, problem.s, duration) if warm[0] else None
        sol = _solve_from(problem, start, backend=backend[0], warm=warm)
        if gave_up(sol, run) and STICKY_FALLBACK:
            backend[0] = "ipopt"
        return sol

    return price


def _neighbour_solver(duration: float) -> Callable[[Problem, Solution], Solution]:
    """Solve a shape candidate from a neighbour's law carried over to it (:func:`carried`).

    As :func:`_warm_pricer`: a failed warm attempt is followed by the cold chain, and
    once they fell back to the reference (:func:`joulepath.program.sticky.gave_up`) the
    next candidates go to it directly.
    """
    backend = ["fast"]
    warm = [True]
    run = [0]

    def solve(problem: Problem, near: Solution) -> Solution:
        law = near.profile
        start = carried(law, problem.s, duration) if warm[0] and law is not None else None
        sol = _solve_from(problem, start, backend=backend[0], warm=warm)
        if gave_up(sol, run) and STICKY_FALLBACK:
            backend[0] = "ipopt"
        return sol

    return solve


def _carried_bound(duration: float) -> Callable[[Problem, Solution], float]:
    """The energy [J] of a solved law carried over to a candidate (inf: refused).

    The majorant of :func:`joulepath.program.air_shape.descend_air`
    (:func:`_carried_law`: re-checked against the candidate's limits, no solve).
    """

    def bound(problem: Problem, near: Solution) -> float:
        if near.profile is None:
            return math.inf
        sol = _carried_law(near.profile, duration)(problem)
        return float(sol.energy) if sol.ok else math.inf

    return bound


def _carried_law(law: Profile, duration: float) -> Callable[[Problem], Solution]:
    """Price a candidate path by the straight line's law carried over to it (:func:`carried`).

    No solve: on the full grid an upper bound of the candidate's energy-optimal energy
    wherever it meets the limits (a candidate where it breaks one is refused), equal to
    it at the straight line. A search on it (majorise–minimise, one round) can only move
    to shapes whose own optimum is cheaper still; the winner is then solved. Only the
    problem's own model is priced (the search needs no other).
    """

    def price(problem: Problem) -> Solution:
        prof = carried(law, problem.s, duration)
        check = verify(problem, prof)
        if not check.passed:
            return Solution("carried_law", Status.FAILED, "; ".join(check.violations))
        energy = profile_energy(problem.dynamics, prof, problem.energy_model).total
        return Solution("carried_law", Status.FEASIBLE, profile=prof,
                        cycle_time=prof.cycle_time, energy=energy, verification=check)

    return price


def _alignable(plan: ProgramPlan) -> bool:
    """Whether :func:`on_ticks` lays every move of ``plan`` on a controller tick."""
    return all(starts_on_ticks(on_ticks(plan)))


def _as_baseline(bl: Baseline, work: Sequence[_Move]) -> ProgramPlan:
    moves = [MovePlan(mb, mb.problem, mb.solution, w.front) for mb, w in zip(bl.moves, work,
                                                                             strict=True)]
    waits = [WaitPlan(w, w.duration, False, w.energy) for w in _standstills(bl)]
    return ProgramPlan(bl, moves, waits)


def _best(a: ProgramPlan | None, b: ProgramPlan | None) -> ProgramPlan:
    cands = [p for p in (a, b) if p is not None]
    if not cands:
        raise MethodFailed("energy_optimal", "no move's law could be solved at its time")
    return min(cands, key=lambda p: p.energy)


WaitSplit = tuple[list[float], list[WaitPlan], float]


def _plan_waits(bl: Baseline, stills: list[WaitBaseline], work: Sequence[_Move], total: float,
                *, brakes: bool, reserve: float = 0.0) -> WaitSplit:
    """Move times and standstills that minimise the fronts' energy at ``total``.

    ``reserve`` [s] of it is kept for the end-of-cycle idle (the ticks' room,
    :func:`~joulepath.program.ticks.tick_reserve`), whatever the fronts say.
    """
    still = bl.standstill
    delay = still.brake_delay
    fronts = [w.front for w in work]
    # The written waits keep at least their duration; the end-of-cycle idle (last) is
    # slack, free to go to the moves.
    written = [w.duration for w in stills[:-1]] + [0.0]
    short = [k for k, d in enumerate(written) if d < delay]
    subsets: list[tuple[int, ...]] = [()]
    if brakes:
        for r in range(1, min(MAX_EXTENDED, len(short)) + 1):
            subsets += list(itertools.combinations(short, r))
    best: tuple[float, WaitSplit] | None = None
    for sub in subsets:
        mins = [max(d, delay) if k in sub else d for k, d in enumerate(written)]
        on = [brakes and (k in sub or d >= delay) for k, d in enumerate(written)]
        marg = [w.braked_power if on[k] else w.hold_power for k, w in enumerate(stills)]
        # the cheapest standstill takes the slack; of equals the latest (the wait for
        # the next part rather than a wait inside the process)
        k_abs = len(marg) - 1 - int(np.argmin(marg[::-1]))
        avail = total - float(np.sum(mins)) - reserve
        if avail < sum(f.t_lo for f in fronts) - 1e-9:
            continue
        alloc = allocate(fronts, avail, price=float(marg[k_abs]))
        durations = list(mins)
        durations[k_abs] += alloc.leftover
        durations[-1] += reserve
        waits = []
        for k, w in enumerate(stills):
            b = brakes and durations[k] > delay and (on[k] or k == k_abs)
            waits.append(WaitPlan(w, durations[k], b,
                                  still.energy(durations[k], w.hold_power, w.braked_power, b)))
        cost = sum(f.energy(t) for f, t in zip(fronts, alloc.times, strict=True)) \
            + sum(w.energy for w in waits)
        if best is None or cost < best[0]:
            best = (cost, (list(alloc.times), waits, alloc.multiplier))
    if best is None:  # only the written program fits: keep its split
        return ([w.base.time for w in work],
                [WaitPlan(w, w.duration, False, w.energy) for w in stills], float("nan"))
    return best[1]


def _realise(bl: Baseline, work: Sequence[_Move], split: WaitSplit,
             previous: ProgramPlan | None = None, workers: int = 1) -> ProgramPlan | None:
    """Solve every move at its time; ``None`` if one fails.

    A move of ``previous`` on the same problem at the same time is taken as it is. The
    solves run on ``workers`` processes (:func:`fork_map`).
    """
    times, waits, mu = split
    need = [k for k, (w, t) in enumerate(zip(work, times, strict=True))
            if w.needs_solve(t) and not (
                previous is not None and previous.moves[k].problem is w.problem
                and abs(previous.moves[k].time - t) <= 1e-9 * t)]
    if workers > 1 and len(need) > 1:
        def one(k: int) -> dict[str, object]:
            work[k].solve(times[k])
            return work[k].state()

        for k, st in zip(need, fork_map(one, need, workers), strict=True):
            work[k].restore(st)
    moves = []
    for k, (w, t) in enumerate(zip(work, times, strict=True)):
        if previous is not None:
            old = previous.moves[k]
            if old.problem is w.problem and abs(old.time - t) <= 1e-9 * t:
                moves.append(old)
                continue
        sol = w.solve(t)
        if not sol.ok:
            return None
        moves.append(MovePlan(w.base, w.problem, sol, w.front, w.shape))
    # The solver meets each fixed time to its tolerance; the idle takes the difference so
    # that the cycle stays the baseline's.
    drift = sum(m.time for m in moves) - float(np.sum(times))
    idle = waits[-1]
    if abs(drift) > 0 and idle.duration - drift >= 0:
        d = idle.duration - drift
        still = bl.standstill
        waits = [*waits[:-1], WaitPlan(idle.baseline, d, idle.brakes,
                                       still.energy(d, idle.baseline.hold_power,
                                                    idle.baseline.braked_power, idle.brakes))]
    if not math.isfinite(sum(m.energy for m in moves)):
        return None
    return ProgramPlan(bl, moves, waits, multiplier=mu)
