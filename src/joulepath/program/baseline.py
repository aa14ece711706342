r"""The baseline: what the controller does with the program as written.

* ``MoveL`` / ``MoveC`` (process moves): the industrial method (constant TCP speed at the
  speeddata's v_tcp with trapezoidal ramps, slowed where a joint limit would be broken)
  on the move's own problem, from rest to rest. Where the speeddata's v_ori would be
  exceeded the constant speed is v_ori / max |ω'(s)| instead (ω'(s) the TCP's angular
  rate per metre), and v_ori is a cap of the move's path box, so every law of the move
  keeps |ω| ≤ v_ori.
* ``MoveJ`` / ``MoveAbsJ`` (air moves): synchronised joint interpolation, every joint on
  the same normalised trapezoid so that they start and stop together. Along the joint
  line q(s) = q0 + s (q1 − q0)/L (s the joint-space chord [rad], L = |q1 − q0|) joint j
  moves at |q̇_j| = ṡ D_j / L (D_j = |q1_j − q0_j|), so the path speed and acceleration
  are capped by the joint that is the slowest in that respect:

  .. math::  V = \min_j v_j L / D_j, \qquad A = \min_j a_j L / D_j

  with the joints' velocity and acceleration limits v_j, a_j, and V is lowered further
  so that the TCP never exceeds the speeddata's v_tcp (the controller scales MoveJ to
  the programmed TCP speed). The duration is the trapezoid's, L/V + V/A (or 2√(L/A) when
  the move is too short to reach V); the industrial planner builds exactly that law on
  the grid (and slows it where a torque limit would be broken).
* **Fly-by** moves (:mod:`.flyby`: moves joined at their zones): one
  industrial law through the chain (:func:`flyby_baseline`): the planner's ramp
  acceleration is 1 in the chain's coordinate σ (each part's own controller ramp), and
  its speed caps per node are each part's (:func:`flyby_caps`): v_tcp (and v_ori) on a
  process part, the synchronised joint move's path speed V on an air part, √cap linear
  in σ through each blend. The controller does not stop at the corner.
* ``WaitTime``: the robot stands under servo control for the written time, drawing
  :meth:`Standstill.holding_power`; events take no time; ``GripLoad`` changes the
  payload of the moves after it (already applied by :mod:`.resolve`).

The baseline's total is the program's cycle time (``cycle_time: {kind: industrial}``);
a cell takt longer than that adds an idle wait at the end of the cycle, at the final
pose.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from time import perf_counter
from typing import Any

import numpy as np

from joulepath.dynamics import PathDynamics
from joulepath.energy import EnergyModel
from joulepath.profile import Profile
from joulepath.program.model import Source, Wait
from joulepath.program.parallel import fork_map
from joulepath.program.resolve import (
    ResolvedMove,
    ResolvedProgram,
    ResolvedWait,
    StepError,
    StepInfeasible,
)
from joulepath.program.settle import with_settles
from joulepath.program.standstill import Standstill
from joulepath.timelaw.methods import industrial, topp
from joulepath.timelaw.methods._industrial_planner import NotConverged, PlanInfeasible, Planner
from joulepath.timelaw.path_box import PathBox, caps_from_limits, jerk_ramp_length, ramps_of
from joulepath.timelaw.problem import CycleTime, Problem
from joulepath.timelaw.solution import Solution, Status, evaluate


class SolvedMove:
    """A move priced by one solution: its duration and energy are the solution's.

    Subclasses (dataclasses) declare the ``solution`` field.
    """

    solution: Solution

    @property
    def time(self) -> float:
        """Duration [s]."""
        return float(self.solution.cycle_time)

    @property
    def energy(self) -> float:
        """Energy under the program's model [J]."""
        return float(self.solution.energy)


