"""The program optimiser's per-move work on forked workers (program/parallel.py)."""

from __future__ import annotations

import dataclasses
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from helpers import TWO_STATIONS_YAML
from joulepath.energy import Electrical
from joulepath.errors import InvalidInput, JoulepathError
from joulepath.program import parallel
from joulepath.program.baseline import baseline
from joulepath.program.model import Air, JointTarget, Program, Source, Wait
from joulepath.program.optimize import Options, optimise
from joulepath.program.parallel import can_fork, fork_map
from joulepath.program.resolve import ResolvedProgram, resolve
from joulepath.robots import irb1600
from joulepath.timelaw.methods import energy_optimal
from joulepath.timelaw.problem import Problem
from joulepath.timelaw.solution import Solution
from joulepath.timelaw.verify import verify

needs_fork = pytest.mark.skipif(not can_fork(), reason="fork_map runs serially here")


@needs_fork
def test_fork_map_returns_every_result_in_order_from_other_processes() -> None:
    # each item's answer names the process that computed it: the caller's pid for a
    # third of them (its own chunk), other pids for the rest
    out = fork_map(lambda k: (k * k, os.getpid()), range(7), workers=3)
    assert [v for v, _ in out] == [k * k for k in range(7)]
    pids = {p for _, p in out}
    assert os.getpid() in pids and len(pids) == 3
    # a result that does not fit one pipe buffer (64 KiB) still comes back whole
    big = fork_map(lambda k: np.full(100_000, float(k)), [1, 2], workers=2)
    assert [float(b.sum()) for b in big] == [1e5, 2e5]


@needs_fork
def test_fork_map_raises_a_workers_error_in_the_caller() -> None:
    def work(k: int) -> int:
        if k == 3:
            raise InvalidInput("k", "not 3", "3")
        return k

    with pytest.raises(JoulepathError, match="not 3"):
        fork_map(work, range(4), workers=2)  # 3 is in the worker's chunk (1, 3)


def _there_and_back(n: int) -> ResolvedProgram:
    """Two air moves (MoveAbsJ there and back) with a wait between, on ``n`` points."""
    q0 = np.radians([0.0, 0.0, 0.0, 0.0, 30.0, 0.0])
    q1 = np.radians([40.0, 10.0, 5.0, 0.0, 30.0, 0.0])
    prog = Program("two", (Air(JointTarget(q1), Source("t.mod", 1), speed=1.0),
                           Wait(0.2, Source("t.mod", 2)),
                           Air(JointTarget(q0), Source("t.mod", 3), speed=1.0)), start=q0)
    return resolve(prog, irb1600(), n=n)


@pytest.mark.parametrize("jerk", [False, True])
def test_a_plan_on_two_workers_is_the_plan_on_one(jerk: bool) -> None:
    # Two air moves and a wait, grid 30: both moves' fronts, shapes and laws are solved
    # in different processes with workers=2; every number of the plan is the same. With
    # jerk rows the fast solver starts a move's next point from the laws it answered
    # before (energy_optimal.Reuse.neighbour_laws): a worker's must come back with the move
    # (the weld cell ended 1.6e-11 from the serial plan without them). Two workers first,
    # so that no T_min pass of the serial run is in this process's cache. (The
    # jerk-limited ramps from rest take about 40 intervals each: grid 100 then.)
    res = _there_and_back(100 if jerk else 30)
    limits = irb1600().limits.jerk if jerk else None
    own = baseline(res, Electrical("regen"), jerk=limits)
    bl = baseline(res, Electrical("regen"), cycle_time=own.cycle_time + 0.8, jerk=limits)
    opts = Options(points=2, air_budget=1, brakes=False)  # one shape round each
    two = optimise(bl, dataclasses.replace(opts, workers=2))
    one = optimise(bl, opts)
    assert two.energy == one.energy
    assert [m.time for m in two.moves] == [m.time for m in one.moves]
    assert [s.energy for s in two.stages] == [s.energy for s in one.stages]
    assert [m.shape is None for m in two.moves] == [m.shape is None for m in one.moves]
    assert all(m.shape is not None for m in two.moves)  # both shaped: stage 2 ran forked
    for a, b in zip(one.moves, two.moves, strict=True):
        assert a.solution.profile is not None and b.solution.profile is not None
        np.testing.assert_array_equal(a.solution.profile.b, b.solution.profile.b)
    assert two.energy < bl.energy




