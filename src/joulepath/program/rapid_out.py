r"""The optimised program written back as a RAPID module, each move re-checked first.

The module keeps the program's structure: one ``PROC main`` with the steps in order.

* A process move is the ``MoveL`` (``MoveC`` with its circle point) to its target, as
  a robtarget in the base frame (``\WObj`` is ``wobj0``: the reader applied the work
  objects), with speeddata whose v_tcp is the move's mean TCP speed and ``\T`` its
  planned duration, which the controller keeps instead of the speed.
* An air move is a ``MoveAbsJ`` chain: the interior waypoints of its shape (if it was
  re-shaped) with ``z10`` between them, then its target; each with ``\T`` the time the
  planned law takes between them.
* A wait is ``WaitTime`` with its planned duration (a comment says where the brakes
  may engage); the end-of-cycle idle is a last ``WaitTime``; events are written as
  they were read (``SetDO``, ``PulseDO``), a payload change as ``GripLoad``.
* A curved process path given as such (a scenario ``move`` with a polyline, spline,
  circle or several segments) is a chain of :data:`CHAIN_POINTS` ``MoveL`` through
  points on it (``z1`` between them), each with its planned ``\T``.
* Lines the planner joined by their zones (one blended move) are written again one by
  one, each with its own zone and ``\T`` the planned time from corner to corner.
* A fly-by move (moves joined at their zones,
  :mod:`joulepath.program.flyby`) is written part by part as programmed: ``MoveAbsJ``
  to an air part's end joints, ``MoveL`` / ``MoveC`` to a process part's target, each
  with its own zone and ``\T`` the planned time from corner to corner (the middle of
  each blend).
* I/O events a fly-by runs through (``SetDO`` / ``PulseDO`` between two of its parts)
  are written back in place, between the two moves; the controller runs them at the
  middle of the corner path, as the plan does.
* Zones are written as programmed (elsewhere the plan stops at every move's end; where
  a programmed zone is planned as a stop, the move's comment says why:
  :attr:`~joulepath.program.resolve.ResolvedMove.zone_stop`).

Before anything is written, every move's planned law is sampled at the controller rate
and re-checked against the robot's limits by :func:`joulepath.report.recheck.
require_within_limits` (RNEA and friction recomputed from q, q̇, q̈; it did not produce
the law). Units: mm, deg, mm/s, kg·m², quaternions (w, x, y, z).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from joulepath.path import Polyline
from joulepath.program.model import Air, Event, JointTarget, Load, PoseTarget, Process
from joulepath.program.optimize import MovePlan, ProgramPlan, WaitPlan
from joulepath.program.resolve import (
    ResolvedEvent,
    ResolvedMove,
    ResolvedWait,
    cfx_of,
    quadrant,
)
from joulepath.report.export.common import atomic_write
from joulepath.report.export.rapid_module import _ascii, _num, _rapid_name
from joulepath.report.export.rapid_targets import ZONES_MM
from joulepath.report.recheck import require_within_limits
from joulepath.robot.robot import Payload, Robot
from joulepath.trajectory import Trajectory, sample_trajectory

#: Zone between the waypoints of a re-shaped air move.
VIA_ZONE = "z10"

#: Points (and zone between them) by which a curved process path given as such (not a
#: line or an arc) is written as a MoveL chain.
CHAIN_POINTS = 12
CHAIN_ZONE = "z1"

#: RAPID's load0 (no load) has this mass [kg]; a payload this light is written as load0.
LOAD0_MASS = 0.001


def move_trajectory(mp: MovePlan) -> Trajectory:
    """The move's planned law sampled at the controller rate."""
    assert mp.solution.profile is not None
    return sample_trajectory(mp.problem.dynamics, mp.solution.profile)


def recheck_moves(plan: ProgramPlan) -> list[Trajectory]:
    """Sample and re-check every move (see the module).

    Raises:
        LimitViolation: a move's sampled law breaks a limit (its message names it).
    """
    out = []
    for mp in plan.moves:
        traj = move_trajectory(mp)
        require_within_limits(traj, mp.move.robot, what=f"{mp.move.source} ({mp.move.name})")
        out.append(traj)
    return out