@dataclass(frozen=True, eq=False)
class MoveBaseline(SolvedMove):
    """A move's baseline: its problem, the speed and ramp used, the solution.

    A fly-by move also carries ``control`` (the problem with the controller's speed caps
    its baseline law was planned on) and ``free_problem`` (its problem when unbanded
    process moves may run at any speed, ``Options.process = "free"``); ``problem`` keeps
    its unbanded process parts at their speeddata (:func:`flyby_problem`).
    """

    move: ResolvedMove
    problem: Problem
    speed: float
    acceleration: float | None
    solution: Solution
    control: Problem | None = None
    free_problem: Problem | None = None

    def problem_for(self, process: str) -> Problem:
        """The problem the optimisation solves for ``process`` (``"free"``/``"programmed"``)."""
        if process == "free" and self.free_problem is not None:
            return self.free_problem
        return self.problem


@dataclass(frozen=True, eq=False)
class WaitBaseline:
    """A wait held under servo: duration [s], holding and braked power [W], energy [J]."""

    wait: ResolvedWait
    duration: float
    hold_power: float
    braked_power: float

    @property
    def energy(self) -> float:
        """Energy of the written wait held under servo [J]."""
        return self.hold_power * self.duration


@dataclass(frozen=True, eq=False)
class Baseline:
    """The controller-like run of the whole program.

    Attributes:
        resolved: the resolved program.
        moves: one record per move, in order.
        waits: one record per wait, in order.
        idle: the end-of-cycle idle (duration 0 when the takt is the program's time).
        model: the energy model.
        standstill: the standstill model.
    """

    resolved: ResolvedProgram
    moves: list[MoveBaseline]
    waits: list[WaitBaseline]
    idle: WaitBaseline
    model: EnergyModel
    standstill: Standstill

    @property
    def program_time(self) -> float:
        """Moves and written waits [s]: the program's own cycle time."""
        return sum(m.time for m in self.moves) + sum(w.duration for w in self.waits)

    @property
    def cycle_time(self) -> float:
        """The cycle time including the end idle [s]."""
        return self.program_time + self.idle.duration

    @property
    def energy(self) -> float:
        """Energy of one cycle [J]."""
        return (sum(m.energy for m in self.moves) + sum(w.energy for w in self.waits)
                + self.idle.energy)


def orientation_speed(move: ResolvedMove) -> float | None:
    """The process move's v_ori [rad/s] (speeddata), or ``None`` (none, or an air move)."""
    v = getattr(move.step, "orientation_speed", None)
    if move.kind != "process" or v is None or not math.isfinite(v) or v <= 0:
        return None
    return float(v)


def omega_rate(move: ResolvedMove) -> np.ndarray:
    """|ω'(s)| of the move: the TCP's angular rate per unit path length, (N,) [rad/m].

    ω = J_ω(q) q'(s) ṡ (the angular rows of the geometric Jacobian), so the rate is
    |J_ω(q) q'(s)| at every node, whatever path (line, arc, blended polyline) it is.
    """
    jac = np.array([move.robot.jacobian(q)[3:] for q in move.path.q])  # (N, 3, dof)
    w = np.einsum("nij,nj->ni", jac, np.asarray(move.path.dq))
    return np.asarray(np.linalg.norm(w, axis=1))


def with_jerk(problem: Problem, jerk: np.ndarray | None) -> Problem:
    """``problem`` with the joint jerk limits ``jerk`` (dof,) [rad/s³] (``None``: as it is).

    The one place a program's move problems get their jerk rows: every later problem of
    the move (fronts, fixed-time solves, search grids, air shapes) derives from these.
    """
    return problem if jerk is None else problem.with_(jerk_max=np.asarray(jerk, dtype=float))


def move_problem(move: ResolvedMove, model: EnergyModel, min_speed: float = 0.0,
                 jerk: np.ndarray | None = None) -> Problem:
    """The move's rest-to-rest time-law problem (free cycle time).

    A process move's band and its speeddata's v_ori are its path box: v_min² ≤ b ≤ v_max²
    and b ≤ (v_ori / |ω'(s)|)² at every node (|ω| = |ω'(s)| ṡ ≤ v_ori). ``jerk``: the
    joint jerk limits (dof,) [rad/s³] the move is planned with (:func:`with_jerk`), or
    ``None``.

    Raises:
        StepInfeasible: the limits keep the TCP below the band's minimum away from the
            stops.
    """
    return with_jerk(_move_problem(move, model, min_speed), jerk)


