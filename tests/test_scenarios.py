"""Every shipped scenario runs end to end, as a user would run it."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from helpers import strict_json
from joulepath.cli import SCENARIO_DIR, app

SCENARIOS = sorted(SCENARIO_DIR.glob("*.yaml"))
# The demo's two scenarios (the thesis circle, 3-DOF and 6-DOF) are the heavy ones: N = 400
# to 500, four methods, the certificate, a Pareto front and the closed loop of every law
# (20-35 CPU seconds each). As shipped they are `slow` (`make test-slow`, which CI runs);
# `make test` runs them at N = 100 without the closed loop (the closed loop of these two
# files is test_simulation's test_shipped_thesis_scenarios_hold_planned_cycle_time).
DEMO = {"irb1600_circle", "irb1600_circle_6dof"}
# No report either (--no-report): these two files' reports are written as shipped in
# `make test-slow`; the other shipped scenarios write theirs here.
# No Pareto front (5 more solves, ~6 of the ~15 CPU s of each run): the contract read here
# is the methods' table; these files' fronts are planned as shipped in `make test-slow`,
# and the front's own oracle is test_pareto_fast.py / test_cli.py's pareto tests.
QUICK = ["--set", "grid=100", "--set", "simulation.enabled=false", "--set",
         "pareto.enabled=false", "--no-report"]
# With jerk limits on by default (issue 17) the two rest-to-rest process scenarios cost
# 35 (pick_place_arc) and 85 (glue_bead) CPU seconds as shipped, against 4 and 6 without
# jerk (docs/jerk.md "On by default"): as shipped they are `slow` too, and `make test`
# runs their contract (every verified law within T, energy_optimal the cheapest, the
# exports) with `limits.jerk=off`, which is what that contract is about. The default
# itself, jerk on, is tested in make test by tests/test_jerk_default.py (every output;
# the shipped weld seam with jerk on, ~9 s, is its own test there, so its contract run
# here, ~33 s with jerk, goes jerk-off too).
JERK_HEAVY = {"glue_bead", "pick_place_arc", "weld_seam"}
# No report either (--no-report), as for the demo files at N = 100: the plots were 4.7 to
# 6.1 of these runs' 6.1 to 9.9 CPU s; the three files' reports are written as shipped
# (jerk on) in `make test-slow`, irb1600_circle_placement's in `make test`.
NO_JERK = ["--set", "limits.jerk=off", "--no-report"]


def test_the_thesis_scenario_and_four_more_ship() -> None:
    names = {p.stem for p in SCENARIOS}
    assert {"irb1600_circle", "irb1600_circle_6dof", "weld_seam", "glue_bead",
            "pick_place_arc"} <= names


def _runs_and_ranks(scenario: Path, out: Path, extra: list[str]) -> None:
    res = CliRunner().invoke(app, ["--quiet", "optimize", str(scenario), "--out", str(out),
                                   *extra])
    assert res.exit_code == 0, res.output
    summary = strict_json(out / "summary.json")
    methods = summary["methods"]
    assert all(m["verified"] for m in methods.values() if m["status"] != "failed"), methods
    best = methods["energy_optimal"]
    assert best["status"] == "optimal"
    for name, m in methods.items():
        if m["verified"]:
            assert m["cycle_time_s"] <= summary["cycle_time_s"] * (1 + 1e-6), name
            assert best["energy_J"] <= m["energy_J"] * (1 + 1e-7), name
    if "--no-report" in extra:
        assert not (out / "report.html").exists()
    else:
        assert (out / "report.html").stat().st_size > 10_000
    assert (out / "trajectories" / "energy_optimal.csv").exists()


@pytest.mark.parametrize("scenario", [
    pytest.param(p, marks=pytest.mark.slow) if p.stem in DEMO | JERK_HEAVY else p
    for p in SCENARIOS], ids=lambda p: p.stem)
def test_shipped_scenario_runs(scenario: Path, tmp_path: Path) -> None:
    _runs_and_ranks(scenario, tmp_path / scenario.stem, [])


@pytest.mark.parametrize("scenario", [p for p in SCENARIOS if p.stem in JERK_HEAVY],
                         ids=lambda p: p.stem)
def test_shipped_scenario_runs_without_jerk(scenario: Path, tmp_path: Path) -> None:
    _runs_and_ranks(scenario, tmp_path / scenario.stem, NO_JERK)


@pytest.mark.parametrize("scenario", [p for p in SCENARIOS if p.stem in DEMO],
                         ids=lambda p: p.stem)
def test_demo_scenario_runs_on_a_coarser_grid(scenario: Path, tmp_path: Path) -> None:
    # The same contract as shipped (every verified law within T, energy_optimal the
    # cheapest): it holds on any grid, the laws being compared on the same one.
    _runs_and_ranks(scenario, tmp_path / scenario.stem, QUICK)
