r"""Geometry resolution: a :class:`~joulepath.program.model.Program` as joint paths.

Each motion step becomes a :class:`ResolvedMove` on the robot that carries the step's
tool and the payload in force:

* :class:`~joulepath.program.model.Process` — its TCP path (given, or a straight line /
  a circular arc through ``via`` from where the previous step ended to ``target``; the
  orientation is interpolated by slerp between the two end rotations) tracked by IK from
  the previous joints, so the move stays on the branch it starts in;
* :class:`~joulepath.program.model.Air` — the controller's default path: synchronised
  joint interpolation, a straight line in joint space from the start to the target's
  joints (path coordinate: the joint-space chord length [rad]).

A pose target's joints come from the closed-form IK: the solutions that match its ABB
configuration data (quadrants cf1, cf4, cf6 of axes 1, 4, 6; cfx's three bits: the wrist
centre behind axis 1 (4), behind the lower arm (2), axis 5 negative (1), see
:func:`arm_sides`) and, among them, the one nearest to the previous joints. A target
whose cfx no solution has is refused with its line, naming the cfx the solutions have.

Zones: consecutive ``MoveL`` lines (no path given, no ``\T``) with the same speed,
tool and orientation are one move where a zone > 0 joins them: a
:class:`~joulepath.path.Polyline` through their targets whose corners are blended with
the smallest of the group's zones (the blend starts that far from each corner, as the
zone sphere does), the fly-by of the controller, in the baseline and the optimisation
alike. A zone larger than half the segment next to it is refused. Such a group is
formed only where it stands alone: where a zone also joins it to the move before or
after it (a ``MoveJ`` with a zone into the first line, the last line's zone into a
``MoveJ`` or a line at another speed), every line of it is a single move and the whole
run one fly-by. Other consecutive
moves joined by zones (air or process moves, I/O events between them allowed) are
fly-by moves (:mod:`.flyby`). A zone before a ``WaitTime`` or a ``GripLoad``, at a tool
change, at a ``\T`` move or at the cycle's last move
is planned as a stop (``fine``): recorded (:attr:`ResolvedMove.zone`, and why:
:attr:`ResolvedMove.zone_stop`, :data:`ZONE_STOPS`) and written back to RAPID, but both
the baseline and the optimised program stop there, so the comparison stays like for
like.

A program is a cycle. Without :attr:`Program.start` the steps are first resolved from
the first target's joints; the cycle then starts where that pass ended (the steady state
of ``PROC main`` running in a loop: its first move comes from the last step's pose).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from joulepath.errors import InfeasibleProblem, InvalidValue, JoulepathError
from joulepath.joint_path import JointPath
from joulepath.path import (
    Arc,
    CartesianPath,
    ConstantOrientation,
    InterpolatedOrientation,
    Line,
    Polyline,
)
from joulepath.program.flyby import Flyby, join
from joulepath.program.model import (
    Air,
    Event,
    JointTarget,
    Load,
    PoseTarget,
    Process,
    Program,
    Source,
    Step,
    Target,
    Wait,
)
from joulepath.robot.robot import Payload, Robot

#: Shortest move resolved [m for TCP paths, rad for joint paths]: shorter ones are
#: skipped (the robot is already there).
MIN_MOVE = 1e-6

#: How far a given path may start from where the previous step ended [m].
START_TOL = 1e-4


class StepError(JoulepathError):
    """A program step that cannot be planned, with where it was written."""

    def __init__(self, source: Source, reason: str) -> None:
        self.source = source
        self.reason = reason
        text = f" ({source.text.strip()})" if source.text.strip() else ""
        super().__init__(f"{source}{text}: {reason}")


class StepInfeasible(StepError, InfeasibleProblem):
    """A step whose limits no time law can meet."""

    def __init__(self, source: Source, reason: str) -> None:
        StepError.__init__(self, source, reason)


@dataclass(frozen=True, eq=False)
class ResolvedMove:
    """One motion step on its joint path.

    Attributes:
        kind: ``"process"``, ``"air"``, or ``"flyby"`` (moves joined at their zones
            that are no group of lines, :mod:`.flyby`).
        step: the program step.
        index: the step's position in :attr:`Program.steps`.
        robot: the robot with the step's tool and the payload in force.
        path: the joint path, s (N,) [m] for process moves, [rad] for air moves.
        speed: programmed TCP speed [m/s] (``None``: the joints' own limits).
        zone: programmed zone radius [m] at the move's end.
        members: for consecutive lines joined by their zones (see the module), the
            indices of every step of the group, in order (``step`` is the first);
            empty for a single step. For a fly-by move the indices of its parts' steps.
        flyby: how a fly-by move is made of its parts (``None`` for the others).
        zone_stop: why the programmed :attr:`zone` (> 0) at the move's end is planned
            as a stop (one of :data:`ZONE_STOPS`' texts), "" where there is no zone or
            the move flies on.
    """

    kind: str
    step: Process | Air
    index: int
    robot: Robot
    path: JointPath
    speed: float | None
    zone: float
    members: tuple[int, ...] = ()
    flyby: Flyby | None = None
    zone_stop: str = ""

    @property
    def source(self) -> Source:
        """Where the step was written."""
        return self.step.source

    @property
    def name(self) -> str:
        """The target's name, or the step's kind and index (a fly-by: its parts', joined)."""
        if self.flyby is not None:
            return "+".join(p.name for p in self.flyby.parts)
        t = self.step.target
        return (t.name if t is not None and t.name else f"{self.kind}{self.index}")


@dataclass(frozen=True, eq=False)
class ResolvedWait:
    """A standstill: its written duration [s], the joints (dof,) [rad] and the robot.

    ``settle``: not written in the program but inserted by
    :func:`joulepath.program.settle.with_settles` (one controller sample at a stop
    between two moves; ``index`` is then the next move's).
    """

    step: Wait
    index: int
    q: np.ndarray
    robot: Robot
    settle: bool = False

    @property
    def source(self) -> Source:
        """Where the step was written."""
        return self.step.source


@dataclass(frozen=True, eq=False)
class ResolvedEvent:
    """A zero-time step (an I/O event or a payload change), kept for the RAPID output."""

    step: Event | Load
    index: int


Item = ResolvedMove | ResolvedWait | ResolvedEvent


@dataclass(frozen=True, eq=False)
class ResolvedProgram:
    """A program as joint paths, waits and events, in execution order.

    Attributes:
        program: the program.
        items: the resolved steps (zero-length moves left out).
        start: joints the cycle starts in, (dof,) [rad].
        end: joints it ends in, (dof,) [rad].
        skipped: indices of motion steps left out because they do not move.
    """

    program: Program
    items: tuple[Item, ...]
    start: np.ndarray
    end: np.ndarray
    skipped: tuple[int, ...] = field(default=())

    @property
    def moves(self) -> list[ResolvedMove]:
        """The motion steps."""
        return [i for i in self.items if isinstance(i, ResolvedMove)]

    @property
    def waits(self) -> list[ResolvedWait]:
        """The standstills."""
        return [i for i in self.items if isinstance(i, ResolvedWait)]


def combined_payload(tool_load: Payload | None, load: Payload | None) -> Payload | None:
    """The rigid sum of the tool's own load and a gripped load (flange frame).

    Masses add, the centre of mass is the mass-weighted mean, inertias about the common
    centre of mass follow the parallel-axis theorem. ``None`` if both are ``None``.
    """
    parts = [p for p in (tool_load, load) if p is not None and p.mass > 0]
    if not parts:
        return tool_load if tool_load is not None else load
    if len(parts) == 1:
        return parts[0]
    m = sum(p.mass for p in parts)
    com = np.sum([p.mass * p.com for p in parts], axis=0) / m
    inertia = np.zeros((3, 3))
    for p in parts:
        d = p.com - com
        inertia += p.inertia + p.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return Payload(m, com, inertia)


def quadrant(angle: float) -> int:
    """ABB's quadrant number of a joint angle: floor(angle / 90°)."""
    return int(math.floor(angle / (0.5 * math.pi) + 1e-12))


#: A wrist centre closer than this to the plane it is judged against [m] is on both
#: sides of it (a singular arm: either cfx bit matches).
SIDE_TOL = 1e-9


def _arm_frames(robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint origins (dof, 3) [m], unit joint axes (dof, 3), and frame 1's rotation (3, 3)."""
    model = robot.model
    data = model.createData()
    pin.computeJointJacobians(model, data, np.asarray(q, dtype=float))
    origins = np.array([data.oMi[j].translation for j in range(1, model.njoints)])
    jac = pin.getJointJacobian(model, data, model.njoints - 1, pin.ReferenceFrame.WORLD)
    axes = np.asarray(jac[3:, :robot.dof]).T
    return origins, axes / np.linalg.norm(axes, axis=1)[:, None], data.oMi[1].rotation.copy()


def _wrist_centre(p: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Where axes 4 and 5 meet (the midpoint of their shortest connection) [m]."""
    t, u = np.linalg.lstsq(np.column_stack([a[3], -a[4]]), p[4] - p[3], rcond=None)[0]
    return np.asarray(0.5 * ((p[3] + t * a[3]) + (p[4] + u * a[4])))


def arm_sides(robot: Robot, q: np.ndarray) -> tuple[float, float]:
    """Where the wrist centre is: (in front of axis 1, in front of the lower arm) [m].

    ABB's cfx (confdata) for a six-axis arm: bit 2 set when the wrist centre (where
    axes 4 and 5 meet) is behind axis 1, bit 1 when it is behind the lower arm, bit 0
    when axis 5 is negative. In front of axis 1: the wrist centre's offset from axis 1
    along the direction the arm faces (the zero pose's facing direction, turned with
    frame 1 by axis 1). In front of the lower arm: its signed distance from the plane
    through axis 2 and axis 3, positive on the side it is on in the zero pose. Both are
    positive in front and negative behind.
    """
    p0, a0, r0 = _arm_frames(robot, np.clip(np.zeros(robot.dof), robot.limits.q_min,
                                            robot.limits.q_max))
    p, a, r1 = _arm_frames(robot, q)

    def plane_normal(p: np.ndarray, a: np.ndarray) -> np.ndarray:
        n = np.cross(a[1], p[2] - p[1])
        return n / max(float(np.linalg.norm(n)), 1e-300)

    wc0, wc = _wrist_centre(p0, a0), _wrist_centre(p, a)
    d0 = wc0 - p0[0]
    face = r1 @ (r0.T @ (d0 - (d0 @ a0[0]) * a0[0]))  # the zero pose's facing, turned
    face /= max(float(np.linalg.norm(face)), 1e-300)
    front = float(face @ (wc - p[0]))
    ref = float(plane_normal(p0, a0) @ (wc0 - p0[1]))
    arm = float(plane_normal(p, a) @ (wc - p[1])) * (1.0 if ref >= 0 else -1.0)
    return front, arm


def cfx_of(robot: Robot, q: np.ndarray) -> int:
    """ABB's cfx of joints q (6,) [rad] (see :func:`arm_sides`)."""
    front, arm = arm_sides(robot, q)
    return 4 * (front < 0) + 2 * (arm < 0) + (1 if float(q[4]) < 0 else 0)


def matches_config(q: np.ndarray, config: tuple[int, int, int, int],
                   robot: Robot | None = None) -> bool:
    """Whether joints (6,) [rad] have the ABB configuration (cf1, cf4, cf6, cfx).

    cf1, cf4, cf6 are the quadrants of axes 1, 4 and 6; cfx's bit 0 is the sign of axis
    5 (set: negative); with ``robot`` also its bits 1 and 2, where the wrist centre is
    (:func:`arm_sides`; a wrist centre on a plane within :data:`SIDE_TOL` matches both).
    """
    cf1, cf4, cf6, cfx = config
    if quadrant(float(q[0])) != cf1 or quadrant(float(q[3])) != cf4 \
            or quadrant(float(q[5])) != cf6:
        return False
    if (float(q[4]) < 0) != (cfx % 2 == 1):
        return False
    if robot is None:
        return True
    front, arm = arm_sides(robot, q)
    behind_axis1, behind_arm = bool(cfx & 4), bool(cfx & 2)
    return ((abs(front) <= SIDE_TOL or (front < 0) == behind_axis1)
            and (abs(arm) <= SIDE_TOL or (arm < 0) == behind_arm))


def _describe_cfx(cfx: int) -> str:
    return (f"cfx {cfx}: wrist centre {'behind' if cfx & 4 else 'in front of'} axis 1, "
            f"{'behind' if cfx & 2 else 'in front of'} the lower arm, axis 5 "
            f"{'negative' if cfx & 1 else 'positive'}")


def target_joints(robot: Robot, target: Target, seed: np.ndarray, source: Source) -> np.ndarray:
    """The joints (dof,) [rad] of a target: its own, or the IK branch its config names.

    Raises:
        StepError: unreachable, outside the joint limits, or no solution with the
            target's configuration data.
    """
    if isinstance(target, JointTarget):
        q = np.asarray(target.q, dtype=float)
        if q.shape != (robot.dof,):
            raise StepError(source, f"jointtarget {target.name or ''} has {q.shape[0]} "
                            f"axes, the robot {robot.dof}")
        lo, hi = robot.limits.q_min, robot.limits.q_max
        out = (q < lo - 1e-9) | (q > hi + 1e-9)
        if np.any(out):
            j = int(np.argmax(out))
            raise StepError(source, f"jointtarget {target.name or ''}: axis {j + 1} at "
                            f"{math.degrees(q[j]):.4g}° outside [{math.degrees(lo[j]):.4g}°, "
                            f"{math.degrees(hi[j]):.4g}°]")
        return q
    pose = target.position if robot.position_only else target.matrix()
    what = f"target {target.name}" if target.name else "target"
    try:
        if target.config is None or robot.dof != 6:
            return np.asarray(robot.ik(pose, seed), dtype=float)
        every = robot.ik_all(pose)
    except JoulepathError as e:
        raise StepError(source, f"{what} at {_mm(target.position)} mm is unreachable: "
                        f"{e}") from e
    candidates = [q for q in every if matches_config(q, target.config, robot)]
    if not candidates:
        cf = target.config
        near = sorted({cfx_of(robot, q) for q in every if matches_config(
            q, (cf[0], cf[1], cf[2], cf[3] & 1))})
        why = (f"; {_describe_cfx(cf[3])}, but the solutions with cf1, cf4, cf6 "
               f"{list(cf[:3])} and that axis-5 sign have cfx "
               f"{', '.join(str(c) for c in near)}" if near else "")
        raise StepError(source, f"{what} at {_mm(target.position)} mm has no IK solution "
                        f"with configuration {list(target.config)} inside the joint "
                        f"limits{why}")
    return np.asarray(min(candidates, key=lambda q: float(np.linalg.norm(q - seed))))


def _mm(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{1e3 * v:.1f}" for v in p) + ")"


def _orientation(r0: np.ndarray, r1: np.ndarray) -> ConstantOrientation | InterpolatedOrientation:
    if float(np.linalg.norm(pin.log3(r0.T @ r1))) < 1e-9:
        return ConstantOrientation(r1)
    return InterpolatedOrientation([0.0, 1.0], np.stack([r0, r1]), fractions=True)


def process_path(step: Process, pose: np.ndarray) -> CartesianPath | None:
    """The TCP path of a process step from the current TCP pose (4, 4); ``None``: no motion.

    Raises:
        StepError: a given path that starts elsewhere, a collinear arc, a pure
            reorientation (the path coordinate is the TCP arc length).
    """
    if step.path is not None:
        gap = float(np.linalg.norm(step.path.start_point - pose[:3, 3]))
        if gap > START_TOL:
            raise StepError(step.source, f"the path starts {1e3 * gap:.3f} mm away from where "
                            "the previous step ended")
        return step.path
    assert step.target is not None
    p0, r0 = pose[:3, 3], pose[:3, :3]
    p1, r1 = np.asarray(step.target.position, dtype=float), step.target.rotation
    turn = float(np.linalg.norm(pin.log3(r0.T @ r1)))
    if float(np.linalg.norm(p1 - p0)) < MIN_MOVE:
        if turn > 1e-6:
            raise StepError(step.source, f"a reorientation by {math.degrees(turn):.3g}° in "
                            "place: the planner needs the TCP to move (use MoveJ)")
        return None
    law = _orientation(r0, r1)
    try:
        if step.via is None:
            return Line(p0, p1, orientation=law)
        return Arc(p0, np.asarray(step.via.position, dtype=float), p1, orientation=law)
    except JoulepathError as e:
        raise StepError(step.source, f"the {'arc' if step.via is not None else 'line'} "
                        f"cannot be built: {e}") from e


def resolve(program: Program, robot: Robot, *, n: int = 100) -> ResolvedProgram:
    """Joint paths of every motion step, the poses of the waits.

    Args:
        program: the program.
        robot: the bare robot (tool and payload come from the steps).
        n: grid points per move.

    Returns:
        The resolved program (see the module for the cycle's start).

    Raises:
        StepError: a step that cannot be resolved, naming its source line.
        InvalidValue: no steps, or no step that moves the robot.
    """
    if not program.steps:
        raise InvalidValue("program", "has no steps")
    if program.start is not None:
        start = np.asarray(program.start, dtype=float)
        if start.shape != (robot.dof,):
            raise InvalidValue("program.start", f"{start.shape[0]} joints, the robot has "
                               f"{robot.dof}")
        out = _pass(program, robot, start, n)
    else:
        first = _first_joints(program, robot)
        out = _pass(program, robot, _pass(program, robot, first, n).end, n)
    if not out.moves:
        raise InvalidValue("program", "has no move that moves the robot (every target is "
                           "where the cycle already is)")
    return out


def _first_joints(program: Program, robot: Robot) -> np.ndarray:
    for step in program.steps:
        if isinstance(step, Air):
            start = step.start if step.start is not None else step.target
            return target_joints(robot.with_tool(step.tool), start, robot.q_home, step.source)
        if isinstance(step, Process) and step.target is not None:
            return target_joints(robot.with_tool(step.tool), step.target, robot.q_home,
                                 step.source)
        if isinstance(step, Process) and step.path is not None:
            pose = np.eye(4)
            pose[:3, :3] = step.path.rotation(np.array([0.0]))[0]
            pose[:3, 3] = step.path.start_point
            return target_joints(robot.with_tool(step.tool), PoseTarget(pose[:3, 3],
                                 pose[:3, :3]), robot.q_home, step.source)
    raise InvalidValue("program", "has no motion step (no MoveL/MoveC/MoveJ/MoveAbsJ)")


def _pass(program: Program, robot: Robot, start: np.ndarray, n: int) -> ResolvedProgram:
    q = start.copy()
    load: Payload | None = None
    items: list[Item] = []
    skipped: list[int] = []
    held = robot
    keys: dict[int, tuple[bytes, bytes, int]] = {}  # a move's tool, tool load and load
    i = 0
    while i < len(program.steps):
        idx = i
        step = program.steps[idx]
        i += 1
        if isinstance(step, Load):
            load = step.payload
            items.append(ResolvedEvent(step, idx))
            held = _robot_for(robot, held.tool, None, load)
            continue
        if isinstance(step, Event):
            items.append(ResolvedEvent(step, idx))
            continue
        if isinstance(step, Wait):
            if not (step.duration >= 0 and math.isfinite(step.duration)):
                raise StepError(step.source, f"a wait of {step.duration} s (expected a "
                                "duration ≥ 0)")
            items.append(ResolvedWait(step, idx, q.copy(), held))
            continue
        bot = _robot_for(robot, step.tool, step.tool_load, load)
        held = bot
        group = _line_group(program.steps, idx, bot.fk(q))
        if len(group) > 1 and (_flown_into(items, keys, step, id(load))
                               or _flies_on(program.steps, group[-1])):
            # the group's zones chain it to a move next to it: every line is planned as
            # a single move, and the whole run flies by as one fly-by (_fly_by), as the
            # controller blends a MoveJ into a MoveL and on through the lines' corners
            group = [idx]
        if len(group) > 1:
            joined = _joined(program, group, bot, q, n)
            keys[id(joined)] = (np.asarray(step.tool, dtype=float).tobytes(),
                                _payload_key(step.tool_load), id(load))
            items.append(joined)
            q = np.asarray(joined.path.q[-1], dtype=float).copy()
            i = group[-1] + 1
            continue
        move = _move(step, idx, bot, q, n)
        if move is None:
            skipped.append(idx)
            continue
        keys[id(move)] = (np.asarray(step.tool, dtype=float).tobytes(),
                          _payload_key(step.tool_load), id(load))
        items.append(move)
        q = np.asarray(move.path.q[-1], dtype=float).copy()
    return ResolvedProgram(program, tuple(_fly_by(items, keys, n)), start, q, tuple(skipped))


def _move_key(step: Process | Air) -> tuple[bytes, bytes]:
    """A move's tool and tool load, as :func:`_pass` keys them (the load apart)."""
    return np.asarray(step.tool, dtype=float).tobytes(), _payload_key(step.tool_load)


def _flown_into(items: list[Item], keys: dict[int, tuple[bytes, bytes, int]],
                step: Process | Air, load: int) -> bool:
    """Whether the last move resolved so far flies into ``step`` (see :func:`_zone_stop`).

    Only I/O events may lie between them; ``load`` is the id of the payload in force.
    """
    k = len(items) - 1
    while k >= 0 and isinstance(items[k], ResolvedEvent) and \
            isinstance(items[k].step, Event):
        k -= 1
    if k < 0:
        return False
    prev = items[k]
    return (isinstance(prev, ResolvedMove) and prev.zone > 0 and prev.step.duration is None
            and step.duration is None and id(prev) in keys
            and keys[id(prev)] == (*_move_key(step), load))


def _flies_on(steps: tuple[Step, ...], j: int) -> bool:
    r"""Whether step j's zone blends it into the next motion step (see :func:`_zone_stop`).

    Only I/O events may lie between them (a wait, a payload change or the routine's end
    is a stop); neither may have a ``\T``, and both have the same tooldata.
    """
    cur = steps[j]
    assert isinstance(cur, Process | Air)
    if not cur.zone > 0 or cur.duration is not None:
        return False
    k = j + 1
    while k < len(steps) and isinstance(steps[k], Event):
        k += 1
    if k == len(steps):
        return False
    nxt = steps[k]
    return isinstance(nxt, Process | Air) and nxt.duration is None and \
        _move_key(nxt) == _move_key(cur)


def _payload_key(p: Payload | None) -> bytes:
    if p is None:
        return b""
    return np.concatenate([[p.mass], p.com, np.ravel(p.inertia)]).astype(float).tobytes()


def _flies_into(a: Item, b: Item, keys: dict[int, tuple[bytes, bytes, int]]) -> bool:
    """Whether move a's zone blends it into move b (see :mod:`.flyby`)."""
    return isinstance(a, ResolvedMove) and isinstance(b, ResolvedMove) and \
        a.zone > 0 and not _zone_stop(a, b, keys)


#: Why a programmed zone is planned as a stop (:attr:`ResolvedMove.zone_stop`), by what
#: follows the move. ABB's controller blends a corner only when it already knows the
#: next move: a ``WaitTime`` (or the end of the routine) before it turns the zone into
#: a stop point, and a ``GripLoad`` or another tooldata changes the dynamics the corner
#: path is planned with, so both are stops here too. ``SetDO`` / ``PulseDO`` between two
#: moves do not stop the robot (they run in the middle of the corner path).
ZONE_STOPS = {
    "wait": "WaitTime follows",
    "load": "GripLoad follows (a payload change)",
    "end": "last move of the cycle",
    "tool": "tool change (other tooldata) at the next move",
    "timed": "\\T: a move with a programmed duration is planned on its own",
    "group": "lines joined by their zones are not chained on to other moves",
}


def _zone_stop(a: ResolvedMove, b: Item | None,
               keys: dict[int, tuple[bytes, bytes, int]]) -> str:
    """Why move a's zone (> 0) does not blend into item b; "" where it does.

    b is the next item that is no I/O event (``None`` at the program's end).
    """
    if b is None:
        return ZONE_STOPS["end"]
    if isinstance(b, ResolvedWait):
        return ZONE_STOPS["wait"]
    if isinstance(b, ResolvedEvent):  # a Load: events are skipped over
        return ZONE_STOPS["load"]
    if a.step.duration is not None or b.step.duration is not None:
        return ZONE_STOPS["timed"]
    if id(a) in keys and id(b) in keys and keys[id(a)] != keys[id(b)]:
        return ZONE_STOPS["tool"]
    if a.members or b.members or id(a) not in keys or id(b) not in keys:
        return ZONE_STOPS["group"]
    return ""


def _next_after(items: list[Item], j: int) -> int | None:
    """The index of the first item after j that is not an I/O event (``None``: none)."""
    k = j + 1
    while k < len(items) and isinstance(items[k], ResolvedEvent) and \
            isinstance(items[k].step, Event):
        k += 1
    return k if k < len(items) else None


def _fly_by(items: list[Item], keys: dict[int, tuple[bytes, bytes, int]],
            n: int) -> list[Item]:
    """Runs of moves joined by their zones as fly-by moves, their zone stops named.

    A run may pass I/O events (``SetDO``, ``PulseDO``): each is kept on the fly-by
    (:attr:`Flyby.events`, at the corner it follows) and in the items after the move.
    """
    out: list[Item] = []
    i = 0
    while i < len(items):
        j = i
        while True:
            k = _next_after(items, j)
            if k is None or not _flies_into(items[j], items[k], keys):
                break
            j = k
        run = [m for m in items[i:j + 1] if isinstance(m, ResolvedMove)]
        if len(run) > 1:
            path, fb = join(run, n)
            events: list[tuple[int, ResolvedEvent]] = []
            part = -1
            for it in items[i:j + 1]:
                if isinstance(it, ResolvedMove):
                    part += 1
                elif isinstance(it, ResolvedEvent):
                    events.append((part, it))
            fb = dataclasses.replace(fb, events=tuple(events))
            first, last = run[0], run[-1]
            out.append(ResolvedMove("flyby", first.step, first.index, first.robot, path,
                                    None, last.zone, tuple(m.index for m in run), fb,
                                    _stop_reason(last, items, j, keys)))
            out.extend(ev for _, ev in events)
        else:
            for it in items[i:j + 1]:
                reason = (_stop_reason(it, items, i, keys)
                          if isinstance(it, ResolvedMove) else "")
                out.append(dataclasses.replace(it, zone_stop=reason)  # type: ignore[arg-type]
                           if reason else it)
        i = j + 1
    return out


def _stop_reason(move: ResolvedMove, items: list[Item], j: int,
                 keys: dict[int, tuple[bytes, bytes, int]]) -> str:
    """:attr:`ResolvedMove.zone_stop` of move (items[j]): "" for a stop written as such."""
    if not move.zone > 0:
        return ""
    k = _next_after(items, j)
    return _zone_stop(move, None if k is None else items[k], keys) or \
        ZONE_STOPS["group"]


def _joinable(step: Step) -> bool:
    return (isinstance(step, Process) and step.path is None and step.via is None
            and step.duration is None and step.target is not None)


def _same_rotation(a: np.ndarray, b: np.ndarray) -> bool:
    return float(np.linalg.norm(pin.log3(a.T @ b))) < 1e-9


def _line_group(steps: tuple[Step, ...], i: int, pose: np.ndarray) -> list[int]:
    """Indices of the consecutive lines from step i that zones join (see the module)."""
    first = steps[i]
    if not _joinable(first):
        return [i]
    assert isinstance(first, Process) and first.target is not None
    rot = pose[:3, :3]
    if not _same_rotation(rot, first.target.rotation):
        return [i]
    group = [i]
    while group[-1] + 1 < len(steps):
        cur, nxt = steps[group[-1]], steps[group[-1] + 1]
        assert isinstance(cur, Process)
        if not (cur.zone > 0 and _joinable(nxt)):
            break
        assert isinstance(nxt, Process) and nxt.target is not None
        if not (nxt.speed == cur.speed and np.array_equal(nxt.tool, cur.tool)
                and nxt.tool_load is cur.tool_load
                and _same_rotation(rot, nxt.target.rotation)):
            break
        group.append(group[-1] + 1)
    return group


def _joined(program: Program, group: list[int], robot: Robot, q: np.ndarray,
            n: int) -> ResolvedMove:
    """One move along the blended polyline through a group's targets."""
    steps = [program.steps[k] for k in group]
    first, last = steps[0], steps[-1]
    assert isinstance(first, Process) and isinstance(last, Process)
    pose = robot.fk(q)
    pts = [pose[:3, 3]] + [np.asarray(st.target.position, dtype=float)  # type: ignore[union-attr]
                           for st in steps]
    radius = min(st.zone for st in steps[:-1])  # type: ignore[union-attr]
    try:
        poly = Polyline(np.array(pts), blend_radius=radius,
                        orientation=ConstantOrientation(pose[:3, :3]))
    except JoulepathError as e:
        raise StepError(first.source, f"the lines joined by their zones cannot be built: "
                        f"{e}") from e
    d = poly.blend_distances
    short = np.flatnonzero((d > 0) & (d < radius * (1 - 1e-9)))
    if short.size:
        k = int(short[0])
        st = steps[k]
        raise StepError(st.source, f"zone {1e3 * radius:.4g} mm is larger than half of a "
                        f"segment next to its corner (at most {1e3 * float(d[k]):.4g} mm there)")
    try:
        jp = JointPath.from_cartesian(robot, poly, n=n, q_seed=q)
    except InfeasibleProblem as e:
        raise StepInfeasible(first.source, str(e)) from e
    except JoulepathError as e:
        raise StepError(first.source, str(e)) from e
    return ResolvedMove("process", first, group[0], robot, jp, first.speed, last.zone,
                        tuple(group))


def _robot_for(robot: Robot, tool: np.ndarray, tool_load: Payload | None,
               load: Payload | None) -> Robot:
    payload = combined_payload(tool_load, load)
    return robot.with_tool(np.asarray(tool, dtype=float),
                           payload if payload is not None else Payload(0.0))


def _move(step: Step, i: int, robot: Robot, q: np.ndarray, n: int) -> ResolvedMove | None:
    try:
        if isinstance(step, Process):
            path = process_path(step, robot.fk(q))
            if path is None:
                return None
            cfg = None
            jp = JointPath.from_cartesian(robot, path, n=n, q_seed=q, configuration=cfg)
            if float(np.max(np.abs(jp.q[0] - q))) > 1e-3:
                raise StepError(step.source, "the path's start needs another IK branch than "
                                "the one the previous step ended in (joints up to "
                                f"{math.degrees(float(np.max(np.abs(jp.q[0] - q)))):.3g}° "
                                "apart); add a MoveJ to it first")
            if step.target is not None and step.target.config is not None and robot.dof == 6 \
                    and not matches_config(jp.q[-1], step.target.config, robot):
                what = step.target.name or "its target"
                raise StepError(step.source, f"the path reaches {what} in another "
                                "configuration than "
                                f"{list(step.target.config)} (the move cannot change branch)")
            return ResolvedMove("process", step, i, robot, jp, step.speed, step.zone)
        assert isinstance(step, Air)
        if step.start is not None:
            q0 = target_joints(robot, step.start, q, step.source)
            if float(np.max(np.abs(q0 - q))) > 1e-6:
                raise StepError(step.source, "the air move's 'from' is not where the previous "
                                "step ended")
        q1 = target_joints(robot, step.target, q, step.source)
        if float(np.linalg.norm(q1 - q)) < MIN_MOVE:
            return None
        jp = JointPath.from_waypoints(np.stack([q, q1]), n=n)
        return ResolvedMove("air", step, i, robot, jp, step.speed, step.zone)
    except StepError:
        raise
    except InfeasibleProblem as e:
        raise StepInfeasible(step.source, str(e)) from e
    except JoulepathError as e:
        raise StepError(step.source, str(e)) from e
