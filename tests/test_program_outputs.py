"""What ``joulepath program`` writes (issue 18, Outputs and Bad inputs), read from the files.

Every test reads the files a user reads: summary.json, report.html, the plot's PNG, the
trajectory CSV and ROS YAML, the two RAPID modules; the bad inputs go through the CLI.
"""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from joulepath.cli import app
from joulepath.program.baseline import baseline
from joulepath.program.load import load_program
from joulepath.program.model import Air, Process, Wait
from joulepath.program.rapid import parse_rapid
from joulepath.program.resolve import resolve
from joulepath.report.export.csv_table import read_csv
from joulepath.scenario.load import build_robot, energy_model_of, load_scenario

START = [0, 0, 0, 0, 30, 0]
STATION = [40, 10, 5, 0, 30, 0]
TAKT = 2.5
WAIT = 0.2
YAML = f"""\
name: two_stations
robot: {{builtin: irb1600}}
program:
  takt: {TAKT} s
  start: [0 deg, 0 deg, 0 deg, 0 deg, 30 deg, 0 deg]
  steps:
    - air: {{to: {{joints: [40 deg, 10 deg, 5 deg, 0 deg, 30 deg, 0 deg]}}, speed: 1 m/s}}
    - wait: {{duration: {WAIT} s}}
    - air: {{to: {{joints: [0 deg, 0 deg, 0 deg, 0 deg, 30 deg, 0 deg]}}, speed: 1 m/s}}
energy_model: electrical
electrical: {{regeneration: regen}}
cycle_time: {{kind: industrial}}
limits: {{jerk: off}}
"""
# jerk off: these tests are about the outputs; a 30-point grid's S-curves are slow
# (tests/test_program_jerk.py plans with jerk)
FAST = ["--grid", "30", "--points", "3", "--air-budget", "0"]


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, str]:
    d = tmp_path_factory.mktemp("prog")
    sc = d / "cell.yaml"
    sc.write_text(YAML, encoding="utf-8")
    out = d / "out"
    res = CliRunner().invoke(app, ["program", str(sc), "--out", str(out), *FAST])
    assert res.exit_code == 0, res.output
    return sc, out, res.output


def _summary(out: Path) -> dict[str, Any]:
    return json.loads((out / "summary.json").read_text(encoding="utf-8"))["program"]


# ---------------------------------------------------------------- summary.json
def test_summary_program_section_has_the_issues_keys_and_adds_up(run) -> None:
    _, out, _ = run
    p = _summary(out)
    for key in ("baseline_energy_J", "energy_J", "saving_pct", "cycle_time_s",
                "saving_split", "segments"):
        assert key in p
    seg_keys = {"kind", "name", "source_line", "baseline_time_s", "time_s",
                "baseline_energy_J", "energy_J"}
    assert len(p["segments"]) == 2
    for s in p["segments"]:
        assert seg_keys <= set(s)
        assert s["source_line"] in (1, 3)  # the steps' places in the scenario
    # conservation: segments + waits are the totals; the cycle is the takt
    for pre in ("baseline_", ""):
        total = (sum(s[f"{pre}energy_J"] for s in p["segments"])
                 + sum(w[f"{pre}energy_J"] for w in p["waits"]))
        assert total == pytest.approx(p[f"{pre}energy_J"], rel=1e-9)
        t = sum(s[f"{pre}time_s"] for s in p["segments"]) + sum(w[f"{pre}time_s"]
                                                               for w in p["waits"])
        assert t == pytest.approx(TAKT, rel=1e-6)
    e0, e1 = p["baseline_energy_J"], p["energy_J"]
    assert p["saving_pct"] == pytest.approx(100 * (e0 - e1) / e0, rel=1e-9)
    assert sum(p["saving_split"].values()) == pytest.approx(e0 - e1, abs=1e-9)


# ---------------------------------------------------------------- the plot
def _has_colour(img: np.ndarray, rgb: tuple[float, float, float], tol: float) -> bool:
    return bool(np.any(np.all(np.abs(img[..., :3] - np.array(rgb)) <= tol, axis=-1)))