def _move_problem(move: ResolvedMove, model: EnergyModel, min_speed: float) -> Problem:
    dyn = PathDynamics.from_joint_path(move.robot, move.path)
    prob = Problem(dyn, energy_model=model, boundary="rest", min_speed=min_speed)
    band = getattr(move.step, "band", None)
    v_ori = orientation_speed(move)
    if move.kind != "process" or (band is None and v_ori is None):
        return prob
    omega = omega_rate(move) if v_ori is not None else np.zeros(prob.path.n)
    if band is None:
        n = prob.path.n
        hi = caps_from_limits(n, np.full(n, np.inf), omega, None, v_ori)
        return prob.with_(path_box=PathBox(np.zeros(n), hi, np.inf, np.zeros(n),
                                           np.full(n, np.inf), omega, None, v_ori))
    return prob.with_(path_box=band_box(prob, band.min, band.max, move, omega, v_ori))


def band_box(problem: Problem, v_min: float, v_max: float, move: ResolvedMove,
             omega: np.ndarray | None = None, v_ori: float | None = None) -> PathBox:
    """A process speed band v_min ≤ ṡ ≤ v_max on a rest-to-rest move as a path box.

    The minimum is relaxed over the shortest ramps from and to the stops
    (:func:`joulepath.timelaw.path_box.ramps_of`), as the scenario's path bands are.
    ``omega`` (|ω'(s)|, (N,) [rad/m]) and ``v_ori`` [rad/s] add the orientation speed cap.
    """
    n = problem.path.n
    lo, hi = np.full(n, float(v_min)), np.full(n, float(v_max))
    w = np.zeros(n) if omega is None else np.asarray(omega, dtype=float)
    box = PathBox(np.zeros(n), caps_from_limits(n, hi, w, None, v_ori), np.inf,
                  lo, hi, w, None, v_ori, (), tuple(["move"] * n))
    if v_min <= 0:
        return box
    fastest, _ = topp.topp(problem.with_(path_box=box), 0.0, 0.0)
    if fastest is None:
        return box.with_floor(np.where(np.arange(n) % (n - 1) == 0, 0.0, lo**2), ())
    b_lo, ramps, k = ramps_of(problem.s, fastest.b, lo, True,
                              jerk_ramp_length(problem, float(v_min), fastest.b))
    if k >= 0:
        raise StepInfeasible(move.source, f"process speed band: the limits allow at most "
                             f"{float(np.sqrt(max(fastest.b[k], 0.0))):.4g} m/s at "
                             f"s = {problem.s[k]:.4g} m, below its minimum {v_min:.4g} m/s")
    return box.with_floor(b_lo, ramps)


def joint_move_caps(move: ResolvedMove) -> tuple[float, float]:
    """Path speed V [rad/s] and acceleration A [rad/s²] of the synchronised joint move.

    See the module: the joints' limits scaled to the joint line, V lowered so that the
    TCP stays at or below the programmed v_tcp.
    """
    path = move.path
    lim = move.robot.limits
    unit = np.abs(np.asarray(path.dq[0]))  # D_j / L, constant along the line
    moving = unit > 1e-12
    v = float((lim.qd_max[moving] / unit[moving]).min())
    a = float((lim.qdd_max[moving] / unit[moving]).min())
    if move.speed is not None and math.isfinite(move.speed):
        v = min(v, move.speed / tcp_speed_factor(move))
    return v, a


def tcp_speed_factor(move: ResolvedMove) -> float:
    """Largest TCP speed per unit path speed along the move, max |dp/ds| [m/rad]."""
    jac = np.array([move.robot.jacobian(q)[:3] for q in move.path.q])  # (N, 3, dof)
    dp = np.einsum("nij,nj->ni", jac, np.asarray(move.path.dq))
    return float(np.linalg.norm(dp, axis=1).max())


