"""The program planner (issue 18): resolution, baseline, allocation, standstill, RAPID out."""

from __future__ import annotations

import dataclasses
import importlib

import numpy as np
import pytest

from helpers import TWO_STATIONS_YAML
from joulepath.energy import Electrical
from joulepath.energy.base import profile_energy
from joulepath.errors import InfeasibleProblem, JoulepathError
from joulepath.path import TOOL_DOWN
from joulepath.program.allocate import Front, allocate
from joulepath.program.baseline import baseline
from joulepath.program.model import (
    Air,
    Event,
    JointTarget,
    Load,
    PoseTarget,
    Process,
    Program,
    Source,
    SpeedBand,
    Wait,
)
from joulepath.program.optimize import FRONT_START, Options, optimise, segment_fronts
from joulepath.program.rapid import parse_rapid
from joulepath.program.rapid_out import rapid_text, recheck_moves
from joulepath.program.resolve import StepError, resolve
from joulepath.program.standstill import Standstill
from joulepath.robot.limits import Drive
from joulepath.robot.robot import Payload
from joulepath.robots import irb1600
from joulepath.timelaw.methods import energy_optimal
from joulepath.timelaw.methods.tmin import minimum_time
from joulepath.timelaw.problem import CycleTime
from joulepath.trajectory import sample_trajectory

irb_module = importlib.import_module("joulepath.robots.irb1600")


def _src(line: int, text: str = "") -> Source:
    return Source("cell.mod", line, 5, text)


def _pose(x: float, y: float, z: float, name: str = "") -> PoseTarget:
    return PoseTarget(np.array([x, y, z]), TOOL_DOWN, name=name)


@pytest.fixture(scope="module")
def robot():
    return irb1600()


# ---------------------------------------------------------------- allocation, closed forms
def test_allocation_equals_the_closed_form_of_a_over_t_fronts() -> None:
    # E_i = a_i / T_i + c_i: equal marginals a_i / T_i² = −μ give T_i = T √a_i / Σ √a_j.
    a, c = np.array([3.0, 12.0, 0.5]), np.array([1.0, 2.0, 0.0])
    grid = np.geomspace(0.3, 8.0, 40)
    fronts = [Front(grid, ai / grid + ci) for ai, ci in zip(a, c, strict=True)]
    total = 6.0
    al = allocate(fronts, total)
    want = total * np.sqrt(a) / np.sum(np.sqrt(a))
    assert np.sum(al.times) == pytest.approx(total, rel=1e-12)
    np.testing.assert_allclose(al.times, want, rtol=2e-3)
    assert al.multiplier == pytest.approx(-np.sum(np.sqrt(a)) ** 2 / total**2, rel=5e-3)
    assert al.leftover == 0.0


def test_allocation_with_a_standstill_price_stops_at_equal_marginal_power() -> None:
    # E_i = a_i / T + b_i T has E' = b_i − a_i / T²; a wait costing p W per second takes
    # the slack once E_i' = p: T_i = √(a_i / (b_i − p)), the rest is left over.
    a, b, p = np.array([2.0, 5.0]), np.array([4.0, 3.0]), 1.0
    grid = np.geomspace(0.2, 6.0, 50)
    fronts = [Front(grid, ai / grid + bi * grid) for ai, bi in zip(a, b, strict=True)]
    al = allocate(fronts, 10.0, price=p)
    want = np.sqrt(a / (b - p))
    np.testing.assert_allclose(al.times, want, rtol=2e-3)
    assert al.leftover == pytest.approx(10.0 - np.sum(al.times), rel=1e-12)
    with pytest.raises(InfeasibleProblem, match="at least"):
        allocate(fronts, 0.3)