def test_cycle_plot_shows_power_and_tcp_speed_with_segments_shaded(run) -> None:
    import matplotlib.image as mpimg

    _, out, _ = run
    img = mpimg.imread(out / "program_power.png")  # (H, W, 3|4) in [0, 1]
    h = img.shape[0]
    top, bottom = img[: h // 2], img[h // 2:]
    line = (0x1F / 255, 0x77 / 255, 0xB4 / 255)
    # air and wait shading: the kind colour at alpha 0.6 over white
    air = tuple(0.6 * c / 255 + 0.4 for c in (0xCF, 0xE2, 0xF3))
    wait = tuple(0.6 * c / 255 + 0.4 for c in (0xFC, 0xE5, 0xCD))
    for panel in (top, bottom):  # power above, TCP speed below: both carry all three
        assert _has_colour(panel, line, 0.02)
        assert _has_colour(panel, air, 0.02)  # type: ignore[arg-type]
        assert _has_colour(panel, wait, 0.02)  # type: ignore[arg-type]


# ---------------------------------------------------------------- report.html
def test_report_html_is_offline_and_carries_table_split_and_plot(run) -> None:
    _, out, _ = run
    page = (out / "report.html").read_text(encoding="utf-8")
    assert not re.search(r"(src|href)\s*=\s*['\"]?(https?:)?//", page)
    assert "<script src" not in page and "@import" not in page
    p = _summary(out)
    for s in p["segments"]:
        assert s["source"] in page and f"{s['energy_J']:.2f}" in page
    assert f"{p['baseline_energy_J']:.2f}" in page and f"{p['energy_J']:.2f}" in page
    for k, v in p["saving_split"].items():
        assert k.removesuffix("_J").replace("_", " ") in page and f"{v:.3f}" in page
    for name in p["exports"]:
        assert name in page
    m = re.search(r"data:image/png;base64,([A-Za-z0-9+/=]+)", page)
    assert m is not None
    assert base64.b64decode(m.group(1)) == (out / "program_power.png").read_bytes()


# ---------------------------------------------------------------- joint trajectory
def test_trajectory_csv_and_ros_are_the_cycle_at_the_controller_rate(run) -> None:
    sc, out, _ = run
    robot = build_robot(load_scenario(sc), sc.parent)
    data = read_csv(out / "trajectory.csv")
    t, q, qd = data["t"], data["q"], data["qd"]
    dt = np.diff(t)
    np.testing.assert_allclose(dt[:-1], robot.sample_time, rtol=1e-9)
    assert 0 < dt[-1] <= robot.sample_time * (1 + 1e-9)
    assert t[0] == 0.0 and t[-1] == pytest.approx(TAKT, rel=1e-9)
    # the cycle starts and ends at START, stands still WAIT s at the station
    np.testing.assert_allclose(np.degrees(q[0]), START, atol=1e-9)
    np.testing.assert_allclose(np.degrees(q[-1]), START, atol=1e-7)
    at_station = np.all(np.abs(np.degrees(q) - STATION) < 1e-7, axis=1)
    assert np.ptp(t[at_station]) == pytest.approx(WAIT, abs=2 * robot.sample_time)
    assert np.max(np.abs(qd[at_station])) < 1e-9
    # q̇ is the time derivative of q (central differences, O(dt²))
    fd = (q[2:-1] - q[:-3]) / (t[2:-1] - t[:-3])[:, None]
    assert np.max(np.abs(fd - qd[1:-2])) < 0.02 * np.max(np.abs(qd))
    # within the robot's velocity limits (the re-check before writing)
    assert np.all(np.abs(qd) <= robot.limits.qd_max * (1 + 1e-6))
    # the ROS message: the same samples, times in whole nanoseconds
    msg = yaml.safe_load((out / "trajectory_ros.yaml").read_text(encoding="utf-8"))
    assert msg["joint_names"] == list(robot.joint_names)
    pts = msg["points"]
    assert len(pts) == t.shape[0]
    ns = np.array([p["time_from_start"]["sec"] * 10**9 + p["time_from_start"]["nanosec"]
                   for p in pts])
    np.testing.assert_allclose(ns * 1e-9, t, atol=1e-9)
    np.testing.assert_allclose([p["positions"] for p in pts], q, atol=1e-11)


# ---------------------------------------------------------------- the two RAPID forms
def test_speeddata_module_runs_the_planned_times_under_the_controller_law(run) -> None:
    sc, out, text = run
    p = _summary(out)
    ex = p["exports"]
    spd = ex["program_speeddata.mod"]
    module = (out / "program_speeddata.mod").read_text(encoding="ascii")
    assert "\\T" not in module.split("PROC main()")[1]
    back = parse_rapid(module, "program_speeddata.mod")
    moves = [s for s in back.steps if isinstance(s, Air)]
    assert [s.duration for s in moves] == [None, None]
    np.testing.assert_allclose([float(s.speed or np.nan) for s in moves],
                               [m["v_tcp_m_s"] for m in spd["moves"]], rtol=1e-5)
    # Import the written module and run the controller-like baseline on it (the
    # synchronised joint move at its speeddata, not the fixed-time solve that chose the
    # speeds): each move takes its planned time, the cycle's energy is the one reported.
    scen = load_scenario(sc)
    prog = load_program(scen, sc.parent)
    robot = build_robot(scen, sc.parent)
    import dataclasses

    prog2 = dataclasses.replace(back, start=prog.start)
    bl = baseline(resolve(prog2, robot, n=30), energy_model_of(scen), cycle_time=TAKT)
    planned = [s["time_s"] for s in p["segments"]]
    assert all(m["on_time"] for m in spd["moves"])
    np.testing.assert_allclose([m.time for m in bl.moves], planned, rtol=1e-4)
    assert bl.energy == pytest.approx(spd["energy_J"], rel=1e-3)
    # the speeddata law cannot beat the planned law; the trajectory carries the plan
    assert spd["energy_J"] >= p["energy_J"] * (1 - 1e-6)
    assert ex["trajectory.csv"]["energy_J"] == pytest.approx(p["energy_J"], rel=1e-12)
    assert f"{spd['energy_J']:.2f} J" in text and f"{p['energy_J']:.2f} J" in text
    # the timed module keeps \T per move and the same waits
    timed = parse_rapid((out / "program.mod").read_text(encoding="ascii"), "program.mod")
    np.testing.assert_allclose([float(s.duration or np.nan) for s in timed.steps
                                if isinstance(s, Air)],
                               planned, atol=1e-6)
    assert [s.duration for s in timed.steps if isinstance(s, Wait)] == \
        [s.duration for s in back.steps if isinstance(s, Wait)]


# ---------------------------------------------------------------- bad inputs
RAPID_HEAD = """MODULE Bad
  CONST jointtarget jHome := [[0, 0, 0, 0, 30, 0], [9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget pA := [[600, 0, 500], [0, 0, 1, 0], [0, 0, 0, 0], [9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget pB := [[600, 200, 500], [0, 0, 1, 0], [0, 0, 0, 0], [9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget pC := [[600, 400, 500], [0, 0, 1, 0], [0, 0, 0, 0], [9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget pD := [[800, 200, 500], [0, 0, 1, 0], [0, 0, 0, 0], [9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget pFar := [[3000, 0, 500], [0, 0, 1, 0], [0, 0, 0, 0], [9E9,9E9,9E9,9E9,9E9,9E9]];
  PROC main()
    MoveAbsJ jHome, v1000, fine, tool0;
    MoveJ pA, v1000, fine, tool0;
"""
RAPID_TAIL = """  ENDPROC
ENDMODULE
"""
BAD_RAPID = {
    # body line (line 11 of the module), exit code, what the message must say
    "unreachable": ("    MoveJ pFar, v1000, fine, tool0;\n", 2,
                    r"bad\.mod:11.*pFar.*unreachable"),
    "negative wait": ("    WaitTime -1;\n", 2, r"bad\.mod:11.*negative"),
    "collinear MoveC": ("    MoveC pB, pC, v100, fine, tool0;\n", 2,
                        r"bad\.mod:11.*collinear"),
    "zone larger than the segment": ("    MoveL pB, v100, z200, tool0;\n"
                                     "    MoveL pD, v100, fine, tool0;\n", 2,
                                     r"bad\.mod:11.*zone 200 mm is larger than half"),
}


def _refused(tmp_path: Path, scenario: str, files: dict[str, str], code: int,
             pattern: str) -> None:
    for name, text in files.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    sc = tmp_path / "cell.yaml"
    sc.write_text(scenario, encoding="utf-8")
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["program", str(sc), "--out", str(out), *FAST])
    assert res.exit_code == code, res.output
    assert re.search(pattern, " ".join(res.output.split()), re.S), res.output
    assert not out.exists()
    assert not list(tmp_path.glob(".out.tmp-*"))