def baseline(resolved: ResolvedProgram, model: EnergyModel, *,
             standstill: Standstill | None = None, cycle_time: float | None = None,
             min_speed: float = 0.0, jerk: np.ndarray | None = None,
             workers: int = 1) -> Baseline:
    """Time and price the program as the controller runs it.

    Args:
        resolved: the resolved program.
        model: the energy model.
        standstill: the standstill model (default :class:`Standstill`).
        cycle_time: the cell's takt [s], or ``None`` (the program's own time).
        min_speed: δ of the moves' problems [m/s].
        jerk: joint jerk limits (dof,) [rad/s³] every move is planned with, or ``None``
            (none). With them the controller's laws have S-curve ramps
            (:func:`joulepath.timelaw.methods.industrial.solve`) and every problem the
            optimisation solves carries the jerk rows.
        workers: processes for the stop-to-stop moves' controller laws
            (:func:`~joulepath.program.parallel.fork_map`; the same baseline on any number).

    Raises:
        StepError: a move the controller's law cannot run (named by its source line).
        StepInfeasible: a takt shorter than the program's own time.
    """
    still = standstill or Standstill()
    if jerk is not None:  # two steps from rest in one sample at a stop: one sample apart
        resolved = with_settles(resolved)
    # the stop-to-stop moves' problems here (a band the limits cannot reach is refused
    # here, by name), their controller laws on the workers where there are several
    plain = [i for i, mv in enumerate(resolved.moves) if mv.flyby is None]
    probs = {i: move_problem(resolved.moves[i], model, min_speed, jerk) for i in plain}
    if workers > 1 and len(plain) > 1:
        laws = dict(zip(plain, fork_map(lambda i: _controller_law(resolved.moves[i], probs[i]),
                                        plain, workers), strict=True))
    else:
        laws = {i: _controller_law(resolved.moves[i], probs[i]) for i in plain}
    moves: list[MoveBaseline] = []
    for i, mv in enumerate(resolved.moves):
        if mv.flyby is not None:
            moves.append(flyby_baseline(mv, model, min_speed, jerk))
            continue
        prob = probs[i]
        sol, acc = laws[i]
        v = float(sol.info.get("speed", float("nan")))
        if not sol.ok:
            cls = StepInfeasible if sol.status == Status.INFEASIBLE else StepError
            raise cls(mv.source, f"the controller-like law failed: {sol.reason}")
        moves.append(MoveBaseline(mv, prob, v, acc, sol))
    waits = [WaitBaseline(w, float(w.step.duration),
                          still.holding_power(w.robot, w.q, model),
                          still.braked_power(w.robot, model)) for w in resolved.waits]
    last = resolved.moves[-1].robot if resolved.moves else None
    assert last is not None
    own = sum(m.time for m in moves) + sum(w.duration for w in waits)
    idle_time = 0.0
    if cycle_time is not None:
        if cycle_time < own * (1 - 1e-9):
            src = resolved.program.steps[0].source
            slow = ""
            if jerk is not None:  # say which moves the jerk limits lengthen most
                worst = sorted(moves, key=lambda m: -m.time)[:3]
                slow = (" with every move jerk-limited (S-curve ramps; the longest: "
                        + ", ".join(f"{m.move.name} {m.time:.3f} s" for m in worst)
                        + "; 'limits: {jerk: off}' plans without the jerk limits)")
            raise StepInfeasible(src, f"the cycle time {cycle_time:.6g} s is shorter than the "
                                 f"program as the controller runs it ({own:.6g} s{slow}); "
                                 "give at least that, or 'cycle_time: {kind: industrial}'")
        idle_time = max(cycle_time - own, 0.0)
    idle_step = Wait(idle_time, Source(resolved.program.name, 0, 1, "end-of-cycle idle"))
    idle_wait = ResolvedWait(idle_step, len(resolved.program.steps), resolved.end, last)
    idle = WaitBaseline(idle_wait, idle_time, still.holding_power(last, resolved.end, model),
                        still.braked_power(last, model))
    return Baseline(resolved, moves, waits, idle, model, still)


