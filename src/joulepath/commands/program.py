r"""``joulepath program SCENARIO --out DIR``: price and optimise a whole robot program.

Edge code: reads the scenario and its program (:func:`joulepath.program.load.load_program`),
runs the baseline and the optimisation (:mod:`joulepath.program`), prints a table and
writes the output folder atomically (:func:`joulepath.output.write_folder`):
``summary.json`` (its ``program`` section), ``program.mod`` (the optimised program as
RAPID, every move re-checked first), ``program_power.png`` (supply power and TCP speed
over the cycle, baseline and optimised, segments marked) and ``cycle.csv`` (the
optimised cycle at the controller rate: time, segment, supply power, TCP speed, joint
angles and velocities; standstills as two samples at their ends).

Also: ``program_speeddata.mod`` (the same program with one speeddata per move and no
``\T``, priced by the controller-like law, :mod:`joulepath.program.speeddata`),
``trajectory.csv``, ``trajectory_ros.yaml`` and ``trajectory_absj.mod`` (RAPID, one
``MoveAbsJ`` with ``\T`` per sample) (the whole optimised cycle as one joint
trajectory on a uniform controller-rate grid, re-checked against the limits,
:mod:`joulepath.program.exports`) and ``report.html`` (:mod:`joulepath.report.program_html`).
The energy of each export is in summary.json's ``program.exports`` and on the terminal.

Jerk: on by default, as for path scenarios (:func:`joulepath.scenario.load.jerk_limits`):
every move is planned with the robot's jerk limits (S-curve ramps in the controller-like
baseline, the jerk rows in every energy-optimal solve, :func:`joulepath.program.baseline.
with_jerk`); ``limits: {jerk: off}`` opts out. Either way the whole cycle's sampled joint
jerk is measured against the robot's jerk limits (:func:`joulepath.program.exports.
cycle_jerk`) and reported — summary.json (``program.jerk``, ``program.jerk_check``, each
trajectory export's ``jerk``, each segment's ``jerk_max_utilisation``), the terminal and
report.html say "within the jerk limits" or "exceeds jerk by X % at segment …, t = …";
the files are still written (the planned law, marked as such).
"""

from __future__ import annotations

import csv
import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np

from joulepath import __version__
from joulepath._json import dumps as json_dumps
from joulepath.output import write_folder
from joulepath.placement.keepout import Box
from joulepath.program.baseline import Baseline, baseline
from joulepath.program.exports import (
    CycleJerk,
    absj_module_text,
    cycle_jerk,
    cycle_trajectory,
    write_cycle_csv,
    write_cycle_ros,
)
from joulepath.program.load import load_program
from joulepath.program.model import Event
from joulepath.program.optimize import Options, ProgramPlan, optimise
from joulepath.program.rapid_out import rapid_text, recheck_moves
from joulepath.program.resolve import ResolvedEvent, ResolvedMove, ResolvedWait, resolve
from joulepath.program.speeddata import SpeedPlan, speeddata_plan
from joulepath.program.standstill import Standstill
from joulepath.program.ticks import starts_on_ticks
from joulepath.program.timeline import Timeline, TimelineBuilder, event_times
from joulepath.scenario.load import (
    build_robot,
    energy_model_of,
    input_files,
    jerk_limits,
    load_scenario,
)
from joulepath.trajectory import Trajectory

SUMMARY = "summary.json"
MODULE = "program.mod"
PLOT = "program_power.png"
CYCLE = "cycle.csv"
SPEED_MODULE = "program_speeddata.mod"
TRAJ_CSV = "trajectory.csv"
TRAJ_ROS = "trajectory_ros.yaml"
TRAJ_ABSJ = "trajectory_absj.mod"
REPORT = "report.html"


def _cycle_time(sc: Any, takt: float | None) -> float | None:
    ct = sc.cycle_time
    if ct.kind == "fixed":
        return float(ct.value)
    return takt  # industrial (the program's own time, or the takt), max/free alike


