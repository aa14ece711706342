"""Jerk limits are on by default (issue 17), and every output a user reads says so.

A scenario that does not set ``limits.jerk`` on a robot with jerk limits (the built-in
IRB 1600's estimates) is planned with them; ``limits: {jerk: off}`` (YAML reads the
unquoted ``off`` as false) opts out; a URDF robot whose sidecar gives no jerk runs
without and says so. The oracle for "planned with them" is the exported CSV itself: its
accelerations' difference quotient over one controller period, computed here with numpy,
against the IRB 1600's published estimates (6000 / 6000 / 7000 °/s³ for axes 1–3).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from helpers import arm_urdf
from joulepath.cli import app
from joulepath.report.recheck import findings, recheck
from joulepath.robots.irb1600 import irb1600
from joulepath.run import RunResult

runner = CliRunner()

#: The IRB 1600's jerk estimates of axes 1-3 (robots/irb1600.py's documented values).
IRB1600_JERK = np.radians([6000.0, 6000.0, 7000.0])
#: verify's and the export re-check's slack on sampled limits.
SAMPLE_SLACK = 5e-3

#: The 3-DOF thesis circle at 0.5 m/s (T = 1.885 s), a coarse grid: the energy-optimal
#: law without jerk limits jumps its accelerations between nodes (sampled jerk ~15x the
#: estimate on axis 3), so the default visibly changes the plan.
CIRCLE = """\
name: jerk_default
robot: {builtin: irb1600, simplified: true}
path:
  segments:
    - circle: {center: [0.60, 0.0, 0.13], radius: 0.15, start: [0.75, 0.0, 0.13]}
cycle_time: {kind: industrial}
industrial: {speed: 0.5 m/s}
boundary: cyclic
grid: 30
methods: [industrial, energy_optimal]
certificate: {enabled: false}
pareto: {enabled: false}
"""


def _optimize(tmp_path: Path, text: str, files: dict[str, str] | None = None
              ) -> tuple[dict, str, str, Path]:
    """Run ``joulepath optimize``; (summary.json, report.html, stdout, out folder)."""
    for name, body in (files or {}).items():
        (tmp_path / name).write_text(body)
    scenario = tmp_path / "s.yaml"
    scenario.write_text(text)
    out = tmp_path / "out"
    res = runner.invoke(app, ["optimize", str(scenario), "--out", str(out)])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    return summary, (out / "report.html").read_text(), res.output, out


def _csv_jerk(path: Path, dof: int) -> np.ndarray:
    """Peak |Δq̈ / Δt| per joint of an exported CSV (t, q, qd, qdd, tau, power)."""
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    t, qdd = data[:, 0], data[:, 1 + 2 * dof:1 + 3 * dof]
    return np.max(np.abs(np.diff(qdd, axis=0)) / np.diff(t)[:, None], axis=0)


def test_jerk_is_on_by_default_and_every_output_says_so(tmp_path: Path) -> None:
    summary, report, stdout, out = _optimize(tmp_path, CIRCLE)
    entry = summary["limits"]["jerk"]
    assert (entry["setting"], entry["source"], entry["factor"]) == ("on", "default", 1.0)
    np.testing.assert_allclose(entry["limits_rad_s3"], IRB1600_JERK, rtol=1e-12)
    words = "on (robot estimate), the default"
    assert summary["jerk"] == entry["text"] == words
    assert f"jerk: {words}" in stdout and f"jerk: {words}" in report
    for name, m in summary["methods"].items():
        assert m["verified"], name
        assert m["max_limit_utilisation"]["jerk"] <= 1 + SAMPLE_SLACK
        peak = _csv_jerk(out / "trajectories" / f"{name}.csv", 3)
        assert np.all(peak <= IRB1600_JERK * (1 + SAMPLE_SLACK)), (name, peak / IRB1600_JERK)
    # "within limits" in the report covers jerk, and says so; the utilisation column too.
    assert report.count("✓ within limits (jerk included)") == len(summary["methods"])
    assert "max utilisation v / a / τ / j [%]" in report


def test_jerk_off_opts_out_and_says_so(tmp_path: Path) -> None:
    text = CIRCLE.replace("grid: 30\n", "grid: 30\nlimits: {jerk: off}\n")
    summary, report, stdout, out = _optimize(tmp_path, text)
    entry = summary["limits"]["jerk"]
    assert (entry["setting"], entry["source"], entry["factor"]) == ("off", "scenario", None)
    words = "off (limits: {jerk: off})"
    assert summary["jerk"] == words and f"jerk: {words}" in stdout and f"jerk: {words}" in report
    assert report.count("✓ within limits (jerk off)") == len(summary["methods"])
    check = runner.invoke(app, ["check", str(tmp_path / "s.yaml")])
    assert check.exit_code == 0, check.output
    assert f"jerk: {words}" in " ".join(check.output.split())  # Rich wraps at 150 columns
    eo = summary["methods"]["energy_optimal"]
    assert "jerk" not in eo["max_limit_utilisation"]
    # Not vacuous: without the limits the same plan's samples exceed them.
    peak = _csv_jerk(out / "trajectories" / "energy_optimal.csv", 3)
    assert np.max(peak / IRB1600_JERK) > 2.0


SIDECAR = """\
limits:
  joint_1: {acceleration: 20.0}
  joint_2: {acceleration: 20.0}
  joint_3: {acceleration: 20.0}