def test_allocation_beats_a_brute_force_over_the_split(robot) -> None:
    q0 = np.radians([-30.0, 5.0, 10.0, 0.0, 45.0, 0.0])
    q1 = q0 + np.radians([50.0, 10.0, -8.0, 0.0, 0.0, 0.0])
    q2 = q1 + np.radians([-20.0, -15.0, 20.0, 0.0, 10.0, 0.0])
    prog = Program("two", (Air(JointTarget(q1), _src(1), speed=0.6),
                           Air(JointTarget(q2), _src(2), speed=0.6)), start=q0)
    bl = baseline(resolve(prog, robot, n=40), Electrical("regen"))
    total = sum(m.time for m in bl.moves)
    fronts = segment_fronts(bl, points=4)
    al = allocate(fronts, total)
    assert np.sum(al.times) == pytest.approx(total, rel=1e-12)

    def energy(t1: float, t2: float) -> float:
        out = 0.0
        for mb, t in zip(bl.moves, (t1, t2), strict=True):
            sol = energy_optimal.solve(mb.problem.with_(cycle_time=CycleTime.fixed(float(t))))
            assert sol.ok
            out += sol.energy
        return out

    e_alloc = energy(*al.times)
    lo, hi = fronts[0].t_lo, total - fronts[1].t_lo
    brute = min(energy(t1, total - t1) for t1 in np.linspace(lo, hi, 7))
    assert e_alloc <= brute + 1e-3 * abs(brute)
    assert e_alloc <= sum(m.energy for m in bl.moves)


def test_search_grid_split_matches_a_full_grid_brute_force(robot, monkeypatch) -> None:
    # Fronts searched on 20 of the 100 grid points: the split must still be as good as a
    # brute force over the split on the full grid (every law solved at N = 100), and each
    # law the plan keeps is a full-grid one, its energy re-priced independently.
    q0 = np.radians([-30.0, 5.0, 10.0, 0.0, 45.0, 0.0])
    q1 = q0 + np.radians([50.0, 10.0, -8.0, 0.0, 0.0, 0.0])
    q2 = q1 + np.radians([-20.0, -15.0, 20.0, 0.0, 10.0, 0.0])
    prog = Program("two", (Air(JointTarget(q1), _src(1), speed=0.6),
                           Air(JointTarget(q2), _src(2), speed=0.6)), start=q0)
    model = Electrical("regen")
    bl = baseline(resolve(prog, robot, n=100), model)
    total = sum(m.time for m in bl.moves)
    grids: list[int] = []
    solve = energy_optimal.solve

    def spy(problem, **kw):  # which grids the planner solved on
        grids.append(problem.path.n)
        return solve(problem, **kw)

    monkeypatch.setattr(energy_optimal, "solve", spy)
    plan = optimise(bl, Options(points=4, air_shapes=False, brakes=False, search_grid=20))
    monkeypatch.setattr(energy_optimal, "solve", solve)
    assert grids.count(20) >= 8 and grids.count(100) >= 2  # 4 points a front, searched
    assert plan.cycle_time == pytest.approx(total, rel=1e-6)
    for mp, mb in zip(plan.moves, bl.moves, strict=True):
        prof = mp.solution.profile
        assert prof is not None and prof.n == 100 and mp.problem is mb.problem
        assert mp.solution.verification is not None and mp.solution.verification.passed
        assert mp.energy == pytest.approx(
            profile_energy(mb.problem.dynamics, prof, model).total, rel=1e-12)

    def energy(t1: float, t2: float) -> float:
        out = 0.0
        for mb, t in zip(bl.moves, (t1, t2), strict=True):
            sol = energy_optimal.solve(mb.problem.with_(cycle_time=CycleTime.fixed(float(t))))
            assert sol.ok
            out += sol.energy
        return out

    # the fronts start at FRONT_START T_min: so does the brute force's range
    t_lo = [FRONT_START * minimum_time(mb.problem) for mb in bl.moves]
    brute = min(energy(t1, total - t1) for t1 in np.linspace(t_lo[0], total - t_lo[1], 5))
    # the fronts' model error (a few points, interpolated slopes), not the solver's
    assert plan.energy <= brute + 1e-3 * abs(brute)
    assert plan.energy <= bl.energy


