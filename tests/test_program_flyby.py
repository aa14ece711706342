"""Fly-by next to air moves: zones at MoveJ / MoveAbsJ are corner blends, not stops.

Oracles: the TCP is recomputed here by forward kinematics from the sampled joints (the
zone sphere's centre is the programmed target, its radius the zonedata); speeds are
finite differences of those TCP positions at the controller rate; joint velocity
continuity is checked as bounded joint acceleration between consecutive controller
samples of q̇ (a velocity jump would show as an acceleration beyond the limit); the
stop's cost is the same program with ``fine`` zones.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from helpers import CELL_ABOVE as ABOVE
from helpers import CELL_DOWN as DOWN
from helpers import CELL_Q0 as Q0
from helpers import cell_source as _src
from joulepath.energy import Electrical
from joulepath.path import TOOL_DOWN
from joulepath.program.allocate import Front
from joulepath.program.baseline import baseline
from joulepath.program.exports import cycle_trajectory, write_cycle_csv
from joulepath.program.model import Air, JointTarget, PoseTarget, Process, Program
from joulepath.program.optimize import MovePlan, ProgramPlan, WaitPlan
from joulepath.program.rapid import parse_rapid
from joulepath.program.rapid_out import rapid_text
from joulepath.program.resolve import resolve
from joulepath.timelaw.methods import energy_optimal
from joulepath.timelaw.problem import CycleTime
from joulepath.trajectory import Trajectory, sample_trajectory


def _program(zone_air: float, zone_line: float) -> Program:
    """Home -> MoveJ above the part (zone) -> MoveL down -> MoveL up (zone) -> MoveAbsJ home."""
    return Program("fly", (
        Air(PoseTarget(ABOVE, TOOL_DOWN, name="pAbove"), _src(1), speed=1.5, zone=zone_air),
        Process(None, PoseTarget(DOWN, TOOL_DOWN, name="pPick"), 0.2, _src(2)),
        Process(None, PoseTarget(ABOVE, TOOL_DOWN, name="pUp"), 0.3, _src(3), zone=zone_line),
        Air(JointTarget(Q0), _src(4), speed=1.5),
    ), start=Q0)


@pytest.fixture(scope="module")
def fly(robot):
    return baseline(resolve(_program(0.02, 0.01), robot, n=30), Electrical("regen"))


def _tcp(robot, q: np.ndarray) -> np.ndarray:
    return np.array([robot.fk(x)[:3, 3] for x in q])


def test_zones_at_air_moves_join_the_moves_into_fly_by_moves(fly) -> None:
    kinds = [m.move.kind for m in fly.moves]
    assert kinds == ["flyby", "flyby"]
    assert [m.move.members for m in fly.moves] == [(0, 1), (2, 3)]


def test_the_blended_corner_stays_inside_the_zone_sphere(fly) -> None:
    for mb in fly.moves:
        mv, fb = mb.move, mb.move.flyby
        assert fb is not None
        for (a, b), centre, r in zip(fb.blends, fb.corner_tcp, fb.radii, strict=True):
            s = np.linspace(a, b, 801)
            d = np.linalg.norm(_tcp(mv.robot, mv.path.interpolate(s)[0]) - centre, axis=1)
            assert np.max(d) <= r * (1 + 1e-6)
            assert d[0] == pytest.approx(r, rel=1e-6) and d[-1] == pytest.approx(r, rel=1e-6)
            assert np.min(d) > 0  # it cuts the corner, it does not pass through it
        # the programmed corner is the zone's centre: the target, by FK of its joints
        np.testing.assert_allclose(fb.corner_tcp[0], ABOVE, atol=1e-9)


def test_outside_the_blends_the_process_part_is_the_programmed_line(fly) -> None:
    mv = fly.moves[0].move  # MoveJ above, then MoveL down
    fb = mv.flyby
    assert fb is not None
    a, b = fb.blends[0]
    s = np.linspace(b, float(mv.path.s[-1]), 200)
    p = _tcp(mv.robot, mv.path.interpolate(s)[0])
    u = (DOWN - ABOVE) / np.linalg.norm(DOWN - ABOVE)
    off = (p - ABOVE) - ((p - ABOVE) @ u)[:, None] * u[None, :]
    assert np.max(np.linalg.norm(off, axis=1)) < 1e-6
    np.testing.assert_allclose(p[-1], DOWN, atol=1e-9)


def _speed_through(robot, problem, sol) -> tuple[Trajectory, np.ndarray]:
    traj = sample_trajectory(problem.dynamics, sol.profile)
    p = _tcp(robot, traj.q)
    v = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(traj.t)
    return traj, v


def test_no_stop_through_the_zone_and_a_shorter_cycle_than_with_stops(robot, fly) -> None:
    stop = baseline(resolve(_program(0.0, 0.0), robot, n=30), Electrical("regen"))
    assert len(stop.moves) == 4
    for mb in fly.moves:
        fb = mb.move.flyby
        assert fb is not None
        traj, v = _speed_through(mb.move.robot, mb.problem, mb.solution)
        t_c = np.interp(fb.corners[:-1], mb.solution.profile.s, mb.solution.profile.times)
        for tc in t_c:  # at the corner the TCP moves at about the line's speed
            k = int(np.searchsorted(traj.t, tc))
            assert v[k] > 0.1
        # joint velocity continuous: consecutive samples differ by at most q̈_max dt
        dqd = np.abs(np.diff(traj.qd, axis=0)) / np.diff(traj.t)[:, None]
        assert np.all(dqd <= robot.limits.qdd_max * 1.02)
    t_fly = sum(m.time for m in fly.moves)
    t_stop = sum(m.time for m in stop.moves)
    # each of the two corners saves at least the line's ramp down and up at 1 m/s²
    # (0.2 s and 0.3 s at 0.2 and 0.3 m/s) less what the slower zone costs
    assert t_fly < t_stop - 0.2


def test_a_zone_larger_than_half_a_move_is_reduced_as_the_controller_does(robot) -> None:
    res = resolve(_program(0.10, 0.0), robot, n=30)  # 100 mm zone over a 120 mm line
    fb = res.moves[0].flyby
    assert fb is not None
    assert fb.zones[0] == pytest.approx(0.10)
    # the sphere reaches the line's middle: 60 mm from the corner
    assert fb.radii[0] == pytest.approx(0.06, rel=1e-6)


def test_energy_optimal_law_through_the_blend_and_the_exports_recheck(robot, fly,
                                                                      tmp_path) -> None:
    """Each fly-by move's energy-optimal law at the controller's time: no stop, no more
    energy than the controller's law, and the whole cycle's CSV and RAPID exports."""
    moves = []
    for mb in fly.moves:
        prob = mb.problem_for("free").with_(cycle_time=CycleTime.fixed(mb.time))
        sol = energy_optimal.solve(prob)
        assert sol.ok
        assert sol.cycle_time == pytest.approx(mb.time, rel=1e-6)
        assert sol.energy <= mb.energy + 1e-6 * abs(mb.energy) + 1e-6
        traj, v = _speed_through(mb.move.robot, prob, sol)
        inner = (traj.t[1:] > 0.05) & (traj.t[1:] < mb.time - 0.05)
        assert np.min(v[inner]) > 0  # the energy-optimal law does not stop either
        moves.append(MovePlan(mb, prob, sol, Front(np.array([mb.time]),
                                                   np.array([sol.energy]))))
    plan = ProgramPlan(fly, moves, [WaitPlan(w, w.duration, False, w.energy)
                                    for w in [*fly.waits, fly.idle]])
    cycle = cycle_trajectory(plan)  # re-checked against the limits piece by piece
    out = write_cycle_csv(cycle, robot.dof, tmp_path / "trajectory.csv")
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert table[-1, 0] == pytest.approx(fly.cycle_time, abs=1e-9)
    dt = np.diff(table[:, 0])
    q = table[:, 1:1 + robot.dof]
    qd = table[:, 1 + robot.dof:1 + 2 * robot.dof]
    assert np.all(np.abs(qd) <= robot.limits.qd_max * (1 + 1e-6))
    # q̇ is the derivative of q through the corners too (central differences, 2 %)
    cd = (q[2:] - q[:-2]) / (dt[1:] + dt[:-1])[:, None]
    assert np.max(np.abs(cd - qd[1:-1])) <= 0.02 * np.max(np.abs(qd))
    # the RAPID module writes every part with its zone and \T adding up to the move's
    back = parse_rapid(rapid_text(plan, module="Fly"), "fly.mod")
    steps = [s for s in back.steps if isinstance(s, Air | Process)]
    assert [type(s).__name__ for s in steps] == ["Air", "Process", "Process", "Air"]
    assert [s.zone for s in steps] == pytest.approx([0.02, 0.0, 0.01, 0.0])
    durations = [float(s.duration or 0.0) for s in steps]
    assert min(durations) > 0
    assert sum(durations[:2]) == pytest.approx(plan.moves[0].time, abs=1e-5)
    assert sum(durations[2:]) == pytest.approx(plan.moves[1].time, abs=1e-5)


def test_the_movabsj_per_sample_module_reads_back_to_the_same_samples(robot, fly) -> None:
    """The whole cycle as MoveAbsJ \\T per sample: the reader gives every sample back."""
    from joulepath.program.exports import absj_module_text
    from joulepath.program.model import Wait

    plan = ProgramPlan(fly, [MovePlan(mb, mb.problem, mb.solution,
                                      Front(np.array([mb.time]), np.array([mb.energy])))
                             for mb in fly.moves],
                       [WaitPlan(w, w.duration, False, w.energy)
                        for w in [*fly.waits, dataclasses.replace(fly.idle, duration=0.3)]])
    traj = cycle_trajectory(plan)
    back = parse_rapid(absj_module_text(traj, plan, module="AbsJ"), "absj.mod")
    t, qs = [0.0], []
    for st in back.steps:
        if isinstance(st, Air):
            assert isinstance(st.target, JointTarget)
            qs.append(np.asarray(st.target.q))
            if st.duration is not None:
                t.append(t[-1] + st.duration)
        elif isinstance(st, Wait):
            qs.append(qs[-1])
            t.append(t[-1] + st.duration)
    t_arr, q_arr = np.array(t), np.array(qs)
    # every sample read back is the trajectory's at that time (nearest sample)
    k = np.clip(np.searchsorted(traj.t, t_arr - 1e-9), 0, traj.t.shape[0] - 1)
    np.testing.assert_allclose(t_arr, traj.t[k], atol=1e-8)
    np.testing.assert_allclose(np.degrees(q_arr), np.degrees(traj.q[k]), atol=1e-6)
    assert t_arr[-1] == pytest.approx(traj.t[-1], abs=1e-8)
    # every moving sample is there; the idle at the end is one WaitTime
    moving = np.any(np.abs(np.diff(traj.q, axis=0)) > 1e-12, axis=1)
    assert sum(isinstance(s, Air) and s.duration is not None for s in back.steps) == \
        int(np.sum(moving))
    waits = [s.duration for s in back.steps if isinstance(s, Wait)]
    assert waits[-1] == pytest.approx(0.3, abs=traj.t[1] - traj.t[0])


def test_speeddata_form_of_the_controllers_own_laws_is_the_baseline(fly) -> None:
    """Priced at its programmed speeds (process 0.2 and 0.3 m/s, MoveJ capped at
    1.5 m/s TCP) the speeddata form of the baseline is the baseline again."""
    from joulepath.program.speeddata import speeddata_plan

    plan = ProgramPlan(fly, [MovePlan(mb, mb.problem, mb.solution,
                                      Front(np.array([mb.time]), np.array([mb.energy])))
                             for mb in fly.moves],
                       [WaitPlan(w, w.duration, False, w.energy) for w in [*fly.waits,
                                                                           fly.idle]])
    sp = speeddata_plan(plan)
    for m, mb in zip(sp.moves, fly.moves, strict=True):
        assert m.on_time
        assert m.time == pytest.approx(mb.time, rel=1e-5)
        assert m.energy == pytest.approx(mb.energy, rel=1e-4, abs=1e-3)
    assert sp.moves[0].part_speeds == pytest.approx((1.5, 0.2), rel=1e-4)
    assert sp.moves[1].part_speeds == pytest.approx((0.3, 1.5), rel=1e-4)
    assert sp.cycle_time == pytest.approx(fly.cycle_time, rel=1e-6)


def test_shipped_fly_bys_programmed_are_answered_by_the_fast_solver() -> None:
    """The weld cell's fly-by moves with an air part under ``process = "programmed"`` at the front's
    ends (1.3 and 2 T_min) and at the baseline's time where the front reaches it: the
    fast solver answers every one itself (no IPOPT fallback), the process parts move at
    the controller's law (the oracle: the baseline's own solution, node by node), and
    no law costs more than the controller's at its time (that law is in the box, so the
    optimum can only be cheaper).

    A thin box around the controller's law on the process parts (the first fly-by
    problem: 1 % of speed) sent these solves to IPOPT at most front points and the
    shipped program to 130 s; at the CLI's grid (100) this test fails on it (at 1.3
    T_min of the first and third fly-by; at grid 60 it would not: hence the grid).
    """
    from joulepath.cli import SCENARIO_DIR
    from joulepath.program.load import load_program
    from joulepath.program.optimize import FRONT_START
    from joulepath.scenario import load_scenario
    from joulepath.scenario.load import build_robot, energy_model_of
    from joulepath.timelaw.methods.tmin import minimum_time

    path = SCENARIO_DIR / "programs" / "weld_cell_program.yaml"
    sc = load_scenario(path)
    prog = load_program(sc, path.parent)
    bl = baseline(resolve(prog, build_robot(sc, path.parent), n=100), energy_model_of(sc))
    # the fly-bys with an air part (a chain of process parts alone is all but fixed)
    flybys = [mb for mb in bl.moves if mb.move.flyby is not None
              and any(p.kind == "air" for p in mb.move.flyby.parts)]
    assert len(flybys) == 3
    for mb in flybys:
        fb = mb.move.flyby
        assert fb is not None
        prob = mb.problem_for("programmed")
        assert mb.solution.profile is not None
        b_ctrl = np.asarray(mb.solution.profile.b)
        process = np.zeros(prob.path.n, dtype=bool)
        for i, part in enumerate(fb.parts):
            if part.kind == "process":
                process |= (fb.owner == i) & ~fb.in_blend
        t_min = float(minimum_time(prob))
        times = [FRONT_START * t_min, 2.0 * t_min]
        if mb.time >= FRONT_START * t_min:
            times.append(mb.time)
        for t in times:
            sol = energy_optimal.solve(prob.with_(cycle_time=CycleTime.fixed(t)),
                                       fallback=False)
            assert sol.ok, sol.reason
            assert sol.info["backend"] == "fast"
            assert sol.cycle_time == pytest.approx(t, rel=1e-6)
            assert sol.profile is not None
            b = np.asarray(sol.profile.b)
            np.testing.assert_allclose(b[process], b_ctrl[process], rtol=1e-9, atol=1e-12)
            if t == mb.time:
                assert sol.energy <= mb.energy * (1 + 1e-6)


# --- a group of lines between air moves with zones --------------------------------------

SIDE = DOWN + np.array([0.0, 0.08, 0.0])


def _group_program(zone_air: float, zone_last: float) -> Program:
    """MoveJ above (zone) -> MoveL down, MoveL aside (same speed, z10) -> MoveJ home."""
    return Program("grp", (
        Air(PoseTarget(ABOVE, TOOL_DOWN, name="pAbove"), _src(1), speed=1.5, zone=zone_air),
        Process(None, PoseTarget(DOWN, TOOL_DOWN, name="pDown"), 0.2, _src(2), zone=0.01),
        Process(None, PoseTarget(SIDE, TOOL_DOWN, name="pSide"), 0.2, _src(3),
                zone=zone_last),
        Air(JointTarget(Q0), _src(4), speed=1.5),
    ), start=Q0)


def test_lines_joined_by_zones_fly_on_into_the_air_moves_next_to_them(robot) -> None:
    # alone, the two lines are one move on a blended polyline, both air moves stop
    alone = resolve(_group_program(0.0, 0.0), robot, n=30)
    assert [(m.kind, m.members) for m in alone.moves] == [("air", ()), ("process", (1, 2)),
                                                          ("air", ())]
    res = resolve(_group_program(0.02, 0.01), robot, n=30)
    (mv,) = res.moves  # the MoveJ's zone flies into the lines, the last line's into home
    assert mv.kind == "flyby" and mv.members == (0, 1, 2, 3) and mv.zone_stop == ""
    fb = mv.flyby
    assert fb is not None
    # oracle: FK of the joint path; each blend inside its zone sphere around its target
    for (a, b), target, r in zip(fb.blends, (ABOVE, DOWN, SIDE), fb.radii, strict=True):
        s = np.linspace(a, b, 401)
        d = np.linalg.norm(_tcp(robot, mv.path.interpolate(s)[0]) - target, axis=1)
        assert np.max(d) <= r * (1 + 1e-6) and np.min(d) > 0
    bl = baseline(res, Electrical("regen"))
    stop = baseline(alone, Electrical("regen"))
    (mb,) = bl.moves
    traj, v = _speed_through(robot, mb.problem, mb.solution)
    prof = mb.solution.profile
    assert prof is not None
    t_c = np.interp(fb.corners[:-1], prof.s, prof.times)
    for tc in t_c:  # the robot does not stop at a corner
        assert v[int(np.searchsorted(traj.t, tc))] > 0.1
    # on the lines outside the blends the TCP keeps the speeddata's 0.2 m/s at most
    (_, b0), (a1, b1), (a2, _) = fb.blends

    def line(x: np.ndarray) -> np.ndarray:
        return (x >= b0) & (x <= a2) & ~((x > a1) & (x < b1))

    on_line = line(traj.s[1:]) & line(traj.s[:-1])  # both samples of the interval
    assert np.max(v[on_line]) <= 0.2 * (1 + 1e-3)
    assert np.median(v[on_line]) == pytest.approx(0.2, rel=1e-3)
    # the two air corners fly by: each saves at least the line's ramp (0.2 m/s at 1 m/s²)
    assert mb.time < sum(m.time for m in stop.moves) - 0.2
    # written back as programmed: the four moves with their zones
    back = parse_rapid(rapid_text(_plan_of(bl), module="Grp"), "grp.mod")
    steps = [s for s in back.steps if isinstance(s, Air | Process)]
    assert [type(s).__name__ for s in steps] == ["Air", "Process", "Process", "Air"]
    assert [s.zone for s in steps] == pytest.approx([0.02, 0.01, 0.01, 0.0])


def _plan_of(bl):
    from helpers import controller_plan

    return controller_plan(bl)


def test_the_controllers_tcp_speed_through_a_blend_next_to_an_air_move_is_capped(
        robot) -> None:
    """MoveJ v1000 z50 into MoveL v200, MoveL v300 z50 into MoveJ v1000: the controller
    keeps the speeddata's TCP speed through each corner, linear from one to the next
    (√cap of σ̇ alone ran it up to 1.11 and 1.14 × that here)."""
    prog = dataclasses.replace(_program(0.05, 0.05), steps=tuple(
        dataclasses.replace(st, speed=1.0) if isinstance(st, Air) else st
        for st in _program(0.05, 0.05).steps))
    bl = baseline(resolve(prog, robot, n=30), Electrical("regen"))
    assert [m.move.kind for m in bl.moves] == ["flyby", "flyby"]
    for mb in bl.moves:
        fb = mb.move.flyby
        assert fb is not None
        # oracle: FK of the sampled law, finite differences of the TCP positions
        traj, v = _speed_through(robot, mb.problem, mb.solution)
        (a, b), (p, q) = fb.blends[0], fb.parts
        assert {p.kind, q.kind} == {"air", "process"}
        assert p.speed is not None and q.speed is not None
        inside = (traj.s[:-1] > a) & (traj.s[1:] < b)
        lim = np.maximum(*(p.speed + (x - a) / (b - a) * (q.speed - p.speed)
                           for x in (traj.s[:-1], traj.s[1:])))
        assert np.count_nonzero(inside) > 10
        assert np.max(v[inside] / lim[inside]) <= 1 + 1e-3
