"""Zones and payloads over the whole cycle: GripLoad in the per-sample RAPID module.

Oracles: the project's own RAPID reader reading back what the writer wrote (the clock of
the read-back steps, \\T and WaitTime added up, against the cycle's segment times added
up here), and the program's own ``Load`` steps (masses, centres of mass).
"""

from __future__ import annotations

import numpy as np
import pytest

from helpers import CELL_ABOVE as ABOVE
from helpers import CELL_DOWN as DOWN
from helpers import CELL_Q0 as Q0
from helpers import cell_source as _src
from helpers import controller_plan as _controller_plan
from joulepath.commands.program import summary_section, timelines
from joulepath.energy import Electrical
from joulepath.path import TOOL_DOWN
from joulepath.program.baseline import baseline
from joulepath.program.exports import absj_module_text, cycle_trajectory
from joulepath.program.model import (
    Air,
    Event,
    JointTarget,
    Load,
    PoseTarget,
    Process,
    Program,
    Source,
    Wait,
)
from joulepath.program.rapid import parse_rapid
from joulepath.program.rapid_out import rapid_text
from joulepath.program.resolve import ZONE_STOPS, ResolvedMove, ResolvedWait, resolve
from joulepath.program.timeline import event_times
from joulepath.robot.robot import Payload
from joulepath.trajectory import sample_trajectory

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


# --- I/O events inside a fly-by, zones planned as stops and why ----------------------

def _ev(line: int, text: str) -> Event:
    return Event(text.rstrip(";").split(",")[0], Source("cell.mod", line, 5, text))


def _event_program(event: bool) -> Program:
    """MoveJ above (z20), SetDO, MoveL down, wait, MoveL up (z10), PulseDO, MoveAbsJ home."""
    steps: list = [
        Air(PoseTarget(ABOVE, TOOL_DOWN, name="pAbove"), _src(1), speed=1.5, zone=0.02),
        _ev(2, "SetDO doA, 1;"),
        Process(None, PoseTarget(DOWN, TOOL_DOWN, name="pPick"), 0.2, _src(3)),
        Wait(0.2, _src(4)),
        Process(None, PoseTarget(ABOVE, TOOL_DOWN, name="pUp"), 0.3, _src(5), zone=0.01),
        _ev(6, "PulseDO doB;"),
        Air(JointTarget(Q0), _src(7), speed=1.5),
    ]
    return Program("ev", tuple(s for s in steps if event or not isinstance(s, Event)),
                   start=Q0)


@pytest.fixture(scope="module")
def with_events(robot):
    return baseline(resolve(_event_program(True), robot, n=30), Electrical("regen"))


def test_an_io_event_between_two_zone_moves_does_not_stop_the_robot(robot,
                                                                   with_events) -> None:
    bl = with_events
    plain = baseline(resolve(_event_program(False), robot, n=30), Electrical("regen"))
    assert [m.move.kind for m in bl.moves] == ["flyby", "flyby"]
    # the same chains and the same time as without the events: no stop at them
    assert [m.move.members for m in bl.moves] == [(0, 2), (4, 6)]
    assert bl.program_time == pytest.approx(plain.program_time, rel=1e-9)
    for mb in bl.moves:
        fb = mb.move.flyby
        assert fb is not None and [k for k, _ in fb.events] == [0]
        # the event happens inside the corner: between the samples where the TCP
        # enters and leaves the zone sphere (FK of the sampled law)
        traj = sample_trajectory(mb.problem.dynamics, mb.solution.profile)
        d = np.linalg.norm(np.array([mb.move.robot.fk(q)[:3, 3] for q in traj.q])
                           - fb.corner_tcp[0], axis=1)
        inside = traj.t[d < fb.radii[0]]
        (t_e,) = event_times(mb.move, mb.solution)
        assert inside[0] <= t_e <= inside[-1]
        assert float(np.interp(t_e, traj.t, d)) < fb.radii[0]