def test_a_baseline_on_two_workers_is_the_baseline_on_one() -> None:
    # the stop-to-stop moves' controller laws (jerk-limited S-curves) in other processes
    res = _there_and_back(100)
    jerk = np.asarray(irb1600().limits.jerk, dtype=float)
    one = baseline(res, Electrical("regen"), jerk=jerk)
    two = baseline(res, Electrical("regen"), jerk=jerk, workers=2)
    assert two.energy == one.energy and two.cycle_time == one.cycle_time
    for a, b in zip(one.moves, two.moves, strict=True):
        assert a.solution.profile is not None and b.solution.profile is not None
        np.testing.assert_array_equal(a.solution.profile.b, b.solution.profile.b)
        assert a.acceleration == b.acceleration and a.speed == b.speed


def test_the_cli_writes_the_same_energies_with_one_and_two_workers(tmp_path) -> None:
    # `joulepath program --workers 1` and `--workers 2` on a two-move program: the
    # summary.json each writes has the same energies, stage by stage and move by move
    import json

    from typer.testing import CliRunner

    from joulepath.cli import app

    sc = tmp_path / "cell.yaml"
    sc.write_text(TWO_STATIONS_YAML, encoding="utf-8")
    got = {}
    for w in (1, 2):
        out = tmp_path / f"out{w}"
        res = CliRunner().invoke(app, ["program", str(sc), "--out", str(out), "--grid", "20",
                                       "--points", "2", "--air-budget", "1",
                                       "--workers", str(w)])
        assert res.exit_code == 0, res.output
        got[w] = json.loads((out / "summary.json").read_text(encoding="utf-8"))["program"]
    one, two = got[1], got[2]
    assert two["energy_J"] == one["energy_J"] < one["baseline_energy_J"]
    assert two["baseline_energy_J"] == one["baseline_energy_J"]
    assert [s["energy_J"] for s in two["stages"]] == [s["energy_J"] for s in one["stages"]]
    assert ([(s["time_s"], s["energy_J"], s["shaped"]) for s in two["segments"]]
            == [(s["time_s"], s["energy_J"], s["shaped"]) for s in one["segments"]])
    assert [w["energy_J"] for w in two["waits"]] == [w["energy_J"] for w in one["waits"]]


def test_a_moves_state_from_a_worker_carries_its_solver_hints() -> None:
    # What a worker hands back (_Move.state) must hold everything a later solve of the
    # move reads: the floor retry's hint in the solver's Reuse was lost before, so the
    # caller's next solve of that move took another path than a serial run (the weld
    # cell: 616.3259432 against 616.3259435 J on two workers, docs/program_speed.md)
    from joulepath.program import optimize as om

    robot = irb1600()
    q0 = np.radians([0.0, 0.0, 0.0, 0.0, 30.0, 0.0])
    q1 = np.radians([40.0, 10.0, 5.0, 0.0, 30.0, 0.0])
    prog = Program("one", (Air(JointTarget(q1), Source("t.mod", 1), speed=1.0),), start=q0)
    res = resolve(prog, robot, n=30)
    own = baseline(res, Electrical("regen"))
    bl = baseline(res, Electrical("regen"), cycle_time=own.cycle_time + 0.5)
    (move,) = om._working_moves(bl, 2)
    hint = ("constant", object(), object())
    move.reuse.floor_hint = hint  # type: ignore[assignment]
    state = move.state()
    back = om._Move(move.base, move.problem, 2, move.front.t_hi, state=state)
    assert back.reuse.floor_hint is hint
    assert back.solved == move.solved and back.backend == move.backend


