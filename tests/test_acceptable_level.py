"""A fast answer at the solver's acceptable level, taken instead of the IPOPT fallback.

``energy_optimal.solve(acceptable=True)`` (the program optimiser's solves,
``program.optimize.ACCEPTABLE_SOLVES``) keeps a fast answer whose stationarity error
stayed between the tolerance (1e-8) and IPOPT's own acceptable level (1e-6) where the
limits and the cycle time hold. Oracle: IPOPT on the same problem, solved to its
tolerance, and the independent limit check.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from joulepath.commands.program import program_baseline
from joulepath.timelaw.methods import energy_optimal
from joulepath.timelaw.methods.tmin import minimum_time
from joulepath.timelaw.problem import CycleTime
from joulepath.timelaw.verify import verify

PICK = Path(__file__).resolve().parents[1] / "scenarios" / "programs" / "pick_place_program.yaml"


def test_an_answer_at_the_acceptable_level_is_the_reference_optimum() -> None:
    # pick_place_program.yaml's first fly-by (air0+process1, 223 points, jerk off as the
    # scenario says) at 1.3 T_min, its energy-time front's first point: the fast solver's
    # error stayed at ~1.6e-7 (measured on AMD EPYC), and this point went to IPOPT
    # (3.7-4.4 s) before ACCEPTABLE_SOLVES
    _, bl = program_baseline(PICK)
    move = bl.moves[0]
    problem = move.problem_for("programmed")
    assert move.move.flyby is not None and problem.jerk_max is None
    fixed = problem.with_(cycle_time=CycleTime.fixed(1.3 * minimum_time(problem)))
    sol = energy_optimal.solve(fixed, acceptable=True)
    ref = energy_optimal.solve(fixed, backend="ipopt")
    assert sol.ok and ref.ok and sol.profile is not None
    assert sol.info["backend"] == "fast"  # answered without the fallback
    # the verdict says which level was reached: feasible at the acceptable level (as
    # IPOPT's Solved_To_Acceptable_Level), optimal where this CPU's rounding let the
    # ladder reach the tolerance (then this test does not exercise the acceptable path)
    taken = "taken at the acceptable level" in str(sol.info.get("fast_stage"))
    assert sol.status.value == ("feasible" if taken else "optimal")
    # the same optimum: within IPOPT's acceptable level of its own answer (measured
    # +7.3e-9), the limits checked by the code that did not produce it
    assert sol.energy == pytest.approx(ref.energy, rel=1e-6)
    assert verify(fixed, sol.profile).passed
    assert sol.cycle_time == pytest.approx(fixed.cycle_time.value, rel=1e-6)


def test_the_acceptable_level_is_not_taken_unless_asked() -> None:
    # the same point without acceptable=True: whatever the fast solver answers on this
    # CPU, a fast answer is one at the tolerance, never one at the acceptable level
    _, bl = program_baseline(PICK)
    problem = bl.moves[0].problem_for("programmed")
    fixed = problem.with_(cycle_time=CycleTime.fixed(1.3 * minimum_time(problem)))
    sol = energy_optimal.solve(fixed, fallback=False)
    assert "taken at the acceptable level" not in str(sol.info.get("fast_stage", ""))
