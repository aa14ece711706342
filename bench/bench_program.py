r"""Whole-program optimisation (issue 18): a 10-segment pick-and-place cycle, end to end.

Two stations, each: an air move above the part, down (MoveL), grip (wait), up (MoveL),
air move to the place station, down, release, up; a takt longer than the program so the
cell waits for the next part. Prints the baseline, every stage's energy at the same
cycle time and the wall-clock time of each phase.

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/bench_program.py --grid 300
    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/bench_program.py --grid 100 \
        --regeneration regen --takt-extra 1.5

Each path is timed ``--repeats`` times (medians of CPU and wall time): ``before`` searches
on the full grid (every front point and air-shape candidate an energy-optimal solve on
the move's own grid, ``Options(search_grid=None)``), ``after`` is the default planner
(front points and air-shape rounds on a 40-point subsample, every kept law solved on the
full grid); ``--shapes-before`` adds it with Nelder-Mead shapes, ``--workers N`` on N
forked workers, ``--end-to-end`` times resolve and the baseline at the takt (one, as
``joulepath program`` runs it) in each run too.
``--scenarios`` adds the shipped ``scenarios/programs/*`` (``joulepath program``'s own
run, on one and on ``--workers`` workers). Results go to
``bench/results/bench_program.json`` (docs/program_speed.md):

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/bench_program.py --repeats 3 \
        --regeneration regen --air-budget 15 --workers 2 --end-to-end --shapes-before \
        --scenarios

``--profile FILE``: one end-to-end run of the default planner under cProfile instead.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from joulepath.energy import Electrical
from joulepath.path import TOOL_DOWN
from joulepath.program import optimize as opt_mod
from joulepath.program.baseline import Baseline, baseline
from joulepath.program.model import Air, Load, PoseTarget, Process, Program, Source, Wait
from joulepath.program.optimize import Options, ProgramPlan, optimise
from joulepath.program.resolve import resolve
from joulepath.robot.robot import Payload
from joulepath.robots import irb1600
from joulepath.timelaw.methods import energy_optimal

T = TypeVar("T")
RESULTS = Path(__file__).resolve().parent / "results"


def program() -> Program:
    """The 10-move cycle (4 air moves, 6 process moves, 2 waits, 2 payload changes)."""
    def p(x: float, y: float, z: float, name: str) -> PoseTarget:
        return PoseTarget(np.array([x, y, z]), TOOL_DOWN, name=name)

    line = iter(range(1, 100))

    def src() -> Source:
        return Source("bench.mod", next(line))

    part = Payload(2.0, np.array([0.0, 0.0, 0.05]))
    steps = [
        Air(p(0.65, -0.30, 0.45, "pPickUp"), src(), speed=1.5),
        Process(None, p(0.65, -0.30, 0.30, "pPick"), 0.2, src()),
        Wait(0.3, src()),
        Load(part, src()),
        Process(None, p(0.65, -0.30, 0.45, "pPickUp2"), 0.3, src()),
        Air(p(0.55, 0.35, 0.45, "pPlaceUp"), src(), speed=1.5),
        Process(None, p(0.55, 0.35, 0.30, "pPlace"), 0.2, src()),
        Wait(0.2, src()),
        Load(Payload(0.0), src()),
        Process(None, p(0.55, 0.35, 0.45, "pPlaceUp2"), 0.3, src()),
        Air(p(0.45, -0.45, 0.50, "pPick2Up"), src(), speed=1.5),
        Process(None, p(0.45, -0.45, 0.35, "pPick2"), 0.2, src()),
        Process(None, p(0.45, -0.45, 0.50, "pPick2Up2"), 0.3, src()),
        Air(p(0.70, 0.0, 0.55, "pHome"), src(), speed=1.5),
    ]
    return Program("bench", tuple(steps))


def _cpu() -> float:
    """CPU seconds of this process and of its finished workers (Options.workers)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(
        resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _timed(fn: Callable[[], T]) -> tuple[float, float, T]:
    c0, w0 = _cpu(), time.perf_counter()
    out = fn()
    return _cpu() - c0, time.perf_counter() - w0, out


def _plan_row(label: str, bl: Baseline, plan: ProgramPlan, cpu: list[float],
              wall: list[float], solves: dict[str, int]) -> dict[str, Any]:
    return {"path": label, "runs": len(cpu), "cpu_s": statistics.median(cpu),
            "wall_s": statistics.median(wall), "cpu_all_s": cpu, "wall_all_s": wall,
            "baseline_J": bl.energy, "energy_J": plan.energy,
            "saving_pct": 100.0 * (bl.energy - plan.energy) / bl.energy,
            "stages_J": {st.name: st.energy for st in plan.stages},
            "split": plan.split, "cycle_time_s": plan.cycle_time,
            "move_times_s": [m.time for m in plan.moves], "solves": solves}


class _Counter:
    """Counts the energy-optimal solves by grid (full / search) during a run."""

    def __init__(self) -> None:
        self.counts: dict[str, int] = {}
        self._orig = energy_optimal.solve

    def __enter__(self) -> _Counter:
        full: dict[str, int] = self.counts

        def counted(problem: Any, **kw: Any) -> Any:
            key = f"N={problem.path.n}"
            full[key] = full.get(key, 0) + 1
            return self._orig(problem, **kw)

        energy_optimal.solve = counted  # type: ignore[assignment]
        return self

    def __exit__(self, *exc: object) -> None:
        energy_optimal.solve = self._orig  # type: ignore[assignment]


def paths(search: int) -> list[tuple[str, int | None]]:
    """The two planner paths compared: the full-grid search (before) and the fast one."""
    return [("before (search on the full grid)", None), (f"after (search grid {search})",
                                                          search)]


def bench_program(a: argparse.Namespace) -> dict[str, Any]:
    """The 10-move cycle, before/after, ``a.repeats`` runs each, medians."""
    robot = irb1600()
    model = Electrical(a.regeneration)
    c_res, w_res, res = _timed(lambda: resolve(program(), robot, n=a.grid))
    jerk = robot.limits.jerk if a.jerk else None
    c_bl, w_bl, own = _timed(lambda: baseline(res, model, jerk=jerk))
    takt = own.cycle_time + a.takt_extra
    bl = baseline(res, model, cycle_time=takt, jerk=jerk)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; grid {a.grid}, "
          f"{len(res.moves)} moves, {len(res.waits)} waits, model electrical/"
          f"{a.regeneration}, process speed {a.process_speed}, air budget {a.air_budget}, "
          f"jerk {'on' if jerk is not None else 'off'}")
    print(f"resolve {c_res:.2f} s CPU ({w_res:.2f} wall), baseline {c_bl:.2f} s CPU "
          f"({w_bl:.2f} wall)")
    rows = []
    # (label, search grid, Nelder-Mead shapes, workers)
    variants = [(lb, sg, False, 1) for lb, sg in paths(a.search_grid)[0 if a.before else 1:]]
    if a.shapes_before:  # this round's changes off: Nelder-Mead shapes, one worker
        variants.insert(len(variants) - 1, (f"after, Nelder-Mead shapes (search grid "
                                            f"{a.search_grid})", a.search_grid, True, 1))
    if a.workers > 1:  # the same plan, its per-move work on forked workers
        variants.append((f"after, {a.workers} workers", a.search_grid, False, a.workers))
    for label, search, nm, workers in variants:
        cpu, wall, ends = [], [], []
        plan = None
        for _ in range(a.repeats):
            opt_mod.MAJORISED_SHAPES = not nm
            with _Counter() as count:
                c0, w0 = _cpu(), time.perf_counter()
                if a.end_to_end:  # resolve and baseline in the timed run as well
                    # as `joulepath program` runs it: one baseline, at the cell's takt
                    # (a scenario states it; here it was derived from the program's own
                    # time once, untimed, above)
                    r2 = resolve(program(), robot, n=a.grid)
                    bl = baseline(r2, model, cycle_time=takt, jerk=jerk, workers=workers)
                c_e, w_e = _cpu() - c0, time.perf_counter() - w0
                c, w, plan = _timed(lambda s=search, k=workers, b=bl: optimise(b, Options(
                    points=a.points, air_budget=max(a.air_budget, 1),
                    air_shapes=a.air_budget > 0, process=a.process_speed, search_grid=s,
                    workers=k)))
            opt_mod.MAJORISED_SHAPES = True
            cpu.append(c)
            wall.append(w)
            ends.append((c_e + c, w_e + w))
        assert plan is not None
        row = _plan_row(label, bl, plan, cpu, wall, count.counts)
        row["workers"] = workers
        if a.end_to_end:
            row["end_to_end_cpu_s"] = statistics.median(e[0] for e in ends)
            row["end_to_end_wall_s"] = statistics.median(e[1] for e in ends)
            row["end_to_end_all"] = ends
        rows.append(row)
    print("| optimise | CPU [s] | wall [s] | solves | energy [J] | saving [%] | split "
          "(allocation / shapes / waits) [J] |")
    print("| --- | ---: | ---: | --- | ---: | ---: | --- |")
    for r in rows:
        st = list(r["stages_J"].values())
        split = " / ".join(f"{st[i] - st[i + 1]:.3f}" for i in range(len(st) - 1))
        solves = ", ".join(f"{v} at {k}" for k, v in sorted(r["solves"].items()))
        print(f"| {r['path']} | {r['cpu_s']:.2f} | {r['wall_s']:.2f} | {solves} | "
              f"{r['energy_J']:.4f} | {r['saving_pct']:.4f} | {split} |")
    for r in rows:
        if "end_to_end_wall_s" in r:  # resolve, the baseline at the takt and optimise
            print(f"end to end, {r['path']}: {r['end_to_end_cpu_s']:.2f} s CPU (with the "
                  f"workers'), {r['end_to_end_wall_s']:.2f} s wall (medians)")
    return {"program": "bench_program.program() (10 moves, 2 waits)", "grid": a.grid,
            "jerk": jerk is not None,
            "regeneration": a.regeneration, "takt_extra_s": a.takt_extra,
            "process_speed": a.process_speed, "air_budget": a.air_budget,
            "points": a.points, "resolve_cpu_s": c_res, "baseline_cpu_s": c_bl,
            "end_to_end_cpu_s": {r["path"]: c_res + c_bl + r["cpu_s"] for r in rows},
            "rows": rows}


