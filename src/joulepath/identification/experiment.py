"""Experiment design for friction identification (thesis eq. 4.1, §4.2).

One experiment drives one joint with the constant-velocity profile of eq. 4.1 while the
other joints hold a chosen pose:

    q̇(t) = a₁ t                  0 ≤ t ≤ t₁              (accelerate)
           a₂                    t₁ < t ≤ T/2 − t₁         (constant +a₂)
           a₂ − a₁ (t − T/2 + t₁)  T/2 − t₁ < t ≤ T/2 + t₁  (reverse through zero)
           −a₂                   T/2 + t₁ < t ≤ T − t₁     (constant −a₂)
           −a₂ + a₁ (t − T + t₁)   T − t₁ < t ≤ T            (decelerate to rest)

with a₂ = a₁ t₁ the plateau speed. The joint sweeps the same angle forwards and back, so
the two plateaus cover the same positions at ±a₂ and gravity cancels in (τ₊ − τ₋)/2
(eq. 4.8). The sweep is centred on the pose; a short rest is added at both ends. The
design is exported as a joint trajectory (CSV ``t,q1..qn,qd1..qdn,qdd1..qddn`` with an
``experiment`` column) to run on a robot; its logs are read by
:func:`joulepath.identification.read_log_csv`.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from joulepath._validation import check_array, check_positive
from joulepath.errors import InvalidInput
from joulepath.robot.robot import Robot


def constant_velocity_profile(t: Any, speed: float, accel_time: float, period: float,
                              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The motion of eq. 4.1 relative to its start, exact at any time.

    Args:
        t: times (M,) [s]; outside [0, period] the joint is at rest.
        speed: plateau speed a₂ [rad/s], > 0.
        accel_time: t₁ [s], > 0 (the acceleration is a₁ = a₂ / t₁).
        period: T [s], ≥ 4 t₁.

    Returns:
        Offset from the start position (M,) [rad], velocity (M,) [rad/s] and
        acceleration (M,) [rad/s²].
    """
    t = np.asarray(t, dtype=float)
    c, t1, big_t = float(speed), float(accel_time), float(period)
    acc = c / t1
    # Breakpoints of the piecewise-linear velocity and the acceleration on each piece.
    knots = np.array([0.0, t1, big_t / 2 - t1, big_t / 2 + t1, big_t - t1, big_t])
    slopes = np.array([acc, 0.0, -acc, 0.0, acc])
    v_knots = np.array([0.0, c, c, -c, -c, 0.0])
    q_knots = np.concatenate([[0.0], np.cumsum(0.5 * (v_knots[:-1] + v_knots[1:])
                                                * np.diff(knots))])
    tc = np.clip(t, 0.0, big_t)
    k = np.clip(np.searchsorted(knots, tc, side="right") - 1, 0, 4)
    dt = tc - knots[k]
    qdd = np.where((t >= 0) & (t <= big_t), slopes[k], 0.0)
    qd = v_knots[k] + slopes[k] * dt
    q = q_knots[k] + v_knots[k] * dt + 0.5 * slopes[k] * dt * dt
    outside = (t <= 0.0) | (t >= big_t)
    qd[outside] = 0.0
    q[outside] = 0.0  # the sweep ends where it started
    return q, qd, qdd


@dataclass(frozen=True, eq=False)
class Experiment:
    """One constant-velocity experiment of one joint.

    Attributes:
        label: name of the experiment (``joint_2_+0.500`` …).
        joint: zero-based index of the moving joint.
        speed: plateau speed [rad/s].
        t: sample times from 0, (M,) [s].
        q: joint angles, (M, dof) [rad].
        qd: joint velocities, (M, dof) [rad/s].
        qdd: joint accelerations, (M, dof) [rad/s²].
        plateaus: (start, end) times [s] of the positive and the negative plateau.
    """

    label: str
    joint: int
    speed: float
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    plateaus: tuple[tuple[float, float], tuple[float, float]]

    @property
    def duration(self) -> float:
        """Length of the experiment [s]."""
        return float(self.t[-1])