def _quat(r: np.ndarray) -> np.ndarray:
    x, y, z, w = Rotation.from_matrix(r).as_quat()
    q = np.array([w, x, y, z])
    return q if q[0] >= 0 else -q


def _vec(v: np.ndarray, digits: int = 4) -> str:
    return ",".join(_num(float(x), digits) for x in v)


def _config(q: np.ndarray, target: PoseTarget | None,
            robot: Robot | None = None) -> tuple[int, int, int, int]:
    """The target's confdata, or the joints' (cfx's upper bits from ``robot``'s arm)."""
    if target is not None and target.config is not None:
        return target.config
    if q.shape[0] < 6:
        return (0, 0, 0, 0)
    cfx = cfx_of(robot, q) if robot is not None else (1 if q[4] < 0 else 0)
    return (quadrant(float(q[0])), quadrant(float(q[3])), quadrant(float(q[5])), cfx)


def _robtarget(name: str, pose: np.ndarray, cfg: tuple[int, int, int, int]) -> str:
    return (f"    CONST robtarget {name}:=[[{_vec(1e3 * pose[:3, 3], 6)}],"
            f"[{_vec(_quat(pose[:3, :3]), 8)}],[{','.join(str(c) for c in cfg)}],"
            "[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];")


def _jointtarget(name: str, q: np.ndarray) -> str:
    vals = np.zeros(6)
    vals[:min(6, q.shape[0])] = np.degrees(q[:6])
    return (f"    CONST jointtarget {name}:=[[{_vec(vals, 6)}],"
            "[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];")


def _loaddata(p: Payload | None) -> str:
    if p is None or p.mass <= 0:
        return "[0.001,[0,0,0.001],[1,0,0,0],0,0,0]"
    inertia = np.asarray(p.inertia, dtype=float)
    if np.allclose(inertia, np.diag(np.diag(inertia)), rtol=0.0, atol=1e-15):
        w, aom = np.diag(inertia), np.array([1.0, 0.0, 0.0, 0.0])
    else:  # principal axes as the axes of moment
        w, v = np.linalg.eigh(inertia)
        if np.linalg.det(v) < 0:
            v[:, 0] = -v[:, 0]
        aom = _quat(v)
    return (f"[{_num(p.mass, 4)},[{_vec(1e3 * p.com)}],[{_vec(aom, 6)}],"
            f"{_num(max(w[0], 0.0), 6)},{_num(max(w[1], 0.0), 6)},{_num(max(w[2], 0.0), 6)}]")


def _tooldata(name: str, step: Process | Air) -> str:
    """The ``PERS tooldata`` declaration of a step's tool: TCP [mm], rotation, tool load."""
    t = np.asarray(step.tool, dtype=float)
    return (f"    PERS tooldata {name}:=[TRUE,[[{_vec(1e3 * t[:3, 3])}],"
            f"[{_vec(_quat(t[:3, :3]), 9)}]],{_loaddata(step.tool_load)}];")


def _zone(z: float, zones: dict[float, str], decls: list[str]) -> str:
    if z <= 0:
        return "fine"
    mm = 1e3 * z
    for name, r in ZONES_MM.items():
        if name != "fine" and abs(r - mm) < 1e-9:
            return name
    if z not in zones:
        zones[z] = f"zJp{len(zones) + 1}"
        decls.append(f"    CONST zonedata {zones[z]}:=[FALSE,{_num(mm, 3)},{_num(1.5 * mm, 3)},"
                     f"{_num(1.5 * mm, 3)},{_num(0.15 * mm, 3)},{_num(1.5 * mm, 3)},"
                     f"{_num(0.15 * mm, 3)}];")
    return zones[z]