def timelines(plan: ProgramPlan) -> tuple[Timeline, Timeline]:
    """The baseline's and the optimised program's cycle in time."""
    bl = plan.baseline
    base = TimelineBuilder(bl.model, bl.standstill)
    opt = TimelineBuilder(bl.model, bl.standstill)
    moves = iter(zip(bl.moves, plan.moves, strict=True))
    waits = iter(zip(bl.waits, plan.waits[:-1], strict=True))
    inside = {id(ev) for m in bl.resolved.moves if m.flyby is not None
              for _, ev in m.flyby.events}
    for item in bl.resolved.items:
        if isinstance(item, ResolvedMove):
            mb, mp = next(moves)
            names = [_event_name(ev) for _, ev in item.flyby.events] if item.flyby else []
            base.move(item.robot, mb.problem, mb.solution, item.kind, item.name,
                      list(zip(event_times(item, mb.solution), names, strict=True)))
            opt.move(item.robot, mp.problem, mp.solution, item.kind, item.name,
                     list(zip(event_times(item, mp.solution), names, strict=True)))
        elif isinstance(item, ResolvedEvent):
            if id(item) not in inside and isinstance(item.step, Event):
                base.event(_event_name(item))
                opt.event(_event_name(item))
        elif isinstance(item, ResolvedWait):
            wb, wp = next(waits)
            base.wait(wb.duration, wb.hold_power, wb.braked_power, False, "wait", item.q)
            opt.wait(wp.duration, wb.hold_power, wb.braked_power, wp.brakes, "wait", item.q)
    idle_b, idle_p = bl.idle, plan.waits[-1]
    q_end = bl.resolved.end
    base.wait(idle_b.duration, idle_b.hold_power, idle_b.braked_power, False, "idle", q_end)
    opt.wait(idle_p.duration, idle_b.hold_power, idle_b.braked_power, idle_p.brakes, "idle",
             q_end)
    return base.build(), opt.build()


def _event_name(ev: ResolvedEvent) -> str:
    return ev.step.name if isinstance(ev.step, Event) else "GripLoad"


def _events_entry(mb: Any, mp: Any) -> list[dict[str, Any]]:
    """The I/O events a fly-by runs through: name, source, when in the move [s]."""
    fb = mb.move.flyby
    if fb is None:
        return []
    t_b, t_p = event_times(mb.move, mb.solution), event_times(mb.move, mp.solution)
    return [{"name": _event_name(ev), "source": str(ev.step.source),
             "source_line": ev.step.source.line, "after_part": k,
             "baseline_at_s": tb, "at_s": tp}
            for (k, ev), tb, tp in zip(fb.events, t_b, t_p, strict=True)]


