"""The command line: bad input gets a clear message, exit 2 (3 if infeasible), no output."""

from __future__ import annotations

import json
import re
import textwrap
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from helpers import arm_urdf
from joulepath.cli import app
from joulepath.robot import Robot
from joulepath.timelaw import Problem

runner = CliRunner()

THESIS = """
name: t
robot: {builtin: irb1600, simplified: true}
path:
  segments:
    - circle: {center: [0.60, 0.0, 0.13], radius: 0.15, start: [0.75, 0.0, 0.13]}
grid: 60
boundary: cyclic
methods: [industrial, energy_optimal]
certificate: {enabled: false}
pareto: {enabled: false}
"""


def _write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def _run(args: list[str]) -> tuple[int, str]:
    res = runner.invoke(app, args)
    return res.exit_code, res.output


def _replace(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new)


CIRCLE = "circle: {center: [0.60, 0.0, 0.13], radius: 0.15, start: [0.75, 0.0, 0.13]}"

BAD_SCENARIOS = {
    "malformed_yaml": ("name: [unclosed\n", r"s\.yaml: expected valid YAML"),
    "not_a_mapping": ("- 1\n- 2\n", r"s\.yaml: expected a mapping"),
    "unknown_key": (THESIS + "speed_factor: 2\n", r"speed_factor.*Extra inputs"),
    "wrong_unit": (_replace(THESIS, "radius: 0.15", "radius: 150 kg"),
                   r"path\.segments\.0\.circle\.radius.*'kg' is not a length unit"),
    "negative_radius": (_replace(THESIS, "radius: 0.15", "radius: -0.15"),
                        r"circle\.radius.*greater than 0"),
    "nan": (_replace(THESIS, "radius: 0.15", "radius: .nan"), r"circle\.radius"),
    "inf": (_replace(THESIS, "grid: 60", "min_speed: .inf\ngrid: 60"), r"min_speed.*finite"),
    "two_kinds_in_segment": (_replace(THESIS, CIRCLE, "{" + CIRCLE
                                      + ", line: {start: [0,0,0], end: [1,0,0]}}"),
                             r"segments\.0.*exactly one of"),
    "fixed_without_value": (THESIS + "cycle_time: {kind: fixed}\n", r"needs a value"),
    "grid_too_small": (_replace(THESIS, "grid: 60", "grid: 3"), r"grid.*greater than or equal"),
    "unknown_method": (_replace(THESIS, "methods: [industrial, energy_optimal]",
                                "methods: [industrial, magic]"), r"methods\.1"),
    "unknown_robot": (_replace(THESIS, "builtin: irb1600", "builtin: kr6"), r"robot\.builtin"),
    "negative_payload": (THESIS + "tool: {payload_mass: -1}\n", r"tool\.payload_mass"),
    "outside_workspace": (_replace(THESIS, "center: [0.60, 0.0, 0.13]", "center: [2.60, 0.0, 0.13]")
                          .replace("start: [0.75, 0.0, 0.13]", "start: [2.75, 0.0, 0.13]"),
                          r"at s = 0 m is unreachable"),
    "singularity": (_replace(THESIS, "builtin: irb1600, simplified: true", "builtin: irb1600"),
                    r"singularity at s = 0\.\d+ m"),
    "joint_limit_mid_path": (_replace(THESIS, "builtin: irb1600, simplified: true",
                                      "builtin: irb1600") + "tool: {offset: [0, 0, 0.2]}\n",
                             r"joint 'joint_3' position .* at s = 0\.\d+ m"),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENARIOS))
def test_bad_scenario_exit_2(case: str, tmp_path: Path) -> None:
    text, pattern = BAD_SCENARIOS[case]
    scenario = _write(tmp_path, text)
    out = tmp_path / "out"
    code, output = _run(["optimize", str(scenario), "--out", str(out)])
    assert code == 2, output
    assert "Traceback" not in output
    import re

    assert re.search(pattern, " ".join(output.split())), output
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]


def test_missing_scenario_file(tmp_path: Path) -> None:
    code, output = _run(["check", str(tmp_path / "nope.yaml")])
    assert code == 2 and "nope.yaml" in output and "not found" in output


