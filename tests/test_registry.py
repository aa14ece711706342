"""The registries: a toy energy model and a toy method, defined here alone, run through the CLI.

Oracles: the toy model prices twice the no-regeneration energy (so its figure must be
exactly 2 × ``no_regen`` for every method); the toy method drives the cyclic circle at
the constant speed L/T, which is the industrial baseline's law on this circle (no cap
cuts v100), so its energies must equal the baseline's. Through the IPOPT back end and
the DP certificate, the toy's optimum is the no_regen optimum at twice the energy (the
DP exactly: the same level path, energy doubled to 1e-12).
"""

from __future__ import annotations

import json
import textwrap
from collections.abc import Iterator
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from typer.testing import CliRunner

from joulepath.cli import app
from joulepath.energy import EnergyModel, NoRegen, ObjectiveTerms, profile_energy
from joulepath.energy.registry import register_energy_model, unregister_energy_model
from joulepath.errors import InvalidInput, ModelError
from joulepath.joint_path import JointPath
from joulepath.path import Circle
from joulepath.profile import Profile
from joulepath.robot import Robot
from joulepath.timelaw import CycleTime, Problem, Solution, Status, evaluate
from joulepath.timelaw.certificate import dp_optimum, energy_floor, slow_limit
from joulepath.timelaw.methods import (
    energy_optimal,
    method_spec,
    register_method,
    unregister_method,
)
from joulepath.timelaw.solvers._nlp import PathNLP


class DoubleNoRegen(EnergyModel):
    """Toy: twice the positive mechanical power, F = Σ_j 2 max(τ_j q̇_j, 0).

    Everything its consumers need is here: the evaluator's and simulator's power maps
    and the objective terms the NLP, the banded solver, the DP and the energy floor read.
    """

    name = "toy_double"
    mechanical = True

    def joint_power(self, tau: np.ndarray, qd: np.ndarray, robot: Robot) -> np.ndarray:
        return np.asarray(tau) * np.asarray(qd)

    def supply_power(self, joint_power: np.ndarray) -> np.ndarray:
        return np.sum(2.0 * np.maximum(joint_power, 0.0), axis=-1)

    def joint_share(self, joint_power: np.ndarray) -> np.ndarray:
        return 2.0 * np.maximum(joint_power, 0.0)

    def objective_terms(self, robot: Robot) -> ObjectiveTerms:
        dof = robot.dof
        return ObjectiveTerms("path", True, np.zeros(dof), np.zeros(dof), np.zeros(dof),
                              tuple(((j,), 2.0) for j in range(dof)))


class InheritsNoRegenTerms(NoRegen):
    """A subclass that changes the power maps but not the objective terms (a bug)."""

    name = "toy_inherits"

    def supply_power(self, joint_power: np.ndarray) -> np.ndarray:
        return 2.0 * super().supply_power(joint_power)


def constant_speed(problem: Problem, *, scale: float = 1.0) -> Solution:
    """Toy method: b = (scale · L/T)² everywhere (cyclic, fixed T)."""
    assert problem.cycle_time.value is not None
    v = scale * problem.path.length / problem.cycle_time.value
    return evaluate(problem, Profile(problem.s, np.full(problem.s.shape, v * v)), "toy_speed")


@pytest.fixture()
def toys() -> Iterator[None]:
    register_energy_model("toy_double", DoubleNoRegen, description="toy")
    register_method("toy_speed", constant_speed, needs_cyclic=True, description="toy")
    try:
        yield
    finally:
        unregister_energy_model("toy_double")
        unregister_method("toy_speed")


SCENARIO = """
name: toy
robot: {builtin: irb1600, simplified: true}
path:
  segments:
    - circle: {center: [0.60, 0.0, 0.13], radius: 0.15, start: [0.75, 0.0, 0.13]}
grid: 60
boundary: cyclic
energy_model: toy_double
methods: [industrial, toy_speed]
certificate: {enabled: false}
pareto: {enabled: false}
"""


def test_toy_model_and_method_run_through_the_cli(toys: None, tmp_path: Path) -> None:
    s = tmp_path / "s.yaml"
    s.write_text(textwrap.dedent(SCENARIO))
    res = CliRunner().invoke(app, ["optimize", str(s), "--out", str(tmp_path / "o"),
                                   "--no-report"])
    assert res.exit_code == 0, res.output
    assert "toy_double" in res.output  # its column in the printed table
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["energy_model"] == "toy_double"
    ind, toy = summary["methods"]["industrial"], summary["methods"]["toy_speed"]
    assert toy["status"] == "feasible" and toy["verified"]
    for m in (ind, toy):
        assert m["energies_J"]["toy_double"] == pytest.approx(2 * m["energies_J"]["no_regen"],
                                                              rel=1e-12)
        assert m["energy_J"] == m["energies_J"]["toy_double"]
    assert toy["cycle_time_s"] == pytest.approx(ind["cycle_time_s"], rel=1e-9)
    for name in ("absolute", "no_regen", "toy_double"):
        assert toy["energies_J"][name] == pytest.approx(ind["energies_J"][name], rel=1e-6)


def test_registered_names_reach_the_schema(toys: None) -> None:
    res = CliRunner().invoke(app, ["schema"])
    props = json.loads(res.output)["properties"]
    assert "toy_double" in props["energy_model"]["enum"]
    assert "toy_speed" in props["methods"]["items"]["enum"]
    listing = CliRunner().invoke(app, ["methods"])
    assert listing.exit_code == 0
    assert "toy_speed" in listing.output and "toy_double" in listing.output
    # its option `scale` is a Python keyword (read from the signature, see the next
    # test); without a scenario section a scenario cannot set it, so it is not listed
    assert "scale" not in listing.output