def summary_section(plan: ProgramPlan, jerk: CycleJerk | None = None,
                    planned: np.ndarray | None = None) -> dict[str, Any]:
    """The ``program`` section of summary.json.

    Args:
        plan: the optimised program.
        jerk: the optimised cycle's sampled jerk against the robot's jerk limits, or
            ``None`` (the robot has none).
        planned: the jerk limits the moves were planned with (dof,) [rad/s³], or
            ``None`` (``limits: {jerk: off}``, or a robot without jerk limits).
    """
    bl = plan.baseline
    split = plan.saving_split
    e0 = bl.energy
    segments = []
    for k, (mb, mp) in enumerate(zip(bl.moves, plan.moves, strict=True)):
        u = None if jerk is None or math.isnan(jerk.per_move[k]) else jerk.per_move[k]
        segments.append({
            "jerk_max_utilisation": u,
            "kind": mb.move.kind, "name": mb.move.name, "source": str(mb.move.source),
            "source_line": mb.move.source.line, "baseline_time_s": mb.time,
            "time_s": mp.time, "baseline_energy_J": mb.energy, "energy_J": mp.energy,
            "baseline_speed": mb.speed, "shaped": mp.shape is not None,
            "kept_programmed_law": mp.solution is mb.solution,
            # a programmed zone the plan stops at, and why (ResolvedMove.zone_stop)
            "zone_m": mb.move.zone,
            "zone_as_stop": mb.move.zone_stop or None,
            "events": _events_entry(mb, mp),
            "band": None if getattr(mb.move.step, "band", None) is None else
            [mb.move.step.band.min, mb.move.step.band.max],  # type: ignore[union-attr]
        })
    waits = []
    for wp in plan.waits:
        w = wp.baseline
        waits.append({"source": str(w.wait.source), "source_line": w.wait.source.line,
                      "baseline_time_s": w.duration, "time_s": wp.duration,
                      "holding_power_W": w.hold_power, "braked_power_W": w.braked_power,
                      "brakes": wp.brakes, "baseline_energy_J": w.energy,
                      "energy_J": wp.energy,
                      # a stop of one controller sample between two moves (program.settle)
                      "settle": w.wait.settle})
    return {
        "name": bl.resolved.program.name,
        "energy_model": bl.model.name,
        # Jerk is on by default, as for path scenarios; "within limits" means jerk too.
        "jerk": ("limited — every move planned with the jerk limits "
                 + ", ".join(f"{x:.4g}" for x in planned) + " rad/s³" if planned is not None
                 else "not limited — planned without jerk limits (limits.jerk: off, or "
                 "the robot has none)") + (
            "" if jerk is None else f"; the planned cycle's sampled jerk {jerk.verdict()}"),
        "jerk_limited": planned is not None,
        "jerk_check": None if jerk is None else {
            "within_limits": jerk.within(), "max_utilisation": jerk.max_utilisation,
            "joint": jerk.joint, "t_s": jerk.t, "segment": jerk.segment,
            # every move started on a controller tick (program.ticks): the cycle's
            # samples are each law's own re-checked ones
            "moves_start_on_ticks": all(starts_on_ticks(plan))},
        "baseline_energy_J": e0,
        "energy_J": plan.energy,
        "saving_pct": 100.0 * (e0 - plan.energy) / e0 if e0 else math.nan,
        "cycle_time_s": plan.cycle_time,
        "baseline_cycle_time_s": bl.cycle_time,
        "saving_split": {f"{k}_J": v for k, v in split.items()},
        "stages": [{"name": s.name, "energy_J": s.energy, "cycle_time_s": s.cycle_time}
                   for s in plan.stages],
        "multiplier_J_per_s": plan.multiplier,
        "time_split": plan.split,
        "standstill": {"brake_delay_s": bl.standstill.brake_delay,
                       "idle_power_W": bl.standstill.idle_power},
        "segments": segments,
        "waits": waits,
        "notes": list(getattr(bl.resolved.program, "notes", ())),
    }


def program_baseline(scenario: Path, *, grid: int = 100, standstill: Standstill | None = None,
                     workers: int = 1) -> tuple[Any, Baseline]:
    """Scenario and baseline of a program scenario, as ``joulepath program`` prices it.

    At the scenario's cycle time (its takt, or the program's own time), its energy model
    and δ, and the robot's jerk limits unless the scenario says ``limits: {jerk: off}``.
    """
    sc = load_scenario(scenario)
    base = scenario.parent
    prog = load_program(sc, base)
    robot = build_robot(sc, base)
    res = resolve(prog, robot, n=grid)
    # on by default, limits.jerk: off opts out (the rule of path scenarios)
    bl = baseline(res, energy_model_of(sc), standstill=standstill,
                  cycle_time=_cycle_time(sc, prog.cycle_time), min_speed=sc.min_speed,
                  jerk=jerk_limits(sc, robot), workers=workers)
    return sc, bl


