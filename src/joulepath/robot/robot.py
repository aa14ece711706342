"""The robot: a Pinocchio model with a TCP, limits, friction and drive data.

One class, :class:`Robot`, and its payload record; over 600 lines because the robot is
one object every stage asks for its kinematics (FK, Jacobians, the closed-form or
numerical IK with its 2π aliases) and its rigid-body dynamics, all on the same
thread-local Pinocchio workspace. What can live elsewhere does: the model builders
(:mod:`joulepath.robot.dh_model`, :mod:`joulepath.robot.urdf`), the limits and drives
(:mod:`joulepath.robot.limits`), the IK solvers themselves (:mod:`joulepath.kinematics`).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from joulepath._validation import check_array, check_positive, check_transform
from joulepath.errors import InvalidInput, LimitViolation, ModelError, UnreachablePoint
from joulepath.friction import CoulombViscous, FrictionModel, NoFriction
from joulepath.kinematics.analytic_ik import Configuration
from joulepath.kinematics.chain import BatchChain
from joulepath.kinematics.dh import Convention, DHTable
from joulepath.kinematics.numeric_ik import ik_dls
from joulepath.robot import urdf
from joulepath.robot.dh_model import model_from_dh
from joulepath.robot.inertia import LinkInertial, check_inertial
from joulepath.robot.limits import Drive, Gears, JointLimits
from joulepath.robot.reduce import reduced_model

#: Maps a flange pose (4, 4) — or a flange position (3,) for position-only robots —
#: to all its joint solutions (K, dof) [rad], wrapped to (-π, π].
AnalyticIK = Callable[[np.ndarray], np.ndarray]

#: Like AnalyticIK, with each solution's arm configuration.
LabelledIK = Callable[[np.ndarray], list[tuple[np.ndarray, Configuration]]]

#: AnalyticIK for many targets at once: flange poses (N, 4, 4) — or positions (N, 3)
#: for position-only robots — to every branch (N, K, dof) [rad], wrapped to (-π, π],
#: NaN where a branch does not reach, and a mask (N,) of the targets where the batch
#: formulas hold (elsewhere, e.g. at singular special cases, use AnalyticIK).
BatchIK = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class Payload:
    """A rigid payload (tool plus work piece) fixed to the flange.

    Attributes:
        mass: [kg].
        com: centre of mass in the flange frame, shape (3,) [m].
        inertia: rotational inertia about the centre of mass, flange axes, (3, 3) [kg·m²].
    """

    mass: float
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    def __post_init__(self) -> None:
        check_positive(self.mass, "payload.mass", allow_zero=True)
        object.__setattr__(self, "com", check_array(self.com, "payload.com", (3,)))
        object.__setattr__(self, "inertia", check_array(self.inertia, "payload.inertia", (3, 3)))


@dataclass(frozen=True, eq=False)
class Robot:
    """A serial robot arm ready for path planning.

    Build one with :meth:`Robot.from_dh`, :meth:`Robot.from_urdf` or a built-in such as
    :func:`joulepath.robots.irb1600`; the constructor takes an existing Pinocchio model.
    The object is immutable: :meth:`with_tool` and :meth:`lock_joints` return new robots.

    Attributes:
        bare_model: Pinocchio model of the arm without tool and payload; it must have an
            operational frame named ``flange_frame``.
        limits: joint limits, SI units.
        friction: one friction model per joint (arm-side torque from joint velocity).
        drives: optional electrical data per joint, for the electrical energy model.
        gears: optional gearbox stiffness, damping and backlash per joint, for the
            elastic plant of the simulation (URDF sidecar ``gears``).
        sample_time: controller sample time [s].
        name: a human-readable name.
        flange_frame: name of the mounting-flange frame in ``bare_model``.
        tool: TCP pose in the flange frame, (4, 4).
        payload: payload fixed to the flange, or ``None``.
        position_only: the task is the TCP position only (3-DOF arms such as the thesis's
            simplified IRB 1600); orientation is then not controlled.
        analytic_ik: closed-form IK of the flange, if the arm has one.
        analytic_ik_labelled: the same, with each solution's arm configuration.
        analytic_ik_batch: the same closed form vectorised over many targets.
        sources: where each group of parameters comes from (shown by ``joulepath robots``).
    """

    bare_model: pin.Model
    limits: JointLimits
    friction: tuple[FrictionModel, ...] = ()
    drives: tuple[Drive, ...] | None = None
    gears: Gears | None = None
    sample_time: float = 0.004
    name: str = "robot"
    flange_frame: str = "flange"
    tool: np.ndarray = field(default_factory=lambda: np.eye(4))
    payload: Payload | None = None
    position_only: bool = False
    analytic_ik: AnalyticIK | None = None
    analytic_ik_labelled: LabelledIK | None = None
    analytic_ik_batch: BatchIK | None = None
    sources: dict[str, str] = field(default_factory=dict)

    # Derived in __post_init__ (not constructor arguments).
    model: pin.Model = field(init=False, repr=False)
    tcp_frame_id: int = field(init=False, repr=False)
    _datas: dict[int, Any] = field(init=False, repr=False)
    _chain: BatchChain | None = field(init=False, repr=False)
    #: (f_c, f_v) per joint, (dof,) each, when every joint's friction is Coulomb +
    #: viscous (:meth:`friction_torque` then evaluates all joints in one expression)
    _coulomb_viscous: tuple[np.ndarray, np.ndarray] | None = field(init=False, repr=False)

    def __post_init__(self) -> None:
        bare = self.bare_model
        if not isinstance(bare, pin.Model):
            raise InvalidInput("bare_model", "a pinocchio.Model", type(bare).__name__)
        if bare.nq != bare.nv:
            raise ModelError("only revolute/prismatic joints (nq == nv) are supported")
        dof = bare.nv
        if self.limits.dof != dof:
            raise InvalidInput("limits", f"limits for {dof} joints", f"{self.limits.dof}")
        friction = tuple(self.friction) or tuple(NoFriction() for _ in range(dof))
        if len(friction) != dof:
            raise InvalidInput("friction", f"{dof} friction models", f"{len(friction)}")
        object.__setattr__(self, "friction", friction)
        if self.drives is not None:
            drives = tuple(self.drives)
            if len(drives) != dof:
                raise InvalidInput("drives", f"{dof} drives", f"{len(drives)}")
            object.__setattr__(self, "drives", drives)
        if self.gears is not None and self.gears.stiffness.shape != (dof,):
            raise InvalidInput("gears", f"{dof} joints", f"{self.gears.stiffness.size}")
        check_positive(self.sample_time, "sample_time")
        tool = check_transform(self.tool, "tool")
        tool.setflags(write=False)
        object.__setattr__(self, "tool", tool)
        if not bare.existFrame(self.flange_frame):
            raise ModelError(
                f"frame '{self.flange_frame}' not in the model; frames are: "
                + ", ".join(f.name for f in bare.frames)
            )
        for j in range(1, bare.njoints):
            inert = bare.inertias[j]
            # A massless intermediate body is legitimate (URDF links without <inertial>
            # between two joints); _check_mass_everywhere catches axes that move nothing.
            if inert.mass != 0.0 or not np.allclose(inert.inertia, 0.0):
                check_inertial(_body_name(bare, j), inert.mass, inert.lever, inert.inertia)
        self._check_mass_everywhere(bare)
        model = bare.copy()
        fid = model.getFrameId(self.flange_frame)
        flange = model.frames[fid]
        if self.payload is not None and self.payload.mass > 0:
            inertia = pin.Inertia(self.payload.mass, self.payload.com, self.payload.inertia)
            # A point-mass payload is a legitimate model: hard checks only.
            check_inertial("payload", self.payload.mass, self.payload.com,
                           self.payload.inertia + 1e-12 * np.eye(3), plausibility=False)
            model.inertias[flange.parentJoint] += flange.placement.act(inertia)
        tcp = pin.Frame("tcp", flange.parentJoint, fid, flange.placement * pin.SE3(tool),
                        pin.FrameType.OP_FRAME)
        tid = model.addFrame(tcp)
        model.lowerPositionLimit = self.limits.q_min.copy()
        model.upperPositionLimit = self.limits.q_max.copy()
        model.velocityLimit = self.limits.qd_max.copy()
        model.effortLimit = np.where(np.isfinite(self.limits.tau_max), self.limits.tau_max, 1e30)
        object.__setattr__(self, "model", model)
        object.__setattr__(self, "tcp_frame_id", tid)
        object.__setattr__(self, "_datas", {threading.get_ident(): model.createData()})
        object.__setattr__(self, "_chain", BatchChain.from_model(model, tid))
        cv = [f for f in friction if type(f) is CoulombViscous]
        object.__setattr__(self, "_coulomb_viscous", (
            np.array([f.fc for f in cv], dtype=np.float64),
            np.array([f.fv for f in cv], dtype=np.float64)) if len(cv) == dof else None)

    @property
    def _data(self) -> Any:
        """Pinocchio workspace of the calling thread.

        One ``pin.Data`` per thread: algorithms write their intermediate results into it,
        so two threads sharing one (an in-process Dask worker running two placements)
        would read each other's numbers.
        """
        tid = threading.get_ident()
        data = self._datas.get(tid)
        if data is None:
            data = self.model.createData()
            self._datas[tid] = data
        return data

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_datas"] = {}  # workspaces are rebuilt where the robot is unpickled
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_dh(
        cls,
        table: Sequence[Sequence[float]] | DHTable,
        links: Sequence[LinkInertial],
        limits: JointLimits,
        *,
        convention: Convention = "standard",
        joint_names: Sequence[str] | None = None,
        **kwargs: Any,
    ) -> Robot:
        """A robot from a Denavit–Hartenberg table.

        Args:
            table: rows (a [m], α [rad], d [m], θ offset [rad]), or a :class:`DHTable`.
            links: one inertial record per row, in DH frame i (the frame moving with link
                i; in the standard convention its origin is at the link's distal joint).
            limits: joint limits.
            convention: ``"standard"`` (Spong) or ``"modified"`` (Craig).
            joint_names: names; default ``joint_1`` … ``joint_n``.
            **kwargs: further :class:`Robot` fields (friction, drives, sample_time, …).
        """
        dh = table if isinstance(table, DHTable) else DHTable.from_rows(table, convention)
        model = model_from_dh(dh, links, joint_names)
        return cls(bare_model=model, limits=limits, **kwargs)

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        tcp_frame: str | None = None,
        sidecar: str | Path | None = None,
        **kwargs: Any,
    ) -> Robot:
        """A robot from a URDF file and an optional sidecar YAML file.

        Args:
            path: the URDF file.
            tcp_frame: frame the tool is mounted on (e.g. ``tool0``); default the
                sidecar's ``flange_frame``, else the last frame of the chain.
            sidecar: YAML with limits, friction, drives and inertial corrections (see
                :mod:`joulepath.robot.urdf`).
            **kwargs: further :class:`Robot` fields (tool, payload, name, …).

        Raises:
            InvalidInput: missing or unparsable files, unknown names in the sidecar.
            ModelError: missing inertials (a joint that moves no mass), ``effort="0"``
                without a sidecar torque limit, a frame not in the URDF.
        """
        fields = urdf.robot_fields(path, tcp_frame, sidecar)
        if "name" in kwargs:
            fields["name"] = kwargs.pop("name")
        return cls(**fields, **kwargs)

    @staticmethod
    def _check_mass_everywhere(model: pin.Model) -> None:
        # Every moving joint must carry some mass downstream, or M(q) is singular and the
        # robot "weighs nothing" on that axis.
        carried = np.zeros(model.njoints)
        for j in range(model.njoints - 1, 0, -1):
            carried[j] += model.inertias[j].mass
            carried[model.parents[j]] += carried[j]
        for j in range(1, model.njoints):
            if carried[j] <= 0:
                raise ModelError(
                    "the joint moves no mass (missing <inertial> elements?): the mass "
                    "matrix would be singular",
                    link=_body_name(model, j),
                )

    # ------------------------------------------------------------------ properties
    @property
    def dof(self) -> int:
        """Number of actuated joints."""
        return int(self.model.nv)

    @property
    def rotor_inertia(self) -> np.ndarray:
        """Reflected rotor inertia n² J_m per joint (Pinocchio's armature), (dof,) [kg·m²]."""
        return np.array(self.model.armature, dtype=float)

    @property
    def joint_names(self) -> list[str]:
        """Joint names in configuration order."""
        return list(self._joint_names)

    @cached_property
    def _joint_names(self) -> tuple[str, ...]:
        # read once: slicing Pinocchio's name vector costs ~50 µs, and verify reads it
        # at every check (hundreds per program)
        return tuple(self.model.names[1:])

    @property
    def task_dim(self) -> int:
        """3 for position-only robots, otherwise 6 (position and orientation)."""
        return 3 if self.position_only else 6

    @property
    def q_home(self) -> np.ndarray:
        """The calibration pose q = 0 clipped into the joint limits, (dof,) [rad]."""
        return np.clip(np.zeros(self.dof), self.limits.q_min, self.limits.q_max)

    # ------------------------------------------------------------------ derived robots
    def with_tool(self, tool: np.ndarray | None = None, payload: Payload | None = None) -> Robot:
        """Return the robot with another TCP offset and/or payload.

        Args:
            tool: TCP pose in the flange frame, (4, 4); ``None`` keeps the current one.
            payload: payload on the flange; ``None`` keeps the current one.
        """
        return replace(
            self,
            tool=self.tool if tool is None else tool,
            payload=self.payload if payload is None else payload,
        )

    def lock_joints(self, joints: Sequence[int], q_ref: np.ndarray | None = None,
                    analytic_ik: AnalyticIK | None = None) -> Robot:
        """Return a robot with some joints locked (their links lumped into the parent).

        This is the thesis's simplified model (eq. 3.1): joints 4–6 locked at 0.

        Args:
            joints: zero-based indices of the joints to lock.
            q_ref: full configuration at which they are locked, (dof,); default zeros.
            analytic_ik: closed-form IK of the reduced arm, if any.
        """
        q_ref = np.zeros(self.dof) if q_ref is None else check_array(q_ref, "q_ref", (self.dof,))
        idx = sorted({int(j) for j in joints})
        if not idx or idx[0] < 0 or idx[-1] >= self.dof:
            raise InvalidInput("joints", f"indices in 0..{self.dof - 1}", str(list(joints)))
        keep = [j for j in range(self.dof) if j not in idx]
        reduced = reduced_model(self.bare_model, [j + 1 for j in idx], q_ref)
        drives = None if self.drives is None else tuple(self.drives[j] for j in keep)
        return replace(
            self,
            bare_model=reduced,
            limits=self.limits.select(keep),
            friction=tuple(self.friction[j] for j in keep),
            drives=drives,
            gears=None if self.gears is None else self.gears.select(keep),
            position_only=len(keep) == 3,
            analytic_ik=analytic_ik,
            analytic_ik_labelled=None,
            analytic_ik_batch=None,
            name=f"{self.name} (joints {', '.join(str(j + 1) for j in idx)} locked)",
        )

    # ------------------------------------------------------------------ kinematics
    def _q(self, q: Any) -> np.ndarray:
        return check_array(q, "q", (self.dof,))

    def fk(self, q: Any) -> np.ndarray:
        """TCP pose in the base frame, (4, 4), for joint angles q (dof,) [rad]."""
        q = self._q(q)
        pin.framesForwardKinematics(self.model, self._data, q)
        return self._data.oMf[self.tcp_frame_id].homogeneous.copy()

    def frame_poses(self, q: Any) -> np.ndarray:
        """Joint frame poses (origins of each joint, then the TCP), (dof + 2, 4, 4).

        Entry 0 is the base; used to draw the robot as a stick figure.
        """
        q = self._q(q)
        pin.framesForwardKinematics(self.model, self._data, q)
        poses = [np.eye(4)] + [self._data.oMi[j].homogeneous for j in range(1, self.model.njoints)]
        poses.append(self._data.oMf[self.tcp_frame_id].homogeneous)
        return np.array(poses)

    def jacobian(self, q: Any) -> np.ndarray:
        """Geometric TCP Jacobian, (6, dof): rows are linear then angular velocity.

        Expressed in base-frame axes at the TCP point (Pinocchio LOCAL_WORLD_ALIGNED).
        """
        q = self._q(q)
        return pin.computeFrameJacobian(self.model, self._data, q, self.tcp_frame_id, _LWA).copy()

    def task_jacobian(self, q: Any) -> np.ndarray:
        """Jacobian of the task (position only, or full pose), (task_dim, dof)."""
        return self.jacobian(q)[: self.task_dim]

    def manipulability(self, q: Any) -> float:
        """Yoshikawa manipulability sqrt(det(J Jᵀ)) of the task Jacobian."""
        j = self.task_jacobian(q)
        return float(math.sqrt(max(np.linalg.det(j @ j.T), 0.0)))

    def task_drift(self, q: Any, dq: Any) -> np.ndarray:
        """J̇(q, q̇) q̇ at the TCP (classical acceleration at zero q̈), (task_dim,).

        With q̇ = q'(s) this is the term of q'' = J⁻¹ (x'' − J̇ q').
        """
        q = self._q(q)
        dq = check_array(dq, "dq", (self.dof,))
        pin.forwardKinematics(self.model, self._data, q, dq, np.zeros(self.dof))
        pin.updateFramePlacements(self.model, self._data)
        acc = pin.getFrameClassicalAcceleration(self.model, self._data, self.tcp_frame_id, _LWA)
        return np.concatenate([acc.linear, acc.angular])[: self.task_dim]

    def task_jacobian_and_drift_batch(
        self, q: np.ndarray, velocity: Callable[[np.ndarray], np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Task Jacobians, velocities and drifts at many configurations at once.

        Vectorised numpy (:class:`~joulepath.kinematics.chain.BatchChain`) where the
        chain allows it, otherwise one Pinocchio call per configuration.

        Args:
            q: configurations, (N, dof) [rad].
            velocity: maps the task Jacobians (N, task_dim, dof) to the joint velocities
                (N, dof) at which the drift is wanted (e.g. q' = J⁻¹ x').

        Returns:
            J (N, task_dim, dof), q̇ = velocity(J) (N, dof), J̇(q, q̇) q̇ (N, task_dim).
        """
        td = self.task_dim
        if self._chain is not None:
            state = self._chain.evaluate(q)
            jac = state.jacobian[:, :td]
            dq = velocity(jac)
            return jac, dq, self._chain.drift(state, dq)[:, :td]
        jac = np.array([self.task_jacobian(x) for x in q]).reshape(q.shape[0], td, self.dof)
        dq = velocity(jac)
        drift = np.array([self.task_drift(x, v) for x, v in zip(q, dq, strict=True)])
        return jac, dq, drift.reshape(q.shape[0], td)

    # ------------------------------------------------------------------ limits
    def check_position(self, q: Any, s: float | None = None) -> None:
        """Raise :class:`LimitViolation` if q (dof,) is outside the position limits."""
        q = self._q(q)
        bad = (q < self.limits.q_min - 1e-12) | (q > self.limits.q_max + 1e-12)
        if np.any(bad):
            j = int(np.argmax(bad))
            raise LimitViolation(self.joint_names[j], "position", float(q[j]),
                                 (float(self.limits.q_min[j]), float(self.limits.q_max[j])), s)

    def within_position_limits(self, q: np.ndarray) -> np.ndarray:
        """Boolean mask of configurations (K, dof) inside the position limits, (K,)."""
        q = np.atleast_2d(q)
        return np.all((q >= self.limits.q_min - 1e-12) & (q <= self.limits.q_max + 1e-12), axis=1)

    # ------------------------------------------------------------------ inverse kinematics
    def ik_all(self, target: Any, configuration: Configuration | None = None) -> np.ndarray:
        """All closed-form IK solutions inside the joint limits, (K, dof) [rad].

        Joints whose range exceeds ±π (IRB 1600 axes 4 and 6) contribute every 2π
        alias inside the range.

        Args:
            target: TCP pose (4, 4), or TCP position (3,) for position-only robots.
            configuration: keep only solutions in this arm configuration.

        Raises:
            ModelError: no closed-form solver for this robot and tool (use :meth:`ik`
                with a seed for the numerical solver).
            UnreachablePoint: the target is unreachable, or every solution is outside
                the joint limits.
        """
        out = [v for q in self._closed_form(target, configuration) for v in self._aliases(q)]
        if not out:
            raise UnreachablePoint(self._target_point(target),
                                   "every IK solution is outside the joint limits")
        return np.array(out)

    def ik(self, target: Any, seed: Any = None, *, configuration: Configuration | None = None,
           tol: float = 1e-12) -> np.ndarray:
        """The IK solution nearest to ``seed`` (default: the calibration pose).

        Uses the closed-form solver when the robot has one, otherwise damped least
        squares on Pinocchio Jacobians started at the seed.

        Args:
            target: TCP pose (4, 4), or TCP position (3,) for position-only robots.
            seed: joint angles (dof,) [rad] to stay close to.
            configuration: a named arm configuration (front/back, elbow up/down, wrist
                flip) the solution must have; closed-form solvers only.
            tol: task-space tolerance of the numerical solver [m, rad].

        Returns:
            Joint angles (dof,) [rad] within the joint limits.

        Raises:
            UnreachablePoint: no solution (outside the workspace or the joint limits).
        """
        seed_q = self.q_home if seed is None else self._q(seed)
        if self._has_closed_form():
            best: np.ndarray | None = None
            for q in self._closed_form(target, configuration):
                cand = self._nearest_alias(q, seed_q)
                if cand is not None and (best is None or np.linalg.norm(cand - seed_q)
                                         < np.linalg.norm(best - seed_q)):
                    best = cand
            if best is None:
                raise UnreachablePoint(self._target_point(target),
                                       "every IK solution is outside the joint limits")
            return best
        if configuration is not None:
            raise ModelError(f"robot '{self.name}' has no closed-form IK to choose a named "
                             "configuration; give a seed in that configuration instead")
        return ik_dls(self, target, seed_q, tol=tol)

    def ik_branches(self, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Every closed-form branch for many TCP targets at once, or ``None`` if unavailable.

        Args:
            targets: TCP poses (N, 4, 4), or TCP positions (N, 3) for position-only robots.

        Returns:
            Branches (N, K, dof) [rad] wrapped to (−π, π] (NaN where a branch does not
            reach; joint limits not applied) and a mask (N,) of the targets where the
            batch formulas hold (see :data:`BatchIK`); ``None`` when the robot has no
            vectorised closed form for this tool.
        """
        if self.analytic_ik_batch is None or not self._has_closed_form():
            return None
        t = np.asarray(targets, dtype=float)
        if self.position_only:
            flange = t[:, :3, 3] if t.ndim == 3 else t
        else:
            flange = t @ np.linalg.inv(self.tool)
        return self.analytic_ik_batch(flange)

    def nearest_aliases(self, q: np.ndarray, seed: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`_nearest_alias`: q + 2πk per joint nearest the seed in range.

        Args:
            q: wrapped solutions, (..., dof) [rad] (NaN allowed).
            seed: seeds broadcastable to q, (..., dof) [rad].

        Returns:
            The aliases, same shape as q; NaN rows where no alias fits the limits.
        """
        two_pi = 2.0 * math.pi
        lo, hi = self.limits.q_min - 1e-12, self.limits.q_max + 1e-12
        cand = q + two_pi * np.round((seed - q) / two_pi)
        cand = np.where(cand < lo, cand + two_pi, cand)
        cand = np.where(cand > hi, cand - two_pi, cand)
        bad = np.any((cand < lo) | (cand > hi) | np.isnan(cand), axis=-1, keepdims=True)
        return np.where(bad, np.nan, cand)

    def _target_point(self, target: Any) -> np.ndarray:
        t = np.asarray(target, dtype=float)
        return t[:3, 3] if t.shape == (4, 4) else t.reshape(-1)[:3]

    def _has_closed_form(self) -> bool:
        # A position-only arm's closed form solves for the flange point: with a TCP offset
        # the point depends on the (unknown) orientation, so fall back to numerics.
        if self.analytic_ik is None:
            return False
        return not (self.position_only and np.any(self.tool[:3, 3] != 0.0))

    def _closed_form(self, target: Any, configuration: Configuration | None) -> np.ndarray:
        """Closed-form solutions (K, dof), wrapped to (−π, π], before limit checks."""
        if not self._has_closed_form():
            raise ModelError(f"robot '{self.name}' with this tool has no closed-form IK; "
                             "call ik() with a seed for the numerical solver")
        flange = self._flange_target(target)
        if configuration is None:
            assert self.analytic_ik is not None
            return np.atleast_2d(self.analytic_ik(flange))
        if self.analytic_ik_labelled is None:
            raise ModelError(f"robot '{self.name}' has no configuration labels for its IK")
        sols = [q for q, c in self.analytic_ik_labelled(flange) if c == configuration]
        if not sols:
            raise UnreachablePoint(self._target_point(target),
                                   f"no IK solution in configuration {configuration}")
        return np.array(sols)

    def _flange_target(self, target: Any) -> np.ndarray:
        if self.position_only:
            t = np.asarray(target, dtype=float)
            if t.shape == (4, 4):
                t = t[:3, 3]
            return check_array(t, "target", (3,))
        t = check_transform(target, "target")
        return t @ np.linalg.inv(self.tool)

    def _nearest_alias(self, q: np.ndarray, seed: np.ndarray) -> np.ndarray | None:
        """Q + 2πk per joint, nearest the seed inside the limits, or None if impossible.

        The distance to the seed is separable per joint, so each joint picks its own k
        (:meth:`nearest_aliases` for one solution).
        """
        cand = self.nearest_aliases(q, seed)
        return None if np.isnan(cand).any() else cand

    def _aliases(self, q: np.ndarray) -> list[np.ndarray]:
        """Every q + 2πk (per joint) inside the limits."""
        choices = []
        for j, v in enumerate(q):
            lo, hi = self.limits.q_min[j], self.limits.q_max[j]
            k0 = math.ceil((lo - v - 1e-12) / (2 * math.pi))
            k1 = math.floor((hi - v + 1e-12) / (2 * math.pi))
            opts = [v + 2 * math.pi * k for k in range(k0, k1 + 1)]
            if not opts:
                return []
            choices.append(opts)
        grid = np.array(np.meshgrid(*choices, indexing="ij")).reshape(len(q), -1).T
        return list(grid)

    # ------------------------------------------------------------------ dynamics
    def rnea(self, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        """Rigid-body inverse dynamics M q̈ + C q̇ + g (no friction), (dof,) [N·m]."""
        return pin.rnea(self.model, self._data, self._q(q), check_array(qd, "qd", (self.dof,)),
                        check_array(qdd, "qdd", (self.dof,))).copy()

    def rnea_many(self, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        """:meth:`rnea` at many points at once: q, qd, qdd (N, dof) -> τ (N, dof) [N·m].

        The inputs are checked once for the whole batch (the per-point checks of
        :meth:`rnea` cost more than Pinocchio's RNEA itself).
        """
        q = check_array(q, "q", (None, self.dof))
        n = q.shape[0]
        qd = check_array(qd, "qd", (n, self.dof))
        qdd = check_array(qdd, "qdd", (n, self.dof))
        model, data = self.model, self._data
        out = np.empty((n, self.dof))
        for k in range(n):
            out[k] = pin.rnea(model, data, q[k], qd[k], qdd[k])
        return out

    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        """Joint torques including friction, (dof,) [N·m]."""
        qd = check_array(qd, "qd", (self.dof,))
        return self.rnea(q, qd, qdd) + self.friction_torque(qd)

    def mass_matrix(self, q: Any) -> np.ndarray:
        """Joint-space inertia matrix M(q), (dof, dof) [kg·m²], symmetric."""
        m = pin.crba(self.model, self._data, self._q(q))
        return np.triu(m) + np.triu(m, 1).T

    def gravity(self, q: Any) -> np.ndarray:
        """Gravity torque g(q), (dof,) [N·m]."""
        return pin.computeGeneralizedGravity(self.model, self._data, self._q(q)).copy()

    def coriolis(self, q: Any, qd: Any) -> np.ndarray:
        """Coriolis matrix C(q, q̇), (dof, dof), such that C q̇ is the Coriolis torque."""
        return pin.computeCoriolisMatrix(self.model, self._data, self._q(q),
                                         check_array(qd, "qd", (self.dof,))).copy()

    def forward_dynamics(self, q: Any, qd: Any, tau: Any) -> np.ndarray:
        """Joint accelerations from torques (ABA, friction not included), (dof,)."""
        return pin.aba(self.model, self._data, self._q(q), check_array(qd, "qd", (self.dof,)),
                       check_array(tau, "tau", (self.dof,))).copy()

    def friction_torque(self, qd: Any) -> np.ndarray:
        """Friction torque the drives must supply at joint velocity qd, (..., dof) [N·m]."""
        qd = np.asarray(qd, dtype=float)
        if qd.shape[-1] != self.dof:
            raise InvalidInput("qd", f"last axis of length {self.dof}", f"shape {qd.shape}")
        if self._coulomb_viscous is not None:
            # every joint's f_c sign(q̇) + f_v q̇ at once: the per-joint models' own
            # arithmetic, element by element (the same numbers, a sixth of the calls:
            # the planners and checks evaluate friction thousands of times per program)
            fc, fv = self._coulomb_viscous
            return np.asarray(fc * np.sign(qd) + fv * qd)
        out = np.empty_like(qd)
        for j, f in enumerate(self.friction):
            out[..., j] = f.torque(qd[..., j])
        return out

    def friction_bound(self, speed: Any) -> np.ndarray | None:
        """An upper bound of |friction torque| at every joint speed up to ``speed``.

        ``speed``: |q̇| per joint, (..., dof) [rad/s]. Known where every joint is exactly
        Coulomb + viscous (f_c + f_v |q̇|, both ≥ 0); None for other friction families.
        """
        if self._coulomb_viscous is None:
            return None
        fc, fv = self._coulomb_viscous
        return np.asarray(fc + fv * np.abs(np.asarray(speed, dtype=float)))

    def total_mass(self) -> float:
        """Mass of all moving links including the payload [kg]."""
        return float(sum(self.model.inertias[j].mass for j in range(1, self.model.njoints)))



def _body_name(model: pin.Model, joint: int) -> str:
    """Name of the first link (body frame) moved by a joint, else the joint's name."""
    for f in model.frames:
        if f.parentJoint == joint and f.type == pin.FrameType.BODY:
            return str(f.name)
    return str(model.names[joint])
