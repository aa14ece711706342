"""Robot dynamics projected onto a fixed joint path (design §3)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from joulepath._validation import check_array
from joulepath.dynamics.rnea_batch import rnea_batch
from joulepath.errors import InvalidInput
from joulepath.friction.at_rest import CREEP_SPEED, path_friction
from joulepath.joint_path import JointPath
from joulepath.profile import Profile
from joulepath.robot.robot import Robot

#: Speed scale standing in for 0 in one-sided friction limits (see friction.at_rest).
_CREEP_SPEED = CREEP_SPEED


@dataclass(frozen=True, eq=False)
class PathDynamics:
    r"""Coefficients of the rigid-body torque along a joint path.

    Along q(s) with b = ṡ² and a = s̈:

    .. math::
        \tau(s) = m(s)\,a + c(s)\,b + g(s) + \tau_f(q'(s)\sqrt{b})

    with m = M(q) q', c = M(q) q'' + C(q, q') q', g = G(q), each computed from one RNEA
    call per grid point: g = rnea(q, 0, 0), m = rnea(q, 0, q') − g,
    c = rnea(q, q', q'') − g.

    Attributes:
        robot: the robot (limits, friction, drives).
        path: the joint path.
        m: (N, dof) [N·m·s²/m].
        c: (N, dof) [N·m·s²/m²].
        g: (N, dof) [N·m].
    """

    robot: Robot
    path: JointPath
    m: np.ndarray = field(repr=False)
    c: np.ndarray = field(repr=False)
    g: np.ndarray = field(repr=False)

    @classmethod
    def from_joint_path(cls, robot: Robot, path: JointPath) -> PathDynamics:
        """Compute m, c, g on every grid point of the path."""
        if path.dof != robot.dof:
            raise InvalidInput("path", f"a joint path for {robot.dof} joints", f"{path.dof}")
        # g = RNEA(q, 0, 0), m = RNEA(q, 0, q') − g, c = RNEA(q, q', q'') − g, the three
        # stacked into one batch call (Pinocchio's own loop, the same numbers as pin.rnea
        # point by point: 2.2 → 0.85 ms at N = 300, a shape search builds hundreds)
        n = path.n
        zero = np.zeros_like(path.dq)
        tau = rnea_batch(robot.model, np.concatenate([path.q, path.q, path.q]),
                         np.concatenate([zero, zero, path.dq]),
                         np.concatenate([zero, path.dq, path.ddq]))
        g = tau[:n].copy()
        m = tau[n:2 * n] - g
        c = tau[2 * n:] - g
        for arr in (m, c, g):
            arr.setflags(write=False)
        return cls(robot, path, m, c, g)

    @property
    def n(self) -> int:
        """Number of grid points."""
        return self.path.n

    def _check(self, x: np.ndarray | float, name: str) -> np.ndarray:
        """``x`` as a finite (N,) float array (the solvers' arrays as they are: not copied)."""
        if isinstance(x, np.ndarray) and x.dtype == np.float64 and x.shape == (self.n,):
            if not np.isfinite(x).all():
                raise InvalidInput(name, "finite numbers", "NaN or inf")
            return x
        return check_array(np.broadcast_to(np.asarray(x, dtype=float), (self.n,)), name,
                           (self.n,))

    def joint_velocity(self, b: np.ndarray) -> np.ndarray:
        """q̇ = q' √b at the grid points, (N, dof) [rad/s]."""
        return self.path.dq * np.sqrt(np.maximum(self._check(b, "b"), 0.0))[:, None]

    def joint_acceleration(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """q̈ = q' a + q'' b at the grid points, (N, dof) [rad/s²]."""
        a_, b_ = self._check(a, "a"), self._check(b, "b")
        return self.path.dq * a_[:, None] + self.path.ddq * b_[:, None]

    def rigid_torque(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """M a + c b + g at the grid points, (N, dof) [N·m] (no friction)."""
        a_, b_ = self._check(a, "a"), self._check(b, "b")
        return self.m * a_[:, None] + self.c * b_[:, None] + self.g

    def torque(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Joint torques including friction at the grid points, (N, dof) [N·m].

        Args:
            a: path acceleration at each grid point, (N,) [m/s²].
            b: squared path speed at each grid point, (N,) [m²/s²].
        """
        sd = np.sqrt(np.maximum(self._check(b, "b"), 0.0))
        return self.rigid_torque(a, b) + path_friction(self.robot, self.path.dq, self.path.ddq,
                                                       sd)

    def _friction_one_sided(self, b: np.ndarray, side: int) -> np.ndarray:
        """Friction torque at q̇ = q'√b, with the one-sided limit at standstill, (N, dof).

        Where b = 0 (a rest-to-rest end) the limit from inside the adjacent interval is
        used: ``side = +1`` for the interval after the node (direction of q̇ is that of
        q'(s + 0) ≈ q' + q'' δ), ``side = -1`` for the interval before it. The drive must
        break away from Coulomb/static friction to start, and is still overcoming it when
        it stops; with sign(0) = 0 instead the quadrature would lose that friction work
        at first order in Δs. A joint that does not move along the path has none
        (:func:`joulepath.friction.at_rest.path_friction`).
        """
        b_ = self._check(b, "b")
        h = float(np.median(np.diff(self.path.s))) * 1e-6
        return path_friction(self.robot, self.path.dq, self.path.ddq, np.sqrt(b_), side=side,
                             h=h)

    def interval_torques(self, profile: Profile) -> tuple[np.ndarray, np.ndarray]:
        """Torques at the start and end of every interval, with that interval's a.

        Returns:
            (τ at s_k with a_k, τ at s_{k+1} with a_k), each (N−1, dof) [N·m].
        """
        self._same_grid(profile)
        b = profile.b
        tau_r = self.rigid_torque(profile.a_nodes("right"), b) + self._friction_one_sided(b, +1)
        tau_l = self.rigid_torque(profile.a_nodes("left"), b) + self._friction_one_sided(b, -1)
        return tau_r[:-1], tau_l[1:]

    def _same_grid(self, profile: Profile) -> None:
        if profile.n != self.n or not (np.abs(profile.s - self.path.s) <= 1e-12).all():
            raise InvalidInput("profile", f"a profile on the path's grid of {self.n} points",
                               f"a grid of {profile.n} points")
