"""When a move's solves stop asking the fast solver first (the sticky fallback).

A move's front points, its split's laws and its air-shape candidates are neighbouring
problems: where the fast solver (the banded interior-point method) gave up on one and
handed it to the IPOPT reference, it often gives up on the next as well, and a failed
attempt costs seconds. So after :data:`STICKY_AFTER` fallbacks in a row on one move the
next solves go to IPOPT directly (what the fallback would run anyway); a fast answer in
between resets the count.
"""

from __future__ import annotations

from joulepath.timelaw.solution import Solution

#: Fallbacks in a row on one move before its next solves go to IPOPT directly.
#: 1 (the first version) was measured on the jerk-free pick_place_program.yaml, whose
#: descending process lines fell back at every point (1.1-4.5 s CPU a point, most of it
#: the fast attempt). With jerk rows one fly-by point of a front fell back while the
#: fast solver answered its neighbours: pick_place_program.yaml, jerk on, its own time
#: 11.55 s, grid 100 (bench/diag_program_jerk_solves.py): with 1, 7 points went to IPOPT
#: directly (73.9 s CPU of 101.4 s); with none sticky, 23 of 24 fast, 38.1 s, the plan
#: 283.0770 J against 283.0822 J.
STICKY_AFTER = 2


def gave_up(sol: Solution, run: list[int]) -> bool:
    """Count ``sol``'s fallback in ``run[0]`` (a fast answer resets it).

    Returns:
        True once :data:`STICKY_AFTER` solves in a row fell back: the caller's next
        solves of the move go to IPOPT directly.
    """
    if sol.info.get("fallback_reason"):
        run[0] += 1
    elif sol.info.get("backend") == "fast":
        run[0] = 0
    return run[0] >= STICKY_AFTER
