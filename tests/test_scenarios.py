"""Every shipped scenario runs end to end, as a user would run it."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from helpers import strict_json
from joulepath.cli import SCENARIO_DIR, app

SCENARIOS = sorted(SCENARIO_DIR.glob("*.yaml"))


def test_the_thesis_scenario_and_four_more_ship() -> None:
    names = {p.stem for p in SCENARIOS}
    assert {"irb1600_circle", "irb1600_circle_6dof", "weld_seam", "glue_bead",
            "pick_place_arc"} <= names


@pytest.mark.parametrize("scenario", SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenario_runs(scenario: Path, tmp_path: Path) -> None:
    out = tmp_path / scenario.stem
    res = CliRunner().invoke(app, ["--quiet", "optimize", str(scenario), "--out", str(out)])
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
    assert (out / "report.html").stat().st_size > 10_000
    assert (out / "trajectories" / "energy_optimal.csv").exists()
