"""Controller-rate sampling: distinct timestamps, and the sampled energy next to the plan.

Oracles: the CSV read back (power columns integrated independently), a 0.1 ms sampling
of the same time law (converged quadrature) and exact arithmetic on the timestamps.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from joulepath.energy import trajectory_energy
from joulepath.errors import ResourceLimit
from joulepath.profile import Profile
from joulepath.report.export import read_csv, write_exports
from joulepath.run import RunResult
from joulepath.summary import build_summary
from joulepath.timelaw.verify import verify
from joulepath.trajectory import MAX_SAMPLES, MERGE_FRACTION, sample_trajectory


@pytest.fixture(scope="module")
def result(example_run: RunResult) -> RunResult:
    return example_run


@pytest.mark.parametrize("excess", [0.0, 1e-13, 1e-11, 1e-9, 0.3])
def test_timestamps_strictly_increase_as_written(result: RunResult, excess: float) -> None:
    """A cycle time a hair above a multiple of dt must not give two rows that print alike."""
    dyn = result.problem.dynamics
    dt = result.robot.sample_time
    base = Profile(result.problem.s, np.full(dyn.n, 0.05**2))
    target = 300 * dt + excess * dt
    profile = Profile(base.s, base.b * (base.cycle_time / target) ** 2)
    traj = sample_trajectory(dyn, profile)
    assert traj.t[-1] == pytest.approx(profile.cycle_time, rel=0, abs=1e-12)
    printed = np.array([float(f"{x:.12g}") for x in traj.t])
    assert np.all(np.diff(printed) > 0)
    steps = np.diff(traj.t)
    assert np.all(np.abs(steps[:-1] - dt) <= 1e-9 * dt)
    assert steps[-1] > MERGE_FRACTION * dt * 0.999 and steps[-1] <= dt * (1 + 1e-6)


def test_summary_reports_sampled_energy_next_to_the_plan(result: RunResult,
                                                        tmp_path: Path) -> None:
    summary = build_summary(result, "test")
    files = write_exports(result, tmp_path)
    assert result.problem.energy_model.name == "absolute"
    for name, run in result.methods.items():
        if run.trajectory is None:
            continue
        entry = summary["methods"][name]
        table = read_csv(files[f"{name}.csv"])
        t = table["t"]
        power = np.sum(np.abs(table["tau"] * table["qd"]), axis=1)  # |τ_j q̇_j| summed
        from_csv = float(np.sum(0.5 * np.diff(t) * (power[1:] + power[:-1])))
        assert entry["sampled_energy_J"] == pytest.approx(from_csv, rel=1e-6)
        plan = run.solution.energy
        assert entry["sampled_vs_plan_pct"] == pytest.approx(100 * (from_csv - plan) / plan,
                                                             abs=1e-4)
        # The plan is the better figure: a fine sampling of the same law converges to it.
        assert run.solution.profile is not None
        fine = sample_trajectory(result.problem.dynamics, run.solution.profile, 1e-4)
        e_fine = trajectory_energy(fine, result.problem.energy_model, result.robot).total
        assert e_fine == pytest.approx(plan, rel=1e-3)
        head = files[f"{name}.ros"].read_text().split("header:")[0]
        assert "planned" in head and "ms samples" in head  # both figures in the export


def test_a_profile_too_slow_to_sample_is_refused_not_allocated(result: RunResult) -> None:
    """A near-standstill time law (what a solver creeping to ṡ = 0 leaves) is refused by
    the sampler with the cycle time named, and verify() fails it instead of raising."""
    dyn = result.problem.dynamics
    dt = result.robot.sample_time
    base = Profile(result.problem.s, np.full(dyn.n, 1.0))
    # constant speed: T = L / v exactly, so the sample count is known in closed form
    length = float(result.problem.s[-1] - result.problem.s[0])
    target = 1.5 * MAX_SAMPLES * dt
    slow = Profile(base.s, np.full(dyn.n, (length / target) ** 2))
    assert slow.cycle_time == pytest.approx(target, rel=1e-12)
    with pytest.raises(ResourceLimit, match="trajectory samples") as err:
        sample_trajectory(dyn, slow)
    assert f"{target:.6g} s" in str(err.value)
    check = verify(result.problem, slow)
    assert not check.passed and "not verified at the controller rate" in check.violations[0]
    # far under the cap (a 0.1 % fraction keeps the test fast) it samples as usual
    ok = Profile(base.s, np.full(dyn.n, (length / (0.001 * MAX_SAMPLES * dt)) ** 2))
    assert sample_trajectory(dyn, ok).t.shape[0] == pytest.approx(0.001 * MAX_SAMPLES, abs=2)
