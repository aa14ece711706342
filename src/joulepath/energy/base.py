"""Energy models: how joint torques and velocities turn into energy drawn (design §3).

A model has two pointwise maps,

* :meth:`EnergyModel.joint_power`: per-joint power a drive draws, (M, dof) [W];
* :meth:`EnergyModel.supply_power`: power drawn from the supply once the joints'
  powers are combined (absolute values, clipping, a shared DC bus), (M,) [W];

and two ways to integrate them:

* :func:`profile_energy` along the path grid of a :class:`~joulepath.profile.Profile`
  (the s-domain integral that time laws optimise), and
* :func:`trajectory_energy` over a time-sampled trajectory (∫ P dt).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from joulepath.errors import ModelError

if TYPE_CHECKING:
    from joulepath.dynamics.path_dynamics import PathDynamics
    from joulepath.profile import Profile
    from joulepath.robot.robot import Robot
    from joulepath.trajectory import Trajectory


@dataclass(frozen=True)
class EnergyResult:
    """Energy of one motion under one model.

    Attributes:
        model: the model's name.
        total: energy drawn from the supply [J].
        per_joint: each joint's share, (dof,) [J]; for models that combine joints
            before clipping (shared DC bus) the shares are the joints' net energies and
            need not add up to ``total``.
    """

    model: str
    total: float
    per_joint: np.ndarray


@dataclass(frozen=True)
class ObjectiveTerms:
    """An energy model's objective in the form a structure-exploiting optimiser takes.

    At each end of every interval, with the joints' torques τ_j and path derivatives q'_j,

        P_j = τ_j u_j + ρ_j τ_j² + p0_j,   u_j = q'_j (``domain == "path"``, and
              ``velocity``) or q'_j ṡ (``domain == "time"``, and ``velocity``), else 0,
        F = Σ_j linear_j P_j + Σ_g weight_g · max(Σ_{j ∈ g} P_j, 0),

    and the objective is Σ_k w_k (F at s_k + F at s_{k+1}) with w_k = Δs_k / 2 (path) or
    Δt_k / 2 (time) — exactly :func:`profile_energy`. Every max(·, 0) is a convex hinge
    an interior-point method can write with an eliminated epigraph slack.

    Attributes:
        domain: ``"path"`` (integrate in s, mechanical models) or ``"time"``.
        velocity: whether P_j contains the mechanical power τ_j q̇_j.
        resistance: ρ_j, the copper-loss coefficient R_j / (k_t,j n_j)², (dof,) [W/(N·m)²].
        constant: p0_j, constant power per joint, (dof,) [W].
        linear: linear_j, (dof,).
        groups: (joint indices, weight) of each hinge.
        copper: optionally (R_j [Ω], k_j = k_t,j n_j [N·m/A]), (dof,) each, with
            ρ_j = R_j / k_j²: the CasADi NLP then writes ρ_j τ_j² as R_j (τ_j / k_j)², the
            copper loss R i² in the form it has always been solved in (same iterates).
    """

    domain: Literal["path", "time"]
    velocity: bool
    resistance: np.ndarray
    constant: np.ndarray
    linear: np.ndarray
    groups: tuple[tuple[tuple[int, ...], float], ...]
    copper: tuple[np.ndarray, np.ndarray] | None = None

    def supply(self, joint_power: np.ndarray) -> np.ndarray:
        """F from the joint powers P (..., dof), (...) [W]."""
        out = np.asarray(joint_power) @ self.linear
        for joints, weight in self.groups:
            out = out + weight * np.maximum(joint_power[..., list(joints)].sum(axis=-1),
                                            0.0)
        return np.asarray(out)


def checked_objective_terms(model: EnergyModel, robot: Robot) -> ObjectiveTerms | None:
    """``model.objective_terms(robot)``, checked against the model's own power maps.

    At 64 random torques and velocities the terms' F must equal
    ``supply_power(joint_power(τ, q̇))`` (relative 1e-9): a subclass that changes the
    power maps but inherits its parent's terms would otherwise be optimised as the
    parent.

    Raises:
        ModelError: the terms describe another objective than the power maps.
    """
    terms = model.objective_terms(robot)
    if terms is None:
        return None
    rng = np.random.default_rng(0)
    tau = rng.normal(0.0, 50.0, (64, robot.dof))
    qd = rng.normal(0.0, 1.0, (64, robot.dof))
    u = qd if terms.velocity else np.zeros_like(qd)
    got = terms.supply(tau * u + terms.resistance * tau**2 + terms.constant)
    want = model.supply_power(model.joint_power(tau, qd, robot))
    if not np.allclose(got, want, rtol=1e-9, atol=1e-9 * float(np.abs(want).max() + 1.0)):
        raise ModelError(f"energy model '{model.name}': objective_terms() does not describe "
                         "its supply_power(joint_power()) (a subclass that changes the power "
                         "maps must override objective_terms too)")
    return terms


def copper_factors(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """(R_j, k_t,j n_j), (dof,) each (the robot must have drive data)."""
    assert robot.drives is not None
    return (np.array([d.resistance for d in robot.drives]),
            np.array([d.torque_constant * d.gear_ratio for d in robot.drives]))


def copper_coefficients(robot: Robot) -> np.ndarray:
    """ρ_j = R_j / (k_t,j n_j)², (dof,) [W/(N·m)²] (the robot must have drive data)."""
    assert robot.drives is not None
    return np.array([d.resistance / (d.torque_constant * d.gear_ratio) ** 2
                     for d in robot.drives])


class EnergyModel(ABC):
    """An energy model. Subclasses define the pointwise maps."""

    #: Short name used in results and scenario files.
    name: str = "energy"

    #: Whether joint_power(τ, q̇) is positively homogeneous of degree 1 in q̇ with no
    #: loss term, so the energy is an s-domain integral of τ·q' that needs no 1/ṡ
    #: (true of the mechanical models).
    mechanical: bool = True

    def __repr__(self) -> str:
        # Models without parameters print as their constructor call (dataclass models
        # keep their own repr); stable across processes, so test ids match in workers.
        return f"{type(self).__name__}()"

    @abstractmethod
    def joint_power(self, tau: np.ndarray, qd: np.ndarray, robot: Robot) -> np.ndarray:
        """Power each joint's drive draws, (M, dof) [W].

        Args:
            tau: joint torques, (M, dof) [N·m].
            qd: joint velocities, (M, dof) [rad/s].
            robot: the robot (drive data for electrical models).
        """

    @abstractmethod
    def supply_power(self, joint_power: np.ndarray) -> np.ndarray:
        """Power drawn from the supply, (M,) [W], from the joint powers (M, dof)."""

    @abstractmethod
    def joint_share(self, joint_power: np.ndarray) -> np.ndarray:
        """Per-joint power that is reported as each joint's share, (M, dof) [W]."""

    def supports(self, robot: Robot) -> bool:
        """Whether the model can price motions of ``robot`` (e.g. it has drive data)."""
        return True

    def objective_terms(self, robot: Robot) -> ObjectiveTerms | None:
        """The objective as :class:`ObjectiveTerms`, or None if it has no such form.

        This is what every optimiser and the certificate read: the CasADi/IPOPT NLP
        (:mod:`joulepath.timelaw.solvers._nlp`), the banded interior-point solver, the DP's stage
        cost and the energy floor. It must describe the same F as :meth:`supply_power`
        ∘ :meth:`joint_power` (``tests/test_fast_solver.py`` checks the built-in models).
        A model that returns None cannot be optimised.
        """
        return None


