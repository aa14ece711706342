"""Shared fixtures: robots, paths and small URDF arms written for the tests."""

from __future__ import annotations

import dataclasses
import functools
import os
import resource
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from helpers import THESIS_CENTER, THESIS_START, TILTED_DOWN, arm_urdf
from joulepath.joint_path import JointPath
from joulepath.path import Circle, ConstantOrientation
from joulepath.robot import Robot
from joulepath.robots import irb1600
from joulepath.run import RunResult, example_result
from joulepath.timelaw import Problem


@pytest.fixture(scope="session")
def irb6() -> Robot:
    return irb1600()


@pytest.fixture(scope="session")
def robot(irb6: Robot) -> Robot:
    """The IRB 1600 of the program tests (a module's own ``robot`` fixture overrides it)."""
    return irb6


@pytest.fixture(scope="session")
def irb6_tool(irb6: Robot) -> Robot:
    """The IRB 1600 with the thesis circle's 100 mm tool along the flange's z axis."""
    tool = np.eye(4)
    tool[2, 3] = 0.1
    return irb6.with_tool(tool)


@pytest.fixture(scope="session")
def irb3() -> Robot:
    return irb1600(simplified=True)


@pytest.fixture(scope="session")
def thesis_circle() -> Circle:
    return Circle(center=THESIS_CENTER, radius=0.15, start=THESIS_START)


@pytest.fixture(scope="session")
def jerk_circle(irb3: Robot, thesis_joint_path: Callable[[int], JointPath]) -> Problem:
    """The thesis circle on the 3-DOF IRB 1600 at N = 40, cyclic, δ = 0.01 m/s, with the
    robot's jerk estimates (the jerk tests' small problem; immutable, shared)."""
    return Problem.from_path(irb3, thesis_joint_path(40), boundary="cyclic",
                             min_speed=0.01, jerk_max=irb3.limits.jerk)


@pytest.fixture(scope="session")
def tilted_circle() -> Circle:
    return Circle(center=THESIS_CENTER, radius=0.15, start=THESIS_START,
                  orientation=ConstantOrientation(TILTED_DOWN))


@pytest.fixture(scope="session")
def thesis_joint_path(irb3: Robot, thesis_circle: Circle) -> Callable[[int], JointPath]:
    """The thesis circle on the 3-DOF IRB 1600 with n grid points, built once per n.

    The joint paths are shared by every test of the session: do not modify them.
    """
    @functools.cache
    def build(n: int) -> JointPath:
        return JointPath.from_cartesian(irb3, thesis_circle, n)

    return build


@pytest.fixture(scope="session")
def tilted_joint_path(irb6: Robot, tilted_circle: Circle) -> Callable[[int], JointPath]:
    """The tilted-tool thesis circle on the 6-DOF IRB 1600 with n grid points, built once per n."""
    @functools.cache
    def build(n: int) -> JointPath:
        return JointPath.from_cartesian(irb6, tilted_circle, n)

    return build


@pytest.fixture(scope="session")
def example_run() -> RunResult:
    """``example_result(n=100)``, shared read-only (tests that modify it build their own)."""
    return example_result(n=100)


@pytest.fixture()
def example_run_copy(example_run: RunResult) -> RunResult:
    """A copy of :func:`example_run` whose fields a test may set or replace (scenario,
    methods, certificate, pareto, extra are its own containers; the solutions, robot and
    problem inside are still shared: read them, do not modify them). Saves re-solving
    ``example_result(n=100)`` (every method on the thesis circle) per test."""
    import copy

    return dataclasses.replace(copy.copy(example_run), scenario=dict(example_run.scenario),
                               methods=dict(example_run.methods),
                               extra=dict(example_run.extra))


@pytest.fixture()
def write_urdf(tmp_path: Path):
    def _write(text: str, name: str = "arm.urdf") -> Path:
        p = tmp_path / name
        p.write_text(text)
        return p

    return _write


@pytest.fixture()
def urdf_arm(write_urdf) -> Robot:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Robot.from_urdf(write_urdf(arm_urdf()), tcp_frame="tool0")


# ------------------------------------------------------------------ test-time measurement
# JOULEPATH_CPU_TIMES=FILE appends one line per test (node id, CPU seconds of setup + call +
# teardown in this process and its waited-for children, wall seconds, then the two columns
# below) to FILE: on a machine shared with
# other jobs the wall-clock durations of --durations grow with the load, the CPU seconds
# barely do. Used to find the heavy tests (tests/HEAVY below); off by default.
_CPU_TIMES = os.environ.get("JOULEPATH_CPU_TIMES")


def _cpu_seconds() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