def test_events_are_in_the_timeline_and_the_summary_and_written_back_in_place(
        with_events) -> None:
    bl = with_events
    plan = _controller_plan(bl)
    base, opt = timelines(plan)
    # the segments add up to the cycle; each event lies inside its fly-by's span
    spans = opt.spans
    assert sum(t1 - t0 for t0, t1, _, _ in spans) == pytest.approx(plan.cycle_time,
                                                                    abs=1e-9)
    assert [label for _, label in opt.events] == ["SetDO doA", "PulseDO doB"]
    moves = [s for s in spans if s[2] == "flyby"]
    for (t_e, _), (t0, t1, _, _) in zip(opt.events, moves, strict=True):
        assert t0 < t_e < t1
    sec = summary_section(plan)
    for seg, (t_e, _), (t0, _, _, _) in zip(sec["segments"], opt.events, moves,
                                            strict=True):
        (e,) = seg["events"]
        assert e["at_s"] == pytest.approx(t_e - t0, abs=1e-9)
        assert 0 < e["at_s"] < seg["time_s"]
    # RAPID out: each event between the two moves it was written between
    back = parse_rapid(rapid_text(plan, module="Ev"), "ev.mod")
    kinds = [type(s).__name__ for s in back.steps]
    assert kinds == ["Air", "Event", "Process", "Wait", "Process", "Event", "Air"]
    assert [s.zone for s in back.steps if isinstance(s, Air | Process)] == \
        pytest.approx([0.02, 0.0, 0.01, 0.0])


def test_the_per_sample_module_switches_the_io_where_the_plan_does(with_events) -> None:
    """trajectory_absj.mod carries program.mod's I/O events, in order, inside the corners."""
    bl = with_events
    plan = _controller_plan(bl, idle=0.1)
    traj = cycle_trajectory(plan)
    back = parse_rapid(absj_module_text(traj, plan, module="AbsJ"), "absj.mod")
    written = [s.name for s in bl.resolved.program.steps if isinstance(s, Event)]
    seen: list[str] = []
    q_at: list[tuple[float, np.ndarray | None]] = []
    clock = 0.0
    q: np.ndarray | None = None
    for st in back.steps:
        if isinstance(st, Event):
            seen.append(st.name)
            q_at.append((clock, q))
        elif isinstance(st, Air):
            assert isinstance(st.target, JointTarget)
            q = np.asarray(st.target.q)
            clock += float(st.duration or 0.0)
        elif isinstance(st, Wait):
            clock += st.duration
    # the round trip: the same events in the same order, as program.mod has them (the
    # reader names an event by its instruction and arguments)
    assert [" ".join(n.split()[:2]) for n in seen] == written == ["SetDO doA", "PulseDO doB"]
    in_mod = [s.name for s in parse_rapid(rapid_text(plan, module="Ev"), "ev.mod").steps
              if isinstance(s, Event)]
    assert seen == in_mod
    # oracle: each is switched while the TCP (FK of the joints read back) is inside the
    # zone sphere of the corner it follows (both corners at ABOVE: z20, then z10)
    robot = bl.moves[0].move.robot
    for (t_e, q_e), r in zip(q_at, (0.02, 0.01), strict=True):
        assert q_e is not None and 0 < t_e < plan.cycle_time
        assert float(np.linalg.norm(robot.fk(q_e)[:3, 3] - ABOVE)) < r