def compare(a: argparse.Namespace) -> list[dict[str, Any]]:
    """Before/after on the shipped program scenarios (``joulepath program``'s own run)."""
    from joulepath.commands.program import run_program

    root = Path(__file__).resolve().parents[1] / "src/joulepath/scenarios/programs"
    out = []
    print(f"load average {os.getloadavg()[0]:.1f}; scenarios at grid {a.scenario_grid}, "
          f"process speed {a.process_speed}, air budget {a.air_budget}")
    print("| scenario | path | CPU [s] | wall [s] | baseline [J] | optimised [J] | "
          "saving [%] |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: |")
    variants = [(lb, sg, 1) for lb, sg in paths(a.search_grid)[0 if a.before else 1:]]
    if a.workers > 1:  # the default planner on forked workers (joulepath program --workers)
        variants.append((f"after, {a.workers} workers", a.search_grid, a.workers))
    for name in ("pick_place_program.yaml", "weld_cell_program.yaml"):
        for label, search, workers in variants:
            cpu, wall = [], []
            bl = plan = None
            for _ in range(a.repeats):
                with _Counter() as count:
                    c, w, (_, bl, plan) = _timed(lambda s=search, n=name, k=workers: run_program(
                        root / n, grid=a.scenario_grid,
                        options=Options(points=a.points, air_budget=max(a.air_budget, 1),
                                        air_shapes=a.air_budget > 0,
                                        process=a.process_speed, search_grid=s, workers=k)))
                cpu.append(c)
                wall.append(w)
            assert bl is not None and plan is not None
            row = {"scenario": name, "workers": workers,
                   **_plan_row(label, bl, plan, cpu, wall, count.counts)}
            out.append(row)
            print(f"| {name} | {label} | {row['cpu_s']:.2f} | {row['wall_s']:.2f} | "
                  f"{bl.energy:.4f} | {plan.energy:.4f} | {row['saving_pct']:.4f} |")
    return out


