"""The sampled joint jerk of whole programs' cycles (baseline and optimised).

For each program scenario: the baseline's and the optimised plan's whole cycle sampled at
the controller rate (:func:`joulepath.program.exports.cycle_trajectory`) and its joint
jerk as a controller sees it, (q̈_{i+1} − q̈_i) / max(Δt, Δt_c)
(:func:`joulepath.program.exports.cycle_jerk`: the cycle's short last interval counts as
one controller period, a closed cycle goes on into its start), against the robot's jerk
limits.
Prints, per joint, the max |jerk| / limit, the time and the segment where it is, the
energies and the planning CPU time.

Jerk is on by default for programs (each move planned with the robot's jerk limits).
Under the IRB 1600's estimates the pick-and-place's jerk-limited controller-like
baseline (11.55 s) is longer than its 7 s takt, which the planner refuses (exit 3; the
weld cell's 38.39 s fits its 40 s); ``--own-time`` plans
each program at its own cycle time instead (the ``takt:`` line dropped, in a temporary
copy next to the files it names). ``--jerk-off`` adds ``limits: {jerk: off}`` (the
planner before jerk rows).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/bench_program_jerk.py --own-time
    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/bench_program_jerk.py --jerk-off

``--baseline-only`` samples the baseline (the controller-like laws) alone, without the
optimisation (seconds instead of minutes).
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from joulepath.commands.program import program_baseline, run_program
from joulepath.program.exports import _pieces, controller_steps, cycle_jerk, cycle_trajectory

SCENARIOS = ("scenarios/programs/pick_place_program.yaml",
             "scenarios/programs/weld_cell_program.yaml")


def baseline_plan(plan: Any) -> Any:
    """A plan-shaped view of the baseline (its moves' laws, its waits), for sampling."""
    bl = plan.baseline
    return SimpleNamespace(
        baseline=bl,
        moves=[SimpleNamespace(move=m.move, time=m.time, solution=m.solution,
                               problem=m.problem) for m in bl.moves],
        waits=[SimpleNamespace(baseline=w, duration=w.duration) for w in bl.waits]
        + [SimpleNamespace(baseline=bl.idle, duration=bl.idle.duration)])


def variant(path: str, tmp: Path, own_time: bool, jerk_off: bool) -> Path:
    """A copy of the scenario ``path`` in ``tmp`` (with its sibling files) as asked."""
    src = Path(path)
    for f in src.parent.iterdir():
        if f.is_file():
            shutil.copy(f, tmp / f.name)
    # a shipped scenario may say `limits: {jerk: off}` (the pick-and-place: its takt does
    # not fit the jerk estimates): dropped here, so the default run is jerk on and
    # --jerk-off adds it back
    lines = [ln for ln in src.read_text().splitlines()
             if not ln.strip().startswith("limits: {jerk: off}")]
    if own_time:
        lines = [ln for ln in lines if not ln.strip().startswith("takt:")]
    if jerk_off:
        lines.append("limits: {jerk: off}")
    out = tmp / src.name
    out.write_text("\n".join(lines) + "\n")
    return out


def main(paths: tuple[str, ...], own_time: bool = False, jerk_off: bool = False,
         baseline_only: bool = False) -> None:
    for path in paths:
        with tempfile.TemporaryDirectory() as tmp:
            scenario = variant(path, Path(tmp), own_time, jerk_off)
            if baseline_only:
                report_baseline(path, scenario)
            else:
                report(path, scenario)


def report_baseline(path: str, scenario: Path) -> None:
    """Price ``scenario``'s baseline alone (no optimisation) and print its cycle's jerk."""
    _, bl = program_baseline(scenario)
    p = baseline_plan(SimpleNamespace(baseline=bl))
    traj = cycle_trajectory(p)
    cj = cycle_jerk(p, traj, np.asarray(bl.moves[0].move.robot.limits.jerk, dtype=float))
    print(f"{path}: baseline cycle {bl.cycle_time:.3f} s, energy {bl.energy:.2f} J, max "
          f"jerk utilisation {cj.max_utilisation:.3f} ({cj.joint}, t = {cj.t:.3f} s, "
          f"{cj.segment})")


def report(path: str, scenario: Path) -> None:
    """Plan ``scenario`` (a variant of ``path``) and print its cycles' jerk."""
    t0, c0 = time.perf_counter(), time.process_time()
    _, _, plan = run_program(scenario)
    robot = plan.moves[0].move.robot
    lim = np.asarray(robot.limits.jerk, dtype=float)
    planned = plan.moves[0].problem.jerk_max is not None
    print(f"\n{path} (planned in {time.perf_counter() - t0:.1f} s, CPU "
          f"{time.process_time() - c0:.1f} s; jerk {'on' if planned else 'off'}); "
          "jerk limits " + ", ".join(f"{x:.0f}" for x in lim) + " rad/s³")
    e0, e1 = plan.baseline.energy, plan.energy
    print(f"  energy: baseline {e0:.2f} J, optimised {e1:.2f} J, saving "
          f"{100 * (e0 - e1) / e0:.2f} % at {plan.cycle_time:.3f} s (baseline "
          f"{plan.baseline.cycle_time:.3f} s)")
    for label, p in (("baseline", baseline_plan(plan)), ("optimised", plan)):
        traj = cycle_trajectory(p)
        cj = cycle_jerk(p, traj, lim)
        print(f"  {label}: cycle {traj.t[-1]:.3f} s, max utilisation "
              f"{cj.max_utilisation:.3f} ({cj.joint}, t = {cj.t:.3f} s, {cj.segment})")
        # the same, leaving out the sample steps that straddle two segments
        starts = np.array([pc.t0 for pc in _pieces(p)])
        seg = np.searchsorted(starts, traj.t, side="right")
        inner = seg[:-1] == seg[1:]
        rate = np.abs(np.diff(traj.qdd, axis=0)) / controller_steps(traj.t)[:, None] / lim
        print("    inside segments only (no step across a segment boundary): max "
              + ", ".join(f"{x:.3f}" for x in np.max(rate[inner], axis=0)))
        print("    steps across a segment boundary: max "
              + ", ".join(f"{x:.3f}" for x in np.max(rate[~inner], axis=0)))
        for j, name in enumerate(robot.joint_names):
            print(f"    {name}: {cj.per_joint[j]:7.3f}  at t = {cj.t_per_joint[j]:.3f} s "
                  f"({cj.segment_per_joint[j]})")


if __name__ == "__main__":
    flags = {a for a in sys.argv[1:] if a.startswith("--")}
    args = tuple(a for a in sys.argv[1:] if not a.startswith("--"))
    main(args or SCENARIOS, own_time="--own-time" in flags, jerk_off="--jerk-off" in flags,
         baseline_only="--baseline-only" in flags)