def test_a_warm_attempt_without_fallback_fails_instead_of_running_ipopt(robot,
                                                                       monkeypatch) -> None:
    # The planner's warm attempts (energy_optimal.solve(fallback=False)) must come back
    # failed, with the fast solver's reason, where the default would run the reference.
    q0 = np.radians([-30.0, 5.0, 10.0, 0.0, 45.0, 0.0])
    prog = Program("one", (Air(JointTarget(q0 + np.radians([40.0, 0, 0, 0, 0, 0])), _src(1),
                               speed=0.6),), start=q0)
    mb = baseline(resolve(prog, robot, n=30), Electrical("regen")).moves[0]
    fixed = mb.problem.with_(cycle_time=CycleTime.fixed(2.0 * mb.time))
    monkeypatch.setattr(energy_optimal, "_solve_fast", lambda *a: (None, "fast gave up"))

    def no_reference(*a, **k):
        raise AssertionError("the reference ran")

    monkeypatch.setattr(energy_optimal, "_solve_ipopt", no_reference)
    sol = energy_optimal.solve(fixed, fallback=False)
    assert not sol.ok and sol.reason == "fast gave up" and sol.info["backend"] == "fast"
    with pytest.raises(AssertionError, match="the reference ran"):
        energy_optimal.solve(fixed)


# ---------------------------------------------------------------- baseline
def test_movej_baseline_is_the_slowest_joints_trapezoid(robot) -> None:
    q0 = np.radians([-40.0, 5.0, 10.0, 0.0, 45.0, 0.0])
    q1 = q0 + np.array([1.5, 0.1, -0.05, 0.0, 0.0, 0.0])
    prog = Program("j", (Air(JointTarget(q1), _src(1)),), start=q0)
    bl = baseline(resolve(prog, robot, n=200), Electrical())
    (mb,) = bl.moves
    v, a = robot.limits.qd_max[0], robot.limits.qdd_max[0]
    d = 1.5
    assert d >= v * v / a  # the joint reaches its top speed
    assert mb.time == pytest.approx(d / v + v / a, rel=2e-3)
    assert mb.solution.profile is not None
    traj = sample_trajectory(mb.problem.dynamics, mb.solution.profile)
    dq = np.abs(q1 - q0)
    moving = dq > 0
    peak = np.max(np.abs(traj.qd[:, moving]), axis=0) / dq[moving]
    # synchronised: every joint's speed profile is the same fraction of its distance
    np.testing.assert_allclose(peak, peak[0], rtol=1e-9)
    assert np.max(np.abs(traj.qd[:, 0])) == pytest.approx(v, rel=1e-6)
    np.testing.assert_allclose(traj.qd[[0, -1]], 0.0, atol=1e-9)


def test_a_programmed_duration_is_kept_by_the_baseline(robot) -> None:
    q0 = np.radians([-40.0, 5.0, 10.0, 0.0, 45.0, 0.0])
    q1 = q0 + np.array([0.8, 0.1, 0.0, 0.0, 0.0, 0.0])
    prog = Program("t", (Air(JointTarget(q1), _src(1), duration=1.7),
                         Process(None, _pose(0.6, 0.1, 0.5), 0.1, _src(2), duration=2.2)),
                   start=q0)
    air, line = baseline(resolve(prog, robot, n=60), Electrical()).moves
    assert air.time == pytest.approx(1.7, rel=1e-6)  # \T instead of the speed
    assert line.time == pytest.approx(2.2, rel=1e-6)


def test_movej_speeddata_caps_the_tcp_speed(robot) -> None:
    q0 = np.radians([-40.0, 5.0, 10.0, 0.0, 45.0, 0.0])
    q1 = q0 + np.array([1.0, 0.2, -0.1, 0.0, 0.0, 0.0])
    prog = Program("j", (Air(JointTarget(q1), _src(1), speed=0.4),), start=q0)
    (mb,) = baseline(resolve(prog, robot, n=150), Electrical()).moves
    assert mb.solution.profile is not None
    traj = sample_trajectory(mb.problem.dynamics, mb.solution.profile)
    pos = np.array([robot.fk(q)[:3, 3] for q in traj.q])
    jac = np.array([robot.jacobian(q)[:3] for q in traj.q])
    tcp = np.linalg.norm(np.einsum("nij,nj->ni", jac, traj.qd), axis=1)
    assert np.max(tcp) == pytest.approx(0.4, rel=2e-3)
    assert pos.shape[0] == traj.q.shape[0]