# Two more columns: the CPU seconds spent inside the report's PNG plots (write_plots) and
# the trajectory exports (write_exports, with their re-check) during the test.
_INSIDE = {"write_plots": 0.0, "write_exports": 0.0}


def pytest_configure(config: pytest.Config) -> None:
    if not _CPU_TIMES:
        return
    import joulepath.report as rep

    def timing(name: str, f: Callable[..., object]) -> Callable[..., object]:
        @functools.wraps(f)
        def timed(*args: object, **kwargs: object) -> object:
            t = time.process_time()
            try:
                return f(*args, **kwargs)
            finally:
                _INSIDE[name] += time.process_time() - t
        return timed

    for name in _INSIDE:
        setattr(rep, name, timing(name, getattr(rep, name)))


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None):
    if not _CPU_TIMES:
        yield
        return
    start, wall = _cpu_seconds(), time.perf_counter()
    _INSIDE.update(dict.fromkeys(_INSIDE, 0.0))
    yield
    with open(_CPU_TIMES, "a", encoding="utf-8") as f:
        f.write(f"{item.nodeid}\t{_cpu_seconds() - start:.3f}\t"
                f"{time.perf_counter() - wall:.3f}\t{_INSIDE['write_plots']:.3f}\t"
                f"{_INSIDE['write_exports']:.3f}\n")


@pytest.hookimpl(hookwrapper=True)
def pytest_fixture_setup(fixturedef: pytest.FixtureDef[object], request: pytest.FixtureRequest):
    # With JOULEPATH_CPU_TIMES, module and session fixtures costing over 0.2 CPU s also go to
    # FILE.fixtures (fixture, scope, CPU s, worker): a fixture two xdist workers both build
    # shows up twice, once per worker.
    if not _CPU_TIMES or fixturedef.scope == "function":
        yield
        return
    start = _cpu_seconds()
    yield
    cpu = _cpu_seconds() - start
    if cpu > 0.2:
        worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
        with open(_CPU_TIMES + ".fixtures", "a", encoding="utf-8") as f:
            f.write(f"{fixturedef.baseid}::{fixturedef.argname}\t{fixturedef.scope}\t"
                    f"{cpu:.3f}\t{worker}\n")


# ------------------------------------------------------------------ extras and core install
# Tests that need an extra carry an explicit marker (needs_place, needs_tune; pyproject.toml
# declares them); make test-lowest's core run, on an install without the extras, deselects
# them with -m. Nothing is skipped because an import fails: a core test that needs an extra
# without its marker fails there. core_install tests assert that the extras are absent:
# they are deselected (listed as such) unless the -m expression names core_install.
def _deselect_core_install(config: pytest.Config, items: list[pytest.Item]) -> None:
    if "core_install" in (config.getoption("markexpr", "") or ""):
        return
    drop = [i for i in items if i.get_closest_marker("core_install")]
    if drop:
        config.hook.pytest_deselected(items=drop)
        items[:] = [i for i in items if not i.get_closest_marker("core_install")]