def run_program(scenario: Path, *, grid: int = 100, options: Options | None = None,
                standstill: Standstill | None = None) -> tuple[Any, Baseline, ProgramPlan]:
    """Scenario, baseline and optimised plan of a program scenario."""
    opts = options or Options()
    sc, bl = program_baseline(scenario, grid=grid, standstill=standstill,
                              workers=opts.workers)
    if sc.placement is not None and sc.placement.keep_out and not opts.keep_out:
        # the scenario's keep-out boxes hold for the air moves' shapes too
        boxes = tuple(Box(b.name, b.min, b.max, b.links) for b in sc.placement.keep_out)
        opts = dataclasses.replace(opts, keep_out=boxes)
    return sc, bl, optimise(bl, opts)


def jerk_entry(jerk: CycleJerk | None, planned: bool = False) -> dict[str, Any]:
    """A trajectory export's ``jerk``: its sampled jerk against the robot's jerk limits.

    ``planned``: whether the moves were planned with jerk limits.
    """
    if jerk is None:
        return {"checked": False, "why": "no jerk limits (the robot has none)"}
    return {"checked": True, "enforced_in_planning": planned,
            "within_limits": jerk.within(), "verdict": jerk.verdict(),
            "max_utilisation": jerk.max_utilisation, "joint": jerk.joint, "t_s": jerk.t,
            "segment": jerk.segment, "limits_rad_s3": list(jerk.limits),
            "per_joint_max_utilisation": list(jerk.per_joint),
            "per_joint_t_s": list(jerk.t_per_joint),
            "per_joint_segment": list(jerk.segment_per_joint),
            "sampled_as": "(qdd[i+1] - qdd[i]) / max(t[i+1] - t[i], dt_c) of the written "
                          "samples (dt_c the controller period: the short last interval "
                          "counts as one), and for a closed cycle (qdd[0] - qdd[-1]) / "
                          "dt_c into the next cycle"}


def exports_section(plan: ProgramPlan, speed: SpeedPlan, traj: Trajectory,
                    jerk: CycleJerk | None = None, planned: bool = False) -> dict[str, Any]:
    """The ``program.exports`` section: every export's form, cycle time and energy."""
    on_time = all(m.on_time for m in speed.moves)
    law = {"form": "joint trajectory (the planned law, every controller-rate sample)",
           "jerk": jerk_entry(jerk, planned),
           "cycle_time_s": float(traj.t[-1]), "energy_J": plan.energy,
           "samples": int(traj.t.shape[0]),
           "sample_time_s": float(traj.t[1] - traj.t[0]) if traj.t.shape[0] > 1 else 0.0,
           "priced_as": "the optimised plan's energy (its laws, waits and brakes as planned)"}
    ctrl = {"cycle_time_s": speed.cycle_time, "energy_J": speed.energy,
            "priced_as": "the controller-like law (constant speed with trapezoid ramps, "
                         "the baseline's law) at each move's written speed, on the path "
                         "the plan runs; waits and brakes as planned",
            "all_moves_on_time": on_time,
            "moves": [{"name": m.plan.move.name, "source_line": m.plan.move.source.line,
                       "v_tcp_m_s": m.v_tcp, "time_s": m.time, "planned_time_s": m.plan.time,
                       "energy_J": m.energy, "on_time": m.on_time,
                       "target_time_s": m.target, "fastest_time_s": m.fastest,
                       **({"part_v_tcp_m_s": list(m.part_speeds)} if m.part_speeds else {})}
                      for m in speed.moves]}
    return {
        MODULE: {**ctrl, "form": "RAPID, each move's planned duration as \\T (the "
                 "controller runs its own law in it: priced as the speeddata module)"},
        SPEED_MODULE: {**ctrl, "form": "RAPID, one speeddata per move (no \\T), zones as "
                       "programmed"},
        TRAJ_CSV: law,
        TRAJ_ROS: law,
        TRAJ_ABSJ: {**law, "form": "RAPID, one MoveAbsJ per controller-rate sample with \\T "
                    "the sample time (standstills as WaitTime); the planned law's samples"},
    }


