"""Placement search: moved paths, reasons, keep-out, known optimum, resume, Dask."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from typer.testing import CliRunner

from helpers import strict_json
from joulepath.cli import app
from joulepath.commands.place import append_row, executor_for, read_table
from joulepath.errors import OutputRefused
from joulepath.joint_path import JointPath
from joulepath.output import is_output_folder
from joulepath.path import Circle, Line
from joulepath.placement import (
    REASONS,
    TIMING_COLUMNS,
    PlacedPath,
    PlacementContext,
    Pose,
)
from joulepath.placement.executors import SerialExecutor
from joulepath.placement.search import SearchOptions, map_tasks, search, space_of
from joulepath.scenario import load_scenario, parse_scenario

CENTER = np.array([0.60, 0.0, 0.13])
RADIUS = 0.15


def _scenario(tmp: Path | None = None, **placement: Any) -> Any:
    robot: dict[str, Any] = {"builtin": "irb1600", "simplified": True}
    raw: dict[str, Any] = {
        "robot": robot,
        "path": {"segments": [{"circle": {"center": CENTER.tolist(), "radius": RADIUS,
                                          "start": [0.75, 0.0, 0.13]}}]},
        "cycle_time": {"kind": "industrial"}, "industrial": {"speed": 0.1},
        "boundary": "cyclic", "min_speed": 0.01, "grid": 30,
        "methods": ["industrial", "energy_optimal"], "certificate": {"enabled": False},
        "pareto": {"enabled": False}, "placement": {"grid": 20, **placement},
    }
    if tmp is not None:  # frictionless: the slow-motion energy is the gravity work
        (tmp / "none.yaml").write_text("".join(f"joint_{j}: {{type: none}}\n" for j in (1, 2, 3)))
        robot["friction_file"] = "none.yaml"
        raw["cycle_time"] = {"kind": "fixed", "value": 20.0}
        raw["min_speed"] = 0.005
    return parse_scenario(raw)


def _same(a: dict[str, dict[str, Any]], b: dict[str, dict[str, Any]]) -> None:
    assert sorted(a) == sorted(b)
    for key in a:
        for col, v in a[key].items():
            if col in TIMING_COLUMNS:
                continue
            w = b[key][col]
            if isinstance(v, float) and math.isnan(v):
                assert isinstance(w, float) and math.isnan(w), (key, col, v, w)
            else:
                assert v == w, (key, col, v, w)


# ---------------------------------------------------------------------- the moved path
def test_placed_path_is_the_rigid_motion_with_consistent_derivatives() -> None:
    line = Line((0.5, -0.1, 0.3), (0.7, 0.2, 0.4))
    pose = Pose(dx=0.05, dy=-0.02, dz=0.1, yaw=0.7, roll=0.2, pitch=-0.3)
    pivot = np.array([0.6, 0.0, 0.35])
    moved = PlacedPath(line, pose, pivot)
    s = np.linspace(0.0, line.length, 7)
    # Independent rotation: Pinocchio's rpy (R = Rz(yaw) Ry(pitch) Rx(roll)).
    rot = pin.rpy.rpyToMatrix(pose.roll, pose.pitch, pose.yaw)
    want = pivot + pose.translation + (line.position(s) - pivot) @ rot.T
    assert np.allclose(moved.position(s), want, atol=1e-12)
    assert moved.length == pytest.approx(line.length)
    # Derivatives against central differences of the moved positions and rotations.
    h = 1e-6
    sm = np.linspace(0.01, line.length - 0.01, 5)
    fd1 = (moved.position(sm + h) - moved.position(sm - h)) / (2 * h)
    assert np.allclose(moved.d1(sm), fd1, atol=1e-7)
    rdot = (moved.rotation(sm + h) - moved.rotation(sm - h)) / (2 * h)
    for k, r in enumerate(moved.rotation(sm)):
        w = rdot[k] @ r.T
        assert np.allclose([w[2, 1], w[0, 2], w[1, 0]], moved.omega(sm)[k], atol=1e-7)
    # The tool turns with the fixture.
    assert np.allclose(moved.rotation(sm)[0], rot @ line.rotation(sm)[0])


# ---------------------------------------------------------------------- reasons, keep-out
def test_every_infeasible_placement_has_a_reason_and_keep_out_holds() -> None:
    floor_z, base = 0.0, 0.35
    sc = _scenario(dx=[-0.6, 0.5], dz=[-0.3, 0.2], yaw=["-180 deg", "180 deg"],
                   map={"dx": 5, "dz": 3, "yaw": 2}, refine=1,
                   keep_out=[{"name": "floor", "min": [-5, -5, -5], "max": [5, 5, floor_z]},
                             {"name": "base", "min": [-base, -base, 0.0],
                              "max": [base, base, 0.6]}])
    ctx = PlacementContext(sc)
    opts = SearchOptions(counts=sc.placement.map.model_dump(), budget=30, coarse_grid=20,
                         full_grid=30, refine=1)
    rows = list(search(ctx, space_of(sc.placement), opts, SerialExecutor()))
    classes = {r["reason_class"] for r in rows if r["status"] != "feasible"}
    assert {"keep_out", "unreachable"} <= classes  # the range reaches both
    theta = np.linspace(0.0, 2 * np.pi, 400)
    for r in rows:
        if r["status"] != "feasible":
            assert r["reason_class"] in REASONS and r["reason"], r
        if r["reason_class"] in ("keep_out", "unreachable", "joint_limit"):
            assert 0.0 <= r["s_fail_m"] <= 2 * np.pi * RADIUS + 1e-9, r
        # Independent geometry: the moved circle is a circle of the same radius about
        # the moved centre (the pivot is the centre, so yaw turns it in place).
        c = CENTER + np.array([r["dx"], r["dy"], r["dz"]])
        pts = c + RADIUS * np.c_[np.cos(theta), np.sin(theta), 0 * theta]
        below = pts[:, 2] < floor_z
        in_base = np.all(np.abs(pts[:, :2]) < base, axis=1) & (pts[:, 2] > 0) & (pts[:, 2] < 0.6)
        intrudes = bool(below.any() or in_base.any())
        if r["status"] == "feasible":
            assert not intrudes, r
        if r["reason_class"] == "keep_out":
            assert intrudes, r


# ---------------------------------------------------------------------- known optimum
def _gravity_work(robot: Any, dx: float, dz: float) -> float:
    """Slow-motion limit Σ_j ∮ |g_j dq_j| of the moved circle (independent of the NLP)."""
    c = Circle(center=CENTER + (dx, 0, dz), radius=RADIUS, start=CENTER + (dx + RADIUS, 0, dz))
    try:
        jp = JointPath.from_cartesian(robot, c, n=30)
    except Exception:  # noqa: BLE001 - out of the workspace: no value
        return math.nan
    data = robot.model.createData()
    g = np.array([pin.computeGeneralizedGravity(robot.model, data, q) for q in jp.q])
    return float(np.trapezoid(np.abs(g * jp.dq).sum(axis=1), jp.s))


@pytest.mark.needs_place
def test_search_finds_the_brute_force_optimum(tmp_path: Path) -> None:
    # Frictionless robot, slow cycle: the energy is the gravity work over the circle,
    # which a fine brute-force grid computes without any optimiser.
    sc = _scenario(tmp_path, dx=[-0.15, 0.15], dz=[-0.1, 0.1], map={"dx": 3, "dz": 3},
                   refine=1)
    ctx = PlacementContext(sc, str(tmp_path))
    dxs, dzs = np.linspace(-0.15, 0.15, 13), np.linspace(-0.1, 0.1, 9)
    grid = np.array([[_gravity_work(ctx.robot, a, b) for b in dzs] for a in dxs])
    i, j = np.unravel_index(np.nanargmin(grid), grid.shape)
    e_min = grid[i, j]
    # Grid tolerance: how much the gravity work changes over one cell beside the minimum.
    near = grid[max(i - 1, 0):i + 2, max(j - 1, 0):j + 2]
    tol = float(np.nanmax(near) - e_min)
    # Two CMA-ES generations of 6 after the 3 x 3 map: four found the same best placement
    # (to the digit), two cost 11.5 instead of 16.7 CPU s. The coarse grid stays at 30: at
    # 20 the search stops beside the map's best node, not below it.
    opts = SearchOptions(counts={"dx": 3, "dz": 3}, budget=9 + 6 * 2, coarse_grid=30,
                         full_grid=30, refine=1, popsize=6)
    rows = list(search(ctx, space_of(sc.placement), opts, SerialExecutor()))
    best = next(r for r in rows if r["stage"] == "refine")
    e_best = _gravity_work(ctx.robot, best["dx"], best["dz"])
    assert e_best <= e_min + tol
    # The planned energy of the found placement is its gravity work (frictionless, slow).
    assert best["energy_J"] == pytest.approx(e_best, rel=0.01)
    # CMA-ES improved on the map's best node.
    e_map = min(_gravity_work(ctx.robot, r["dx"], r["dz"]) for r in rows
                if r["stage"] == "map" and r["status"] == "feasible")
    assert e_best < e_map


# ---------------------------------------------------------------------- resume, Dask
def _small() -> tuple[Any, SearchOptions]:
    sc = _scenario(dx=[-0.1, 0.1], dz=[-0.1, 0.0], map={"dx": 2, "dz": 2}, budget=8,
                   refine=1)
    return sc, SearchOptions(counts={"dx": 2, "dz": 2}, budget=8, coarse_grid=20,
                             full_grid=30, refine=1, popsize=4)


@pytest.fixture(scope="module")
def small_rows() -> list[dict[str, Any]]:
    """The serial sweep of ``_small()`` in the order it ran, computed once for the module:
    the reference the resumed, torn and Dask sweeps are compared with (read-only)."""
    sc, opts = _small()
    return list(search(PlacementContext(sc), space_of(sc.placement), opts, SerialExecutor()))


@pytest.mark.needs_place
def test_resume_after_stopping_half_way_gives_the_same_table(
        tmp_path: Path, small_rows: list[dict[str, Any]]) -> None:
    sc, opts = _small()
    ctx = PlacementContext(sc)
    space = space_of(sc.placement)
    full = tmp_path / "full.csv"
    for row in small_rows:
        append_row(full, row)
    part = tmp_path / "part.csv"
    gen = search(ctx, space, opts, SerialExecutor())
    for k, row in enumerate(gen):
        append_row(part, row)
        if k == 6:  # stopped inside the CMA-ES generation
            break
    gen.close()
    assert 0 < len(read_table(part)) < len(read_table(full))
    for row in search(ctx, space, opts, SerialExecutor(), done=read_table(part)):
        append_row(part, row)
    _same(read_table(part), read_table(full))


@pytest.mark.needs_place
def test_dask_local_cluster_gives_the_serial_results(small_rows: list[dict[str, Any]]) -> None:
    from distributed import Client, LocalCluster

    from joulepath.placement.executors import DaskExecutor

    sc, opts = _small()
    ctx = PlacementContext(sc)
    space = space_of(sc.placement)
    serial = {r["key"]: r for r in small_rows}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        ex = DaskExecutor(client)
        assert ex.workers == 2
        dask = {r["key"]: r for r in search(ctx, space, opts, ex)}
        # --scheduler's path (a client on the existing cluster): the map's placements
        # (the whole sweep once more cost 12 CPU s and tests the same executor code).
        with executor_for(None, cluster.scheduler_address) as remote:
            assert remote.workers == 2
            again = {r["key"]: r for r in remote.run(ctx, map_tasks(space, opts))}
    _same(dask, serial)
    assert len(again) >= 4
    _same(again, {k: serial[k] for k in again})


@pytest.mark.needs_place
def test_an_exception_on_a_worker_is_a_failed_row(tmp_path: Path) -> None:
    from distributed import Client, LocalCluster

    from joulepath.placement.executors import DaskExecutor, Task

    sc, _ = _small()
    good = Task("ok", "map", {"dx": 0.0}, 20)
    broken = Task("bad", "map", {"dx": "not a number"}, 20)  # type: ignore[dict-item]
    # A context whose robot cannot be built (friction file missing) fails inside the task.
    raw = sc.model_dump(mode="json")
    raw["robot"]["friction_file"] = "missing.yaml"
    lost = PlacementContext(parse_scenario(raw), str(tmp_path))
    with LocalCluster(n_workers=1, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        for ex in (SerialExecutor(), DaskExecutor(client)):
            rows = {r["key"]: r for r in ex.run(PlacementContext(sc), [good, broken])}
            assert rows["ok"]["status"] == "feasible"
            assert rows["bad"]["status"] == "failed" and "ValueError" in rows["bad"]["reason"]
            row = next(iter(ex.run(lost, [good])))
            assert row["status"] == "failed" and "missing.yaml" in row["reason"]


SCENARIO = """
name: tiny_place
robot: {builtin: irb1600, simplified: true}
path:
  segments:
    - circle: {center: [0.60, 0.0, 0.13], radius: 150 mm, start: [0.75, 0.0, 0.13]}