def test_a_zone_before_a_wait_a_gripload_or_a_tool_change_is_a_stop_and_says_why(
        robot) -> None:
    other_tool = np.eye(4)
    other_tool[2, 3] = 0.05
    prog = Program("stops", (
        Air(PoseTarget(ABOVE, TOOL_DOWN), _src(1), speed=1.5, zone=0.02),
        Wait(0.1, _src(2)),
        Process(None, PoseTarget(DOWN, TOOL_DOWN), 0.2, _src(3), zone=0.01),
        Load(GRIPPED, _src(4)),
        Process(None, PoseTarget(ABOVE, TOOL_DOWN), 0.2, _src(5), zone=0.01),
        Air(JointTarget(Q0), _src(6), speed=1.5, zone=0.01, tool=other_tool),
    ), start=Q0)
    res = resolve(prog, robot, n=20)
    assert [m.kind for m in res.moves] == ["air", "process", "process", "air"]
    assert [m.zone_stop for m in res.moves] == [
        ZONE_STOPS["wait"], ZONE_STOPS["load"], ZONE_STOPS["tool"], ZONE_STOPS["end"]]
    bl = baseline(res, Electrical("regen"))
    sec = summary_section(_controller_plan(bl))
    assert [s["zone_as_stop"] for s in sec["segments"]] == [
        "WaitTime follows", "GripLoad follows (a payload change)",
        "tool change (other tooldata) at the next move", "last move of the cycle"]
    # each move is a stop: it ends at rest
    for mb in bl.moves:
        assert mb.solution.profile is not None
        assert mb.solution.profile.b[-1] == pytest.approx(0.0, abs=1e-12)
    # and program.mod writes the zones as programmed, the reason as a comment
    text = rapid_text(_controller_plan(bl), module="Stops")
    assert text.count("zone planned as a stop: WaitTime follows") == 1
    back = parse_rapid(text, "stops.mod")
    assert [s.zone for s in back.steps if isinstance(s, Air | Process)] == \
        pytest.approx([0.02, 0.01, 0.01, 0.01])


def test_the_movabsj_module_names_each_samples_own_tool(robot) -> None:
    """A program whose last move has another tooldata: its MoveAbsJ samples name that
    tool (read back by the RAPID reader), the samples before it the first tool."""
    other_tool = np.eye(4)
    other_tool[2, 3] = 0.05
    prog = Program("tools", (
        Air(PoseTarget(ABOVE, TOOL_DOWN), _src(1), speed=1.5),
        Process(None, PoseTarget(DOWN, TOOL_DOWN), 0.2, _src(2)),
        Air(JointTarget(Q0), _src(3), speed=1.5, tool=other_tool),
    ), start=Q0)
    bl = baseline(resolve(prog, robot, n=20), Electrical("regen"))
    plan = _controller_plan(bl)
    traj = cycle_trajectory(plan)
    back = parse_rapid(absj_module_text(traj, plan, module="Tools"), "tools.mod")
    # the last move starts after the first two moves (no wait between them)
    t_last = bl.moves[0].time + bl.moves[1].time
    clock, seen = 0.0, []
    for st in back.steps:
        if isinstance(st, Air) and st.duration is not None:
            clock += st.duration
            seen.append((clock, np.asarray(st.tool)))
        elif isinstance(st, Wait):
            clock += st.duration
    assert len(seen) > 10
    dt = float(traj.t[1] - traj.t[0])
    for t_end, tool in seen:
        if abs(t_end - t_last) <= 1.5 * dt:
            continue  # the sample across the change: either tool
        want = other_tool if t_end > t_last else np.eye(4)
        np.testing.assert_allclose(tool, want, atol=1e-9)
    assert any(t_end > t_last + 2 * dt for t_end, _ in seen)


# --- fly-by between process moves (MoveL -> MoveC -> MoveL) --------------------------

A = np.array([0.60, -0.20, 0.35])
B = np.array([0.70, -0.20, 0.35])
VIA = np.array([0.75, -0.15, 0.35])
C = np.array([0.70, -0.10, 0.35])
D = np.array([0.60, -0.10, 0.35])
E = np.array([0.60, -0.02, 0.35])  # a 90° corner at D