class PerJointMechanical(EnergyModel):
    """Mechanical joint power P_j = τ_j q̇_j, each joint priced on its own.

    The supply power is F = Σ_j f(P_j) with f(P) = ``linear`` · P + ``hinge`` · max(P, 0)
    (:meth:`joint_share`); subclasses give the two coefficients and f itself.
    """

    mechanical = True

    #: Coefficient of P in f (see the class docstring).
    linear: float = 0.0
    #: Coefficient of max(P, 0) in f.
    hinge: float = 1.0

    def joint_power(self, tau: np.ndarray, qd: np.ndarray, robot: Robot) -> np.ndarray:
        """Mechanical joint power τ_j q̇_j, (M, dof) [W]."""
        return np.asarray(tau) * np.asarray(qd)

    def supply_power(self, joint_power: np.ndarray) -> np.ndarray:
        """Σ_j f(P_j), (M,) [W]."""
        return self.joint_share(joint_power).sum(axis=-1)

    def objective_terms(self, robot: Robot) -> ObjectiveTerms:
        """f(P) = linear · P + hinge · max(P, 0) per joint, in the path domain."""
        dof = robot.dof
        return ObjectiveTerms("path", True, np.zeros(dof), np.zeros(dof),
                              self.linear * np.ones(dof),
                              tuple(((j,), self.hinge) for j in range(dof)))


def profile_energy(dyn: PathDynamics, profile: Profile, model: EnergyModel) -> EnergyResult:
    """Energy of a time law along the path grid.

    Inside each interval the torque is evaluated at both ends with that interval's
    constant acceleration. Mechanical models are integrated in s with the trapezoid
    rule, E = Σ_k Δs_k/2 (F(τ q')_k + F(τ q')_{k+1}) — this needs no 1/ṡ and is exact at
    rest-to-rest ends; models with losses (copper, standby) are integrated in time
    with the trapezoid rule on each interval's exact duration.

    Args:
        dyn: path dynamics on the profile's grid.
        profile: the time law.
        model: the energy model.
    """
    tau0, tau1 = dyn.interval_torques(profile)
    dq = dyn.path.dq
    robot = dyn.robot
    if model.mechanical:
        # P = τ q' ṡ and F is homogeneous of degree 1: integrate F(τ q') ds.
        w0 = model.joint_power(tau0, dq[:-1], robot)
        w1 = model.joint_power(tau1, dq[1:], robot)
        h = 0.5 * profile.ds
    else:
        sd = profile.sd
        w0 = model.joint_power(tau0, dq[:-1] * sd[:-1, None], robot)
        w1 = model.joint_power(tau1, dq[1:] * sd[1:, None], robot)
        h = 0.5 * profile.durations
    total = float((h * (model.supply_power(w0) + model.supply_power(w1))).sum())
    per_joint = (h[:, None] * (model.joint_share(w0) + model.joint_share(w1))).sum(axis=0)
    return EnergyResult(model.name, total, per_joint)


def trajectory_energy(traj: Trajectory, model: EnergyModel, robot: Robot) -> EnergyResult:
    """Energy of a time-sampled trajectory, ∫ P dt with the trapezoid rule.

    Args:
        traj: the trajectory (torques and velocities at sample times).
        model: the energy model.
        robot: the robot (drive data).
    """
    w = model.joint_power(traj.tau, traj.qd, robot)
    total = float(np.trapezoid(model.supply_power(w), traj.t))
    per_joint = np.trapezoid(model.joint_share(w), traj.t, axis=0)
    return EnergyResult(model.name, total, per_joint)
