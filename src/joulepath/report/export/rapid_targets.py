"""How a time law becomes MoveAbsJ targets with per-segment speeds, and what RAPID makes of them.

:func:`rapid_plan` splits the trajectory until the time and TCP tolerances hold and
estimates the motion the controller makes under two speed-change models
(:class:`MotionEstimate`); :mod:`joulepath.report.export.rapid_module` writes the module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from joulepath.errors import InvalidInput
from joulepath.friction.at_rest import path_friction
from joulepath.report.recheck import findings
from joulepath.robot.robot import Robot
from joulepath.trajectory import Trajectory

#: RAPID's predefined zonedata: name -> TCP zone radius [mm] (pzone_tcp).
ZONES_MM: dict[str, float] = {
    "fine": 0.0, "z0": 0.3, "z1": 1.0, "z5": 5.0, "z10": 10.0, "z15": 15.0, "z20": 20.0,
    "z30": 30.0, "z40": 40.0, "z50": 50.0, "z60": 60.0, "z80": 80.0, "z100": 100.0,
    "z150": 150.0, "z200": 200.0,
}



@dataclass(frozen=True)
class MotionEstimate:
    """The motion a RAPID program is expected to make, under one speed-change model.

    Attributes:
        model: ``"zone"`` (each speed change inside ±zone radius of its target) or
            ``"blended"`` (ṡ² linear between segment midpoints, the gentlest change).
        cycle_time: its cycle time [s].
        time_dev: max |planned − estimated| arrival time along the path [s].
        energy: its energy, absolute model [J].
        findings: limits it would break (empty if none).
    """

    model: str
    cycle_time: float
    time_dev: float
    energy: float
    findings: list[str]


@dataclass(frozen=True)
class RapidPlan:
    """How a trajectory is approximated by MoveAbsJ targets with per-segment speeds.

    Attributes:
        indices: trajectory samples used as targets, (K,), first and last included.
        times: their planned times [s], (K,).
        ramp_segments: per segment, whether it is part of the ramp from or to rest
            (programmed at the speed at its faster end; the controller's acceleration
            times it), (K−1,).
        v_tcp: per segment TCP speed along the joint-interpolated move [mm/s], (K−1,);
            for other segments the speed that makes the segment last as planned.
        v_ori: per segment reorientation speed [deg/s], (K−1,).
        time_tol: requested bound on the time deviation at constant speed [s].
        path_tol: requested bound on the TCP deviation of joint interpolation [m].
        max_time_dev: max over the samples outside the ramps of |planned time −
            constant-speed time| [s].
        max_path_dev: max TCP distance between joint interpolation and the plan at
            equal path fraction [m].
        zone: zonedata name used at intermediate targets.
        energy_plan: energy of the planned trajectory, absolute model [J].
        estimates: the expected RAPID motion under the ``zone`` and ``blended``
            speed-change models (see :class:`MotionEstimate`).
        tolerances_met: both tolerances met within the target budget.
    """

    indices: np.ndarray
    times: np.ndarray
    ramp_segments: np.ndarray
    v_tcp: np.ndarray
    v_ori: np.ndarray
    time_tol: float
    path_tol: float
    max_time_dev: float
    max_path_dev: float
    zone: str
    energy_plan: float
    estimates: tuple[MotionEstimate, ...]
    tolerances_met: bool

    def estimate(self, model: str) -> MotionEstimate:
        """The estimate under one speed-change model (``"zone"`` or ``"blended"``)."""
        for e in self.estimates:
            if e.model == model:
                return e
        raise InvalidInput("model", "'zone' or 'blended'", repr(model))


def _tcp_positions(robot: Robot, q: np.ndarray) -> np.ndarray:
    """TCP positions (M, 3) [m] at joint angles q (M, dof) [rad].

    Pinocchio's forward kinematics per sample in one loop (``Robot.fk`` checks each
    sample's shape and finiteness, which cost more than the kinematics).
    """
    import pinocchio as pin

    q = np.asarray(q, dtype=float).reshape(-1, robot.dof)
    model, data, fid = robot.model, robot.model.createData(), robot.tcp_frame_id
    out = np.empty((q.shape[0], 3))
    for k in range(q.shape[0]):
        pin.forwardKinematics(model, data, q[k])
        out[k] = pin.updateFramePlacement(model, data, fid).translation
    return out


def _segment_errors(traj: Trajectory, robot: Robot, p: np.ndarray, i0: int, i1: int,
                    max_checks: int = 40) -> tuple[float, int, float, int]:
    """Time and TCP deviation inside segment [i0, i1] and where each is largest."""
    if i1 - i0 < 2:
        return 0.0, i0, 0.0, i0
    inner = np.arange(i0 + 1, i1)
    s, t = traj.s, traj.t
    lam = (s[inner] - s[i0]) / (s[i1] - s[i0])
    dt = np.abs(t[inner] - (t[i0] + lam * (t[i1] - t[i0])))
    kt = int(np.argmax(dt))
    pick = inner if inner.shape[0] <= max_checks else inner[
        np.unique(np.linspace(0, inner.shape[0] - 1, max_checks).round().astype(int))]
    lam_p = (s[pick] - s[i0]) / (s[i1] - s[i0])
    q_lin = traj.q[i0] + lam_p[:, None] * (traj.q[i1] - traj.q[i0])
    dp = np.linalg.norm(_tcp_positions(robot, q_lin) - p[pick], axis=1)
    kp = int(np.argmax(dp))
    return float(dt[kt]), int(inner[kt]), float(dp[kp]), int(pick[kp])


def _ramps(traj: Trajectory) -> tuple[int, int]:
    """Sample indices where the ramp from rest ends and the ramp to rest starts.

    The ramp from rest lasts while the path accelerates (s̈ > 0) from ṡ = 0; the ramp to
    rest is the final braking (s̈ < 0) down to ṡ = 0. Without a rest end the index is
    that end's (no ramp).
    """
    sd, sdd = np.asarray(traj.sd), np.asarray(traj.sdd)
    m = sd.shape[0]
    rest = 1e-9 * max(float(sd.max()), 1e-12)
    i_acc, i_dec = 0, m - 1
    if sd[0] <= rest:
        stop = np.flatnonzero(sdd[1:] <= 0.0)
        i_acc = int(stop[0]) + 1 if stop.size else m - 1
    if sd[-1] <= rest:
        still = np.flatnonzero(sdd[:-1] >= 0.0)
        i_dec = int(still[-1]) + 1 if still.size else 0
    i_dec = max(i_dec, i_acc)
    return i_acc, i_dec


def _choose_targets(traj: Trajectory, robot: Robot, time_tol: float, path_tol: float,
                    max_targets: int, ramps: tuple[int, int]) -> tuple[list[int], bool]:
    """Split the worst segment (Douglas–Peucker-like) until both tolerances hold.

    The ends of the ramps from and to rest are always targets; inside the ramps only
    the path tolerance counts (the controller times its own acceleration there).
    """
    p = _tcp_positions(robot, traj.q)
    m = traj.t.shape[0]
    i_acc, i_dec = ramps
    segs: dict[tuple[int, int], tuple[float, int]] = {}

    def score(i0: int, i1: int) -> tuple[float, int]:
        et, kt, ep, kp = _segment_errors(traj, robot, p, i0, i1)
        if i1 <= i_acc or i0 >= i_dec:
            et = 0.0
        rt, rp = et / time_tol, ep / path_tol
        return (rt, kt) if rt >= rp else (rp, kp)

    forced = sorted({0, i_acc, i_dec, m - 1})
    for i0, i1 in zip(forced[:-1], forced[1:], strict=True):
        segs[(i0, i1)] = score(i0, i1)
    while True:
        (i0, i1), (worst, k) = max(segs.items(), key=lambda kv: kv[1][0])
        if worst <= 1.0:
            met = True
            break
        if len(segs) + 1 >= max_targets:
            met = False
            break
        del segs[(i0, i1)]
        segs[(i0, k)] = score(i0, k)
        segs[(k, i1)] = score(k, i1)
    points = sorted({i for seg in segs for i in seg})
    return points, met


def _rotation_angle(r: np.ndarray) -> float:
    return math.acos(float(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)))


def _thin(s: np.ndarray, spacing: float) -> np.ndarray:
    """Sample indices at least ``spacing`` apart in s, the first and the last included."""
    keep = [0]
    for i in range(1, s.shape[0] - 1):
        if s[i] - s[keep[-1]] >= spacing:
            keep.append(i)
    if len(keep) > 1 and s[-1] - s[keep[-1]] < 0.5 * spacing:
        keep[-1] = s.shape[0] - 1
    else:
        keep.append(s.shape[0] - 1)
    return np.array(keep)


def _estimate(traj: Trajectory, robot: Robot, idx: np.ndarray, zone_m: float | None,
              follows: np.ndarray) -> Trajectory:
    """The motion RAPID is expected to make, as a trajectory at the controller rate.

    Constant path speed per segment (its planned mean speed), the speed changing
    linearly in ṡ² across each target: within ±``zone_m`` along the path (at most a
    quarter of the shorter neighbouring segment), or, with ``zone_m`` None, between the
    segment midpoints. Segments marked in ``follows`` (the ramps from and to rest)
    follow the planned time law: the controller accelerates from and brakes to rest
    with its own profile, taken to be the plan's there. Ends not at rest keep the
    planned end speeds.
    """
    from scipy.interpolate import CubicSpline

    from joulepath.profile import Profile

    s, t, sd = np.asarray(traj.s), np.asarray(traj.t), np.asarray(traj.sd)
    length = float(s[-1] - s[0])
    sk = s[idx]
    seg = np.diff(sk)
    v2 = (seg / np.diff(t[idx])) ** 2
    nseg = seg.shape[0]
    w = np.empty(nseg + 1)
    for k in range(nseg + 1):
        near = [seg[j] for j in (k - 1, k) if 0 <= j < nseg]
        w[k] = (0.5 * min(near) if zone_m is None
                else float(np.clip(zone_m, 1e-4 * length, 0.25 * min(near))))
        if all(follows[j] for j in (k - 1, k) if 0 <= j < nseg):
            w[k] = 0.0  # inside (or at the rest end of) a ramp: no speed change to model
    thin = _thin(s, length / 3000.0)

    def plan_b(x: float) -> float:
        return float(np.interp(x, s, sd**2))

    nodes: list[float] = []
    bs: list[float] = []

    def add(x: float, b: float) -> None:
        if nodes and x <= nodes[-1]:
            return
        nodes.append(float(x))
        bs.append(float(b))

    for k in range(nseg):
        # the segment's own part: after the window at its start, before the one at its end
        lo, hi = sk[k] + w[k], sk[k + 1] - w[k + 1]
        if k == 0:
            add(sk[0], plan_b(sk[0]) if follows[0] else float(sd[0]) ** 2)
        if follows[k]:
            add(lo, plan_b(lo))
            for i in thin[(s[thin] > lo) & (s[thin] < hi)]:
                add(s[i], sd[i] ** 2)
            add(hi, plan_b(hi))
            right = plan_b(hi)
        else:
            add(lo, v2[k])
            add(hi, v2[k])
            right = float(v2[k])
        if k == nseg - 1:
            add(sk[-1], plan_b(sk[-1]) if follows[k] else float(sd[-1]) ** 2)
        elif w[k + 1] > 0:
            nxt = plan_b(sk[k + 1] + w[k + 1]) if follows[k + 1] else float(v2[k + 1])
            add(sk[k + 1], 0.5 * (right + nxt))
    prof = Profile(np.array(nodes), np.array(bs))

    # q(s) from the trajectory itself (a spline through samples at least length/3000
    # apart: near rest, consecutive samples are too close for stable derivatives).
    keep = thin
    spline = CubicSpline(s[keep], traj.q[keep], axis=0)
    dt = robot.sample_time
    te = np.arange(0.0, prof.cycle_time, dt)
    te = np.append(te, prof.cycle_time) if prof.cycle_time - te[-1] > 1e-9 else te
    ss, sd, sdd = prof.state_at(te)
    q, dq, ddq = spline(ss), spline(ss, 1), spline(ss, 2)
    qd = dq * sd[:, None]
    qdd = dq * sdd[:, None] + ddq * (sd**2)[:, None]
    tau = robot.rnea_many(q, qd, qdd)
    tau += path_friction(robot, dq, ddq, sd, one_sided=False)  # as sample_trajectory
    return Trajectory(te, ss, sd, sdd, q, qd, qdd, tau, tau * qd)


def rapid_plan(traj: Trajectory, robot: Robot, *, time_tol: float = 0.005,
               path_tol: float = 0.5e-3, max_targets: int = 400, zone: str = "z5"
               ) -> RapidPlan:
    """Choose MoveAbsJ targets and per-segment speeds that approximate a time law.

    Targets are trajectory samples, added where the approximation is worst (split the
    worst segment at its worst sample) until, at constant speed per segment, the
    arrival time anywhere deviates at most ``time_tol`` from the plan and the
    joint-interpolated TCP deviates at most ``path_tol`` from the planned TCP at the
    same path fraction. Each segment's speed makes its duration equal the planned one,
    except on the ramps from and to rest (their ends are always targets): there the
    controller accelerates with its own profile, so those segments are programmed at
    the speed at their fast end and the time tolerance does not apply.

    The deviation from the optimum is then estimated. How the controller changes speed
    from one segment to the next is its own (its acceleration profile, its dynamic
    model); two models bracket it: ``zone`` changes the speed within ±(zone radius) of
    each target, ``blended`` spreads it linearly in ṡ² between segment midpoints. Each
    estimated motion is timed, priced (absolute mechanical energy, RNEA + friction) and
    re-checked against the limits.

    Args:
        traj: the planned trajectory.
        robot: the robot.
        time_tol: time tolerance [s].
        path_tol: TCP position tolerance [m].
        max_targets: most targets (the tolerances may then not be met).
        zone: RAPID zonedata name for intermediate targets (see :data:`ZONES_MM`).

    Returns:
        The plan and its deviation figures.
    """
    if zone not in ZONES_MM:
        raise InvalidInput("zone", "one of " + ", ".join(ZONES_MM), repr(zone))
    for name, val in (("time_tol", time_tol), ("path_tol", path_tol)):
        if not (math.isfinite(val) and val > 0):
            raise InvalidInput(name, "a positive number", repr(val))
    if max_targets < 2:
        raise InvalidInput("max_targets", "at least 2", repr(max_targets))
    from joulepath.energy import Absolute, trajectory_energy

    ramps = _ramps(traj)
    points, met = _choose_targets(traj, robot, time_tol, path_tol, max_targets, ramps)
    idx = np.array(points)
    follows = np.array([i1 <= ramps[0] or i0 >= ramps[1]
                        for i0, i1 in zip(idx[:-1], idx[1:], strict=True)])
    p = _tcp_positions(robot, traj.q)
    t = np.asarray(traj.t)
    tcp_speed = np.linalg.norm(np.gradient(p, t, axis=0), axis=1)
    max_t, max_p = 0.0, 0.0
    v_tcp, v_ori = [], []
    lam = np.linspace(0.0, 1.0, 17)
    for n, (i0, i1) in enumerate(zip(idx[:-1], idx[1:], strict=True)):
        et, _, ep, _ = _segment_errors(traj, robot, p, int(i0), int(i1), max_checks=10**6)
        max_p = max(max_p, ep)
        q_lin = traj.q[i0] + lam[:, None] * (traj.q[i1] - traj.q[i0])
        poses = [robot.fk(qi) for qi in q_lin]
        length = sum(float(np.linalg.norm(b[:3, 3] - a[:3, 3]))
                     for a, b in zip(poses[:-1], poses[1:], strict=True))
        angle = math.degrees(_rotation_angle(poses[0][:3, :3].T @ poses[-1][:3, :3]))
        dur = float(t[i1] - t[i0])
        if follows[n]:  # a ramp from/to rest: programmed at the faster end's speed
            v_tcp.append(1e3 * float(max(tcp_speed[i0], tcp_speed[i1])))
        else:
            max_t = max(max_t, et)
            v_tcp.append(1e3 * length / dur)
        v_ori.append(angle / dur)
    model = Absolute()
    estimates = []
    for name, zone_m in (("zone", ZONES_MM[zone] / 1e3), ("blended", None)):
        est = _estimate(traj, robot, idx, zone_m, follows)
        t_est = np.interp(traj.s, est.s, est.t)
        estimates.append(MotionEstimate(
            model=name, cycle_time=est.duration,
            time_dev=float(np.max(np.abs(t_est - traj.t))),
            energy=trajectory_energy(est, model, robot).total,
            findings=[f.message for f in findings(est, robot, check_stored_torque=False)]))
    return RapidPlan(
        indices=idx,
        times=t[idx],
        ramp_segments=follows,
        v_tcp=np.array(v_tcp),
        v_ori=np.array(v_ori),
        time_tol=time_tol,
        path_tol=path_tol,
        max_time_dev=max_t,
        max_path_dev=max_p,
        zone=zone,
        energy_plan=trajectory_energy(traj, model, robot).total,
        estimates=tuple(estimates),
        tolerances_met=met,
    )
