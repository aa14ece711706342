"""A program's MoveJ with jerk rows: the banded solver answers, at IPOPT's energy.

A rest-to-rest joint move of the IRB 1600 at grid 100 with the robot's own jerk
limits, at a fixed cycle time as a program's front asks for it (docs/program_speed.md,
"Jerk rows"). Oracle: the IPOPT reference (solvers/_nlp.py) on the same jerk rows (the
fast answer's final rows, tightened or not): the two optima agree to the solvers'
stopping tolerance.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from joulepath import JointPath
from joulepath.profile import Profile
from joulepath.robots import irb1600
from joulepath.timelaw import CycleTime, Problem
from joulepath.timelaw.jerk import jerk_utilisation
from joulepath.timelaw.methods import energy_optimal
from joulepath.timelaw.methods.tmin import minimum_time_of
from joulepath.timelaw.solution import Solution


@pytest.fixture(scope="module")
def movej() -> Problem:
    robot = irb1600()
    q0 = np.radians([0.0, 0.0, 0.0, 0.0, 30.0, 0.0])
    q1 = np.radians([40.0, 10.0, 5.0, 0.0, 30.0, 0.0])
    jp = JointPath.from_waypoints(np.array([q0, q1]), n=100)
    return Problem.from_path(robot, jp, boundary="rest", jerk_max=robot.limits.jerk)


def _ipopt_on_the_same_rows(p: Problem, sol: Solution) -> Solution:
    """IPOPT's reference on the fast answer's final jerk rows (its joints and scales)."""
    state = sol.info["ipm_state"]
    rows = ((set(state["jerk_joints"].tolist()), state["jerk_scale"]) if "jerk_scale" in state
            else (set(range(p.robot.dof)), np.ones((p.path.n, p.robot.dof))))
    return energy_optimal._solve_ipopt(p, jerk_fixed=rows)


@pytest.mark.parametrize("factor", [1.05, 2.5])
def test_fast_jerk_movej_matches_ipopt_on_the_same_rows(movej: Problem, factor: float) -> None:
    # the jerk-limited minimum time (1.32 s; 0.52 s without jerk): below it the rows
    # admit no law, and a program's front starts above it
    t_min = minimum_time_of(movej, jerk=True).t_min
    assert t_min is not None
    p = movej.with_(cycle_time=CycleTime.fixed(factor * t_min))
    sol = energy_optimal.solve(p, fallback=False)
    assert sol.ok and sol.info.get("backend") == "fast", sol.reason
    ref = _ipopt_on_the_same_rows(p, sol)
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


def test_a_flyby_into_pinned_speeds_starts_from_the_jerk_limited_law_at_ipopts_energy(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # A fly-by into a process line: the band pins the speeds of the path's last fifth
    # (here to the jerk-limited time-optimal law's own speeds there, so that law is this
    # problem's T_min law too), a floor of 1 % of its top speed elsewhere. The
    # second-order law slowed to T (b = max(c b*, b_lo)) steps at the pinned edge, and
    # the interior-point method stagnated from starts that far outside the jerk rows
    # (pick_place_program.yaml's fly-bys, docs/program_speed.md); the jerk-limited law
    # slowed smoothly stays near them.
    from joulepath.timelaw.path_box import PathBox
    from joulepath.timelaw.solvers._nlp import PathNLP

    robot = irb1600()
    n = 40
    q0 = np.radians([0.0, 0.0, 0.0, 0.0, 30.0, 0.0])
    q1 = np.radians([40.0, 10.0, 5.0, 0.0, 30.0, 0.0])
    jp = JointPath.from_waypoints(np.array([q0, q1]), n=n)
    free = Problem.from_path(robot, jp, boundary="rest", jerk_max=robot.limits.jerk)
    law = minimum_time_of(free, jerk=True)
    assert law.t_min is not None and law.profile is not None
    b = law.profile.b
    pinned = np.arange(n) >= int(0.8 * n)
    lo = np.where(pinned, b, (0.01 * np.sqrt(np.max(b))) ** 2)
    hi = np.where(pinned, b, np.inf)
    lo[0] = hi[0] = 0.0
    banded = free.with_(path_box=PathBox(lo, hi, band_min=np.sqrt(lo), band_max=np.sqrt(hi)))
    real = energy_optimal.known_minimum_time
    # the caller's cached T_min law, as a program's front has it (computing it for the
    # banded problem costs ~4 s here)
    monkeypatch.setattr(energy_optimal, "known_minimum_time",
                        lambda p, jerk=True: law if jerk else real(p, jerk=False))
    p = banded.with_(cycle_time=CycleTime.fixed(1.3 * law.t_min))
    v_lo, v_hi = PathNLP.speed_box(p)
    start = energy_optimal._jerk_start(p, v_lo, v_hi)
    assert start is not None
    assert np.all(start >= v_lo) and np.all(start <= v_hi)
    assert Profile(p.s, start**2).times[-1] == pytest.approx(1.3 * law.t_min, rel=1e-9)
    slowed = energy_optimal._time_optimal_start(p)
    assert slowed is not None
    # measured 3.9 against 31.6 × the rows' bounds
    assert np.max(jerk_utilisation(p, start)) < 0.25 * np.max(jerk_utilisation(p, slowed))

    sol = energy_optimal.solve(p, fallback=False)
    assert sol.ok and sol.info.get("backend") == "fast", sol.reason
    assert sol.info.get("fast_start") == "jerk_time_optimal"
    ref = _ipopt_on_the_same_rows(p, sol)
    assert ref.ok, ref.reason
    assert sol.energy == pytest.approx(ref.energy, rel=1e-6)


def test_a_kept_jerk_nlp_answers_as_a_fresh_build(movej: Problem,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """IPOPT's reference with jerk rows, two cycle times through one Reuse
    (energy_optimal.KEEP_JERK_NLPS): the second re-uses the first's NLP with its
    cycle-time and jerk bounds set again, and answers as an NLP built for it alone."""
    built: list[object] = []

    class Counted(energy_optimal.PathNLP):
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            built.append(self)
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(energy_optimal, "PathNLP", Counted)
    t_min = minimum_time_of(movej, jerk=True).t_min
    assert t_min is not None
    reuse = energy_optimal.Reuse(movej)
    first, second = (movej.with_(cycle_time=CycleTime.fixed(f * t_min)) for f in (1.6, 1.3))
    a = energy_optimal.solve(first, backend="ipopt", reuse=reuse)
    n_first = len(built)
    b = energy_optimal.solve(second, backend="ipopt", reuse=reuse)
    n_second = len(built) - n_first
    fresh = energy_optimal.solve(second, backend="ipopt")
    n_fresh = len(built) - n_first - n_second
    assert a.ok and b.ok and fresh.ok
    assert n_first >= 1 and n_fresh >= 1 and n_second < n_fresh  # it was kept
    assert b.energy == pytest.approx(fresh.energy, rel=1e-9)
    assert b.cycle_time == pytest.approx(1.3 * t_min, rel=1e-6)
    assert b.energy != pytest.approx(a.energy, rel=1e-6)  # another T, another answer


def test_a_built_nlp_keeps_its_own_jerk_joints(movej: Problem) -> None:
    """The caller's set grows after the build (the reference adds joints round by round):
    the NLP's rows, and the bounds it sets again when kept, stay those it was built with."""
    import casadi as ca

    from joulepath.timelaw.solvers._nlp import PathNLP

    p = movej.with_(cycle_time=CycleTime.fixed(2.0))
    x = ca.SX.sym("v", p.path.n)
    lo, hi = PathNLP.speed_box(p)
    joints = {0}
    nlp = PathNLP(p, x, x, lo, hi, speed_bounds=False, limit_rows=set(), interior=True,
                  jerk_joints=joints)
    bounds = np.array(nlp.ubg, dtype=float).copy()
    joints |= {1, 2}
    nlp.rescale_jerk(None)  # raised a broadcast error when it took the grown set
    assert np.array_equal(np.array(nlp.ubg, dtype=float), bounds)