def compare_flags(repeats: int) -> None:
    """The earlier speed-ups (``STICKY_FALLBACK``, ``SHIFTED_SHAPE_FRONT``) off and on.

    On pick_place_program.yaml, grid 100, ``--air-budget 15 --process-speed free``
    (the table of docs/programs.md).
    """
    from joulepath.commands.program import run_program
    from joulepath.program import air_shape
    from joulepath.program import optimize as opt_mod

    scenario = (Path(__file__).resolve().parents[1] / "src/joulepath/scenarios/programs"
                / "pick_place_program.yaml")
    rows = []
    for label, on in (("before", False), ("after", True)):
        opt_mod.STICKY_FALLBACK = air_shape.STICKY_FALLBACK = on
        opt_mod.SHIFTED_SHAPE_FRONT = on
        cpu, wall, energy = [], [], []
        for _ in range(repeats):
            c0, w0 = time.process_time(), time.perf_counter()
            _, bl, plan = run_program(scenario, grid=100,
                                      options=Options(air_budget=15, process="free"))
            cpu.append(time.process_time() - c0)
            wall.append(time.perf_counter() - w0)
            energy.append(plan.energy)
        rows.append((label, statistics.median(cpu), statistics.median(wall), bl.energy,
                     energy[0], plan.saving_split))
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores, "
          f"{repeats} runs each, medians")
    print("| | CPU [s] | wall [s] | baseline [J] | optimised [J] | split (allocation / "
          "shapes / waits) [J] |")
    print("| --- | ---: | ---: | ---: | ---: | --- |")
    for label, c, w, e0, e, sp in rows:
        print(f"| {label} | {c:.1f} | {w:.1f} | {e0:.3f} | {e:.3f} | "
              + " / ".join(f"{v:.3f}" for v in sp.values()) + " |")