def _controller_law(mv: ResolvedMove, prob: Problem) -> tuple[Solution, float | None]:
    r"""The controller's law of a stop-to-stop move on its problem, and its ramp [m/s²].

    MoveJ: synchronised joint interpolation at its joint speed caps; MoveL/MoveC at their
    speeddata (the slower of v_tcp and v_ori); ``\T`` keeps the programmed duration.
    """
    duration = mv.step.duration
    # \T: the controller keeps the programmed duration instead of the speed.
    timed = prob if duration is None else prob.with_(cycle_time=CycleTime.fixed(duration))
    acc: float | None
    if mv.kind == "air":
        v, acc = joint_move_caps(mv)
        return industrial.solve(timed, speed=None if duration else v, acceleration=acc), acc
    fastest = mv.speed is None or not math.isfinite(mv.speed)  # vmax
    speed = mv.speed
    w_max = float(prob.path_box.omega_rate.max()) if (
        prob.path_box is not None and prob.path_box.orientation_speed is not None
        and prob.path_box.omega_rate.size) else 0.0
    if w_max > 0 and not fastest:
        # the controller runs the move at the slower of v_tcp and v_ori: a constant
        # speed at which the orientation turns at most at v_ori where it turns
        # fastest (the interpolated orientation's rate |ω'| varies along the move)
        assert prob.path_box is not None and prob.path_box.orientation_speed
        assert mv.speed is not None
        speed = min(float(mv.speed), prob.path_box.orientation_speed / w_max)
    sol = industrial.solve(timed, speed=None if duration or fastest else speed)
    return sol, sol.info.get("ramp_acceleration")


#: Relative margin in b of a fly-by's floors below the controller's law (2 % in b, 1 %
#: in speed): a banded process part's floor is at most 0.98 b_ctrl next to its stops.
FLYBY_FLOOR_MARGIN = 2e-2

#: Least path speed inside a fly-by move whose process parts have a floor [σ units/s,
#: TCP-equivalent m/s]: 1 mm/s, so that the slowest law the floor allows is finite.
FLYBY_MIN_FLOOR = 1e-3


def _rates(move: ResolvedMove) -> tuple[np.ndarray, np.ndarray]:
    """|J_p q'(σ)| [m per unit σ] and |J_ω q'(σ)| [rad per unit σ] at every node, (N,) each."""
    jac = np.array([move.robot.jacobian(q) for q in move.path.q])  # (N, 6, dof)
    w = np.einsum("nij,nj->ni", jac, np.asarray(move.path.dq))
    return np.linalg.norm(w[:, :3], axis=1), np.linalg.norm(w[:, 3:], axis=1)


def _cap(limit: float | None, rate: np.ndarray) -> np.ndarray:
    """(limit / rate)² per node, inf where there is no limit or no motion."""
    out = np.full(rate.shape, np.inf)
    if limit is None or not math.isfinite(limit) or limit <= 0:
        return out
    moving = rate > 1e-12
    out[moving] = (limit / rate[moving]) ** 2
    return out


def _blend_through(cap: np.ndarray, move: ResolvedMove) -> np.ndarray:
    """√cap linear in σ through every blend, between its two end nodes' caps."""
    fb = move.flyby
    assert fb is not None
    s = np.asarray(move.path.s)
    out = cap.copy()
    top = float(cap[np.isfinite(cap)].max()) if np.isfinite(cap).any() else 1e12
    for a, b in fb.blends:
        ia = int(np.argmin(np.abs(s - a)))
        ib = int(np.argmin(np.abs(s - b)))
        va, vb = (math.sqrt(min(float(cap[k]), top)) for k in (ia, ib))
        inner = np.arange(ia + 1, ib)
        frac = (s[inner] - s[ia]) / max(s[ib] - s[ia], 1e-300)
        out[inner] = (va + frac * (vb - va)) ** 2
    return out


