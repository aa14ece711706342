"""Closed-form inverse kinematics of ABB-style 6R arms with a spherical wrist.

The arms are described in standard Denavit–Hartenberg parameters
(``A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)``, joint value ``q_i = θ_i − theta_offset_i``), with
the twist pattern of the ABB IRB 1600 / 2400 family::

    α = (−90°, 0°, −90°, +90°, +90°, 0°)

and any ``a1, a2, a3, d1, d4, d6`` and offsets. Joints 2 and 3 are parallel (a planar
shoulder–elbow), and joints 4–6 intersect in the wrist centre (the origin of frames 4 and 5).
The solver also accepts a lateral shoulder offset ``d2 + d3`` and a flange offset ``a6``; it
requires ``a4 = a5 = d5 = 0`` (spherical wrist).

Configuration labels (:class:`Configuration`, in the spirit of ABB's ``cfx``):

* ``front``: the wrist centre lies on the positive side of the joint-1 axis along the frame-1
  x axis, ``(p_wc − o_axis1) · x1 ≥ 0``, i.e. the arm reaches forward over its own shoulder
  offset ``a1`` rather than bending over backwards (ABB "wrist centre in front of axis 1").
* ``elbow_up``: ``(u × f) · z1 > 0`` where ``u`` is the upper arm (joint-2 axis to joint-3
  axis, ABB's "lower arm"), ``f`` the forearm (joint-3 axis to the wrist centre) and ``z1`` the
  joint-2 axis. This is the sign of the home pose of the IRB 1600; for an upright arm in a
  ``front`` configuration it means the elbow is above the shoulder–wrist line (ABB "wrist
  centre above the lower arm"). It is a joint-space label: in a back configuration the same
  label looks mirrored.
* ``wrist_flip``: ``sin(θ5) · sgn(cos(theta_offset5)) < 0`` (``sgn(0) = +1``). For the usual
  offsets 0 and π this is ``q5 < 0`` (ABB "axis 5 negative"); the IRB 1600 home pose lies on
  the boundary, ``q5 = 0``.

Singular cases return one representative instead of a continuum: at the wrist singularity
(``sin θ5 = 0``) ``q4`` is set to ``q4_hint`` and ``q6`` absorbs the rest; at the shoulder
singularity (wrist centre on the joint-1 axis, no lateral offset) ``q1`` is set to
``q1_hint``. Such solutions are labelled ``front=True`` / ``wrist_flip=False``.

One job in about 570 lines: the closed form of one arm family, per target (with the
configuration labels) and vectorised over many targets (the regular cases, for the
placement search's IK maps). Both run on the same reduced arm (``_Arm``) and its checks,
so that the vectorised formulas stay the per-target ones (``tests/test_batch_kinematics.py``
compares them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from joulepath._validation import check_array, check_transform
from joulepath.errors import InvalidInput, UnreachablePoint
from joulepath.kinematics.dh import DHTable

__all__ = [
    "Configuration",
    "ik_position_3dof",
    "ik_position_3dof_batch",
    "ik_spherical_wrist",
    "ik_spherical_wrist_batch",
    "ik_spherical_wrist_labelled",
    "nearest_solution",
    "wrap_angle",
]

_HALF_PI = 0.5 * math.pi
_TWO_PI = 2.0 * math.pi
#: Required twists α_1..α_6 [rad].
_ALPHA_PATTERN = np.array([-_HALF_PI, 0.0, -_HALF_PI, _HALF_PI, _HALF_PI, 0.0])
#: Tolerance on the twists [rad].
_ALPHA_TOL = 1e-9
#: Tolerance on the lengths that must vanish (a4, a5, d5) [m].
_ZERO_LEN_TOL = 1e-12
#: Distances below this count as exactly singular [m]; sin θ5 below it counts as zero.
_SING_TOL = 1e-10
#: Targets this far beyond the reach boundary are clipped onto it [m].
_REACH_TOL = 1e-10
#: Solutions closer than this (every joint, modulo 2π) are duplicates [rad].
_DUP_TOL = 1e-9


@dataclass(frozen=True)
class Configuration:
    """Which branch of the closed-form solution a joint vector belongs to.

    See the module docstring for the exact definitions.

    Attributes:
        front: wrist centre in front of the joint-1 axis (along the frame-1 x axis).
        elbow_up: ``(upper arm × forearm) · z1 > 0``, as in the IRB 1600 home pose.
        wrist_flip: ``sin(θ5) · sgn(cos(theta_offset5)) < 0`` (``q5 < 0`` for offsets 0, π).
    """

    front: bool
    elbow_up: bool
    wrist_flip: bool


def wrap_angle(x: Any) -> Any:
    """Wrap angles to ``(−π, π]``.

    Args:
        x: angle(s) [rad], a float or an array of any shape.

    Returns:
        The wrapped angle(s), same shape (a float for a float).
    """
    w = math.pi - np.mod(math.pi - np.asarray(x, dtype=float), _TWO_PI)
    w = np.where(w <= -math.pi, w + _TWO_PI, w)
    return float(w) if np.ndim(w) == 0 else w


def _rz(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rx(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _check_family(dh: DHTable, name: str, *, spherical_wrist: bool) -> None:
    """Raise :class:`InvalidInput` unless ``dh`` belongs to the supported family."""
    if not isinstance(dh, DHTable):
        raise InvalidInput(name, "a DHTable", type(dh).__name__)
    if dh.convention != "standard":
        raise InvalidInput(f"{name}.convention", "'standard' DH", repr(dh.convention))
    if dh.n != 6:
        raise InvalidInput(name, "a 6-row DH table", f"{dh.n} rows")
    dev = np.abs(wrap_angle(dh.alpha - _ALPHA_PATTERN))
    if np.any(dev > _ALPHA_TOL):
        got = ", ".join(f"{v:.6g}" for v in np.degrees(dh.alpha))
        raise InvalidInput(
            f"{name}.alpha", "twists (-90, 0, -90, 90, 90, 0) degrees", f"({got}) degrees"
        )
    if spherical_wrist:
        for field, i in (("a", 3), ("a", 4), ("d", 4)):
            v = float(getattr(dh, field)[i])
            if abs(v) > _ZERO_LEN_TOL:
                raise InvalidInput(
                    f"{name}.{field}[{i}]", "0 (spherical wrist: a4 = a5 = d5 = 0)", f"{v!r} m"
                )


@dataclass(frozen=True)
class _Arm:
    """Position kinematics of joints 1–3 reduced to a few lengths [m].

    The tracked point is ``p = (a1 c1, a1 s1, d1) + X x1 + Y y1 + e z1`` with
    ``(X, Y) = a2 (c2, s2) + Rz(θ2 + θ3) (wx, wy)`` in frame-1 coordinates.
    """

    a1: float
    d1: float
    a2: float
    wx: float
    wy: float
    e: float
    off: tuple[float, float, float]
    what: str

    @classmethod
    def from_table(cls, dh: DHTable, v3: np.ndarray, what: str) -> _Arm:
        """Reduce joints 1–3, tracking the point ``v3`` given in frame 3 [m]."""
        # Point in frame 2 rotated by θ3: (a3, 0, d3) + Rx(α3) v3.
        w = np.array([dh.a[2], 0.0, dh.d[2]]) + _rx(float(dh.alpha[2])) @ v3
        a2, wx, wy = float(dh.a[1]), float(w[0]), float(w[1])
        if a2 == 0.0 or math.hypot(wx, wy) == 0.0:
            raise InvalidInput(
                "dh", "a2 != 0 and a forearm of non-zero length", "a degenerate arm"
            )
        return cls(
            a1=float(dh.a[0]),
            d1=float(dh.d[0]),
            a2=a2,
            wx=wx,
            wy=wy,
            e=float(dh.d[1] + w[2]),
            off=(float(dh.theta_offset[0]), float(dh.theta_offset[1]),
                 float(dh.theta_offset[2])),
            what=what,
        )


def _solve_arm(
    arm: _Arm, p: np.ndarray, target: np.ndarray, q1_hint: float
) -> list[tuple[float, float, float, bool, bool]]:
    """Every ``(θ1, θ2, θ3, front, elbow_up)`` placing the arm's point at ``p``.

    Raises:
        UnreachablePoint: no solution (``target`` is the point named in the error).
    """
    px, py, pz = float(p[0]), float(p[1]), float(p[2])
    e = arm.e
    r_xy = math.hypot(px, py)
    # Joint 1: (px, py) = Rz(θ1) (A, e) with A = a1 + X.
    shoulder: list[tuple[float, bool]] = []
    if r_xy < _SING_TOL and abs(e) <= _SING_TOL:
        shoulder.append((q1_hint + arm.off[0], True))
    elif r_xy < abs(e) - _REACH_TOL:
        raise UnreachablePoint(
            target,
            f"{arm.what} at {r_xy:.6g} m from the joint-1 axis, inside the "
            f"{abs(e):.6g} m shoulder-offset cylinder",
        )
    else:
        rho = math.sqrt(max((r_xy - abs(e)) * (r_xy + abs(e)), 0.0))
        phi = math.atan2(py, px)
        shoulder.append((phi - math.atan2(e, rho), True))
        if rho > _SING_TOL:
            shoulder.append((phi - math.atan2(e, -rho), False))

    a2 = arm.a2
    l3 = math.hypot(arm.wx, arm.wy)
    beta = math.atan2(arm.wy, arm.wx)
    d_min, d_max = abs(abs(a2) - l3), abs(a2) + l3
    out: list[tuple[float, float, float, bool, bool]] = []
    misses: list[float] = []
    for th1, front in shoulder:
        c1, s1 = math.cos(th1), math.sin(th1)
        x = px * c1 + py * s1 - arm.a1
        y = arm.d1 - pz
        dist = math.hypot(x, y)
        if dist > d_max + _REACH_TOL or dist < d_min - _REACH_TOL:
            misses.append(dist)
            continue
        # Elbow: |(X, Y)|² = a2² + l3² + 2 a2 l3 cos ψ with ψ = θ3 + β; sin ψ from the
        # factored form, accurate near the reach boundaries.
        far = max((d_max - dist) * (d_max + dist), 0.0)
        near = max((dist - d_min) * (dist + d_min), 0.0)
        sin_abs = math.sqrt(far * near) / (2.0 * abs(a2) * l3)
        cos_psi = (dist * dist - a2 * a2 - l3 * l3) / (2.0 * a2 * l3)
        signs = (1.0, -1.0) if sin_abs > 0.0 else (1.0,)
        for sgn in signs:
            psi = math.atan2(sgn * sin_abs, cos_psi)
            th2 = math.atan2(y, x) - math.atan2(l3 * math.sin(psi), a2 + l3 * math.cos(psi))
            th3 = psi - beta
            out.append((th1, th2, th3, front, sgn * a2 > 0.0))
    if not out:
        worst = min(misses, key=lambda dd: min(abs(dd - d_min), abs(dd - d_max)))
        kind = "beyond reach" if worst > d_max else "too close"
        raise UnreachablePoint(
            target,
            f"{kind}: {arm.what} at distance {worst:.6g} m from the shoulder (joint-2 axis), "
            f"arm reaches {d_min:.6g}–{d_max:.6g} m",
        )
    return out


def _r03(dh: DHTable, th1: float, th2: float, th3: float) -> np.ndarray:
    al = dh.alpha
    return (
        _rz(th1) @ _rx(float(al[0])) @ _rz(th2) @ _rx(float(al[1])) @ _rz(th3)
        @ _rx(float(al[2]))
    )


def _unique_rows(qs: np.ndarray) -> list[int]:
    """Indices of the rows of ``qs`` (K, n) that differ (modulo 2π) from every earlier kept row."""
    gap = np.max(np.abs(wrap_angle(qs[:, None, :] - qs[None, :, :])), axis=2)
    kept: list[int] = []
    for i in range(qs.shape[0]):
        if all(gap[i, j] > _DUP_TOL for j in kept):
            kept.append(i)
    return kept


def ik_spherical_wrist_labelled(
    dh: DHTable,
    flange_in_base: Any,
    *,
    q1_hint: float = 0.0,
    q4_hint: float = 0.0,
) -> list[tuple[np.ndarray, Configuration]]:
    """All joint vectors placing the flange at a pose, with their configuration labels.

    Args:
        dh: standard DH table of the family described in the module docstring (6 rows).
        flange_in_base: pose of frame 6 in the base frame, shape (4, 4) [m].
        q1_hint: ``q1`` [rad] to use at the shoulder singularity (wrist centre on axis 1).
        q4_hint: ``q4`` [rad] to use at the wrist singularity (``sin θ5 = 0``).

    Returns:
        Up to 8 pairs ``(q, configuration)``; each ``q`` has shape (6,) [rad], wrapped to
        ``(−π, π]``. Order: front before back, elbow up before down, no flip before flip
        (as far as those branches exist). Never empty.

    Raises:
        InvalidInput: the table is not of the supported family, or the pose is not a proper
            rigid transform.
        UnreachablePoint: the wrist centre is out of the arm's reach (the error names the
            flange position).
    """
    _check_family(dh, "dh", spherical_wrist=True)
    t = check_transform(flange_in_base, "flange_in_base")
    q1h = float(check_array(q1_hint, "q1_hint", ()))
    q4h = float(check_array(q4_hint, "q4_hint", ()))
    rot = t[:3, :3]
    target = t[:3, 3]
    wrist_centre = target - rot @ np.array([dh.a[5], 0.0, dh.d[5]])
    arm = _Arm.from_table(dh, np.array([0.0, 0.0, float(dh.d[3])]), "wrist centre")
    arm_sols = _solve_arm(arm, wrist_centre, target, q1h)

    off = dh.theta_offset
    al4, al5 = float(dh.alpha[3]), float(dh.alpha[4])
    flip_sign = 1.0 if math.cos(float(off[4])) >= 0.0 else -1.0
    sols: list[tuple[np.ndarray, Configuration]] = []
    for th1, th2, th3, front, elbow_up in arm_sols:
        r36 = _r03(dh, th1, th2, th3).T @ rot
        # z6 in frame 3 is (c4 s5, s4 s5, -c5) for α4 = α5 = +90°.
        c5 = -r36[2, 2]
        s5_abs = math.hypot(r36[0, 2], r36[1, 2])
        wrists: list[tuple[float, float, bool]] = []
        if s5_abs < _SING_TOL:
            wrists.append((q4h + float(off[3]), 0.0 if c5 > 0.0 else math.pi, False))
        else:
            for sgn in (flip_sign, -flip_sign):
                th4 = math.atan2(sgn * r36[1, 2], sgn * r36[0, 2])
                th5 = math.atan2(sgn * s5_abs, c5)
                wrists.append((th4, th5, sgn * flip_sign < 0.0))
        for th4, th5, flip in wrists:
            m = (_rz(th4) @ _rx(al4) @ _rz(th5) @ _rx(al5)).T @ r36
            th6 = math.atan2(m[1, 0], m[0, 0])
            theta = np.array([th1, th2, th3, th4, th5, th6])
            q = wrap_angle(theta - off)
            sols.append((q, Configuration(front=front, elbow_up=elbow_up, wrist_flip=flip)))
    return [sols[i] for i in _unique_rows(np.array([q for q, _ in sols]))]


def ik_spherical_wrist(
    dh: DHTable,
    flange_in_base: Any,
    *,
    q1_hint: float = 0.0,
    q4_hint: float = 0.0,
) -> np.ndarray:
    """All joint vectors placing the flange at a pose.

    Args:
        dh: standard DH table of the family described in the module docstring (6 rows).
        flange_in_base: pose of frame 6 in the base frame, shape (4, 4) [m].
        q1_hint: ``q1`` [rad] to use at the shoulder singularity (wrist centre on axis 1).
        q4_hint: ``q4`` [rad] to use at the wrist singularity (``sin θ5 = 0``).

    Returns:
        Solutions, shape (K, 6) with 1 ≤ K ≤ 8 [rad], wrapped to ``(−π, π]``, in the order of
        :func:`ik_spherical_wrist_labelled`.

    Raises:
        InvalidInput: the table is not of the supported family, or the pose is not a proper
            rigid transform.
        UnreachablePoint: the wrist centre is out of the arm's reach.
    """
    sols = ik_spherical_wrist_labelled(dh, flange_in_base, q1_hint=q1_hint, q4_hint=q4_hint)
    return np.array([q for q, _ in sols])


def ik_position_3dof(dh3: DHTable, point: Any, *, q1_hint: float = 0.0) -> np.ndarray:
    """Joints 1–3 placing the flange origin at a point, with joints 4–6 locked at 0.

    This is the simplified 3-DOF model: with ``q4 = q5 = q6 = 0`` the frame-6 origin is fixed
    in frame 3 (for the IRB 1600, on the frame-3 z axis at ``d4 + d6``; in general wherever
    rows 4–6 put it, including ``a3 ≠ 0`` and any offsets).

    Args:
        dh3: the full 6-row standard DH table of the family (rows 4–6 only set where the
            locked wrist puts the flange; they need not form a spherical wrist).
        point: target position of the frame-6 origin in the base frame, shape (3,) [m].
        q1_hint: ``q1`` [rad] to use when the point is on the joint-1 axis (no lateral offset).

    Returns:
        Solutions ``(q1, q2, q3)``, shape (K, 3) with 1 ≤ K ≤ 4 [rad], wrapped to ``(−π, π]``;
        order: front elbow-up, front elbow-down, back elbow-up, back elbow-down (as exist).

    Raises:
        InvalidInput: the table is not of the supported family, or ``point`` is not (3,).
        UnreachablePoint: the point is out of reach.
    """
    _check_family(dh3, "dh3", spherical_wrist=False)
    p = check_array(point, "point", (3,))
    q1h = float(check_array(q1_hint, "q1_hint", ()))
    # Frame-6 origin in frame 3 with q4 = q5 = q6 = 0: product of rows 4–6.
    rot = np.eye(3)
    v3 = np.zeros(3)
    for i in (3, 4, 5):
        rz = _rz(float(dh3.theta_offset[i]))
        v3 = v3 + rot @ (rz @ np.array([dh3.a[i], 0.0, dh3.d[i]]))
        rot = rot @ rz @ _rx(float(dh3.alpha[i]))
    arm = _Arm.from_table(dh3, v3, "flange")
    sols = _solve_arm(arm, p, p, q1h)
    off = dh3.theta_offset[:3]
    qs = wrap_angle(np.array([[t1, t2, t3] for t1, t2, t3, _, _ in sols]) - off)
    return np.asarray(qs[_unique_rows(qs)])


def nearest_solution(solutions: Any, seed: Any, weights: Any = None) -> np.ndarray:
    """The solution closest to a seed, comparing angles modulo 2π.

    The distance is ``Σ w_i δ_i²`` with ``δ_i`` the difference wrapped to ``(−π, π]``. The
    chosen solution is returned unwrapped to lie within π of the seed in every joint, so that
    tracking a path by seeding with the previous solution has no 2π jumps.

    Args:
        solutions: candidate joint vectors, shape (K, n) [rad], K ≥ 1.
        seed: reference joint vector, shape (n,) [rad].
        weights: non-negative per-joint weights, shape (n,); ``None`` for all ones.

    Returns:
        ``seed + δ`` for the nearest solution, shape (n,) [rad] (equal to that solution
        modulo 2π).

    Raises:
        InvalidInput: wrong shapes, no solutions, or negative weights.
    """
    sol = check_array(solutions, "solutions", (None, None))
    if sol.shape[0] == 0:
        raise InvalidInput("solutions", "at least one solution", "an empty array")
    n = sol.shape[1]
    s = check_array(seed, "seed", (n,))
    if weights is None:
        w = np.ones(n)
    else:
        w = check_array(weights, "weights", (n,))
        if np.any(w < 0.0):
            raise InvalidInput("weights", "non-negative weights", str(w))
    delta = wrap_angle(sol - s)
    best = int(np.argmin((delta * delta) @ w))
    return np.asarray(s + delta[best], dtype=float)


# ---------------------------------------------------------------------- vectorised
def _rz_t(m: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Rz(t)ᵀ m for stacks of 3-row blocks m (..., 3, k) and angles t (...)."""
    c, s = np.cos(t)[..., None], np.sin(t)[..., None]
    return np.stack([c * m[..., 0, :] + s * m[..., 1, :], c * m[..., 1, :] - s * m[..., 0, :],
                     m[..., 2, :]], axis=-2)


