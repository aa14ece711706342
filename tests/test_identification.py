"""Friction identification: experiment design, logs, fits — validated on simulated logs."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from joulepath.errors import InvalidInput
from joulepath.friction import CoulombViscous, Stribeck, load_friction_yaml
from joulepath.identification import (
    FrictionIdentification,
    FrictionLog,
    constant_velocity_profile,
    design_experiments,
    identify_friction,
    read_log_csv,
    savgol_derivative,
    simulate_experiments,
)
from joulepath.robot import Robot
from joulepath.simulation import SensorNoise, perturbed_robot

#: The true friction of the simulated robot: not the planning model's (irb1600 defaults),
#: with stiction on joints 1 and 2.
TRUE = (Stribeck(20.0, 30.0, 0.03, 10.0), Stribeck(35.0, 45.0, 0.03, 7.0),
        CoulombViscous(14.0, 8.0))
POSE = np.array([0.0, 0.3, 0.2])
SPEEDS = [0.15, 0.3, 0.5, 0.8]


@pytest.fixture(scope="module")
def true_robot(irb3: Robot) -> Robot:
    return perturbed_robot(irb3, friction=TRUE)


@pytest.fixture(scope="module")
def log_csv(irb3: Robot, true_robot: Robot, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Closed-loop logs with encoder and torque noise, written to CSV without qd."""
    plan = design_experiments(irb3, [0, 1, 2], SPEEDS, pose=POSE, travel=0.8)
    log = simulate_experiments(plan, irb3, plant=true_robot, include_qd=False,
                               noise=SensorNoise(encoder=2e-5, torque=1.0, seed=7))
    path = tmp_path_factory.mktemp("logs") / "friction_log.csv"
    log.write_csv(path)
    return path


@pytest.fixture(scope="module")
def ident(irb3: Robot, log_csv: Path) -> FrictionIdentification:
    # joulepath's simulator logs the torque command held over the next period: "hold".
    return identify_friction(read_log_csv(log_csv), irb3, gravity="symmetric", order=2,
                             torque_timing="hold")


def test_constant_velocity_profile_is_eq_4_1() -> None:
    t = np.linspace(0.0, 4.0, 4001)
    q, qd, qdd = constant_velocity_profile(t, speed=0.5, accel_time=0.2, period=4.0)
    assert np.max(qd) == pytest.approx(0.5) and np.min(qd) == pytest.approx(-0.5)
    plateau = (t > 0.2) & (t < 1.8)
    assert np.all(np.abs(qd[plateau] - 0.5) < 1e-12) and np.all(qdd[plateau] == 0.0)
    assert q[-1] == pytest.approx(0.0, abs=1e-12)  # back where it started
    assert np.max(q) == pytest.approx(0.5 * (2.0 - 0.2))  # a₂ (T/2 − t₁)
    assert np.allclose(np.gradient(q, t)[1:-1], qd[1:-1], atol=1e-3)


def test_design_covers_both_directions(irb3: Robot, tmp_path: Path) -> None:
    plan = design_experiments(irb3, [1], [0.2, 0.5], pose=POSE, travel=0.8)
    assert [e.speed for e in plan.experiments] == [0.2, 0.5]
    e = plan.experiments[1]
    assert np.max(e.qd[:, 1]) == pytest.approx(0.5) and np.min(e.qd[:, 1]) == pytest.approx(-0.5)
    assert np.allclose(e.q[:, [0, 2]], POSE[[0, 2]])  # the other joints hold the pose
    assert e.q[:, 1].max() - e.q[:, 1].min() == pytest.approx(0.8, abs=1e-4)
    assert e.q[0, 1] == pytest.approx(e.q[-1, 1]) and e.qd[0, 1] == e.qd[-1, 1] == 0.0
    out = tmp_path / "experiments.csv"
    plan.write_csv(out)
    header = out.read_text().splitlines()[0].split(",")
    assert header[:4] == ["t", "q1", "q2", "q3"] and header[-1] == "experiment"
    with pytest.raises(InvalidInput, match="speeds"):
        design_experiments(irb3, [0], [5.0])
    with pytest.raises(InvalidInput, match="travel"):
        design_experiments(irb3, [0], [1.0], travel=0.3)
    with pytest.raises(InvalidInput, match="joints"):
        design_experiments(irb3, [3], [0.5])