def test_front_door_options_come_from_the_signature(toys: None) -> None:
    from joulepath.timelaw import solve

    assert method_spec("toy_speed").options == ("scale",)
    assert "order" in (method_spec("fourier").options or ())
    assert method_spec("fourier").needs_cyclic and not method_spec("energy_optimal").needs_cyclic
    with pytest.raises(InvalidInput, match=r"toy_speed option: expected scale, got speed"):
        solve(None, "toy_speed", speed=2.0)  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match=r"method: expected 'industrial' or"):
        solve(None, "magic")  # type: ignore[arg-type]


def test_public_api() -> None:
    import joulepath

    assert joulepath.solve is joulepath.timelaw.solve
    assert (joulepath.INDUSTRIAL, joulepath.TIME_OPTIMAL, joulepath.FOURIER,
            joulepath.ENERGY_OPTIMAL) == ("industrial", "time_optimal", "fourier",
                                          "energy_optimal")
    assert joulepath.Problem is Problem and joulepath.CycleTime.fixed(2.0).value == 2.0


@pytest.fixture()
def rest_circle(irb3: Robot, thesis_circle: Circle) -> Problem:
    jp = JointPath.from_cartesian(irb3, thesis_circle, n=60)
    return Problem.from_path(irb3, jp, cycle_time=CycleTime.fixed(10.0), min_speed=0.01,
                             energy_model=NoRegen())


def test_toy_model_is_optimised_as_itself(rest_circle: Problem) -> None:
    # Oracle: F_toy = 2 F_no_regen, so the no_regen optimum is the toy's optimum with
    # exactly twice the energy (IPOPT backend and the DP certificate's graph).
    toy = rest_circle.with_(energy_model=DoubleNoRegen())
    ref = energy_optimal.solve(rest_circle, backend="ipopt")
    sol = energy_optimal.solve(toy, backend="ipopt")
    assert ref.status is Status.OPTIMAL and sol.status is Status.OPTIMAL, sol.reason
    # Two IPOPT runs on objectives scaled 1 : 2 stop at slightly different points of a
    # flat optimum (energies 1.4e-5 apart on this grid), hence 1e-4 and not the DP's 1e-12.
    assert sol.energy == pytest.approx(2.0 * ref.energy, rel=1e-4)
    assert sol.energy == pytest.approx(2.0 * sol.energies["no_regen"].total, rel=1e-12)
    assert sol.profile is not None and ref.profile is not None
    # (The profiles differ by up to 0.002 (m/s)² near the start, where the optimum is
    # flat: the profile comparison is the DP's below, on a level grid without tolerance.)
    # The NLP's own objective is the toy's energy (an NLP priced as no_regen would
    # report half of it).
    x = ca.SX.sym("v", toy.path.n)
    lo, hi = PathNLP.speed_box(toy)
    res = PathNLP(toy, x, x, lo, hi, speed_bounds=False).solve(np.sqrt(ref.profile.b))
    # (The bare NLP has no smoothing term, so it may go a little below the method's.)
    assert res.success and res.objective <= 2.0 * ref.energy * (1.0 + 1e-9)
    assert res.objective == pytest.approx(
        profile_energy(toy.dynamics, Profile(toy.s, res.v**2), DoubleNoRegen()).total,
        rel=1e-9)
    dp_ref = dp_optimum(rest_circle, n_s=30, n_b=33)
    dp_toy = dp_optimum(toy, n_s=30, n_b=33)
    np.testing.assert_array_equal(dp_toy.profile.b, dp_ref.profile.b)
    assert dp_toy.energy == pytest.approx(2.0 * dp_ref.energy, rel=1e-12)
    # The bounds read the same terms: E∞ and the conservation floor double too.
    assert slow_limit(toy) == pytest.approx(2.0 * slow_limit(rest_circle), rel=1e-12)
    assert energy_floor(toy) == pytest.approx(2.0 * energy_floor(rest_circle), rel=1e-12)


def test_inherited_objective_terms_are_refused(rest_circle: Problem) -> None:
    # Before the models described their own objective, this subclass was optimised as
    # no_regen; now the terms are checked against the power maps.
    bad = rest_circle.with_(energy_model=InheritsNoRegenTerms())
    with pytest.raises(ModelError, match="toy_inherits.*objective_terms"):
        energy_optimal.solve(bad, backend="ipopt")
    with pytest.raises(ModelError, match="toy_inherits"):
        dp_optimum(bad, n_s=20, n_b=9)


def test_front_door_refuses_a_cyclic_only_method_on_rest(toys: None,
                                                          rest_circle: Problem) -> None:
    from joulepath.timelaw import solve

    for name in ("toy_speed", "fourier"):
        sol = solve(rest_circle, name)
        assert sol.status is Status.FAILED and sol.profile is None
        assert "needs boundary 'cyclic'" in sol.reason and "'rest'" in sol.reason
    assert solve(rest_circle.with_(boundary="cyclic"), "toy_speed").ok


def test_runner_reports_the_refused_method(toys: None, tmp_path: Path) -> None:
    s = tmp_path / "s.yaml"
    s.write_text(textwrap.dedent(SCENARIO).replace("boundary: cyclic", "boundary: rest"))
    res = CliRunner().invoke(app, ["optimize", str(s), "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    toy = summary["methods"]["toy_speed"]
    assert toy["status"] == "failed" and "needs boundary 'cyclic'" in toy["reason"]
    assert summary["methods"]["industrial"]["status"] in ("optimal", "feasible")