RAPID_SCENARIO = """\
name: bad
robot: {builtin: irb1600}
program: {rapid: bad.mod, takt: 20 s}
energy_model: electrical
cycle_time: {kind: industrial}
limits: {jerk: off}
"""


@pytest.mark.parametrize("case", list(BAD_RAPID))
def test_bad_rapid_programs_are_refused_with_their_line(tmp_path: Path, case: str) -> None:
    body, code, pattern = BAD_RAPID[case]
    _refused(tmp_path, RAPID_SCENARIO, {"bad.mod": RAPID_HEAD + body + RAPID_TAIL}, code,
             pattern)


@pytest.mark.parametrize(("old", "new", "code", "pattern"), [
    (f"takt: {TAKT} s", "takt: 0.5 s", 3, r"shorter than the program"),
    (f"duration: {WAIT} s", "duration: -1 s", 2, r"wait.*-1"),
    ("to: {joints: [40 deg, 10 deg, 5 deg, 0 deg, 30 deg, 0 deg]}",
     "to: {position: [3 m, 0 m, 0.5 m]}", 2, r"unreachable"),
], ids=["takt shorter than the program", "negative wait", "unreachable"])
def test_bad_scenario_programs_are_refused(tmp_path: Path, old: str, new: str, code: int,
                                           pattern: str) -> None:
    assert old in YAML
    _refused(tmp_path, YAML.replace(old, new), {}, code, pattern)