def test_movel_baseline_keeps_the_speeddata_in_its_constant_part(robot) -> None:
    q0 = np.radians([-20.0, 10.0, 20.0, 0.0, 60.0, 0.0])
    prog = Program("two", (
        Process(None, _pose(0.65, -0.2, 0.45, "pA"), 0.2, _src(2)),
        Process(None, _pose(0.65, 0.1, 0.30, "pB"), 0.25, _src(3)),
    ), start=q0)
    bl = baseline(resolve(prog, robot, n=60), Electrical())
    assert len(bl.moves) == 2
    for mb, v in zip(bl.moves, (0.2, 0.25), strict=True):
        assert mb.solution.profile is not None
        sd = mb.solution.profile.sd
        assert np.max(sd) == pytest.approx(v, rel=1e-6)
        assert np.mean(np.abs(sd - v) < 1e-6 * v) > 0.3  # a constant-speed part


def test_a_banded_process_move_keeps_its_band_and_an_unbanded_one_its_law(robot) -> None:
    q0 = np.radians([-20.0, 10.0, 20.0, 0.0, 60.0, 0.0])
    seam = Process(None, _pose(0.65, -0.2, 0.45, "pSeam"), 0.05, _src(2),
                   band=SpeedBand(0.04, 0.08))
    prog = Program("weld", (seam, Wait(0.5, _src(3)),
                            Air(JointTarget(q0), _src(4), speed=1.0)), start=q0)
    bl = baseline(resolve(prog, robot, n=40), Electrical("regen"), cycle_time=None)
    plan = optimise(bl, Options(points=3, air_shapes=False))
    banded = plan.moves[0]
    box = banded.problem.path_box
    assert box is not None and box.has_band
    prof = banded.solution.profile
    assert prof is not None
    sd = prof.sd
    assert np.max(sd) <= 0.08 * (1 + 1e-6)
    inside = np.ones(sd.shape[0], dtype=bool)
    for s0, s1 in box.ramps:  # the band's minimum holds outside the ramps at the stops
        inside &= ~((prof.s >= s0 - 1e-12) & (prof.s <= s1 + 1e-12))
    inside[[0, -1]] = False
    assert np.min(sd[inside]) >= 0.04 * (1 - 1e-6)
    assert plan.cycle_time == pytest.approx(bl.cycle_time, rel=1e-6)
    assert plan.energy <= bl.energy
    # Without a band the process dictates the speed: "programmed" (the default) keeps
    # the controller's law; "free" may change it.
    bare = Program("weld", (Process(None, _pose(0.65, -0.2, 0.45, "pSeam"), 0.05, _src(2)),
                            Wait(0.5, _src(3)), Air(JointTarget(q0), _src(4), speed=1.0)),
                   start=q0)
    bl2 = baseline(resolve(bare, robot, n=40), Electrical("regen"), cycle_time=None)
    kept = optimise(bl2, Options(points=3, air_shapes=False))
    assert kept.moves[0].solution is bl2.moves[0].solution  # the controller's law kept
    assert kept.cycle_time == pytest.approx(bl2.cycle_time, rel=1e-6)


# ---------------------------------------------------------------- standstill
def test_standstill_holding_power_is_i2r_by_hand(robot) -> None:
    q = np.radians([10.0, 30.0, -10.0, 0.0, 40.0, 0.0])
    bot = robot.with_tool(None, Payload(3.0, np.array([0.0, 0.0, 0.08])))
    drives = tuple(Drive(n, kt, r, 4.0) for n, kt, r in zip(
        irb_module.GEAR_RATIO, irb_module.TORQUE_CONSTANT, irb_module.RESISTANCE, strict=True))
    bot = dataclasses.replace(bot, drives=drives)
    g = bot.rnea(q, np.zeros(6), np.zeros(6))  # gravity torque at rest
    current = g / (np.array(irb_module.TORQUE_CONSTANT) * np.array(irb_module.GEAR_RATIO))
    by_hand = float(np.sum(np.array(irb_module.RESISTANCE) * current**2)) + 6 * 4.0
    still = Standstill(brake_delay=0.4)
    model = Electrical("brake_resistor")
    hold = still.holding_power(bot, q, model)
    assert hold == pytest.approx(by_hand, rel=1e-12)
    assert hold > 6 * 4.0 + 1.0  # gravity costs something here
    assert still.braked_power(bot, model) == pytest.approx(24.0, rel=1e-12)
    assert still.energy(2.0, hold, 24.0, brake=True) == pytest.approx(
        0.4 * hold + 1.6 * 24.0, rel=1e-12)
    assert still.energy(0.3, hold, 24.0, brake=True) == pytest.approx(0.3 * hold, rel=1e-12)


