"""The speeddata form keeps the takt where a move is planned faster than the controller.

The controller ramps a process move at 1 m/s² (the industrial law's default ramp
acceleration): a 150 mm line with a 0.5 m/s band takes at least the triangle
2 √(L / A) = 0.7746 s under it (0.5 m/s would need 2 × 125 mm of ramps), while a plan
whose law accelerates at 5 m/s² runs it in 0.6 s. Oracle: that closed form, and the
cycle's own arithmetic (the other move takes the 0.1746 s back).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from joulepath.energy import Electrical
from joulepath.program.allocate import Front
from joulepath.program.baseline import baseline
from joulepath.program.model import PoseTarget, Process, Program, Source, SpeedBand
from joulepath.program.optimize import MovePlan, ProgramPlan, WaitPlan
from joulepath.program.resolve import resolve
from joulepath.program.speeddata import speeddata_plan
from joulepath.robots import irb1600
from joulepath.timelaw.methods import industrial
from joulepath.timelaw.problem import CycleTime


def test_a_move_planned_faster_than_the_controller_runs_is_paid_back_by_the_others() -> None:
    robot = irb1600()
    q0 = np.radians([0.0, 10.0, 20.0, 0.0, 60.0, 0.0])
    pose = robot.fk(q0)
    p0, rot = pose[:3, 3], pose[:3, :3]
    up = PoseTarget(p0 + np.array([0.0, 0.0, 0.15]), rot, name="pUp")
    over = PoseTarget(p0 + np.array([0.0, 0.3, 0.15]), rot, name="pOver")
    prog = Program("sd", (
        Process(None, up, 0.3, Source("m", 1), band=SpeedBand(0.05, 0.5)),
        Process(None, over, 0.1, Source("m", 2)),
        Process(None, PoseTarget(p0, rot, name="pBack"), 0.5, Source("m", 3)),
    ), start=q0)
    bl = baseline(resolve(prog, robot, n=30), Electrical())
    fast_t = 0.6
    lift, cross, back = bl.moves
    times = [fast_t, cross.time + (lift.time - fast_t), back.time]
    plans = []
    for mb, t, acc in zip(bl.moves, times, (5.0, None, None), strict=True):
        sol = industrial.solve(mb.problem.with_(cycle_time=CycleTime.fixed(t)),
                               acceleration=acc)
        assert sol.ok
        plans.append(MovePlan(mb, mb.problem, sol, Front(np.array([t]), np.array([1.0]))))
    plan = ProgramPlan(bl, plans, [WaitPlan(w, w.duration, False, w.energy)
                                   for w in [*bl.waits, bl.idle]])
    assert plan.cycle_time == pytest.approx(bl.cycle_time, rel=1e-9)

    sp = speeddata_plan(plan)
    triangle = 2.0 * math.sqrt(0.15 / 1.0)
    m_lift, m_cross, m_back = sp.moves
    assert not m_lift.on_time
    assert m_lift.time == pytest.approx(triangle, rel=1e-3)
    # the takt holds: the slow line pays the lift's extra time back
    assert sp.cycle_time == pytest.approx(plan.cycle_time, abs=1e-6)
    assert sp.idle_time == pytest.approx(0.0, abs=1e-4)  # speeds rounded up: µs early
    late = m_lift.time - fast_t
    assert m_cross.on_time and m_back.on_time
    # both on-time moves give back in proportion to their slack over their fastest law
    s_cross = times[1] - m_cross.fastest
    s_back = times[2] - m_back.fastest
    assert m_cross.time == pytest.approx(times[1] - late * s_cross / (s_cross + s_back),
                                         abs=1e-4)
    assert m_back.time == pytest.approx(times[2] - late * s_back / (s_back + s_cross),
                                        abs=1e-4)
    assert m_cross.time >= m_cross.fastest - 1e-9
    # on two workers (each move's speed in its own process, the re-aimed ones too) the
    # same module to the bit
    two = speeddata_plan(plan, workers=2)
    assert [(m.v_tcp, m.time, m.energy, m.on_time, m.target, m.fastest) for m in two.moves] \
        == [(m.v_tcp, m.time, m.energy, m.on_time, m.target, m.fastest) for m in sp.moves]
    assert all(a.plan is b.plan for a, b in zip(two.moves, sp.moves, strict=True))
    assert (two.cycle_time, two.energy) == (sp.cycle_time, sp.energy)


@pytest.mark.parametrize(("a", "b", "c", "target"), [
    (0.3, 1.0, 0.0, 1.5),     # T = a + b/k: the air parts' time ∝ 1/k, the rest fixed
    (0.1, 1.0, 0.2, 2.0),     # + c/k²: ramps
    (0.5, 2.0, 0.0, 50.0),    # the root near the bracket's low end
    (1.0, 0.5, 0.0, 1.2),     # ... and near its high end
])
def test_the_override_root_meets_the_target_from_the_on_time_side(a, b, c, target) -> None:
    """The fly-by form's override k: the least k whose law takes at most the target.

    Oracle: the closed-form root of a + b/k + c/k² = target (the positive root in
    u = 1/k of c u² + b u + a − target = 0); the returned law is on time and within the
    bisection's 1e-7 of the root, in fewer laws than the bisection's 28.
    """
    from types import SimpleNamespace

    from joulepath.program.speeddata import _root

    runs = []

    def law(k: float):
        runs.append(k)
        return SimpleNamespace(cycle_time=a + b / k + c / k**2)

    u = (-b + math.sqrt(b * b - 4 * c * (a - target))) / (2 * c) if c else (target - a) / b
    exact = 1.0 / u
    k, sol = _root(law, 1e-3, 4.0, target)
    assert sol.cycle_time <= target
    assert k >= exact * (1 - 1e-12)
    assert k == pytest.approx(exact, rel=1e-7)
    assert sol.cycle_time == pytest.approx(a + b / k + c / k**2, rel=1e-15)
    assert len(runs) < 28
