"""The joint path q(s) with exact derivatives q'(s) and q''(s) on a grid."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from scipy.interpolate import CubicSpline

from joulepath._hermite import quintic_hermite, quintic_hermite_inside
from joulepath._validation import check_array
from joulepath.errors import (
    InvalidInput,
    JoulepathError,
    LimitViolation,
    SingularityError,
    UnreachablePoint,
)
from joulepath.friction.at_rest import resting_joints
from joulepath.kinematics.analytic_ik import wrap_angle
from joulepath.kinematics.numeric_ik import task_error
from joulepath.path.grading import check_grading, graded_grid

if TYPE_CHECKING:
    from joulepath.kinematics.analytic_ik import Configuration
    from joulepath.path import CartesianPath
    from joulepath.robot.robot import Robot


def grid_with_breakpoints(s: np.ndarray, breakpoints: np.ndarray,
                          width: float = 0.01) -> np.ndarray:
    """A grid with a pair of close nodes around every interior breakpoint, (N + 2K,).

    Where p'' jumps (a blend arc meeting a line), q'' jumps too. Every grid quantity is
    one value per node, so a node on the jump would hand the wrong one-sided q'' to one
    of its intervals. Instead the jump is bracketed by two nodes ``width`` grid spacings
    apart (uniform nodes closer than that are dropped): each sees its own side's q'',
    and the short interval between them carries the jump.

    Args:
        s: uniform grid, (N,) [m].
        breakpoints: arc lengths where p'' or the orientation may jump [m].
        width: half the bracket, as a fraction of the grid spacing.
    """
    s = np.asarray(s, dtype=float)
    h = float(np.diff(s).min())
    eps = width * h
    inner = [float(b) for b in np.asarray(breakpoints, dtype=float)
             if s[0] + 2 * eps < b < s[-1] - 2 * eps]
    if not inner:
        return s
    keep = np.ones(s.shape[0], dtype=bool)
    for b in inner:
        keep &= np.abs(s - b) > 2 * eps
    keep[[0, -1]] = True
    extra = [x for b in inner for x in (b - eps, b + eps)]
    return np.unique(np.concatenate([s[keep], extra]))


@dataclass(frozen=True)
class SingularityLimits:
    """When a pose counts as too close to a singularity along a path.

    Attributes:
        min_manipulability: Yoshikawa measure sqrt(det(J Jᵀ)) of the task Jacobian below
            which the path is refused (units of J's product: m³ for 3-D position tasks).
        max_condition: condition number of the task Jacobian above which it is refused.
    """

    min_manipulability: float = 1e-4
    max_condition: float = 1e4


@dataclass(frozen=True, eq=False)
class JointPath:
    """A path in joint space, sampled on a grid of the path coordinate s.

    Attributes:
        s: path coordinate, strictly increasing, (N,) [m] for Cartesian paths.
        q: joint angles, (N, dof) [rad].
        dq: q'(s) = dq/ds, (N, dof) [rad/m].
        ddq: q''(s) = d²q/ds², (N, dof) [rad/m²].
        cartesian: the Cartesian path it was made from, if any.
        grading: α of the grid it was sampled on (:mod:`joulepath.path.grading`; 0:
            uniform, or not made by a constructor of this class).

    A joint whose whole motion stays below the resolution
    (:func:`joulepath.friction.at_rest.resting_joints`) is held at the middle of its
    range, with dq and ddq 0.
    """

    s: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    cartesian: CartesianPath | None = field(default=None, repr=False)
    grading: float = field(default=0.0, repr=False)

    def __post_init__(self) -> None:
        s = check_array(self.s, "s", (None,))
        if s.shape[0] < 2 or (np.diff(s) <= 0).any():
            raise InvalidInput("s", "at least two strictly increasing values", f"{s.shape[0]} "
                               "values, not strictly increasing" if s.shape[0] >= 2 else
                               f"{s.shape[0]} value(s)")
        n = s.shape[0]
        q = check_array(self.q, "q", (n, None))
        dof = q.shape[1]
        dq = check_array(self.dq, "dq", (n, dof))
        ddq = check_array(self.ddq, "ddq", (n, dof))
        # A joint whose motion along the path is below the resolution (friction.at_rest)
        # does not move: it is held at the middle of its range, q' = q'' = 0 exactly, so
        # no consumer (the interpolant between the nodes included) charges it friction
        # from the sign of rounding noise. The TCP moves by less than that range times
        # the joint's lever arm (1.5e-6 rad: ~0.15 µm on a 0.1 m wrist).
        rest = resting_joints(q)
        if rest.any():
            q, dq, ddq = q.copy(), dq.copy(), ddq.copy()
            q[:, rest] = 0.5 * (q[:, rest].min(axis=0) + q[:, rest].max(axis=0))
            dq[:, rest] = 0.0
            ddq[:, rest] = 0.0
        for name, arr in (("s", s), ("q", q), ("dq", dq), ("ddq", ddq)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def n(self) -> int:
        """Number of grid points N."""
        return int(self.s.shape[0])

    @property
    def dof(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])

    @property
    def length(self) -> float:
        """Length of the path coordinate range s[-1] − s[0]."""
        return float(self.s[-1] - self.s[0])

    def interpolate(self, s: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q', q'' between grid points (C² quintic Hermite through the exact nodes).

        Args:
            s: query points in [s[0], s[-1]], (M,).

        Returns:
            q, q', q'' at s, each (M, dof).
        """
        sq = check_array(np.atleast_1d(s), "s", (None,))
        if (sq < self.s[0] - 1e-9).any() or (sq > self.s[-1] + 1e-9).any():
            raise InvalidInput("s", f"values in [{self.s[0]:.6g}, {self.s[-1]:.6g}]",
                               f"range [{sq.min():.6g}, {sq.max():.6g}]")
        sq = np.clip(sq, self.s[0], self.s[-1])
        return quintic_hermite(self.s, self.q, self.dq, self.ddq, sq)

    def inside(self, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """q', q'' inside every interval, at s_k + σ Δs_k (the interpolant of :meth:`interpolate`).

        Args:
            sigma: fractions of the interval, (M,) for every interval or (N − 1, M).

        Returns:
            q', q'', each (N − 1, M, dof).
        """
        ds = np.diff(self.s)
        sig = np.asarray(sigma, dtype=float)
        if sig.ndim == 1 and ((sig >= 0.0) & (sig < 1.0)).all():
            # the same fractions everywhere: one basis table for all intervals
            return quintic_hermite_inside(self.s, self.q, self.dq, self.ddq, sig)
        sg = np.broadcast_to(sigma, (ds.shape[0], np.shape(sigma)[-1]))
        _, dq, ddq = self.interpolate((self.s[:-1, None] + sg * ds[:, None]).ravel())
        shape = (*sg.shape, self.dof)
        return dq.reshape(shape), ddq.reshape(shape)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_waypoints(cls, q_waypoints: Any, n: int = 200, *,
                       grading: float = 0.0) -> JointPath:
        """A joint-space path through waypoints (like MoveAbsJ with zone blending).

        The path coordinate is the cumulative joint-space chord length [rad]; q(s) is a
        C² cubic spline through the waypoints (not-a-knot; natural for two or three),
        sampled on n points, with its exact derivatives.

        Args:
            q_waypoints: (K, dof) [rad], K ≥ 2, consecutive waypoints distinct.
            n: number of grid points.
            grading: α in [0, 1): nodes graded towards both ends
                (:func:`joulepath.path.grading.graded_grid`); 0 (default) is uniform.
        """
        w = check_array(q_waypoints, "q_waypoints", (None, None))
        if w.shape[0] < 2:
            raise InvalidInput("q_waypoints", "at least two waypoints", f"{w.shape[0]}")
        chord = np.linalg.norm(np.diff(w, axis=0), axis=1)
        if (chord <= 1e-12).any():
            k = int(np.argmax(chord <= 1e-12))
            raise InvalidInput("q_waypoints", "distinct consecutive waypoints",
                               f"waypoints {k} and {k + 1} equal")
        u = np.concatenate([[0.0], np.cumsum(chord)])
        s = np.linspace(0.0, u[-1], int(n)) if check_grading(grading) == 0.0 else \
            graded_grid(float(u[-1]), int(n), grading)
        if w.shape[0] == 3:
            # an air move's shape candidate (one knot): priced hundreds of times per
            # program, where SciPy's spline set-up took most of a candidate's path
            return cls(s, *_natural_spline3(u, w, s), grading=float(grading))
        bc: Any = "not-a-knot" if w.shape[0] > 3 else "natural"
        spline = CubicSpline(u, w, axis=0, bc_type=bc)
        return cls(s, spline(s), spline(s, 1), spline(s, 2), grading=float(grading))

    @classmethod
    def from_cartesian(
        cls,
        robot: Robot,
        path: CartesianPath,
        n: int = 1000,
        q_seed: Any = None,
        *,
        configuration: Configuration | None = None,
        singularity: SingularityLimits | None = None,
        max_joint_step: float = 0.2,
        method: Literal["batch", "pointwise"] = "batch",
        grading: float = 0.0,
        bracket: float = 0.01,
    ) -> JointPath:
        """Joint path that makes the TCP follow a Cartesian path.

        IK is solved on ``n`` equally spaced arc lengths (plus a close pair of points
        around every place where the path's curvature jumps, see
        :func:`grid_with_breakpoints`), each point seeded by a
        second-order prediction from the previous one so that the robot stays on one
        IK branch; the derivatives are exact, q' = J⁻¹ x' and q'' = J⁻¹ (x'' − J̇ q'),
        with x = (p, orientation) for 6-D tasks and x = p for position-only robots.

        With ``method="batch"`` (default) a robot with a vectorised closed form solves
        every grid point at once: it follows the first point's branch, takes the 2π
        alias of each joint continuing the previous point's, evaluates J and J̇ q' for
        the whole grid in numpy, and then checks that the point-by-point tracker would
        have chosen exactly the same solution everywhere (nearest to the prediction,
        inside the limits, no jump, no singularity). From the first point where that
        check fails (or the closed form takes a special case) it continues point by
        point, so errors and results equal ``method="pointwise"``'s (the reference,
        one IK call per point; numerical IK for arms without a closed form, each point
        started from the prediction of the previous solution).

        Args:
            robot: the robot (its TCP follows the path).
            path: the Cartesian path.
            n: number of grid points.
            q_seed: joint angles (dof,) near which to start (picks the IK branch);
                default the calibration pose.
            configuration: arm configuration of the first point (front/back, elbow
                up/down, wrist flip); the path then stays on that branch.
            singularity: thresholds for refusing near-singular poses.
            max_joint_step: largest joint change between neighbours beyond its
                prediction [rad] before the path is refused as a branch switch.
            method: ``"batch"`` or ``"pointwise"`` (see above).
            grading: α in [0, 1): the ``n`` arc lengths graded towards both ends,
                s = L (u − α sin(2πu)/(2π)) (:mod:`joulepath.path.grading`; for rest ends
                under jerk limits); 0 (default) is uniform.
            bracket: half-width of the node pair around each breakpoint, as a fraction
                of the grid spacing (:func:`grid_with_breakpoints`' ``width``).

        Raises:
            UnreachablePoint: a point of the path is outside the workspace.
            LimitViolation: the path drives a joint out of its range.
            SingularityError: the path comes too close to a singularity.
        """
        if int(n) < 2:
            raise InvalidInput("n", "at least 2 grid points", repr(n))
        if method not in ("batch", "pointwise"):
            raise InvalidInput("method", "'batch' or 'pointwise'", repr(method))
        sing = singularity or SingularityLimits()
        base = path.grid(int(n)) if check_grading(grading) == 0.0 else \
            graded_grid(path.length, int(n), grading)
        s = grid_with_breakpoints(base, path.breakpoints, width=bracket)
        p, p1, p2 = path.position(s), path.d1(s), path.d2(s)
        if robot.position_only:
            targets = p
            x1, x2 = p1, p2
        else:
            targets = np.zeros((s.shape[0], 4, 4))
            targets[:, :3, :3] = path.rotation(s)
            targets[:, :3, 3] = p
            targets[:, 3, 3] = 1.0
            x1 = np.hstack([p1, path.omega(s)])
            x2 = np.hstack([p2, path.omega_d(s)])
        dof = robot.dof
        if dof < robot.task_dim:
            raise InvalidInput("robot", f"at least {robot.task_dim} joints to follow a path "
                               "in position and orientation, or a position-only task "
                               "(scenario robot: {position_only: true})",
                               f"{dof} joints ({', '.join(robot.joint_names)})")
        seed = robot.q_home if q_seed is None else check_array(q_seed, "q_seed", (dof,))
        track = _Tracker(robot, s, targets, p, x1, x2, sing, max_joint_step)
        if dof > robot.task_dim:  # redundant: a null-space resolution along the path
            track.redundant(seed)
            return cls(s, track.q, track.dq, track.ddq, cartesian=path, grading=grading)
        track.pointwise(0, seed, configuration, stop=1)
        start = track.batch() if method == "batch" else 1
        track.pointwise(start, seed, None)
        return cls(s, track.q, track.dq, track.ddq, cartesian=path, grading=grading)

    @staticmethod
    def _check_singularity(j: np.ndarray, s: float, sing: SingularityLimits) -> None:
        sv = np.linalg.svd(j, compute_uv=False)
        manip = float(np.prod(sv))
        if manip < sing.min_manipulability:
            raise SingularityError(s, "manipulability", manip, sing.min_manipulability)
        cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")
        if cond > sing.max_condition:
            raise SingularityError(s, "condition number", cond, sing.max_condition)

    @staticmethod
    def _explain_jump(robot: Robot, pred: np.ndarray, qk: np.ndarray, s: float,
                      step: float) -> None:
        lo, hi = robot.limits.q_min, robot.limits.q_max
        out = (pred < lo) | (pred > hi)
        if out.any():
            j = int(np.argmax(out))
            raise LimitViolation(robot.joint_names[j], "position", float(pred[j]),
                                 (float(lo[j]), float(hi[j])), s)
        j = int(np.argmax(np.abs(qk - pred)))
        raise JoulepathError(
            f"IK branch switch at s = {s:.6g} m: joint '{robot.joint_names[j]}' would jump by "
            f"{abs(qk[j] - pred[j]):.3g} rad (> {step:.3g} rad) between grid points; the path "
            "passes through or near a singularity, or needs more grid points"
        )


class _Tracker:
    """The IK tracking of :meth:`JointPath.from_cartesian`, point by point or in a batch.

    Attributes:
        q, dq, ddq: the joint path being filled, (N, dof).
        det: det J at each filled point, (N,).
    """

    def __init__(self, robot: Robot, s: np.ndarray, targets: np.ndarray, p: np.ndarray,
                 x1: np.ndarray, x2: np.ndarray, sing: SingularityLimits, step: float):
        self.robot, self.s, self.targets, self.p = robot, s, targets, p
        self.x1, self.x2, self.sing, self.step = x1, x2, sing, step
        n, dof = s.shape[0], robot.dof
        self.q = np.zeros((n, dof))
        self.dq = np.zeros((n, dof))
        self.ddq = np.zeros((n, dof))
        self.det = np.zeros(n)

    def pointwise(self, start: int, seed: np.ndarray, configuration: Configuration | None,
                  stop: int | None = None) -> None:
        """Track points start..stop−1, one IK call each, from the state at start − 1."""
        robot, s, q, dq, ddq = self.robot, self.s, self.q, self.dq, self.ddq
        for k in range(start, s.shape[0] if stop is None else stop):
            if k == 0:
                pred = seed
            else:
                h = s[k] - s[k - 1]
                pred = q[k - 1] + dq[k - 1] * h + 0.5 * ddq[k - 1] * h * h
            try:
                qk = robot.ik(self.targets[k], seed=pred, configuration=configuration
                              if k == 0 else None)
            except UnreachablePoint as e:
                raise UnreachablePoint(self.p[k], e.reason, s=float(s[k])) from e
            if k > 0 and np.abs(qk - pred).max() > self.step:
                JointPath._explain_jump(robot, pred, qk, float(s[k]), self.step)
            j = robot.task_jacobian(qk)
            JointPath._check_singularity(j, float(s[k]), self.sing)
            det = float(np.linalg.det(j))
            if k > 0 and det * self.det[k - 1] < 0:
                # det J changed sign between two grid points: the path crosses a
                # singularity there even if neither point is close to it.
                raise SingularityError(float(0.5 * (s[k - 1] + s[k])), "sign change of det J",
                                       0.0, self.sing.min_manipulability)
            self.det[k] = det
            q[k] = qk
            dq[k] = np.linalg.solve(j, self.x1[k])
            ddq[k] = np.linalg.solve(j, self.x2[k] - robot.task_drift(qk, dq[k]))

    def redundant(self, seed: np.ndarray) -> None:
        r"""Track a redundant arm (dof > task dim) by a posture optimum at every point.

        Each point's q is the configuration nearest the middle of the joint ranges that
        puts the TCP on the path: q(s) minimises h(q) = ½ Σ_j ((q_j − q̄_j) / r_j)² subject
        to FK(q) = x(s) (a local optimum, followed from the first point's IK at the seed
        by warm-started Newton steps). Its optimality condition is φ(q) = Nᵀ ∇h = 0, N a
        basis of the null space of the task Jacobian J, so q(s) depends on the pose
        alone: continuous, and the same at the two ends of a closed path (a cyclic
        motion repeats). Differentiating FK(q) = x and φ(q) = 0 along s gives the square
        systems [J; G] q' = [x'; 0] and [J; G] q'' = [x'' − J̇ q'; −D²φ[q', q']],
        G = ∂φ/∂q and D²φ by central differences (relative error ~1e-9). The null space
        is a lever for energy too (see the module's redundancy note); here it is fixed by
        the posture rule.

        Raises:
            UnreachablePoint: no configuration on the path (from the seed, or tracking).
            LimitViolation: the path drives a joint out of its range.
            SingularityError: the task Jacobian, or the posture condition, is singular.
        """
        robot, s, q, dq, ddq = self.robot, self.s, self.q, self.dq, self.ddq
        lim = robot.limits
        mid = 0.5 * (lim.q_min + lim.q_max)
        width = lim.q_max - lim.q_min
        rng2 = np.where(np.isfinite(width), width, 2.0 * np.pi) ** 2
        ref: list[np.ndarray] = []

        def basis(qk: np.ndarray) -> np.ndarray:
            """Null-space basis of J at qk, (dof, r), aligned with the last one used."""
            _, _, vt = np.linalg.svd(robot.task_jacobian(qk))
            nb = vt[robot.task_dim:].T
            if ref:
                u, _, wt = np.linalg.svd(nb.T @ ref[0])
                nb = nb @ (u @ wt)
            return np.asarray(nb)

        def phi(qk: np.ndarray) -> np.ndarray:
            return np.asarray(basis(qk).T @ ((qk - mid) / rng2))

        def grad(qk: np.ndarray) -> np.ndarray:
            h = 1e-6
            eye = np.eye(qk.shape[0])
            return np.column_stack([(phi(qk + h * e) - phi(qk - h * e)) / (2 * h)
                                    for e in eye])

        def optimum(k: int, start: np.ndarray) -> np.ndarray:
            qk = start.copy()
            for _ in range(50):
                ref[:] = [basis(qk)]
                e = task_error(robot, qk, self.targets[k])
                f = phi(qk)
                if np.linalg.norm(e) < 1e-12 and np.linalg.norm(f) < 1e-12:
                    return qk
                a = np.vstack([robot.task_jacobian(qk), grad(qk)])
                step = np.linalg.lstsq(a, np.concatenate([e, -f]), rcond=None)[0]
                qk = qk + step
            if np.linalg.norm(task_error(robot, qk, self.targets[k])) < 1e-9:
                return qk
            raise UnreachablePoint(self.p[k], "no posture optimum on the path near the "
                                   "previous point (redundant arm)", s=float(s[k]))

        try:
            first = robot.ik(self.targets[0], seed=seed)
        except UnreachablePoint as e:
            raise UnreachablePoint(self.p[0], e.reason, s=float(s[0])) from e
        for k in range(s.shape[0]):
            if k == 0:
                start = first
            else:
                hk = s[k] - s[k - 1]
                start = q[k - 1] + dq[k - 1] * hk + 0.5 * ddq[k - 1] * hk * hk
            qk = optimum(k, start)
            if k > 0 and np.abs(qk - start).max() > self.step:
                JointPath._explain_jump(robot, start, qk, float(s[k]), self.step)
            robot.check_position(qk, float(s[k]))
            jac = robot.task_jacobian(qk)
            JointPath._check_singularity(jac, float(s[k]), self.sing)
            ref[:] = [basis(qk)]
            a = np.vstack([jac, grad(qk)])
            cond = np.linalg.cond(a)
            if not cond <= self.sing.max_condition:
                raise SingularityError(float(s[k]), "condition number of the posture "
                                       "condition", float(cond), self.sing.max_condition)
            q[k] = qk
            dq[k] = np.linalg.solve(a, np.concatenate([self.x1[k], np.zeros(a.shape[0]
                                                                             - jac.shape[0])]))
            eps = 1e-4 / max(float(np.abs(dq[k]).max()), 1e-12)
            curv = (phi(qk + eps * dq[k]) - 2.0 * phi(qk) + phi(qk - eps * dq[k])) / eps**2
            ddq[k] = np.linalg.solve(a, np.concatenate(
                [self.x2[k] - robot.task_drift(qk, dq[k]), -curv]))

    def _regular(self, jac: np.ndarray, det: np.ndarray) -> np.ndarray:
        """:meth:`JointPath._check_singularity` passes, per Jacobian (N, d, d) -> (N,).

        The product of the singular values is |det J|, and ‖J‖_F ‖J⁻¹‖_F bounds the
        condition number from above; only Jacobians these do not decide get an SVD.
        """
        lo, hi = self.sing.min_manipulability, self.sing.max_condition
        manip = np.abs(det)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = np.linalg.inv(np.where(manip[:, None, None] > 0, jac, np.eye(jac.shape[1])))
        bound = np.linalg.norm(jac, axis=(1, 2)) * np.linalg.norm(inv, axis=(1, 2))
        sure = (manip > lo * (1.0 + 1e-6)) & (bound <= hi)
        ok = sure.copy()
        unsure = np.flatnonzero(~sure)
        if unsure.size:
            sv = np.linalg.svd(jac[unsure], compute_uv=False)
            cond = np.where(sv[:, -1] > 0, sv[:, 0] / np.where(sv[:, -1] > 0, sv[:, -1], 1.0),
                            np.inf)
            ok[unsure] = (np.prod(sv, axis=1) >= lo) & (cond <= hi)
        return ok

    def batch(self) -> int:
        """Fill points 1.. with the vectorised closed form; the first point not filled.

        Point 0 must be filled. Every filled point is the solution the point-by-point
        tracker would have chosen there (checked); at the first point where the check
        fails, the closed form is special, or no batch solver exists, filling stops.
        """
        robot = self.robot
        branches = robot.ik_branches(self.targets)
        if branches is None:
            return 1
        cand_all, regular_all = branches                       # (N, K, dof), (N,)
        two_pi = 2.0 * math.pi
        # The first point's branch: the candidate equal to it modulo 2π.
        with np.errstate(invalid="ignore"):
            gap = np.abs(wrap_angle(cand_all[0] - self.q[0])).max(axis=1)
        b = int(np.argmin(np.where(np.isnan(gap), np.inf, gap)))
        if not regular_all[0] or not gap[b] <= 1e-9:
            return 1
        cand, regular = cand_all[1:], regular_all[1:]
        qb = cand[:, b]
        bad = ~regular | np.isnan(qb).any(axis=1)
        m = int(np.argmax(bad)) if bad.any() else qb.shape[0]   # points 1..m usable
        if m == 0:
            return 1
        qb = qb[:m]
        # The alias of each joint continuing the previous point's (steps < π).
        steps = wrap_angle(np.diff(np.vstack([self.q[:1], qb]), axis=0))
        approx = self.q[0] + np.cumsum(steps, axis=0)
        qu = qb + two_pi * np.round((approx - qb) / two_pi)
        x1, x2 = self.x1[1:m + 1], self.x2[1:m + 1]
        try:
            jac, dq, drift = robot.task_jacobian_and_drift_batch(
                qu, lambda j: np.linalg.solve(j, x1[..., None])[..., 0])
            ddq = np.linalg.solve(jac, (x2 - drift)[..., None])[..., 0]
        except np.linalg.LinAlgError:
            return 1  # an exactly singular Jacobian: the pointwise tracker explains it
        # Replay the pointwise tracker's decisions on the batch result.
        q_prev = np.vstack([self.q[:1], qu[:-1]])
        dq_prev = np.vstack([self.dq[:1], dq[:-1]])
        ddq_prev = np.vstack([self.ddq[:1], ddq[:-1]])
        h = np.diff(self.s[:m + 1])[:, None]
        pred = q_prev + dq_prev * h + 0.5 * ddq_prev * h * h
        alias = robot.nearest_aliases(cand[:m], pred[:, None, :])      # (m, K, dof)
        dist = np.linalg.norm(alias - pred[:, None, :], axis=2)
        best = np.argmin(np.where(np.isnan(dist), np.inf, dist), axis=1)
        ok = (best == b) & (alias[:, b] == qu).all(axis=1)
        ok &= np.abs(qu - pred).max(axis=1) <= self.step
        det = np.linalg.det(jac)
        ok &= self._regular(jac, det)
        ok &= det * np.concatenate([self.det[:1], det[:-1]]) >= 0
        good = int(np.argmin(ok)) if not ok.all() else m
        self.q[1:good + 1] = qu[:good]
        self.dq[1:good + 1] = dq[:good]
        self.ddq[1:good + 1] = ddq[:good]
        self.det[1:good + 1] = det[:good]
        return good + 1


def _natural_spline3(u: np.ndarray, w: np.ndarray, s: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The natural cubic spline through three points and its two derivatives at s.

    SciPy's ``CubicSpline(u, w, bc_type="natural")`` in closed form: the second
    derivatives are 0 at both ends and M₁ = 3 (Δ₁ − Δ₀) / (h₀ + h₁) at the middle
    point (Δ_i the chord slopes), each piece the cubic with those end curvatures
    (bench/bench_joint_path.py: the same values to 1e-15, the path 2-2.4× faster).

    Args:
        u: the points' path coordinates, (3,), increasing.
        w: the points, (3, dof).
        s: where to evaluate, (M,) in [u₀, u₂].

    Returns:
        q, q', q'' at s, each (M, dof).
    """
    h = u[1:] - u[:-1]  # (2,)
    slope = (w[1:] - w[:-1]) / h[:, None]  # (2, dof)
    mid = 3.0 * (slope[1] - slope[0]) / (h[0] + h[1])
    curv = np.stack([np.zeros_like(mid), mid, np.zeros_like(mid)])  # M_i, (3, dof)
    k = (s >= u[1]).astype(int)  # the piece: [u₀, u₁) or [u₁, u₂]
    t = (s - u[k])[:, None]
    hk = h[k][:, None]
    m0, m1 = curv[k], curv[k + 1]
    d = slope[k] - hk * (2.0 * m0 + m1) / 6.0
    jerk = (m1 - m0) / hk
    q = w[k] + t * (d + t * (0.5 * m0 + t * jerk / 6.0))
    dq = d + t * (m0 + 0.5 * t * jerk)
    ddq = m0 + t * jerk
    return q, dq, ddq
