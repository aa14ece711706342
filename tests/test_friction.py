"""Tests of joulepath.friction: closed forms, smoothing, CasADi, fits, YAML, errors."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from joulepath.errors import InvalidInput, JoulepathError
from joulepath.friction import (
    DEFAULT_EPS,
    AsymmetricPolynomial,
    CoulombViscous,
    FitResult,
    FrictionModel,
    LowSpeedPenalty,
    NoFriction,
    Scaled,
    Stribeck,
    dump_friction_yaml,
    friction_from_dict,
    load_friction_yaml,
    register_friction,
)
from joulepath.friction import base as friction_base
from joulepath.friction.base import Ops, smooth_abs_pow

CV = CoulombViscous(fc=2.0, fv=0.5)
ST = Stribeck(fc=1.0, fs=3.0, vs=0.2, fv=0.4)
ST_EXP = Stribeck(fc=1.0, fs=3.0, vs=0.2, fv=0.4, exponent=0.7)
POLY = AsymmetricPolynomial(
    (1.5, 0.8, -0.1, 0.02), (-1.2, 0.6, 0.05), velocity_range=(-2.0, 2.5)
)
# Odd polynomial: n_k = (-1)^(k+1) p_k  =>  N(-v) = -P(v).
ODD_POLY = AsymmetricPolynomial((1.5, 0.8, -0.1, 0.02), (-1.5, 0.8, 0.1, 0.02))
LSP = LowSpeedPenalty(ST, v0=0.05, gain=2.0)

ALL_MODELS: list[FrictionModel] = [NoFriction(), CV, ST, ST_EXP, POLY, ODD_POLY, LSP]
ODD_MODELS: list[FrictionModel] = [NoFriction(), CV, ST, ST_EXP, ODD_POLY, LSP]
IDS = ["none", "cv", "stribeck", "stribeck_a07", "poly", "odd_poly", "lsp"]
ODD_IDS = ["none", "cv", "stribeck", "stribeck_a07", "odd_poly", "lsp"]


# --------------------------------------------------------------------------- closed forms


def test_no_friction_is_zero() -> None:
    m = NoFriction()
    v = np.linspace(-3, 3, 7)
    np.testing.assert_array_equal(m.torque(v), 0.0)
    np.testing.assert_array_equal(m.torque_smooth(v), 0.0)
    np.testing.assert_array_equal(m.dtorque_smooth(v), 0.0)
    assert m.coulomb(1) == 0.0 and m.coulomb(-1) == 0.0


def test_coulomb_viscous_closed_form() -> None:
    np.testing.assert_allclose(CV.torque([-2.0, -0.1, 0.0, 0.1, 3.0]),
                               [-3.0, -2.05, 0.0, 2.05, 3.5])
    assert CV.coulomb(1) == 2.0 and CV.coulomb(-1) == 2.0


def test_stribeck_closed_form() -> None:
    # At qd = vs the level is fc + (fs - fc) / e.
    want = (1.0 + 2.0 / math.e) + 0.4 * 0.2
    assert float(ST.torque(0.2)) == pytest.approx(want, rel=1e-14)
    assert float(ST.torque(-0.2)) == pytest.approx(-want, rel=1e-14)
    # Exponent 0.7 at qd = 2 vs: exp(-2^0.7).
    want07 = (1.0 + 2.0 * math.exp(-(2.0**0.7))) + 0.4 * 0.4
    assert float(ST_EXP.torque(0.4)) == pytest.approx(want07, rel=1e-14)
    # Far away: Coulomb-viscous.
    assert float(ST.torque(10.0)) == pytest.approx(1.0 + 4.0, rel=1e-12)
    assert float(ST.torque(0.0)) == 0.0
    assert ST.coulomb(1) == 3.0 and ST.coulomb(-1) == 3.0
    # fs == fc reduces to Coulomb-viscous.
    v = np.linspace(-2, 2, 41)
    np.testing.assert_allclose(Stribeck(2.0, 2.0, 0.1, 0.5).torque(v), CV.torque(v))


def test_asymmetric_polynomial_closed_form() -> None:
    v = 1.5
    assert float(POLY.torque(v)) == pytest.approx(1.5 + 0.8 * v - 0.1 * v**2 + 0.02 * v**3)
    assert float(POLY.torque(-v)) == pytest.approx(-1.2 - 0.6 * v + 0.05 * v**2)
    assert float(POLY.torque(0.0)) == 0.0
    assert POLY.coulomb(1) == 1.5 and POLY.coulomb(-1) == 1.2
    # Outside velocity_range the polynomial is still evaluated.
    assert float(POLY.torque(4.0)) == pytest.approx(1.5 + 3.2 - 1.6 + 1.28)


def test_polynomial_stores_tuples_and_accepts_arrays() -> None:
    m = AsymmetricPolynomial(np.array([1.0, 2.0]), [-1.0])  # type: ignore[arg-type]
    assert m.pos_coeffs == (1.0, 2.0) and m.neg_coeffs == (-1.0,)
    assert float(m.torque(-5.0)) == -1.0


def test_low_speed_penalty_closed_form_and_shape() -> None:
    base = CV
    m = LowSpeedPenalty(base, v0=0.1, gain=3.0)
    v = 0.05
    want = 2.0 + 0.5 * v + 3.0 * math.exp(-0.25)
    assert float(m.torque(v)) == pytest.approx(want)
    assert float(m.torque(-v)) == pytest.approx(-want)
    assert float(m.torque(0.0)) == 0.0
    assert m.coulomb(1) == 5.0 and m.coulomb(-1) == 5.0
    # Raises |tau| near zero, vanishes for |qd| >> v0.
    near = np.linspace(0.001, 0.2, 50)
    assert np.all(np.abs(m.torque(near)) > np.abs(base.torque(near)))
    far = np.concatenate([np.linspace(-3, -0.6, 20), np.linspace(0.6, 3, 20)])
    np.testing.assert_allclose(m.torque(far), base.torque(far), atol=3.0 * math.exp(-36) * 1.01)


def test_low_speed_penalty_on_asymmetric_base_limits() -> None:
    m = LowSpeedPenalty(POLY, v0=0.1, gain=1.0)
    assert m.coulomb(1) == pytest.approx(2.5)
    assert m.coulomb(-1) == pytest.approx(2.2)


@pytest.mark.parametrize("m", ALL_MODELS, ids=IDS)
def test_shapes_are_preserved(m: FrictionModel) -> None:
    v = np.linspace(-1, 1, 12).reshape(3, 4)
    for f in (m.torque, m.torque_smooth, m.dtorque_smooth, m.in_range):
        out = f(v)
        assert isinstance(out, np.ndarray) and out.shape == (3, 4)
    s = m.torque(0.3)
    assert isinstance(s, np.ndarray) and s.shape == ()
    assert m.torque_smooth([0.1, 0.2]).shape == (2,)


@pytest.mark.parametrize("m", ALL_MODELS, ids=IDS)
def test_zero_at_rest_and_supplied_power_non_negative(m: FrictionModel) -> None:
    assert float(m.torque(0.0)) == 0.0
    v = np.random.default_rng(1).uniform(-2.0, 2.0, 500)
    assert np.all(m.torque(v) * v >= 0.0)


@pytest.mark.parametrize("m", ODD_MODELS, ids=ODD_IDS)
@settings(max_examples=60, deadline=None)
@given(v=st.floats(min_value=-5.0, max_value=5.0, allow_nan=False))
def test_odd_symmetry(m: FrictionModel, v: float) -> None:
    assert float(m.torque(-v)) == pytest.approx(-float(m.torque(v)), rel=1e-12, abs=1e-12)
    assert float(m.torque_smooth(-v)) == pytest.approx(
        -float(m.torque_smooth(v)), rel=1e-12, abs=1e-12
    )
    assert float(m.dtorque_smooth(-v)) == pytest.approx(float(m.dtorque_smooth(v)), rel=1e-10)
    assert m.coulomb(1) == m.coulomb(-1)


def test_asymmetric_polynomial_is_not_odd() -> None:
    assert float(POLY.torque(1.0)) != pytest.approx(-float(POLY.torque(-1.0)))


# --------------------------------------------------------------------------- smoothing


@pytest.mark.parametrize("m", ALL_MODELS, ids=IDS)
def test_smooth_tends_to_exact_away_from_zero(m: FrictionModel) -> None:
    v = np.concatenate([np.linspace(-3.0, -0.05, 40), np.linspace(0.05, 3.0, 40)])
    errs = [float(np.max(np.abs(m.torque_smooth(v, eps) - m.torque(v))))
            for eps in (1e-1, 1e-2, 1e-3, 1e-4)]
    assert errs[-1] < 1e-6
    assert all(b <= a + 1e-15 for a, b in zip(errs, errs[1:], strict=False))


def test_smooth_cv_closed_form() -> None:
    v = np.array([-0.3, 0.0, 0.01, 0.5])
    np.testing.assert_allclose(CV.torque_smooth(v, 0.05), 2.0 * np.tanh(v / 0.05) + 0.5 * v)
    assert CV.torque_smooth(0.01) == pytest.approx(2.0 * math.tanh(0.01 / DEFAULT_EPS) + 0.005)


def test_smooth_abs_pow() -> None:
    x = np.linspace(-1, 1, 21)
    np.testing.assert_array_equal(smooth_abs_pow(x, 2.0, 0.1), x * x)
    assert smooth_abs_pow(np.array(0.0), 0.7, 0.1) == pytest.approx(0.1**0.7)
    np.testing.assert_allclose(smooth_abs_pow(x, 0.7, 1e-9), np.abs(x) ** 0.7, atol=1e-6)
    away = x[np.abs(x) >= 0.1]
    err = np.abs(smooth_abs_pow(away, 0.7, 1e-3) - np.abs(away) ** 0.7)
    assert np.max(err) < 1e-4  # O(eps²)


@pytest.mark.parametrize("m", ALL_MODELS, ids=IDS)
@pytest.mark.parametrize("eps", [1e-2, 0.2])
def test_dtorque_smooth_matches_finite_differences(m: FrictionModel, eps: float) -> None:
    v = np.concatenate([np.linspace(-2.0, 2.0, 41), [-0.003, 0.0, 0.004]])
    h = 1e-6 * eps
    fd = (m.torque_smooth(v + h, eps) - m.torque_smooth(v - h, eps)) / (2.0 * h)
    d = m.dtorque_smooth(v, eps)
    np.testing.assert_allclose(d, fd, rtol=1e-6, atol=1e-6 * (1.0 + np.max(np.abs(d))))


@pytest.mark.parametrize("m", ALL_MODELS, ids=IDS)
def test_casadi_sx_matches_numpy(m: FrictionModel) -> None:
    x = ca.SX.sym("x")
    eps = 0.03
    expr = m.torque_smooth(x, eps)
    assert isinstance(expr, ca.SX)
    f = ca.Function("f", [x], [expr, ca.jacobian(expr, x)])
    v = np.array([-2.1, -0.4, -0.01, 0.0, 0.02, 0.3, 1.7])
    tau, dtau = f(ca.DM(v).T)
    np.testing.assert_allclose(np.asarray(tau).ravel(), m.torque_smooth(v, eps), rtol=1e-12,
                               atol=1e-12)
    np.testing.assert_allclose(np.asarray(dtau).ravel(), m.dtorque_smooth(v, eps), rtol=1e-9,
                               atol=1e-9)


@pytest.mark.parametrize("m", [CV, ST_EXP, POLY, LSP], ids=["cv", "stribeck_a07", "poly", "lsp"])
def test_casadi_mx_and_dm(m: FrictionModel) -> None:
    x = ca.MX.sym("x", 3)
    expr = m.torque_smooth(x, 0.05)
    assert isinstance(expr, ca.MX)
    v = np.array([-0.5, 0.0, 0.8])
    out = ca.Function("f", [x], [expr])(v)
    np.testing.assert_allclose(np.asarray(out).ravel(), m.torque_smooth(v, 0.05), rtol=1e-12,
                               atol=1e-12)
    dm = m.torque_smooth(ca.DM(v), 0.05)
    assert isinstance(dm, ca.DM)
    np.testing.assert_allclose(np.asarray(dm).ravel(), m.torque_smooth(v, 0.05), rtol=1e-12,
                               atol=1e-12)


def test_no_friction_casadi_keeps_type() -> None:
    x = ca.SX.sym("x", 2)
    out = NoFriction().torque_smooth(x)
    assert isinstance(out, ca.SX) and out.shape == (2, 1)


# --------------------------------------------------------------------------- range


def test_in_range() -> None:
    np.testing.assert_array_equal(
        POLY.in_range([-3.0, -2.0, 0.0, 2.5, 2.6, np.nan]),
        [False, True, True, True, False, False],
    )
    assert bool(CV.in_range(1e9))
    assert CV.velocity_range == (-math.inf, math.inf)


def test_low_speed_penalty_range_is_intersection() -> None:
    m = LowSpeedPenalty(POLY, v0=0.1, gain=1.0, velocity_range=(-1.0, 5.0))
    assert m.velocity_range == (-1.0, 2.5)
    assert LowSpeedPenalty(POLY, v0=0.1, gain=1.0).velocity_range == (-2.0, 2.5)


# --------------------------------------------------------------------------- fits


def _samples(m: FrictionModel, n: int, noise: float, seed: int,
             vmax: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    v = rng.uniform(-vmax, vmax, n)
    return v, m.torque(v) + noise * rng.standard_normal(n)


def test_fit_coulomb_viscous_recovers_parameters() -> None:
    truth = CoulombViscous(fc=3.0, fv=1.2)
    v, t = _samples(truth, 1000, 0.05, seed=2)
    res = CoulombViscous.fit(v, t)
    assert isinstance(res, FitResult) and isinstance(res.model, CoulombViscous)
    assert set(res.stderr) == {"fc", "fv"}
    for k in ("fc", "fv"):
        assert 0.0 < res.stderr[k] < 0.01
        assert abs(getattr(res.model, k) - getattr(truth, k)) < 5.0 * res.stderr[k]
    assert res.residual_rms == pytest.approx(0.05, rel=0.1)
    assert res.n_samples == 1000
    assert res.model.velocity_range == (float(v.min()), float(v.max()))


def test_fit_coulomb_viscous_stderr_matches_monte_carlo() -> None:
    truth = CoulombViscous(fc=1.0, fv=0.5)
    fits = [CoulombViscous.fit(*_samples(truth, 100, 0.1, seed=s)) for s in range(200)]
    for k in ("fc", "fv"):
        spread = float(np.std([getattr(f.model, k) for f in fits]))
        reported = float(np.mean([f.stderr[k] for f in fits]))
        assert reported == pytest.approx(spread, rel=0.2)


def test_fit_coulomb_viscous_respects_bounds_and_options() -> None:
    v = np.array([-2.0, -1.0, 0.0, 1.0, 2.0, 0.05])
    t = -0.3 * v  # would need fv < 0
    res = CoulombViscous.fit(v, t, min_speed=0.1, velocity_range=(-3.0, 3.0))
    assert res.model.fc >= 0.0 and res.model.fv >= 0.0
    assert res.n_samples == 4
    assert res.model.velocity_range == (-3.0, 3.0)


def test_fit_stribeck_recovers_parameters() -> None:
    truth = Stribeck(fc=2.0, fs=3.5, vs=0.15, fv=0.8)
    v, t = _samples(truth, 1500, 0.03, seed=3)
    res = Stribeck.fit(v, t)
    assert set(res.stderr) == {"fc", "fs", "vs", "fv"}
    for k in ("fc", "fs", "vs", "fv"):
        assert 0.0 < res.stderr[k] < 0.05 * getattr(truth, k)
        assert abs(getattr(res.model, k) - getattr(truth, k)) < 5.0 * res.stderr[k]
    assert res.model.exponent == 2.0
    assert res.residual_rms == pytest.approx(0.03, rel=0.1)


def test_fit_stribeck_with_exponent() -> None:
    truth = Stribeck(fc=2.0, fs=3.5, vs=0.15, fv=0.8, exponent=1.0)
    v, t = _samples(truth, 1500, 0.02, seed=4)
    res = Stribeck.fit(v, t, exponent=2.0, fit_exponent=True)
    assert "exponent" in res.stderr
    assert res.model.exponent == pytest.approx(1.0, abs=max(5.0 * res.stderr["exponent"], 0.02))
    assert res.model.vs == pytest.approx(0.15, abs=5.0 * res.stderr["vs"])
    assert res.residual_rms == pytest.approx(0.02, rel=0.1)


@pytest.mark.parametrize("order", [5, 7])
def test_fit_asymmetric_polynomial_recovers_coefficients(order: int) -> None:
    rng = np.random.default_rng(order)
    p = tuple(rng.normal(0.0, 1.0, order + 1) * 0.5**np.arange(order + 1))
    n = tuple(rng.normal(0.0, 1.0, order + 1) * 0.5**np.arange(order + 1))
    truth = AsymmetricPolynomial(p, n)
    v, t = _samples(truth, 4000, 0.01, seed=10 + order, vmax=2.5)
    res = AsymmetricPolynomial.fit(v, t, order)
    assert len(res.model.pos_coeffs) == order + 1 and len(res.model.neg_coeffs) == order + 1
    assert set(res.stderr) == {f"p{k}" for k in range(order + 1)} | {
        f"n{k}" for k in range(order + 1)
    }
    for side, coeffs in (("p", p), ("n", n)):
        got = res.model.pos_coeffs if side == "p" else res.model.neg_coeffs
        for k, c in enumerate(coeffs):
            se = res.stderr[f"{side}{k}"]
            assert 0.0 < se < math.inf
            assert abs(got[k] - c) < 5.0 * se
    assert res.residual_rms == pytest.approx(0.01, rel=0.1)
    grid = np.linspace(-2.4, 2.4, 101)
    np.testing.assert_allclose(res.model.torque(grid), truth.torque(grid), atol=0.01)


def test_fit_asymmetric_polynomial_orders_per_side() -> None:
    truth = AsymmetricPolynomial((1.0, 0.5), (-0.8, 0.4, 0.1))
    v, t = _samples(truth, 400, 0.0, seed=5)
    res = AsymmetricPolynomial.fit(v, t, (1, 2))
    np.testing.assert_allclose(res.model.pos_coeffs, truth.pos_coeffs, atol=1e-10)
    np.testing.assert_allclose(res.model.neg_coeffs, truth.neg_coeffs, atol=1e-10)
    assert res.residual_rms < 1e-10


def test_fit_unidentifiable_parameter_reports_inf() -> None:
    # All samples in motion at a single speed per side: p1 cannot be separated from p0.
    v = np.array([1.0] * 5 + [-1.0] * 5)
    t = np.where(v > 0, 2.0, -2.0) + np.linspace(-0.01, 0.01, 10)
    res = AsymmetricPolynomial.fit(v, t, 1)
    assert math.isinf(res.stderr["p1"])


# --------------------------------------------------------------------------- serialisation


def test_to_dict_form() -> None:
    assert CV.to_dict() == {"type": "coulomb_viscous", "fc": 2.0, "fv": 0.5}
    assert POLY.to_dict()["velocity_range"] == [-2.0, 2.5]
    assert POLY.to_dict()["pos_coeffs"] == [1.5, 0.8, -0.1, 0.02]
    d = LSP.to_dict()
    assert d["base"]["type"] == "stribeck" and d["type"] == "low_speed_penalty"


@pytest.mark.parametrize("m", ALL_MODELS, ids=IDS)
def test_dict_round_trip(m: FrictionModel) -> None:
    assert friction_from_dict(m.to_dict()) == m
    assert type(m).from_dict(m.to_dict()) == m


def test_yaml_round_trip(tmp_path: Path) -> None:
    models: dict[str, FrictionModel] = {
        "joint_1": CV,
        "joint_2": ST_EXP,
        "joint_3": POLY,
        "joint_4": LowSpeedPenalty(POLY, v0=0.05, gain=1.5, velocity_range=(-1.0, math.inf)),
        "joint_5": NoFriction(),
        "joint_6": LowSpeedPenalty(LSP, v0=0.01, gain=0.5),
    }
    path = tmp_path / "friction.yaml"
    dump_friction_yaml(models, path)
    back = load_friction_yaml(path)
    assert back == models
    assert list(back) == list(models)
    v = np.linspace(-3, 3, 31)
    for k, m in models.items():
        np.testing.assert_array_equal(back[k].torque(v), m.torque(v))


def test_yaml_hand_written(tmp_path: Path) -> None:
    path = tmp_path / "f.yaml"
    path.write_text(
        "joint_1: {type: coulomb_viscous, fc: 1, fv: 0.25}\n"
        "joint_2:\n"
        "  type: stribeck\n  fc: 1.0\n  fs: 2.0\n  vs: 0.1\n  fv: 0.3\n"
        "  velocity_range: [-.inf, 2.0]\n",
        encoding="utf-8",
    )
    models = load_friction_yaml(str(path))
    assert models["joint_1"] == CoulombViscous(1.0, 0.25)
    assert models["joint_2"] == Stribeck(1.0, 2.0, 0.1, 0.3, velocity_range=(-math.inf, 2.0))


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: CoulombViscous(-1.0, 0.0), r"^fc: expected a non-negative number"),
        (lambda: CoulombViscous(1.0, -0.1), r"^fv: expected a non-negative number"),
        (lambda: CoulombViscous(math.nan, 0.0), r"^fc: expected a finite number"),
        (lambda: CoulombViscous(1.0, math.inf), r"^fv: expected a finite number"),
        (lambda: CoulombViscous("1.0", 0.0), r"^fc: expected a number, got '1.0'"),  # type: ignore[arg-type]
        (lambda: CoulombViscous(True, 0.0), r"^fc: expected a number"),
        (lambda: Stribeck(2.0, 1.0, 0.1, 0.0), r"^fs: expected a static level >= fc"),
        (lambda: Stribeck(1.0, 2.0, 0.0, 0.0), r"^vs: expected a positive number"),
        (lambda: Stribeck(1.0, 2.0, 0.1, 0.0, exponent=0.0), r"^exponent: expected a positive"),
        (lambda: AsymmetricPolynomial([], [1.0]), r"^pos_coeffs: expected at least 1"),
        (lambda: AsymmetricPolynomial([1.0], [1.0, math.nan]), r"^neg_coeffs\[1\]: expected a fin"),
        (lambda: AsymmetricPolynomial("12", [1.0]),  # type: ignore[arg-type]
         r"^pos_coeffs: expected a list of numbers"),
        (lambda: AsymmetricPolynomial([1.0], 3.0), r"^neg_coeffs: expected a list"),  # type: ignore[arg-type]
        (lambda: CoulombViscous(1.0, 0.0, velocity_range=(1.0, 1.0)),
         r"^velocity_range: expected low < high"),
        (lambda: CoulombViscous(1.0, 0.0, velocity_range=(math.nan, 1.0)),
         r"^velocity_range\[0\]: expected a number or ±inf, got NaN"),
        (lambda: CoulombViscous(1.0, 0.0, velocity_range=(0.0, 1.0, 2.0)),  # type: ignore[arg-type]
         r"^velocity_range: expected a pair"),
        (lambda: CoulombViscous(1.0, 0.0, velocity_range=(0.0, "x")),  # type: ignore[arg-type]
         r"^velocity_range\[1\]: expected a number"),
        (lambda: LowSpeedPenalty("cv", 0.1, 1.0), r"^base: expected a FrictionModel"),  # type: ignore[arg-type]
        (lambda: LowSpeedPenalty(CV, 0.0, 1.0), r"^v0: expected a positive number"),
        (lambda: LowSpeedPenalty(CV, 0.1, -1.0), r"^gain: expected a non-negative number"),
        (lambda: LowSpeedPenalty(POLY, 0.1, 1.0, velocity_range=(3.0, 4.0)),
         r"^velocity_range: expected an interval overlapping"),
    ],
)
def test_constructor_errors(make: Any, match: str) -> None:
    with pytest.raises(InvalidInput, match=match):
        make()


def test_invalid_input_is_a_joulepath_value_error() -> None:
    with pytest.raises(JoulepathError):
        CoulombViscous(-1.0, 0.0)
    with pytest.raises(ValueError, match="fc"):
        CoulombViscous(-1.0, 0.0)


def test_evaluation_errors() -> None:
    with pytest.raises(InvalidInput, match=r"^eps: expected a positive number"):
        CV.torque_smooth(1.0, eps=0.0)
    with pytest.raises(InvalidInput, match=r"^eps: expected a finite number"):
        CV.dtorque_smooth(1.0, eps=math.inf)
    with pytest.raises(InvalidInput, match=r"^qd: expected numbers \(use torque_smooth"):
        CV.torque(ca.SX.sym("x"))
    with pytest.raises(InvalidInput, match=r"^qd: expected numbers \(use torque_smooth"):
        CV.dtorque_smooth(ca.SX.sym("x"))
    with pytest.raises(InvalidInput, match=r"^qd: expected numbers, got 'fast'"):
        CV.torque("fast")
    with pytest.raises(InvalidInput, match=r"^qd: expected numbers"):
        CV.torque_smooth([1.0, "a"])  # type: ignore[arg-type]
    for bad in (0, 2, True, 1.5):
        with pytest.raises(InvalidInput, match=r"^direction: expected \+1 or -1"):
            CV.coulomb(bad)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("d", "match"),
    [
        ({"fc": 1.0, "fv": 0.0}, r"^j1\.type: expected one of \[.*'coulomb_viscous'.*no 'type'"),
        ({"type": "magic", "fc": 1.0}, r"^j1\.type: expected one of .*got 'magic'"),
        ({"type": 3}, r"^j1\.type: expected one of .*got 3"),
        ({"type": "coulomb_viscous", "fc": 1.0}, r"^j1\.fv: expected the coulomb_viscous fields"
                                                 r" \['fc', 'fv'\], got missing key\(s\) \['fv'\]"),
        ({"type": "coulomb_viscous", "fc": 1.0, "fv": 0.1, "fs": 2.0},
         r"^j1\.fs: expected one of the coulomb_viscous fields .*unknown key\(s\) \['fs'\]"),
        ({"type": "coulomb_viscous", "fc": -1.0, "fv": 0.1},
         r"^j1\.fc: expected a non-negative number, got -1\.0"),
        ({"type": "coulomb_viscous", "fc": ".nan", "fv": 0.1}, r"^j1\.fc: expected a number"),
        ({"type": "coulomb_viscous", "fc": math.inf, "fv": 0.1}, r"^j1\.fc: expected a finite"),
        ({"type": "stribeck", "fc": 1.0, "fs": 2.0, "vs": -0.1, "fv": 0.0},
         r"^j1\.vs: expected a positive number"),
        ({"type": "asymmetric_polynomial", "pos_coeffs": [1.0, None], "neg_coeffs": [-1.0]},
         r"^j1\.pos_coeffs\[1\]: expected a number, got None"),
        ({"type": "asymmetric_polynomial", "pos_coeffs": [1.0], "neg_coeffs": [-1.0],
          "velocity_range": [2.0, 1.0]}, r"^j1\.velocity_range: expected low < high"),
        ({"type": "low_speed_penalty", "v0": 0.1, "gain": 1.0,
          "base": {"type": "stribeck", "fc": 3.0, "fs": 2.0, "vs": 0.1, "fv": 0.0}},
         r"^j1\.base\.fs: expected a static level >= fc"),
        ({"type": "low_speed_penalty", "v0": 0.1, "gain": 1.0, "base": "cv"},
         r"^j1\.base: expected a mapping with a 'type' key"),
        ({"type": "low_speed_penalty", "v0": 0.1, "base": {"type": "none"}},
         r"^j1\.gain: expected the low_speed_penalty fields"),
        ({"type": "low_speed_penalty", "v0": -0.1, "gain": 1.0, "base": {"type": "none"}},
         r"^j1\.v0: expected a positive number"),
    ],
)
def test_from_dict_errors(d: dict[str, Any], match: str) -> None:
    with pytest.raises(InvalidInput, match=match):
        friction_from_dict(d, "j1")


def test_from_dict_error_paths_misc() -> None:
    with pytest.raises(InvalidInput, match=r"^friction: expected a mapping with a 'type' key"):
        friction_from_dict([1, 2])  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match=r"^j\.type: expected 'stribeck', got 'none'"):
        Stribeck.from_dict({"type": "none"}, "j")
    with pytest.raises(InvalidInput, match=r"^j: expected a mapping of friction model fields"):
        Stribeck.from_dict(3.0, "j")  # type: ignore[arg-type]
    # "type" is optional when the class is known.
    assert CoulombViscous.from_dict({"fc": 1.0, "fv": 2.0}) == CoulombViscous(1.0, 2.0)


def test_yaml_errors(tmp_path: Path) -> None:
    p = tmp_path / "f.yaml"
    p.write_text("joint_1: {type: coulomb_viscous, fc: 1.0, fv: -2.0}\n", encoding="utf-8")
    with pytest.raises(InvalidInput, match=r"^joint_1\.fv: expected a non-negative number"):
        load_friction_yaml(p)
    p.write_text("joint_2: {type: coulomb_viscous, fc: .nan, fv: 1.0}\n", encoding="utf-8")
    with pytest.raises(InvalidInput, match=r"^joint_2\.fc: expected a finite number"):
        load_friction_yaml(p)
    p.write_text("- 1\n- 2\n", encoding="utf-8")
    with pytest.raises(InvalidInput, match=r"expected a mapping: joint name -> friction model, got"
                                           r" list"):
        load_friction_yaml(p)
    p.write_text("", encoding="utf-8")
    with pytest.raises(InvalidInput, match=r"got an empty file"):
        load_friction_yaml(p)
    p.write_text("joint_1: {type: [\n", encoding="utf-8")
    with pytest.raises(InvalidInput, match=r"expected valid YAML"):
        load_friction_yaml(p)
    p.write_text("1: {type: none}\n", encoding="utf-8")
    with pytest.raises(InvalidInput, match=r"expected joint names that are strings, got 1"):
        load_friction_yaml(p)
    p.write_text("joint_1: 3.0\n", encoding="utf-8")
    with pytest.raises(InvalidInput, match=r"^joint_1: expected a mapping with a 'type' key"):
        load_friction_yaml(p)
    p.write_text("{}\n", encoding="utf-8")
    assert load_friction_yaml(p) == {}
    with pytest.raises(InvalidInput, match=r"friction file: .*missing\.yaml' \(not found\)"):
        load_friction_yaml(tmp_path / "missing.yaml")


def test_dump_errors(tmp_path: Path) -> None:
    p = tmp_path / "f.yaml"
    with pytest.raises(InvalidInput, match=r"^joint_1: expected a FrictionModel, got dict"):
        dump_friction_yaml({"joint_1": {"type": "none"}}, p)  # type: ignore[dict-item]
    with pytest.raises(InvalidInput, match=r"^models: expected joint names that are strings"):
        dump_friction_yaml({1: CV}, p)  # type: ignore[dict-item]
    with pytest.raises(InvalidInput, match=r"^models: expected a mapping"):
        dump_friction_yaml([CV], p)  # type: ignore[arg-type]
    assert not p.exists()


def test_fit_errors() -> None:
    v = np.linspace(-1, 1, 20)
    with pytest.raises(InvalidInput, match=r"^tau: expected an array of shape \(20,\) like qd"):
        CoulombViscous.fit(v, v[:5])
    with pytest.raises(InvalidInput, match=r"^qd: expected an array of shape \(any\)"):
        CoulombViscous.fit(v.reshape(4, 5), v.reshape(4, 5))
    with pytest.raises(InvalidInput, match=r"^tau: expected finite numbers"):
        CoulombViscous.fit(v, np.full(20, np.nan))
    with pytest.raises(InvalidInput, match=r"^min_speed: expected a non-negative number"):
        CoulombViscous.fit(v, v, min_speed=-1.0)
    with pytest.raises(InvalidInput, match=r"^qd: expected more than 2 samples"):
        CoulombViscous.fit([0.0, 0.0, 1.0, -1.0], [0.0, 0.0, 1.0, -1.0])
    with pytest.raises(InvalidInput, match=r"^qd: expected more than 4 samples"):
        Stribeck.fit(v, v, min_speed=0.85)
    with pytest.raises(InvalidInput, match=r"^exponent: expected a start value in"):
        Stribeck.fit(v, v, exponent=20.0, fit_exponent=True)
    with pytest.raises(InvalidInput, match=r"^qd < 0: expected more than 3 samples"):
        AsymmetricPolynomial.fit(np.linspace(0.1, 1, 20), np.ones(20), 2)
    with pytest.raises(InvalidInput, match=r"^order: expected a non-negative integer"):
        AsymmetricPolynomial.fit(v, v, -1)
    with pytest.raises(InvalidInput, match=r"^order: expected a non-negative integer"):
        AsymmetricPolynomial.fit(v, v, 2.5)  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match=r"^velocity_range: expected low < high"):
        CoulombViscous.fit(v, v, velocity_range=(1.0, -1.0))
    with pytest.raises(InvalidInput, match=r"^qd: expected at least two distinct velocities"):
        CoulombViscous.fit(np.ones(5), np.ones(5))


def test_registry_rejects_duplicate_names() -> None:
    @dataclass(frozen=True)
    class Impostor(NoFriction):
        type_name = "coulomb_viscous"

    with pytest.raises(ValueError, match="already registered by CoulombViscous"):
        register_friction(Impostor)


def test_custom_model_can_be_registered(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(friction_base, "_REGISTRY", dict(friction_base._REGISTRY))

    @dataclass(frozen=True)
    class Constant(FrictionModel):
        type_name = "test_constant"
        level: float

        def _torque(self, x: np.ndarray) -> np.ndarray:
            return np.asarray(self.level * np.sign(x))

        def _torque_smooth(self, x: Any, eps: float, ops: Ops) -> Any:
            return self.level * ops.tanh(x / eps)

        def _dtorque_smooth(self, x: np.ndarray, eps: float) -> np.ndarray:
            return np.asarray(self.level * (1 - np.tanh(x / eps) ** 2) / eps)

        def _limit(self, direction: int) -> float:
            return self.level * direction

    register_friction(Constant)
    assert "test_constant" in friction_base.registered_types()
    m = friction_from_dict({"type": "test_constant", "level": 2.0})
    assert m == Constant(2.0)
    assert float(m.torque(-1.0)) == -2.0
    monkeypatch.undo()
    assert "test_constant" not in friction_base.registered_types()


@pytest.mark.parametrize("m", [*ALL_MODELS, Scaled(CV, 1.3)], ids=[*IDS, "scaled"])
@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_magnitude_is_the_exact_law_on_one_side(m: FrictionModel, direction: float) -> None:
    """Oracle: direction · torque(direction · w), the exact NumPy law, away from zero.

    The CasADi form the NLP builds (an SX function of w) gives the same values.
    """
    w = np.linspace(0.05, 3.0, 23)
    exact = direction * m.torque(direction * w)
    rtol = 1e-12
    np.testing.assert_allclose(m.magnitude(w, direction), exact, rtol=rtol, atol=1e-12)
    x = ca.SX.sym("w", w.size)
    f = ca.Function("f", [x], [m.magnitude(x, direction)])
    np.testing.assert_allclose(np.asarray(f(w)).ravel(), exact, rtol=rtol, atol=1e-12)


def test_magnitude_default_goes_through_the_smooth_law() -> None:
    """A model without a closed form: the smooth law on the known side (tanh ≈ ±1 there)."""

    @dataclass(frozen=True)
    class Cubic(FrictionModel):
        type_name = "test_cubic_magnitude"

        def _torque(self, x: Any) -> Any:
            return np.asarray(x**3)

        def _torque_smooth(self, x: Any, eps: float, ops: Ops) -> Any:
            return x**3

        def _dtorque_smooth(self, x: Any, eps: float) -> Any:
            return np.asarray(3 * x**2)

        def _limit(self, direction: int) -> float:
            return 0.0

    w = np.linspace(0.1, 2.0, 5)
    for d in (1.0, -1.0):
        np.testing.assert_allclose(Cubic().magnitude(w, d), w**3, rtol=1e-12)
