"""What a controller can express of the optimised program: one speeddata per move.

A speeddata program cannot carry a time law that varies inside a move; it carries one
v_tcp per move and the zones. :func:`speeddata_plan` chooses each move's speed so that the
controller's own law (:func:`joulepath.timelaw.methods.industrial.solve`: constant speed with
trapezoid ramps, limit-capped, the baseline's law) takes the move's planned time, on the
path the optimised program runs (the re-shaped joint path of a shaped air move; its
MoveAbsJ via points are then priced as one continuous move, as their fly-by zones
approximate; a fly-by move is priced by its controller law through the corners, its
process parts at their programmed speeds and its air parts at one override,
:func:`_flyby_move`). The speed is written in mm/s
rounded up to :data:`WRITTEN_DECIMALS` decimals (the move then ends a few µs early,
never late). The module is priced by that law at the written speed: each move's energy
is that law's energy under the program's energy model; the waits keep their planned
durations and brakes, and the end-of-cycle idle takes what is left of the cycle time.

Where no constant speed meets the planned time (the planned time is shorter than the
controller's fastest law, whose ramps are slower: the controller ramps a process move at
1 m/s², the energy-optimal law at what the joints allow), the move runs the controller's
fastest law; the idle absorbs the difference, and where it cannot, the other moves are
aimed at shorter times within what their own fastest laws allow (:func:`speeddata_plan`),
so that the module keeps the plan's cycle time (:attr:`SpeedPlan.cycle_time`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from joulepath.program.baseline import SolvedMove, flyby_law, joint_move_caps
from joulepath.program.optimize import MovePlan, ProgramPlan
from joulepath.program.parallel import fork_map
from joulepath.timelaw.methods import industrial
from joulepath.timelaw.problem import CycleTime
from joulepath.timelaw.solution import Solution

#: Decimals of the written v_tcp [mm/s] (:func:`joulepath.program.rapid_out.rapid_text`).
WRITTEN_DECIMALS = 3


@dataclass(frozen=True, eq=False)
class SpeedMove(SolvedMove):
    """A move of the speeddata module.

    Attributes:
        plan: the optimised move.
        v_tcp: the speeddata's TCP speed [m/s].
        solution: the controller-like law at that speed.
        on_time: whether it takes the planned time (else: the controller's fastest law).
        part_speeds: a fly-by move's v_tcp of every part [m/s] (``v_tcp`` is the
            first's); empty for the others.
        target: the time the speeddata form aims at [s]: the planned time, or shorter
            where other moves cannot keep theirs (:func:`speeddata_plan`).
        fastest: the controller's fastest law's time on the move [s].
    """

    plan: MovePlan
    v_tcp: float
    solution: Solution
    on_time: bool
    part_speeds: tuple[float, ...] = ()
    target: float = math.nan
    fastest: float = math.nan



@dataclass(frozen=True, eq=False)
class SpeedPlan:
    """The speeddata module priced by the controller-like law.

    Attributes:
        moves: one per move, in order.
        wait_energy: energy of the written waits as planned [J].
        wait_time: their total duration [s].
        idle_time: the end-of-cycle idle [s].
        idle_energy: its energy [J].
    """

    moves: list[SpeedMove]
    wait_energy: float
    wait_time: float
    idle_time: float
    idle_energy: float

    @property
    def energy(self) -> float:
        """Energy of one cycle [J]."""
        return sum(m.energy for m in self.moves) + self.wait_energy + self.idle_energy

    @property
    def cycle_time(self) -> float:
        """Moves, waits and idle [s]."""
        return sum(m.time for m in self.moves) + self.wait_time + self.idle_time


def _tcp_factor(mp: MovePlan) -> float:
    """Largest TCP speed per unit path speed on the move's path, max |J_p q'| [m per unit s]."""
    path = mp.problem.dynamics.path
    robot = mp.problem.dynamics.robot
    jac = np.array([robot.jacobian(q)[:3] for q in path.q])
    dp = np.einsum("nij,nj->ni", jac, np.asarray(path.dq))
    return float(np.max(np.linalg.norm(dp, axis=1)))


#: Largest speed override of a fly-by move's speeddata form (its caps times this²).
FLYBY_MAX_SCALE = 4.0


def _process_factor(mp: MovePlan, k: int) -> float:
    """The factor on the cap of process part k of a fly-by move.

    1 (its programmed speed), or with a band its planned mean TCP speed kept inside
    the band, over the programmed speed.
    """
    fb = mp.move.flyby
    assert fb is not None
    part = fb.parts[k]
    band = getattr(part.step, "band", None)
    v = part.speed if part.speed is not None and math.isfinite(part.speed) else None
    if band is None or v is None:
        return 1.0
    path = mp.move.path
    prof = mp.solution.profile
    assert prof is not None
    a = float(path.s[0]) if k == 0 else float(fb.corners[k - 1])
    b = float(fb.corners[k])
    t = np.interp([a, b], prof.s, prof.times)
    mean = (b - a) / max(float(t[1] - t[0]), 1e-12)  # σ is the TCP arc length here
    return float(np.clip(mean, band.min, min(band.max, FLYBY_MAX_SCALE * v))) / v


def _root(law: Callable[[float], Solution], lo: float, hi: float,
          target: float) -> tuple[float, Solution]:
    """The least k in [lo, hi] (to 1e-7 relative) whose law takes at most ``target`` [s].

    T(k) falls with k (T(hi) ≤ target is the caller's). Regula falsi in u = 1/k (where
    T is close to linear: the air parts' time ∝ 1/k, the rest fixed) with the Illinois
    rule (the retained end's residual halved), once a late law bounds it (geometric
    bisection of [1/hi, 1/lo] until then), and a geometric bisection step wherever
    two steps did not halve the bracket in log k; it stops at a bracket
    of 1e-7 in k or an on-time law within 1e-8 of the target (the bisection's bracket
    of 1e-7 in k is ~1e-7 in T). Each law is a planner run through the whole fly-by
    (the weld cell's: ~0.3 s CPU); the plain bisection this replaces needed 28 of them
    per move (docs/program_speed.md). Returns k (the bracket's upper end, whose law is
    on time, as the bisection's) and its law.
    """
    best = law(hi)
    u_on, u_late = 1.0 / hi, 1.0 / lo  # T(1/u_on) ≤ target < T(1/u_late)
    r_on = float(best.cycle_time) - target  # ≤ 0: the true residual at u_on
    g_late: float | None = None  # none yet: k = lo itself is never run
    g_on = r_on  # the residuals regula falsi uses (Illinois-weighted)
    side = 0
    width = math.log(u_late / u_on)
    for i in range(80):
        span = u_late - u_on
        if u_late / u_on - 1 < 1e-7 or -r_on <= 1e-8 * target:
            break
        mid = math.sqrt(u_on * u_late)  # the bisection step, geometric as before
        u = mid if g_late is None else (u_on * g_late - u_late * g_on) / (g_late - g_on)
        if i % 2 == 1:
            if math.log(u_late / u_on) > 0.5 * width:  # two steps that did not halve it
                u = mid
            width = math.log(u_late / u_on)
        u = min(max(u, u_on + 1e-9 * span), u_late - 1e-9 * span)
        cand = law(1.0 / u)
        f = float(cand.cycle_time) - target
        if f > 0:
            u_late, g_late = u, f
            if side == 1:
                g_on *= 0.5
            side = 1
        else:
            u_on, g_on, r_on, best = u, f, f, cand
            if side == -1 and g_late is not None:
                g_late *= 0.5
            side = -1
    return 1.0 / u_on, best


def _flyby_move(mp: MovePlan, target: float) -> SpeedMove:
    """A fly-by move with one speed per part, aimed at ``target`` [s].

    A process part keeps its programmed speed (with a band: its planned mean speed,
    inside the band); the air parts run at one override k of their synchronised joint
    speed, found by bisection so that the controller's law through the chain
    (:func:`joulepath.program.baseline.flyby_law`) takes the target time. If the air
    parts alone cannot make it (k up to :data:`FLYBY_MAX_SCALE`), every part is sped up
    by the same override on top; the fastest law if even that does not. Written: a
    process part's v_tcp, an air part's TCP speed at k V.
    """
    fb = mp.move.flyby
    control = mp.baseline.control
    assert fb is not None and control is not None
    proc = [1.0 if p.kind == "air" else _process_factor(mp, i)
            for i, p in enumerate(fb.parts)]

    def factors(k: float, extra: float = 1.0) -> list[float]:
        return [extra * (k if p.kind == "air" else proc[i]) for i, p in enumerate(fb.parts)]

    def bisect(law: Callable[[float], Solution], lo: float, hi: float) -> tuple[float, Solution]:
        return _root(law, lo, hi, target)

    def air_only(k: float) -> Solution:
        return flyby_law(mp.move, control, factors(k))

    def all_parts(x: float) -> Solution:
        return flyby_law(mp.move, control, factors(FLYBY_MAX_SCALE, x))

    top = FLYBY_MAX_SCALE
    fast = all_parts(top)
    on_time = fast.cycle_time <= target * (1 + 1e-9)
    if not on_time:
        k, extra, sol = FLYBY_MAX_SCALE, top, fast
    elif air_only(FLYBY_MAX_SCALE).cycle_time <= target * (1 + 1e-9):
        k, sol = bisect(air_only, 1e-3, FLYBY_MAX_SCALE)
        extra = 1.0
    else:
        k = FLYBY_MAX_SCALE
        extra, sol = bisect(all_parts, 1.0, top)
    f = factors(k, extra)
    speeds = []
    for i, part in enumerate(fb.parts):
        if part.kind == "air":
            v, _ = joint_move_caps(part)
            path = part.path
            jac = np.array([part.robot.jacobian(q)[:3] for q in path.q])
            tcp = float(np.max(np.linalg.norm(np.einsum("nij,nj->ni", jac,
                                                        np.asarray(path.dq)), axis=1)))
            speeds.append(f[i] * v * tcp)
        else:
            v_p = part.speed if part.speed is not None and math.isfinite(part.speed) else (
                float(sol.info.get("speed", math.nan)))
            speeds.append(f[i] * v_p)
    scale = 1e3 * 10.0**WRITTEN_DECIMALS
    written = tuple(math.ceil(v * scale) / scale for v in speeds)
    return SpeedMove(mp, written[0], sol, on_time, written, target, float(fast.cycle_time))


def _move(mp: MovePlan, target: float | None = None) -> SpeedMove:
    """The move in the speeddata form, aiming at ``target`` [s] (default its planned time)."""
    goal = mp.time if target is None else float(target)
    if mp.move.flyby is not None:
        return _flyby_move(mp, goal)
    acc = mp.baseline.acceleration if mp.move.kind == "air" else None
    fast = industrial.solve(mp.problem.with_(cycle_time=CycleTime.free()), acceleration=acc)
    fastest = float(fast.cycle_time) if fast.ok else math.nan
    timed = mp.problem.with_(cycle_time=CycleTime.fixed(goal))
    sol = industrial.solve(timed, acceleration=acc)
    on_time = sol.ok
    if not on_time:
        sol = fast
    if not sol.ok:  # the controller cannot run this path at all: its programmed law
        sol, on_time = mp.baseline.solution, False
    v = float(sol.info.get("speed", np.nan))
    if not on_time or not np.isfinite(v):
        return SpeedMove(mp, v, sol, on_time, target=goal, fastest=fastest)
    # process paths are parametrised by TCP arc length; an air move's by joint distance
    factor = 1.0 if mp.move.kind == "process" else _tcp_factor(mp)
    # the module writes mm/s with WRITTEN_DECIMALS: rounded up (never slower than
    # planned), and priced at the written speed
    scale = 1e3 * 10.0**WRITTEN_DECIMALS
    v_tcp = math.ceil(v * factor * scale) / scale
    at = industrial.solve(mp.problem.with_(cycle_time=CycleTime.free()), speed=v_tcp / factor,
                          acceleration=acc)
    if at.ok:
        sol = at
    return SpeedMove(mp, v_tcp, sol, on_time, target=goal, fastest=fastest)


#: Rounds of re-timing in :func:`speeddata_plan` (each re-solves the moves it speeds up).
RETIME_ROUNDS = 4


def _aimed(plans: list[MovePlan], targets: list[float | None],
           workers: int) -> list[SpeedMove]:
    """:func:`_move` of every plan at its target, on ``workers`` processes (:func:`fork_map`).

    The workers send back the speed move's own parts (its plan, which need not pickle,
    stays here).
    """
    def parts(k: int) -> tuple[float, Solution, bool, tuple[float, ...], float, float]:
        m = _move(plans[k], targets[k])
        return m.v_tcp, m.solution, m.on_time, m.part_speeds, m.target, m.fastest

    got = fork_map(parts, range(len(plans)), workers)
    return [SpeedMove(mp, *g) for mp, g in zip(plans, got, strict=True)]


def speeddata_plan(plan: ProgramPlan, workers: int = 1) -> SpeedPlan:
    """Price the per-move speeddata form of the plan (see the module).

    A move planned faster than the controller's fastest law (constant speed with ramps
    at the controller's ramp acceleration, 1 m/s² on a process move: the energy-optimal
    law accelerates at what the joints allow) runs that law; where the end-of-cycle idle
    cannot absorb the difference, the moves that are on time are aimed at shorter times,
    each in proportion to its slack (its planned time less its fastest law's), and
    planned waits longer than written go back towards their written duration, so that
    the form keeps the plan's cycle time whenever the moves' fastest laws and the
    written waits fit in it (always for a takt the baseline met: the baseline runs every
    move at the controller's law).

    ``workers``: processes for the moves' speeds (:func:`~joulepath.program.parallel.fork_map`;
    the same plan on any number: each move's speed depends on that move alone). On the
    weld cell (``joulepath program scenarios/programs/weld_cell_program.yaml``, its six
    fly-bys each a root search of the controller's law through the chain) this stage took
    3.9 s of the 15.3 s on two workers, all of it in the caller.
    """
    moves = _aimed(list(plan.moves), [None] * len(plan.moves), workers)
    still = plan.baseline.standstill
    delay = still.brake_delay
    written = list(plan.waits[:-1])
    durations = [w.duration for w in written]
    tol = 1e-9 * max(plan.cycle_time, 1.0)
    for _ in range(RETIME_ROUNDS):
        deficit = sum(m.time for m in moves) + sum(durations) - plan.cycle_time
        if deficit <= tol:
            break
        slack = [m.time - m.fastest if m.on_time and math.isfinite(m.fastest) else 0.0
                 for m in moves]
        slack = [max(x, 0.0) for x in slack]
        total = sum(slack)
        take = min(deficit, total)
        if take > tol:
            again = [k for k, x in enumerate(slack) if x > 0]
            aimed = _aimed([moves[k].plan for k in again],
                           [moves[k].time - take * slack[k] / total for k in again], workers)
            for k, m in zip(again, aimed, strict=True):
                moves[k] = m
            continue
        # no move can go faster: planned waits back towards their written duration
        for k, w in enumerate(written):
            cut = min(deficit, max(durations[k] - w.baseline.duration, 0.0))
            durations[k] -= cut
            deficit -= cut
        break
    waits = [dataclasses.replace(w, duration=d, energy=still.energy(
        d, w.baseline.hold_power, w.baseline.braked_power, w.brakes and d > delay))
        if d != w.duration else w for w, d in zip(written, durations, strict=True)]
    wait_time = sum(w.duration for w in waits)
    wait_energy = sum(w.energy for w in waits)
    own = sum(m.time for m in moves) + wait_time
    idle = plan.waits[-1]
    idle_time = max(plan.cycle_time - own, 0.0)
    idle_energy = still.energy(idle_time, idle.baseline.hold_power, idle.baseline.braked_power,
                               idle.brakes)
    return SpeedPlan(moves, wait_energy, wait_time, idle_time, idle_energy)
