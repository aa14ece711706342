"""Independent re-check of an exported trajectory against the robot's limits.

Every export (CSV, ROS YAML, RAPID) runs this check on the samples it is about to write,
and writes nothing when it fails. The check shares no code with the planners or with
:mod:`joulepath.timelaw.verify`: it looks only at the sampled trajectory and the robot,
and recomputes the joint torques from q, q̇, q̈ with Pinocchio's RNEA plus the robot's
friction model instead of trusting the stored torques.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from joulepath.errors import InvalidInput, LimitViolation
from joulepath.friction.at_rest import trajectory_friction
from joulepath.robot.limits import JointLimits
from joulepath.robot.robot import Robot
from joulepath.timelaw.path_box import PathBox
from joulepath.trajectory import Trajectory

#: Relative slack on velocity, acceleration and torque limits. Between the planner's
#: grid points the sampled trajectory is an interpolation, so a limit that the planner
#: met with equality may be exceeded by a fraction of a percent between them.
RTOL = 5e-3

#: Absolute slack on the position limits [rad].
POS_TOL = 1e-6

#: Stored torques may differ from the recomputed ones by this much [N·m] plus
#: :data:`TAU_RTOL` of the recomputed value before the stored column is called wrong.
TAU_ATOL = 1e-3
TAU_RTOL = 1e-4

#: A joint this slow [rad/s] is at rest for the stored-torque check: its Coulomb
#: friction is static there, anywhere between its values at ±QD_REST, which the state
#: does not decide. (At a stop the samples' q̇ is round-off, 1e-33 rad/s with ṡ =
#: 1e-17 m/s: its sign picked +F_c or −F_c depending on the CPU's rounding.) Far below
#: any controller's velocity resolution.
QD_REST = 1e-12

#: Stored velocities are compared with the positions' finite differences: Δq/Δt
#: against the mean q̇ of the two samples. A jump of q̈ inside a sample interval (the
#: time laws' acceleration is piecewise constant in s) makes them differ by up to
#: Δt·Δq̈/8 ≤ Δt·max|q̈|/4; the check allows twice that, plus position round-off
#: (:data:`Q_ROUNDOFF` / Δt). Accelerations are not compared this way: there the same
#: jump makes the difference Δq̈/2.
QD_SLACK = 2.0
Q_ROUNDOFF = 1e-9

#: Findings about the data rather than the limits.
DATA_QUANTITIES = ("stored torque", "stored velocity")


@dataclass(frozen=True)
class Finding:
    """One failed check.

    Attributes:
        quantity: ``"position"``, ``"velocity"``, ``"acceleration"``, ``"torque"``, ``"jerk"``,
            ``"stored torque"`` (the trajectory's τ disagrees with RNEA + friction) or
            ``"stored velocity"`` (its q̇ disagrees with the positions).
        joint: joint name.
        value: the worst value (SI units).
        limit: the limit (a (lower, upper) pair for positions; the recomputed torque for
            ``"stored torque"``).
        t: time of the worst sample [s].
        s: path coordinate there.
        message: one line for people.
    """

    quantity: str
    joint: str
    value: float
    limit: float | tuple[float, float]
    t: float
    s: float
    message: str


def _check_data(traj: Trajectory, robot: Robot) -> None:
    """Shapes, finiteness and time order; raises InvalidInput."""
    t = np.asarray(traj.t, dtype=float)
    m = t.shape[0] if t.ndim == 1 else -1
    if m < 2:
        raise InvalidInput("trajectory.t", "at least two sample times, shape (M,)",
                           f"shape {t.shape}")
    for name in ("s", "sd", "sdd"):
        a = np.asarray(getattr(traj, name))
        if a.shape != (m,):
            raise InvalidInput(f"trajectory.{name}", f"shape ({m},)", f"shape {a.shape}")
    for name in ("q", "qd", "qdd", "tau", "power"):
        a = np.asarray(getattr(traj, name))
        if a.shape != (m, robot.dof):
            raise InvalidInput(f"trajectory.{name}", f"shape ({m}, {robot.dof}) for "
                               f"robot '{robot.name}'", f"shape {a.shape}")
    for name in ("t", "s", "sd", "sdd", "q", "qd", "qdd", "tau", "power"):
        a = np.asarray(getattr(traj, name), dtype=float)
        if not np.all(np.isfinite(a)):
            raise InvalidInput(f"trajectory.{name}", "finite numbers", "NaN or inf")
    if t[0] < 0 or np.any(np.diff(t) <= 0):
        raise InvalidInput("trajectory.t", "non-negative, strictly increasing times",
                           "times that start below 0 or do not increase")


def recomputed_torque(traj: Trajectory, robot: Robot) -> np.ndarray:
    """Joint torques RNEA(q, q̇, q̈) + friction(q̇) at every sample, (M, dof) [N·m]."""
    tau = robot.rnea_many(traj.q, traj.qd, traj.qdd)  # Pinocchio's RNEA per sample
    # A joint that does not move along the path (q̇/ṡ ≈ 0) has no friction (friction.at_rest).
    return tau + trajectory_friction(robot, traj.qd, traj.qdd, traj.sd, traj.sdd)


def findings(traj: Trajectory, robot: Robot, *, limits: JointLimits | None = None,
             rtol: float = RTOL, check_stored_torque: bool = True,
             jerk: np.ndarray | None = None) -> list[Finding]:
    """Every limit the trajectory breaks, the worst sample of each (kind, joint).

    Args:
        traj: the sampled trajectory.
        robot: the robot it is meant for.
        limits: limits to check against; default the robot's.
        rtol: relative slack on velocity, acceleration, torque and jerk limits.
        check_stored_torque: also compare the stored τ with the recomputed one.
        jerk: the enforced joint jerk limits (dof,) [rad/s³], checked as the controller
            sees jerk: the change of the stored q̈ between two samples over their time
            step; None (the default) checks no jerk.

    Raises:
        InvalidInput: the trajectory is malformed (shapes, NaN, time order).
    """
    _check_data(traj, robot)
    lim = robot.limits if limits is None else limits
    names = robot.joint_names
    t, s = np.asarray(traj.t, dtype=float), np.asarray(traj.s, dtype=float)
    q = np.asarray(traj.q, dtype=float)
    out: list[Finding] = []

    def add(quantity: str, j: int, i: int, value: float, limit: float | tuple[float, float],
            text: str) -> None:
        out.append(Finding(quantity, names[j], float(value), limit, float(t[i]), float(s[i]),
                           f"{quantity} of '{names[j]}' {text} at t = {t[i]:.4g} s "
                           f"(s = {s[i]:.4g})"))

    for j in range(robot.dof):
        lo, hi = float(lim.q_min[j]), float(lim.q_max[j])
        below, above = lo - q[:, j], q[:, j] - hi
        excess = np.maximum(below, above)
        i = int(np.argmax(excess))
        if excess[i] > POS_TOL:
            add("position", j, i, q[i, j], (lo, hi),
                f"{np.degrees(q[i, j]):.4f}° outside [{np.degrees(lo):.4f}°, "
                f"{np.degrees(hi):.4f}°]")

    tau = recomputed_torque(traj, robot)
    checks = (("velocity", np.asarray(traj.qd, dtype=float), lim.qd_max, "rad/s"),
              ("acceleration", np.asarray(traj.qdd, dtype=float), lim.qdd_max, "rad/s²"),
              ("torque", tau, lim.tau_max, "N·m"))
    for quantity, values, limit, unit in checks:
        util = np.abs(values) / np.asarray(limit, dtype=float)
        for j in range(robot.dof):
            i = int(np.argmax(util[:, j]))
            if util[i, j] > 1.0 + rtol:
                add(quantity, j, i, values[i, j], float(limit[j]),
                    f"|{values[i, j]:.6g}| {unit} is {100 * util[i, j]:.2f} % of its limit "
                    f"{float(limit[j]):.6g} {unit}")

    qd = np.asarray(traj.qd, dtype=float)
    dt = np.diff(t)[:, None]
    if jerk is not None:
        out += _jerk_findings(traj, robot, jerk, rtol)
    qdd_peak = np.max(np.abs(np.asarray(traj.qdd, dtype=float)), axis=0)
    mismatch = np.abs(np.diff(q, axis=0) / dt - 0.5 * (qd[1:] + qd[:-1]))
    allowed = QD_SLACK * dt * qdd_peak / 4.0 + Q_ROUNDOFF / dt + 1e-9
    excess = mismatch - allowed
    for j in range(robot.dof):
        i = int(np.argmax(excess[:, j]))
        if excess[i, j] > 0:
            add("stored velocity", j, i, float(mismatch[i, j]), float(allowed[i, j]),
                f"differs from the positions' finite difference by {mismatch[i, j]:.4g} "
                f"(allowed {allowed[i, j]:.3g}) rad/s")

    if check_stored_torque:
        stored = np.asarray(traj.tau, dtype=float)
        err = np.abs(stored - tau) - (TAU_ATOL + TAU_RTOL * np.abs(tau))
        rest = np.abs(qd) <= QD_REST
        if np.any(rest):
            # static friction at rest: RNEA plus any value of the friction law between
            # q̇ = −QD_REST and +QD_REST
            rigid = tau - trajectory_friction(robot, traj.qd, traj.qdd, traj.sd, traj.sdd)
            f_up = robot.friction_torque(np.where(rest, QD_REST, qd))
            f_down = robot.friction_torque(np.where(rest, -QD_REST, qd))
            lo = rigid + np.minimum(f_up, f_down)
            hi = rigid + np.maximum(f_up, f_down)
            outside = np.maximum(np.maximum(lo - stored, stored - hi), 0.0)
            err = np.where(rest, outside - (TAU_ATOL + TAU_RTOL * np.abs(tau)), err)
        for j in range(robot.dof):
            i = int(np.argmax(err[:, j]))
            if err[i, j] > 0:
                add("stored torque", j, i, stored[i, j], float(tau[i, j]),
                    f"{stored[i, j]:.6g} N·m differs from RNEA + friction {tau[i, j]:.6g} N·m")
    return out


def jerk_findings(traj: Trajectory, robot: Robot, jerk: np.ndarray,
                  rtol: float = RTOL) -> list[Finding]:
    """The joint jerk limits on the samples alone: (q̈_{i+1} − q̈_i) / (t_{i+1} − t_i).

    What a controller sees as jerk (the stored accelerations' difference quotient over
    one sample step), against ``jerk`` (dof,) [rad/s³] with the relative slack ``rtol``;
    the worst sample per joint.

    Raises:
        InvalidInput: the trajectory is malformed (shapes, NaN, time order).
    """
    _check_data(traj, robot)
    return _jerk_findings(traj, robot, jerk, rtol)


def _jerk_findings(traj: Trajectory, robot: Robot, jerk: np.ndarray,
                   rtol: float) -> list[Finding]:
    t, s = np.asarray(traj.t, dtype=float), np.asarray(traj.s, dtype=float)
    j_lim = np.asarray(jerk, dtype=float)
    rate = np.diff(np.asarray(traj.qdd, dtype=float), axis=0) / np.diff(t)[:, None]
    util = np.abs(rate) / j_lim
    out = []
    for j in range(robot.dof):
        i = int(np.argmax(util[:, j]))
        if util[i, j] > 1.0 + rtol:
            name = robot.joint_names[j]
            out.append(Finding("jerk", name, float(rate[i, j]), float(j_lim[j]), float(t[i]),
                               float(s[i]),
                               f"jerk of '{name}' |{rate[i, j]:.6g}| rad/s³ is "
                               f"{100 * util[i, j]:.2f} % of its limit {float(j_lim[j]):.6g} "
                               f"rad/s³ at t = {t[i]:.4g} s (s = {s[i]:.4g})"))
    return out


def recheck(traj: Trajectory, robot: Robot, *, limits: JointLimits | None = None,
            rtol: float = RTOL, jerk: np.ndarray | None = None) -> list[str]:
    """Re-check a trajectory against the robot's limits, independently of its planner.

    Positions are compared with the joint ranges, q̇ and q̈ with their limits, and the
    torques are recomputed by RNEA + friction from q, q̇, q̈ (the stored τ is not trusted;
    a stored τ that disagrees with the recomputed one is reported too, and so are
    velocities that disagree with the positions' finite differences).

    Args:
        traj: the sampled trajectory.
        robot: the robot it is meant for.
        limits: limits to check against; default the robot's.
        rtol: relative slack on velocity, acceleration, torque and jerk limits
            (default :data:`RTOL`).
        jerk: the enforced joint jerk limits (dof,) [rad/s³] (see :func:`findings`);
            None checks no jerk.

    Returns:
        One line per violated (quantity, joint), the worst sample of each; empty when
        every limit holds.

    Raises:
        InvalidInput: the trajectory is malformed (shapes, NaN, time order).
    """
    return [f.message for f in findings(traj, robot, limits=limits, rtol=rtol, jerk=jerk)]


def require_within_limits(traj: Trajectory, robot: Robot, *, what: str = "trajectory",
                          limits: JointLimits | None = None,
                          jerk: np.ndarray | None = None) -> None:
    """Raise unless :func:`recheck` finds nothing.

    Args:
        traj: the sampled trajectory.
        robot: the robot.
        what: what is being checked, for the message (e.g. the export's file name).
        limits: limits to check against; default the robot's.
        jerk: the enforced joint jerk limits (dof,) [rad/s³]; None checks no jerk.

    Raises:
        InvalidInput: a malformed trajectory, or stored torques that disagree with the
            recomputed ones.
        LimitViolation: the worst violated limit; its ``violations`` attribute lists
            every finding.
    """
    found = findings(traj, robot, limits=limits, jerk=jerk)
    if not found:
        return
    messages = [f.message for f in found]
    limit_found = [f for f in found if f.quantity not in DATA_QUANTITIES]
    if not limit_found:
        raise InvalidInput(f"{what}: trajectory", "velocities consistent with the positions "
                           "and torques equal to RNEA + friction of q, q̇, q̈",
                           "; ".join(messages))
    first = limit_found[0]
    err = LimitViolation(first.joint, first.quantity, first.value, first.limit, s=first.s)
    err.args = (f"{what}: {err}; re-check found: " + "; ".join(messages),)
    err.violations = messages  # type: ignore[attr-defined]
    raise err


def path_box_findings(traj: Trajectory, box: PathBox, s_grid: np.ndarray, *,
                      rtol: float = RTOL) -> list[Finding]:
    """The process band and the Cartesian limits on the samples alone.

    TCP speed ṡ against the band (its floor relaxed over the ramps at the stops) and
    v_tcp, the orientation speed |ω'(s)| ṡ against v_ori and the tangential acceleration
    |s̈| against A, from the sampled ``s``, ``sd``, ``sdd`` (no planner code). Between
    two grid points the looser of their band limits holds; |ω'| is interpolated.

    Args:
        traj: the sampled trajectory.
        box: the problem's path box.
        s_grid: the grid its per-node bounds live on, (N,) [m].
        rtol: relative slack.

    Returns:
        One finding per broken limit (the worst sample), joint ``"TCP"``.
    """
    t = np.asarray(traj.t, dtype=float)
    s = np.asarray(traj.s, dtype=float)
    sd = np.abs(np.asarray(traj.sd, dtype=float))
    sdd = np.abs(np.asarray(traj.sdd, dtype=float))
    grid = np.asarray(s_grid, dtype=float)
    k = np.clip(np.searchsorted(grid, s, side="right") - 1, 0, grid.shape[0] - 2)
    out: list[Finding] = []
    rows: list[tuple[str, np.ndarray, np.ndarray, str]] = []
    if box.has_band:
        lo = np.sqrt(np.maximum(box.b_lo, 0.0))
        lo_s = np.minimum(lo[k], lo[k + 1])
        hi_s = np.maximum(box.band_max[k], box.band_max[k + 1])
        rows.append(("process speed band (minimum)", lo_s * (1 - rtol) - sd, lo_s, "m/s"))
        rows.append(("process speed band (maximum)", sd - hi_s * (1 + rtol), hi_s, "m/s"))
    if box.tcp_speed is not None:
        rows.append(("TCP speed", sd - box.tcp_speed * (1 + rtol),
                     np.full(sd.shape, box.tcp_speed), "m/s"))
    if box.orientation_speed is not None and box.omega_rate.size == grid.shape[0]:
        w = np.interp(s, grid, box.omega_rate) * sd
        rows.append(("orientation speed", w - box.orientation_speed * (1 + rtol),
                     np.full(sd.shape, box.orientation_speed), "rad/s"))
    if np.isfinite(box.a_max):
        rows.append(("TCP acceleration", sdd - box.a_max * (1 + rtol),
                     np.full(sd.shape, box.a_max), "m/s²"))
    for quantity, excess, limit, unit in rows:
        if not excess.size or float(np.max(excess)) <= 0:
            continue
        i = int(np.argmax(excess))
        value = float(sdd[i] if "acceleration" in quantity else sd[i])
        out.append(Finding(quantity, "TCP", value, float(limit[i]), float(t[i]), float(s[i]),
                           f"{quantity}: {value:.4g} against {float(limit[i]):.4g} {unit} at "
                           f"t = {t[i]:.4g} s (s = {s[i]:.4g} m)"))
    return out
