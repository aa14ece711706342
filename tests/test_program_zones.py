"""Zones and payloads over the whole cycle: GripLoad in the per-sample RAPID module.

Oracles: the project's own RAPID reader reading back what the writer wrote (the clock of
the read-back steps, \\T and WaitTime added up, against the cycle's segment times added
up here), and the program's own ``Load`` steps (masses, centres of mass).
"""

from __future__ import annotations

import numpy as np
import pytest

from joulepath.energy import Electrical
from joulepath.path import TOOL_DOWN
from joulepath.program.allocate import Front
from joulepath.program.baseline import Baseline, baseline
from joulepath.program.exports import absj_module_text, cycle_trajectory
from joulepath.program.model import (
    Air,
    JointTarget,
    Load,
    PoseTarget,
    Process,
    Program,
    Source,
    Wait,
)
from joulepath.program.optimize import MovePlan, ProgramPlan, WaitPlan
from joulepath.program.rapid import parse_rapid
from joulepath.program.resolve import ResolvedMove, ResolvedWait, resolve
from joulepath.robot.robot import Payload
from joulepath.robots import irb1600

Q0 = np.radians([0.0, 0.0, 0.0, 0.0, 30.0, 0.0])
ABOVE = np.array([0.65, -0.25, 0.45])
DOWN = np.array([0.65, -0.25, 0.33])


def _src(line: int) -> Source:
    return Source("cell.mod", line, 5)


@pytest.fixture(scope="module")
def robot():
    return irb1600()


def _controller_plan(bl: Baseline, idle: float = 0.0) -> ProgramPlan:
    """The baseline's own laws as a plan (what the exports write)."""
    import dataclasses

    return ProgramPlan(bl, [MovePlan(mb, mb.problem, mb.solution,
                                     Front(np.array([mb.time]), np.array([mb.energy])))
                            for mb in bl.moves],
                       [WaitPlan(w, w.duration, False, w.energy)
                        for w in [*bl.waits, dataclasses.replace(bl.idle, duration=idle)]])


GRIPPED = Payload(2.0, np.array([0.0, 0.0, 0.16]), np.diag([1e-3, 2e-3, 3e-3]))


def _pick_program() -> Program:
    """Down, grip (a load before a wait), up, let go (a load between two moves), home."""
    return Program("pick", (
        Air(PoseTarget(ABOVE, TOOL_DOWN, name="pAbove"), _src(1), speed=1.5),
        Process(None, PoseTarget(DOWN, TOOL_DOWN, name="pPick"), 0.2, _src(2)),
        Load(GRIPPED, _src(3)),
        Wait(0.3, _src(4)),
        Process(None, PoseTarget(ABOVE, TOOL_DOWN, name="pUp"), 0.3, _src(5)),
        Wait(0.2, _src(6)),
        Load(Payload(0.0), _src(7)),
        Wait(0.1, _src(8)),
        Process(None, PoseTarget(DOWN, TOOL_DOWN, name="pDown"), 0.25, _src(9)),
        Load(GRIPPED, _src(10)),
        Air(JointTarget(Q0), _src(11), speed=1.5),
        Load(Payload(0.0), _src(12)),
    ), start=Q0)


def test_the_per_sample_module_carries_the_programs_gripload_history(robot) -> None:
    bl = baseline(resolve(_pick_program(), robot, n=30), Electrical("regen"))
    plan = _controller_plan(bl, idle=0.25)
    # the oracle: each Load's time is the sum of the segments before it
    expected, now = [], 0.0
    for item in bl.resolved.items:
        if isinstance(item, ResolvedMove):
            now += next(mp.time for mp in plan.moves if mp.move is item)
        elif isinstance(item, ResolvedWait):
            now += item.step.duration
        elif isinstance(item.step, Load):
            expected.append((now, item.step.payload))
    assert [p.mass for _, p in expected] == [2.0, 0.0, 2.0, 0.0]
    traj = cycle_trajectory(plan)
    dt = float(traj.t[1] - traj.t[0])
    back = parse_rapid(absj_module_text(traj, plan, module="AbsJ"), "absj.mod")
    clock = 0.0
    seen: list[tuple[float, Payload]] = []
    after: list[float] = []
    for st in back.steps:
        if isinstance(st, Load):
            seen.append((clock, st.payload))
        elif isinstance(st, Wait) or (isinstance(st, Air) and st.duration is not None):
            clock += float(st.duration or 0.0)
            after.extend(clock for _ in range(len(seen) - len(after)))
    assert clock == pytest.approx(plan.cycle_time, abs=1e-8)
    assert len(seen) == len(expected)
    for k, ((t_w, p_w), (t_c, p_c)) in enumerate(zip(seen, expected, strict=True)):
        assert p_w.mass == pytest.approx(p_c.mass, abs=1e-3)  # load0 weighs 1 g
        if p_c.mass > 0:
            np.testing.assert_allclose(p_w.com, p_c.com, atol=1e-9)
            np.testing.assert_allclose(p_w.inertia, p_c.inertia, atol=1e-9)
        # written at the last sample (or the cut of a standstill) at or before the
        # change, so the first sample after it carries the new load
        assert t_c - dt - 1e-8 <= t_w <= t_c + 1e-8
        if k < len(after):
            assert after[k] > t_c - 1e-8