"""

URDF = """\
name: u
robot: {urdf: arm.urdf, sidecar: side.yaml, tcp_frame: tool0, position_only: true}
path:
  segments:
    - line: {start: [0.5, -0.1, 0.4], end: [0.5, 0.1, 0.4]}
grid: 30
methods: [industrial, energy_optimal]
certificate: {enabled: false}
pareto: {enabled: false}
"""


def test_a_robot_without_jerk_limits_runs_and_says_so(tmp_path: Path) -> None:
    summary, report, stdout, _ = _optimize(tmp_path, URDF, {"arm.urdf": arm_urdf(),
                                                             "side.yaml": SIDECAR})
    entry = summary["limits"]["jerk"]
    assert (entry["setting"], entry["source"], entry["limits_rad_s3"]) == (
        "not limited", "default", None)
    words = "not limited — the robot gives no jerk limits"
    assert summary["jerk"] == words and f"jerk: {words}" in stdout and f"jerk: {words}" in report
    assert all(m["verified"] for m in summary["methods"].values())
    assert report.count("✓ within limits (no jerk limits)") == len(summary["methods"])
    check = runner.invoke(app, ["check", str(tmp_path / "s.yaml")])
    assert check.exit_code == 0, check.output
    assert f"jerk: {words}" in " ".join(check.output.split())  # Rich wraps at 150 columns


@pytest.mark.parametrize("text", ["on", "'on'"])
def test_asking_for_jerk_on_a_robot_without_jerk_limits_is_an_error(tmp_path: Path,
                                                                    text: str) -> None:
    for name, body in (("arm.urdf", arm_urdf()), ("side.yaml", SIDECAR)):
        (tmp_path / name).write_text(body)
    scenario = tmp_path / "s.yaml"
    scenario.write_text(URDF.replace("grid: 30\n", f"grid: 30\nlimits: {{jerk: {text}}}\n"))
    res = runner.invoke(app, ["optimize", str(scenario), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "limits.jerk" in res.output and "robot 'test_arm'" in res.output
    assert not (tmp_path / "o").exists()


def test_export_recheck_finds_a_jerk_violation_only_when_jerk_is_enforced(
        example_run: RunResult) -> None:
    traj = example_run.methods["energy_optimal"].trajectory
    assert traj is not None
    robot = example_run.robot
    dt = np.diff(traj.t)[:, None]
    own = np.max(np.abs(np.diff(traj.qdd, axis=0)) / dt, axis=0)
    limit = 2.0 * own  # the law itself uses half of it
    # A step of q̈ on joint 2 between samples 10 and 11 of 3x the limit over that period.
    bumped = traj.qdd.copy()
    bumped[11:, 1] += 3.0 * limit[1] * float(dt[10, 0])
    hit = dataclasses.replace(traj, qdd=bumped)
    found = [f for f in findings(hit, robot, jerk=limit) if f.quantity == "jerk"]
    assert [f.joint for f in found] == [robot.joint_names[1]]
    assert 2.5 <= abs(found[0].value) / limit[1] <= 3.5
    assert abs(found[0].t - traj.t[10]) < 1e-12
    assert not [f for f in findings(hit, robot) if f.quantity == "jerk"]
    assert not [m for m in recheck(traj, robot, jerk=limit) if m.startswith("jerk")]


PROGRAM = """\
name: two_lines
robot: {builtin: irb1600}
program:
  start: [-8.130102 deg, 21.670597 deg, 28.822392 deg, 0 deg, 39.507011 deg, -8.130102 deg]
  steps:
    - move:
        segments: [{line: {start: [0.70, -0.10, 0.40], end: [0.70, 0.10, 0.40]}}]
        speed: 0.5 m/s
    - wait: {duration: 0.1 s}
    - move:
        segments: [{line: {start: [0.70, 0.10, 0.40], end: [0.70, -0.10, 0.40]}}]
        speed: 0.5 m/s
    - wait: {duration: 0.1 s}
