r"""Every move of the optimised cycle starts on a tick of the controller's clock.

A move's law is re-checked (:func:`joulepath.timelaw.verify.verify`, the sampled jerk
included) on samples t = 0, Δt_c, 2 Δt_c, … from the move's own start. The cycle is one
uniform grid (:func:`joulepath.program.exports.cycle_trajectory`), so a move that starts
between two ticks is sampled at another phase — and a jerk-limited law's jerk rows bound
the steps of q̈ over windows on the law's own grid, exact only for the samples they were
checked on: shifted by a fraction of a period, the same law sampled up to 1.24 × a jerk
limit on the pick-and-place fly-bys (docs/programs.md, "Jerk in programs"). A controller
starts each move on its interpolation clock.

:func:`on_ticks` therefore moves the end of every standstill that a move follows (a
written wait, a one-sample settle, the brakes' wait) onto the controller's tick nearest
its planned end — within the standstill's minimum (its written duration, or the brake
delay where the brakes engage) — and the standstills after the last move (the
end-of-cycle idle first) take the difference, so the cycle time is unchanged. Every move
then starts on a tick; its samples on the cycle's clock are the ones its solve's re-check
saw. Each standstill changes by less than one period; the moves' starts can drift later
by up to one period per standstill before them (where the standstills sit at their
minimum and can only grow), which :func:`tick_reserve` bounds. A move
that meets another move with no standstill between (only without jerk limits: with them
:func:`~joulepath.program.settle.with_settles` puts one there) keeps the phase the move
before it leaves.

The standstills are held at rest, so this changes no move's law and only their
energy (a few ms at the holding power: ~0.04 J per move on the IRB 1600).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

from joulepath.program.resolve import Item, ResolvedMove, ResolvedWait
from joulepath.program.standstill import Standstill

if TYPE_CHECKING:  # optimize lays its plans on ticks with this module
    from joulepath.program.optimize import ProgramPlan, WaitPlan

__all__ = ["on_ticks", "starts_on_ticks", "tick_reserve"]

#: A time within this fraction of a period of a tick is on it (the durations' sums
#: round at ~1e-15 s).
ON_TICK = 1e-9


def _tick(t: float, period: float, up: bool) -> float:
    """The tick at or after (``up``) / at or before ``t`` [s]."""
    k = t / period
    near = round(k)
    if abs(k - near) <= ON_TICK:
        return near * period
    return (math.ceil(k) if up else math.floor(k)) * period


def on_ticks(plan: ProgramPlan, period: float | None = None) -> ProgramPlan:
    """``plan`` with every move that follows a standstill starting on a controller tick.

    Args:
        plan: the optimised program.
        period: the controller period Δt_c [s]; default the first move's robot's
            ``sample_time``.

    Returns:
        The plan with the standstills' durations and energies changed (the moves as
        they are, the cycle time the same); ``plan`` itself where it already is on ticks
        or where the standstills after the last move are too short to take the
        difference.
    """
    if not plan.moves:
        return plan
    dt = float(period if period is not None else plan.moves[0].move.robot.sample_time)
    for down in (False, True):
        got = _moved(plan, dt, down)
        if got is not None:
            return got
    return plan


def _moved(plan: ProgramPlan, dt: float, down: bool) -> ProgramPlan | None:
    """The standstills moved onto ticks (nearest, or the one before where ``down``)."""
    bl = plan.baseline
    still = bl.standstill
    index = {id(wp.baseline.wait): k for k, wp in enumerate(plan.waits)}
    move_time = {id(mp.move): mp.time for mp in plan.moves}
    durations = [wp.duration for wp in plan.waits]
    planned = 0.0  # the planned clock
    now = 0.0  # the clock with the standstills moved
    before: int | None = None  # the standstill a move would follow (only events since)
    after: list[int] = []  # the standstills since the last move
    for item in bl.resolved.items:
        if isinstance(item, ResolvedMove):
            if before is not None:
                low = _minimum(plan.waits[before], still)
                start = now - durations[before]  # the standstill's start
                end = _tick(planned, dt, up=False)
                if not down and planned - end > 0.5 * dt:
                    end = _tick(planned, dt, up=True)
                if end - start < low - 1e-12:
                    end = _tick(planned, dt, up=True)
                    if end - start < low - 1e-12:
                        end = _tick(start + low, dt, up=True)
                durations[before] = end - start
                now = end
            planned += move_time[id(item)]
            now += move_time[id(item)]
            before = None
            after = []
        elif isinstance(item, ResolvedWait):
            k = index[id(item)]
            planned += plan.waits[k].duration
            now += durations[k]
            before = k
            after.append(k)
    # the standstills after the last move (and the idle) take the difference: no move
    # starts after them
    shift = now - planned
    idle = len(plan.waits) - 1
    trailing = [idle, *reversed(after)]
    if shift < 0:
        cheapest = min(trailing, key=lambda k: _marginal(plan.waits[k], durations[k], still))
        durations[cheapest] -= shift
    else:
        for k in trailing:
            take = min(shift, durations[k] - _minimum(plan.waits[k], still, k == idle))
            if take > 0:
                durations[k] -= take
                shift -= take
        if shift > 1e-12:
            return None
    if all(d == wp.duration for d, wp in zip(durations, plan.waits, strict=True)):
        return plan
    waits = []
    for d, wp in zip(durations, plan.waits, strict=True):
        if d == wp.duration:
            waits.append(wp)
            continue
        brakes = wp.brakes and d > still.brake_delay
        waits.append(dataclasses.replace(
            wp, duration=d, brakes=brakes,
            energy=still.energy(d, wp.baseline.hold_power, wp.baseline.braked_power, brakes)))
    return dataclasses.replace(plan, waits=waits)


def tick_reserve(items: Sequence[Item], period: float) -> float:
    """Cycle time [s] :func:`on_ticks` may need after the last move.

    One period per move that follows a standstill.
    Each such standstill's end moves to the tick nearest its planned end, or later where
    its minimum (written duration, brake delay) says so, which can carry the moves after
    it on by up to one period more; so the moves' starts move forward by at most this
    much in all, and a plan that leaves it to the end-of-cycle idle can always be laid on
    ticks.
    """
    count = 0
    standstill = False  # a standstill since the last move (only events after it)
    for item in items:
        if isinstance(item, ResolvedMove):
            count += standstill
            standstill = False
        elif isinstance(item, ResolvedWait):
            standstill = True
    return count * float(period)


def _minimum(wp: WaitPlan, still: Standstill, idle: bool = False) -> float:
    """The shortest the standstill may be [s].

    As written (the idle: 0), and the brake delay where its brakes engage.
    """
    if idle:  # slack: it may go to 0 (and lose its brakes below the delay)
        return 0.0
    low = max(float(wp.baseline.duration), 0.0)
    return max(low, still.brake_delay) if wp.brakes else low


def _marginal(wp: WaitPlan, duration: float, still: Standstill) -> float:
    """The standstill's power at its end [W]: braked past the delay, else holding."""
    braked = wp.brakes and duration > still.brake_delay
    return wp.baseline.braked_power if braked else wp.baseline.hold_power


def starts_on_ticks(plan: ProgramPlan, period: float | None = None) -> list[bool]:
    """Whether each move of ``plan`` (in order) starts on a controller tick."""
    if not plan.moves:
        return []
    dt = float(period if period is not None else plan.moves[0].move.robot.sample_time)
    wait_of = {id(wp.baseline.wait): wp for wp in plan.waits}
    move_of = {id(mp.move): mp for mp in plan.moves}
    out: dict[int, bool] = {}
    now = 0.0
    for item in plan.baseline.resolved.items:
        if isinstance(item, ResolvedMove):
            k = now / dt
            out[id(item)] = abs(k - round(k)) <= 1e-6
            now += move_of[id(item)].time
        elif isinstance(item, ResolvedWait):
            now += max(wait_of[id(item)].duration, 0.0)
    return [out[id(mp.move)] for mp in plan.moves]