def _rx_t(m: np.ndarray, alpha: float) -> np.ndarray:
    """Rx(alpha)ᵀ m for stacks of 3-row blocks m (..., 3, k)."""
    c, s = math.cos(alpha), math.sin(alpha)
    return np.stack([m[..., 0, :], c * m[..., 1, :] + s * m[..., 2, :],
                     c * m[..., 2, :] - s * m[..., 1, :]], axis=-2)


def _solve_arm_batch(arm: _Arm, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_solve_arm` for many points at once, regular cases only.

    Args:
        arm: the reduced arm.
        p: tracked-point targets, (N, 3) [m].

    Returns:
        ``theta``: (N, 4, 3) [rad] in the order front elbow-up, front elbow-down, back
        elbow-up, back elbow-down (branch labels as :func:`_solve_arm`'s, for ``a2 > 0``;
        swapped elbow labels for ``a2 < 0``), NaN where the branch does not reach;
        ``regular``: (N,) False where :func:`_solve_arm` takes a special case (shoulder
        singularity, a branch on a reach boundary, a single solution per pair), so that
        the rows there are not to be trusted.
    """
    px, py, pz = p[:, 0], p[:, 1], p[:, 2]
    e = arm.e
    r_xy = np.hypot(px, py)
    rho = np.sqrt(np.maximum((r_xy - abs(e)) * (r_xy + abs(e)), 0.0))
    phi = np.arctan2(py, px)
    th1 = np.stack([phi - np.arctan2(e, rho), phi - np.arctan2(e, -rho)], axis=1)  # (N, 2)
    regular = (rho > _SING_TOL) & (r_xy >= abs(e) - _REACH_TOL)
    a2 = arm.a2
    l3 = math.hypot(arm.wx, arm.wy)
    beta = math.atan2(arm.wy, arm.wx)
    d_min, d_max = abs(abs(a2) - l3), abs(a2) + l3
    c1, s1 = np.cos(th1), np.sin(th1)
    x = px[:, None] * c1 + py[:, None] * s1 - arm.a1
    y = arm.d1 - pz[:, None]
    y = np.broadcast_to(y, x.shape)
    dist = np.hypot(x, y)
    reach = (dist <= d_max + _REACH_TOL) & (dist >= d_min - _REACH_TOL)
    far = np.maximum((d_max - dist) * (d_max + dist), 0.0)
    near = np.maximum((dist - d_min) * (dist + d_min), 0.0)
    sin_abs = np.sqrt(far * near) / (2.0 * abs(a2) * l3)
    cos_psi = (dist * dist - a2 * a2 - l3 * l3) / (2.0 * a2 * l3)
    # A branch that reaches with sin ψ = 0 has one elbow solution: a special case.
    regular &= np.all(~reach | (sin_abs > 0.0), axis=1)
    out = np.full((p.shape[0], 4, 3), np.nan)
    base = np.arctan2(y, x)
    for i in range(2):
        for k, sgn in enumerate((1.0, -1.0)):
            psi = np.arctan2(sgn * sin_abs[:, i], cos_psi[:, i])
            th2 = base[:, i] - np.arctan2(l3 * np.sin(psi), a2 + l3 * np.cos(psi))
            col = np.stack([th1[:, i], th2, psi - beta], axis=1)
            out[:, 2 * i + k] = np.where(reach[:, i, None], col, np.nan)
    return out, regular


def ik_spherical_wrist_batch(dh: DHTable, flange_in_base: Any) -> tuple[np.ndarray, np.ndarray]:
    """Every branch of :func:`ik_spherical_wrist` for many poses at once.

    The same formulas as the per-pose solver, evaluated in numpy over the whole array.
    Special cases (wrist, shoulder or elbow singular, a pose on a reach boundary) are not
    resolved: they are flagged, and callers solve those poses with the per-pose solver.

    Args:
        dh: standard DH table of the family described in the module docstring (6 rows).
        flange_in_base: flange poses in the base frame, (N, 4, 4) [m] (not checked for
            rigidity: callers pass poses built from rotation matrices).

    Returns:
        ``q``: (N, 8, 6) [rad], wrapped to ``(−π, π]``, branch ``2 a + w`` with ``a`` the
        arm branch of :func:`_solve_arm_batch` and ``w`` = 0 no wrist flip, 1 flip (the
        per-pose solver's order); NaN rows where a branch does not reach.
        ``regular``: (N,) False where the per-pose solver would take a special case.

    Raises:
        InvalidInput: the table is not of the supported family.
    """
    _check_family(dh, "dh", spherical_wrist=True)
    t = np.asarray(flange_in_base, dtype=float)
    if t.ndim != 3 or t.shape[1:] != (4, 4):
        raise InvalidInput("flange_in_base", "an array of shape (N, 4, 4)", f"shape {t.shape}")
    rot = t[:, :3, :3]
    wrist_centre = t[:, :3, 3] - rot @ np.array([dh.a[5], 0.0, dh.d[5]])
    arm = _Arm.from_table(dh, np.array([0.0, 0.0, float(dh.d[3])]), "wrist centre")
    th_arm, regular = _solve_arm_batch(arm, wrist_centre)        # (N, 4, 3)
    al = [float(a) for a in dh.alpha]
    # Columns x6, z6 of R36 = R03ᵀ R, applying the factors of R03 = Π Rz(θi) Rx(αi) one
    # at a time; the shoulder angle is shared by the two elbow branches of each side.
    cols = np.broadcast_to(rot[:, None, :, ::2], (rot.shape[0], 2, 3, 2))
    cols = _rx_t(_rz_t(cols, th_arm[:, ::2, 0]), al[0])                   # (N, 2, 3, 2)
    r36 = np.repeat(cols, 2, axis=1)                                      # (N, 4, 3, 2)
    for i in (1, 2):
        r36 = _rx_t(_rz_t(r36, th_arm[..., i]), al[i])
    c5 = -r36[..., 2, 1]
    s5_abs = np.hypot(r36[..., 0, 1], r36[..., 1, 1])
    reached = ~np.isnan(th_arm[..., 0])
    regular &= np.all(~reached | (s5_abs >= _SING_TOL), axis=1)
    off = dh.theta_offset
    flip_sign = 1.0 if math.cos(float(off[4])) >= 0.0 else -1.0
    n = t.shape[0]
    theta = np.full((n, 8, 6), np.nan)
    x6 = r36[..., :, :1]                                          # x6 in frame 3
    for w, sgn in enumerate((flip_sign, -flip_sign)):
        th4 = np.arctan2(sgn * r36[..., 1, 1], sgn * r36[..., 0, 1])
        th5 = np.arctan2(sgn * s5_abs, c5)
        m = _rx_t(_rz_t(_rx_t(_rz_t(x6, th4), al[3]), th5), al[4])
        th6 = np.arctan2(m[..., 1, 0], m[..., 0, 0])
        theta[:, w::2] = np.concatenate(
            [th_arm, th4[..., None], th5[..., None], th6[..., None]], axis=-1)
    q = np.where(np.isnan(theta), np.nan, wrap_angle(np.nan_to_num(theta) - off))
    return q, regular


def ik_position_3dof_batch(dh3: DHTable, points: Any) -> tuple[np.ndarray, np.ndarray]:
    """Every branch of :func:`ik_position_3dof` for many points at once.

    Args:
        dh3: the full 6-row standard DH table of the family (see :func:`ik_position_3dof`).
        points: frame-6 origin targets, (N, 3) [m].

    Returns:
        ``q``: (N, 4, 3) [rad], wrapped to ``(−π, π]``, in the per-point solver's order
        (front elbow-up, front elbow-down, back elbow-up, back elbow-down), NaN rows where
        a branch does not reach; ``regular``: (N,) False where the per-point solver would
        take a special case (callers solve those points with it).

    Raises:
        InvalidInput: the table is not of the supported family, or ``points`` is not (N, 3).
    """
    _check_family(dh3, "dh3", spherical_wrist=False)
    p = check_array(points, "points", (None, 3))
    rot = np.eye(3)
    v3 = np.zeros(3)
    for i in (3, 4, 5):
        rz = _rz(float(dh3.theta_offset[i]))
        v3 = v3 + rot @ (rz @ np.array([dh3.a[i], 0.0, dh3.d[i]]))
        rot = rot @ rz @ _rx(float(dh3.alpha[i]))
    arm = _Arm.from_table(dh3, v3, "flange")
    th, regular = _solve_arm_batch(arm, p)
    q = np.where(np.isnan(th), np.nan, wrap_angle(np.nan_to_num(th) - dh3.theta_offset[:3]))
    return q, regular