cycle_time: {kind: industrial}
limits: {jerk: 0.5}
"""


def test_a_program_plans_with_the_jerk_it_asks_for(tmp_path: Path) -> None:
    # limits.jerk in a program is no longer refused: its moves are planned with it (half
    # the IRB 1600's estimates here), and the written cycle keeps it.
    scenario = tmp_path / "cell.yaml"
    scenario.write_text(PROGRAM)
    out = tmp_path / "o"
    res = runner.invoke(app, ["program", str(scenario), "--out", str(out), "--grid", "100",
                              "--points", "2", "--air-budget", "0"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())["program"]
    half = 0.5 * np.asarray(irb1600().limits.jerk, dtype=float)
    assert summary["jerk_limited"]
    assert ", ".join(f"{x:.4g}" for x in half) in summary["jerk"]
    table = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    t, qdd = table[:, 0], table[:, 13:19]
    util = np.abs(np.diff(qdd, axis=0)) / np.diff(t)[:, None] / half
    assert float(np.max(util)) <= 1.0 + 1e-3  # numpy on the written samples: the oracle


def test_the_shipped_weld_seam_plans_within_its_band_with_jerk_on(tmp_path: Path) -> None:
    # The weld seam ships without a jerk opt-out (docs/jerk.md "The weld seam with jerk
    # on"): under jerk limits its blend ends' curvature jumps are bracketed one controller
    # period of travel wide, so the rows no longer hold the TCP below the band there.
    # Oracles: verify's independent band check, the exported CSVs' sampled jerk (numpy,
    # the published estimates of axes 1-3), energy-optimal no dearer than the baseline.
    from joulepath.cli import SCENARIO_DIR

    out = tmp_path / "out"
    res = runner.invoke(app, ["--quiet", "optimize", str(SCENARIO_DIR / "weld_seam.yaml"),
                              "--out", str(out), "--set", "certificate.enabled=false",
                              "--set", "pareto.enabled=false", "--no-report"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["limits"]["jerk"]["setting"] == "on"
    methods = summary["methods"]
    assert methods["energy_optimal"]["status"] == "optimal"
    for name in ("industrial", "time_optimal", "energy_optimal"):
        m = methods[name]
        assert m["verified"] and m["band_holds"], (name, m["status"], m["reason"])
        assert m["cycle_time_s"] <= summary["cycle_time_s"] * (1 + 1e-6), name
        assert m["max_limit_utilisation"]["jerk"] <= 1 + SAMPLE_SLACK, name
        peak = _csv_jerk(out / "trajectories" / f"{name}.csv", 6)[:3]
        assert np.all(peak <= IRB1600_JERK * (1 + SAMPLE_SLACK)), (name, peak / IRB1600_JERK)
    assert methods["energy_optimal"]["energy_J"] <= methods["industrial"]["energy_J"] * (
        1 + 1e-7)
