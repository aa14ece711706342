"""The sticky fallback: a move's solves go to IPOPT directly only after repeated fallbacks."""

from __future__ import annotations

from joulepath.program.sticky import STICKY_AFTER, gave_up
from joulepath.timelaw.solution import Solution, Status


def _sol(backend: str, fell_back: bool) -> Solution:
    sol = Solution("energy_optimal", Status.OPTIMAL)
    sol.info["backend"] = backend
    if fell_back:
        sol.info["fallback_reason"] = "fast solver: stagnated"
    return sol


def test_a_fast_answer_between_fallbacks_keeps_the_fast_solver_asked() -> None:
    assert STICKY_AFTER == 2
    run = [0]
    fast, fell = _sol("fast", False), _sol("ipopt", True)
    # fell back, answered fast, fell back: never twice in a row
    assert [gave_up(s, run) for s in (fell, fast, fell, fast)] == [False] * 4
    # twice in a row: the move's next solves go to IPOPT
    assert [gave_up(s, run) for s in (fell, fell)] == [False, True]
    # an IPOPT answer asked directly (no fallback) neither counts nor resets
    assert gave_up(_sol("ipopt", False), run)
