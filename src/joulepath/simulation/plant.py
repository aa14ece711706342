"""The simulated robot: Pinocchio forward dynamics of a *true* robot with joint friction.

Integration scheme (per controller period, torque held constant — zero-order hold):

* the rigid-body part q̈ = ABA(q, q̇, τ) (Pinocchio's articulated-body algorithm,
  friction excluded) is integrated with classical fixed-step RK4 on ``substeps``
  sub-steps of the period;
* joint friction enters as a force held constant over each sub-step and found by an
  **implicit (backward-Euler) velocity step**: with v* the velocity the sub-step would
  reach without friction (from the RK4 stage-1 acceleration), the end velocity x solves

      M(q) (x − v*) + h (K x + L ∘ Sign(x)) ∋ 0,

  a strictly convex problem (a small linear complementarity problem) solved with an
  active set of sticking joints: a joint sticks (x_j = 0) while the friction force
  needed to hold it lies inside its breakaway band [−L⁻, L⁺] (the static level, ``fs``
  for Stribeck), and slides with the level of its current speed otherwise. K holds the
  viscous slopes (implicit), L the Coulomb/Stribeck levels (taken at the velocity at the
  start of the sub-step). The force f = M (v* − x) / h is then applied in all four RK4
  stages, and a stuck joint's velocity is set to exactly zero after the sub-step.

Axis servo (optional, ``servo=(K_s, D_s)``): the motor-side loops of the axis computer,
τ_axis = K_s (θ_ref + t θ̇_ref − q) + D_s (θ̇_ref − q̇) on the references of the period,
evaluated at every RK4 stage's state and time (on the rigid plant the motor encoder reads
q). It is the K → ∞ limit of :class:`~joulepath.simulation.ElasticPlant`'s servo, so a
rigid and an elastic run with the same servo differ in the elasticity alone.

Why not RK4 with ``tanh(q̇/ε)``: the smoothed sign turns friction into a stiff damper of
rate fs/(ε·M_jj). For the IRB 1600 wrist (M₆₆ ≈ 1.6·10⁻³ kg·m², fs = 18 N·m) that is
≈ 10⁶ 1/s at ε = 0.01 rad/s, so explicit RK4 would need ~4·10⁵ sub-steps per second; the
implicit step is unconditionally stable, keeps exact stiction (a stuck joint has zero
velocity, not a creep of order ε) and costs one small linear solve. The price is first
order accuracy of the friction interaction (its force is constant per sub-step, global
error O(h) with h the sub-step); the frictionless part keeps RK4's fourth order (see the
energy-conservation test).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv

from joulepath.errors import InvalidInput
from joulepath.friction import FrictionModel
from joulepath.friction.joint_friction import JointFriction
from joulepath.robot.robot import Robot


class FrictionEval:
    """The friction of every joint, in the forms the plant needs, asked of its models.

    The laws live in the model classes: the torque, the split into a level and an
    implicit viscous slope and the stiction band come from
    :class:`~joulepath.friction.joint_friction.JointFriction`; this class adds what the plant
    decides from them (whether there is friction or a viscous part at all) and keeps
    the velocity-independent levels (Coulomb-viscous, none) as fixed arrays.

    Args:
        models: one model per joint.
    """

    def __init__(self, models: Sequence[FrictionModel]) -> None:
        self.joints = JointFriction(models)
        self.models = self.joints.models
        self.slope = self.joints.slope
        j = self.joints
        self._constant = not j.varying
        self._symmetric = bool(np.array_equal(j.static_pos, j.static_neg))
        self.any = bool(j.varying) or bool(
            np.any(j.static_pos > 0) or np.any(j.static_neg > 0) or np.any(j.slope > 0))
        self.has_viscous = bool(np.any(j.slope > 0))

    def torque(self, qd: np.ndarray) -> np.ndarray:
        """Exact friction torque the drives supply at velocity qd, (dof,) [N·m]."""
        return self.joints.torque(qd)

    def levels(self, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Friction levels for the implicit step at the current velocity qd, (dof,) each.

        Returns:
            ``(L⁺, L⁻, K)``: levels [N·m] opposing motion in the positive and negative
            direction (the level at the current speed in the direction of motion, the
            static breakaway level in the other or at rest) and the viscous slope
            [N·m·s/rad] treated implicitly.
        """
        if self._constant and self._symmetric:
            return self.joints.static_pos, self.joints.static_pos, self.slope
        lp, ln = self.joints.slip_levels(qd)
        return lp, ln, self.slope