def _seam(zone: float) -> Program:
    return Program("seam", (
        Air(PoseTarget(A, TOOL_DOWN, name="pA"), _src(1), speed=1.5),
        Process(None, PoseTarget(B, TOOL_DOWN, name="pB"), 0.05, _src(2), zone=zone),
        Process(None, PoseTarget(C, TOOL_DOWN, name="pC"), 0.05, _src(3), zone=zone,
                via=PoseTarget(VIA, TOOL_DOWN)),
        Process(None, PoseTarget(D, TOOL_DOWN, name="pD"), 0.08, _src(4), zone=zone),
        Process(None, PoseTarget(E, TOOL_DOWN, name="pE"), 0.05, _src(5)),
        Air(JointTarget(Q0), _src(6), speed=1.5),
    ), start=Q0)


@pytest.fixture(scope="module")
def seam(robot):
    return baseline(resolve(_seam(0.01), robot, n=40), Electrical("regen"))


def _dist_to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    u = np.clip((p - a) @ (b - a) / float((b - a) @ (b - a)), 0.0, 1.0)
    return np.asarray(np.linalg.norm(p - (a + u[:, None] * (b - a)), axis=1))


def _dist_to_arc(p: np.ndarray) -> np.ndarray:
    """Distance from the half circle B -> VIA -> C (centre (0.70, -0.15), radius 50 mm)."""
    centre = np.array([0.70, -0.15, 0.35])
    rel = p - centre
    radial = np.linalg.norm(rel[:, :2], axis=1)
    return np.asarray(np.hypot(radial - 0.05, rel[:, 2]))


def test_moves_and_arcs_fly_by_each_other_inside_the_zone_spheres(robot, seam) -> None:
    mb = next(m for m in seam.moves if m.move.kind == "flyby")
    mv, fb = mb.move, mb.move.flyby
    assert fb is not None and mv.members == (1, 2, 3, 4)
    np.testing.assert_allclose(fb.corner_tcp, [B, C, D], atol=1e-9)
    s = np.asarray(mv.path.s)
    p = _tcp(robot, mv.path.interpolate(np.linspace(s[0], s[-1], 3001))[0])
    on_path = np.minimum.reduce([_dist_to_segment(p, A, B), _dist_to_arc(p),
                                 _dist_to_segment(p, C, D), _dist_to_segment(p, D, E)])
    sig = np.linspace(s[0], s[-1], 3001)
    blend = np.zeros(sig.shape, dtype=bool)
    for (a, b), centre, r in zip(fb.blends, fb.corner_tcp, fb.radii, strict=True):
        inb = (sig > a) & (sig < b)
        blend |= inb
        # inside the blend the TCP stays inside the zone sphere ...
        d = np.linalg.norm(p[inb] - centre, axis=1)
        assert np.max(d) <= r * (1 + 1e-6)
        # ... so it is at most r from the programmed corner path; it does leave it
        # (most at the 90° corner, where a Cartesian arc tangent at the sphere would
        # pass r (√2 − 1) = 4.1 mm from the corner)
        assert 1e-5 < np.max(on_path[inb]) <= r
    # outside the blends the TCP is on the programmed lines and arc (IK tracking)
    assert np.max(on_path[~blend]) < 1e-5


def test_the_process_fly_by_saves_the_stops_and_keeps_the_seam_speed(robot, seam) -> None:
    stop = baseline(resolve(_seam(0.0), robot, n=40), Electrical("regen"))
    assert [m.move.kind for m in stop.moves] == ["air", "process", "process", "process",
                                                 "process", "air"]
    mb = next(m for m in seam.moves if m.move.kind == "flyby")
    t_stops = sum(m.time for m in stop.moves[1:5])
    # three stops at ≥ 50 mm/s and 1 m/s² cost at least a ramp down and up each (v / a)
    assert mb.time < t_stops - 3 * 0.05 / 1.0 * 0.9
    # on the parts, away from the blends and ramps, the TCP runs at its speeddata
    traj = sample_trajectory(mb.problem.dynamics, mb.solution.profile)
    pos = _tcp(robot, traj.q)
    v = np.linalg.norm(np.diff(pos, axis=0), axis=1) / np.diff(traj.t)
    assert np.max(v) <= 0.08 * (1 + 1e-3)
    mid_arc = np.linalg.norm(pos[1:] - VIA, axis=1) < 0.01
    assert np.median(v[mid_arc]) == pytest.approx(0.05, rel=1e-3)


