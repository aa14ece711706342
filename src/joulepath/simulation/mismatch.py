"""True robots that differ from the planning model by stated amounts (model mismatch)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np
import pinocchio as pin

from joulepath.errors import InvalidInput
from joulepath.friction import FrictionModel, Scaled
from joulepath.robot.robot import Payload, Robot


def _per_joint(value: float | Sequence[float], dof: int, name: str,
               positive: bool = True) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (dof,)) if np.ndim(value) == 0 \
        else np.asarray(value, dtype=float)
    if arr.shape != (dof,):
        raise InvalidInput(name, f"a number or {dof} numbers (one per link/joint)",
                           f"shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or (positive and np.any(arr <= 0)):
        raise InvalidInput(name, "positive finite factors", str(arr.tolist()))
    return np.array(arr)


def scale_friction(model: FrictionModel, factor: float) -> FrictionModel:
    """A friction model whose torque is ``factor`` times the given one at every velocity.

    Args:
        model: any friction model.
        factor: the factor (> 0); 1 returns ``model`` itself.

    Returns:
        :class:`~joulepath.friction.Scaled` over ``model`` (the law stays in its class).
    """
    k = float(factor)
    return model if k == 1.0 else Scaled(model, k)


def with_stiction(model: FrictionModel, ratio: float, stribeck_velocity: float = 0.05,
                  ) -> FrictionModel:
    """Add a static (breakaway) peak to a Coulomb-viscous or Stribeck model.

    Args:
        model: the model; Coulomb-viscous becomes Stribeck, a Stribeck model gets its
            static level replaced; other types are returned unchanged.
        ratio: static level as a multiple of the Coulomb level, fs = ratio · fc (≥ 1).
        stribeck_velocity: vs [rad/s] for models that had none.
    """
    if not ratio >= 1.0:
        raise InvalidInput("stiction", "a ratio fs / fc ≥ 1", repr(ratio))
    peaked = model.with_static_peak(ratio, stribeck_velocity)  # the class's own form
    return model if peaked is None else peaked


def perturbed_robot(
    robot: Robot,
    *,
    mass_scale: float | Sequence[float] = 1.0,
    inertia_scale: float | Sequence[float] | None = None,
    friction: Sequence[FrictionModel] | Mapping[str, FrictionModel] | None = None,
    friction_scale: float | Sequence[float] = 1.0,
    stiction: float | None = None,
    stribeck_velocity: float = 0.05,
    payload: Payload | None = None,
    armature: float | Sequence[float] | None = None,
) -> Robot:
    """A *true* robot for simulation that differs from ``robot`` by stated amounts.

    Args:
        robot: the planning model.
        mass_scale: factor on each link's mass (one number or one per link, link j being
            the body moved by joint j), centre of mass unchanged.
        inertia_scale: factor on each link's rotational inertia about its centre of mass;
            default ``mass_scale`` (a uniformly denser link).
        friction: replacement friction models, one per joint or joint name → model
            (joints not named keep theirs); applied before the scaling.
        friction_scale: factor on each joint's friction torque (one or one per joint).
        stiction: if given, fs = stiction · fc on every Coulomb-viscous or Stribeck joint
            (a static peak the planning model may not have; applied before the scaling).
        stribeck_velocity: vs [rad/s] of the stiction peak for Coulomb-viscous joints.
        payload: payload on the flange of the true robot (replaces the planning one).
        armature: rotor inertia reflected to the arm side, n² J_m per joint [kg·m²]
            (Pinocchio's ``armature``: added to the diagonal of M in CRBA, RNEA and ABA);
            replaces the model's. Use it for the planning robot as well to model drives
            whose rotors dominate the wrist inertia.

    Returns:
        The modified robot (same kinematics, limits, drives, tool, sample time).

    Raises:
        InvalidInput: factors of the wrong length or not positive, unknown joint names.
    """
    dof = robot.dof
    ms = _per_joint(mass_scale, dof, "mass_scale")
    ins = ms if inertia_scale is None else _per_joint(inertia_scale, dof, "inertia_scale")
    fs = _per_joint(friction_scale, dof, "friction_scale")
    bare = robot.bare_model
    out = robot
    if armature is not None:
        arm = _per_joint(armature, dof, "armature", positive=False)
        if np.any(arm < 0):
            raise InvalidInput("armature", "non-negative rotor inertias", str(arm.tolist()))
        model = bare.copy()
        model.armature = arm
        out = dataclasses.replace(out, bare_model=model)
        bare = model
    if not (np.all(ms == 1.0) and np.all(ins == 1.0)):
        if bare.njoints - 1 != dof:
            raise InvalidInput("robot", "a serial model with one body per joint",
                               f"{bare.njoints - 1} bodies for {dof} joints")
        model = bare.copy()
        for j in range(1, model.njoints):
            inert = model.inertias[j]
            model.inertias[j] = pin.Inertia(float(inert.mass) * ms[j - 1], inert.lever.copy(),
                                            inert.inertia.copy() * ins[j - 1])
        out = dataclasses.replace(out, bare_model=model)
    models = list(out.friction)
    if friction is not None:
        if isinstance(friction, Mapping):
            names = robot.joint_names
            for name, m in friction.items():
                if name not in names:
                    raise InvalidInput(f"friction.{name}", f"a joint name ({', '.join(names)})",
                                       repr(name))
                models[names.index(name)] = m
        else:
            given = list(friction)
            if len(given) != dof:
                raise InvalidInput("friction", f"{dof} friction models", f"{len(given)}")
            models = given
    if stiction is not None:
        models = [with_stiction(m, float(stiction), stribeck_velocity) for m in models]
    models = [scale_friction(m, fs[j]) for j, m in enumerate(models)]
    out = dataclasses.replace(out, friction=tuple(models))
    if payload is not None:
        out = out.with_tool(payload=payload)
    return out