# ---------------------------------------------------------------- the whole program
@pytest.fixture(scope="module")
def pick_place(robot):
    prog = Program("pp", (
        Air(_pose(0.6, -0.3, 0.5, "pAbove"), _src(10), speed=1.0),
        Process(None, _pose(0.6, -0.3, 0.38, "pPick"), 0.2, _src(11)),
        Event("doGrip", _src(12, "SetDO doGrip, 1;")),
        Wait(0.3, _src(13)),
        Load(Payload(2.0, np.array([0.0, 0.0, 0.05])), _src(14)),
        Air(_pose(0.55, 0.3, 0.5, "pPlace"), _src(16), speed=1.0, zone=0.01),
    ))
    res = resolve(prog, robot, n=40)
    bl = baseline(res, Electrical("regen"), cycle_time=None)
    takt = bl.cycle_time + 1.5  # the cell waits 1.5 s for the next part
    bl = baseline(res, Electrical("regen"), cycle_time=takt)
    return bl, optimise(bl, Options(points=3, air_budget=3))


def test_optimised_program_keeps_the_cycle_time_and_never_costs_more(pick_place) -> None:
    bl, plan = pick_place
    assert plan.cycle_time == pytest.approx(bl.cycle_time, rel=1e-6)
    for s in plan.stages:
        assert s.cycle_time == pytest.approx(bl.cycle_time, rel=1e-6)
    energies = [s.energy for s in plan.stages]
    assert all(e1 <= e0 + 1e-9 for e0, e1 in zip(energies, energies[1:], strict=False))
    assert plan.energy < bl.energy
    assert plan.split in ("equal marginal", "controller")
    assert sum(plan.saving_split.values()) == pytest.approx(bl.energy - plan.energy, abs=1e-9)
    # the standstills' energy is what the standstill model says of their durations
    for k, wp in enumerate(plan.waits):
        w = wp.baseline
        assert wp.energy == pytest.approx(bl.standstill.energy(
            wp.duration, w.hold_power, w.braked_power, wp.brakes), rel=1e-12)
        if k < len(plan.waits) - 1:  # a written wait is never shortened (the idle may be)
            assert wp.duration >= w.duration - 1e-9
        assert wp.duration >= 0


def test_exported_rapid_reparses_to_the_same_targets(pick_place) -> None:
    _, plan = pick_place
    recheck_moves(plan)
    text = rapid_text(plan, module="PP")
    back = parse_rapid(text, "pp.mod")
    moves = [s for s in back.steps if isinstance(s, Process | Air)]
    want = plan.moves
    # shaped air moves come back with their waypoints: compare every move's final target
    finals = []
    for mp in want:
        n_via = 0 if mp.shape is None else mp.shape.waypoints.shape[0] - 2
        finals.append(n_via)
    k = 0
    for mp, n_via in zip(want, finals, strict=True):
        # a shaped move's chain: each \T the law's time between its waypoints
        via_time = sum(float(m.duration or 0.0) for m in moves[k:k + n_via])
        k += n_via
        got = moves[k]
        if mp.move.kind == "process":
            assert isinstance(got, Process) and got.target is not None
            tgt = mp.move.step.target
            np.testing.assert_allclose(got.target.position, tgt.position, atol=1e-9)
            np.testing.assert_allclose(got.target.rotation, tgt.rotation, atol=1e-8)
        else:
            assert isinstance(got, Air) and isinstance(got.target, JointTarget)
            np.testing.assert_allclose(got.target.q, mp.move.path.q[-1], atol=1e-7)
        chain = via_time + float(got.duration or 0.0)
        assert chain == pytest.approx(mp.time, abs=1e-6 * (n_via + 1))
        k += 1
    assert k == len(moves)
    waits = [s for s in back.steps if isinstance(s, Wait)]
    planned = [w.duration for w in plan.waits if w.duration > 1e-6]
    np.testing.assert_allclose([w.duration for w in waits], planned, atol=1e-6)