def test_cycle_time_below_minimum_exit_3(tmp_path: Path) -> None:
    scenario = _write(tmp_path, THESIS + "cycle_time: {kind: fixed, value: 0.2 s}\n")
    out = tmp_path / "out"
    code, output = _run(["optimize", str(scenario), "--out", str(out)])
    assert code == 3, output
    assert "fastest achievable cycle time" in " ".join(output.split())
    assert not out.exists()


def test_fixed_cycle_time_the_baseline_cannot_reach_keeps_the_other_results(
        tmp_path: Path) -> None:
    """T between T_min and the constant-speed baseline's fastest: the baseline is
    infeasible, the others are not; their results are written and the baseline's
    infeasibility is said, with exit 0 (exit 3 is for problems no method solves)."""
    from joulepath.timelaw.methods.tmin import minimum_time

    # T_min of the same grid, independently of the CLI's run: 5 % above it
    sc_text = THESIS.replace("methods: [industrial, energy_optimal]",
                             "methods: [industrial, time_optimal, energy_optimal]")
    probe = _write(tmp_path, sc_text, "probe.yaml")
    from joulepath.scenario import build, load_scenario

    built = build(load_scenario(probe), tmp_path)
    t = 1.05 * minimum_time(built.problem)
    scenario = _write(tmp_path, sc_text + f"cycle_time: {{kind: fixed, value: {t!r}}}\n")
    out = tmp_path / "out"
    code, output = _run(["optimize", str(scenario), "--out", str(out)])
    assert code == 0, output
    text = " ".join(output.split())
    assert "industrial" in text and "fastest achievable cycle time" in text
    methods = json.loads((out / "summary.json").read_text())["methods"]
    assert methods["industrial"]["status"] == "infeasible"
    for name in ("time_optimal", "energy_optimal"):
        assert methods[name]["verified"], methods[name]
        assert methods[name]["cycle_time_s"] == pytest.approx(t, rel=1e-6)
    assert methods["energy_optimal"]["energy_J"] <= methods["time_optimal"]["energy_J"]
    assert (out / "trajectories" / "energy_optimal.csv").exists()
    assert not (out / "trajectories" / "industrial.csv").exists()


def test_torque_limits_too_low_exit_3(tmp_path: Path) -> None:
    scenario = _write(tmp_path, THESIS + "limits: {torque: 0.1}\n")
    code, output = _run(["check", str(scenario)])
    assert code == 3, output
    assert "torque" in output


def _urdf_scenario(tmp_path: Path, urdf_text: str, tcp: str = "tool0") -> Path:
    (tmp_path / "arm.urdf").write_text(urdf_text)
    return _write(tmp_path, f"""
    name: u
    robot: {{urdf: arm.urdf, tcp_frame: {tcp}}}
    path:
      segments:
        - line: {{start: [0.5, -0.1, 0.4], end: [0.5, 0.1, 0.4]}}
    grid: 40
    methods: [industrial]
    certificate: {{enabled: false}}
    pareto: {{enabled: false}}
    """)


def test_urdf_missing(tmp_path: Path) -> None:
    scenario = _write(tmp_path, THESIS.replace("{builtin: irb1600, simplified: true}",
                                               "{urdf: missing.urdf}"))
    code, output = _run(["check", str(scenario)])
    assert code == 2 and "missing.urdf" in output and "not found" in output


def test_urdf_without_inertials(tmp_path: Path) -> None:
    code, output = _run(["check", str(_urdf_scenario(tmp_path,
                                                      arm_urdf(with_inertials=False)))])
    assert code == 2 and "moves no mass" in " ".join(output.split())


def test_tcp_frame_not_in_urdf(tmp_path: Path) -> None:
    code, output = _run(["check", str(_urdf_scenario(tmp_path, arm_urdf(), tcp="gripper"))])
    assert code == 2 and "frame 'gripper' is not in the URDF" in " ".join(output.split())


def test_non_physical_inertia_in_urdf(tmp_path: Path) -> None:
    text = arm_urdf().replace('ixx="0.002" ixy="0" ixz="0" iyy="0.017"',
                              'ixx="0.002" ixy="0" ixz="0" iyy="0.1"')
    code, output = _run(["check", str(_urdf_scenario(tmp_path, text))])
    assert code == 2 and "triangle inequality" in " ".join(output.split()), output


def test_empty_csv_path(tmp_path: Path) -> None:
    (tmp_path / "seam.csv").write_text("")
    scenario = _write(tmp_path, THESIS.replace(CIRCLE, "csv: {file: seam.csv}"))
    code, output = _run(["check", str(scenario)])
    assert code == 2 and "seam.csv" in output