def test_the_clis_default_workers_are_the_cpus_it_may_use(monkeypatch: pytest.MonkeyPatch,
                                                          tmp_path: Path) -> None:
    # `joulepath program` without --workers plans on default_workers(): the CPUs of the
    # process's affinity mask, at most MAX_DEFAULT_WORKERS (1 where it cannot fork)
    from typer.testing import CliRunner

    from joulepath.cli import app
    from joulepath.commands import program as command

    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (
        os.cpu_count() or 1)
    quota = parallel._cgroup_cpus()  # its own test below
    cpus = cpus if quota is None else min(cpus, quota)
    want = (min(cpus, parallel.MAX_DEFAULT_WORKERS)
            if can_fork() and sys.platform != "darwin" else 1)
    assert parallel.default_workers() == want
    seen: list[int] = []

    def capture(*args: object, options: Options, **kwargs: object) -> None:
        seen.append(options.workers)

    monkeypatch.setattr(command, "program_command", capture)
    monkeypatch.setattr(parallel, "default_workers", lambda: 3)
    sc = tmp_path / "cell.yaml"
    sc.write_text(TWO_STATIONS_YAML, encoding="utf-8")
    for extra, workers in (([], 3), (["--workers", "1"], 1)):
        res = CliRunner().invoke(app, ["program", str(sc), "--out", str(tmp_path / "o"),
                                       *extra])
        assert res.exit_code == 0, res.output
        assert seen.pop() == workers


@pytest.mark.parametrize(("files", "cpus"), [
    ({"cpu.max": "200000 100000\n"}, 2),
    ({"cpu.max": "150000 100000\n"}, 2),  # 1.5 CPUs of quota: two workers share them
    ({"cpu.max": "max 100000\n"}, None),
    ({"cpu/cpu.cfs_quota_us": "300000\n", "cpu/cpu.cfs_period_us": "100000\n"}, 3),
    ({"cpu/cpu.cfs_quota_us": "-1\n", "cpu/cpu.cfs_period_us": "100000\n"}, None),
    ({}, None),
    ({"cpu.max": "garbage"}, None),
])
def test_a_cgroups_cpu_quota_caps_the_default_workers(tmp_path: Path, files: dict[str, str],
                                                       cpus: int | None) -> None:
    # a container's CPU quota (cgroup v2 cpu.max, v1 cfs quota/period), rounded up
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text, encoding="ascii")
    assert parallel._cgroup_cpus(tmp_path) == cpus


def test_moves_with_jerk_rows_are_searched_without_them_and_keep_full_grid_laws(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # Grid 100 with jerk rows: twice the 40-point search grid (SEARCH_FACTOR_JERK), so the
    # fronts and shape candidates are solved on 40 points without the jerk rows, and every
    # law the plan keeps on the move's own 100 points with them: the independent check
    # (verify, the sampled jerk included) passes on the full-grid jerk-limited problem.
    solved: list[tuple[int, bool]] = []
    solve = energy_optimal.solve

    def counted(problem: Problem, *args: Any, **kwargs: Any) -> Solution:
        solved.append((problem.path.n, problem.jerk_max is not None))
        return solve(problem, *args, **kwargs)

    monkeypatch.setattr(energy_optimal, "solve", counted)
    res = _there_and_back(100)
    limits = irb1600().limits.jerk
    own = baseline(res, Electrical("regen"), jerk=limits)
    bl = baseline(res, Electrical("regen"), cycle_time=own.cycle_time + 0.8, jerk=limits)
    plan = optimise(bl, Options(points=3, air_budget=3, brakes=False, search_grid=40))
    assert (40, False) in solved and (40, True) not in solved
    assert all(n in (40, 100) for n, _ in solved)
    for mp in plan.moves:
        assert mp.problem.path.n == 100 and mp.problem.jerk_max is not None
        assert mp.solution.profile is not None
        check = verify(mp.problem, mp.solution.profile)
        assert check.passed, check.violations
    assert plan.energy < bl.energy
