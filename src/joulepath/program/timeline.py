"""The whole cycle in time: supply power and TCP speed, segment by segment.

Every move's law is sampled at the controller rate (:func:`sample_trajectory`); its supply
power is the energy model's ``supply_power(joint_power(τ, q̇))`` with τ recomputed by
RNEA and friction at each sample, its TCP speed the finite difference of the TCP
positions. A standstill draws its holding power, and the braked power once the brakes
are on. The samples of consecutive segments are laid end to end. I/O events take no
time: one between two segments happens at their boundary, one that a fly-by runs
through at the middle of its blend (:func:`event_times`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from joulepath.energy import EnergyModel
from joulepath.program.resolve import ResolvedMove
from joulepath.program.standstill import Standstill
from joulepath.robot.robot import Robot
from joulepath.timelaw.problem import Problem
from joulepath.timelaw.solution import Solution
from joulepath.trajectory import Trajectory, sample_trajectory


@dataclass(frozen=True)
class Timeline:
    """A cycle sampled in time.

    Attributes:
        t: times, (M,) [s].
        power: supply power, (M,) [W].
        tcp_speed: TCP speed, (M,) [m/s].
        spans: (start [s], end [s], kind, label) of every segment.
        q: joint angles, (M, dof) [rad].
        qd: joint velocities, (M, dof) [rad/s].
        segment: the span index of every sample, (M,).
        events: (time [s], label) of every I/O event in the cycle.
    """

    t: np.ndarray
    power: np.ndarray
    tcp_speed: np.ndarray
    spans: list[tuple[float, float, str, str]]
    q: np.ndarray
    qd: np.ndarray
    segment: np.ndarray
    events: list[tuple[float, str]] = field(default_factory=list)

    @property
    def energy(self) -> float:
        """∫ P dt by the trapezoidal rule [J]."""
        return float(np.sum(0.5 * (self.power[1:] + self.power[:-1]) * np.diff(self.t)))


class TimelineBuilder:
    """Collects segments into a :class:`Timeline`."""

    def __init__(self, model: EnergyModel, standstill: Standstill) -> None:
        self.model = model
        self.still = standstill
        self.t: list[np.ndarray] = []
        self.p: list[np.ndarray] = []
        self.v: list[np.ndarray] = []
        self.spans: list[tuple[float, float, str, str]] = []
        self.q: list[np.ndarray] = []
        self.qd: list[np.ndarray] = []
        self.events: list[tuple[float, str]] = []
        self.now = 0.0

    def event(self, label: str, at: float = 0.0) -> None:
        """Mark an I/O event ``at`` [s] after the end of the segments so far."""
        self.events.append((self.now + float(at), label))

    def move(self, robot: Robot, problem: Problem, sol: Solution, kind: str,
             label: str, events: Sequence[tuple[float, str]] = ()) -> Trajectory:
        """Append a move's law; returns its sampled trajectory.

        ``events``: (time in the move [s], label) of the I/O events it runs through.
        """
        for at, name in events:
            self.event(name, at)
        assert sol.profile is not None
        traj = sample_trajectory(problem.dynamics, sol.profile)
        power = self.model.supply_power(self.model.joint_power(traj.tau, traj.qd, robot))
        pos = np.array([robot.fk(q)[:3, 3] for q in traj.q])
        dt = np.diff(traj.t)
        speed = np.concatenate([[0.0], np.linalg.norm(np.diff(pos, axis=0), axis=1) / dt])
        self._add(traj.t, power, speed, kind, label, traj.q, traj.qd)
        return traj

    def wait(self, duration: float, hold: float, braked: float, brakes: bool,
             label: str, q: np.ndarray) -> None:
        """Append a standstill of ``duration`` [s] at joints q (dof,) [rad]."""
        if duration <= 0:
            return
        d = self.still.brake_delay
        if brakes and duration > d:
            t = np.array([0.0, d, d, duration])
            p = np.array([hold, hold, braked, braked])
        else:
            t = np.array([0.0, duration])
            p = np.array([hold, hold])
        qs = np.repeat(np.asarray(q, dtype=float)[None, :], t.shape[0], axis=0)
        self._add(t, p, np.zeros_like(t), "wait", label, qs, np.zeros_like(qs))

    def _add(self, t: np.ndarray, p: np.ndarray, v: np.ndarray, kind: str, label: str,
             q: np.ndarray, qd: np.ndarray) -> None:
        self.q.append(np.asarray(q, dtype=float))
        self.qd.append(np.asarray(qd, dtype=float))
        self.t.append(self.now + t)
        self.p.append(np.asarray(p, dtype=float))
        self.v.append(np.asarray(v, dtype=float))
        self.spans.append((self.now, self.now + float(t[-1]), kind, label))
        self.now += float(t[-1])

    def build(self) -> Timeline:
        """The collected cycle."""
        if not self.t:
            z = np.zeros(1)
            return Timeline(z, z, z, [], np.zeros((1, 0)), np.zeros((1, 0)), z.astype(int),
                            list(self.events))
        seg = np.concatenate([np.full(t.shape[0], k) for k, t in enumerate(self.t)])
        return Timeline(np.concatenate(self.t), np.concatenate(self.p),
                        np.concatenate(self.v), self.spans, np.concatenate(self.q),
                        np.concatenate(self.qd), seg, list(self.events))


def event_times(move: ResolvedMove, sol: Solution) -> list[float]:
    """When each I/O event a fly-by move runs through happens in its law [s from its start].

    At the middle of the blend it follows (:attr:`~joulepath.program.flyby.Flyby.events`):
    the law's time at that σ. Empty for a move that is no fly-by or runs through none.
    """
    fb = move.flyby
    if fb is None or not fb.events:
        return []
    assert sol.profile is not None
    prof = sol.profile
    t = np.interp(fb.event_sigma(), np.asarray(prof.s), np.asarray(prof.times))
    return [float(x) for x in t]