def rapid_text(plan: ProgramPlan, *, module: str = "JoulepathProgram", title: str = "",
               speeds: Mapping[int, float | tuple[float, ...]] | None = None,
               idle_time: float | None = None) -> str:
    r"""The RAPID module of the optimised program (see the module).

    Args:
        plan: the optimised program.
        module: the module's name.
        title: its first comment line.
        speeds: the speeddata form: v_tcp [m/s] of every move, keyed by ``id(MovePlan)``
            (:func:`joulepath.program.speeddata.speeddata_plan`; a fly-by move: one per
            part); the moves are written without ``\T``, each at its speed. Default:
            the timed form (``\T``).
        idle_time: the end-of-cycle idle written [s]; default the plan's.
    """

    def timed(t: float) -> str:
        return "" if speeds is not None else f"\\T:={_num(t, 6)}"

    def v_tcp(mp: MovePlan) -> float:
        if speeds is not None:
            v = speeds[id(mp)]
            assert not isinstance(v, tuple)
            return v
        return float(mp.move.path.s[-1] - mp.move.path.s[0]) / mp.time
    bl = plan.baseline
    res = bl.resolved
    mod = _rapid_name(module, "Jp")
    decls: list[str] = []
    body: list[str] = []
    tools: dict[tuple[bytes, bytes], str] = {}
    loads: dict[bytes, str] = {}
    zones: dict[float, str] = {}
    move_of = {id(mp.move): mp for mp in plan.moves}
    wait_of = {id(wp.baseline.wait): wp for wp in plan.waits}

    def tool_name(step: Process | Air) -> str:
        key = (np.asarray(step.tool, dtype=float).tobytes(),
               b"" if step.tool_load is None else repr((step.tool_load.mass,
                                                         step.tool_load.com.tolist())).encode())
        if key not in tools:
            name = f"tJp{len(tools) + 1}"
            tools[key] = name
            decls.append(_tooldata(name, step))
        return tools[key]

    n_target = 0
    by_index = {item.index: item for item in res.items
                if not (isinstance(item, ResolvedWait) and item.settle)}
    # the standstills of one controller sample at stops between moves (program.settle)
    settle_at = {item.index: item for item in res.items
                 if isinstance(item, ResolvedWait) and item.settle}
    joined = {m for item in res.items if isinstance(item, ResolvedMove)
              for m in item.members[1:]}
    # I/O events a fly-by runs through are written between its parts
    joined |= {ev.index for item in res.items if isinstance(item, ResolvedMove)
               and item.flyby is not None for _, ev in item.flyby.events}
    for i, step_i in enumerate(res.program.steps):
        if i in joined:  # written with the first line of its group
            continue
        if i not in by_index:
            if isinstance(step_i, Process | Air):  # a move to where the robot already is
                n_target += 1
                body.append(_still_move(step_i, n_target, tool_name(step_i),
                                        _zone(step_i.zone, zones, decls), decls))
            continue
        item = by_index[i]
        if i in settle_at:
            body.append(_wait_line(wait_of[id(settle_at[i])], bl.standstill.brake_delay,
                                   "stop of one controller sample (jerk limits)"))
        if isinstance(item, ResolvedMove):
            mp = move_of[id(item)]
            tool = tool_name(item.step)
            zone = _zone(item.zone, zones, decls)
            why = f"; zone planned as a stop: {item.zone_stop}" if item.zone_stop else ""
            src = f"  ! {_ascii(str(item.source) + why)}"
            if item.flyby is not None:
                # moves joined at their zones (fly-by): each part to its
                # target with its own zone, timed from corner to corner (the middle of
                # each blend), written as programmed (MoveAbsJ / MoveL / MoveC)
                fb = item.flyby
                durations = _flyby_durations(mp)
                part_v = (speeds[id(mp)] if speeds is not None else
                          tuple(_part_speed(mp, k) for k in range(len(fb.parts))))
                assert isinstance(part_v, tuple)
                for k, part in enumerate(fb.parts):
                    # an event at the corner before this part, where it was written
                    body.extend(_event_line(ev.step) for j, ev in fb.events  # type: ignore[arg-type]
                                if j == k - 1)
                    pst = part.step
                    n_target += 1
                    zk = _zone(part.zone, zones, decls)
                    vname = _speed_decl(mp, n_target, decls, part_v[k])
                    tail = f"{timed(durations[k])}, {zk}, {tool}"
                    src_k = (src if k == len(fb.parts) - 1
                             else f"  ! {_ascii(str(pst.source))}")
                    q_end = np.asarray(part.path.q[-1])
                    if part.kind == "air":
                        decls.append(_jointtarget(f"jJp{n_target}", q_end))
                        body.append(f"        MoveAbsJ jJp{n_target}, {vname}{tail};{src_k}")
                        continue
                    assert isinstance(pst, Process)
                    tgt = pst.target
                    pose = tgt.matrix() if tgt is not None else part.robot.fk(q_end)
                    decls.append(_robtarget(f"pJp{n_target}", pose,
                                            _config(q_end, tgt, part.robot)))
                    if pst.via is not None:
                        decls.append(_robtarget(f"cJp{n_target}", pst.via.matrix(),
                                                _config(_mid_q(part), pst.via, part.robot)))
                        body.append(f"        MoveC cJp{n_target}, pJp{n_target}, {vname}"
                                    f"{tail}\\WObj:=wobj0;{src_k}")
                    else:
                        body.append(f"        MoveL pJp{n_target}, {vname}{tail}"
                                    f"\\WObj:=wobj0;{src_k}")
            elif item.kind == "process" and item.members:
                # lines joined by their zones: each to its target, timed by the law at
                # the corner (the middle of its blend), with its own zone
                for k, t_k in zip(item.members, _corner_durations(mp), strict=True):
                    st = res.program.steps[k]
                    assert isinstance(st, Process) and st.target is not None
                    n_target += 1
                    name = f"pJp{n_target}"
                    decls.append(_robtarget(name, st.target.matrix(),
                                            _config(np.asarray(item.path.q[-1]), st.target,
                                                    item.robot)))
                    vname = _speed_decl(mp, n_target, decls, v_tcp(mp))
                    body.append(f"        MoveL {name}, {vname}"
                                f"{timed(t_k)}, {_zone(st.zone, zones, decls)}, {tool}"
                                f"\\WObj:=wobj0;  ! {_ascii(str(st.source))}"
                                + (_ascii(why) if k == item.members[-1] else ""))
            elif item.kind == "process":
                assert isinstance(item.step, Process)
                n_target += 1
                name = f"pJp{n_target}"
                tgt = item.step.target
                pose = tgt.matrix() if tgt is not None else item.robot.fk(item.path.q[-1])
                end_decl = _robtarget(name, pose, _config(np.asarray(item.path.q[-1]),
                                                          item.step.target, item.robot))
                decls.append(end_decl)
                speed = f"vJp{n_target}"
                decls.append(f"    CONST speeddata {speed}:=[{_num(1e3 * v_tcp(mp), 3)},"
                             "500,5000,1000];")
                if item.step.via is not None or (item.step.path is not None and
                                                 item.path.cartesian is not None and
                                                 _is_arc(item)):
                    via = item.step.via
                    mid = via.matrix() if via is not None else item.robot.fk(_mid_q(item))
                    cname = f"cJp{n_target}"
                    decls.append(_robtarget(cname, mid, _config(_mid_q(item), via, item.robot)))
                    body.append(f"        MoveC {cname}, {name}, {speed}{timed(mp.time)}, "
                                f"{zone}, {tool}\\WObj:=wobj0;{src}")
                elif item.step.path is not None and type(item.step.path).__name__ != "Line":
                    # a curved path given as such (polyline, spline, circle, composite):
                    # MoveL through points on it, each timed by the planned law
                    decls.remove(end_decl)  # the chain's last point is the end
                    for k, (pose_k, q_k, t_k) in enumerate(_path_points(mp)):
                        nk = f"{name}_{k + 1}"
                        decls.append(_robtarget(nk, pose_k, _config(q_k, None, item.robot)))
                        last = k == CHAIN_POINTS - 1
                        body.append(f"        MoveL {nk}, {speed}{timed(t_k)}, "
                                    f"{zone if last else CHAIN_ZONE}, {tool}\\WObj:=wobj0;"
                                    + (src if last else ""))
                else:
                    body.append(f"        MoveL {name}, {speed}{timed(mp.time)}, {zone}, "
                                f"{tool}\\WObj:=wobj0;{src}")
            else:
                assert isinstance(item.step, Air)
                points, times = _air_points(mp)
                vair = "v1000"
                if speeds is not None:
                    vair = f"vJp{n_target + 1}"
                    decls.append(f"    CONST speeddata {vair}:=[{_num(1e3 * v_tcp(mp), 3)},"
                                 "500,5000,1000];")
                for k, (q, t) in enumerate(zip(points, times, strict=True)):
                    n_target += 1
                    name = f"jJp{n_target}"
                    decls.append(_jointtarget(name, q))
                    last = k == len(points) - 1
                    body.append(f"        MoveAbsJ {name}, {vair}{timed(t)}, "
                                f"{zone if last else VIA_ZONE}, {tool};"
                                + (src if last else ""))
        elif isinstance(item, ResolvedWait):
            body.append(_wait_line(wait_of[id(item)], bl.standstill.brake_delay))
        elif isinstance(item, ResolvedEvent):
            step = item.step
            if isinstance(step, Load):
                if step.payload.mass <= LOAD0_MASS:
                    body.append("        GripLoad load0;")
                else:
                    key = repr((step.payload.mass, step.payload.com.tolist())).encode()
                    if key not in loads:
                        loads[key] = f"ldJp{len(loads) + 1}"
                        decls.append(f"    PERS loaddata {loads[key]}:={_loaddata(step.payload)};")
                    body.append(f"        GripLoad {loads[key]};")
            else:
                assert isinstance(step, Event)
                body.append(_event_line(step))
    idle = plan.waits[-1]
    if idle_time is not None:
        idle = dataclasses.replace(idle, duration=idle_time)
    if idle.duration > 1e-6:
        body.append(_wait_line(idle, bl.standstill.brake_delay, "end-of-cycle idle"))
    head = [
        title or f"Program {res.program.name} optimised by joulepath",
        f"Cycle time {plan.cycle_time:.4f} s (baseline {bl.cycle_time:.4f} s); energy "
        f"{plan.energy:.3f} J planned vs {bl.energy:.3f} J baseline ({bl.model.name} model).",
    ] + ([
        "Each move carries its planned duration as \\T (the controller keeps it instead of",
        "the speed); v_tcp is the move's mean TCP speed. Inside a move the plan's speed varies,",
        "which speeddata cannot express: the joint trajectory export carries the exact law.",
    ] if speeds is None else [
        "Speeddata form: no \\T; each move's v_tcp is the speed at which the controller's",
        "constant-speed law with ramps takes the move's planned time (summary.json prices",
        "this module with that law). The exact law is in the joint trajectory exports.",
    ]) + [
        "The plan stops at the end of every move but between lines joined by a zone and",
        "at fly-by zones (I/O events run at the middle of the corner); the zones are",
        "written as programmed, and where the plan stops at one a comment says why.",
        "Targets are in the base frame (wobj0); joint values follow the robot model.",
    ]
    lines = [f"MODULE {mod}"] + ["    ! " + _ascii(h) for h in head] + [""]
    lines += decls + ["", "    PROC main()"] + body + ["    ENDPROC", "ENDMODULE", ""]
    return "\n".join(lines)