# ---------------------------------------------------------------- bad inputs
def test_bad_programs_name_their_line(robot) -> None:
    far = Program("far", (Air(_pose(3.0, 0.0, 0.5, "pFar"), _src(7)),),
                  start=np.zeros(6))
    with pytest.raises(StepError, match=r"cell\.mod:7:5.*pFar.*unreachable"):
        resolve(far, robot)
    neg = Program("neg", (Air(JointTarget(np.radians([10, 0, 0, 0, 30, 0])), _src(1)),
                          Wait(-1.0, _src(2))), start=np.radians([0, 0, 0, 0, 30, 0]))
    with pytest.raises(StepError, match=r"cell\.mod:2:5.*wait of -1"):
        resolve(neg, robot)
    ok = Program("ok", (Air(JointTarget(np.radians([30, 0, 0, 0, 30, 0])), _src(1)),),
                 start=np.radians([0, 0, 0, 0, 30, 0]))
    res = resolve(ok, robot, n=40)
    with pytest.raises(InfeasibleProblem, match="shorter than the program"):
        baseline(res, Electrical(), cycle_time=0.1)
    assert issubclass(StepError, JoulepathError)
    still = Program("still", (Wait(1.0, _src(1)),), start=np.radians([0, 0, 0, 0, 30, 0]))
    with pytest.raises(JoulepathError, match="no move that moves the robot"):
        resolve(still, robot)


# ---------------------------------------------------------------- the command


def test_program_command_writes_summary_module_and_plot(tmp_path) -> None:
    import json

    from typer.testing import CliRunner

    from joulepath.cli import app

    sc = tmp_path / "cell.yaml"
    sc.write_text(TWO_STATIONS_YAML, encoding="utf-8")
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["program", str(sc), "--out", str(out), "--grid", "30",
                                   "--points", "3", "--air-budget", "2"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())["program"]
    assert summary["cycle_time_s"] == pytest.approx(2.5, rel=1e-6)
    assert summary["energy_J"] <= summary["baseline_energy_J"]
    split = sum(summary["saving_split"].values())
    assert split == pytest.approx(summary["baseline_energy_J"] - summary["energy_J"], abs=1e-9)
    assert [s["kind"] for s in summary["segments"]] == ["air", "air"]
    back = parse_rapid((out / "program.mod").read_text(), "program.mod")
    assert sum(isinstance(s, Wait) for s in back.steps) >= 1
    assert (out / "program_power.png").stat().st_size > 1000
    rows = np.loadtxt(out / "cycle.csv", delimiter=",", skiprows=2)
    assert rows[-1, 0] == pytest.approx(2.5, rel=1e-6)  # the whole takt
    assert np.all(np.diff(rows[:, 0]) >= 0)
    np.testing.assert_allclose(rows[-1, 4:10], rows[0, 4:10], atol=1e-9)  # the cycle closes
    # a takt shorter than the program: exit 3, nothing written
    sc.write_text(TWO_STATIONS_YAML.replace("takt: 2.5 s", "takt: 0.5 s"), encoding="utf-8")
    bad = tmp_path / "bad"
    res = CliRunner().invoke(app, ["program", str(sc), "--out", str(bad)])
    assert res.exit_code == 3
    assert "shorter than the program" in res.output
    assert not bad.exists()