def test_speeddata_module_of_a_rapid_program_keeps_a_programmed_movel(tmp_path: Path) -> None:
    body = "    MoveL pB, v100, fine, tool0;\n"  # the cycle closes with an air move home
    (tmp_path / "cell.mod").write_text(RAPID_HEAD + body + RAPID_TAIL, encoding="utf-8")
    sc = tmp_path / "cell.yaml"
    sc.write_text(RAPID_SCENARIO.replace("bad.mod", "cell.mod").replace("20 s", "4 s"),
                  encoding="utf-8")
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["program", str(sc), "--out", str(out), "--grid", "30",
                                   "--points", "2", "--air-budget", "0"])
    assert res.exit_code == 0, res.output
    p = _summary(out)
    spd = p["exports"]["program_speeddata.mod"]
    movel = [m for m in spd["moves"] if m["name"] == "pB"]
    assert len(movel) == 1
    # the MoveL keeps its programmed law (process speed 'programmed'): the controller's
    # law that takes its planned time is the programmed one, v100 (100 mm/s)
    assert movel[0]["v_tcp_m_s"] == pytest.approx(0.1, rel=1e-5)
    back = parse_rapid((out / "program_speeddata.mod").read_text(encoding="ascii"), "x.mod")
    speeds = [s.speed for s in back.steps if isinstance(s, Process)]
    assert speeds == [pytest.approx(0.1, rel=1e-5)]
    assert spd["cycle_time_s"] == pytest.approx(4.0, rel=1e-9)
    assert all(m["on_time"] for m in spd["moves"])