def _still_move(step: Process | Air, n: int, tool: str, zone: str, decls: list[str]) -> str:
    """A move the cycle starts at its target (left out by the planner), as written."""
    note = f"  ! {_ascii(str(step.source))}: already there in the cycle"
    target = step.target
    if isinstance(target, JointTarget):
        decls.append(_jointtarget(f"jJp{n}", np.asarray(target.q, dtype=float)))
        return f"        MoveAbsJ jJp{n}, v1000, {zone}, {tool};{note}"
    assert target is not None
    decls.append(_robtarget(f"pJp{n}", target.matrix(), target.config or (0, 0, 0, 0)))
    instr = "MoveJ" if isinstance(step, Air) else "MoveL"
    return f"        {instr} pJp{n}, v1000, {zone}, {tool}\\WObj:=wobj0;{note}"


def _is_arc(item: ResolvedMove) -> bool:
    return type(item.path.cartesian).__name__ == "Arc"


def _mid_q(item: ResolvedMove) -> np.ndarray:
    s_mid = 0.5 * (item.path.s[0] + item.path.s[-1])
    q, _, _ = item.path.interpolate(np.array([s_mid]))
    return np.asarray(q[0])


def _speed_decl(mp: MovePlan, n: int, decls: list[str], v: float | None = None) -> str:
    """Declare vJp<n>, v [m/s] (default the move's mean TCP speed); return its name."""
    if v is None:
        v = float(mp.move.path.s[-1] - mp.move.path.s[0]) / mp.time
    decls.append(f"    CONST speeddata vJp{n}:=[{_num(1e3 * v, 3)},"
                 "500,5000,1000];")
    return f"vJp{n}"


