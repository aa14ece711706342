"""T_min once per problem: our TOPP-RA pass, cached on path and limits, toppra as oracle."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pytest

from joulepath.errors import InfeasibleProblem
from joulepath.friction import CoulombViscous
from joulepath.joint_path import JointPath
from joulepath.robot import Robot
from joulepath.timelaw import CycleTime, Problem
from joulepath.timelaw.methods import time_optimal, tmin, topp
from joulepath.timelaw.methods.pareto import pareto_front
from joulepath.timelaw.solution import Solution


def _counting(monkeypatch: pytest.MonkeyPatch) -> list[Problem]:
    """Record every call of our TOPP-RA pass."""
    calls: list[Problem] = []
    solve = topp.solve

    def counted(problem: Problem) -> Solution:
        calls.append(problem)
        return solve(problem)

    monkeypatch.setattr(topp, "solve", counted)
    return calls


def test_t_min_matches_toppra(irb3: Robot,
                              thesis_joint_path: Callable[[int], JointPath]) -> None:
    """Oracle: toppra's TOPP-RA on the same grid (exact with Coulomb friction only)."""
    robot = dataclasses.replace(irb3, friction=tuple(
        CoulombViscous(f.coulomb(1), 0.0) for f in irb3.friction))
    problem = Problem.from_path(robot, thesis_joint_path(60),
                                cycle_time=CycleTime.fixed(9.0))
    oracle = time_optimal.solve(problem.with_(cycle_time=CycleTime.free()))
    assert oracle.ok
    assert tmin.minimum_time(problem) == pytest.approx(oracle.cycle_time, rel=1e-5)


def test_one_pass_per_path_and_limits(monkeypatch: pytest.MonkeyPatch, irb3: Robot,
                                      thesis_joint_path: Callable[[int], JointPath]) -> None:
    """Problems that differ only in T share the pass; other limits get their own."""
    calls = _counting(monkeypatch)
    base = Problem.from_path(irb3, thesis_joint_path(40), cycle_time=CycleTime.fixed(3.0))
    first = tmin.minimum_time(base)
    assert tmin.minimum_time(base.with_(cycle_time=CycleTime.fixed(5.0))) == first
    assert tmin.minimum_time(base.with_(cycle_time=CycleTime.free())) == first
    assert len(calls) == 1
    lim = base.joint_limits
    slower = base.with_(limits=dataclasses.replace(lim, qd_max=0.5 * lim.qd_max))
    t_slow = tmin.minimum_time(slower)
    assert len(calls) == 2
    assert t_slow > first  # half the joint speed: a slower minimum


def test_a_workers_pass_is_kept_as_this_process_would_keep_its_own(
        monkeypatch: pytest.MonkeyPatch, irb3: Robot,
        thesis_joint_path: Callable[[int], JointPath]) -> None:
    """An outcome computed in a forked worker (program.optimize.PARALLEL_T_MIN), pickled
    back and remembered: found without a pass, equal to the pass run here."""
    import pickle

    from joulepath.program.parallel import can_fork, fork_map

    base = Problem.from_path(irb3, thesis_joint_path(40), cycle_time=CycleTime.fixed(3.0))
    here = Problem.from_path(irb3, thesis_joint_path(40), cycle_time=CycleTime.fixed(3.0))
    workers = 2 if can_fork() else 1
    other = Problem.from_path(irb3, thesis_joint_path(30))  # the caller's own item
    # the caller runs the first item itself, a forked worker the second
    got = fork_map(lambda p: tmin.minimum_time_of(p), [other, base], workers)[1]
    if workers > 1:
        assert tmin.known_minimum_time(base) is None  # the worker's cache died with it
    got = pickle.loads(pickle.dumps(got))  # as it travels back
    calls = _counting(monkeypatch)
    tmin.remember_minimum_time(base, got)
    known = tmin.known_minimum_time(base)
    assert known is got and tmin.minimum_time(base) == got.t_min
    assert len(calls) == 0
    # the oracle: the same pass run in this process on an equal path of its own
    assert tmin.minimum_time(here) == got.t_min
    assert len(calls) == 1


def test_pareto_points_share_t_min(monkeypatch: pytest.MonkeyPatch, irb3: Robot,
                                   thesis_joint_path: Callable[[int], JointPath]) -> None:
    """The front and each point's own T_min check run the pass once for all points."""
    calls = _counting(monkeypatch)
    problem = Problem.from_path(irb3, thesis_joint_path(40), cycle_time=CycleTime.fixed(3.0))
    front = pareto_front(problem, points=3, backend="ipopt")
    assert np.all(np.isfinite(front.energies))
    # one jerk-free pass: the problem has no jerk limits, so T_min and the points'
    # second-order check are the same key
    assert len(calls) == 1
    assert front.t_min == pytest.approx(topp.solve(problem.with_(
        cycle_time=CycleTime.free())).cycle_time, rel=1e-12)


def test_no_time_law_is_infeasible(irb3: Robot,
                                   thesis_joint_path: Callable[[int], JointPath]) -> None:
    """Torque limits below gravity: no T_min, and the reason says so."""
    problem = Problem.from_path(irb3, thesis_joint_path(40))
    lim = problem.joint_limits
    weak = problem.with_(limits=dataclasses.replace(lim, tau_max=1e-3 * lim.tau_max))
    with pytest.raises(InfeasibleProblem, match="T_min"):
        tmin.minimum_time(weak)
    assert tmin.minimum_time_of(weak).t_min is None


def test_cyclic_t_min_where_the_reachable_sets_pinch() -> None:
    """A moved thesis circle whose controllable sets pinch to a point at one node.

    The forward pass took the midpoint of a pinched set above the next controllable set,
    so the next stage's reachable set was empty by rounding and the cyclic T_min was
    reported as 'no common end speed allows a cyclic motion' although the energy-optimal
    law exists at 9.4 s. Oracle: toppra on the same problem (its friction is the
    Coulomb part only, and speed-dependent friction is small here: agreement to 1e-6).
    """
    from joulepath.placement import PlacementContext, Pose
    from joulepath.scenario import parse_scenario

    sc = parse_scenario({
        "robot": {"builtin": "irb1600", "simplified": True},
        "path": {"segments": [{"circle": {"center": [0.6, 0.0, 0.13], "radius": 0.15,
                                          "start": [0.75, 0.0, 0.13]}}]},
        "cycle_time": {"kind": "industrial"}, "industrial": {"speed": 0.1},
        "boundary": "cyclic", "min_speed": 0.01, "grid": 200,
        "methods": ["energy_optimal"], "certificate": {"enabled": False},
        "pareto": {"enabled": False}, "placement": {"dx": [-0.3, 0.3]},
        # jerk off, explicitly: the oracle (toppra's T_min) is the second-order one
        "limits": {"jerk": "off"}})
    ctx = PlacementContext(sc)
    pose = Pose(dx=-0.06247670460772106, dy=-0.08843706475073812,
                dz=-0.08081250051222544, yaw=-3.0880359143344345)
    problem = ctx.problem(JointPath.from_cartesian(ctx.robot, ctx.placed(pose), n=200))
    ours = tmin.minimum_time_of(problem, jerk=False)
    assert ours.t_min is not None, ours.reason
    oracle = time_optimal.solve(problem.with_(cycle_time=CycleTime.free()))
    assert oracle.ok
    assert ours.t_min == pytest.approx(oracle.info["t_min_s"], rel=1e-6)
