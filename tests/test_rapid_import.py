"""The RAPID reader: targets, frames, tools, data, and a located error for every refusal.

Oracles: poses are recomputed here from the module's numbers with plain numpy matrix
products (mm -> m by hand), quaternions by scipy's Rotation (x, y, z, w order), rotations
about axes written out with cos/sin; predefined data are ABB's table (RAPID reference
manual, speeddata and zonedata "Predefined data") typed in below, not read from the code.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from typer.testing import CliRunner

from joulepath.cli import app
from joulepath.errors import InvalidInput, JoulepathError, ProgramSourceError
from joulepath.program import Air, Event, JointTarget, Load, PoseTarget, Process, Wait
from joulepath.program.rapid import parse_rapid, read_rapid

ROOT = Path(__file__).resolve().parents[1]
WELD = ROOT / "examples" / "programs" / "weld_cell.mod"
NO_AX = "[9E9, 9E9, 9E9, 9E9, 9E9, 9E9]"


def quat_matrix(q: Sequence[float]) -> np.ndarray:
    """RAPID q1..q4 = (w, x, y, z) -> matrix, by scipy (normalising)."""
    w, x, y, z = q
    return np.asarray(Rotation.from_quat([x, y, z, w]).as_matrix())


def hom(trans_mm: Sequence[float], q: Sequence[float] = (1, 0, 0, 0)) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = quat_matrix(q)
    T[:3, 3] = np.asarray(trans_mm, dtype=float) / 1000.0
    return T


def rot(axis: str, deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def steps_of(text: str, routine: str = "main") -> list[Any]:
    return list(parse_rapid(text, routine=routine).steps)


def line_of(text: str, needle: str, nth: int = 0) -> int:
    hits = [i + 1 for i, ln in enumerate(text.splitlines()) if needle in ln]
    return hits[nth]


# --------------------------------------------------------------------------- the example


@pytest.fixture(scope="module")
def weld() -> tuple[str, list[Any]]:
    return WELD.read_text(), list(read_rapid(WELD).steps)


def test_example_step_sequence_and_lines(weld: tuple[str, list[Any]]) -> None:
    text, steps = weld
    kinds = "".join({Air: "A", Process: "P", Event: "E", Wait: "W", Load: "L"}[type(s)]
                    for s in steps)
    # home, Weld (approach, seam, retract), Unload, home, wait — PROCs inlined in order
    assert kinds == "AAPEWPPPEWPAPEWLPAPEEWLPAW"
    assert steps[0].source.line == line_of(text, "MoveAbsJ jHome", 0)
    assert steps[-1].source.line == line_of(text, "WaitTime tNextPart")
    assert steps[6].source.line == line_of(text, "MoveC pSeam25")
    assert steps[6].source.column == text.splitlines()[steps[6].source.line - 1].index("MoveC") + 1
    assert steps[6].source.text.startswith("MoveC pSeam25, pSeam30, vWeld, zSeam")


def test_example_targets_in_the_base_frame(weld: tuple[str, list[Any]]) -> None:
    _, steps = weld
    wobj = hom([700, -100, 250], [0.707107, 0, 0, 0.707107]) @ hom([40, -30, 0])
    down = [0, 0, 1, 0]
    seam10 = wobj @ hom([0, 0, 10], down)
    approach = wobj @ hom([0, 0, 10 + 100], down)   # Offs(pSeam10, 0, 0, hApproach)
    assert isinstance(steps[1], Air) and isinstance(steps[1].target, PoseTarget)
    np.testing.assert_allclose(steps[1].target.matrix(), approach, atol=1e-9)
    p10 = steps[2]
    assert isinstance(p10, Process) and p10.path is None and p10.via is None
    assert p10.target is not None
    np.testing.assert_allclose(p10.target.matrix(), seam10, atol=1e-9)
    assert p10.target.name == "pSeam10" and p10.target.config == (-1, 0, -2, 0)
    arc = steps[6]
    assert isinstance(arc, Process) and arc.via is not None and arc.target is not None
    np.testing.assert_allclose(arc.via.matrix(), wobj @ hom([105, -25, 10], down), atol=1e-9)
    np.testing.assert_allclose(arc.target.matrix(), wobj @ hom([80, -50, 10], down), atol=1e-9)
    # RelTool(pSeam40, 0, 0, -hApproach): along the target's own z (the torch axis)
    retract = wobj @ hom([0, -50, 10], down) @ hom([0, 0, -100])
    np.testing.assert_allclose(steps[10].target.matrix(), retract, atol=1e-9)
    assert retract[2, 3] == pytest.approx(0.26 + 0.1)  # torch down: tool -z is up
    # pOutfeed is in wobj0 (the base frame)
    np.testing.assert_allclose(steps[18].target.matrix(), hom([650, 300, 300], down), atol=1e-9)
    home = steps[0].target
    assert isinstance(home, JointTarget)
    np.testing.assert_allclose(home.q, np.radians([0, 0, 0, 0, 30, 0]), atol=1e-15)


def test_example_speeds_zones_tools_loads(weld: tuple[str, list[Any]]) -> None:
    _, steps = weld
    seam = steps[5]
    assert isinstance(seam, Process)
    assert seam.speed == pytest.approx(0.012)            # vWeld v_tcp 12 mm/s
    assert seam.orientation_speed == pytest.approx(math.radians(30))
    assert seam.zone == pytest.approx(0.001)             # zSeam pzone_tcp 1 mm
    assert steps[7].zone == 0.0                          # fine
    assert steps[1].speed == pytest.approx(1.0) and steps[1].zone == pytest.approx(0.05)
    assert steps[10].speed == pytest.approx(0.5) and steps[10].zone == pytest.approx(0.02)
    torch = hom([30, 0, 150], [0.976296, 0, 0.21644, 0])
    np.testing.assert_allclose(seam.tool, torch, atol=1e-12)
    tilt = math.degrees(math.acos(seam.tool[2, 2]))
    assert tilt == pytest.approx(25.0, abs=1e-3)         # the torch's 25° about flange y
    gripper = steps[12]
    np.testing.assert_allclose(gripper.tool, hom([-60, 0, 120]), atol=1e-12)
    for s in (seam, gripper):
        assert s.tool_load is not None and s.tool_load.mass == pytest.approx(3.2)
        np.testing.assert_allclose(s.tool_load.com, [0.010, 0, 0.070], atol=1e-15)
        np.testing.assert_allclose(s.tool_load.inertia, np.diag([0.012, 0.014, 0.006]),
                                   atol=1e-15)
    grip, drop = steps[15], steps[22]
    assert isinstance(grip, Load) and isinstance(drop, Load)
    assert grip.payload.mass == pytest.approx(1.2)
    np.testing.assert_allclose(grip.payload.com, [-0.060, 0, 0.155], atol=1e-15)
    np.testing.assert_allclose(grip.payload.inertia, np.diag([0.0015, 0.0021, 0.0030]),
                               atol=1e-15)
    assert drop.payload.mass == pytest.approx(0.001)     # load0
    assert [s.name for s in steps if isinstance(s, Event)] == [
        "SetDO doTorchOn 1", "SetDO doTorchOn 0", "SetDO doVacuum 1", "SetDO doVacuum 0",
        "PulseDO doBlowOff"]
    assert [s.duration for s in steps if isinstance(s, Wait)] == [0.3, 0.5, 0.2, 0.2, 4.0]


def test_example_notes_the_ignored_switch() -> None:
    prog = read_rapid(WELD)
    assert prog.name == "WeldCell"
    assert len(prog.notes) == 1 and "\\PLength of PulseDO ignored" in prog.notes[0]


# --------------------------------------------------------------------------- small modules


def module(decls: str = "", body: str = "", procs: str = "") -> str:
    return ("MODULE T\n"
            "  CONST robtarget p1 := [[600, 0, 400], [0, 0, 1, 0], [0, 0, 0, 0], "
            f"{NO_AX}];\n"
            f"{decls}"
            "  PROC main()\n"
            f"{body}"
            "  ENDPROC\n"
            f"{procs}"
            "ENDMODULE\n")


@pytest.mark.parametrize("seed", range(6))
def test_quaternion_to_matrix_matches_scipy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    q *= 1 + 5e-4 * (seed % 2)  # inside the 1e-3 tolerance: normalised, not refused
    quat = ", ".join(f"{v:.15g}" for v in q)
    text = module(f"  CONST robtarget pq := [[1, 2, 3], [{quat}], [0, 0, 0, 0], {NO_AX}];\n",
                  "    MoveL pq, v100, fine, tool0;\n")
    step = steps_of(text)[0]
    assert isinstance(step, Process) and step.target is not None
    np.testing.assert_allclose(step.target.rotation, quat_matrix(list(q)), atol=1e-12)
    np.testing.assert_allclose(step.target.position, [0.001, 0.002, 0.003], atol=1e-15)


def test_reltool_rotations_and_offs() -> None:
    text = module(
        "  CONST robtarget pa := [[500, 100, 300], [0.5, 0.5, 0.5, 0.5], [0, 0, 0, 0], "
        f"{NO_AX}];\n",
        "    MoveL RelTool(pa, 10, -20, 30 \\Rx:=30 \\Ry:=-15 \\Rz:=45), v100, fine, tool0;\n"
        "    MoveL Offs(pa, 10, -20, 30), v100, fine, tool0;\n"
        "    MoveL Offs(RelTool(pa, 0, 0, 2 * 25 - 10), -5, 0, 0), v100, fine, tool0;\n")
    steps = steps_of(text)
    Ta = hom([500, 100, 300], [0.5, 0.5, 0.5, 0.5])
    # RelTool: about the tool's x, then the new y, then the new z, after the shift
    rel = np.eye(4)
    rel[:3, :3] = rot("x", 30) @ rot("y", -15) @ rot("z", 45)
    rel[:3, 3] = [0.010, -0.020, 0.030]
    np.testing.assert_allclose(steps[0].target.matrix(), Ta @ rel, atol=1e-12)
    # Offs: along the frame the target is written in, orientation kept
    off = Ta.copy()
    off[:3, 3] += [0.010, -0.020, 0.030]
    np.testing.assert_allclose(steps[1].target.matrix(), off, atol=1e-12)
    nested = Ta @ hom([0, 0, 40])
    nested[:3, 3] += [-0.005, 0, 0]
    np.testing.assert_allclose(steps[2].target.matrix(), nested, atol=1e-12)


def test_work_object_and_tool_with_rotation() -> None:
    text = module(
        "  PERS wobjdata wTable := [FALSE, TRUE, \"\", [[800, 200, 100], "
        "[0.965926, 0, 0, 0.258819]], [[10, 20, 30], [0.984808, 0.173648, 0, 0]]];\n"
        "  PERS tooldata tPen := [TRUE, [[5, -5, 200], [0.92388, 0, 0.382683, 0]], "
        "[1.5, [0, 10, 80], [0.707107, 0, 0, 0.707107], 0.01, 0.02, 0.03]];\n",
        "    MoveJ p1, v500, z10, tPen \\WObj:=wTable;\n")
    step = steps_of(text)[0]
    assert isinstance(step, Air) and isinstance(step.target, PoseTarget)
    assert step.tool_load is not None
    W = hom([800, 200, 100], [0.965926, 0, 0, 0.258819]) @ hom(
        [10, 20, 30], [0.984808, 0.173648, 0, 0])
    np.testing.assert_allclose(step.target.matrix(), W @ hom([600, 0, 400], [0, 0, 1, 0]),
                               atol=1e-9)
    np.testing.assert_allclose(step.tool, hom([5, -5, 200], [0.92388, 0, 0.382683, 0]),
                               atol=1e-12)
    # inertia about the CoG in flange axes: aom turns the principal axes 90° about z
    R = quat_matrix([0.707107, 0, 0, 0.707107])
    np.testing.assert_allclose(step.tool_load.inertia, R @ np.diag([0.01, 0.02, 0.03]) @ R.T,
                               atol=1e-9)
    np.testing.assert_allclose(np.diag(step.tool_load.inertia), np.array([0.02, 0.01, 0.03]),
                               atol=1e-6)
    assert step.speed == pytest.approx(0.5) and step.zone == pytest.approx(0.010)


# ABB's predefined speeddata (v_tcp mm/s; v_ori 500 deg/s throughout) and zonedata
# (pzone_tcp, pzone_ori, pzone_eax mm, zone_ori deg, zone_leax mm, zone_reax deg).
ABB_SPEEDS = [5, 10, 20, 30, 40, 50, 60, 80, 100, 150, 200, 300, 400, 500, 600, 800, 1000,
              1500, 2000, 2500, 3000, 4000, 5000, 6000, 7000]
ABB_ZONES = {
    "z0": (0.3, 0.3, 0.3, 0.03, 0.3, 0.03), "z1": (1, 1, 1, 0.1, 1, 0.1),
    "z5": (5, 8, 8, 0.8, 8, 0.8), "z10": (10, 15, 15, 1.5, 15, 1.5),
    "z15": (15, 23, 23, 2.3, 23, 2.3), "z20": (20, 30, 30, 3.0, 30, 3.0),
    "z30": (30, 45, 45, 4.5, 45, 4.5), "z40": (40, 60, 60, 6.0, 60, 6.0),
    "z50": (50, 75, 75, 7.5, 75, 7.5), "z60": (60, 90, 90, 9.0, 90, 9.0),
    "z80": (80, 120, 120, 12, 120, 12), "z100": (100, 150, 150, 15, 150, 15),
    "z150": (150, 225, 225, 23, 225, 23), "z200": (200, 300, 300, 30, 300, 30),
}


def test_predefined_speeds_and_zones_are_abbs() -> None:
    body = "".join(f"    MoveL p1, v{v}, fine, tool0;\n" for v in ABB_SPEEDS)
    body += "".join(f"    MoveL p1, v100, {z}, tool0;\n" for z in ABB_ZONES)
    body += "    MoveL p1, vmax, fine, tool0;\n    MoveJ p1, vmax, fine, tool0;\n"
    steps = steps_of(module(body=body))
    for s, v in zip(steps, ABB_SPEEDS, strict=False):
        assert s.speed == pytest.approx(v / 1000) and s.zone == 0.0
        assert s.orientation_speed == pytest.approx(math.radians(500))
    zs = steps[len(ABB_SPEEDS):len(ABB_SPEEDS) + len(ABB_ZONES)]
    for s, (_, vals) in zip(zs, ABB_ZONES.items(), strict=True):
        assert s.zone == pytest.approx(vals[0] / 1000)
    assert math.isinf(steps[-2].speed)      # MoveL vmax: the robot's own maximum
    assert steps[-1].speed is None          # MoveJ vmax: the joints' own limits


def test_predefined_table_in_full() -> None:
    from joulepath.program.rapid_data import LOAD0, SPEEDS, TOOL0, WOBJ0, ZONES

    for v in ABB_SPEEDS:
        s = SPEEDS[f"v{v}"]
        assert (s.v_tcp, s.v_ori, s.v_leax, s.v_reax) == (v, 500, 5000, 1000)
    for name, vals in ABB_ZONES.items():
        z = ZONES[name]
        assert not z.finep
        assert (z.pzone_tcp, z.pzone_ori, z.pzone_eax, z.zone_ori, z.zone_leax,
                z.zone_reax) == pytest.approx(vals)
    assert ZONES["fine"].finep and ZONES["fine"].pzone_tcp == 0
    # tool0 [TRUE, [[0,0,0],[1,0,0,0]], [0.001, [0,0,0.001], [1,0,0,0], 0,0,0]]
    assert TOOL0.robhold and np.allclose(TOOL0.tframe.matrix(), np.eye(4))
    assert LOAD0.mass == 0.001 and np.allclose(LOAD0.cog, [0, 0, 0.001])
    assert not WOBJ0.robhold and WOBJ0.ufprog and np.allclose(WOBJ0.matrix(), np.eye(4))


def test_options_v_t_z_and_conc() -> None:
    text = module(body="    MoveL \\Conc, p1, v100 \\V:=123, z10 \\Z:=7, tool0;\n"
                       "    MoveAbsJ [[0, 10, 20, 0, 45, 0], " + NO_AX + "], v100 \\T:=2.5, "
                       "fine \\Z:=3, tool0;\n"
                       "    MoveC p1, Offs(p1, 10, 10, 0), v200, z20, tool0 \\WObj:=wobj0;\n")
    prog = parse_rapid(text)
    a, b, c = list[Any](prog.steps)
    assert a.speed == pytest.approx(0.123) and a.zone == pytest.approx(0.007)
    assert a.duration is None and b.duration == pytest.approx(2.5)
    assert b.zone == 0.0  # fine stays a stop point, \Z or not
    np.testing.assert_allclose(b.target.q, np.radians([0, 10, 20, 0, 45, 0]))
    assert isinstance(c, Process) and c.via is not None and c.target is not None
    assert c.target.name == "" and c.via.name == "p1"
    assert any("\\Conc of MoveL ignored" in n for n in prog.notes)


def test_case_insensitive_header_local_task_pers_and_comments() -> None:
    text = ("%%%\n  VERSION:1\n  LANGUAGE:ENGLISH\n%%%\n"
            "module lower(SYSMODULE, NOSTEPIN)  ! attributes are read and ignored\n"
            "  local const ROBTARGET pX := [[600,0,400],[0,0,1,0],[0,0,0,0],"
            + NO_AX.lower() + "];\n"
            "  TASK PERS num nWait := 0.25;\n"
            "  VAR bool bUnused;\n"
            "  LOCAL PROC helper()\n    movel PX, V100, FINE, TOOL0; ! a comment\n  endproc\n"
            "  proc MAIN()\n    HELPER;\n    waittime nwait * 2;\n  ENDPROC\n"
            "ENDMODULE\n")
    steps = steps_of(text)
    assert isinstance(steps[0], Process) and steps[0].source.line == line_of(text, "movel PX")
    assert isinstance(steps[1], Wait) and steps[1].duration == pytest.approx(0.5)


def test_a_zone_before_waittime_acts_as_fine() -> None:
    prog = parse_rapid(module(body="    MoveL p1, v100, z50, tool0;\n"
                                   "    SetDO do1, 1;\n    WaitTime 1;\n"))
    first: Any = prog.steps[0]
    # the zone stays as written (and is written back); the SetDO between does not let
    # the robot blend on: the note says so, the planner stops there (zone_stop)
    assert first.zone == pytest.approx(0.05)
    assert any("zone 50 mm before WaitTime" in n for n in prog.notes)


def test_io_events_and_dionum_constants() -> None:
    steps = steps_of(module(body="    SetDO \\SDelay:=0.1, doClamp, high;\n    Set doA;\n"
                                 "    Reset doA;\n    SetDO doClamp, low;\n"
                                 "    PulseDO \\High, doB;\n"))
    assert [s.name for s in steps] == ["SetDO doClamp 1", "Set doA", "Reset doA",
                                       "SetDO doClamp 0", "PulseDO doB"]
    assert all(isinstance(s, Event) for s in steps)


def test_other_routine_is_the_entry() -> None:
    prog = parse_rapid(module(procs="  PROC other()\n    WaitTime 2;\n  ENDPROC\n"),
                       routine="OTHER")
    assert [type(s) for s in prog.steps] == [Wait]


# --------------------------------------------------------------------------- refusals

DECL_P2 = (f"  CONST robtarget p2 := [[600, 0, 400], [0, 0, 1, 0], [0, 0, 0, 0], {NO_AX}];\n"
           "  PERS wobjdata wHeld := [TRUE, TRUE, \"\", [[0, 0, 0], [1, 0, 0, 0]], "
           "[[0, 0, 0], [1, 0, 0, 0]]];\n"
           "  PERS wobjdata wMoving := [FALSE, FALSE, \"STN1\", [[0, 0, 0], [1, 0, 0, 0]], "
           "[[0, 0, 0], [1, 0, 0, 0]]];\n"
           "  PERS tooldata tFixed := [FALSE, [[0, 0, 100], [1, 0, 0, 0]], [1, [0, 0, 1], "
           "[1, 0, 0, 0], 0, 0, 0]];\n")

# name -> (body line, the text the column points at, message regex)
BODY_ERRORS: dict[str, tuple[str, str, str]] = {
    "if": ("IF TRUE THEN", "IF", r"unsupported construct 'IF'"),
    "for": ("FOR i FROM 1 TO 3 DO", "FOR", r"unsupported construct 'FOR'"),
    "while": ("WHILE TRUE DO", "WHILE", r"unsupported construct 'WHILE'"),
    "test": ("TEST n", "TEST", r"unsupported construct 'TEST'"),
    "goto": ("GOTO lbl;", "GOTO", r"unsupported construct 'GOTO'"),
    "return": ("RETURN;", "RETURN", r"unsupported construct 'RETURN'"),
    "assignment": ("n := 1;", "n", r"assignment to 'n' is not supported"),
    "instruction": ("ConfL \\Off;", "ConfL", r"unsupported instruction 'ConfL'"),
    "tpwrite": ('TPWrite "hello";', "TPWrite", r"unsupported instruction 'TPWrite'"),
    "inpos_option": ("MoveL p1, v100, fine \\Inpos:=inpos20, tool0;", "Inpos",
                     r"optional argument \\Inpos of MoveL is not supported"),
    "star_target": ("MoveL *, v100, z10, tool0;", "*", r"'\*' .* is not supported"),
    "too_few_args": ("MoveL p1, v100, z10;", "MoveL", r"MoveL takes 4 arguments .*got 3"),
    "unknown_name": ("MoveL p1, v100, zz9, tool0;", "zz9", r"unknown name 'zz9'"),
    "wrong_type": ("MoveL p1, v100, z10, v100;", "v100;", r"expected a tooldata, but "
                   r"'v100' is a speeddata"),
    "number_for_target": ("MoveL 5, v100, z10, tool0;", "5", r"expected a robtarget"),
    "wobj_held": ("MoveL p1, v100, z10, tool0 \\WObj:=wHeld;", "WObj", r"robhold TRUE"),
    "wobj_moving": ("MoveL p1, v100, z10, tool0 \\WObj:=wMoving;", "WObj", r"ufprog FALSE"),
    "stationary_tool": ("MoveL p1, v100, z10, tFixed;", "tFixed", r"stationary tool"),
    "negative_wait": ("WaitTime -1;", "-1", r"WaitTime of negative time"),
    "function": ("MoveL CRobT(), v100, z10, tool0;", "CRobT", r"function 'CRobT' is not "
                 "supported"),
    "missing_comma": ("MoveL p1 v100, z10, tool0;", "v100", r"expected ',' or ';'"),
    "trailing_comma": ("MoveL p1, v100, z10, tool0,;", ";", r"expected an expression"),
    "named_arg": ("MoveL ToPoint:=p1, v100, z10, tool0;", "ToPoint", r"named arguments"),
    "recursion": ("Again;", "Again", r"recursion \(main → Again → Again\)"),
    "proc_with_args": ("Again 1;", "1", r"PROC Again takes no arguments"),
    "switch_with_value": ("MoveL \\Conc:=1, p1, v100, z10, tool0;", "Conc",
                          r"\\Conc is a switch"),
    "v_without_value": ("MoveL p1, v100 \\V, z10, tool0;", "V,", r"\\V needs a value"),
    "negative_v": ("MoveL p1, v100 \\V:=-5, z10, tool0;", "V:=", r"\\V must be positive"),
    "component": ("MoveL p1.trans, v100, z10, tool0;", ".", r"component access"),
    "array_index": ("MoveL p1{1}, v100, z10, tool0;", "{", r"arrays are not supported"),
    "division_by_zero": ("WaitTime 1 / 0;", "/", r"division by zero"),
    "huge_number": ("WaitTime 1e400;", "1e400", r"a number out of range \(inf\)"),
    "overflow": ("WaitTime 1e300 * 1e300;", "*", r"a number out of range \(inf\)"),
    "bad_character": ("MoveL p1, v100, z10, tool0; @", "@", r"the character '@'"),
    "unterminated_string": ('TPWrite "abc;', '"', r"an unterminated string"),
    "signal_expression": ("SetDO 1, 1;", "1,", r"expected a signal name"),
    "reltool_option": ("MoveL RelTool(p1, 0, 0, 0 \\Rw:=3), v100, z10, tool0;", "Rw",
                       r"RelTool\(\) has no optional argument \\Rw"),
}


@pytest.mark.parametrize("case", sorted(BODY_ERRORS))
def test_each_refused_statement_is_located(case: str) -> None:
    stmt, at, pattern = BODY_ERRORS[case]
    text = module(DECL_P2, f"    {stmt}\n",
                  "  PROC Again()\n    Again;\n  ENDPROC\n")
    line = line_of(text, stmt)
    col = text.splitlines()[line - 1].index(at) + 1
    if case == "recursion":  # found where Again calls itself
        line = line_of(text, "    Again;", 1)
        col = 5
    with pytest.raises(ProgramSourceError, match=pattern) as err:
        parse_rapid(text, "cell.mod")
    e = err.value
    assert (e.file, e.line, e.column) == ("cell.mod", line, col), str(e)
    assert str(e).startswith(f"cell.mod:{line}:{col}: ")
    assert isinstance(e, InvalidInput) and isinstance(e, JoulepathError)


# name -> (declaration line, the text the column points at, message regex)
DECL_ERRORS: dict[str, tuple[str, str, str]] = {
    "string_type": ('VAR string s := "x";', "string", r"data type 'string' is not supported"),
    "array": (f"CONST robtarget pa{{2}} := [[0,0,0],[1,0,0,0],[0,0,0,0],{NO_AX}];", "{",
              r"arrays are not supported"),
    "non_unit_quaternion": (f"CONST robtarget pq := [[0,0,0],[1,0.1,0,0],[0,0,0,0],{NO_AX}];",
                            "[1,0.1", r"quaternion .* of norm 1\.00499.*unit quaternion"),
    "zero_quaternion": (f"CONST robtarget pz := [[0,0,0],[0,0,0,0],[0,0,0,0],{NO_AX}];",
                        "[0,0,0,0],[0", r"quaternion .* of norm 0"),
    "short_robtarget": ("CONST robtarget ps := [[0,0,0],[1,0,0,0],[0,0,0,0]];", "[[",
                        r"robtarget has 4 components \[trans, rot, robconf, extax\], got 3"),
    "external_axes": ("CONST robtarget pe := [[0,0,0],[1,0,0,0],[0,0,0,0],"
                      "[100,9E9,9E9,9E9,9E9,9E9]];", "[100", r"external axes"),
    "fractional_conf": (f"CONST robtarget pf := [[0,0,0],[1,0,0,0],[0,0.5,0,0],{NO_AX}];",
                        "[0,0.5", r"confdata .* are integers"),
    "no_value": ("VAR robtarget pv;", "pv", r"needs a value"),
    "twice": (f"CONST robtarget p1 := [[0,0,0],[1,0,0,0],[0,0,0,0],{NO_AX}];", "p1",
              r"'p1' is declared twice"),
    "predefined": ("CONST speeddata v100 := [100, 500, 5000, 1000];", "v100",
                   r"redeclares ABB's predefined speeddata"),
    "negative_mass": ("CONST loaddata lm := [-1, [0,0,0], [1,0,0,0], 0, 0, 0];", "[-1",
                      r"mass and moments of inertia must not be negative"),
    "zero_speed": ("CONST speeddata vz := [0, 500, 5000, 1000];", "[0", r"must be positive"),
    "self_reference": ("CONST num na := na + 1;", "na :=", r"'na' is defined through itself"),
    "func": ("FUNC num f()", "FUNC", r"FUNC routines are not supported"),
    "trap": ("TRAP t1", "TRAP", r"TRAP routines are not supported"),
    "record": ("RECORD rec", "RECORD", r"RECORD definitions are not supported"),
    "proc_params": ("PROC p(num x)", "num", r"PROC p has parameters"),
    "bool_for_num": ("CONST num nb := TRUE;", "TRUE", r"expected a num, got TRUE"),
}


@pytest.mark.parametrize("case", sorted(DECL_ERRORS))
def test_each_refused_declaration_is_located(case: str) -> None:
    decl, at, pattern = DECL_ERRORS[case]
    text = module(f"  {decl}\n")
    line = line_of(text, decl)
    col = text.splitlines()[line - 1].index(at) + 1
    with pytest.raises(ProgramSourceError, match=pattern) as err:
        parse_rapid(text, "cell.mod")
    assert (err.value.line, err.value.column) == (line, col), str(err.value)


@pytest.mark.parametrize(("text", "line", "col", "pattern"), [
    ("", 1, 1, r"expected 'MODULE name'"),
    ("PROC main()\nENDPROC\n", 1, 1, r"expected 'MODULE name'"),
    ("MODULE m\n  PROC main()\n    WaitTime 1;\n", 4, 1, r"PROC main has no ENDPROC"),
    ("MODULE m\n  PROC main()\n  ENDPROC\n", 4, 1, r"module 'm' has no ENDMODULE"),
    ("MODULE m\nENDMODULE\nMODULE n\n", 3, 1, r"text after ENDMODULE"),
    ("MODULE m\n  PROC other()\n  ENDPROC\nENDMODULE\n", 1, 1, r"no PROC main .*other"),
    ("%%%\n VERSION:1\nMODULE m\n", 1, 1, r"'%%%' header that is never closed"),
    ("MODULE m\n  MoveL p1, v100, z10, tool0;\nENDMODULE\n", 2, 3, r"expected a PROC or data"),
])
def test_malformed_modules(text: str, line: int, col: int, pattern: str) -> None:
    with pytest.raises(ProgramSourceError, match=pattern) as err:
        parse_rapid(text, "m.mod")
    assert (err.value.line, err.value.column) == (line, col), str(err.value)


def test_deep_nesting_is_refused_not_a_crash() -> None:
    deep = "(" * 5000 + "1" + ")" * 5000
    with pytest.raises(ProgramSourceError, match=r"nested more than 100 deep") as err:
        parse_rapid(module(body=f"    WaitTime {deep};\n"))
    assert err.value.column == len("    WaitTime ") + 101
    chain = "".join(f"  CONST num n{i} := n{i + 1};\n" for i in range(3000))
    with pytest.raises(ProgramSourceError, match=r"chain of more than 100 other data"):
        parse_rapid(module(chain + "  CONST num n3000 := 1;\n"))
    procs = "".join(f"  PROC P{i}()\n    P{i + 1};\n  ENDPROC\n" for i in range(3000))
    with pytest.raises(ProgramSourceError, match=r"PROC calls nested more than 100 deep"):
        parse_rapid(module(body="    P0;\n", procs=procs + "  PROC P3000()\n  ENDPROC\n"))


def test_missing_and_binary_files(tmp_path: Path) -> None:
    with pytest.raises(InvalidInput, match="not found"):
        read_rapid(tmp_path / "none.mod")
    (tmp_path / "b.mod").write_bytes(b"MODULE m\x00\xff")
    with pytest.raises(InvalidInput, match="RAPID module"):
        read_rapid(tmp_path / "b.mod")


# --------------------------------------------------------------------------- CLI


def test_program_check_lists_the_steps() -> None:
    res = CliRunner().invoke(app, ["program-check", str(WELD)])
    assert res.exit_code == 0, res.output
    assert "WeldCell: 26 steps" in res.output
    assert "pSeam10" in res.output and "SetDO doTorchOn 1" in res.output
    assert re.search(r"weld_cell\.mod:71:5", res.output)  # the MoveC's line


def test_program_check_bad_module_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.mod"
    bad.write_text(module(body="    WHILE TRUE DO\n"))
    res = CliRunner().invoke(app, ["program-check", str(bad)])
    assert res.exit_code == 2
    assert "bad.mod:4:5: unsupported construct 'WHILE'" in " ".join(res.output.split())


def test_example_targets_are_reachable_with_their_robconf(weld: tuple[str, list[Any]]) -> None:
    """The IRB 1600 reaches every pose of the example; robconf's quadrants are its axes'."""
    from joulepath.robots import irb1600

    _, steps = weld
    robot = irb1600()
    q = np.radians([0, 0, 0, 0, 30, 0])
    n = 0
    for st in steps:
        if not isinstance(st, Process | Air) or not isinstance(st.target, PoseTarget):
            continue
        r = robot.with_tool(st.tool)
        T = st.target.matrix()
        q = r.ik(T, q)
        np.testing.assert_allclose(r.fk(q), T, atol=1e-9)  # FK: the IK's answer holds
        assert np.all(q >= r.limits.q_min) and np.all(q <= r.limits.q_max)
        cf1, cf4, cf6, cfx = st.target.config or (0, 0, 0, 0)
        quad = [math.floor(math.degrees(q[j]) / 90.0) for j in (0, 3, 5)]
        assert quad == [cf1, cf4, cf6], (st.source, np.degrees(q))
        assert cfx == 0 and q[4] > 0  # front, elbow up, axis 5 positive
        n += 1
    assert n == 12  # 3 MoveJ and 9 MoveL/MoveC targets


@pytest.mark.parametrize("seed", range(4))
def test_mutated_modules_import_or_are_refused_with_a_place(seed: int) -> None:
    """Any text either imports or is a ProgramSourceError inside the text, never a crash."""
    import random

    rnd = random.Random(seed)
    base = WELD.read_text()
    pieces = list("[](),;:=\\!*.{}\"%-+/ \n") + ["MoveL", "PROC", "ENDPROC", "IF", "9E9",
                                                  "v100", "fine", "Offs(", "main", "1e400"]
    outcomes = {"ok": 0, "refused": 0}
    for _ in range(40):
        text = base
        for _ in range(rnd.randint(1, 3)):
            i = rnd.randrange(len(text))
            op = rnd.randrange(3)
            if op == 0:
                text = text[:i] + text[i + rnd.randint(1, 12):]
            elif op == 1:
                text = text[:i] + rnd.choice(pieces) + text[i:]
            else:
                j = rnd.randrange(len(text))
                text = text[:i] + text[j:j + rnd.randint(1, 30)] + text[i:]
        try:
            parse_rapid(text, "m.mod")
            outcomes["ok"] += 1
        except ProgramSourceError as e:
            outcomes["refused"] += 1
            assert 1 <= e.line <= text.count("\n") + 1 and e.column >= 1, str(e)
            assert str(e).startswith(f"m.mod:{e.line}:{e.column}: ")
    assert outcomes["refused"] > 0