def test_weld_module_round_trip_keeps_targets_tools_and_loads(robot) -> None:
    from pathlib import Path

    from joulepath.program.rapid import read_rapid

    mod = Path(__file__).resolve().parents[1] / "src/joulepath/scenarios/programs/weld_cell.mod"
    prog = read_rapid(mod)
    bl = baseline(resolve(prog, robot, n=30), Electrical("regen"))
    # the controller's own law written back: no optimisation needed to test the writer
    back = parse_rapid(rapid_text(_controller_plan(bl), module="Weld"), "weld_out.mod")
    orig = [s for s in prog.steps if isinstance(s, Process | Air)]
    got = [s for s in back.steps if isinstance(s, Process | Air)]
    assert len(got) == len(orig)
    # every move's step, and every part of a fly-by move: end joints, duration (None
    # for a fly-by part: its parts' \T add up to the move's time, checked below)
    resolved: dict[int, tuple[np.ndarray, float | None]] = {}
    flyby_time: dict[int, tuple[float, list[int]]] = {}
    for m in bl.moves:
        if m.move.flyby is None:
            resolved[m.move.index] = (np.asarray(m.move.path.q[-1]), m.time)
            continue
        flyby_time[m.move.index] = (m.time, [p.index for p in m.move.flyby.parts])
        for p in m.move.flyby.parts:
            resolved[p.index] = (np.asarray(p.path.q[-1]), None)
    assert flyby_time  # the weld cell's air moves fly by into and out of the seams
    k_orig = [i for i, s in enumerate(prog.steps) if isinstance(s, Process | Air)]
    assert len(bl.resolved.skipped) == 1  # the first MoveAbsJ jHome: the cycle starts there
    for i, a, b in zip(k_orig, orig, got, strict=True):
        assert type(a) is type(b)
        np.testing.assert_allclose(b.tool, a.tool, atol=1e-9)
        if a.tool_load is not None:
            assert b.tool_load is not None and b.tool_load.mass == pytest.approx(a.tool_load.mass)
            np.testing.assert_allclose(b.tool_load.com, a.tool_load.com, atol=1e-9)
            np.testing.assert_allclose(b.tool_load.inertia, a.tool_load.inertia, atol=1e-9)
        if isinstance(a, Process):
            assert isinstance(b, Process) and a.target is not None and b.target is not None
            np.testing.assert_allclose(b.target.position, a.target.position, atol=1e-9)
            np.testing.assert_allclose(b.target.rotation, a.target.rotation, atol=1e-8)
            if a.via is not None:
                assert b.via is not None
                np.testing.assert_allclose(b.via.position, a.via.position, atol=1e-9)
        elif i in resolved:  # air moves come back as MoveAbsJ to their resolved joints
            assert isinstance(b, Air) and isinstance(b.target, JointTarget)
            np.testing.assert_allclose(b.target.q, resolved[i][0], atol=1e-7)
        else:
            assert isinstance(a, Air) and isinstance(b, Air)
            assert isinstance(a.target, JointTarget) and isinstance(b.target, JointTarget)
            np.testing.assert_allclose(b.target.q, a.target.q, atol=1e-7)
        if i in resolved and resolved[i][1] is not None:
            assert b.duration == pytest.approx(resolved[i][1], abs=1e-6)
        elif i in resolved:
            assert b.duration is not None and b.duration > 0
        else:
            assert b.duration is None
    back_t = {i: b.duration for i, b in zip(k_orig, got, strict=True)}
    for t, idx in flyby_time.values():
        assert sum(back_t[i] or 0.0 for i in idx) == pytest.approx(t, abs=1e-5)
    loads = [s.payload for s in back.steps if isinstance(s, Load)]
    want = [s.payload for s in prog.steps if isinstance(s, Load)]
    assert [p.mass for p in loads] == pytest.approx([p.mass for p in want])
    assert [s.duration for s in back.steps if isinstance(s, Wait)] == pytest.approx(
        [s.duration for s in prog.steps if isinstance(s, Wait)] + ([bl.idle.duration]
                                                                   if bl.idle.duration else []))


def test_program_command_refuses_an_unknown_process_speed_mode(tmp_path) -> None:
    from typer.testing import CliRunner

    from joulepath.cli import app

    sc = tmp_path / "cell.yaml"
    sc.write_text(TWO_STATIONS_YAML, encoding="utf-8")
    res = CliRunner().invoke(app, ["program", str(sc), "--out", str(tmp_path / "o"),
                                   "--process-speed", "fast"])
    assert res.exit_code == 2
    assert "--process-speed" in res.output and "'programmed'" in res.output
    assert not (tmp_path / "o").exists()