cycle_time: {kind: industrial}
boundary: cyclic
grid: 24
methods: [industrial, energy_optimal]
certificate: {enabled: false}
pareto: {enabled: false}
placement:
  dx: [-100 mm, 100 mm]
  dy: [-100 mm, 100 mm]
  keep_out: [{name: floor, min: [-5, -5, -5], max: [5, 5, 0]}]
  grid: 20
  map: {dx: 2, dy: 2}
  budget: 4
  refine: 1
"""


@pytest.mark.needs_place
@pytest.mark.slow
def test_cli_place_two_processes_match_serial(tmp_path: Path) -> None:
    # Kept small (the map only, 7 rows at N = 20/24) so CI stays fast: two worker
    # processes and the serial sweep must still agree row by row. CMA-ES and resume
    # inside a generation are covered by the tests above.
    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(SCENARIO)
    runner = CliRunner()
    # --force replaces a folder joulepath did not write (the study starts in a new one).
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "old.txt").write_text("old")
    res = runner.invoke(app, ["--quiet", "place", str(scenario), "--out", str(tmp_path / "d"),
                              "--workers", "2", "--force"])
    assert res.exit_code == 0, res.output
    assert not (tmp_path / "d" / "old.txt").exists()
    assert is_output_folder(tmp_path / "d") and is_output_folder(tmp_path / "d" / "best")
    sc = load_scenario(scenario)
    assert sc.placement is not None
    ctx = PlacementContext(sc, str(tmp_path))
    opts = SearchOptions(counts=sc.placement.map.model_dump(), budget=4, coarse_grid=20,
                         full_grid=24, refine=1)
    serial = {r["key"]: r for r in search(ctx, space_of(sc.placement), opts, SerialExecutor())}
    _same(read_table(tmp_path / "d" / "placements.csv"), serial)
    out = strict_json(tmp_path / "d" / "placement.json")
    assert out["workers"] == 2 and out["evaluated"] == 1 + 4 + 1 + 1
    # The split adds up, and best/ holds the same optimum re-planned by optimize.
    split = out["saving_split"]
    assert split["placement_pct"] + split["timing_pct"] == pytest.approx(out["saving_pct"])
    best = strict_json(tmp_path / "d" / "best" / "summary.json")
    assert best["methods"]["energy_optimal"]["energy_J"] == pytest.approx(
        out["best"]["energy_J"], rel=1e-6)
    assert (tmp_path / "d" / "placement_map.png").stat().st_size > 1000
    # best/'s report carries the study (its placement section and heat map).
    html = (tmp_path / "d" / "best" / "report.html").read_text(encoding="utf-8")
    assert "placement map" in html and f"{out['evaluated']} placements evaluated" in html
    # A second run into the same folder without --resume is refused, nothing touched.
    before = (tmp_path / "d" / "placements.csv").read_text()
    res = runner.invoke(app, ["place", str(scenario), "--out", str(tmp_path / "d")])
    assert res.exit_code == 2 and "--resume" in res.output
    assert (tmp_path / "d" / "placements.csv").read_text() == before
    # Resuming a finished study recomputes nothing (not even best/); a changed budget is
    # refused.
    stamps = {p: p.stat().st_mtime_ns for p in (tmp_path / "d").rglob("*") if p.is_file()}
    res = runner.invoke(app, ["--quiet", "place", str(scenario), "--out", str(tmp_path / "d"),
                              "--workers", "0", "--resume"])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "d" / "placements.csv").read_text() == before
    assert {p: p.stat().st_mtime_ns for p in (tmp_path / "d").rglob("*") if p.is_file()} \
        == stamps
    res = runner.invoke(app, ["place", str(scenario), "--out", str(tmp_path / "d"),
                              "--workers", "0", "--resume", "--budget", "16"])
    assert res.exit_code == 2 and "budget" in res.output


@pytest.mark.needs_place
def test_cli_place_bad_input(tmp_path: Path) -> None:
    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(SCENARIO.replace("budget: 4", "budget: 3"))
    res = CliRunner().invoke(app, ["place", str(scenario), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "budget" in res.output and not (tmp_path / "o").exists()
    scenario.write_text(SCENARIO.split("placement:")[0])
    res = CliRunner().invoke(app, ["place", str(scenario), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "placement" in res.output
    scenario.write_text(SCENARIO.replace("dx: [-100 mm, 100 mm]", "dx: [100 mm, -100 mm]"))
    res = CliRunner().invoke(app, ["place", str(scenario), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "placement.dx" in res.output


# ---------------------------------------------------------------------- 6-DOF end to end
@pytest.mark.needs_place
def test_six_dof_search_finds_the_gravity_work_optimum(tmp_path: Path) -> None:
    # The full 6-DOF IRB 1600 with a 100 mm tool, frictionless, slow cycle: the energy is
    # the gravity work along the moved circle, which a brute-force grid over the same
    # range computes with Pinocchio's gravity vector and no optimiser. The workpiece
    # pitch turns the tool with the fixture, so the wrist joints move too.
    names = [f"joint_{j}" for j in range(1, 7)]
    (tmp_path / "none.yaml").write_text("".join(f"{n}: {{type: none}}\n" for n in names))
    raw: dict[str, Any] = {
        "robot": {"builtin": "irb1600", "friction_file": "none.yaml"},
        "tool": {"offset": [0.0, 0.0, 0.1]},
        "path": {"segments": [{"circle": {"center": CENTER.tolist(), "radius": RADIUS,
                                          "start": [0.75, 0.0, 0.13]}}]},
        "cycle_time": {"kind": "fixed", "value": 20.0}, "min_speed": 0.005,
        "boundary": "cyclic", "grid": 30, "methods": ["industrial", "energy_optimal"],
        "certificate": {"enabled": False}, "pareto": {"enabled": False},
        "placement": {"grid": 30, "dz": [-0.1, 0.1], "pitch": ["-15 deg", "15 deg"],
                      "map": {"dz": 3, "pitch": 3}, "refine": 1},
    }
    sc = parse_scenario(raw)
    ctx = PlacementContext(sc, str(tmp_path))
    robot = ctx.robot
    assert robot.dof == 6

    def gravity_work(dz: float, pitch: float) -> float:
        try:
            jp = JointPath.from_cartesian(robot, ctx.placed(Pose(dz=dz, pitch=pitch)), n=30)
        except Exception:  # noqa: BLE001 - out of the workspace: no value
            return math.nan
        data = robot.model.createData()
        g = np.array([pin.computeGeneralizedGravity(robot.model, data, q) for q in jp.q])
        # The IK reproduces the moved pose (Pinocchio FK, position and tool axis).
        for q, p in zip(jp.q[::7], ctx.placed(Pose(dz=dz, pitch=pitch)).position(jp.s[::7]),
                        strict=True):
            pin.framesForwardKinematics(robot.model, data, q)
            assert np.allclose(data.oMf[robot.tcp_frame_id].translation, p, atol=1e-8)
        return float(np.trapezoid(np.abs(g * jp.dq).sum(axis=1), jp.s))

    dzs, pitches = np.linspace(-0.1, 0.1, 9), np.radians(np.linspace(-15, 15, 7))
    grid = np.array([[gravity_work(a, b) for b in pitches] for a in dzs])
    i, j = np.unravel_index(np.nanargmin(grid), grid.shape)
    near = grid[max(i - 1, 0):i + 2, max(j - 1, 0):j + 2]
    tol = float(np.nanmax(near) - grid[i, j])
    opts = SearchOptions(counts={"dz": 3, "pitch": 3}, budget=9 + 3 * 5, coarse_grid=30,
                         full_grid=30, refine=1, popsize=5)
    rows = list(search(ctx, space_of(sc.placement), opts, SerialExecutor()))
    best = next(r for r in rows if r["stage"] == "refine")
    assert best["status"] == "feasible" and best["verified"], best
    e_best = gravity_work(best["dz"], best["pitch"])
    assert e_best <= grid[i, j] + tol
    assert best["energy_J"] == pytest.approx(e_best, rel=0.01)


@pytest.mark.needs_place
def test_place_refuses_a_cyclic_law_on_an_open_path(tmp_path: Path) -> None:
    """What optimize and check refuse, place refuses too: boundary cyclic on a line."""
    text = SCENARIO.replace(
        "    - circle: {center: [0.60, 0.0, 0.13], radius: 150 mm, start: [0.75, 0.0, 0.13]}",
        "    - line: {start: [0.55, -0.1, 0.13], end: [0.75, 0.1, 0.13]}")
    scenario = tmp_path / "open.yaml"
    scenario.write_text(text)
    runner = CliRunner()
    for args in (["optimize", str(scenario), "--out", str(tmp_path / "o")],
                 ["place", str(scenario), "--out", str(tmp_path / "p")]):
        res = runner.invoke(app, args)
        assert res.exit_code == 2, (args[0], res.output)
        assert "'cyclic' needs a closed path" in " ".join(res.output.split()), res.output
    assert not (tmp_path / "o").exists() and not (tmp_path / "p").exists()


@pytest.mark.needs_place
def test_a_study_another_process_writes_is_refused(tmp_path: Path) -> None:
    """Two place runs into one study both appended to its table; the second is refused
    now (the lock another run holds is simulated here by holding it), nothing touched."""
    import fcntl
    import os

    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(SCENARIO)
    out = tmp_path / "study"
    lock = tmp_path / ".study.lock"
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.write(fd, b"4242")
        res = CliRunner().invoke(app, ["place", str(scenario), "--out", str(out),
                                       "--workers", "0"])
        assert res.exit_code == 2, res.output
        assert "another joulepath place (pid 4242)" in " ".join(res.output.split())
        assert not out.exists()
    finally:
        os.close(fd)


@pytest.mark.needs_place
def test_a_variable_fixed_at_a_value_holds_in_the_best_placement(tmp_path: Path) -> None:
    """dz: [80 mm, 80 mm] with dx, dy free: every candidate and the best keep dz = 0.08
    (the original, at dz = 0, came back as the best with dz = 0)."""
    text = SCENARIO.replace("  dy: [-100 mm, 100 mm]\n", "  dy: [-100 mm, 100 mm]\n"
                            "  dz: [80 mm, 80 mm]\n")
    scenario = tmp_path / "fixed.yaml"
    scenario.write_text(text)
    out = tmp_path / "study"
    # --no-report: this test reads placement.json and the table only (best/'s report and
    # plots were 3.5 of its 6.5 CPU s); best/ is still the optimize folder, without them.
    res = CliRunner().invoke(app, ["--quiet", "place", str(scenario), "--out", str(out),
                                   "--workers", "0", "--no-report"])
    assert res.exit_code == 0, res.output
    assert (out / "best" / "summary.json").is_file()
    assert not (out / "best" / "report.html").exists()
    assert not (out / "best" / "plots").exists()
    result = strict_json(out / "placement.json")
    assert result["best"]["pose"]["dz"] == pytest.approx(0.08, abs=1e-12)
    rows = read_table(out / "placements.csv")
    for key, row in rows.items():
        if row["stage"] in ("map", "search", "refine"):
            assert float(row["dz"]) == pytest.approx(0.08, abs=1e-12), key


@pytest.mark.needs_place
def test_a_torn_last_row_is_recomputed_never_trusted(
        tmp_path: Path, small_rows: list[dict[str, Any]]) -> None:
    """A run stopped mid-row leaves a line without its newline. Cut inside a number it
    still parses; it is dropped (with a warning) and computed again, and the next row
    starts its own line (it was glued to the torn one: '9search:0:4' in a number)."""
    import warnings

    sc, opts = _small()
    ctx = PlacementContext(sc)
    space = space_of(sc.placement)
    full = tmp_path / "full.csv"
    rows = small_rows
    for row in rows:
        append_row(full, row)
    part = tmp_path / "part.csv"
    for row in rows[:3]:
        append_row(part, row)
    text = full.read_text()
    fourth = text.splitlines(keepends=True)[4]
    part.write_text(part.read_text() + fourth[:-8])  # the 4th row cut in its last field
    with pytest.warns(UserWarning, match="torn"):
        done = read_table(part)
    assert len(done) == 3 and rows[3]["key"] not in done
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for row in search(ctx, space, opts, SerialExecutor(), done=done):
            append_row(part, row)
        _same(read_table(part), read_table(full))
    # a table that is a symbolic link is not appended to
    link = tmp_path / "link.csv"
    link.symlink_to(full)
    with pytest.raises(OutputRefused, match="symbolic link"):
        append_row(link, rows[0])