def _spd_solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve a x = b for a symmetric positive definite a (LAPACK dposv, little overhead)."""
    _, x, info = dposv(a, b)
    if info != 0:
        return np.linalg.solve(a, b)
    out: np.ndarray = x
    return out


class Plant:
    """Forward dynamics of a robot with friction, advanced one controller period at a time.

    Args:
        robot: the *true* robot (its model, payload and friction are simulated).
        period: controller period the torque is held over [s].
        substeps: RK4 sub-steps per period (≥ 1).
        servo: axis-servo gains ``(K_s, D_s)``, (dof,) each [N·m/rad], [N·m·s/rad]
            (see the module docstring); default none.
    """

    def __init__(self, robot: Robot, period: float, substeps: int = 2,
                 servo: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) \
                or substeps < 1:
            raise InvalidInput("substeps", "an integer ≥ 1", repr(substeps))
        if not period > 0:
            raise InvalidInput("period", "a positive number of seconds", repr(period))
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.period = float(period)
        self.substeps = int(substeps)
        self.h = self.period / self.substeps
        self.friction = FrictionEval(robot.friction)
        self.dof = robot.dof
        self._diag = np.diag_indices(self.dof)
        self._lower = np.tril_indices(self.dof, -1)
        zero = np.zeros(self.dof)
        self.ks: np.ndarray = zero if servo is None else np.asarray(servo[0], dtype=float)
        self.ds: np.ndarray = zero if servo is None else np.asarray(servo[1], dtype=float)
        self.servo = bool(np.any(self.ks > 0) or np.any(self.ds > 0))
        #: Drive torque at the sub-step boundaries of the last period (commanded plus
        #: axis servo), (substeps + 1, dof) [N·m].
        self.node_torque = np.zeros((self.substeps + 1, self.dof))

    def reset(self, q: np.ndarray, v: np.ndarray) -> None:
        """Start a run at (q, v) (the rigid plant keeps no state of its own)."""

    def measured(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What the joint encoders read: the state itself, (q, q̇)."""
        return q, v

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q), (dof, dof) [kg·m²] (Pinocchio CRBA, upper triangle mirrored)."""
        m: np.ndarray = pin.crba(self.model, self.data, q).copy()
        m[self._lower] = m.T[self._lower]
        return m

    def acceleration(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Rigid-body joint acceleration (ABA, no friction), (dof,) [rad/s²]."""
        out: np.ndarray = pin.aba(self.model, self.data, q, qd, tau)
        return out.copy()

    def friction_solve(self, m: np.ndarray, qd: np.ndarray, free: np.ndarray, delta: float
                       ) -> np.ndarray:
        """Velocity at the end of a step of length delta with implicit friction.

        Solves M (x − v*) + δ (K x + f) = 0 with v* the velocity the step would reach
        without friction, f_j = L⁺_j if x_j > 0, −L⁻_j if x_j < 0 and f_j ∈ [−L⁻_j, L⁺_j]
        if x_j = 0 (the minimiser of a strictly convex function), by an active set on the
        sticking joints; falls back to projected Gauss–Seidel if the active set cycles.

        Args:
            m: mass matrix M(q), (dof, dof) [kg·m²].
            qd: velocity at the start of the step (dof,) [rad/s] (sets the levels).
            free: v*, (dof,) [rad/s].
            delta: step length [s].

        Returns:
            x, (dof,) [rad/s]; exactly 0 for the joints that stick.
        """
        lp, ln, k = self.friction.levels(qd)
        mv = m @ free
        if self.friction.has_viscous:
            a = m.copy()
            a[self._diag] += delta * k
        else:
            a = m
        sigma = np.sign(free)
        # Fast path: every joint keeps sliding in the direction it would move freely.
        if sigma.all():
            force = lp * sigma if lp is ln else np.where(sigma > 0.0, lp, -ln)
            x = _spd_solve(a, mv - delta * force)
            if (x * sigma > 0.0).all():
                return x
        dof = self.dof
        x = np.zeros(dof)
        for _ in range(2 * dof + 2):
            slide = sigma != 0.0
            force = np.where(sigma > 0.0, lp, -ln)
            x = np.zeros(dof)
            if slide.all():
                x = _spd_solve(a, mv - delta * force)
            elif slide.any():
                idx = np.flatnonzero(slide)
                x[idx] = _spd_solve(a[np.ix_(idx, idx)], mv[idx] - delta * force[idx])
            flipped = slide & (x * sigma <= 0.0)
            need = (mv - m @ x) / delta  # friction force that holds a stuck joint
            stuck = ~slide
            go_pos = stuck & (need > lp)
            go_neg = stuck & (need < -ln)
            if not (flipped.any() or go_pos.any() or go_neg.any()):
                return x
            sigma = sigma.copy()
            sigma[flipped] = 0.0
            sigma[go_pos] = 1.0
            sigma[go_neg] = -1.0
        return self._gauss_seidel(a, mv, lp, ln, delta, x)

    @staticmethod
    def _gauss_seidel(a: np.ndarray, mv: np.ndarray, lp: np.ndarray,
                      ln: np.ndarray, delta: float, x: np.ndarray) -> np.ndarray:
        x = x.copy()
        for _ in range(500):
            change = 0.0
            for j in range(x.shape[0]):
                # Exact minimiser along coordinate j: soft threshold.
                rest = mv[j] - (a[j] @ x - a[j, j] * x[j])
                if rest > delta * lp[j]:
                    new = (rest - delta * lp[j]) / a[j, j]
                elif rest < -delta * ln[j]:
                    new = (rest + delta * ln[j]) / a[j, j]
                else:
                    new = 0.0
                change = max(change, abs(new - x[j]))
                x[j] = new
            if change <= 1e-15 * (1.0 + float(np.max(np.abs(x)))):
                break
        return x

    def advance(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray,
                ref: tuple[np.ndarray, np.ndarray] | None = None,
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance one controller period with constant torque.

        Args:
            q: joint angles (dof,) [rad].
            qd: joint velocities (dof,) [rad/s].
            tau: applied joint torque (dof,) [N·m], held over the period.
            ref: axis-servo references (θ_ref, θ̇_ref) at the start of the period
                (θ_ref advanced with θ̇_ref over it); ignored without servo gains.

        Returns:
            ``(q, qd, nodes)``: the state at the end of the period and the velocities at
            the sub-step boundaries, (substeps + 1, dof) [rad/s] (row 0 is the input).
        """
        if self.servo and ref is not None:
            return self._advance_servo(q, qd, tau, ref)
        self.node_torque[:] = tau
        h = self.h
        hh = 0.5 * h
        h6 = h / 6.0
        model, data = self.model, self.data
        nodes = np.empty((self.substeps + 1, self.dof))
        nodes[0] = qd
        fric = self.friction.any
        aba = pin.aba
        for i in range(self.substeps):
            k1 = aba(model, data, q, qd, tau).copy()
            tau_i = tau
            stuck = None
            if fric:
                # Friction force for this sub-step, from the implicit problem on the
                # velocity the sub-step would reach without friction; then held
                # constant in the RK4 stages (a stuck joint's force cancels the rest).
                m = self.mass_matrix(q)
                free = qd + h * k1
                x = self.friction_solve(m, qd, free, h)
                tau_i = tau - m @ (free - x) / h
                k1 = (x - qd) / h
                stuck = x == 0.0
            v2 = qd + hh * k1
            k2 = aba(model, data, q + hh * qd, v2, tau_i).copy()
            v3 = qd + hh * k2
            k3 = aba(model, data, q + hh * v2, v3, tau_i).copy()
            v4 = qd + h * k3
            k4 = aba(model, data, q + h * v3, v4, tau_i)
            q = q + h6 * (qd + 2.0 * (v2 + v3) + v4)
            qd = qd + h6 * (k1 + 2.0 * (k2 + k3) + k4)
            if stuck is not None and stuck.any():
                qd[stuck] = 0.0
            nodes[i + 1] = qd
        return q, qd, nodes

    def _advance_servo(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray,
                       ref: tuple[np.ndarray, np.ndarray],
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`advance` with the axis servo's torque at every RK4 stage."""
        h = self.h
        hh = 0.5 * h
        h6 = h / 6.0
        model, data = self.model, self.data
        ks, ds = self.ks, self.ds
        th_ref, w_ref = ref
        nodes = np.empty((self.substeps + 1, self.dof))
        nodes[0] = qd
        fric = self.friction.any
        aba = pin.aba

        def drive(t: float, qs: np.ndarray, vs: np.ndarray) -> np.ndarray:
            out: np.ndarray = tau + ks * (th_ref + t * w_ref - qs) + ds * (w_ref - vs)
            return out

        self.node_torque[0] = drive(0.0, q, qd)
        for i in range(self.substeps):
            t0 = i * h
            u1 = drive(t0, q, qd)
            k1 = aba(model, data, q, qd, u1).copy()
            f = np.zeros(self.dof)
            stuck = None
            if fric:
                m = self.mass_matrix(q)
                free = qd + h * k1
                x = self.friction_solve(m, qd, free, h)
                f = m @ (free - x) / h
                k1 = (x - qd) / h
                stuck = x == 0.0
            v2 = qd + hh * k1
            q2 = q + hh * qd
            k2 = aba(model, data, q2, v2, drive(t0 + hh, q2, v2) - f).copy()
            v3 = qd + hh * k2
            q3 = q + hh * v2
            k3 = aba(model, data, q3, v3, drive(t0 + hh, q3, v3) - f).copy()
            v4 = qd + h * k3
            q4 = q + h * v3
            k4 = aba(model, data, q4, v4, drive(t0 + h, q4, v4) - f)
            q = q + h6 * (qd + 2.0 * (v2 + v3) + v4)
            qd = qd + h6 * (k1 + 2.0 * (k2 + k3) + k4)
            if stuck is not None and stuck.any():
                qd[stuck] = 0.0
            nodes[i + 1] = qd
            self.node_torque[i + 1] = drive(t0 + h, q, qd)
        return q, qd, nodes

    def mechanical_energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """Kinetic plus potential energy of the rigid bodies [J] (for checks)."""
        kin = pin.computeKineticEnergy(self.model, self.data, q, qd)
        pot = pin.computePotentialEnergy(self.model, self.data, q)
        return float(kin + pot)