def _controller_plan(bl):
    """The baseline as a plan (the controller's laws), to test the writer without solves."""
    from joulepath.program.optimize import MovePlan, ProgramPlan, WaitPlan

    return ProgramPlan(bl, [MovePlan(mb, mb.problem, mb.solution,
                                     Front(np.array([mb.time]), np.array([mb.energy])))
                            for mb in bl.moves],
                       [WaitPlan(w, w.duration, False, w.energy) for w in [*bl.waits, bl.idle]])


def test_a_curved_process_path_is_written_as_a_timed_movel_chain(robot) -> None:
    from joulepath.path import ConstantOrientation, Polyline
    from joulepath.program.rapid_out import CHAIN_POINTS

    q0 = np.radians([-20.0, 10.0, 20.0, 0.0, 60.0, 0.0])
    start = robot.fk(q0)
    pts = start[:3, 3] + np.array([[0, 0, 0], [0, 0.15, 0], [0.0, 0.15, -0.1]])
    path = Polyline(pts, blend_radius=0.03, orientation=ConstantOrientation(start[:3, :3]))
    prog = Program("c", (Process(path, None, 0.1, _src(3)),), start=q0)
    bl = baseline(resolve(prog, robot, n=60), Electrical())
    back = parse_rapid(rapid_text(_controller_plan(bl), module="C"), "c.mod")
    lines = [s for s in back.steps if isinstance(s, Process)]
    assert len(lines) == CHAIN_POINTS
    assert all(s.target is not None and s.duration is not None for s in lines)
    np.testing.assert_allclose(lines[-1].target.position, pts[-1], atol=1e-9)  # type: ignore[union-attr]
    assert sum(s.duration for s in lines) == pytest.approx(  # type: ignore[misc]
        bl.moves[0].time, abs=1e-5)
    # every chain point lies on the path (to the written precision)
    near = path.position(np.linspace(0.0, path.length, 4001))
    for s in lines:
        assert s.target is not None
        assert np.min(np.linalg.norm(near - s.target.position, axis=1)) < 1e-4


def test_lines_joined_by_zones_fly_by_and_write_back_each_target(robot) -> None:
    q0 = np.radians([-20.0, 10.0, 20.0, 0.0, 60.0, 0.0])
    p0 = robot.fk(q0)[:3, 3]
    corner = PoseTarget(p0 + np.array([0.0, 0.2, 0.0]), robot.fk(q0)[:3, :3], name="pC")
    end = PoseTarget(p0 + np.array([0.0, 0.2, -0.15]), robot.fk(q0)[:3, :3], name="pE")

    def prog(zone: float) -> Program:
        return Program("z", (Process(None, corner, 0.2, _src(2), zone=zone),
                             Process(None, end, 0.2, _src(3))), start=q0)

    fly = baseline(resolve(prog(0.02), robot, n=60), Electrical())
    stop = baseline(resolve(prog(0.0), robot, n=60), Electrical())
    (mb,) = fly.moves
    assert mb.move.members == (0, 1)
    assert len(stop.moves) == 2
    # flying by saves the stop's ramps: v/A down and up again at the corner
    assert mb.time < sum(m.time for m in stop.moves) - 0.1
    back = parse_rapid(rapid_text(_controller_plan(fly), module="Z"), "z.mod")
    lines = [s for s in back.steps if isinstance(s, Process)]
    assert all(s.target is not None and s.duration is not None for s in lines)
    np.testing.assert_allclose([s.target.position for s in lines],  # type: ignore[union-attr]
                               [corner.position, end.position], atol=1e-9)
    assert [s.zone for s in lines] == pytest.approx([0.02, 0.0])
    assert sum(s.duration for s in lines) == pytest.approx(  # type: ignore[misc]
        mb.time, abs=1e-5)
    with pytest.raises(StepError, match=r"cell\.mod:2:5.*zone 120 mm is larger than half"):
        resolve(prog(0.12), robot, n=60)