def _flyby_durations(mp: MovePlan) -> list[float]:
    """Time of every part of a fly-by move, from corner to corner [s] (blend middles)."""
    prof = mp.solution.profile
    assert prof is not None and mp.move.flyby is not None
    t_w = np.interp(np.concatenate([[prof.s[0]], mp.move.flyby.corners]), prof.s,
                    prof.times)
    return [float(x) for x in np.diff(t_w)]


def _part_speed(mp: MovePlan, k: int) -> float:
    """Mean TCP speed of part k of a fly-by move between its corners [m/s]."""
    fb = mp.move.flyby
    assert fb is not None
    path = mp.move.path
    a = float(path.s[0]) if k == 0 else float(fb.corners[k - 1])
    b = float(fb.corners[k])
    s = np.linspace(a, b, 64)
    q, _, _ = path.interpolate(s)
    pos = np.array([mp.move.robot.fk(x)[:3, 3] for x in q])
    length = float(np.sum(np.linalg.norm(np.diff(pos, axis=0), axis=1)))
    return length / max(_flyby_durations(mp)[k], 1e-9)


def _corner_durations(mp: MovePlan) -> list[float]:
    """Time from corner to corner of a joined group [s] (its polyline's waypoint_s)."""
    prof = mp.solution.profile
    assert prof is not None
    cart = mp.move.path.cartesian
    assert isinstance(cart, Polyline)
    s_w = np.asarray(cart.waypoint_s, dtype=float)
    t_w = np.interp(s_w, prof.s, prof.times)
    return [float(x) for x in np.diff(t_w)]