def _write(out: Path, summary: dict[str, Any], module: str, plan: ProgramPlan,
           lines: tuple[Timeline, Timeline], speed_module: str = "",
           traj: Trajectory | None = None, absj_module: str = "") -> None:
    (out / SUMMARY).write_text(json_dumps(summary, indent=2) + "\n", encoding="utf-8")
    (out / MODULE).write_text(module, encoding="ascii")
    if absj_module:
        (out / TRAJ_ABSJ).write_text(absj_module, encoding="ascii")
    if speed_module:
        (out / SPEED_MODULE).write_text(speed_module, encoding="ascii")
    robot = plan.moves[0].move.robot
    if traj is not None:
        write_cycle_csv(traj, robot.dof, out / TRAJ_CSV)
        write_cycle_ros(traj, list(robot.joint_names), out / TRAJ_ROS,
                        comment=f"{plan.baseline.resolved.program.name}: optimised cycle "
                        f"{plan.cycle_time:.6g} s, {plan.energy:.6g} J planned")
    with (out / CYCLE).open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        f.write(f"# written by joulepath {__version__}: optimised cycle, supply power "
                f"({plan.baseline.model.name})\n")
        _, opt = lines
        dof = opt.q.shape[1]
        w.writerow(["t_s", "segment", "power_W", "tcp_speed_m_s"]
                   + [f"q{j + 1}_rad" for j in range(dof)]
                   + [f"qd{j + 1}_rad_s" for j in range(dof)])
        for k in range(opt.t.shape[0]):
            w.writerow([f"{opt.t[k]:.6f}", int(opt.segment[k]), f"{opt.power[k]:.6g}",
                        f"{opt.tcp_speed[k]:.6g}"] + [f"{x:.9g}" for x in opt.q[k]]
                       + [f"{x:.6g}" for x in opt.qd[k]])
    from joulepath.report.program_plots import plot_program_power

    plot_program_power(lines[0], lines[1], out / PLOT,
                       title=f"{plan.baseline.resolved.program.name}: "
                       f"{plan.baseline.energy:.1f} J -> {plan.energy:.1f} J at "
                       f"{plan.cycle_time:.3f} s")
    from joulepath.report.program_html import render_program_report

    (out / REPORT).write_text(render_program_report(summary, out / PLOT), encoding="utf-8")