def test_friction_file_missing_a_joint(tmp_path: Path) -> None:
    (tmp_path / "f.yaml").write_text("joint_1: {type: coulomb_viscous, fc: 1.0, fv: 1.0}\n")
    scenario = _write(tmp_path, THESIS.replace("simplified: true}",
                                               "simplified: true, friction_file: f.yaml}"))
    code, output = _run(["check", str(scenario)])
    assert code == 2 and "friction_file" in output and "joint_2" in output


def test_check_ok_and_json_summary(tmp_path: Path) -> None:
    scenario = _write(tmp_path, THESIS)
    code, output = _run(["check", str(scenario)])
    assert code == 0 and "time-optimal" in output
    code, output = _run(["--quiet", "optimize", str(scenario), "--out", str(tmp_path / "o"),
                         "--json", "--no-report"])
    assert code == 0, output
    summary = json.loads(output)
    assert set(summary["methods"]) == {"industrial", "energy_optimal"}
    eo, ind = summary["methods"]["energy_optimal"], summary["methods"]["industrial"]
    assert eo["verified"] and ind["verified"]
    assert eo["cycle_time_s"] == pytest.approx(ind["cycle_time_s"], rel=1e-6)
    assert eo["energy_J"] <= ind["energy_J"]
    assert json.loads((tmp_path / "o" / "summary.json").read_text()) == summary
    csv = (tmp_path / "o" / "trajectories" / "energy_optimal.csv").read_text().splitlines()
    assert csv[0].startswith("t,q1,q2,q3,qd1")
    # --no-report: the summary and the trajectories, no report.html, no plots/
    assert not (tmp_path / "o" / "report.html").exists()
    assert not (tmp_path / "o" / "plots").exists()


def test_schema_and_robots() -> None:
    code, output = _run(["schema"])
    assert code == 0 and json.loads(output)["title"] == "Scenario"
    code, output = _run(["robots"])
    assert code == 0 and "thesis table 3.2" in output


def test_identify_friction_from_a_simulated_log(irb3: Robot, tmp_path: Path) -> None:
    from joulepath.friction import CoulombViscous, load_friction_yaml
    from joulepath.identification import design_experiments, simulate_experiments

    plan = design_experiments(irb3, [0], [0.2, 0.4, 0.8], pose=[0.0, 0.9, 0.3], travel=0.8)
    log = simulate_experiments(plan, irb3, include_qd=False)
    log.write_csv(tmp_path / "log.csv")
    out = tmp_path / "friction.yaml"
    code, output = _run(["identify-friction", str(tmp_path / "log.csv"), "--out", str(out),
                         "--plot", str(tmp_path / "map.png")])
    assert code == 0, output
    model = load_friction_yaml(out)["joint_1"]
    true = irb3.friction[0]
    assert isinstance(model, CoulombViscous) and isinstance(true, CoulombViscous)
    assert model.fc == pytest.approx(true.fc, rel=0.05)
    assert model.fv == pytest.approx(true.fv, rel=0.05)
    assert (tmp_path / "map.png").stat().st_size > 0


def test_friction_log_without_constant_velocity_windows(tmp_path: Path) -> None:
    import numpy as np

    t = np.arange(0.0, 2.0, 0.004)
    q = 0.3 * np.sin(2 * np.pi * t)  # never at constant speed
    tau = 5.0 * np.cos(2 * np.pi * t)
    data = np.column_stack([t, q, q, q, tau, tau, tau])
    np.savetxt(tmp_path / "log.csv", data, delimiter=",", comments="",
               header="t,q1,q2,q3,tau1,tau2,tau3")
    out = tmp_path / "friction.yaml"
    code, output = _run(["identify-friction", str(tmp_path / "log.csv"), "--out", str(out)])
    assert code == 2, output
    assert "constant-velocity" in output and "Traceback" not in output
    assert not out.exists()


@pytest.fixture()
def loud(monkeypatch: pytest.MonkeyPatch) -> None:
    """Warnings on: a --quiet run earlier in the session leaves the CLI state quiet."""
    from joulepath.commands import console

    monkeypatch.setattr(console.State, "quiet", False)


