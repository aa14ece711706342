"""Friction of a joint along a path when it is at rest: one definition for every consumer.

Two kinds of standstill occur along a path q(s) traversed at path speed ṡ:

* **The joint does not move along the path**: its whole motion along the path is below
  the resolution (:func:`resting_joints`: a locked wrist joint of a 6-DOF robot on a
  constant-orientation path, where inverse kinematics leaves q' ≈ 1e-14 of rounding
  noise, or 1e-6 where the URDF rounds its angles); a
  :class:`~joulepath.joint_path.JointPath` holds such a joint's q' and q'' at exactly 0,
  so every consumer sees it alike. Pointwise, |q'(s)| and |q''(s)| both below
  :data:`REST_TOL` count as rest too. Its speed q' ṡ is
  noise, and the sign of that noise must not decide its friction: the joint holds what
  the rigid-body torque needs within stiction, so friction is **0** for planning
  (the drive supplies the rigid-body torque; static friction can only help it hold).
  Without this, a joint at |q̇| ≈ 1e-14 gets ±F_c flipping hundreds of times along the
  path and is charged friction work and copper loss it never does.
* **The path is at rest** (ṡ = 0, a rest-to-rest end) while the joint does move along
  the path: friction is the **one-sided limit** from inside the interval, in the
  direction of q' + side · h · q'' (``side = +1`` the interval after the node, −1 the one
  before, 0 the direction of q' alone), h a tiny step in s. The drive must break away
  from static friction to start, and is still overcoming it when it stops; sign(0) = 0
  would lose that friction work at first order in Δs.

Every planner, the evaluator (:mod:`joulepath.dynamics.path_dynamics`), the DP
certificate, the time-optimal passes, the independent check and the trajectory sampler
call :func:`path_friction` (NumPy) or :func:`friction_direction` (the NLP's sign pattern).
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: |q'| [rad/m] and |q''| [rad/m²] at or below which a joint does not move along the path.
#: IK rounding noise is ~1e-14; a joint that moves at all has |q'| ≫ 1e-9 (1e-9 rad/m at
#: 1 m/s is 1e-9 rad/s, below any encoder's resolution).
REST_TOL = 1e-9

#: Speed scale standing in for 0 when friction is taken as the one-sided limit from the
#: moving side: small enough that viscous terms vanish, non-zero so that sign() is defined.
CREEP_SPEED = 1e-12

#: A joint whose whole motion along the path stays within this angle [rad] does not move
#: along it (about one count of a 22-bit encoder, 2π / 2²² = 1.5e-6 rad).
ANGLE_RESOLUTION = 1e-6
#: ... or within this fraction of the path's largest joint motion: the model cannot
#: resolve it either. A URDF that writes π/2 as 1.5708 (3.7e-6 rad off) makes the
#: UR5-like arm's resting pan and wrist joints "move" 1.5e-6 rad on a 0.25 m line on
#: which joint 3 turns 0.67 rad; the q' of that drift (6e-6 rad/m) flipped the sign of
#: their friction along the path.
RELATIVE_RESOLUTION = 1e-5


def resting_joints(q: np.ndarray) -> np.ndarray:
    """Joints that do not move along a path, judged on the whole path, (dof,) bool.

    A joint rests when its range of motion max(q) − min(q) is at most
    :data:`ANGLE_RESOLUTION` or :data:`RELATIVE_RESOLUTION` times the largest range of
    any joint: a rule on the scale of the path, not a threshold on q' and q'' at each
    point (which rounding in a URDF exceeds while the joint still does not move).

    Args:
        q: joint angles along the path, (N, dof) [rad].
    """
    q = np.asarray(q, dtype=float)
    span = np.ptp(q, axis=0) if q.shape[0] else np.zeros(q.shape[1])
    largest = float(span.max(initial=0.0))
    return np.asarray(span <= max(ANGLE_RESOLUTION, RELATIVE_RESOLUTION * largest))


def stationary(dq: np.ndarray, ddq: np.ndarray | None = None) -> np.ndarray:
    """Whether a joint does not move along the path, same shape as ``dq``.

    Args:
        dq: q'(s), (..., dof) [rad/m].
        ddq: q''(s), same shape [rad/m²]; None to decide on q' alone.
    """
    dq = np.asarray(dq, dtype=float)
    out = np.abs(dq) <= REST_TOL
    if ddq is not None:
        out &= np.abs(np.asarray(ddq, dtype=float)) <= REST_TOL
    return np.asarray(out)


def friction_direction(dq: np.ndarray, ddq: np.ndarray, side: int, h: float) -> np.ndarray:
    """sign(q̇) as seen from an interval, 0 for joints that do not move along the path.

    Args:
        dq: q'(s), (..., dof) [rad/m].
        ddq: q''(s), same shape [rad/m²].
        side: +1 the interval after the point, −1 the one before, 0 q' alone.
        h: step in s for the one-sided direction q' + side h q'' [m].

    Returns:
        Signs in {−1, 0, 1}, same shape.
    """
    dq = np.asarray(dq, dtype=float)
    ddq = np.asarray(ddq, dtype=float)
    return np.where(stationary(dq, ddq), 0.0, np.sign(dq + side * h * ddq))


def path_friction(robot: Any, dq: np.ndarray, ddq: np.ndarray | None, sd: np.ndarray, *,
                  side: int = 0, h: float = 0.0, one_sided: bool = True) -> np.ndarray:
    """Friction torque the drives supply at q̇ = q' ṡ, with the at-rest convention.

    Args:
        robot: anything with ``friction_torque(qd) -> (..., dof)`` (a
            :class:`~joulepath.robot.Robot`).
        dq: q'(s), (..., dof) [rad/m].
        ddq: q''(s), same shape [rad/m²] (None: decide standstill on q' alone and take
            the one-sided direction from q').
        sd: path speed ṡ ≥ 0, (...) [m/s].
        side: at ṡ = 0, the interval the one-sided limit comes from (see module
            docstring): +1 after, −1 before, 0 the direction of q'.
        h: step in s for that direction [m].
        one_sided: False to take friction at q̇ = 0 where ṡ = 0 (a sampled trajectory's
            rest instant, where the stored torque is the state's, not a limit).

    Returns:
        τ_f, (..., dof) [N·m]: 0 for joints that do not move along the path.
    """
    dq = np.asarray(dq, dtype=float)
    sd = np.asarray(sd, dtype=float)
    qd = dq * sd[..., None]
    rest = sd <= 0.0
    if one_sided and rest.any():
        direction = dq if ddq is None or side == 0 else dq + side * h * np.asarray(ddq)
        qd = np.where(rest[..., None], direction * CREEP_SPEED, qd)
    tau = np.asarray(robot.friction_torque(qd), dtype=float)
    return np.where(stationary(dq, ddq), 0.0, tau)


def trajectory_friction(robot: Any, qd: np.ndarray, qdd: np.ndarray, sd: np.ndarray,
                        sdd: np.ndarray) -> np.ndarray:
    """Friction at sampled states when only the time derivatives are known, (M, dof) [N·m].

    For a re-check that has the trajectory but not the path: where ṡ > 0,
    q' = q̇ / ṡ and q'' = (q̈ − q' s̈) / ṡ² decide whether a joint moves along the path
    (as :func:`path_friction` does from q', q''); where ṡ = 0 friction is taken at q̇
    as given.

    Args:
        robot: as in :func:`path_friction`.
        qd: joint velocities, (M, dof) [rad/s].
        qdd: joint accelerations, (M, dof) [rad/s²].
        sd: path speeds, (M,) [m/s].
        sdd: path accelerations, (M,) [m/s²].
    """
    qd = np.asarray(qd, dtype=float)
    qdd = np.asarray(qdd, dtype=float)
    sd = np.asarray(sd, dtype=float)
    sdd = np.asarray(sdd, dtype=float)
    moving = (sd > 0)[:, None]
    safe = np.where(sd > 0, sd, 1.0)[:, None]
    dq = np.where(moving, qd / safe, np.inf)
    ddq = np.where(moving, (qdd - np.where(moving, dq, 0.0) * sdd[:, None]) / safe**2, np.inf)
    tau = np.asarray(robot.friction_torque(qd), dtype=float)
    return np.where(stationary(dq, ddq), 0.0, tau)
