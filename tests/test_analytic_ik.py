"""Closed-form IK of spherical-wrist 6R arms, checked against an independent DH product."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from joulepath.errors import InvalidInput, UnreachablePoint
from joulepath.kinematics.analytic_ik import (
    Configuration,
    ik_position_3dof,
    ik_spherical_wrist,
    ik_spherical_wrist_labelled,
    nearest_solution,
    wrap_angle,
)
from joulepath.kinematics.dh import IRB1600_DH, DHTable, dh_transforms

D90 = math.pi / 2
# Thesis table 3.2, ABB IRB 1600-6/1.2: (a, alpha, d, theta offset), m and rad.
IRB1600_ROWS = np.array(
    [
        [0.150, -D90, 0.4865, 0.0],
        [0.475, 0.0, 0.0, -D90],
        [0.0, -D90, 0.0, 0.0],
        [0.0, D90, 0.600, 0.0],
        [0.0, D90, 0.0, math.pi],
        [0.0, 0.0, 0.065, 0.0],
    ]
)
# IRB 2400-like arm with a forearm offset a3 and arbitrary offsets.
A3_ROWS = np.array(
    [
        [0.100, -D90, 0.615, 0.3],
        [0.705, 0.0, 0.0, -D90 + 0.2],
        [0.135, -D90, 0.0, -0.4],
        [0.0, D90, 0.755, 0.7],
        [0.0, D90, 0.0, math.pi - 0.1],
        [0.0, 0.0, 0.085, 1.1],
    ]
)
# Same family with a lateral shoulder offset (d2 + d3), a negative a2 and a flange offset a6.
OFFSET_ROWS = np.array(
    [
        [-0.080, -D90, 0.500, -0.5],
        [-0.600, 0.0, 0.070, 0.9],
        [0.040, -D90, 0.050, 0.2],
        [0.0, D90, 0.520, -1.0],
        [0.0, D90, 0.0, 0.0],
        [0.030, 0.0, 0.090, 0.4],
    ]
)


def table(rows: np.ndarray) -> DHTable:
    return DHTable.from_rows(rows.tolist())


# --------------------------------------------------------------------------- oracle


def fk_frames(rows: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Standard DH frames, batched: q (m, n) -> (m, n + 1, 4, 4), written out element-wise."""
    q = np.atleast_2d(q)
    m, n = q.shape
    out = np.zeros((m, n + 1, 4, 4))
    out[:, 0] = np.eye(4)
    for i in range(n):
        a, al, d, off = rows[i]
        th = q[:, i] + off
        ct, st, ca, sa = np.cos(th), np.sin(th), math.cos(al), math.sin(al)
        link = np.zeros((m, 4, 4))
        link[:, 0, 0], link[:, 0, 1], link[:, 0, 2], link[:, 0, 3] = ct, -st * ca, st * sa, a * ct
        link[:, 1, 0], link[:, 1, 1], link[:, 1, 2], link[:, 1, 3] = st, ct * ca, -ct * sa, a * st
        link[:, 2, 1], link[:, 2, 2], link[:, 2, 3] = sa, ca, d
        link[:, 3, 3] = 1.0
        out[:, i + 1] = np.einsum("mij,mjk->mik", out[:, i], link)
    return out


def fk(rows: np.ndarray, q: np.ndarray) -> np.ndarray:
    return fk_frames(rows, q)[:, -1]


def rot_angle(r1: np.ndarray, r2: np.ndarray) -> np.ndarray:
    """Angle of r1^T r2, accurate near zero; batched over leading axes."""
    m = np.swapaxes(r1, -1, -2) @ r2
    v = np.stack([m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0],
                  m[..., 1, 0] - m[..., 0, 1]], axis=-1)
    tr = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    return np.arctan2(0.5 * np.linalg.norm(v, axis=-1), 0.5 * (tr - 1.0))


def angdiff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs((np.asarray(a) - b + np.pi) % (2 * np.pi) - np.pi)


