"""A whole program's sampled jerk: planned within the limits, reported honestly (docs/programs.md).

Jerk is on by default for programs as for paths: every move is planned with the robot's
jerk limits; ``limits: {jerk: off}`` opts out and the cycle's jerk is still measured
against the robot's limits, never called within them when it is not. Oracle: the jerk
recomputed here with numpy from the written trajectory.csv (t and q̈ columns), against
the limits of the robot.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

import joulepath.commands.program as program_cmd
from joulepath.cli import app
from joulepath.robots.irb1600 import irb1600
from joulepath.scenario.load import build_robot

runner = CliRunner()

PROGRAM = """\
name: one_station
robot: {builtin: irb1600}
program:
  takt: 1.5 s
  start: [0 deg, 0 deg, 0 deg, 0 deg, 30 deg, 0 deg]
  steps:
    - air: {to: {joints: [40 deg, 10 deg, 5 deg, 0 deg, 30 deg, 0 deg]}, speed: 1 m/s}
cycle_time: {kind: industrial}
"""


def _controller_util(t: np.ndarray, q: np.ndarray, qdd: np.ndarray,
                     lim: np.ndarray) -> np.ndarray:
    """|jerk| / limit a controller sees in written samples t (M,), q, q̈ (M, 6), by numpy.

    Every interval counts as at least the controller period (the grid's step: the
    cycle's last interval may be a remainder of it); a cycle that ends where it starts
    goes on into its first sample one period later.
    """
    dt = np.diff(t)
    rate = np.diff(qdd, axis=0) / np.maximum(dt, np.max(dt))[:, None]
    if np.max(np.abs(q[-1] - q[0])) <= 1e-6:
        rate = np.vstack([rate, (qdd[0] - qdd[-1]) / np.max(dt)])
    return np.abs(rate) / lim


def _run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, jerk: np.ndarray,
         program: str = PROGRAM) -> tuple[dict[str, Any], np.ndarray, str]:
    """Run ``joulepath program`` on a robot whose jerk limits are ``jerk`` (6,) [rad/s³]."""
    def robot_with_jerk(sc: Any, base: Path) -> Any:
        robot = build_robot(sc, base)
        return dataclasses.replace(robot, limits=dataclasses.replace(robot.limits, jerk=jerk))

    monkeypatch.setattr(program_cmd, "build_robot", robot_with_jerk)
    scenario = tmp_path / "cell.yaml"
    scenario.write_text(program)
    out = tmp_path / "o"
    res = runner.invoke(app, ["program", str(scenario), "--out", str(out), "--grid", "20",
                              "--points", "3", "--air-budget", "0"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())["program"]
    table = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    util = _controller_util(table[:, 0], table[:, 1:7], table[:, 13:19], jerk)
    report = (out / "report.html").read_text()
    return summary, util, res.output + report


def test_a_cycle_above_tiny_jerk_limits_is_reported_as_exceeding(tmp_path: Path,
                                                                 monkeypatch) -> None:
    jerk = np.full(6, 1.0)  # 1 rad/s³: any real move breaks it, planned without it
    summary, util, text = _run(tmp_path, monkeypatch, jerk, PROGRAM + "limits: {jerk: off}\n")
    entry = summary["exports"]["trajectory.csv"]["jerk"]
    worst = float(np.max(util))
    assert worst > 1.5  # the oracle: the written samples break the limit
    assert entry["checked"] and not entry["within_limits"]
    # the csv is written to 12 significant digits: utilisation agrees to that
    assert entry["max_utilisation"] == pytest.approx(worst, rel=1e-6)
    assert entry["per_joint_max_utilisation"] == pytest.approx(np.max(util, axis=0),
                                                               rel=1e-6, abs=1e-9)
    pct = f"exceeds jerk by {100 * (worst - 1):.0f} %"
    assert pct in summary["jerk"] and pct in entry["verdict"] and "within" not in summary["jerk"]
    assert not summary["jerk_limited"] and not entry["enforced_in_planning"]
    assert summary["jerk"].startswith("not limited")
    assert "at segment" in entry["verdict"] and "t = " in entry["verdict"]
    assert pct in text and "within the jerk limits" not in text
    seg = [s["jerk_max_utilisation"] for s in summary["segments"]]
    assert max(seg) == pytest.approx(worst, rel=1e-6)


def test_a_cycle_within_generous_jerk_limits_is_reported_within(tmp_path: Path,
                                                                monkeypatch) -> None:
    jerk = np.full(6, 1e7)  # planned without them (a coarse grid's S-curve is slow)
    summary, util, text = _run(tmp_path, monkeypatch, jerk, PROGRAM + "limits: {jerk: off}\n")
    entry = summary["exports"]["trajectory_ros.yaml"]["jerk"]
    worst = float(np.max(util))
    assert 0 < worst < 1
    assert entry["within_limits"] and entry["max_utilisation"] == pytest.approx(worst, rel=1e-6)
    assert "within the jerk limits" in summary["jerk"] and "exceeds" not in text


#: Two process lines at 0.5 m/s (out and back, 200 mm each) with a wait after each, on
#: the IRB 1600 with its own jerk limits: the process moves keep the controller's law
#: (no energy-optimal solve), so the run is fast.
LINES = """\
name: two_lines
robot: {builtin: irb1600}
program:
  start: [-8.130102 deg, 21.670597 deg, 28.822392 deg, 0 deg, 39.507011 deg, -8.130102 deg]
  steps:
    - move:
        segments: [{line: {start: [0.70, -0.10, 0.40], end: [0.70, 0.10, 0.40]}}]
        speed: 0.5 m/s
    - wait: {duration: 0.1 s}
    - move:
        segments: [{line: {start: [0.70, 0.10, 0.40], end: [0.70, -0.10, 0.40]}}]
        speed: 0.5 m/s
    - wait: {duration: 0.1 s}
energy_model: electrical
cycle_time: {kind: industrial}
"""


def _irb_run(tmp_path: Path, scenario_text: str, name: str
             ) -> tuple[dict[str, Any], np.ndarray]:
    """``joulepath program`` on the built-in IRB 1600: summary and the csv's jerk / limit."""
    scenario = tmp_path / f"{name}.yaml"
    scenario.write_text(scenario_text)
    out = tmp_path / name
    res = runner.invoke(app, ["program", str(scenario), "--out", str(out), "--grid", "100",
                              "--points", "3", "--air-budget", "0"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())["program"]
    table = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    lim = np.asarray(summary["exports"]["trajectory.csv"]["jerk"]["limits_rad_s3"])
    return summary, _controller_util(table[:, 0], table[:, 1:7], table[:, 13:19], lim)


def test_jerk_on_by_default_keeps_the_written_cycle_within_the_robots_jerk_limits(
        tmp_path: Path) -> None:
    on, util_on = _irb_run(tmp_path, LINES, "on")
    off, util_off = _irb_run(tmp_path, LINES + "limits: {jerk: off}\n", "off")
    # the limits the csv is held against are the robot's own estimates
    own = np.asarray(irb1600().limits.jerk, dtype=float)
    assert on["exports"]["trajectory.csv"]["jerk"]["limits_rad_s3"] == pytest.approx(own)
    # oracle: numpy finite differences of the written samples; 1e-3 for the csv's digits
    assert float(np.max(util_on)) <= 1.0 + 1e-3
    assert on["jerk_limited"] and on["jerk_check"]["within_limits"]
    # both lines keep their programmed laws and the waits their written durations: no
    # slack to lay the second line on a tick (the cycle time is the controller's)
    assert on["jerk_check"]["moves_start_on_ticks"] is False
    assert "within the jerk limits" in on["jerk"]
    # the same program planned without them breaks them (the trapezoid ramps' steps)
    assert float(np.max(util_off)) > 1.5
    assert not off["jerk_limited"] and not off["jerk_check"]["within_limits"]
    # baseline and optimised at one cycle time, each run; jerk costs time
    for s in (on, off):
        assert s["cycle_time_s"] == pytest.approx(s["baseline_cycle_time_s"], rel=1e-9)
    assert on["baseline_cycle_time_s"] > off["baseline_cycle_time_s"]


#: Two process lines at 0.2 m/s one after the other in the same direction (100 mm each),
#: a fine stop between them and no wait: move A ends at rest where move B starts at rest.
#: Laid end to end, the sample across the stop held A's last deceleration and B's first
#: acceleration: 1.94 × joint 1's limit (measured with the standstill left out).
JOINED = """\
name: joined_lines
robot: {builtin: irb1600}
program:
  start: [-8.130102 deg, 21.670597 deg, 28.822392 deg, 0 deg, 39.507011 deg, -8.130102 deg]
  steps:
    - move:
        segments: [{line: {start: [0.70, -0.10, 0.40], end: [0.70, 0.0, 0.40]}}]
        speed: 0.2 m/s
    - move:
        segments: [{line: {start: [0.70, 0.0, 0.40], end: [0.70, 0.10, 0.40]}}]
        speed: 0.2 m/s
energy_model: electrical
cycle_time: {kind: industrial}
"""


def test_a_stop_between_two_moves_keeps_the_sampled_jerk_within_the_limits(
        tmp_path: Path) -> None:
    summary, util = _irb_run(tmp_path, JOINED, "joined")
    # oracle: numpy finite differences of the written samples across the whole cycle,
    # the join included (two steps from rest in one sample were up to 2 J before the
    # one-sample standstill); 1e-3 for the csv's digits
    assert float(np.max(util)) <= 1.0 + 1e-3
    assert summary["jerk_limited"] and summary["jerk_check"]["within_limits"]
    # the standstill between the moves lasts one controller sample of the robot
    settles = [w for w in summary["waits"] if w["settle"]]
    dt_c = irb1600().sample_time
    assert [w["baseline_time_s"] for w in settles] == pytest.approx([dt_c])
    assert summary["baseline_cycle_time_s"] == pytest.approx(
        sum(s["baseline_time_s"] for s in summary["segments"]) + dt_c, rel=1e-9)


# --- the cycle's last interval: a remainder of the controller period -----------------

def _edge_plans(dt: float, home: bool = False) -> tuple[Any, Any, float]:
    """One baseline (MoveJ above, MoveL down; jerk off), two idles after it.

    The moves end 0.02 dt after the grid point n dt; ``short``'s cycle ends 0.08 dt
    later (its last interval 0.1 dt, the idle's first sample the cycle's end), ``grid``'s
    on the next grid point (n + 1) dt: what a controller with period dt runs. ``home``:
    a MoveAbsJ back to the start after them (the cycle ends where it starts).
    """
    from helpers import CELL_ABOVE, CELL_DOWN, CELL_Q0, cell_source, controller_plan
    from joulepath.energy import Electrical
    from joulepath.path import TOOL_DOWN
    from joulepath.program.baseline import baseline
    from joulepath.program.model import Air, JointTarget, PoseTarget, Process, Program
    from joulepath.program.resolve import resolve

    steps = (
        Air(PoseTarget(CELL_ABOVE, TOOL_DOWN, name="pAbove"), cell_source(1), speed=1.5),
        Process(None, PoseTarget(CELL_DOWN, TOOL_DOWN, name="pPick"), 0.2, cell_source(2)),
    ) + ((Air(JointTarget(CELL_Q0), cell_source(3), speed=1.5),) if home else ())
    prog = Program("edge", steps, start=CELL_Q0)
    bl = baseline(resolve(prog, irb1600(), n=30), Electrical("regen"))
    t_moves = sum(m.time for m in bl.moves)
    n = int(t_moves // dt)
    step = t_moves / (n + 0.02)
    return controller_plan(bl, 0.08 * step), controller_plan(bl, 0.98 * step), step


def test_a_short_last_interval_is_no_jerk_alarm_and_a_real_step_still_is() -> None:
    from joulepath.program.exports import cycle_jerk, cycle_trajectory
    from joulepath.trajectory import Trajectory

    short, grid, dt = _edge_plans(irb1600().sample_time)
    ts, tg = cycle_trajectory(short, dt), cycle_trajectory(grid, dt)
    assert np.diff(ts.t)[-1] == pytest.approx(0.1 * dt, rel=1e-6)  # the remainder
    assert np.allclose(np.diff(tg.t), dt, rtol=1e-9)  # the controller's own grid
    # the oracle: the law on the controller's grid (the cycle ending on it), plain
    # differences of its samples; the limit 5 % above its largest jerk (all joints)
    worst = float(np.max(np.abs(np.diff(tg.qdd, axis=0)) / dt))
    lim = np.full(6, 1.05 * worst)
    plain = np.abs(np.diff(ts.qdd, axis=0)) / np.diff(ts.t)[:, None] / lim
    assert float(np.max(plain)) > 1.2  # the quotient over the remainder: a false alarm
    cj = cycle_jerk(short, ts, lim)
    assert cj.within()
    assert cj.max_utilisation == pytest.approx(1 / 1.05, rel=1e-6)
    # a real step is still caught: 3 × the limit over one period, inside the cycle ...
    k = ts.t.shape[0] // 2
    qdd = np.array(ts.qdd)
    qdd[k, 1] += 3 * lim[1] * dt
    bad = cycle_jerk(short, Trajectory(ts.t, ts.s, ts.sd, ts.sdd, ts.q, ts.qd, qdd,
                                       ts.tau, ts.power), lim)
    assert not bad.within() and bad.per_joint[1] > 2.0
    assert bad.t_per_joint[1] in (pytest.approx(ts.t[k - 1]), pytest.approx(ts.t[k]))
    # ... and inside the remainder
    qdd = np.array(ts.qdd)
    qdd[-1, 1] += 3 * lim[1] * dt
    end = cycle_jerk(short, Trajectory(ts.t, ts.s, ts.sd, ts.sdd, ts.q, ts.qd, qdd,
                                       ts.tau, ts.power), lim)
    assert end.per_joint[1] > 1.9 and end.t_per_joint[1] == pytest.approx(ts.t[-2])


def test_a_closed_cycle_is_checked_into_the_next_cycles_start() -> None:
    from joulepath.program.exports import closed_cycle, cycle_jerk, cycle_trajectory

    dt = irb1600().sample_time
    short, _, step = _edge_plans(dt, home=True)
    plan = dataclasses.replace(short, waits=[*short.waits[:-1], dataclasses.replace(
        short.waits[-1], duration=0.0)])  # no idle: the cycle ends in its last move
    one = cycle_trajectory(plan, step)
    open_plan, _, _ = _edge_plans(dt)
    assert closed_cycle(one) and not closed_cycle(cycle_trajectory(open_plan, step))
    # the oracle: two cycles laid end to end, the second's first sample one period
    # after the first's last; plain differences of the samples over the periods
    t2 = np.concatenate([one.t, one.t[-1] + step + one.t])
    qdd2 = np.concatenate([one.qdd, one.qdd])
    steps = np.maximum(np.diff(t2), step)
    lim = np.full(6, 1.0)
    rate = np.abs(np.diff(qdd2, axis=0)) / steps[:, None]
    cj = cycle_jerk(plan, one, lim)
    np.testing.assert_allclose(cj.per_joint, np.max(rate, axis=0), rtol=1e-9, atol=1e-12)
    # the step into the next cycle is a sample of its own (at the cycle's end)
    seam = one.t.shape[0] - 1
    k = int(np.argmax(rate[:, 0]))
    assert (cj.t_per_joint[0] == pytest.approx(one.t[-1])) == (k == seam)


def test_jerk_ramps_that_do_not_fit_a_coarse_grid_are_refused_by_name() -> None:
    """A MoveJ on 30 points: the jerk-limited rest ramps need more intervals than that.

    It was a stalled law (b = 0 on the first interval) and a message about ṡ² from
    deep inside the planner; now the move's line and what to change.
    """
    from helpers import CELL_ABOVE, CELL_Q0, cell_source
    from joulepath.energy import Electrical
    from joulepath.path import TOOL_DOWN
    from joulepath.program.baseline import baseline
    from joulepath.program.model import Air, PoseTarget, Program
    from joulepath.program.resolve import StepInfeasible, resolve

    robot = irb1600()
    prog = Program("coarse", (Air(PoseTarget(CELL_ABOVE, TOOL_DOWN, name="pAbove"),
                                  cell_source(7), speed=1.5),), start=CELL_Q0)
    jerk = np.asarray(robot.limits.jerk, dtype=float)
    with pytest.raises(StepInfeasible, match=r"cell\.mod:7:.*finer grid"):
        baseline(resolve(prog, robot, n=30), Electrical("regen"), jerk=jerk)
    # the same move on 100 points has its ramps (the oracle that the move is runnable)
    bl = baseline(resolve(prog, robot, n=100), Electrical("regen"), jerk=jerk)
    assert bl.moves[0].solution.ok


def test_a_search_grid_without_jerk_rows_keeps_only_jerk_limited_laws() -> None:
    """Grid 200 (the 40-point search grid applies): the fronts and the shape search run
    without the jerk rows (optimize.JERK_FREE_SEARCH), every law the plan keeps has them.

    Oracle: the independent sampled check (verify: the law sampled at the controller
    rate, q̈ differenced, against the robot's jerk limits) of every kept law, and the
    cycle's samples recomputed with numpy from the cycle trajectory.
    """
    from helpers import CELL_ABOVE, CELL_Q0, cell_source
    from joulepath.energy import Electrical
    from joulepath.path import TOOL_DOWN
    from joulepath.program import optimize as opt_mod
    from joulepath.program.baseline import baseline
    from joulepath.program.exports import cycle_trajectory
    from joulepath.program.model import Air, JointTarget, PoseTarget, Program, Wait
    from joulepath.program.optimize import optimise
    from joulepath.program.resolve import resolve
    from joulepath.timelaw.verify import SAMPLE_TOL, verify

    assert opt_mod.JERK_FREE_SEARCH
    robot = irb1600()
    jerk = np.asarray(robot.limits.jerk, dtype=float)
    prog = Program("search", (
        Air(PoseTarget(CELL_ABOVE, TOOL_DOWN, name="pAbove"), cell_source(1), speed=1.5),
        Wait(0.2, cell_source(2)),
        Air(JointTarget(CELL_Q0), cell_source(3), speed=1.5)), start=CELL_Q0)
    res = resolve(prog, robot, n=200)
    own = baseline(res, Electrical("regen"), jerk=jerk)
    bl = baseline(res, Electrical("regen"), jerk=jerk, cycle_time=own.cycle_time + 0.5)
    plan = optimise(bl)
    assert plan.energy < bl.energy
    for mp in plan.moves:
        assert mp.problem.jerk_max is not None
        assert np.allclose(mp.problem.jerk_max, jerk)
        assert mp.solution.profile is not None
        check = verify(mp.problem, mp.solution.profile)
        assert check.passed, check.violations
        assert float(np.max(check.utilisation["jerk"])) <= 1.0 + SAMPLE_TOL
    traj = cycle_trajectory(plan)
    util = _controller_util(np.asarray(traj.t), np.asarray(traj.q), np.asarray(traj.qdd), jerk)
    assert float(np.max(util)) <= 1.0 + SAMPLE_TOL
