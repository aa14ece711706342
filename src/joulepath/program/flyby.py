r"""Fly-by: moves joined by their zones planned as one joint path.

A zone > 0 at the end of a move means the controller does not stop there: ABB's zone
semantics are that the corner path begins when the TCP enters the zone sphere (radius =
the zone, centred on the programmed target) and ends where it leaves it on the next
move. Where two consecutive moves are not lines that :mod:`.resolve` already joins on
one Cartesian polyline, :func:`join` replaces every such corner by a blend in joint space and
the moves by one :class:`~joulepath.program.resolve.ResolvedMove` of kind ``"flyby"``
on one joint path, so that one time law runs through the corner without stopping (every
move's problem is rest to rest, so a fly-by must be planned as one path).

Geometry, corner by corner (A ends at the corner, B starts there, P the corner's TCP):

* the blend starts on A where the TCP enters the sphere |p − P| = r (the last crossing
  before the corner) and ends on B where it leaves it (the first crossing after); a
  zone that would take in more than half of A or B is reduced, as ABB's controller
  does, to the TCP's distance from P at the middle of the shorter side
  (:attr:`Flyby.radii` is the radius used, :attr:`Flyby.zones` the programmed one);
* between those two joint states the path is the quintic Hermite curve in joint space
  that matches q, q' and q'' at both ends (C²: the joint velocity q' σ̇ and the
  acceleration stay continuous), over a parameter length Δσ = |q_b − q_a| / mean(|q'_a|,
  |q'_b|) (the chord at the mean parameter speed: no loop, no bulge);
* the TCP inside the blend stays within the sphere (checked by the tests on the
  shipped programs, not enforced).

Path coordinate σ: each part keeps its own coordinate, scaled: s = c σ. A process part
keeps its TCP arc length (c = 1, σ in m); an air part (s the joint-space chord [rad]) is
scaled so that |dq/dσ| is the same on both sides of its corners: c = the mean |dq/ds|
[rad/m] of its process neighbours at the corners (1 between air moves), so σ is in
"TCP metres" on every part and the blend turns q' without changing its magnitude. The
controller's ramp on each part is then a path acceleration bound per grid interval
(:attr:`Flyby.accel`): A / c with A the synchronised joint move's
min_j a_j L / D_j [rad/s²] on an air part (:func:`air_acceleration`), the industrial
ramp's :data:`~joulepath.timelaw.methods.industrial.MAX_DEFAULT_ACCELERATION` (1 m/s²) on a
process part, and none of its own inside a blend (the joint limits bound it there).

What is joined: consecutive single moves (no wait or payload change between, the same
tool and payload, no ``\T``), each but the last with a zone > 0 (lines that
:mod:`.resolve` would join on a polyline are single moves here when the run goes on
into a move that is no such line, so a ``MoveJ`` flies into a group of ``MoveL`` and
on through its corners): air and process moves alike (``MoveL`` → ``MoveC`` → ``MoveL`` on a
seam as well as a ``MoveJ`` into a ``MoveL``). I/O events between them (``SetDO``,
``PulseDO``) do not stop the chain: ABB executes a logical instruction that follows a
move with a zone when the robot reaches the middle of the corner path, so each event
is kept on the fly-by (:attr:`Flyby.events`) at the middle of its blend. A ``WaitTime``,
a ``GripLoad`` or a tool change after a zone is a stop (why: :data:`~joulepath.program.
resolve.ZONE_STOPS`, recorded per move as :attr:`~joulepath.program.resolve.ResolvedMove.
zone_stop`). Every other zone stays as :mod:`.resolve` plans it.

Between two process moves the blend is in joint space too, not the controller's
Cartesian corner path of ``MoveL``: the TCP inside it leaves the programmed lines, but
only inside the zone sphere (its ends are on the sphere, and the tests bound its
distance from the corner by the radius and measure its deviation from the lines).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from joulepath._hermite import quintic_hermite
from joulepath.joint_path import JointPath
from joulepath.timelaw.methods._industrial_planner import MAX_DEFAULT_ACCELERATION

if TYPE_CHECKING:
    from joulepath.program.resolve import ResolvedEvent, ResolvedMove
    from joulepath.robot.robot import Robot

#: Grid points of a blend, at least (and n // 4 for a grid of n per move).
BLEND_POINTS = 9


@dataclass(frozen=True, eq=False)
class Flyby:
    """How a fly-by move is made of its parts.

    Attributes:
        parts: the single moves joined, in order, each on its own path.
        scales: c of each part: s = c σ on it [m/s² or rad/s²].
        owner: (N,) the part each node lies on (a blend's inner nodes: the part before).
        in_blend: (N,) whether a node is inside a blend (not its ends).
        blends: (σ_start, σ_end) of every blend on the joined path.
        corners: σ of every part's end: the middle of the blend after it (the
            programmed corner), the path's end for the last part, (k,).
        corner_tcp: the programmed corners' TCP positions, (k − 1, 3) [m].
        radii: zone radius used at every corner [m], (k − 1,).
        ranges: (s_from, s_to) of every part's own coordinate that the joined path keeps.
        accel: the controller's path acceleration bound of every grid interval, (N − 1,)
            [m/s²] (``inf`` inside a blend).
        events: the I/O events (``SetDO``, ``PulseDO``) the fly-by runs through, each
            with the part it follows: it happens at the middle of the blend after that
            part, ``corners[k]`` (ABB runs a logical instruction after a move with a
            zone when the robot reaches the middle of the corner path).
    """

    parts: tuple[ResolvedMove, ...]
    scales: tuple[float, ...]
    owner: np.ndarray
    in_blend: np.ndarray
    blends: tuple[tuple[float, float], ...]
    corners: np.ndarray
    corner_tcp: np.ndarray
    radii: tuple[float, ...]
    ranges: tuple[tuple[float, float], ...]
    accel: np.ndarray
    events: tuple[tuple[int, ResolvedEvent], ...] = ()

    def event_sigma(self) -> np.ndarray:
        """σ of every event (:attr:`events`): its corner, the blend's middle, (e,)."""
        return np.array([float(self.corners[k]) for k, _ in self.events])

    @property
    def zones(self) -> tuple[float, ...]:
        """The programmed zone at every corner [m] (≥ :attr:`radii`)."""
        return tuple(float(p.zone) for p in self.parts[:-1])