def profile(a: argparse.Namespace) -> None:
    """One end-to-end run of the 10-move cycle under cProfile (one worker, its defaults;
    with ``--jerk`` the robot's jerk limits)."""
    import cProfile
    import pstats

    robot = irb1600()
    model = Electrical(a.regeneration)
    jerk = robot.limits.jerk if a.jerk else None

    takt = baseline(resolve(program(), robot, n=a.grid), model,
                    jerk=jerk).cycle_time + a.takt_extra

    def run() -> ProgramPlan:  # as `joulepath program` runs it: one baseline at the takt
        res = resolve(program(), robot, n=a.grid)
        bl = baseline(res, model, cycle_time=takt, jerk=jerk)
        return optimise(bl, Options(points=a.points, air_budget=max(a.air_budget, 1),
                                    air_shapes=a.air_budget > 0, process=a.process_speed,
                                    search_grid=a.search_grid, workers=1))

    run()  # warm: imports, caches of the robot model
    prof = cProfile.Profile()
    c0, w0 = _cpu(), time.perf_counter()
    plan = prof.runcall(run)
    c, w = _cpu() - c0, time.perf_counter() - w0
    print(f"load average {os.getloadavg()[0]:.1f}; grid {a.grid}, end to end under cProfile: "
          f"{c:.2f} s CPU, {w:.2f} s wall, {plan.energy:.4f} J")
    prof.dump_stats(str(a.profile))
    st = pstats.Stats(prof)
    st.sort_stats("cumulative").print_stats(40)
    st.sort_stats("tottime").print_stats(25)


def main() -> None:
    """Run the benchmark."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grid", type=int, default=300)
    ap.add_argument("--regeneration", default="dc_bus")
    ap.add_argument("--takt-extra", type=float, default=1.5, help="takt − program [s]")
    ap.add_argument("--points", type=int, default=Options().points)
    ap.add_argument("--air-budget", type=int, default=20)
    ap.add_argument("--process-speed", default="programmed", choices=("programmed", "free"))
    ap.add_argument("--search-grid", type=int, default=Options().search_grid or 40)
    ap.add_argument("--repeats", type=int, default=3, help="runs of each path (medians)")
    ap.add_argument("--no-before", dest="before", action="store_false",
                    help="time only the fast path")
    ap.add_argument("--scenarios", action="store_true",
                    help="also compare the shipped scenarios/programs/*")
    ap.add_argument("--scenario-grid", type=int, default=100)
    ap.add_argument("--json", type=Path, default=RESULTS / "bench_program.json")
    ap.add_argument("--workers", type=int, default=2,
                    help="also the default planner on this many workers (its solves are counted "
             "in the caller only)")
    ap.add_argument("--shapes-before", action="store_true",
                    help="also the default planner with Nelder-Mead shapes on one worker "
                         "(the planner before majorised shapes and workers)")
    ap.add_argument("--jerk", action="store_true",
                    help="plan with the robot's jerk limits (the CLI's default; off here, "
                         "as the earlier rows were measured)")
    ap.add_argument("--end-to-end", action="store_true",
                    help="time resolve + baseline + optimise in every run")
    ap.add_argument("--compare", type=int, default=0,
                    help="instead: the earlier speed-ups off/on on pick_place_program.yaml, "
                         "this many runs each (docs/programs.md)")
    ap.add_argument("--profile", type=Path, default=None,
                    help="instead: one end-to-end run of the default planner (resolve, "
                         "baselines, optimise, --workers 1) under cProfile; the stats go to "
                         "this file, the top costs to the terminal")
    a = ap.parse_args()
    if a.profile is not None:
        profile(a)
        return
    if a.compare:
        compare_flags(a.compare)
        return
    result: dict[str, Any] = {"load_average": os.getloadavg()[0], "cores": os.cpu_count(),
                              "bench": bench_program(a)}
    if a.scenarios:
        result["scenarios"] = compare(a)
    a.json.parent.mkdir(parents=True, exist_ok=True)
    a.json.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {a.json}")


if __name__ == "__main__":
    main()