def singular_distance(rows: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Distance of each q (m, 6) from the wrist, shoulder and elbow singularities."""
    frames = fk_frames(rows, q)
    th5 = q[:, 4] + rows[4, 3]
    wrist = np.abs(np.sin(th5))
    wc = frames[:, 4, :3, 3]
    z1 = frames[:, 1, :3, 2]
    lateral = rows[1, 2] + rows[2, 2]
    shoulder = np.abs(np.hypot(wc[:, 0], wc[:, 1]) - abs(lateral))
    upper = frames[:, 2, :3, 3] - frames[:, 1, :3, 3]
    fore = wc - frames[:, 2, :3, 3]
    cross = np.einsum("mi,mi->m", np.cross(upper, fore), z1)
    elbow = np.abs(cross) / (np.linalg.norm(upper, axis=1) * np.linalg.norm(fore, axis=1))
    return np.minimum(np.minimum(wrist, shoulder), elbow)


def oracle_labels(rows: np.ndarray, q: np.ndarray) -> list[Configuration]:
    """The documented configuration labels of each q (m, 6), from the oracle's frames."""
    f = fk_frames(rows, q)
    wc = f[:, 4, :3, 3]
    x1, z1 = f[:, 1, :3, 0], f[:, 1, :3, 2]
    upper = f[:, 2, :3, 3] - f[:, 1, :3, 3]
    fore = wc - f[:, 2, :3, 3]
    front = np.einsum("mi,mi->m", wc, x1) >= 0.0
    elbow_up = np.einsum("mi,mi->m", np.cross(upper, fore), z1) > 0.0
    sgn = 1.0 if math.cos(rows[4, 3]) >= 0 else -1.0
    flip = np.sin(q[:, 4] + rows[4, 3]) * sgn < 0.0
    return [Configuration(bool(a), bool(b), bool(c)) for a, b, c in zip(front, elbow_up, flip,
                                                                          strict=True)]


# --------------------------------------------------------------------------- FK / DH


def test_oracle_home_pose_matches_the_thesis() -> None:
    t = fk(IRB1600_ROWS, np.zeros((1, 6)))[0]
    np.testing.assert_allclose(t[:3, 3], [0.815, 0.0, 0.9615], atol=1e-12)
    np.testing.assert_allclose(t[:3, 2], [1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(t[:3, 0], [0.0, 0.0, -1.0], atol=1e-12)


def test_dh_transforms_standard_matches_oracle() -> None:
    rng = np.random.default_rng(1)
    for rows in (IRB1600_ROWS, A3_ROWS, OFFSET_ROWS):
        q = rng.uniform(-np.pi, np.pi, 6)
        np.testing.assert_allclose(dh_transforms(table(rows), q), fk_frames(rows, q[None])[0],
                                   atol=1e-13)
    np.testing.assert_allclose(IRB1600_DH.a, IRB1600_ROWS[:, 0])
    np.testing.assert_allclose(dh_transforms(IRB1600_DH, np.zeros(6))[-1],
                               fk(IRB1600_ROWS, np.zeros((1, 6)))[0], atol=1e-13)


def _rx(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _rz(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _tx(x: float) -> np.ndarray:
    t = np.eye(4)
    t[0, 3] = x
    return t


def _tz(z: float) -> np.ndarray:
    t = np.eye(4)
    t[2, 3] = z
    return t


def test_dh_transforms_modified_matches_hand_product() -> None:
    rows = [(0.0, 0.0, 0.3, 0.1), (0.2, -D90, 0.05, -0.3), (0.4, 0.5, -0.1, 0.0)]
    dh = DHTable.from_rows(rows, convention="modified")
    q = np.array([0.7, -1.2, 2.5])
    frames = dh_transforms(dh, q)
    t = np.eye(4)
    np.testing.assert_allclose(frames[0], t)
    for i, (a, al, d, off) in enumerate(rows):
        t = t @ _rx(al) @ _tx(a) @ _rz(q[i] + off) @ _tz(d)
        np.testing.assert_allclose(frames[i + 1], t, atol=1e-14)
    # Craig's frame 1 with α0 = a0 = 0 is a pure rotation about base z plus d1.
    np.testing.assert_allclose(frames[1][:3, 3], [0.0, 0.0, 0.3], atol=1e-15)


def test_dhtable_validation() -> None:
    with pytest.raises(InvalidInput, match="alpha"):
        DHTable(np.zeros(3), np.zeros(2), np.zeros(3), np.zeros(3))
    bad: Any = "craig"
    with pytest.raises(InvalidInput, match="convention"):
        DHTable(np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), bad)
    with pytest.raises(InvalidInput, match="rows"):
        DHTable.from_rows([(0.0, 0.0, 0.0)])
    assert not IRB1600_DH.a.flags.writeable
    assert IRB1600_DH.n == 6


# --------------------------------------------------------------------------- 6-DOF IK


def _check_roundtrip(rows: np.ndarray, n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    dh = table(rows)
    q_true = rng.uniform(-np.pi, np.pi, (n, 6))
    targets = fk(rows, q_true)
    regular = singular_distance(rows, q_true) > 1e-6
    counts = []
    for k in range(n):
        labelled = ik_spherical_wrist_labelled(dh, targets[k])
        sols = np.array([q for q, _ in labelled])
        assert 1 <= len(sols) <= 8
        assert np.all(np.isfinite(sols))
        assert np.all(sols > -np.pi) and np.all(sols <= np.pi)
        np.testing.assert_array_equal(ik_spherical_wrist(dh, targets[k]), sols)
        got = fk(rows, sols)
        pos_err = np.linalg.norm(got[:, :3, 3] - targets[k, :3, 3], axis=1)
        rot_err = rot_angle(got[:, :3, :3], targets[k, :3, :3])
        assert pos_err.max() < 1e-9, (k, pos_err)
        assert rot_err.max() < 1e-9, (k, rot_err)
        assert [cfg for _, cfg in labelled] == oracle_labels(rows, sols), k
        if regular[k]:
            match = np.max(angdiff(sols, q_true[k]), axis=1)
            assert match.min() < 1e-8, (k, q_true[k], sols)
            assert len({cfg for _, cfg in labelled}) == len(labelled)
            counts.append(len(sols))
    assert regular.sum() > 0.9 * n
    assert max(counts) == 8


def test_ik_roundtrip_irb1600() -> None:
    _check_roundtrip(IRB1600_ROWS, 1000, seed=11)


def test_ik_roundtrip_forearm_offset_a3() -> None:
    _check_roundtrip(A3_ROWS, 300, seed=12)


def test_ik_roundtrip_lateral_offset_negative_a2_and_a6() -> None:
    _check_roundtrip(OFFSET_ROWS, 300, seed=13)


def test_ik_random_a3_tables() -> None:
    rng = np.random.default_rng(14)
    for seed in range(5):
        rows = A3_ROWS.copy()
        rows[:, 0] += [rng.uniform(-0.1, 0.2), rng.uniform(0.3, 0.8), rng.uniform(0.02, 0.3),
                       0, 0, 0]
        rows[[0, 3, 5], 2] = rng.uniform(0.05, 0.8, 3)
        rows[:, 3] = rng.uniform(-np.pi, np.pi, 6)
        _check_roundtrip(rows, 40, seed=100 + seed)


def test_home_pose_is_front_elbow_up_and_wrist_singular() -> None:
    t = fk(IRB1600_ROWS, np.zeros((1, 6)))[0]
    labelled = ik_spherical_wrist_labelled(IRB1600_DH, t)
    q0, cfg = labelled[0]
    np.testing.assert_allclose(q0, np.zeros(6), atol=1e-12)
    assert cfg == Configuration(front=True, elbow_up=True, wrist_flip=False)


@pytest.mark.parametrize("hint", [0.0, 0.8, -2.5])
def test_wrist_singularity_uses_q4_hint(hint: float) -> None:
    q = np.array([0.3, -0.4, 0.5, 1.0, 0.0, -0.7])
    t = fk(IRB1600_ROWS, q[None])[0]
    sols = ik_spherical_wrist(IRB1600_DH, t, q4_hint=hint)
    assert np.all(np.isfinite(sols))
    got = fk(IRB1600_ROWS, sols)
    assert np.abs(got - t).max() < 1e-12
    singular = np.abs(np.sin(sols[:, 4] + math.pi)) < 1e-9
    assert singular.any()
    np.testing.assert_allclose(sols[singular, 3], hint, atol=1e-12)
    # q4 + q6 is what the pose determines.
    i = int(np.argmax(np.all(angdiff(sols[:, :3], q[:3]) < 1e-9, axis=1)))
    assert angdiff(sols[i, 3] + sols[i, 5], q[3] + q[5]) < 1e-9


@pytest.mark.parametrize("hint", [0.0, 1.3])
def test_shoulder_singularity_uses_q1_hint(hint: float) -> None:
    # Wrist centre exactly on the joint-1 axis.
    rot = _rx(0.3)[:3, :3] @ _rz(1.1)[:3, :3]
    wc = np.array([0.0, 0.0, 1.05])
    t = np.eye(4)
    t[:3, :3] = rot
    t[:3, 3] = wc + rot @ [0.0, 0.0, 0.065]
    sols = ik_spherical_wrist(IRB1600_DH, t, q1_hint=hint)
    assert np.all(np.isfinite(sols)) and len(sols) == 4
    np.testing.assert_allclose(sols[:, 0], hint, atol=1e-12)
    got = fk(IRB1600_ROWS, sols)
    assert np.abs(got - t).max() < 1e-12


def test_stretched_arm_on_reach_boundary() -> None:
    # Elbow straight (ψ = 0): the two elbow branches coincide and are returned once.
    q = np.array([0.4, 0.2, -D90, 0.3, 0.9, -0.2])
    t = fk(IRB1600_ROWS, q[None])[0]
    sols = ik_spherical_wrist(IRB1600_DH, t)
    assert np.all(np.isfinite(sols))
    assert np.abs(fk(IRB1600_ROWS, sols) - t).max() < 1e-12
    assert np.max(angdiff(sols, q), axis=1).min() < 1e-7
    # Only the front arm reaches this far: one elbow branch times two wrist branches.
    assert len(sols) == 2


def test_unreachable_far_and_near() -> None:
    t = np.eye(4)
    t[:3, 3] = [2.0, 0.5, 1.0]
    with pytest.raises(UnreachablePoint, match=r"beyond reach: wrist centre at distance") as ei:
        ik_spherical_wrist(IRB1600_DH, t)
    np.testing.assert_allclose(ei.value.point, [2.0, 0.5, 1.0])
    assert "arm reaches 0.125–1.075 m" in str(ei.value)
    # a1 = 0, dmin = 0.2 m: wrist centre 5 cm above the shoulder.
    rows = IRB1600_ROWS.copy()
    rows[0, 0], rows[1, 0], rows[3, 2] = 0.0, 0.5, 0.3
    t[:3, 3] = [0.0, 0.0, 0.4865 + 0.05 + 0.065]
    with pytest.raises(UnreachablePoint, match="too close"):
        ik_spherical_wrist(table(rows), t)
    # Inside the shoulder-offset cylinder of a lateral offset.
    t[:3, 3] = [0.01, 0.0, 0.8]
    t[:3, :3] = np.eye(3)
    with pytest.raises(UnreachablePoint, match="shoulder-offset cylinder"):
        ik_spherical_wrist(table(OFFSET_ROWS), t)


def test_invalid_tables_and_inputs() -> None:
    rows = IRB1600_ROWS.copy()
    rows[4, 1] = -D90
    with pytest.raises(InvalidInput, match="alpha"):
        ik_spherical_wrist(table(rows), np.eye(4))
    with pytest.raises(InvalidInput, match="alpha"):
        ik_position_3dof(table(rows), [0.5, 0.0, 0.8])
    with pytest.raises(InvalidInput, match="6-row"):
        ik_spherical_wrist(table(IRB1600_ROWS[:5]), np.eye(4))
    rows = IRB1600_ROWS.copy()
    rows[4, 2] = 0.01
    with pytest.raises(InvalidInput, match="spherical wrist"):
        ik_spherical_wrist(table(rows), np.eye(4))
    modified = DHTable.from_rows(IRB1600_ROWS.tolist(), convention="modified")
    with pytest.raises(InvalidInput, match="convention"):
        ik_spherical_wrist(modified, np.eye(4))
    with pytest.raises(InvalidInput, match="flange_in_base"):
        ik_spherical_wrist(IRB1600_DH, np.ones((4, 4)))
    with pytest.raises(InvalidInput, match="point"):
        ik_position_3dof(IRB1600_DH, [0.5, 0.0])


# --------------------------------------------------------------------------- 3-DOF IK


def test_locked_wrist_flange_on_frame3_z_axis() -> None:
    rng = np.random.default_rng(3)
    q = np.zeros((5, 6))
    q[:, :3] = rng.uniform(-np.pi, np.pi, (5, 3))
    frames = fk_frames(IRB1600_ROWS, q)
    expected = frames[:, 3, :3, 3] + 0.665 * frames[:, 3, :3, 2]
    np.testing.assert_allclose(frames[:, 6, :3, 3], expected, atol=1e-12)


@pytest.mark.parametrize(
    ("rows", "n"),
    [(IRB1600_ROWS, 1000), (A3_ROWS, 300), (OFFSET_ROWS, 300)],
    ids=["irb1600", "a3", "offsets"],
)
def test_ik_position_3dof_roundtrip(rows: np.ndarray, n: int) -> None:
    rng = np.random.default_rng(21)
    dh = table(rows)
    q_true = np.zeros((n, 6))
    q_true[:, :3] = rng.uniform(-np.pi, np.pi, (n, 3))
    frames = fk_frames(rows, q_true)
    points = frames[:, 6, :3, 3]
    # Singularity distance of the 3-DOF arm: point on axis 1 or elbow straight.
    v = frames[:, 6, :3, 3] - frames[:, 2, :3, 3]
    upper = frames[:, 2, :3, 3] - frames[:, 1, :3, 3]
    z1 = frames[:, 1, :3, 2]
    elbow = np.abs(np.einsum("mi,mi->m", np.cross(upper, v), z1))
    shoulder = np.abs(np.hypot(points[:, 0], points[:, 1])
                      - abs(np.einsum("mi,mi->m", points - frames[:, 1, :3, 3], z1)))
    regular = np.minimum(elbow, shoulder) > 1e-6
    n_sols = []
    for k in range(n):
        sols = ik_position_3dof(dh, points[k])
        assert sols.shape[1] == 3 and 1 <= len(sols) <= 4
        full = np.zeros((len(sols), 6))
        full[:, :3] = sols
        err = np.linalg.norm(fk(rows, full)[:, :3, 3] - points[k], axis=1)
        assert err.max() < 1e-9, (k, err)
        if regular[k]:
            assert np.max(angdiff(sols, q_true[k, :3]), axis=1).min() < 1e-8, k
            n_sols.append(len(sols))
    assert max(n_sols) == 4


def test_ik_position_3dof_unreachable() -> None:
    with pytest.raises(UnreachablePoint, match="beyond reach: flange") as ei:
        ik_position_3dof(IRB1600_DH, [0.0, 1.9, 0.5])
    assert ei.value.point[1] == 1.9


# --------------------------------------------------------------------------- nearest


def test_nearest_solution_unwraps_to_the_seed() -> None:
    sols = np.array([[0.1, 3.1, -3.0], [0.2, -3.1, 3.0], [2.0, 0.0, 0.0]])
    seed = np.array([0.2 + 2 * np.pi, 3.12 + 2 * np.pi, 3.1])
    got = nearest_solution(sols, seed)
    np.testing.assert_allclose(got, [0.2 + 2 * np.pi, -3.1 + 4 * np.pi, 3.0], atol=1e-12)
    assert np.all(np.abs(got - seed) <= np.pi)
    # Weights can change the choice.
    got = nearest_solution(sols, [1.2, 0.0, 0.0], weights=[0.0, 1.0, 1.0])
    np.testing.assert_allclose(got, [2.0, 0.0, 0.0])
    with pytest.raises(InvalidInput):
        nearest_solution(np.zeros((0, 3)), np.zeros(3))
    with pytest.raises(InvalidInput):
        nearest_solution(sols, np.zeros(3), weights=[1.0, -1.0, 1.0])
    with pytest.raises(InvalidInput):
        nearest_solution(sols, np.zeros(2))


def test_tracking_along_a_path_has_no_jumps() -> None:
    # Joint 6 winds past ±π: the tracked solution keeps increasing.
    q_path = np.zeros((60, 6))
    q_path[:, 0] = np.linspace(0.2, 0.5, 60)
    q_path[:, 1] = 0.3
    q_path[:, 2] = -0.2
    q_path[:, 4] = 0.6
    q_path[:, 5] = np.linspace(2.5, 5.0, 60)
    targets = fk(IRB1600_ROWS, q_path)
    seed = q_path[0]
    tracked = []
    for t in targets:
        seed = nearest_solution(ik_spherical_wrist(IRB1600_DH, t), seed)
        tracked.append(seed)
    np.testing.assert_allclose(np.array(tracked), q_path, atol=1e-9)


def test_wrap_angle() -> None:
    x = np.array([np.pi, -np.pi, 3 * np.pi, -1e-300, 0.0, 7.0, -7.0])
    w = wrap_angle(x)
    assert np.all(w > -np.pi) and np.all(w <= np.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(x), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(x), atol=1e-12)
    assert wrap_angle(-np.pi) == np.pi
    assert isinstance(wrap_angle(1.0), float)