@dataclass(frozen=True, eq=False)
class ExperimentPlan:
    """A set of friction experiments to run one after the other.

    Attributes:
        joint_names: names of all joints of the robot.
        experiments: the experiments.
        sample_time: sample time of the trajectories [s].
    """

    joint_names: tuple[str, ...]
    experiments: tuple[Experiment, ...]
    sample_time: float

    @property
    def duration(self) -> float:
        """Total duration of all experiments [s]."""
        return float(sum(e.duration for e in self.experiments))

    def write_csv(self, path: str | os.PathLike[str]) -> None:
        """Write all experiments as one joint trajectory CSV with an ``experiment`` column.

        Columns: ``t,q1..qn,qd1..qdn,qdd1..qddn,experiment`` (SI units, arm side; t
        restarts at 0 for each experiment, which starts and ends at rest).
        """
        n = len(self.joint_names)
        header = (["t"] + [f"q{i}" for i in range(1, n + 1)] + [f"qd{i}" for i in range(1, n + 1)]
                  + [f"qdd{i}" for i in range(1, n + 1)] + ["experiment"])
        with open(path, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            for e in self.experiments:
                for i in range(e.t.shape[0]):
                    w.writerow([f"{e.t[i]:.6f}"] + [f"{x:.9g}" for x in e.q[i]]
                               + [f"{x:.9g}" for x in e.qd[i]] + [f"{x:.9g}" for x in e.qdd[i]]
                               + [e.label])


def design_experiments(
    robot: Robot,
    joints: Sequence[int],
    speeds: Sequence[float],
    *,
    pose: Any = None,
    travel: float | Sequence[float] = 0.6,
    acceleration: float | None = None,
    rest: float = 0.25,
    min_plateau: float = 0.6,
    dt: float | None = None,
) -> ExperimentPlan:
    """Constant-velocity experiments (eq. 4.1) for each joint and speed.

    Args:
        robot: the robot (limits, sample time, joint names).
        joints: zero-based joint indices to identify, one at a time.
        speeds: plateau speeds [rad/s], > 0; each experiment runs at +speed and −speed.
        pose: configuration (dof,) [rad] the other joints hold and the sweep is centred
            on; default the calibration pose q = 0 clipped into the limits.
        travel: angle swept at each plateau speed [rad] (one number or one per joint).
        acceleration: a₁ [rad/s²]; default half the joint's acceleration limit.
        rest: time at rest before and after the motion [s].
        min_plateau: shortest plateau accepted [s]; a faster speed needs more travel.
        dt: sample time of the trajectory [s]; default the robot's.

    Returns:
        The plan, experiments ordered by joint and speed.

    Raises:
        InvalidInput: unknown joint, speed above the velocity limit, a plateau shorter
            than ``min_plateau``, or a sweep outside the joint's range.
    """
    dof = robot.dof
    step = robot.sample_time if dt is None else check_positive(dt, "dt")
    base = robot.q_home if pose is None else check_array(pose, "pose", (dof,))
    idx = list(joints)
    if not idx:
        raise InvalidInput("joints", "at least one joint index", "none")
    for j in idx:
        if isinstance(j, bool) or not isinstance(j, (int, np.integer)) or not 0 <= j < dof:
            raise InvalidInput("joints", f"indices in 0..{dof - 1}", repr(j))
    spd = [check_positive(v, "speeds") for v in speeds]
    if not spd:
        raise InvalidInput("speeds", "at least one speed", "none")
    trav = np.broadcast_to(np.asarray(travel, dtype=float), (dof,)) if np.ndim(travel) == 0 \
        else check_array(travel, "travel", (len(idx),))
    rest_t = check_positive(rest, "rest", allow_zero=True)
    out: list[Experiment] = []
    for n, j in enumerate(idx):
        d = float(trav[j] if np.ndim(travel) == 0 else trav[n])
        check_positive(d, "travel")
        acc = 0.5 * float(robot.limits.qdd_max[j]) if acceleration is None else \
            check_positive(acceleration, "acceleration")
        lo, hi = robot.limits.q_min[j], robot.limits.q_max[j]
        if base[j] - d / 2 < lo or base[j] + d / 2 > hi:
            raise InvalidInput("travel", f"a sweep of {d:.3g} rad about {base[j]:.3g} rad "
                               f"inside [{lo:.3g}, {hi:.3g}] rad", f"joint {j + 1}")
        for c in sorted(spd):
            if c > robot.limits.qd_max[j]:
                raise InvalidInput("speeds", f"speeds up to joint {j + 1}'s limit "
                                   f"{robot.limits.qd_max[j]:.3g} rad/s", f"{c:g} rad/s")
            t1 = c / acc
            period = 2.0 * (d / c + t1)
            plateau = period / 2 - 2 * t1
            if plateau < min_plateau:
                raise InvalidInput("travel", f"a sweep long enough for a {min_plateau:g} s "
                                   f"plateau at {c:g} rad/s on joint {j + 1} (≥ "
                                   f"{c * (min_plateau + t1):.3g} rad)", f"{d:.3g} rad")
            total = period + 2 * rest_t
            t = np.arange(0.0, total + 0.5 * step, step)
            off, vel, accel = constant_velocity_profile(t - rest_t, c, t1, period)
            q = np.tile(base, (t.shape[0], 1))
            qd = np.zeros_like(q)
            qdd = np.zeros_like(q)
            q[:, j] = base[j] - d / 2 + off
            qd[:, j] = vel
            qdd[:, j] = accel
            plateaus = ((rest_t + t1, rest_t + period / 2 - t1),
                        (rest_t + period / 2 + t1, rest_t + period - t1))
            out.append(Experiment(f"{robot.joint_names[j]}_{c:.3f}", j, c, t, q, qd, qdd,
                                  plateaus))
    return ExperimentPlan(tuple(robot.joint_names), tuple(out), step)


def _experiment_duration(speed: float, travel: float, acceleration: float, rest: float) -> float:
    """Duration of one eq.-4.1 experiment [s] (for planning lab time)."""
    t1 = speed / acceleration
    return 2.0 * (travel / speed + t1) + 2.0 * rest if speed > 0 else math.inf