@pytest.mark.parametrize("joint", [0, 1, 2])
def test_recovers_coulomb_and_viscous_within_5_percent(ident: FrictionIdentification,
                                                       joint: int) -> None:
    fit = ident.joint(joint).coulomb_viscous
    true = TRUE[joint]
    assert fit.model.fc == pytest.approx(true.fc, rel=0.05)
    assert fit.model.fv == pytest.approx(true.fv, rel=0.05)
    # The reported uncertainty is meaningful: the truth lies within a few standard errors.
    assert abs(fit.model.fc - true.fc) < 6 * fit.stderr["fc"] + 0.01 * true.fc
    assert fit.residual_rms < 0.5


def test_model_gravity_agrees_with_symmetric(irb3: Robot, log_csv: Path,
                                             ident: FrictionIdentification) -> None:
    other = identify_friction(read_log_csv(log_csv), irb3, gravity="model", order=2,
                              torque_timing="hold")
    for j in range(3):
        a, b = other.joint(j).coulomb_viscous.model, ident.joint(j).coulomb_viscous.model
        assert a.fc == pytest.approx(TRUE[j].fc, rel=0.05)
        assert a.fv == pytest.approx(b.fv, rel=0.05)


def test_fits_and_yaml_for_robots(irb3: Robot, ident: FrictionIdentification,
                                  tmp_path: Path) -> None:
    jf = ident.joint("joint_2")
    # The speeds (≥ 0.15 rad/s) lie far above the true Stribeck speed (0.03 rad/s): the
    # data cannot determine F_s and v_s (standard errors ≫ the values); that fit is
    # refused with a note, not written.
    assert jf.stribeck is None and jf.polynomial is not None
    assert any("Stribeck fit degenerate" in n for n in jf.notes)
    assert len(jf.polynomial.model.pos_coeffs) == 3  # order 2
    # Points come in ± pairs (eq. 4.8) and the polynomial passes near them.
    assert np.allclose(jf.velocity, -jf.velocity[::-1]) and np.all(jf.stderr > 0)
    assert np.max(np.abs(jf.polynomial.model.torque(jf.velocity) - jf.torque)) < 0.5
    out = tmp_path / "friction.yaml"
    with pytest.warns(UserWarning, match="Coulomb \\+ viscous fit instead"):
        messages = ident.write_yaml(out, "stribeck")
    assert any(m.startswith("joint_2:") for m in messages)
    loaded = load_friction_yaml(out)
    assert list(loaded) == ["joint_1", "joint_2", "joint_3"]
    assert loaded["joint_2"] == jf.coulomb_viscous.model or (
        isinstance(loaded["joint_2"], CoulombViscous)
        and loaded["joint_2"].fc == pytest.approx(jf.coulomb_viscous.model.fc))
    fric = ident.friction_for(irb3, "coulomb_viscous")
    assert isinstance(fric[2], CoulombViscous)
    assert fric[2].fc == pytest.approx(ident.joint(2).coulomb_viscous.model.fc)
    with pytest.raises(InvalidInput, match="kind"):
        jf.model("lugre")  # type: ignore[arg-type]


