"""A program's MoveJ with jerk rows: the banded solver answers, at IPOPT's energy.

A rest-to-rest joint move of the IRB 1600 at grid 100 with the robot's own jerk
limits, at a fixed cycle time as a program's front asks for it (docs/program_speed.md,
"Jerk rows"). Oracle: the IPOPT reference (solvers/_nlp.py) on the same jerk rows (the
fast answer's final rows, tightened or not): the two optima agree to the solvers'
stopping tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest

from joulepath import JointPath
from joulepath.robots import irb1600
from joulepath.timelaw import CycleTime, Problem
from joulepath.timelaw.methods import energy_optimal
from joulepath.timelaw.methods.tmin import minimum_time_of


@pytest.fixture(scope="module")
def movej() -> Problem:
    robot = irb1600()
    q0 = np.radians([0.0, 0.0, 0.0, 0.0, 30.0, 0.0])
    q1 = np.radians([40.0, 10.0, 5.0, 0.0, 30.0, 0.0])
    jp = JointPath.from_waypoints(np.array([q0, q1]), n=100)
    return Problem.from_path(robot, jp, boundary="rest", jerk_max=robot.limits.jerk)


@pytest.mark.parametrize("factor", [1.05, 2.5])
def test_fast_jerk_movej_matches_ipopt_on_the_same_rows(movej: Problem, factor: float) -> None:
    # the jerk-limited minimum time (1.32 s; 0.52 s without jerk): below it the rows
    # admit no law, and a program's front starts above it
    t_min = minimum_time_of(movej, jerk=True).t_min
    assert t_min is not None
    p = movej.with_(cycle_time=CycleTime.fixed(factor * t_min))
    sol = energy_optimal.solve(p, fallback=False)
    assert sol.ok and sol.info.get("backend") == "fast", sol.reason
    state = sol.info["ipm_state"]
    rows = ((set(state["jerk_joints"].tolist()), state["jerk_scale"]) if "jerk_scale" in state
            else (set(range(p.robot.dof)), np.ones((p.path.n, p.robot.dof))))
    ref = energy_optimal._solve_ipopt(p, jerk_fixed=rows)
    assert ref.ok, ref.reason
    assert sol.energy == pytest.approx(ref.energy, rel=1e-6)
    t_fix = p.cycle_time.value
    assert t_fix is not None
    assert abs(sol.cycle_time - t_fix) <= 1e-6 * t_fix


def test_a_ramp_to_a_near_zero_speed_cap_stays_within_it() -> None:
    # A fly-by band whose slowest cap is ~0 (1e-16 m/s, pick_place_program at its own
    # time) made the ramp's node times 1e14 s, where t - dt_c == t: the window lost its
    # current node and min() of nothing raised (bench_program_jerk.py --own-time).
    from joulepath.timelaw.methods._industrial_grid import ramp_from_rest

    m, target = 20, 2.1844767816072514e-32
    b = ramp_from_rest(np.full(m, 0.0037), target, np.full(m, 1.28e-25),
                       np.full(m + 1, 2.8e-15), 0.004032)
    reached = b[np.isfinite(b)]
    assert b[0] == 0.0 and np.all(np.diff(reached) >= 0.0)
    assert np.all(reached <= target)