def _tcp(robot, q: np.ndarray) -> np.ndarray:
    return np.array([robot.fk(x)[:3, 3] for x in np.atleast_2d(q)])


def test_every_programmed_law_keeps_v_tcp_through_the_process_corners(robot, seam) -> None:
    """Under ``programmed`` the problem the optimisation solves caps b in every blend
    between two process parts so that the TCP speed |J_p q'| σ̇ (the Jacobian here) stays
    at or below v_tcp, linear in σ from one part's to the next's: every law it allows
    keeps it (an energy-optimal solve of it takes ~10 s: the floors, section 6)."""
    mb = next(m for m in seam.moves if m.move.kind == "flyby")
    box = mb.problem.path_box
    fb = mb.move.flyby
    assert box is not None and fb is not None
    s = np.asarray(mb.move.path.s)
    tcp = np.linalg.norm(np.einsum("nij,nj->ni", np.array(
        [robot.jacobian(q)[:3] for q in mb.move.path.q]), np.asarray(mb.move.path.dq)), axis=1)
    v_max = np.sqrt(np.asarray(box.b_hi)) * tcp
    for (a, b), v_a, v_b in zip(fb.blends, (0.05, 0.05, 0.08), (0.05, 0.08, 0.05),
                                strict=True):
        inner = (s > a) & (s < b)
        assert np.any(inner)
        v_lin = v_a + (s[inner] - a) / (b - a) * (v_b - v_a)
        assert np.all(v_max[inner] <= v_lin * (1 + 1e-9))
    # on the parts themselves the programmed problem keeps v_tcp already
    assert np.max(v_max[np.isfinite(v_max)]) <= 0.08 * (1 + 1e-9)


def test_the_weld_module_with_an_event_in_a_zone_and_a_zone_before_a_wait(robot) -> None:
    """RAPID in: a SetDO between ``MoveJ … z50`` and ``MoveL`` keeps the fly-by (the
    event on it, after the MoveJ); ``z5`` before ``SetDO; WaitTime`` is a stop that
    says why (resolve only: the planning of both is tested above)."""
    from pathlib import Path

    mod = Path(__file__).resolve().parents[1] / "scenarios/programs/weld_cell.mod"
    text = mod.read_text()
    grip = "    MoveL pGrip, v200, fine, tGripper \\WObj:=wobjFixture;\n"
    seam = "    MoveL pSeam10, v200, fine, tWeldGun \\WObj:=wobjFixture;\n"
    assert grip in text and seam in text
    text = text.replace(grip, "    SetDO doReady, 1;\n" + grip).replace(
        seam, seam.replace("fine", "z5"))
    prog = parse_rapid(text, "weld_ev.mod")
    res = resolve(prog, robot, n=20)
    line_of = {s: k + 1 for k, s in enumerate(text.splitlines())}
    grip_move = next(m for m in res.moves if m.flyby is not None
                     and any(p.name == "pGrip" for p in m.flyby.parts))
    assert grip_move.flyby is not None
    ((after, ev),) = grip_move.flyby.events
    assert after == 0 and ev.step.source.line == line_of["    SetDO doReady, 1;"]
    # the approach into pSeam10 (z5 now) stops: SetDO doTorchOn, then WaitTime 0.3
    seam_in = next(m for m in res.moves if m.flyby is not None
                   and m.flyby.parts[-1].name == "pSeam10")
    assert seam_in.zone == pytest.approx(0.005)
    assert seam_in.zone_stop == ZONE_STOPS["wait"]