def test_savgol_derivative() -> None:
    t = np.arange(0.0, 3.0, 0.004)
    q = np.column_stack([np.sin(2 * t), 0.3 * t])
    rng = np.random.default_rng(0)
    qd = savgol_derivative(t, q + rng.normal(0.0, 1e-6, q.shape), 0.1, "test")
    assert np.max(np.abs(qd[:, 0] - 2 * np.cos(2 * t))) < 5e-3
    assert np.allclose(qd[:, 1], 0.3, atol=1e-3)
    with pytest.raises(InvalidInput, match="uniformly sampled"):
        savgol_derivative(t ** 1.1, q, 0.1, "test")


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_bad_logs_name_file_and_field(tmp_path: Path, irb3: Robot) -> None:
    with pytest.raises(InvalidInput, match="no such file"):
        read_log_csv(tmp_path / "missing.csv")
    with pytest.raises(InvalidInput, match="empty file"):
        read_log_csv(_write(tmp_path / "empty.csv", ""))
    with pytest.raises(InvalidInput, match=r"bad_tau\.csv: header.*tau2"):
        read_log_csv(_write(tmp_path / "bad_tau.csv", "t,q1,q2,tau1\n0,0,0,0\n"))
    with pytest.raises(InvalidInput, match="qd1..qd2 or none"):
        read_log_csv(_write(tmp_path / "qd.csv", "t,q1,q2,qd1,tau1,tau2\n0,0,0,0,0,0\n"))
    with pytest.raises(InvalidInput, match=r"line 3, column 'q2'"):
        read_log_csv(_write(tmp_path / "nan.csv", "t,q1,q2,tau1,tau2\n0,0,0,0,0\n"
                            "0.1,0,abc,0,0\n"))
    with pytest.raises(InvalidInput, match="strictly increasing"):
        read_log_csv(_write(tmp_path / "time.csv", "t,q1,tau1\n0,0,0\n0.2,0,0\n0.1,0,0\n"))
    # A log in which nothing moves at a constant speed: a sine swing.
    t = np.arange(0.0, 6.0, 0.004)
    q = np.column_stack([0.3 * np.sin(3 * t), np.zeros_like(t), np.zeros_like(t)])
    sine = FrictionLog(t=t, q=q, tau=np.zeros_like(q), source="sine.csv")
    with pytest.raises(InvalidInput, match=r"sine\.csv.*constant-velocity windows.*none"):
        identify_friction(sine, irb3)
    with pytest.raises(InvalidInput, match="robot model"):
        identify_friction(read_log_csv(_write(
            tmp_path / "ramp.csv", "t,q1,tau1\n" + "".join(
                f"{k * 0.004:.3f},{0.2 * k * 0.004:.6f},1\n" for k in range(600)))),
            gravity="model")


def test_plot_and_core_without_matplotlib(ident: FrictionIdentification, tmp_path: Path) -> None:
    from joulepath.identification.plots import plot_friction_map

    out = tmp_path / "map.png"
    fig = plot_friction_map(ident, out)
    assert out.stat().st_size > 1000 and len(fig.axes) == 3
    code = ("import sys, joulepath.simulation, joulepath.identification; "
            "print('matplotlib' in sys.modules)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert res.stdout.strip() == "False"


def test_the_shipped_example_log_identifies_its_true_friction(tmp_path: Path) -> None:
    """examples/friction_log/friction_log.csv (see make_log.py there): simulated on a
    robot with 1.3x the built-in friction; identify-friction on it, as the README says
    to try it, recovers that friction."""
    import yaml
    from typer.testing import CliRunner

    from joulepath.cli import app
    from joulepath.robots import irb1600

    log = Path(__file__).resolve().parents[1] / "examples" / "friction_log" / "friction_log.csv"
    out = tmp_path / "friction.yaml"
    res = CliRunner().invoke(app, ["--quiet", "identify-friction", str(log), "--out", str(out),
                                   "--torque-timing", "hold"])
    assert res.exit_code == 0, res.output
    found = yaml.safe_load(out.read_text())
    robot = irb1600(simplified=True)
    for name, f in zip(robot.joint_names, robot.friction, strict=True):
        assert found[name]["fc"] == pytest.approx(1.3 * f.fc, rel=0.03), name  # type: ignore[attr-defined]
        assert found[name]["fv"] == pytest.approx(1.3 * f.fv, rel=0.05), name  # type: ignore[attr-defined]


def test_a_log_with_torques_no_joint_has_is_refused(tmp_path: Path) -> None:
    """Torques of 1e300 N·m (a corrupt export) overflowed the fit into an internal error;
    now exit 2 naming the column, the bound and the row."""
    from typer.testing import CliRunner

    from joulepath.cli import app

    log = Path(__file__).resolve().parents[1] / "examples" / "friction_log" / "friction_log.csv"
    lines = log.read_text().splitlines()
    header = lines[0].split(",")
    cols = [i for i, h in enumerate(header) if h.startswith("tau")]
    out = [lines[0]]
    for line in lines[1:400]:
        cells = line.split(",")
        for i in cols:
            cells[i] = repr(float(cells[i]) * 1e300)
        out.append(",".join(cells))
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(out) + "\n")
    res = CliRunner().invoke(app, ["identify-friction", str(bad), "--out",
                                   str(tmp_path / "f.yaml")])
    assert res.exit_code == 2, res.output
    text = " ".join(res.output.split())
    assert "tau" in text and "within ±1e+07" in text and "row 1" in text
    assert not (tmp_path / "f.yaml").exists()