def air_acceleration(move: ResolvedMove) -> float:
    """A = min_j a_j L / D_j [rad/s²] of an air move's straight joint line."""
    unit = np.abs(np.asarray(move.path.dq[0]))
    moving = unit > 1e-12
    return float(np.min(move.robot.limits.qdd_max[moving] / unit[moving]))


def ramp_acceleration(move: ResolvedMove) -> float:
    """The controller's ramp on a part in its own coordinate [m/s² or rad/s²]."""
    return air_acceleration(move) if move.kind == "air" else MAX_DEFAULT_ACCELERATION


def _scales(parts: list[ResolvedMove]) -> list[float]:
    """C of every part (see the module)."""
    k = len(parts)
    c: list[float | None] = [1.0 if p.kind != "air" else None for p in parts]
    rate = [(float(np.linalg.norm(p.path.dq[0])), float(np.linalg.norm(p.path.dq[-1])))
            for p in parts]
    for i, p in enumerate(parts):
        if p.kind != "air":
            continue
        near = ([rate[i - 1][1]] if i > 0 and parts[i - 1].kind != "air" else []) + \
            ([rate[i + 1][0]] if i + 1 < k and parts[i + 1].kind != "air" else [])
        if near:
            c[i] = float(np.mean(near))
    for _ in range(k):  # air next to air: the neighbour's scale (|dq/ds| = 1 on both)
        for i in range(k):
            if c[i] is None:
                known = [c[j] for j in (i - 1, i + 1) if 0 <= j < k and c[j] is not None]
                if known:
                    c[i] = known[0]
    return [1.0 if x is None else float(x) for x in c]


def _tcp(robot: Robot, q: np.ndarray) -> np.ndarray:
    return np.array([robot.fk(qk)[:3, 3] for qk in np.atleast_2d(q)])


def _crossing(move: ResolvedMove, centre: np.ndarray, r: float, at_end: bool) -> float | None:
    """S where the TCP crosses the sphere (centre, r) nearest the move's end (or start).

    ``None`` if the TCP stays inside the sphere over the whole move.
    """
    path = move.path
    d = np.linalg.norm(_tcp(move.robot, np.asarray(path.q)) - centre, axis=1) - r
    s = np.asarray(path.s)
    if at_end:
        outside = np.flatnonzero(d >= 0)
        if outside.size == 0:
            return None
        k = int(outside[-1])
        if k == s.size - 1:
            return float(s[-1])
        lo, hi = float(s[k]), float(s[k + 1])  # d(lo) ≥ 0 > d(hi)
    else:
        outside = np.flatnonzero(d >= 0)
        if outside.size == 0:
            return None
        k = int(outside[0])
        if k == 0:
            return float(s[0])
        lo, hi = float(s[k]), float(s[k - 1])  # d(lo) ≥ 0 > d(hi)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        q_mid = path.interpolate(np.array([mid]))[0]
        if float(np.linalg.norm(_tcp(move.robot, q_mid)[0] - centre)) - r >= 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _state(move: ResolvedMove, s: float, c: float) -> tuple[np.ndarray, ...]:
    """q, dq/dσ, d²q/dσ² of a part at its own s (σ scaled by c)."""
    q, dq, ddq = move.path.interpolate(np.array([s]))
    return q[0], c * dq[0], c * c * ddq[0]