def program_command(scenario: Path, out: Path, *, grid: int, options: Options,
                    standstill: Standstill, force: bool, json_out: bool, quiet: bool,
                    out_console: Any) -> ProgramPlan:
    """Run baseline and optimisation, print, write the folder (see the module)."""
    sc, bl, plan = run_program(scenario, grid=grid, options=options, standstill=standstill)
    recheck_moves(plan)  # before anything is written
    module = rapid_text(plan, module=f"Jp_{bl.resolved.program.name}",
                        title=f"{sc.name}: optimised by joulepath {__version__}")
    traj = cycle_trajectory(plan)  # re-checked piece by piece, before anything is written
    absj = absj_module_text(traj, plan, module=f"Jp_{bl.resolved.program.name}_absj",
                            title=f"{sc.name}: the optimised cycle, one MoveAbsJ per "
                            f"sample, joulepath {__version__}")  # re-checked sample to sample
    speed = speeddata_plan(plan, workers=options.workers)
    speed_module = rapid_text(plan, module=f"Jp_{bl.resolved.program.name}_v",
                              title=f"{sc.name}: speeddata form, joulepath {__version__}",
                              speeds={id(m.plan): m.part_speeds or m.v_tcp
                                      for m in speed.moves},
                              idle_time=speed.idle_time if speed.idle_time >= 1e-3 else 0.0)
    lines = timelines(plan)
    robot = plan.moves[0].move.robot
    # measured against the robot's own limits even where planning opted out of them
    jerk = (None if robot.limits.jerk is None
            else cycle_jerk(plan, traj, np.asarray(robot.limits.jerk, dtype=float)))
    planned = plan.moves[0].problem.jerk_max
    section = summary_section(plan, jerk, planned)
    section["exports"] = exports_section(plan, speed, traj, jerk, planned is not None)
    summary = {"tool": "joulepath", "version": __version__, "scenario": sc.name,
               "program": section}
    write_folder(out, lambda tmp: _write(tmp, summary, module, plan, lines, speed_module,
                                         traj, absj), force=force,
                 command="program", inputs=input_files(sc, scenario))
    if json_out:
        print(json_dumps(summary, indent=2))
    elif not quiet:
        out_console.print(table(plan))
        ex = section["exports"]
        out_console.print(f"{MODULE}, {SPEED_MODULE}: {ex[SPEED_MODULE]['energy_J']:.2f} J at "
                          f"{ex[SPEED_MODULE]['cycle_time_s']:.3f} s (the controller-like law "
                          f"at the written speeds); {TRAJ_CSV}, {TRAJ_ROS}, {TRAJ_ABSJ}: "
                          f"{ex[TRAJ_CSV]['energy_J']:.2f} J (the planned law)")
        out_console.print(f"jerk: {section['jerk']}" + (
            "" if jerk is None or jerk.within() else f" ({TRAJ_CSV}, {TRAJ_ROS}, "
            f"{TRAJ_ABSJ} written all the same: the planned law"
            + ("" if planned is not None else ", not jerk-limited") + ")"))
        late = [m for m in speed.moves if not m.on_time]
        if late:
            out_console.print(f"note: {len(late)} move(s) ("
                              + ", ".join(f"{m.plan.move.name}, line {m.plan.move.source.line}"
                                          for m in late)
                              + ") are planned faster than the controller's constant-speed "
                              "law can run them: they run its fastest law and the other "
                              "moves are aimed at shorter times; the speeddata form takes "
                              f"{speed.cycle_time:.3f} s")
        out_console.print(f"wrote {out}")
    return plan


def table(plan: ProgramPlan) -> Any:
    """The segment table and the saving split (rich)."""
    from rich.table import Table

    bl = plan.baseline
    t = Table(title=f"program {bl.resolved.program.name}: cycle {plan.cycle_time:.3f} s "
              f"(baseline {bl.cycle_time:.3f} s), {bl.model.name} model", title_justify="left")
    for col in ("segment", "source", "T base s", "T s", "E base J", "E J"):
        t.add_column(col, justify="left" if col in ("segment", "source") else "right")
    for mb, mp in zip(bl.moves, plan.moves, strict=True):
        t.add_row(f"{mb.move.kind} {mb.move.name}" + (" (shaped)" if mp.shape else ""),
                  str(mb.move.source), f"{mb.time:.3f}", f"{mp.time:.3f}", f"{mb.energy:.2f}",
                  f"{mp.energy:.2f}")
    for wp in plan.waits:
        w = wp.baseline
        if w.duration <= 0 and wp.duration <= 1e-9:
            continue
        t.add_row("wait" + (" (brakes)" if wp.brakes else ""), str(w.wait.source),
                  f"{w.duration:.3f}", f"{wp.duration:.3f}", f"{w.energy:.2f}",
                  f"{wp.energy:.2f}")
    e0 = bl.energy
    t.add_row("total", "", f"{bl.cycle_time:.3f}", f"{plan.cycle_time:.3f}", f"{e0:.2f}",
              f"{plan.energy:.2f}", end_section=True)
    for s in plan.stages[1:]:
        t.add_row(f"after {s.name.replace('_', ' ')}", "", "", f"{s.cycle_time:.3f}", "",
                  f"{s.energy:.2f}")
    pct = 100 * (e0 - plan.energy) / e0 if e0 else math.nan
    t.caption = (f"saving {pct:.2f} %: " + ", ".join(
        f"{k.replace('_', ' ')} {v:.2f} J" for k, v in plan.saving_split.items()))
    return t