# ------------------------------------------------------------ heaviest tests start first
# CPU seconds (JOULEPATH_CPU_TIMES, 2026-12-24) of the tests that dominate `make test` and
# `make test-slow`; only their order matters. With `--dist worksteal` xdist hands worker k
# the k-th contiguous share of the collection and lets an idle worker steal the tail of a
# busy one; so the heavy tests are dealt out greedily (longest first, to the least loaded
# worker) and put at the head of each worker's share: no worker is left with a 15 s test
# at the end while the other idles. A test whose cost is a module fixture it shares with
# others (test_identification's, test_report's) stays out: split over two workers, both
# would build it.
HEAVY: dict[str, float] = {
    "tests/test_placement.py::test_dask_local_cluster_gives_the_serial_results": 7.7,
    "tests/test_fuzz.py::test_random_scenarios_keep_the_contract": 28.0,
    "tests/test_scenarios.py::test_shipped_scenario_runs[irb1600_circle_6dof]": 25.3,
    "tests/test_scenarios.py::test_shipped_scenario_runs[irb1600_circle]": 20.5,
    "tests/test_placement.py::test_cli_place_two_processes_match_serial": 17.5,
    "tests/test_placement.py::test_search_finds_the_brute_force_optimum": 11.8,
    "tests/test_scenarios.py::test_demo_scenario_runs_on_a_coarser_grid[irb1600_circle_6dof]":
        5.1,
    "tests/test_scenarios.py::test_demo_scenario_runs_on_a_coarser_grid[irb1600_circle]": 5.5,
    "tests/test_redundant.py::test_seven_dof_arm_plans_with_every_method_verified[circle]": 10.3,
    "tests/test_scenarios.py::test_shipped_scenario_runs[irb1600_circle_placement]": 9.6,
    "tests/test_placement.py::test_resume_after_stopping_half_way_gives_the_same_table": 8.5,
    "tests/test_certificate.py::test_a_subgrid_too_coarse_for_the_nlp_is_refined_and_said": 8.6,
    "tests/test_scenarios.py::test_shipped_scenario_runs[weld_seam]": 8.5,
    "tests/test_placement.py::test_a_variable_fixed_at_a_value_holds_in_the_best_placement": 3.0,
    "tests/test_elastic.py::test_elastic_plant_converges_to_the_rigid_one_all_the_way_up": 6.5,
    "tests/test_cli.py::test_pareto_prints_the_front_up_to_the_operating_point": 6.5,
    "tests/test_bad_inputs.py::test_tune_says_when_the_margin_was_missed": 6.2,
    "tests/test_pareto_fast.py::test_front_points_are_the_independent_optima": 6.1,
    "tests/test_placement.py::test_every_infeasible_placement_has_a_reason_and_keep_out_holds":
        9.3,
    "tests/test_scenarios.py::test_shipped_scenario_runs[glue_bead]": 85.5,  # slow: jerk on
    "tests/test_scenarios.py::test_shipped_scenario_runs[pick_place_arc]": 35.2,  # slow
    "tests/test_scenarios.py::test_shipped_scenario_runs_without_jerk[pick_place_arc]": 3.6,
    "tests/test_cli.py::test_simulate_takes_the_gains_tune_writes": 5.5,
    "tests/test_placement.py::test_a_torn_last_row_is_recomputed_never_trusted": 4.1,
    # measured 2026-12-24 20:30-20:45 UTC (load ~6), not listed before:
    "tests/test_cli.py::test_cycle_time_max_says_which_times_are_compared": 5.5,
    "tests/test_elastic.py::test_stiff_springs_with_servo_converge_to_the_rigid_plant_with_servo":
        5.2,
    "tests/test_placement.py::test_six_dof_search_finds_the_gravity_work_optimum": 4.6,
    "tests/test_cli.py::test_failed_pareto_front_is_a_warning": 4.2,
    "tests/test_energy_optimal.py::test_fourier_drifts_slow_without_time_bound": 4.2,
    "tests/test_program_outputs.py::test_speeddata_module_of_a_rapid_program_keeps_a_programmed_movel":
        3.8,
    "tests/test_fast_solver.py::test_interior_rows_bind_and_both_back_ends_solve_the_same_problem":
        3.7,
    "tests/test_energy_optimal.py::test_torque_limit_too_low_is_infeasible": 4.6,
    "tests/test_fast_solver.py::test_torque_below_gravity_is_infeasible_with_the_place": 4.5,
    "tests/test_cli.py::test_report_has_the_closed_loop_section": 4.3,
    "tests/test_export.py::test_ros_yaml_is_a_joint_trajectory": 4.0,
    "tests/test_registry.py::test_toy_model_and_method_run_through_the_cli": 4.0,
}


# Tests that share an expensive module fixture go to the same worker (else both build it):
# a test whose cost is mostly such a fixture stays out of HEAVY, its module's order kept.
TOGETHER: list[tuple[str, ...]] = [(
    "tests/test_placement.py::test_dask_local_cluster_gives_the_serial_results",
    "tests/test_placement.py::test_resume_after_stopping_half_way_gives_the_same_table",
    "tests/test_placement.py::test_a_torn_last_row_is_recomputed_never_trusted")]


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    _deselect_core_install(config, items)
    workers = int(getattr(config, "workerinput", {}).get("workercount", 1))
    heavy = [i for i in items if i.nodeid in HEAVY]
    if workers < 2 or not heavy:
        return
    light = [i for i in items if i.nodeid not in HEAVY]
    group = {n: g[0] for g in TOGETHER for n in g}
    units: dict[str, list[pytest.Item]] = {}
    for item in heavy:
        units.setdefault(group.get(item.nodeid, item.nodeid), []).append(item)
    share = [0.0] * workers
    dealt: list[list[pytest.Item]] = [[] for _ in range(workers)]
    for unit in sorted(units.values(), key=lambda u: -sum(HEAVY[i.nodeid] for i in u)):
        k = share.index(min(share))  # longest first, to the least loaded worker
        dealt[k] += unit
        share[k] += sum(HEAVY[i.nodeid] for i in unit)
    # worksteal's first deal: worker k gets len // (workers - k) of what is left.
    out: list[pytest.Item] = []
    left = len(items)
    for k in range(workers):
        size = left // (workers - k)
        take = max(size - len(dealt[k]), 0)
        out += dealt[k] + light[:take]
        light = light[take:]
        left -= size
    items[:] = out + light
