"""Independent re-check of a time law against every limit.

This code shares nothing with the solvers' constraint formulations: it recomputes joint
velocities, accelerations and torques with Pinocchio's RNEA — at every grid point (with
the acceleration of both adjacent intervals) and on the trajectory sampled at the
controller rate — and compares them with the limits.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from joulepath.dynamics.rnea_batch import rnea_batch
from joulepath.errors import ResourceLimit
from joulepath.friction.at_rest import path_friction
from joulepath.profile import Profile
from joulepath.timelaw.problem import Problem
from joulepath.trajectory import sample_trajectory

#: Relative slack on limits at the grid points (solver tolerance).
NODE_TOL = 1e-6
#: Relative slack between grid points: the trajectory there is an interpolation of the
#: grid solution, and the limits hold exactly only where the solver enforced them.
SAMPLE_TOL = 5e-3


@dataclass(frozen=True)
class Verification:
    """Outcome of the independent limit check.

    Attributes:
        passed: no limit violated beyond the tolerances.
        violations: one line per violated limit (the worst place).
        utilisation: peak |value| / limit per kind ("velocity", "acceleration", "torque",
            and "jerk" when limited), each (dof,), over grid points and samples.
        path: the path box's outcome (see :func:`path_box_check`): ``band_holds``
            (1.0/0.0), ``band_violation`` (worst distance outside the band [m/s]) and the
            peak utilisation of ``tcp_speed``, ``tcp_acceleration``,
            ``orientation_speed`` where limited.
    """

    passed: bool
    violations: list[str] = field(default_factory=list)
    utilisation: dict[str, np.ndarray] = field(default_factory=dict)
    #: The path box's limits (:func:`path_box_check`), empty without a path box.
    path: dict[str, float] = field(default_factory=dict)


def verify(problem: Problem, profile: Profile) -> Verification:
    """Check a profile against the problem's limits, boundary and cycle time."""
    robot = problem.robot
    lim = problem.joint_limits
    jp = problem.path
    names = robot.joint_names
    bad: list[str] = []
    util: dict[str, np.ndarray] = {}

    # Grid points, both one-sided accelerations, torques by full RNEA + friction.
    sd = np.sqrt(profile.b)
    qd = jp.dq * sd[:, None]
    node_qdd, node_tau = [], []
    for a in (profile.a_nodes("right"), profile.a_nodes("left")):
        qdd = jp.dq * a[:, None] + jp.ddq * profile.b[:, None]
        node_qdd.append(qdd)
        node_tau.append(rnea_batch(robot.model, jp.q, qd, qdd))
    # Friction as the drive sees it when moving (one-sided at rest: direction of q';
    # none for a joint that does not move along the path: friction.at_rest).
    tau_f = path_friction(robot, jp.dq, jp.ddq, sd)
    try:
        traj = sample_trajectory(problem.dynamics, profile)
    except ResourceLimit as e:  # a profile no controller would run: not verified
        return Verification(False, [f"not verified at the controller rate: {e}"])
    checks = {
        "velocity": (np.abs(qd), np.abs(traj.qd), problem.velocity_bounds()),
        "acceleration": (np.abs(node_qdd).max(axis=0), np.abs(traj.qdd), lim.qdd_max),
        "torque": (np.abs(np.array(node_tau) + tau_f).max(axis=0), np.abs(traj.tau),
                   lim.tau_max),
    }
    if problem.jerk_max is not None and traj.t.shape[0] > 3:
        jerk = np.abs(np.diff(traj.qdd, axis=0) / np.diff(traj.t)[:, None])
        checks["jerk"] = (np.zeros((1, robot.dof)), jerk, problem.jerk_max)
    for kind, (at_nodes, at_samples, limit) in checks.items():
        u_nodes = (at_nodes / limit).max(axis=0)
        u_samples = (at_samples / limit).max(axis=0)
        util[kind] = np.maximum(u_nodes, u_samples)
        for j in range(robot.dof):
            if u_nodes[j] > 1 + NODE_TOL:
                k = int(np.argmax(at_nodes[:, j]))
                bad.append(f"{kind} of '{names[j]}' at {100 * u_nodes[j]:.2f} % of its limit "
                           f"at s = {profile.s[k]:.4g} m")
            elif u_samples[j] > 1 + SAMPLE_TOL:
                i = int(np.argmax(at_samples[:, j]))
                bad.append(f"{kind} of '{names[j]}' at {100 * u_samples[j]:.2f} % of its limit "
                           f"at t = {traj.t[min(i, traj.t.shape[0] - 1)]:.4g} s")
    out = (traj.q < lim.q_min - 1e-9) | (traj.q > lim.q_max + 1e-9)
    if out.any():
        j = int(np.argmax(out.any(axis=0)))
        bad.append(f"position of '{names[j]}' leaves its range")

    # Boundary, minimum speed, cycle time.
    scale = max(float(profile.b.max()), 1e-12)
    if problem.boundary == "rest":
        if profile.b[0] > 1e-9 * scale or profile.b[-1] > 1e-9 * scale:
            bad.append("boundary 'rest': path speed not zero at both ends")
        inner = profile.b[1:-1]
    else:
        if abs(profile.b[0] - profile.b[-1]) > 1e-6 * scale:
            bad.append("boundary 'cyclic': path speed differs at the two ends")
        a = profile.a
        if abs(a[0] - a[-1]) > max(1e-4 * float(np.abs(a).max()), 1e-7):
            bad.append("boundary 'cyclic': path acceleration differs at the two ends")
        inner = profile.b
    # 1e-5 relative: IPOPT relaxes bounds by ~1e-8 absolute, far below any controller's
    # speed resolution.
    if problem.min_speed > 0 and np.sqrt(inner.min()) < problem.min_speed * (1 - 1e-5):
        bad.append(f"path speed {np.sqrt(inner.min()):.4g} m/s below δ = "
                   f"{problem.min_speed:.4g} m/s inside the path")
    path: dict[str, float] = {}
    if problem.path_box is not None:
        more, path = path_box_check(problem, profile, traj.s, traj.sd, traj.sdd, traj.t)
        bad += more
    ct = problem.cycle_time
    if ct.value is not None:
        t = profile.cycle_time
        if ct.kind == "fixed" and abs(t - ct.value) > 1e-6 * ct.value:
            bad.append(f"cycle time {t:.6g} s, required {ct.value:.6g} s")
        if ct.kind == "max" and t > ct.value * (1 + 1e-6):
            bad.append(f"cycle time {t:.6g} s above the bound {ct.value:.6g} s")
    return Verification(not bad, bad, util, path)