@pytest.mark.parametrize("status", ["gap", "not_tight", "not_run"])
def test_uncertified_certificate_is_a_warning_line(status: str, loud: None,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    from joulepath.commands.console import report_problems as _report_problems

    _report_problems({"methods": {}, "certificate": {"status": status,
                                                     "message": "DP 1.2 J vs NLP 1.0 J [sic]"}})
    err = " ".join(capsys.readouterr().err.split())
    assert f"warning: certificate {status}: DP 1.2 J vs NLP 1.0 J [sic]" in err


def test_certified_or_absent_certificate_is_quiet(loud: None,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    from joulepath.commands.console import report_problems as _report_problems

    _report_problems({"methods": {}, "certificate": {"status": "certified", "message": "ok"}})
    _report_problems({"methods": {}, "certificate": {"gap_pct": 0.1}})  # before numerics' field
    _report_problems({"methods": {}})
    assert capsys.readouterr().err == ""


def test_failed_method_reason_on_the_terminal(loud: None,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    from joulepath.commands.console import report_problems as _report_problems

    _report_problems({"grid_points": 40, "methods": {
        "fourier": {"status": "failed", "reason": "IPOPT: Maximum_Iterations_Exceeded",
                    "verified": False},
        "time_optimal": {"status": "failed", "verified": False, "reason": "independent check "
                         "failed: acceleration of 'joint_1' at 100.59 % of its limit"},
        "industrial": {"status": "feasible", "reason": None, "verified": True},
        "energy_optimal": {"status": "optimal", "reason": None, "verified": False}},
        "exports": {"industrial": "ok", "fourier": "torque of 'joint_2' at 101 %"}})
    err = " ".join(capsys.readouterr().err.split())
    assert "warning: fourier: failed: IPOPT: Maximum_Iterations_Exceeded" in err
    assert "Exceeded (" not in err  # the grid hint only where a check between points failed
    assert ("time_optimal: failed: independent check failed: acceleration of 'joint_1' at "
            "100.59 % of its limit (the check samples between the 40 grid points" in err)
    assert "try grid: 80" in err
    assert "energy_optimal: the plan failed its independent verification" in err
    assert "fourier: export refused: torque of 'joint_2' at 101 %" in err
    assert "industrial" not in err


def test_robots_prints_numeric_limits() -> None:
    import numpy as np

    from joulepath.robots import irb1600

    code, output = _run(["robots"])
    assert code == 0
    lim = irb1600().limits
    row = next(line for line in output.splitlines() if "joint_2" in line)
    cells = [c.strip() for c in row.strip("│ ").split("│")]
    want = [np.degrees(lim.q_min[1]), np.degrees(lim.q_max[1]), np.degrees(lim.qd_max[1]),
            np.degrees(lim.qdd_max[1]), lim.tau_max[1]]
    assert [float(c) for c in cells[1:6]] == pytest.approx(want, rel=1e-3)


def test_check_passes_a_coarse_grid(tmp_path: Path) -> None:
    """At 40 points the time-optimal law used to miss the acceleration limit between grid
    points (by 0.6 %, then exit 2 'try grid: 80'); the time-optimal methods now impose
    the limits inside the intervals too, so the coarse grid passes like a fine one.
    (The CLI's coarse-grid advice still stands for what is checked only at nodes.)"""
    for grid in (40, 80):
        s = _write(tmp_path, THESIS.replace("grid: 60", f"grid: {grid}"), f"g{grid}.yaml")
        code, output = _run(["check", str(s)])
        assert code == 0 and "ok" in output, output


def test_programmed_speed_cut_by_the_limits_is_said(tmp_path: Path, loud: None) -> None:
    """v = 100 m/s is kept as asked, the law runs at what the limits allow, and says so."""
    text = _replace(THESIS, "methods: [industrial, energy_optimal]", "methods: [industrial]")
    s = _write(tmp_path, text + "industrial: {speed: 100 m/s}\n")
    res = CliRunner().invoke(app, ["optimize", str(s), "--out", str(tmp_path / "o"),
                                   "--no-report"])
    assert res.exit_code == 0, res.output
    err = " ".join(res.output.split())
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    ind = summary["methods"]["industrial"]
    assert "programmed speed 100 m/s is not reached anywhere" in ind["reason"]
    assert "warning: industrial: programmed speed 100 m/s is not reached anywhere" in err
    # The cyclic law is one constant speed: T · v_peak is the path length (closed form),
    # and the peak the reason names is far below the programmed 100 m/s.
    import re

    peak = float(re.search(r"at most ([0-9.]+) m/s", ind["reason"]).group(1))  # type: ignore[union-attr]
    assert peak < 2.0
    assert ind["cycle_time_s"] * peak == pytest.approx(summary["path_length_m"], rel=1e-3)


def _thesis_problem(tmp_path: Path) -> Problem:
    from joulepath.scenario import build, load_scenario

    return build(load_scenario(_write(tmp_path, THESIS)), tmp_path).problem


@pytest.mark.parametrize("status", ["infeasible", "failed"])
def test_pareto_without_t_min_is_not_bad_input(status: str, tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    """A time-optimal law that cannot be had is infeasibility or a failed method, never exit 2."""
    from joulepath.errors import InfeasibleProblem, InvalidInput, MethodFailed
    from joulepath.timelaw.methods import topp
    from joulepath.timelaw.methods.pareto import pareto_front
    from joulepath.timelaw.solution import Status, failed

    problem = _thesis_problem(tmp_path)
    monkeypatch.setattr(topp, "solve", lambda p, **_: failed("time_optimal", Status(status),
                                                              "toy reason"))
    expected = InfeasibleProblem if status == "infeasible" else MethodFailed
    with pytest.raises(expected, match="toy reason") as info:
        pareto_front(problem, points=2)
    assert not isinstance(info.value, InvalidInput)


def test_failed_pareto_front_is_a_warning(tmp_path: Path, loud: None,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    """The plans stand and are written; the front is reported as failed with its reason."""
    from joulepath.errors import MethodFailed
    from joulepath.timelaw.methods import pareto

    def fail(*_: object, **__: object) -> None:
        raise MethodFailed("time_optimal (the Pareto front's T_min)", "toy reason")

    monkeypatch.setattr(pareto, "pareto_front", fail)
    s = _write(tmp_path, THESIS.replace("pareto: {enabled: false}", "pareto: {enabled: true}"))
    res = CliRunner().invoke(app, ["pareto", str(s), "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    assert "pareto front not computed: time_optimal (the Pareto front's T_min) failed: toy " \
           "reason" in " ".join(res.output.split())
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["pareto"]["status"] == "failed"


@pytest.mark.parametrize("where", ["before", "after"])
def test_global_flags_before_or_after_the_command(tmp_path: Path, where: str) -> None:
    """--quiet (and --debug) mean the same in front of the command and after it."""
    scenario = _write(tmp_path, THESIS)
    args = ["check", str(scenario)]
    code, output = _run(["--quiet", *args] if where == "before" else [*args, "--quiet"])
    assert code == 0 and output.strip() == "", output
    code, output = _run([*args, "--debug"] if where == "after" else ["--debug", *args])
    assert code == 0 and "ok" in output, output
    # a command's own options still parse after the flag
    code, output = _run(["check", "--quiet", str(tmp_path / "nope.yaml")])
    assert code == 2 and "not found" in output


def test_default_methods_on_the_default_rest_boundary_all_plan(tmp_path: Path) -> None:
    """No methods: written and the default boundary (rest): every method that plans a
    rest-to-rest motion runs and none fails for it (Fourier needs cyclic: not listed)."""
    scenario = _write(tmp_path, """
    name: d
    robot: {builtin: irb1600, simplified: true}
    path:
      segments:
        - line: {start: [0.6, -0.1, 0.13], end: [0.7, 0.1, 0.2]}
    grid: 60
    certificate: {enabled: false}
    pareto: {enabled: false}
    simulation: {enabled: false}
    """)
    out = tmp_path / "out"
    code, output = _run(["optimize", str(scenario), "--out", str(out), "--no-report"])
    assert code == 0, output
    assert "warning" not in output, output
    methods = json.loads((out / "summary.json").read_text())["methods"]
    assert "fourier" not in methods and {"industrial", "energy_optimal"} <= set(methods)
    assert all(m["verified"] for m in methods.values()), methods


def test_methods_lists_only_options_a_scenario_accepts() -> None:
    """`joulepath methods` shows each section's options; each one listed parses in a
    scenario (with its default value), and Python-only keywords are not listed."""
    from joulepath.scenario import parse_scenario
    from joulepath.scenario.schema import Scenario
    from joulepath.timelaw.methods import method_names, method_spec

    res = runner.invoke(app, ["methods"], terminal_width=200)
    assert res.exit_code == 0, res.output
    rows = {line.split("│")[1].strip(): line for line in res.output.splitlines()
            if line.startswith("│") and line.split("│")[1].strip() in method_names()}
    assert set(rows) == set(method_names())
    base = {"robot": {"builtin": "irb1600", "simplified": True},
            "path": {"segments": [{"line": {"start": [0.6, 0, 0.13], "end": [0.7, 0, 0.13]}}]}}
    for name in method_names():
        spec = method_spec(name)
        shown = rows[name].split("│")[3].strip()
        if not spec.section:
            assert shown == "—"
            continue
        listed = [o.strip() for o in shown.split(",")]
        fields = Scenario.model_fields[spec.section].annotation.model_fields  # type: ignore[union-attr]
        assert listed == list(fields)
        for opt in listed:
            default = fields[opt].default
            parse_scenario({**base, spec.section: {opt: default}})  # accepted
    assert "jerk" not in rows["industrial"] and "penalty_gain" not in rows["fourier"]


def test_pareto_prints_the_front_up_to_the_operating_point(tmp_path: Path) -> None:
    """The front reaches the comparison cycle time (9.4 s, beyond 4 T_min) and is printed;
    the summary holds the same points; the table's headers carry their units."""
    scenario = _write(tmp_path, THESIS.replace("pareto: {enabled: false}",
                                               "pareto: {points: 3}"))
    out = tmp_path / "out"
    res = runner.invoke(app, ["pareto", str(scenario), "--out", str(out)], terminal_width=160)
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    front = summary["pareto"]
    t_op = summary["cycle_time_s"]
    assert max(front["cycle_times_s"]) == pytest.approx(t_op, rel=1e-9)
    assert t_op > 4.0 * front["t_min_s"]  # beyond the default max_factor
    assert "energy-optimal front" in res.output and "operating point" in res.output
    # the printed energy at the operating point is the energy-optimal method's
    e_op = summary["methods"]["energy_optimal"]["energy_J"]
    assert front["energies_J"][-1] == pytest.approx(e_op, rel=1e-6)
    assert f"{front['energies_J'][-1]:.3f}" in res.output
    for header in ("T [s]", "E [J]", "saving [%]", "solve [s]", "absolute [J]"):
        assert header in res.output, header
    assert (out / "plots" / "pareto.png").stat().st_size > 1000


def test_report_has_the_closed_loop_section(tmp_path: Path) -> None:
    """report.html shows the closed-loop figures the terminal and summary.json have."""
    import re

    # At 0.3 m/s (T ≈ 3.1 s, not 9.4 s): the closed-loop runs are a third as long; what is
    # checked (the page shows the summary's figures) holds at any speed.
    scenario = _write(tmp_path, THESIS + "simulation: {enabled: true}\n"
                      "industrial: {speed: 0.3 m/s}\n")
    out = tmp_path / "out"
    code, output = _run(["optimize", str(scenario), "--out", str(out)])
    assert code == 0, output
    sims = json.loads((out / "summary.json").read_text())["simulation"]
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "Closed loop on the true robot" in page
    table = page[page.index("id='closed-loop'"):]
    table = table[:table.index("</table>")]
    rows = re.findall(r"<tr><td class='l'>.*?</tr>", table)
    assert len(rows) == len(sims)
    for row, (name, sim) in zip(rows, sims.items(), strict=True):
        cells = re.findall(r"<td[^>]*>([^<]*)</td>", row)
        assert float(cells[1]) == pytest.approx(sim["energy_J"], abs=5e-4), name
        assert float(cells[3]) == pytest.approx(1e3 * sim["path_error_max_m"], abs=5e-4)
        assert "completed" in row


def test_one_off_overrides_without_editing_the_file(tmp_path: Path) -> None:
    """--set KEY=VALUE and --cycle-time change this run only; a malformed one is exit 2
    with a message and nothing written; the file is untouched."""
    scenario = _write(tmp_path, THESIS)
    before = scenario.read_text()
    out = tmp_path / "out"
    code, output = _run(["optimize", str(scenario), "--out", str(out), "--set", "grid=40",
                         "--cycle-time", "5 s", "--set", "industrial.ramp=scurve",
                         "--no-report"])
    assert code == 0, output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["grid_points"] == 40
    assert summary["cycle_time_s"] == pytest.approx(5.0)
    assert summary["methods"]["energy_optimal"]["cycle_time_s"] == pytest.approx(5.0)
    assert scenario.read_text() == before
    for bad, pattern in (("grid", "KEY=VALUE"), ("grid=abc", r"grid.*integer"),
                         ("path.segments.0=1", "mapping"), ("grid=[", "YAML value")):
        target = tmp_path / f"bad_{abs(hash(bad))}"
        code, output = _run(["optimize", str(scenario), "--out", str(target), "--set", bad])
        assert code == 2, (bad, output)
        assert re.search(pattern, " ".join(output.split())), (bad, output)
        assert not target.exists()


def test_a_three_joint_urdf_arm_and_a_pose_path(tmp_path: Path) -> None:
    """3 joints cannot follow position and orientation (it was LinAlgError, exit 1): exit 2
    naming the fix; with robot.position_only the same arm plans the line."""
    scenario = _urdf_scenario(tmp_path, arm_urdf())
    code, output = _run(["check", str(scenario)])
    assert code == 2, output
    assert "position_only" in output and "3 joints" in " ".join(output.split())
    text = scenario.read_text().replace("tcp_frame: tool0}", "tcp_frame: tool0, "
                                        "position_only: true}")
    scenario.write_text(text)
    code, output = _run(["check", str(scenario)])
    assert code == 0, output


def test_cycle_time_max_says_which_times_are_compared(tmp_path: Path) -> None:
    """kind: max lets each method pick its T (time-optimal its minimum): the run says so
    and names every method's T, instead of a table that reads as equal-time."""
    scenario = _write(tmp_path, THESIS.replace(
        "methods: [industrial, energy_optimal]",
        "methods: [industrial, time_optimal, energy_optimal]")
        + "cycle_time: {kind: max, value: 3 s}\n")
    out = tmp_path / "out"
    code, output = _run(["optimize", str(scenario), "--out", str(out)])
    assert code == 0, output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cycle_time_rule"] == "max"
    times = {n: m["cycle_time_s"] for n, m in summary["methods"].items()}
    assert times["time_optimal"] < 0.5 * times["energy_optimal"]  # the case this tests
    text = " ".join(output.split())
    assert "each method chose its own T" in text and "own T (see the warning)" in text
    for name, t in times.items():
        assert f"{name} {t:.4g} s" in text


def test_simulate_takes_the_gains_tune_writes(tmp_path: Path) -> None:
    import yaml

    from joulepath.simulation.tune import TuneResult

    # 0.3 m/s: shorter closed-loop runs; the gains passed through do not depend on it.
    scenario = _write(tmp_path, THESIS + "industrial: {speed: 0.3 m/s}\n")
    gains = tmp_path / "gains.yaml"
    # The file as tune writes it (its format: TuneResult.gains_yaml; tune's own output is
    # tested in test_place_output.test_tune_output_is_signed_and_replaced).
    kp, kd = np.array([380.0, 420.0, 300.0]), np.array([38.0, 41.0, 35.0])
    fake = TuneResult.__new__(TuneResult)
    object.__setattr__(fake, "kp", kp)
    object.__setattr__(fake, "kd", kd)
    object.__setattr__(fake, "ki", 0.5 * kp * kd)
    gains.write_text("# written by joulepath (tune)\n" + yaml.safe_dump(
        fake.gains_yaml(["joint_1", "joint_2", "joint_3"]), sort_keys=False))
    written = yaml.safe_load(gains.read_text())["simulation"]
    out = tmp_path / "out"
    code, output = _run(["--quiet", "simulate", str(scenario), "--out", str(out), "--gains",
                         str(gains), "--no-report"])
    assert code == 0, output
    used = json.loads((out / "summary.json").read_text())["scenario"]["simulation"]
    for k in ("kp", "kd", "ki"):
        assert used[k] == pytest.approx(written[k], rel=1e-12), k
    bad = _write(tmp_path, "simulation: {kp: [1, 2, 3], speed: 2}\n", "bad.yaml")
    code, output = _run(["simulate", str(scenario), "--out", str(tmp_path / "o2"), "--gains",
                         str(bad)])
    assert code == 2 and "--gains" in output and not (tmp_path / "o2").exists()
