"""The program optimiser's solves: the acceptable level and the neighbours' starts.

``energy_optimal.solve(acceptable=True)`` (``program.optimize.ACCEPTABLE_SOLVES``) keeps
a fast answer whose stationarity error stayed between the tolerance (1e-8) and IPOPT's
own acceptable level (1e-6) where the limits and the cycle time hold, instead of the
IPOPT fallback. ``Reuse(neighbour_start=True)`` (``program.optimize.NEIGHBOUR_STARTS``)
starts a point from its solved neighbour slowed to its time. Oracle: IPOPT on the same
problem, solved to its tolerance, and the independent limit check.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from joulepath.commands.program import program_baseline
from joulepath.timelaw.methods import energy_optimal
from joulepath.timelaw.methods.tmin import minimum_time
from joulepath.timelaw.problem import CycleTime, Problem
from joulepath.timelaw.verify import verify

PICK = Path(__file__).resolve().parents[1] / "scenarios" / "programs" / "pick_place_program.yaml"


@pytest.fixture(scope="module")
def flybys() -> list[Problem]:
    """pick_place_program.yaml's fly-bys (air0+process1, process5+air6+process7,
    process11+air12: 223, 346 and 223 points, jerk off as the scenario says)."""
    _, bl = program_baseline(PICK)
    out = [m.problem_for("programmed") for m in bl.moves]
    assert all(m.move.flyby is not None for m in bl.moves)
    assert all(p.jerk_max is None for p in out)
    return out


@pytest.fixture(scope="module")
def flyby(flybys: list[Problem]) -> Problem:
    """The first fly-by."""
    return flybys[0]


def test_an_answer_at_the_acceptable_level_is_the_reference_optimum(flyby: Problem) -> None:
    # the fly-by at 1.3 T_min, its energy-time front's first point: the fast solver's
    # error stayed at ~1.6e-7 (measured on AMD EPYC), and this point went to IPOPT
    # (3.7-4.4 s) before ACCEPTABLE_SOLVES
    problem = flyby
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


def test_the_acceptable_level_is_not_taken_unless_asked(flyby: Problem) -> None:
    # the same point without acceptable=True: whatever the fast solver answers on this
    # CPU, a fast answer is one at the tolerance, never one at the acceptable level
    problem = flyby
    fixed = problem.with_(cycle_time=CycleTime.fixed(1.3 * minimum_time(problem)))
    sol = energy_optimal.solve(fixed, fallback=False)
    assert "taken at the acceptable level" not in str(sol.info.get("fast_stage", ""))


def test_a_point_started_from_its_slowed_neighbour_is_the_reference_optimum(
        flybys: list[Problem]) -> None:
    # two points of the last fly-by's front through one Reuse with neighbour starts: the
    # second (1.8 T_min) starts from the first's law (1.3 T_min) slowed to its time and
    # ends at IPOPT's optimum, within the limits (measured: 16 iterations from the
    # neighbour; 39 from the time-optimal start the first point needed)
    problem = flybys[2]
    t_min = minimum_time(problem)
    reuse = energy_optimal.Reuse(problem, neighbour_start=True)
    first = energy_optimal.solve(problem.with_(cycle_time=CycleTime.fixed(1.3 * t_min)),
                                 reuse=reuse, acceptable=True)
    assert first.ok and reuse.neighbour_laws  # its law kept for the next point
    fixed = problem.with_(cycle_time=CycleTime.fixed(1.8 * t_min))
    sol = energy_optimal.solve(fixed, reuse=reuse, acceptable=True)
    ref = energy_optimal.solve(fixed, backend="ipopt")
    assert sol.ok and ref.ok and sol.profile is not None
    assert sol.info["backend"] == "fast" and sol.info["fast_start"] == "neighbour"
    assert sol.energy == pytest.approx(ref.energy, rel=1e-6)
    assert verify(fixed, sol.profile).passed