def _path_points(mp: MovePlan) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Points along a process path: pose (4, 4), joints (dof,), time from the last [s].

    :data:`CHAIN_POINTS` of them, equally spaced in s, the last at the path's end.
    """
    prof = mp.solution.profile
    assert prof is not None
    path = mp.move.path
    s_k = np.linspace(path.s[0], path.s[-1], CHAIN_POINTS + 1)
    q_k, _, _ = path.interpolate(s_k)
    t_k = np.interp(s_k, prof.s, prof.times)
    robot = mp.move.robot
    return [(robot.fk(q_k[k]), np.asarray(q_k[k]), float(t_k[k] - t_k[k - 1]))
            for k in range(1, CHAIN_POINTS + 1)]


def _air_points(mp: MovePlan) -> tuple[list[np.ndarray], list[float]]:
    """The MoveAbsJ targets of an air move and the time to each from the one before."""
    q_end = np.asarray(mp.move.path.q[-1])
    if mp.shape is None:
        return [q_end], [mp.time]
    prof = mp.solution.profile
    assert prof is not None
    w = mp.shape.waypoints
    # The waypoints' path coordinates: the chord lengths JointPath.from_waypoints uses.
    u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))])
    t_at = np.interp(u, prof.s, prof.times)
    return [np.asarray(x) for x in w[1:]], [float(x) for x in np.diff(t_at)]


def _wait_line(wp: WaitPlan, delay: float, what: str = "") -> str:
    note = f"brakes may engage after {delay:g} s" if wp.brakes else "held under servo"
    extra = f"{what}; " if what else ""
    written = wp.baseline.duration
    changed = "" if abs(wp.duration - written) < 1e-9 else f", written {written:g} s"
    return f"        WaitTime {_num(wp.duration, 4)};  ! {extra}{note}{changed}"


def _event_line(step: Event) -> str:
    text = step.source.text.strip()
    if step.source.file.lower().endswith((".mod", ".modx", ".prg")) and text:
        return "        " + _ascii(text if text.endswith(";") else text + ";")
    return f"        ! event: {_ascii(step.name)}"


def write_program_rapid(plan: ProgramPlan, path: str | Path, *,
                        module: str = "JoulepathProgram", title: str = "") -> Path:
    """Re-check every move, then write the module atomically.

    Raises:
        LimitViolation: a move breaks a limit (nothing is written).
    """
    recheck_moves(plan)
    text = rapid_text(plan, module=module, title=title)
    return atomic_write(path, lambda f: f.write(text))