def join(parts: list[ResolvedMove], n: int) -> tuple[JointPath, Flyby]:
    """The joint path through parts joined at their zones, and how it is made.

    Args:
        parts: ≥ 2 consecutive moves on the same robot, each but the last with a zone.
        n: grid points per part (a blend gets max(:data:`BLEND_POINTS`, n // 4)).

    Raises:
        StepError: a corner whose TCP never leaves its zone sphere (named by the line
            of the move whose zone it is).
    """
    from joulepath.program.resolve import StepError

    k = len(parts)
    scales = _scales(parts)
    lo = [float(p.path.s[0]) for p in parts]
    hi = [float(p.path.s[-1]) for p in parts]
    centres, radii = [], []
    for i in range(k - 1):
        a, b = parts[i], parts[i + 1]
        centre = _tcp(a.robot, np.asarray(a.path.q[-1]))[0]
        # ABB reduces a zone that takes in more than half of a move next to it: the
        # sphere reaches at most the TCP's distance at the middle of either move
        halves = []
        for mv in (a, b):
            mid = mv.path.interpolate(np.array([0.5 * (float(mv.path.s[0])
                                                       + float(mv.path.s[-1]))]))[0]
            halves.append(float(np.linalg.norm(_tcp(mv.robot, mid)[0] - centre)))
        r = min(float(a.zone), (1 - 1e-9) * min(halves))
        s_a = _crossing(a, centre, r, at_end=True)
        s_b = _crossing(b, centre, r, at_end=False)
        if s_a is None or s_b is None or not (r > 0):
            raise StepError(a.source, f"zone {1e3 * a.zone:.4g} mm: no corner path (the "
                            "TCP does not leave the zone sphere around the corner)")
        hi[i], lo[i + 1] = s_a, s_b
        centres.append(centre)
        radii.append(r)
    nb = max(BLEND_POINTS, n // 4)
    sig: list[np.ndarray] = []
    qs: list[np.ndarray] = []
    dqs: list[np.ndarray] = []
    ddqs: list[np.ndarray] = []
    owner: list[np.ndarray] = []
    inb: list[np.ndarray] = []
    blends: list[tuple[float, float]] = []
    corners: list[float] = []
    offset = 0.0
    for i, (p, c) in enumerate(zip(parts, scales, strict=True)):
        s = np.linspace(lo[i], hi[i], max(int(n), 3))
        q, dq, ddq = p.path.interpolate(s)
        start = 1 if i > 0 else 0  # the blend's last node is this part's first
        sig.append(offset + (s[start:] - lo[i]) / c)
        qs.append(q[start:])
        dqs.append(c * dq[start:])
        ddqs.append(c * c * ddq[start:])
        owner.append(np.full(s.size - start, i))
        inb.append(np.zeros(s.size - start, dtype=bool))
        offset += (hi[i] - lo[i]) / c
        if i == k - 1:
            corners.append(offset)
            break
        nxt, c_n = parts[i + 1], scales[i + 1]
        qa, va, aa = _state(p, hi[i], c)
        qb, vb, ab = _state(nxt, lo[i + 1], c_n)
        speed = 0.5 * (float(np.linalg.norm(va)) + float(np.linalg.norm(vb)))
        delta = float(np.linalg.norm(qb - qa)) / max(speed, 1e-12)
        if not (delta > 0 and math.isfinite(delta)):
            delta = 1e-6
        u = np.linspace(0.0, delta, nb)
        bq, bdq, bddq = quintic_hermite(np.array([0.0, delta]), np.stack([qa, qb]),
                                        np.stack([va, vb]), np.stack([aa, ab]), u)
        sig.append(offset + u[1:])
        qs.append(bq[1:])
        dqs.append(bdq[1:])
        ddqs.append(bddq[1:])
        owner.append(np.concatenate([np.full(nb - 2, i), [i + 1]]))
        inb.append(np.concatenate([np.ones(nb - 2, dtype=bool), [False]]))
        blends.append((offset, offset + delta))
        corners.append(offset + 0.5 * delta)
        offset += delta
    sigma = np.concatenate(sig)
    path = JointPath(sigma, np.concatenate(qs), np.concatenate(dqs), np.concatenate(ddqs))
    own = np.concatenate(owner)
    mid = 0.5 * (sigma[1:] + sigma[:-1])
    accel = np.array([ramp_acceleration(parts[int(o)]) / scales[int(o)] for o in own[1:]])
    for b_lo, b_hi in blends:
        accel[(mid > b_lo) & (mid < b_hi)] = np.inf
    fb = Flyby(tuple(parts), tuple(scales), own, np.concatenate(inb),
               tuple(blends), np.array(corners), np.array(centres).reshape(-1, 3),
               tuple(radii), tuple(zip(lo, hi, strict=True)), accel)
    return path, fb