def path_box_check(problem: Problem, profile: Profile, s: np.ndarray, sd: np.ndarray,
                   sdd: np.ndarray, t: np.ndarray) -> tuple[list[str], dict[str, float]]:
    """The process band and the Cartesian limits at the nodes and at samples.

    Recomputed from the profile and the samples alone (TCP speed ṡ, tangential
    acceleration s̈, orientation speed |ω'(s)| ṡ): at the nodes with the solver's
    tolerance, at the samples (between nodes, where the limits hold exactly only where
    the solvers enforce them) with :data:`SAMPLE_TOL`. Between two nodes the band is
    the looser of theirs (a band that changes between two nodes is resolved by the grid);
    |ω'(s)| there is interpolated linearly.

    Args:
        problem: the problem (its ``path_box`` must be set).
        profile: the profile on the problem's grid.
        s: sampled arc lengths (K,) [m].
        sd: ṡ at the samples (K,) [m/s].
        sdd: s̈ at the samples (K,) [m/s²].
        t: the sample times (K,) [s].

    Returns:
        (violations, outcome) with outcome as :attr:`Verification.path`.
    """
    box = problem.path_box
    assert box is not None
    bad: list[str] = []
    out: dict[str, float] = {}
    grid = profile.s
    n = grid.shape[0]
    k = np.clip(np.searchsorted(grid, s, side="right") - 1, 0, n - 2)
    v_node = np.sqrt(np.maximum(profile.b, 0.0))
    sd = np.abs(sd)

    def looser(x: np.ndarray, fn: object) -> np.ndarray:
        return np.asarray(fn(x[k], x[k + 1]))  # type: ignore[operator]

    def place(node: int | None, sample: int | None) -> str:
        if node is not None:
            return f"s = {grid[node]:.4g} m"
        assert sample is not None
        return f"t = {t[sample]:.4g} s (s = {s[sample]:.4g} m)"

    if box.has_band:
        lo_node = np.sqrt(np.maximum(box.b_lo, 0.0))
        hi_node = np.asarray(box.band_max, dtype=float)
        lo_s, hi_s = looser(lo_node, np.minimum), looser(hi_node, np.maximum)
        under_n = lo_node * (1 - NODE_TOL) - v_node
        over_n = v_node - hi_node * (1 + NODE_TOL)
        under_s = lo_s * (1 - SAMPLE_TOL) - sd
        over_s = sd - hi_s * (1 + SAMPLE_TOL)
        worst = max(0.0, float((lo_node - v_node).max()), float((v_node - hi_node).max()),
                    float((lo_s - sd).max()), float((sd - hi_s).max()))
        holds = True
        for arr, node, what in ((under_n, True, "below"), (over_n, True, "above"),
                                (under_s, False, "below"), (over_s, False, "above")):
            if (arr > 0).any():
                i = int(np.argmax(arr))
                v = v_node[i] if node else sd[i]
                bad.append(f"TCP speed {v:.4g} m/s {what} the process speed band at "
                           f"{place(i if node else None, None if node else i)}")
                holds = False
                break
        out["band_holds"] = 1.0 if holds else 0.0
        out["band_violation"] = worst
    checks: list[tuple[str, np.ndarray, np.ndarray, float, str]] = []
    if box.tcp_speed is not None:
        checks.append(("tcp_speed", v_node, sd, box.tcp_speed, "m/s"))
    if box.orientation_speed is not None and box.omega_rate.size == n:
        w_s = np.interp(s, grid, box.omega_rate)  # |ω'| is smooth: interpolated
        checks.append(("orientation_speed", box.omega_rate * v_node, w_s * sd,
                       box.orientation_speed, "rad/s"))
    if np.isfinite(box.a_max):
        checks.append(("tcp_acceleration", np.abs(profile.a), np.abs(sdd), box.a_max, "m/s²"))
    for kind, at_nodes, at_samples, limit, unit in checks:
        u_n = float(at_nodes.max(initial=0.0)) / limit
        u_s = float(at_samples.max(initial=0.0)) / limit
        out[kind] = max(u_n, u_s)
        label = kind.replace("_", " ")
        if u_n > 1 + NODE_TOL:
            i = int(np.argmax(at_nodes))
            bad.append(f"{label} {at_nodes[i]:.4g} {unit} at {100 * u_n:.2f} % of its limit "
                       f"{limit:.4g} {unit} at {place(i, None)}")
        elif u_s > 1 + SAMPLE_TOL:
            i = int(np.argmax(at_samples))
            bad.append(f"{label} {at_samples[i]:.4g} {unit} at {100 * u_s:.2f} % of its "
                       f"limit {limit:.4g} {unit} at {place(None, i)}")
    return bad, out
