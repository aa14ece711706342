r"""The optimised cycle as one joint trajectory at the controller rate, and its files.

:func:`cycle_trajectory` samples the whole optimised cycle on one uniform grid
t = 0, dt, 2 dt, … (dt the robot's controller sample time) and the cycle time as the
last sample: a move's samples come from its energy-optimal law exactly as
:func:`joulepath.trajectory.sample_trajectory` computes them (s(t) of the profile, the
joint path's quintic Hermite interpolant, τ from RNEA plus friction), a standstill's are
its joint angles at rest with τ = RNEA(q, 0, 0) + friction at rest. Each piece is
re-checked against the limits of the robot that runs it (the payload changes at
``GripLoad``) by :func:`joulepath.report.recheck.require_within_limits` before anything
is written — positions, speeds, accelerations and torques; not jerk: the moves are
planned with the jerk limits by default (each law re-checked on its own samples), but the
cycle's samples across a stop between two moves can hold two steps from rest and a
move's samples on the cycle's clock another phase (docs/programs.md, "Jerk in
programs"), so :func:`cycle_jerk` measures the cycle's sampled jerk against the robot's
jerk limits for the report instead of refusing it.

Files: :func:`write_cycle_absj` (RAPID, one ``MoveAbsJ`` with ``\T`` per sample, re-read
by the project's RAPID reader to the same joints), :func:`write_cycle_csv` (the columns
of :mod:`joulepath.report.export.csv_table`: t, q, qd, qdd, tau, power_W) and
:func:`write_cycle_ros` (a ROS 2 ``trajectory_msgs/msg/JointTrajectory`` as
:mod:`joulepath.report.export.ros` writes it).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np

from joulepath.dynamics.rnea_batch import rnea_batch
from joulepath.friction.at_rest import path_friction
from joulepath.program.model import Air, Event, Load, Process
from joulepath.program.optimize import MovePlan, ProgramPlan, WaitPlan
from joulepath.program.resolve import ResolvedEvent, ResolvedMove, ResolvedWait
from joulepath.program.ticks import ON_TICK
from joulepath.program.timeline import event_times
from joulepath.report.export.common import atomic_write
from joulepath.report.export.csv_table import csv_header
from joulepath.report.export.rapid_module import _ascii, _num, _rapid_name
from joulepath.report.export.ros import write_joint_trajectory_yaml
from joulepath.report.recheck import RTOL, recomputed_torque, require_within_limits
from joulepath.robot.robot import Payload, Robot
from joulepath.trajectory import Trajectory


@dataclass(frozen=True)
class _Piece:
    """One segment of the cycle on the global grid: [t0, t1] [s], its robot, what."""

    t0: float
    t1: float
    robot: Robot
    what: str
    move: MovePlan | None = None
    q: np.ndarray | None = None  # a standstill's joints (dof,) [rad]


def _pieces(plan: ProgramPlan) -> list[_Piece]:
    bl = plan.baseline
    move_of = {id(mp.move): mp for mp in plan.moves}
    wait_of = {id(wp.baseline.wait): wp for wp in plan.waits}
    out: list[_Piece] = []
    now = 0.0

    def wait(wp: WaitPlan, robot: Robot, q: np.ndarray, what: str) -> None:
        nonlocal now
        if wp.duration > 0:
            out.append(_Piece(now, now + wp.duration, robot, what, q=np.asarray(q, float)))
            now += wp.duration

    for item in bl.resolved.items:
        if isinstance(item, ResolvedMove):
            mp = move_of[id(item)]
            out.append(_Piece(now, now + mp.time, item.robot,
                              f"{item.source} ({item.name})", move=mp))
            now += mp.time
        elif isinstance(item, ResolvedWait):
            wait(wait_of[id(item)], item.robot, item.q, f"{item.source} (wait)")
    idle = plan.waits[-1]
    wait(idle, idle.baseline.wait.robot, bl.resolved.end, "end-of-cycle idle")
    return out


def cycle_events(plan: ProgramPlan) -> list[tuple[float, Event | Load]]:
    """Every zero-time step of the optimised cycle at its time [s], in program order.

    An I/O event (``SetDO``, ``PulseDO``) or ``GripLoad`` between segments is at the
    cycle clock there (the end of the segment before it, moves and standstills laid end
    to end as :func:`cycle_trajectory` lays them); an I/O event a fly-by runs through is
    at its time in the move's law (:func:`joulepath.program.timeline.event_times`: the
    middle of the blend it follows).
    """
    bl = plan.baseline
    move_of = {id(mp.move): mp for mp in plan.moves}
    wait_of = {id(wp.baseline.wait): wp for wp in plan.waits}
    out: list[tuple[float, Event | Load]] = []
    on_flyby: set[int] = set()  # events already placed inside their fly-by
    now = 0.0
    for item in bl.resolved.items:
        if isinstance(item, ResolvedMove):
            mp = move_of[id(item)]
            if item.flyby is not None and item.flyby.events:
                times = event_times(item, mp.solution)
                for (_, ev), t_e in zip(item.flyby.events, times, strict=True):
                    out.append((now + t_e, ev.step))
                    on_flyby.add(id(ev))
            now += mp.time
        elif isinstance(item, ResolvedWait):
            now += max(wait_of[id(item)].duration, 0.0)
        elif isinstance(item, ResolvedEvent) and id(item) not in on_flyby:
            out.append((now, item.step))
    return out


def load_changes(plan: ProgramPlan) -> list[tuple[float, Payload]]:
    """Where the payload changes in the optimised cycle: (time [s], payload) per GripLoad.

    The time is :func:`cycle_events`'; the payload is the gripped load from then on
    (mass 0: none, RAPID's ``load0``).
    """
    return [(t, st.payload) for t, st in cycle_events(plan) if isinstance(st, Load)]


def _move_samples(mp: MovePlan, t_local: np.ndarray) -> Trajectory:
    """The move's law at local times (K,) [s], as :func:`sample_trajectory` computes it."""
    prof = mp.solution.profile
    assert prof is not None
    dyn = mp.problem.dynamics
    t = np.clip(t_local, 0.0, prof.cycle_time)
    s, sd, sdd = prof.state_at(t)
    q, dq, ddq = dyn.path.interpolate(s)
    qd = dq * sd[:, None]
    qdd = dq * sdd[:, None] + ddq * (sd**2)[:, None]
    tau = rnea_batch(dyn.robot.model, q, qd, qdd)
    tau += path_friction(dyn.robot, dq, ddq, sd, one_sided=False)
    return Trajectory(t, s, sd, sdd, q, qd, qdd, tau, tau * qd)


def _still_samples(robot: Robot, q: np.ndarray, t_local: np.ndarray) -> Trajectory:
    k = t_local.shape[0]
    z = np.zeros(k)
    qs = np.repeat(q[None, :], k, axis=0)
    zq = np.zeros_like(qs)
    traj = Trajectory(t_local, z, z, z, qs, zq, zq, zq, zq)
    tau = recomputed_torque(traj, robot)
    return Trajectory(t_local, z, z, z, qs, zq, zq, tau, tau * zq)


def cycle_trajectory(plan: ProgramPlan, dt: float | None = None) -> Trajectory:
    """The whole optimised cycle sampled every ``dt`` [s] (see the module).

    Args:
        plan: the optimised program.
        dt: sample time [s]; default the first move's robot's controller sample time.

    Returns:
        The trajectory, (M,) samples from 0 to the cycle time (its last sample); ``s``,
        ``sd`` and ``sdd`` are each move's own path coordinate (0 at standstills).

    Raises:
        LimitViolation: a segment's samples break a limit of its robot (the message
            names the segment's source line).
    """
    pieces = _pieces(plan)
    step = float(dt if dt is not None else plan.moves[0].move.robot.sample_time)
    total = pieces[-1].t1
    t = np.arange(0.0, total, step)
    if total - t[-1] > 1e-3 * step:
        t = np.append(t, total)
    else:
        t[-1] = total
    parts: list[Trajectory] = []
    for k, pc in enumerate(pieces):
        last = k == len(pieces) - 1
        # a sample within ON_TICK of a period of a piece's start is the piece's first
        # (the pieces' clock is a sum of durations, off a tick by round-off only)
        tol = ON_TICK * step
        sel = (t >= pc.t0 - tol) & ((t <= pc.t1) if last else (t < pc.t1 - tol))
        if not np.any(sel):
            continue
        local = t[sel] - pc.t0

        def at(tl: np.ndarray, pc: _Piece = pc) -> Trajectory:
            if pc.move is not None:
                return _move_samples(pc.move, tl)
            assert pc.q is not None
            return _still_samples(pc.robot, pc.q, tl)

        # re-checked on its samples and both its ends (a short piece has one sample)
        ends = np.unique(np.concatenate([[0.0], local, [pc.t1 - pc.t0]]))
        require_within_limits(at(ends), pc.robot, what=pc.what)
        parts.append(at(local))
    cat = [np.concatenate([getattr(p, f) for p in parts]) for f in
           ("s", "sd", "sdd", "q", "qd", "qdd", "tau", "power")]
    return Trajectory(t, *cat)


@dataclass(frozen=True)
class CycleJerk:
    """The sampled joint jerk of a whole cycle against jerk limits.

    The jerk is what a controller sees: (q̈_{i+1} − q̈_i) / max(t_{i+1} − t_i, Δt_c) of
    the stored samples (:func:`controller_steps`: the cycle's short last interval counts
    as one controller period Δt_c), attributed to the segment that holds t_i; for a
    closed cycle (:func:`closed_cycle`) also the step into the next cycle's start,
    (q̈_0 − q̈_{M−1}) / Δt_c, at t_{M−1} (the controller runs the cycle in a loop).
    Utilisation is |jerk| / limit (1 = at the limit).

    Attributes:
        per_joint: the max utilisation of each joint over the cycle, (dof,).
        t_per_joint: where it is [s], (dof,).
        segment_per_joint: in which segment (its source and name), (dof,).
        per_move: the max utilisation (over joints and the move's samples) of each move,
            in the order of ``plan.moves`` (nan for a move with no jerk sample).
        joint_names: the joints' names, (dof,).
        limits: the jerk limits (dof,) [rad/s³].
    """

    per_joint: tuple[float, ...]
    t_per_joint: tuple[float, ...]
    segment_per_joint: tuple[str, ...]
    per_move: tuple[float, ...]
    joint_names: tuple[str, ...]
    limits: tuple[float, ...]

    @property
    def worst(self) -> int:
        """The joint of the largest utilisation."""
        return int(np.argmax(self.per_joint))

    @property
    def max_utilisation(self) -> float:
        """The largest |jerk| / limit of the cycle."""
        return float(self.per_joint[self.worst])

    @property
    def joint(self) -> str:
        """The joint of :attr:`max_utilisation`."""
        return self.joint_names[self.worst]

    @property
    def t(self) -> float:
        """When :attr:`max_utilisation` is [s]."""
        return float(self.t_per_joint[self.worst])

    @property
    def segment(self) -> str:
        """Where :attr:`max_utilisation` is (the segment's source and name)."""
        return self.segment_per_joint[self.worst]

    def within(self, rtol: float = RTOL) -> bool:
        """Whether every sampled jerk is within its limit (relative slack ``rtol``).

        The default is the slack of the independent re-check of every export
        (:data:`joulepath.report.recheck.RTOL`, the same as
        :data:`joulepath.timelaw.verify.SAMPLE_TOL` for each move's samples): between the
        grid points a law is an interpolation, and its limits hold exactly only where
        the solver enforced them.
        """
        return self.max_utilisation <= 1.0 + rtol

    def verdict(self) -> str:
        """One line: within the jerk limits, or by how much and where they are exceeded."""
        if self.within():
            slack = (f": inside the re-check's {100 * RTOL:g} % slack between grid points"
                     if self.max_utilisation > 1.0 else "")
            return (f"within the jerk limits (max {100 * self.max_utilisation:.1f} % of "
                    f"'{self.joint}''s{slack})")
        return (f"exceeds jerk by {100 * (self.max_utilisation - 1):.0f} % at segment "
                f"{self.segment}, t = {self.t:.3f} s (joint '{self.joint}', "
                f"{100 * self.max_utilisation:.0f} % of its limit "
                f"{self.limits[self.worst]:.6g} rad/s³)")


#: Joint distance [rad] within which the cycle's last sample is back at its first: the
#: cycle is closed and a controller running it in a loop goes on into its start.
CLOSED_TOL = 1e-6


def controller_steps(t: np.ndarray) -> np.ndarray:
    """The time step a controller differences each sample interval over, (M − 1,) [s].

    ``t`` (M,) [s] is the cycle's grid (:func:`cycle_trajectory`): uniform at the
    controller period Δt_c but for its last interval, the remainder of a cycle time
    that is no multiple of Δt_c (0.19 ms, say). No controller has that interval: its
    next sample is Δt_c after the last one on its grid, so each interval counts as at
    least Δt_c = the grid's largest step (a step over 0.19 ms divided by 0.19 ms would
    report ~20 × a jerk the controller never sees).
    """
    dt = np.diff(np.asarray(t, dtype=float))
    return np.maximum(dt, float(np.max(dt))) if dt.size else dt


def closed_cycle(traj: Trajectory, tol: float = CLOSED_TOL) -> bool:
    """Whether the cycle ends where it starts (joints within ``tol`` [rad])."""
    q = np.asarray(traj.q, dtype=float)
    return q.shape[0] >= 2 and float(np.max(np.abs(q[-1] - q[0]))) <= tol


def cycle_jerk(plan: ProgramPlan, traj: Trajectory, jerk: np.ndarray) -> CycleJerk:
    """The sampled jerk of the cycle ``traj`` (:func:`cycle_trajectory` of ``plan``).

    Args:
        plan: the program whose cycle ``traj`` is (its segments name the samples).
        traj: (M,) samples, M ≥ 2, on the controller grid (the last interval may be
            shorter: see :func:`controller_steps`).
        jerk: joint jerk limits (dof,) [rad/s³], positive (inf for none).

    Returns:
        See :class:`CycleJerk`.
    """
    robot = plan.moves[0].move.robot
    lim = np.asarray(jerk, dtype=float)
    t = np.asarray(traj.t, dtype=float)
    qdd = np.asarray(traj.qdd, dtype=float)
    rate = np.diff(qdd, axis=0) / controller_steps(t)[:, None]
    t_at = t[:-1]
    if closed_cycle(traj):
        # the cycle repeats: the controller's next sample after the last is the next
        # cycle's first, one controller period later
        step = float(np.max(np.diff(t)))
        rate = np.vstack([rate, (qdd[0] - qdd[-1])[None, :] / step])
        t_at = t
    util = np.abs(rate) / lim  # (M − 1, dof), (M, dof) with the wrap
    pieces = _pieces(plan)
    starts = np.array([pc.t0 for pc in pieces])
    which = np.clip(np.searchsorted(starts, t_at, side="right") - 1, 0, len(pieces) - 1)
    per_move = []
    for mp in plan.moves:
        sel = np.array([pieces[k].move is mp for k in which])
        per_move.append(float(np.max(util[sel])) if np.any(sel) else float("nan"))
    worst = np.argmax(util, axis=0)
    return CycleJerk(
        per_joint=tuple(float(util[i, j]) for j, i in enumerate(worst)),
        t_per_joint=tuple(float(t_at[i]) for i in worst),
        segment_per_joint=tuple(pieces[int(which[i])].what for i in worst),
        per_move=tuple(per_move), joint_names=tuple(robot.joint_names),
        limits=tuple(float(x) for x in lim))


def write_cycle_csv(traj: Trajectory, joints: int, path: str | Path) -> Path:
    """The cycle in :mod:`joulepath.report.export.csv_table`'s columns (SI units).

    One header line (:func:`csv_header`), then one row per sample: t [s], q [rad],
    qd [rad/s], qdd [rad/s²], tau [N·m] and power_W = Σ τ q̇ [W].
    """
    power = np.sum(traj.power, axis=1)
    table = np.column_stack([traj.t, traj.q, traj.qd, traj.qdd, traj.tau, power])
    header = ",".join(csv_header(joints))

    def write(f: TextIO) -> None:
        f.write(header + "\n")
        np.savetxt(f, table, fmt="%.12g", delimiter=",")

    return atomic_write(path, write)


def write_cycle_ros(traj: Trajectory, joint_names: list[str], path: str | Path, *,
                    frame_id: str = "base_link", comment: str = "") -> Path:
    """The cycle as a ROS 2 ``trajectory_msgs/msg/JointTrajectory`` in YAML.

    The fields and their format are :func:`joulepath.report.export.ros.write_ros_yaml`'s
    (positions, velocities, accelerations, effort, time_from_start in whole ns).
    """
    return write_joint_trajectory_yaml(traj, joint_names, path, frame_id=frame_id,
                                       comment=comment)


#: Joint change below which consecutive samples are one standstill [rad].
STILL_TOL = 1e-12

#: Decimals of the written joint angles [deg] (1e-9 deg; the round trip holds to 1e-6).
ABSJ_DECIMALS = 9


def _absj_target(q: np.ndarray) -> str:
    vals = np.zeros(6)
    vals[:min(6, q.shape[0])] = np.degrees(q[:6])
    return ("[[" + ",".join(_num(float(x), ABSJ_DECIMALS) for x in vals) + "],"
            "[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]]")


def absj_module_text(traj: Trajectory, plan: ProgramPlan, *, module: str = "JoulepathAbsJ",
                     title: str = "") -> str:
    r"""The whole cycle as RAPID: one ``MoveAbsJ`` per controller-rate sample.

    The first sample is where the cycle starts (``MoveAbsJ …, v1000, fine``: the robot
    goes there first); every later sample is a ``MoveAbsJ`` to its joints (an inline
    jointtarget, degrees to :data:`ABSJ_DECIMALS` decimals) with ``\T`` the time since
    the sample before, zone ``z0`` (fly-by), ``fine`` before a standstill and at the
    end; a run of samples standing still (joints within :data:`STILL_TOL`) is one
    ``WaitTime`` of its duration. Each ``MoveAbsJ`` names the tooldata (TCP and tool
    load) of the move its sample belongs to, one declaration per distinct tool.
    The payload history and the I/O are program.mod's: every ``GripLoad``, ``SetDO`` and
    ``PulseDO`` of the program (:func:`cycle_events`, in program order) stands before
    the first sample after its time in the cycle (a standstill that holds it is cut
    there into two ``WaitTime``), so the controller carries the same load over the same
    samples as the planned law and switches its outputs where the plan does (an event a
    fly-by runs through: inside its corner).
    Before the text is made the samples are re-checked: the joint speed a controller
    needs from sample to sample, |Δq / Δt|, within the velocity limits of the robot
    that runs each stretch (every |Δq / Δt| is a mean of q̇ over its interval, so the
    planned law's limits bound it).

    Args:
        traj: the cycle (:func:`cycle_trajectory`), (M,) samples.
        plan: the optimised program (its robots and tools).
        module: the module's name.
        title: its first comment line.

    Raises:
        LimitViolation: a sample-to-sample joint speed above a velocity limit.
    """
    from joulepath.errors import LimitViolation
    from joulepath.program.rapid_out import LOAD0_MASS, _event_line, _loaddata, _tooldata

    first = plan.moves[0].move
    robot = first.robot
    q, t = np.asarray(traj.q), np.asarray(traj.t)
    dt = np.diff(t)
    rate = np.abs(np.diff(q, axis=0)) / dt[:, None]
    over = rate > robot.limits.qd_max * (1 + 1e-6)
    if np.any(over):
        k, j = (int(x[0]) for x in np.nonzero(over))
        raise LimitViolation(robot.joint_names[j], "velocity", float(rate[k, j]),
                             float(robot.limits.qd_max[j]))
    tools: dict[bytes, str] = {}
    tool_decls: list[str] = []

    def tool_name(step: Process | Air) -> str:
        tool = np.asarray(step.tool, dtype=float)
        tl = step.tool_load
        key = tool.tobytes() + (b"" if tl is None else np.concatenate(
            [[tl.mass], tl.com, np.ravel(tl.inertia)]).tobytes())
        if key not in tools:
            tools[key] = "tJpA" if not tools else f"tJpA{len(tools) + 1}"
            tool_decls.append(_tooldata(tools[key], step))
        return tools[key]

    # each moving sample is written with the tooldata of the move it ends in (a tool
    # change is a stop, so a move has one tool; a sample that ends in a standstill keeps
    # the move before it)
    moving = [(pc.t0, pc.move.move.step) for pc in _pieces(plan) if pc.move is not None]
    starts = np.array([m[0] for m in moving])
    still = np.all(np.abs(np.diff(q, axis=0)) <= STILL_TOL, axis=1)  # (M − 1,)
    body = [f"        MoveAbsJ {_absj_target(q[0])}, v1000, fine, "
            f"{tool_name(first.step)};  ! cycle start"]
    loads: dict[bytes, str] = {}
    load_decls: list[str] = []
    pending = cycle_events(plan)
    tol = 1e-9 * max(float(dt[0]) if dt.size else 1.0, 1e-12)
    owner = np.maximum(np.searchsorted(starts, t[1:] - tol, side="right") - 1, 0)

    def zero_time(st: Event | Load) -> str:
        return grip(st.payload) if isinstance(st, Load) else _event_line(st)

    def grip(payload: Payload) -> str:
        if payload.mass <= LOAD0_MASS:
            return "        GripLoad load0;"
        key = np.concatenate([[payload.mass], payload.com,
                              np.ravel(payload.inertia)]).tobytes()
        if key not in loads:
            loads[key] = f"ldJpA{len(loads) + 1}"
            load_decls.append(f"    PERS loaddata {loads[key]}:={_loaddata(payload)};")
        return f"        GripLoad {loads[key]};"

    def flush(t_a: float, t_b: float, wait: bool) -> None:
        # every GripLoad and I/O event before sample t_b goes before the line (t_a, t_b];
        # a standstill is cut at one inside it
        while pending and pending[0][0] < t_b - tol:
            t_c, st = pending.pop(0)
            if wait and t_c > t_a + tol:
                body.append(f"        WaitTime {_num(t_c - t_a, 9)};")
                t_a = t_c
            body.append(zero_time(st))
        if wait:
            body.append(f"        WaitTime {_num(t_b - t_a, 9)};")

    k = 0
    n_moves = 0
    while k < dt.shape[0]:
        if still[k]:
            j = k
            while j < dt.shape[0] and still[j]:
                j += 1
            flush(float(t[k]), float(t[j]), wait=True)
            k = j
            continue
        last = k + 1 == dt.shape[0] or still[k + 1]
        flush(float(t[k]), float(t[k + 1]), wait=False)
        body.append(f"        MoveAbsJ {_absj_target(q[k + 1])}, v5000\\T:="
                    f"{_num(float(dt[k]), 9)}, {'fine' if last else 'z0'}, "
                    f"{tool_name(moving[int(owner[k])][1])};")
        n_moves += 1
        k += 1
    body += [zero_time(st) for _, st in pending]  # a change at the cycle's end
    head = [
        title or f"Program {plan.baseline.resolved.program.name}: the optimised cycle",
        f"One MoveAbsJ per sample ({n_moves} moves, {t.shape[0]} samples every "
        f"{float(dt[0]) if dt.size else 0.0:.6g} s), \\T the time between samples;",
        "standstills as WaitTime. Cycle time "
        f"{float(t[-1]):.4f} s, {plan.energy:.3f} J planned ({plan.baseline.model.name}).",
        "GripLoad and I/O events as in program.mod, each before the first sample after",
        "its time in the cycle; joint values follow the robot model. How a",
        "controller blends hundreds of short \\T moves is its own.",
    ]
    mod = _rapid_name(module, "Jp")
    lines = [f"MODULE {mod}"] + ["    ! " + _ascii(h) for h in head] + [
        "", *tool_decls, *load_decls, "", "    PROC main()"]
    lines += body + ["    ENDPROC", "ENDMODULE", ""]
    return "\n".join(lines)


def write_cycle_absj(traj: Trajectory, plan: ProgramPlan, path: str | Path, *,
                     module: str = "JoulepathAbsJ", title: str = "") -> Path:
    """Write :func:`absj_module_text` atomically (nothing written on a limit violation)."""
    text = absj_module_text(traj, plan, module=module, title=title)
    return atomic_write(path, lambda f: f.write(text))
