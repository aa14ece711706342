"""Tests of joulepath.path: exact derivatives against finite differences, closed forms."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation

from joulepath.errors import InvalidInput
from joulepath.path import (
    TOOL_DOWN,
    Arc,
    CartesianPath,
    Circle,
    Composite,
    ConstantOrientation,
    InterpolatedOrientation,
    Line,
    Polyline,
    Spline,
    from_csv,
)

THESIS_CENTER = np.array([0.60, 0.0, 0.13])
THESIS_RADIUS = 0.15
THESIS_START = np.array([0.75, 0.0, 0.13])


# --------------------------------------------------------------------------- helpers
def rot(rotvec: list[float] | np.ndarray) -> np.ndarray:
    return np.asarray(Rotation.from_rotvec(rotvec).as_matrix())


def log_so3(r: np.ndarray) -> np.ndarray:
    return np.asarray(Rotation.from_matrix(r).as_rotvec())


def rel_err(approx: np.ndarray, exact: np.ndarray, floor: float = 1.0) -> float:
    """Largest error, relative to the largest exact magnitude (at least ``floor``)."""
    scale = max(float(np.max(np.linalg.norm(exact.reshape(len(exact), -1), axis=1))), floor)
    return float(np.max(np.abs(approx - exact))) / scale


def interior_samples(
    path: CartesianPath, n: int, h: float, seed: int, avoid: np.ndarray | None = None
) -> np.ndarray:
    """Random s in (0, L), at least 3 h from breakpoints (and from ``avoid``)."""
    rng = np.random.default_rng(seed)
    s = rng.uniform(0.0, path.length, 20 * n)
    bad_pts = path.breakpoints if avoid is None else np.concatenate([path.breakpoints, avoid])
    ok = np.min(np.abs(s[:, None] - bad_pts[None, :]), axis=1) > 3 * h
    s = s[ok][:n]
    assert len(s) > n // 2
    return s


def fd_step(path: CartesianPath) -> float:
    """A central-difference step small against the smallest radius of curvature."""
    kappa = float(np.max(np.linalg.norm(path.d2(path.grid(2001)), axis=1)))
    return float(np.clip(2e-3 / max(kappa, 1e-12), 1e-7, 1e-5 * max(path.length, 1.0)))


def check_derivatives(path: CartesianPath, seed: int = 0, n: int = 40,
                      avoid: np.ndarray | None = None) -> None:
    h = fd_step(path)
    s = interior_samples(path, n, h, seed, avoid)
    d1 = path.d1(s)
    d2 = path.d2(s)
    np.testing.assert_allclose(np.linalg.norm(d1, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(d1 * d2, axis=1), 0.0, atol=1e-9 * (1 + np.abs(d2).max()))
    fd1 = (path.position(s + h) - path.position(s - h)) / (2 * h)
    fd2 = (path.d1(s + h) - path.d1(s - h)) / (2 * h)
    assert rel_err(fd1, d1) < 1e-6
    assert rel_err(fd2, d2) < 1e-6


def smooth_composite() -> Composite:
    """Line -> quarter arc -> line, tangent continuous."""
    r = 0.1
    a = Line((0.4, -0.2, 0.3), (0.5, -0.2, 0.3))
    via = (0.5 + r * np.sin(np.pi / 4), -0.1 - r * np.cos(np.pi / 4), 0.3)
    arc = Arc((0.5, -0.2, 0.3), via, (0.6, -0.1, 0.3))
    b = Line((0.6, -0.1, 0.3), (0.6, 0.1, 0.3))
    return Composite([a, arc, b])


def example_paths() -> dict[str, Callable[[], CartesianPath]]:
    return {
        "line": lambda: Line((0.5, -0.2, 0.3), (0.7, 0.25, 0.1)),
        "circle_thesis": lambda: Circle(THESIS_CENTER, THESIS_RADIUS, start=THESIS_START),
        "circle_tilted_cw": lambda: Circle(
            (0.5, 0.1, 0.4), 0.08, normal=(1.0, 1.0, 2.0), direction=-1, revolutions=1.5
        ),
        "arc": lambda: Arc((0.6, 0.0, 0.2), (0.5, 0.1, 0.25), (0.4, 0.0, 0.3)),
        "polyline_z10": lambda: Polyline(
            [(0.5, -0.2, 0.2), (0.7, -0.2, 0.2), (0.7, 0.1, 0.25), (0.5, 0.15, 0.3)],
            blend_radius=0.01,
        ),
        "spline": lambda: Spline(
            [(0.5, -0.2, 0.2), (0.6, -0.1, 0.22), (0.65, 0.05, 0.2), (0.6, 0.2, 0.18),
             (0.5, 0.25, 0.2)]
        ),
        "spline_natural": lambda: Spline(
            [(0.5, -0.2, 0.2), (0.6, -0.1, 0.22), (0.65, 0.05, 0.2), (0.6, 0.2, 0.18)],
            bc_type="natural",
        ),
        "composite": smooth_composite,
    }


EXAMPLES = example_paths()


# --------------------------------------------------------------------------- derivatives
@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_derivatives_match_finite_differences(name: str) -> None:
    path = EXAMPLES[name]()
    avoid = path.waypoint_s if isinstance(path, Spline) else None
    check_derivatives(path, seed=len(name), avoid=avoid)


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_shapes_and_endpoints(name: str) -> None:
    path = EXAMPLES[name]()
    assert path.position(0.0).shape == (1, 3)
    assert path.d1(path.length).shape == (1, 3)
    assert path.d2(np.array([0.0, path.length])).shape == (2, 3)
    assert path.rotation(0.1 * path.length).shape == (1, 3, 3)
    assert path.omega(path.grid(5)).shape == (5, 3)
    assert path.omega_d(path.grid(5)).shape == (5, 3)
    s = path.grid(7)
    assert s[0] == 0.0 and s[-1] == path.length and len(s) == 7
    np.testing.assert_allclose(np.diff(s), path.length / 6)
    # positions are continuous: a fine polygon has (almost) the path length
    p = path.position(path.grid(20001))
    chord = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
    assert chord == pytest.approx(path.length, rel=1e-7)
    np.testing.assert_allclose(path.rotation(s), np.broadcast_to(TOOL_DOWN, (7, 3, 3)))
    np.testing.assert_array_equal(path.omega(s), 0.0)


def random_walk(rng: np.random.Generator, n: int, max_turn: float) -> np.ndarray:
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    pts = [np.array([0.5, 0.0, 0.3])]
    for _ in range(n - 1):
        axis = np.cross(d, rng.normal(size=3))
        axis /= np.linalg.norm(axis)
        d = rot(axis * rng.uniform(0.0, max_turn)) @ d
        pts.append(pts[-1] + d * rng.uniform(0.03, 0.2))
    return np.array(pts)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 9))
def test_random_splines(seed: int, n: int) -> None:
    pts = random_walk(np.random.default_rng(seed), n, max_turn=1.2)
    spline = Spline(pts)
    np.testing.assert_allclose(spline.position(spline.waypoint_s), pts, atol=1e-12)
    check_derivatives(spline, seed=seed, n=20, avoid=spline.waypoint_s)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 8),
    blend=st.floats(0.001, 0.3),
)
def test_random_blended_polylines(seed: int, n: int, blend: float) -> None:
    pts = random_walk(np.random.default_rng(seed), n, max_turn=2.6)
    poly = Polyline(pts, blend_radius=blend)
    check_derivatives(poly, seed=seed, n=20)
    assert poly.length == pytest.approx(polyline_length_closed_form(pts, blend), rel=1e-12)
    # tangent continuity at every joint, curvature 1/r on blends
    segs = poly.segments
    for a, b in zip(segs[:-1], segs[1:], strict=True):
        np.testing.assert_allclose(a.end_point, b.start_point, atol=1e-12)
        np.testing.assert_allclose(a.d1(a.length), b.d1(0.0), atol=1e-12)
        for seg in (a, b):
            if isinstance(seg, Circle):
                np.testing.assert_allclose(np.linalg.norm(seg.d2(seg.grid(3)), axis=1),
                                           1 / seg.radius)
    # the path ends at the end waypoints and passes within d of every corner
    np.testing.assert_allclose(poly.position([0.0, poly.length]), pts[[0, -1]], atol=1e-12)


def polyline_length_closed_form(pts: np.ndarray, blend: float) -> float:
    seg = np.diff(pts, axis=0)
    lens = np.linalg.norm(seg, axis=1)
    total = float(lens.sum())
    for i in range(1, len(pts) - 1):
        cos_phi = np.clip(seg[i - 1] @ seg[i] / (lens[i - 1] * lens[i]), -1.0, 1.0)
        phi = float(np.arccos(cos_phi))
        if phi < 1e-8:
            continue
        d = min(blend, lens[i - 1] / 2, lens[i] / 2)
        radius = d / np.tan(phi / 2)
        total += -2 * d + radius * phi  # minus the two cut tangent lengths, plus the arc
    return total


# --------------------------------------------------------------------------- lengths, closed forms
@pytest.mark.parametrize("revolutions", [0.25, 1.0, 2.5])
def test_circle_length(revolutions: float) -> None:
    c = Circle(THESIS_CENTER, THESIS_RADIUS, start=THESIS_START, revolutions=revolutions)
    assert c.length == pytest.approx(2 * np.pi * THESIS_RADIUS * revolutions, rel=1e-15)


@pytest.mark.parametrize("direction", [1, -1])
def test_circle_positions_closed_form(direction: int) -> None:
    c = Circle(THESIS_CENTER, THESIS_RADIUS, start=THESIS_START, direction=direction)
    theta = np.linspace(0, 2 * np.pi, 17)
    expect = THESIS_CENTER + THESIS_RADIUS * np.stack(
        [np.cos(theta), direction * np.sin(theta), np.zeros_like(theta)], axis=1
    )
    np.testing.assert_allclose(c.position(THESIS_RADIUS * theta), expect, atol=1e-15)
    np.testing.assert_allclose(
        c.d2(THESIS_RADIUS * theta), (THESIS_CENTER - expect) / THESIS_RADIUS**2, atol=1e-12
    )
    # counter-clockwise about +z means the first move is towards +y
    assert c.d1(0.0)[0] == pytest.approx([0.0, direction, 0.0])


def test_circle_default_start() -> None:
    c = Circle(THESIS_CENTER, THESIS_RADIUS)
    np.testing.assert_allclose(c.start_point, THESIS_START, atol=1e-15)
    tilted = Circle((0, 0, 0), 0.2, normal=(0, 1, 1))  # x is already in the plane
    np.testing.assert_allclose(tilted.start_point, [0.2, 0, 0], atol=1e-15)
    vertical = Circle((0, 0, 0), 0.2, normal=(3, 0, 0))  # x is the normal: use y
    np.testing.assert_allclose(vertical.start_point, [0, 0.2, 0], atol=1e-15)
    s = vertical.grid(50)
    np.testing.assert_allclose(vertical.position(s)[:, 0], 0.0, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(vertical.position(s), axis=1), 0.2)


def test_circle_start_slightly_off_is_projected() -> None:
    c = Circle(THESIS_CENTER, THESIS_RADIUS, start=THESIS_START + [5e-7, 0, 0])
    np.testing.assert_allclose(c.start_point, THESIS_START, atol=1e-15)
    np.testing.assert_allclose(c.end_point, THESIS_START, atol=1e-15)


def test_arc_semicircle_and_via() -> None:
    arc = Arc((1.0, 0.0, 0.5), (0.0, 1.0, 0.5), (-1.0, 0.0, 0.5))
    assert arc.length == pytest.approx(np.pi, rel=1e-15)
    np.testing.assert_allclose(arc.center, [0, 0, 0.5], atol=1e-15)
    assert arc.radius == pytest.approx(1.0)
    np.testing.assert_allclose(arc.position(arc.via_s)[0], [0, 1, 0.5], atol=1e-15)
    assert arc.via_s == pytest.approx(np.pi / 2)


def test_arc_major_and_clockwise() -> None:
    rng = np.random.default_rng(3)
    center, r = np.array([0.5, 0.1, 0.3]), 0.12
    e1, e2 = np.linalg.qr(rng.normal(size=(3, 2)))[0].T
    on = [center + r * (np.cos(t) * e1 + np.sin(t) * e2) for t in (0.0, 2.5, 4.4)]
    arc = Arc(*on)  # start -> via -> end sweeps 4.4 rad (more than half a circle)
    assert arc.length == pytest.approx(4.4 * r, rel=1e-12)
    np.testing.assert_allclose(arc.position([0.0, arc.via_s, arc.length]), on, atol=1e-14)
    back = Arc(on[2], on[1], on[0])  # the same arc backwards
    assert back.length == pytest.approx(arc.length, rel=1e-12)
    np.testing.assert_allclose(back.position(back.length - 1.3 * r),
                               arc.position(1.3 * r), atol=1e-14)


def test_polyline_square_corner_closed_form() -> None:
    pts = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0)]
    poly = Polyline(pts, blend_radius=0.1)
    assert poly.length == pytest.approx(2.0 - 0.2 + np.pi * 0.1 / 2, rel=1e-15)
    mid = [0.9 + 0.1 * np.cos(np.pi / 4), 0.1 - 0.1 * np.sin(np.pi / 4), 0.0]
    np.testing.assert_allclose(poly.position(poly.waypoint_s[1])[0], mid, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(poly.d2(poly.waypoint_s[1])), 10.0)
    np.testing.assert_allclose(poly.breakpoints, [0, 0.9, 0.9 + np.pi / 20, poly.length])
    np.testing.assert_array_equal(poly.d2([0.45, poly.length - 0.45]), 0.0)


def test_polyline_blend_clipped_to_half_segment() -> None:
    pts = [(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.1, 0.04, 0.0), (0.3, 0.04, 0.0)]
    poly = Polyline(pts, blend_radius=0.05)  # middle segment is 0.04 long: d = 0.02 at both
    np.testing.assert_allclose(poly.blend_distances, [0.02, 0.02])
    expect = 0.1 + 0.04 + 0.2 - 4 * 0.02 + 2 * (np.pi / 2 * 0.02)
    assert poly.length == pytest.approx(expect, rel=1e-14)
    assert len(poly.segments) == 4  # line, arc, arc, line: the middle line vanished
    check_derivatives(poly)


def test_polyline_collinear_points_need_no_blend() -> None:
    poly = Polyline([(0, 0, 0), (0.1, 0.1, 0), (0.3, 0.3, 0)])
    assert poly.length == pytest.approx(0.3 * np.sqrt(2))
    np.testing.assert_allclose(poly.waypoint_s, [0, 0.1 * np.sqrt(2), 0.3 * np.sqrt(2)])
    assert Polyline([(0, 0, 0), (1, 0, 0)]).length == 1.0


def test_spline_collinear_waypoints_are_a_line() -> None:
    pts = np.array([[0.0, 0, 0], [0.05, 0.1, 0], [0.2, 0.4, 0], [0.25, 0.5, 0]])
    sp = Spline(pts)
    assert sp.length == pytest.approx(np.linalg.norm(pts[-1] - pts[0]), rel=1e-14)
    s = sp.grid(33)
    np.testing.assert_allclose(sp.position(s), s[:, None] * [1, 2, 0] / np.sqrt(5), atol=1e-14)
    np.testing.assert_allclose(sp.d2(s), 0.0, atol=1e-12)


@pytest.mark.parametrize("bc_type", ["not-a-knot", "natural"])
def test_spline_arc_length_against_quadrature(bc_type: str) -> None:
    pts = random_walk(np.random.default_rng(11), 7, max_turn=1.0)
    sp = Spline(pts, bc_type=bc_type)
    u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    cs = CubicSpline(u, pts, axis=0, bc_type=bc_type).derivative()

    def arclen(a: float, b: float) -> float:
        return quad(lambda x: float(np.linalg.norm(cs(x))), a, b, epsabs=1e-15, epsrel=1e-13,
                    limit=200)[0]

    knots_s = np.cumsum([0.0] + [arclen(a, b) for a, b in zip(u[:-1], u[1:], strict=True)])
    np.testing.assert_allclose(sp.waypoint_s, knots_s, rtol=0, atol=1e-13)
    assert sp.length == pytest.approx(knots_s[-1], abs=1e-13)
    # u(s) inverts s(u) to round-off
    s = np.random.default_rng(1).uniform(0, sp.length, 6)
    us = sp.u_of_s(s)
    back = np.array([arclen(0.0, x) for x in us])
    np.testing.assert_allclose(back, s, atol=1e-13)
    np.testing.assert_allclose(sp.position(s), CubicSpline(u, pts, axis=0, bc_type=bc_type)(us))
    if bc_type == "natural":
        np.testing.assert_allclose(sp.d2([0.0, sp.length]), 0.0, atol=1e-10)


# --------------------------------------------------------------------------- orientation
def interpolated_law() -> InterpolatedOrientation:
    r0 = TOOL_DOWN
    r1 = rot([0.3, -0.2, 0.5]) @ TOOL_DOWN
    r2 = rot([-0.1, 0.4, 2.0]) @ r1
    r3 = rot([0.0, 0.0, 3.0]) @ r2  # a large rotation, close to pi
    return InterpolatedOrientation([0.0, 0.2, 0.5, 1.0], [r0, r1, r2, r3], fractions=True)


def test_interpolated_orientation_knots_and_rates() -> None:
    path = Circle(THESIS_CENTER, THESIS_RADIUS, start=THESIS_START, orientation=interpolated_law())
    law = path.orientation
    assert isinstance(law, InterpolatedOrientation)
    knots = law.s_knots
    np.testing.assert_allclose(knots, [0, 0.2, 0.5, 1.0] * np.array(path.length))
    np.testing.assert_allclose(path.rotation(knots), interpolated_law().rotations, atol=1e-14)
    np.testing.assert_allclose(path.omega(knots), 0.0, atol=1e-12)
    np.testing.assert_allclose(path.omega_d(knots), 0.0, atol=1e-9)
    r = path.rotation(path.grid(101))
    np.testing.assert_allclose(r @ np.swapaxes(r, 1, 2), np.broadcast_to(np.eye(3), r.shape),
                               atol=1e-13)
    np.testing.assert_allclose(np.linalg.det(r), 1.0)


def test_omega_matches_finite_difference_of_rotation() -> None:
    path = Line((0.5, -0.2, 0.3), (0.5, 0.3, 0.3), orientation=interpolated_law())
    law = path.orientation
    assert isinstance(law, InterpolatedOrientation)
    h = 1e-6
    s = interior_samples(path, 60, h, seed=5, avoid=law.s_knots)
    rel = path.rotation(s + h) @ np.swapaxes(path.rotation(s - h), 1, 2)
    fd_omega = log_so3(rel) / (2 * h)
    omega = path.omega(s)
    assert rel_err(fd_omega, omega) < 1e-6
    fd_omega_d = (path.omega(s + h) - path.omega(s - h)) / (2 * h)
    assert rel_err(fd_omega_d, path.omega_d(s)) < 1e-6
    # dR/ds = skew(omega) R
    fd_r = (path.rotation(s + h) - path.rotation(s - h)) / (2 * h)
    skew_r = np.cross(omega[:, :, None], path.rotation(s), axis=1)
    assert rel_err(fd_r, skew_r) < 1e-6


def test_orientation_absolute_knots_must_end_at_length() -> None:
    line = Line((0, 0, 0), (0.3, 0.4, 0))
    law = InterpolatedOrientation([0.0, 0.5], [TOOL_DOWN, rot([0, 0, 1]) @ TOOL_DOWN])
    path = Line((0, 0, 0), (0.3, 0.4, 0), orientation=law)
    np.testing.assert_allclose(path.rotation(0.5)[0], rot([0, 0, 1]) @ TOOL_DOWN, atol=1e-15)
    with pytest.raises(InvalidInput, match="last knot equal to the path length 0.4242640687"):
        Line((0, 0, 0), (0.3, 0.3, 0), orientation=law)
    assert line.orientation.rotation(0.2).shape == (1, 3, 3)


def test_constant_orientation() -> None:
    r = rot([0.1, 0.2, 0.3])
    law = ConstantOrientation(r)
    path = Arc((0.6, 0.0, 0.2), (0.5, 0.1, 0.25), (0.4, 0.0, 0.3), orientation=law)
    np.testing.assert_allclose(path.rotation(path.grid(4)), np.broadcast_to(r, (4, 3, 3)),
                               atol=1e-15)
    np.testing.assert_array_equal(path.omega_d(path.grid(4)), 0.0)
    np.testing.assert_array_equal(TOOL_DOWN, np.diag([-1.0, 1.0, -1.0]))
    # ABB orient [0, 0, 1, 0] (w, x, y, z) is the tool pointing down
    np.testing.assert_allclose(Rotation.from_quat([0, 1, 0, 0]).as_matrix(), TOOL_DOWN,
                               atol=1e-15)
    with pytest.raises(ValueError):
        TOOL_DOWN[0, 0] = 1.0


# --------------------------------------------------------------------------- composite
def test_composite_global_arc_length() -> None:
    comp = smooth_composite()
    a, arc, b = comp.segments
    assert comp.length == pytest.approx(0.1 + np.pi / 2 * 0.1 + 0.2, rel=1e-14)
    np.testing.assert_allclose(comp.offsets, [0.0, a.length, a.length + arc.length])
    np.testing.assert_allclose(
        comp.position(a.length + arc.length / 2), arc.position(arc.length / 2)
    )
    np.testing.assert_allclose(comp.position(comp.length), b.end_point[None])
    np.testing.assert_allclose(comp.breakpoints, [0.0, 0.1, 0.1 + np.pi / 20, comp.length])


def test_composite_orientation_from_segments() -> None:
    r_mid = rot([0.0, 0.4, 0.0]) @ TOOL_DOWN
    up = InterpolatedOrientation([0.0, 1.0], [TOOL_DOWN, r_mid], fractions=True)
    first = Line((0, 0, 0), (0.2, 0, 0), orientation=up)
    second = Line((0.2, 0, 0), (0.5, 0, 0), orientation=ConstantOrientation(r_mid))
    comp = Composite([first, second])
    np.testing.assert_allclose(comp.rotation(0.1), first.rotation(0.1), atol=1e-15)
    np.testing.assert_allclose(comp.rotation(0.4)[0], r_mid, atol=1e-15)
    np.testing.assert_allclose(comp.omega(0.1), first.omega(0.1))
    np.testing.assert_array_equal(comp.omega(0.3), 0.0)
    tail = Line((0.5, 0, 0), (0.6, 0, 0), orientation=ConstantOrientation(r_mid))
    nested = Composite([comp, tail])
    assert nested.length == pytest.approx(0.6)
    np.testing.assert_allclose(nested.rotation(0.1), first.rotation(0.1), atol=1e-15)
    np.testing.assert_allclose(nested.breakpoints, [0.0, 0.2, 0.5, 0.6])
    check_derivatives(nested)


# --------------------------------------------------------------------------- errors
def test_s_outside_range() -> None:
    line = Line((0, 0, 0), (1, 0, 0))
    np.testing.assert_allclose(line.position([-5e-10, 1 + 5e-10]), [[0, 0, 0], [1, 0, 0]])
    with pytest.raises(InvalidInput, match=r"s: expected arc lengths in \[0, 1\] m, got 1.00001"):
        line.position([0.5, 1.00001])
    with pytest.raises(InvalidInput, match="got -0.1 m"):
        line.d2(-0.1)
    with pytest.raises(InvalidInput, match="finite"):
        line.rotation(np.nan)
    with pytest.raises(InvalidInput, match=re.escape("shape (N,)")):
        line.d1(np.zeros((2, 2)))
    with pytest.raises(InvalidInput, match="integer >= 2"):
        line.grid(1)
    with pytest.raises(InvalidInput, match="integer >= 2"):
        line.grid(3.0)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("factory", "match"),
    [
        (lambda: Line((0, 0, 0), (0, 0, 0)), "zero-length line"),
        (lambda: Line((0, 0, np.nan), (1, 0, 0)), "start: expected finite numbers"),
        (lambda: Line((0, 0), (1, 0, 0)), re.escape("start: expected an array of shape (3)")),
        (lambda: Circle((0, 0, 0), 0.0), "radius: expected a positive number"),
        (lambda: Circle((0, 0, 0), -0.1), "radius: expected a positive number"),
        (lambda: Circle((0, 0, 0), np.nan), "radius: expected a positive number"),
        (lambda: Circle((0, 0, 0), 0.1, normal=(0, 0, 0)), "normal: expected a non-zero vector"),
        (lambda: Circle((0, 0, 0), 0.1, revolutions=0), "revolutions: expected a positive"),
        (lambda: Circle((0, 0, 0), 0.1, revolutions=-1), "revolutions: expected a positive"),
        (lambda: Circle((0, 0, 0), 0.1, direction=0), "direction: expected"),
        (lambda: Circle(THESIS_CENTER, THESIS_RADIUS, start=(0.75, 0, 0.15)),
         "start: expected a point on the circle .* got a point 0.02 m from it"),
        (lambda: Circle(THESIS_CENTER, THESIS_RADIUS, start=(0.76, 0, 0.13)),
         "0.01 m from it"),
        (lambda: Arc((0, 0, 0), (1, 1, 0), (2, 2, 0)), "collinear"),
        (lambda: Arc((0, 0, 0), (0, 0, 0), (2, 2, 0)), "via: expected a point distinct from start"),
        (lambda: Arc((0, 0, 0), (1, 0, 0), (0, 0, 0)), "end: expected a point distinct from start"),
        (lambda: Polyline([(0, 0, 0), (1, 0, 0), (1, 1, 0)]),
         r"points\[1\].*sharp corner has infinite curvature.*stop.*blend radius"
         ".*got a corner of 90"),
        (lambda: Polyline([(0, 0, 0), (1, 0, 0), (0.5, 0, 0)], blend_radius=0.01),
         r"points\[1\].*reverse"),
        (lambda: Polyline([(0, 0, 0), (1, 0, 0), (1, 0, 0)], blend_radius=0.01),
         r"points\[2\]: expected a waypoint distinct from points\[1\]"),
        (lambda: Polyline([(0, 0, 0)]), "at least 2 waypoints"),
        (lambda: Polyline([(0, 0, 0), (1, 0, 0)], blend_radius=-0.01), "blend_radius"),
        (lambda: Spline([(0, 0, 0), (1, 0, 0), (1, 0, 0), (2, 1, 0)]),
         r"waypoints\[2\].*duplicate"),
        (lambda: Spline([(0, 0, 0)]), "at least 2 waypoints"),
        (lambda: Spline([(0, 0, 0), (1, 0, 0)], bc_type="clamped"), "bc_type"),
        (lambda: Spline([(0, 0, 0), (1, 0, 0), (0, 0, 0)]), "cusp"),
        (lambda: Spline([(0, 0, 0), (1, 0, 0), (0.5, 0, 0)]), "cusp"),
        (lambda: Spline([(0, 0, 0), (1, 0, 0), (0.5, 1e-3, 0), (0.4, 1e-3, 0)]), "cusp"),
        (lambda: Line((0, 0, 0), (1, 0, 0), orientation="down"),  # type: ignore[arg-type]
         "orientation: expected an OrientationLaw"),
        (lambda: ConstantOrientation(np.eye(3) * 2), "R: expected a rotation matrix"),
        (lambda: ConstantOrientation(np.diag([1.0, 1.0, -1.0])), "R: expected a rotation matrix"),
        (lambda: InterpolatedOrientation([0.0, 0.5, 0.5], [np.eye(3)] * 3),
         "s_knots: expected strictly increasing"),
        (lambda: InterpolatedOrientation([0.1, 0.5], [np.eye(3)] * 2),
         "s_knots: expected a first knot at 0"),
        (lambda: InterpolatedOrientation([0.0, 0.5], [np.eye(3)] * 2, fractions=True),
         "fractions ending at 1"),
        (lambda: InterpolatedOrientation([0.0, 0.5], [np.eye(3)] * 3), "rotations: expected"),
        (lambda: InterpolatedOrientation([0.0, 0.5], [np.eye(3), np.ones((3, 3))]),
         r"rotations\[1\]: expected a rotation matrix"),
        (lambda: Composite([]), "segments: expected at least one path"),
        (lambda: Composite([Line((0, 0, 0), (1, 0, 0)), Line((1, 0, 1e-6), (2, 0, 0))]),
         r"segments\[1\]: expected a start within 1e-09 m of the end of segments\[0\], "
         "got a gap of 1e-06 m"),
        (lambda: Composite([Line((0, 0, 0), (1, 0, 0)), Line((1, 0, 0), (1, 1, 0))]),
         r"segments\[1\].*sharp corner has infinite curvature.*got a corner of 90 deg"),
        (lambda: Composite([Line((0, 0, 0), (1, 0, 0)),
                            Line((1, 0, 0), (2, 0, 0), orientation=ConstantOrientation())]
                           + [Line((2, 0, 0), (3, 0, 0),
                                   orientation=ConstantOrientation(np.eye(3)))]),
         r"segments\[2\]: expected a start orientation .* got a jump of 180 deg"),
    ],
)
def test_invalid_input(factory: Callable[[], object], match: str) -> None:
    with pytest.raises(InvalidInput, match=match):
        factory()


# --------------------------------------------------------------------------- CSV
def test_from_csv_spline_mm_extra_columns(tmp_path: Path) -> None:
    f = tmp_path / "seam.csv"
    f.write_text("id, X ,y,z,speed\n1,500,0,300,7\n2,600,100,300,7\n\n3,700,0,310,7\n")
    path = from_csv(f, units="mm")
    assert isinstance(path, Spline)
    np.testing.assert_allclose(path.waypoints, [[0.5, 0, 0.3], [0.6, 0.1, 0.3], [0.7, 0, 0.31]])
    np.testing.assert_allclose(path.position(path.length)[0], [0.7, 0, 0.31], atol=1e-14)


def test_from_csv_polyline(tmp_path: Path) -> None:
    f = tmp_path / "bead.csv"
    f.write_text("x,y,z\n0,0,0\n1,0,0\n1,1,0\n")
    law = InterpolatedOrientation([0, 1], [TOOL_DOWN, rot([0, 0, 0.5]) @ TOOL_DOWN],
                                  fractions=True)
    path = from_csv(str(f), kind="polyline", blend_radius=0.1, orientation=law)
    assert isinstance(path, Polyline)
    assert path.length == pytest.approx(2.0 - 0.2 + np.pi * 0.1 / 2)
    np.testing.assert_allclose(path.rotation(path.length)[0], rot([0, 0, 0.5]) @ TOOL_DOWN,
                               atol=1e-15)


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ("", "got an empty file"),
        ("\n \n", "got an empty file"),
        ("x,y\n0,0\n1,1\n", "columns x, y, z, got header .* without z"),
        ("a,b,c\n0,0,0\n1,1,1\n", "without x, y, z"),
        ("x,y,z\n0,0,0\n1,abc,0\n", r"line 3: expected a number in column y, got 'abc'"),
        ("x,y,z\n0,0,0\n1,1\n", r"line 3: expected a number in column z, got ''"),
        ("x,y,z\n0,0,0\n1,nan,0\n", r"line 3: expected a finite number in column y"),
        ("x,y,z\n0,0,0\n", "expected at least 2 points, got 1"),
        ("x,y,z\n", "expected at least 2 points, got 0"),
    ],
)
def test_from_csv_errors(tmp_path: Path, content: str, match: str) -> None:
    f = tmp_path / "bad.csv"
    f.write_text(content)
    with pytest.raises(InvalidInput, match=match) as info:
        from_csv(f)
    assert "bad.csv" in str(info.value)


def test_from_csv_argument_errors(tmp_path: Path) -> None:
    f = tmp_path / "ok.csv"
    f.write_text("x,y,z\n0,0,0\n1,0,0\n")
    with pytest.raises(InvalidInput, match="kind: expected 'spline' or 'polyline'"):
        from_csv(f, kind="bspline")
    with pytest.raises(InvalidInput, match="units: expected 'm' or 'mm'"):
        from_csv(f, units="cm")
    with pytest.raises(InvalidInput, match="missing.csv: expected a readable CSV"):
        from_csv(tmp_path / "missing.csv")
    f.write_text("x,y,z\n0,0,0\n1,0,0\n1,1,0\n")
    with pytest.raises(InvalidInput, match="sharp corner"):
        from_csv(f, kind="polyline")
