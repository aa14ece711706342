r"""A one-sample standstill where two moves meet at a stop with no wait between them.

Every move is planned rest to rest; with jerk limits its rest rows (and the industrial
S-curve's ramps) bound the step from standstill, |q̈⁺₀| ≤ J Δt_c and |q̈⁻_N| ≤ J Δt_c
(:mod:`joulepath.timelaw.jerk`), not q̈ = 0 at the ends. Against a wait that is one
step of at most J Δt_c. Where move A's rest end meets move B's rest start at the same
instant, the controller sample that straddles the stop holds both steps, up to
2 J Δt_c: twice the limit. :func:`with_settles` puts a standstill of one controller
sample Δt_c (the robot's ``sample_time``, 4 ms on the IRB 1600) between such moves, so
every sample window holds at most one step from rest: what a controller's fine point
does (it stops before it starts the next move). Each such join costs Δt_c of cycle time.

The standstill is an ordinary :class:`~joulepath.program.resolve.ResolvedWait`
(``settle=True``, its source the next move's line), so the baseline, the optimisation,
the timelines and the exports all lay it into the cycle; the RAPID output writes it as
``WaitTime`` before the next move.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from joulepath.program.model import Source, Wait
from joulepath.program.resolve import (
    Item,
    ResolvedEvent,
    ResolvedMove,
    ResolvedProgram,
    ResolvedWait,
)

__all__ = ["SETTLE_TEXT", "with_settles"]

#: The source text of an inserted standstill.
SETTLE_TEXT = "stop of one controller sample between two moves (jerk limits)"


def with_settles(resolved: ResolvedProgram) -> ResolvedProgram:
    """``resolved`` with a standstill of one controller sample at every move-to-move stop.

    A stop is a join of two consecutive moves with only zero-time events (I/O, payload
    changes) between them; the standstill goes right before the second move, at its
    first joints (dof,) [rad], with its robot (the payload after the events) and lasts
    its robot's ``sample_time`` [s].

    Returns:
        A new resolved program (the same when no two moves meet at a stop).
    """
    items: list[Item] = []
    before: ResolvedMove | None = None  # the last move, while only events followed it
    for item in resolved.items:
        if isinstance(item, ResolvedMove):
            if before is not None:
                src = item.source
                step = Wait(float(item.robot.sample_time),
                            Source(src.file, src.line, src.column, SETTLE_TEXT))
                items.append(ResolvedWait(step, item.index,
                                          np.asarray(item.path.q[0], dtype=float).copy(),
                                          item.robot, settle=True))
            before = item
        elif not isinstance(item, ResolvedEvent):
            before = None
        items.append(item)
    if len(items) == len(resolved.items):
        return resolved
    return dataclasses.replace(resolved, items=tuple(items))
