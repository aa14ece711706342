"""Every move of a planned cycle starts on a controller tick (program.ticks).

The oracle: each move's own samples, :func:`joulepath.trajectory.sample_trajectory` of
its law from its own start (what its solve's re-check sampled), against the samples of
the whole cycle on its one uniform grid (:func:`joulepath.program.exports.cycle_trajectory`,
another code path: the profile's state at the cycle's times, the path's interpolant and
RNEA). Laid on ticks they are the same samples; as planned they are not (the test shows
both). No solve: the controller's own jerk-limited laws as the plan (< 1 s).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from helpers import CELL_ABOVE, CELL_DOWN, CELL_Q0, cell_source, controller_plan
from joulepath.energy import Electrical
from joulepath.path import TOOL_DOWN
from joulepath.program.baseline import baseline
from joulepath.program.exports import _pieces, cycle_jerk, cycle_trajectory
from joulepath.program.model import Air, JointTarget, PoseTarget, Process, Program, Wait
from joulepath.program.optimize import ProgramPlan
from joulepath.program.resolve import resolve
from joulepath.program.ticks import on_ticks, starts_on_ticks, tick_reserve
from joulepath.robots.irb1600 import irb1600
from joulepath.trajectory import sample_trajectory


def _plan(idle: float) -> ProgramPlan:
    """MoveJ above, a 0.2 s wait, MoveL down, MoveAbsJ home (a settle before it), jerk on."""
    robot = irb1600()
    steps = (
        Air(PoseTarget(CELL_ABOVE, TOOL_DOWN, name="pAbove"), cell_source(1), speed=1.5),
        Wait(0.2, cell_source(2)),
        Process(None, PoseTarget(CELL_DOWN, TOOL_DOWN, name="pPick"), 0.2, cell_source(3)),
        Air(JointTarget(CELL_Q0), cell_source(4), speed=1.5),
    )
    prog = Program("ticks", steps, start=CELL_Q0)
    bl = baseline(resolve(prog, robot, n=100), Electrical("regen"),
                  jerk=np.asarray(robot.limits.jerk, dtype=float))
    return controller_plan(bl, idle)


def _phases(plan: ProgramPlan, dt: float) -> list[float]:
    """Each move's start on the cycle's clock, in periods past the last tick."""
    return [float((pc.t0 / dt) % 1.0) for pc in _pieces(plan) if pc.move is not None]


def _cycle_vs_own(plan: ProgramPlan, dt: float) -> list[float]:
    """Per move: max |q̈_cycle − q̈_own| over its samples on the cycle's grid [rad/s²].

    q̈_own: the move's law sampled from its own start every dt; the cycle's sample at
    local time τ is compared with the own sample at the nearest multiple of dt.
    """
    traj = cycle_trajectory(plan, dt)
    out = []
    for pc in _pieces(plan):
        if pc.move is None:
            continue
        mp = pc.move
        assert mp.solution.profile is not None
        own = sample_trajectory(mp.problem.dynamics, mp.solution.profile, dt)
        sel = (traj.t >= pc.t0 - 1e-9 * dt) & (traj.t < pc.t1 - 1e-9 * dt)
        local = traj.t[sel] - pc.t0
        k = np.rint(local / dt).astype(int)
        k = np.clip(k, 0, own.t.shape[0] - 1)
        out.append(float(np.max(np.abs(traj.qdd[sel] - own.qdd[k]))))
    return out


@pytest.mark.parametrize("idle", [0.05, None])
def test_every_move_starts_on_a_tick_and_is_sampled_where_its_recheck_was(
        idle: float | None) -> None:
    """``None``: the idle is the reserve :func:`tick_reserve` keeps (the waits as written)."""
    plan = _plan(0.0)
    dt = plan.moves[0].move.robot.sample_time
    if idle is None:
        idle = tick_reserve(plan.baseline.resolved.items, dt)
        assert idle == pytest.approx(2 * dt)  # the wait and the settle before home
    plan = _plan(idle)
    dt = plan.moves[0].move.robot.sample_time
    # as the controller's laws lay them end to end, the moves start between ticks ...
    assert max(min(p, 1 - p) for p in _phases(plan, dt)[1:]) > 0.01
    assert not all(starts_on_ticks(plan))
    far = _cycle_vs_own(plan, dt)
    aligned = on_ticks(plan)
    assert aligned is not plan
    # ... and on ticks every move starts on one, the cycle as long as before
    assert all(starts_on_ticks(aligned))
    assert all(min(p, 1 - p) < 1e-6 for p in _phases(aligned, dt))
    assert aligned.cycle_time == pytest.approx(plan.cycle_time, rel=1e-12, abs=1e-12)
    # the moves are the same laws; only the standstills moved, each by under a period,
    # none below its written duration
    assert [m.solution for m in aligned.moves] == [m.solution for m in plan.moves]
    for w0, w1 in zip(plan.waits[:-1], aligned.waits[:-1], strict=True):
        assert w1.duration >= w1.baseline.duration - 1e-12
        assert abs(w1.duration - w0.duration) < dt
        assert w1.energy == pytest.approx(w1.baseline.hold_power * w1.duration, rel=1e-12)
    # the oracle: on ticks the cycle samples each move at its own samples
    near = _cycle_vs_own(aligned, dt)
    scale = max(float(np.max(np.abs(sample_trajectory(m.problem.dynamics, m.solution.profile,
                                                      dt).qdd)))
                for m in plan.moves if m.solution.profile is not None)
    assert max(near) <= 1e-9 * scale
    assert max(far) > 1e-3 * scale  # a real difference before
    lim = np.asarray(plan.moves[0].move.robot.limits.jerk, dtype=float)
    assert cycle_jerk(aligned, cycle_trajectory(aligned, dt), lim).within()


def test_without_room_after_the_last_move_the_plan_stays_as_it_is() -> None:
    # the waits as written and no idle: the last move's start cannot move forward
    plan = _plan(0.0)
    assert not all(starts_on_ticks(plan))
    assert on_ticks(plan) is plan


def test_a_braked_idle_gives_up_its_brakes_before_the_ticks() -> None:
    """The idle is slack: laying the moves on ticks may take it below the brake delay
    (it then holds without brakes), never below 0; the cycle stays as long."""
    plan = _plan(0.0)
    still = plan.baseline.standstill
    dt = plan.moves[0].move.robot.sample_time
    idle = plan.waits[-1]
    d = still.brake_delay + 0.1 * dt
    braked = dataclasses.replace(idle, duration=d, brakes=True, energy=still.energy(
        d, idle.baseline.hold_power, idle.baseline.braked_power, True))
    plan = dataclasses.replace(plan, waits=[*plan.waits[:-1], braked])
    aligned = on_ticks(plan)
    assert all(starts_on_ticks(aligned))
    assert aligned.cycle_time == pytest.approx(plan.cycle_time, rel=1e-12)
    end = aligned.waits[-1]
    assert 0.0 <= end.duration < d
    assert end.brakes == (end.duration > still.brake_delay)
    assert end.energy == pytest.approx(still.energy(end.duration, end.baseline.hold_power,
                                                    end.baseline.braked_power, end.brakes))