def flyby_caps(move: ResolvedMove,
               rates: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """The controller's cap on b = σ̇² at every node of a fly-by move, (N,) [s²].

    A process part: v_tcp, its band's maximum and v_ori (TCP speed |J_p q'| σ̇ and
    angular speed |J_ω q'| σ̇ at each node); an air part: the synchronised joint move's
    path speed V of the part alone (:func:`joint_move_caps`, scaled: σ̇ = ṡ / c); the
    blends: √cap linear in σ between their ends, and every blend also keeps the TCP
    speed at or below v_tcp linear in σ between the two parts' speeddata v_tcp (an air
    part's too: the controller keeps the speeddata's TCP speed through the corner, and
    √cap alone let the joint-space blend from a MoveJ at 1 m/s into a MoveL at 0.2 m/s
    run the TCP up to 1.53 × that in the weld cell).
    """
    fb = move.flyby
    assert fb is not None
    tcp, omega = rates if rates is not None else _rates(move)
    cap = np.full(move.path.n, np.inf)
    for i, (part, c) in enumerate(zip(fb.parts, fb.scales, strict=True)):
        on = fb.owner == i
        if part.kind == "air":
            v, _ = joint_move_caps(part)
            cap[on] = (v / c) ** 2
            continue
        band = getattr(part.step, "band", None)
        v_tcp = part.speed if part.speed is not None and math.isfinite(part.speed) else None
        if band is not None and v_tcp is not None:
            v_tcp = min(v_tcp, float(band.max))
        cap[on] = np.minimum(_cap(v_tcp, tcp[on]), _cap(orientation_speed(part), omega[on]))
    return _process_corners(_blend_through(cap, move), move, tcp, air=True)


def _part_v_tcp(part: ResolvedMove) -> float | None:
    """A part's programmed TCP speed [m/s] (a process part's band's maximum if lower)."""
    band = getattr(part.step, "band", None)
    v = part.speed if part.speed is not None and math.isfinite(part.speed) else None
    if band is not None and v is not None:
        v = min(v, float(band.max))
    return v


def _process_corners(cap: np.ndarray, move: ResolvedMove, tcp: np.ndarray,
                     air: bool = False) -> np.ndarray:
    """Caps of the blends between two process parts: the TCP speed at most v_tcp.

    The controller keeps the TCP speed, not σ̇, through a corner path: v linear in σ
    from one part's v_tcp to the next's, |J_p q'| σ̇ ≤ v at every inner node (the
    joint-space blend's |J_p q'| is not 1). ``tcp``: |J_p q'| per node, (N,). ``air``:
    the blends next to an air part too, with its speeddata's v_tcp (the controller's
    law; the optimisation leaves air parts free, so it leaves their blends free too).
    """
    fb = move.flyby
    assert fb is not None
    s = np.asarray(move.path.s)
    out = cap.copy()
    for k, (a, b) in enumerate(fb.blends):
        v_a, v_b = (_part_v_tcp(p) if p.kind == "process" or air else None
                    for p in fb.parts[k:k + 2])
        if v_a is None or v_b is None:
            continue
        inner = (s > a) & (s < b)
        v = v_a + (s[inner] - a) / max(b - a, 1e-300) * (v_b - v_a)
        out[inner] = np.minimum(out[inner], _cap(1.0, tcp[inner] / v))
    return out


def flyby_problem(move: ResolvedMove, model: EnergyModel, b_ctrl: np.ndarray,
                  min_speed: float = 0.0, process: str = "programmed",
                  dynamics: PathDynamics | None = None,
                  rates: tuple[np.ndarray, np.ndarray] | None = None) -> Problem:
    """The fly-by move's problem for the optimisation (free cycle time).

    Its path box on the process parts' nodes (the air parts and blends are free): a
    banded part keeps its band (its floor relaxed to the controller's law ``b_ctrl``
    (N,) where that is slower, next to the stops); an unbanded part under
    ``"programmed"`` keeps the controller's law exactly (b = ``b_ctrl`` on its nodes:
    lo = hi, fixed speeds the fast solver eliminates), under ``"free"`` only v_ori caps
    it.

    Why fixed and not a thin box: the first version kept such a part within
    [(1 − :data:`FLYBY_FLOOR_MARGIN`) b_ctrl, v_tcp²], which let its ramps run faster than
    the controller's (a law no speeddata expresses) and which the fast solver failed in
    at most front points (IPOPT then: the weld cell 132 s CPU, docs/program_speed.md).
    """
    fb = move.flyby
    assert fb is not None
    tcp, omega = rates if rates is not None else _rates(move)
    n = move.path.n
    lo, hi = np.zeros(n), np.full(n, np.inf)
    kept = np.zeros(n, dtype=bool)  # nodes of the parts that keep the controller's law
    for i, part in enumerate(fb.parts):
        on = (fb.owner == i) & ~fb.in_blend
        if part.kind == "air":
            continue
        band = getattr(part.step, "band", None)
        v_ori = _cap(orientation_speed(part), omega[on])
        if band is not None:
            hi[on] = np.minimum(_cap(float(band.max), tcp[on]), v_ori)
            floor = np.where(tcp[on] > 1e-12, float(band.min) ** 2
                             / np.maximum(tcp[on], 1e-300) ** 2, 0.0)
            lo[on] = np.minimum(floor, (1 - FLYBY_FLOOR_MARGIN) * b_ctrl[on])
        elif process == "programmed":
            kept |= on
        else:
            hi[on] = v_ori
    if (lo > 0).any() or kept.any():
        # a floor somewhere needs one everywhere inside (a law's time is ∫ ds/√b)
        lo = np.maximum(lo, FLYBY_MIN_FLOOR**2)
    # the kept parts' law is the controller's, node by node (lo = hi: fixed speeds)
    lo[kept] = hi[kept] = b_ctrl[kept]
    lo[[0, -1]] = 0.0
    dyn = dynamics or PathDynamics.from_joint_path(move.robot, move.path)
    delta = min_speed
    box = PathBox(lo, hi, np.inf, np.zeros(n), np.full(n, np.inf), omega, None, None, (),
                  tuple(["flyby"] * n))
    return Problem(dyn, energy_model=model, boundary="rest", min_speed=delta, path_box=box)


def part_factors(move: ResolvedMove, factors: Sequence[float]) -> np.ndarray:
    """A factor per part as one per node, (N,): linear in σ through every blend."""
    fb = move.flyby
    assert fb is not None
    f = np.asarray(factors, dtype=float)[fb.owner]
    s = np.asarray(move.path.s)
    for i, (a, b) in enumerate(fb.blends):
        inner = (s > a) & (s < b)
        f[inner] = factors[i] + (s[inner] - a) / max(b - a, 1e-300) * (factors[i + 1]
                                                                         - factors[i])
    return f


def flyby_law(move: ResolvedMove, control: Problem,
              scale: float | Sequence[float] = 1.0) -> Solution:
    """The controller's law through a fly-by move, its speed caps times ``scale``.

    ``control`` is the move's problem with the controller's caps on b
    (:attr:`MoveBaseline.control`); ``scale`` multiplies every part's speed alike (a
    speed override), or is one factor per part (the speeddata form: each part at its
    own speed; :func:`part_factors` through the blends). Each part's ramp is its controller ramp
    (:attr:`Flyby.accel`); inside a blend only the joint limits bound the path
    acceleration. The law is the industrial planner's (speed caps, forward and backward
    ramp passes, local acceleration caps where a limit would be broken).

    Raises:
        StepInfeasible: no law within the limits.
    """
    fb = move.flyby
    assert fb is not None and control.path_box is not None
    k = (np.full(move.path.n, float(scale)) if isinstance(scale, int | float)
         else part_factors(move, scale))
    caps = np.asarray(control.path_box.b_hi) * k**2
    prob = control.with_(path_box=PathBox(np.zeros(caps.shape[0]), caps))
    top = float(np.sqrt(caps[np.isfinite(caps)].max()))
    t0 = perf_counter()
    try:
        if prob.jerk_max is not None:
            planner, plan = _scurve_law(prob, fb.accel, top)
        else:
            planner = Planner(prob, "trapezoid", None)
            finite = fb.accel[np.isfinite(fb.accel)]
            ramp = float(finite.max()) if finite.size else 1.0
            acc = np.where(np.isfinite(fb.accel), fb.accel, 1e3 * ramp)
            planner.up = np.minimum(planner.up, acc)
            planner.dn = np.minimum(planner.dn, acc)
            plan, _ = planner.settle(top, float(acc.max()))
    except (PlanInfeasible, NotConverged) as e:
        raise StepInfeasible(move.source, "the controller-like law through the fly-by "
                             f"failed: {getattr(e, 'reason', e)}") from e
    return evaluate(prob, Profile(planner.s, plan.b), industrial.METHOD, Status.FEASIBLE,
                    solve_time=perf_counter() - t0, speed=top,
                    ramp="scurve" if planner.scurve else "trapezoid")


#: Ramp accelerations tried for a fly-by's S-curve law, as fractions of the parts'
#: largest controller ramp: the planner keeps the law below the caps over a window of
#: τ = A / J around each of them, so a ramp as steep as the trapezoid's (9.8 m/s² on an
#: air part, J ≈ 50 m/s³) slows the whole move to its slowest blend (pick_place
#: program, first move: 4.88 s against 1.33 s without jerk); the fastest is kept.
SCURVE_RAMP_FRACTIONS = (1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125)


def _scurve_law(prob: Problem, accel: np.ndarray, top: float) -> tuple[Planner, Any]:
    """The fastest jerk-limited industrial law through a fly-by over the ramps tried.

    Args:
        prob: the problem with the controller's caps and ``jerk_max``.
        accel: each interval's controller ramp (N − 1,) [σ units/s²], inf in the blends.
        top: the largest speed cap [σ units/s].

    Raises:
        PlanInfeasible, NotConverged: no ramp gave a law within the limits.
    """
    finite = accel[np.isfinite(accel)]
    ramp = float(finite.max()) if finite.size else 1.0
    best: tuple[float, Planner, Any] | None = None
    error: Exception | None = None
    for f in SCURVE_RAMP_FRACTIONS:
        a = f * ramp
        planner = Planner(prob, "scurve", None)
        acc = np.minimum(np.where(np.isfinite(accel), accel, a), a)
        planner.up = np.minimum(planner.up, acc)
        planner.dn = np.minimum(planner.dn, acc)
        try:
            plan, _ = planner.settle(top, a)
        except (PlanInfeasible, NotConverged) as e:
            error = e
            continue
        t = Profile(planner.s, plan.b).cycle_time
        if best is None or t < best[0]:
            best = (t, planner, plan)
    if best is None:
        assert error is not None
        raise error
    return best[1], best[2]


def flyby_baseline(move: ResolvedMove, model: EnergyModel,
                   min_speed: float = 0.0, jerk: np.ndarray | None = None) -> MoveBaseline:
    """The controller's run through a fly-by move: one law, no stop (see the module).

    ``jerk``: joint jerk limits (dof,) [rad/s³] (:func:`with_jerk`): the controller's law
    then has S-curve ramps and the optimisation's problems the jerk rows.

    Raises:
        StepError: the controller-like law failed (named by the first part's line).
    """
    fb = move.flyby
    assert fb is not None
    dyn = PathDynamics.from_joint_path(move.robot, move.path)
    plain = with_jerk(Problem(dyn, energy_model=model, boundary="rest",
                              min_speed=min_speed), jerk)
    n = move.path.n
    rates = _rates(move)
    caps = np.minimum(flyby_caps(move, rates), plain.b_max_velocity())
    control = plain.with_(path_box=PathBox(np.zeros(n), caps))
    sol = flyby_law(move, control)
    if not sol.ok:
        raise StepError(move.source, f"the controller-like law through the fly-by failed: "
                        f"{sol.reason}")
    assert sol.profile is not None
    b = np.asarray(sol.profile.b, dtype=float)
    prog = flyby_problem(move, model, b, min_speed, "programmed", dyn, rates)
    free = with_jerk(flyby_problem(move, model, b, min_speed, "free", dyn, rates), jerk)
    # under "programmed" a corner between two process parts keeps v_tcp as the
    # controller's corner path does (the process parts' own caps stop at the blends)
    corner = _process_corners(np.full(n, np.inf), move, rates[0])
    if prog.path_box is not None and np.isfinite(corner).any():
        prog = prog.with_(path_box=dataclasses.replace(
            prog.path_box, b_hi=np.minimum(prog.path_box.b_hi, corner)))
    prog = with_jerk(prog, jerk)
    return MoveBaseline(move, prog, float(sol.info.get("speed", math.nan)), 1.0, sol,
                        control, free)
