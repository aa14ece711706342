"""The ABB RAPID module: the targets of :func:`~.rapid_targets.rapid_plan` as MoveAbsJ.

RAPID units: degrees (mm for prismatic joints), mm/s and deg/s; the source is ASCII.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from joulepath.errors import InvalidInput
from joulepath.report.export.common import _is_prismatic, atomic_write
from joulepath.report.export.rapid_targets import ZONES_MM, RapidPlan, rapid_plan
from joulepath.report.recheck import require_within_limits
from joulepath.robot.robot import Robot
from joulepath.trajectory import Trajectory

#: Joints RAPID's jointtarget holds in its robax part.
RAPID_AXES = 6



def _rapid_name(text: str, fallback: str) -> str:
    name = re.sub(r"[^A-Za-z0-9_]", "_", text).strip("_")
    if not name or not name[0].isalpha():
        name = fallback + ("_" + name if name else "")
    return name[:32]


_ASCII = {"²": "^2", "³": "^3", "·": "*", "°": " deg", "±": "+-", "ṡ": "sd", "s̈": "sdd",
          "q̇": "qd", "q̈": "qdd", "τ": "tau", "−": "-", "–": "-", "—": "-", "…": "..."}


def _ascii(text: str) -> str:
    """RAPID source is ASCII: units and symbols spelled out, anything else as '?'."""
    for k, v in _ASCII.items():
        text = text.replace(k, v)
    return text.encode("ascii", "replace").decode("ascii")


def _num(x: float, digits: int = 5) -> str:
    out = f"{x:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if out in ("-0", "") else out


def write_rapid(traj: Trajectory, robot: Robot, path: str | Path, *,
                module: str = "JoulepathPath", tool: str = "tool0", zone: str = "z5",
                time_tol: float = 0.005, path_tol: float = 0.5e-3, max_targets: int = 400,
                use_time_argument: bool = False, title: str = "") -> Path:
    r"""A RAPID module that approximates the time law with MoveAbsJ and speeddata.

    ``PROC main()`` moves to the first target (``v100``, ``fine``) and calls the path
    procedure: one ``MoveAbsJ`` per further target with its own ``speeddata`` (the TCP
    speed along the joint-interpolated move that makes the segment last as planned),
    ``zone`` at intermediate targets and ``fine`` at the last. Joint values are in
    degrees (mm for prismatic joints), in ``robot.joint_names`` order; a robot with
    fewer than six joints (the simplified IRB 1600) gets the remaining axes at 0°, where
    its model locks them. The header comment states how far the program deviates from
    the plan, with figures from :func:`rapid_plan`.

    Args:
        traj: the planned trajectory.
        robot: the robot; its limits are re-checked before writing.
        path: the .mod file to write.
        module: module name (sanitised to a RAPID identifier).
        tool: tooldata name used in the moves (its TCP must match ``robot.tool``).
        zone: zonedata at intermediate targets.
        time_tol: see :func:`rapid_plan`.
        path_tol: see :func:`rapid_plan`.
        max_targets: see :func:`rapid_plan`.
        use_time_argument: also give each move ``\T`` (its planned duration), which
            RAPID uses instead of the speed.
        title: first header line (e.g. scenario, method, cycle time).

    Returns:
        The written path.

    Raises:
        InvalidInput: malformed trajectory, a bad option, more than seven joints.
        LimitViolation: the re-check found a limit violated (nothing is written).
    """
    require_within_limits(traj, robot, what=str(path))
    if robot.dof > RAPID_AXES + 1:
        raise InvalidInput("robot", f"at most {RAPID_AXES + 1} joints for a jointtarget "
                           "(robax, and eax_a for a seventh arm axis)", f"{robot.dof} joints")
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,31}", tool):
        raise InvalidInput("tool", "a RAPID identifier", repr(tool))
    plan = rapid_plan(traj, robot, time_tol=time_tol, path_tol=path_tol,
                      max_targets=max_targets, zone=zone)
    mod = _rapid_name(module, "Jp")
    prismatic = _is_prismatic(robot)
    scale = np.where(prismatic, 1e3, 180.0 / math.pi)
    text = _rapid_text(traj, robot, plan, mod, tool, use_time_argument, title, scale)
    return atomic_write(path, lambda f: f.write(text))


def _rapid_text(traj: Trajectory, robot: Robot, plan: RapidPlan, mod: str, tool: str,
                use_time: bool, title: str, scale: np.ndarray) -> str:
    k = plan.indices.shape[0]
    z_mm = ZONES_MM[plan.zone]
    e0 = plan.energy_plan
    lines = [f"MODULE {mod}"]
    head = [
        title or "Time law planned by joulepath",
        f"Robot: {robot.name}; joints {', '.join(robot.joint_names)} -> robax "
        f"1..{min(robot.dof, RAPID_AXES)}"
        + ("" if robot.dof >= RAPID_AXES else
           f"; axes {robot.dof + 1}..{RAPID_AXES} at 0 deg (locked in the model)")
        + ("; the seventh as eax_a (the arm angle of a 7-axis arm, as on YuMi)"
           if robot.dof > RAPID_AXES else ""),
        f"Planned: cycle time {traj.duration:.4f} s, {traj.t.shape[0]} samples at "
        f"{1e3 * robot.sample_time:.3f} ms, energy {e0:.3f} J (absolute model)",
        "",
        "HOW FAR THIS PROGRAM DEVIATES FROM THE PLANNED OPTIMUM, AND WHY",
        f"{k} MoveAbsJ targets (the first reached at v100/fine before the path starts).",
        "- speeddata is constant per segment: each segment's TCP speed (measured along the",
        "  joint-interpolated move) is chosen so that the segment takes its planned",
        "  duration" + (" (each move also carries it as \\T)" if use_time else "")
        + "; inside a segment the plan's speed",
        f"  varies, so arrival times there deviate up to {1e3 * plan.max_time_dev:.2f} ms "
        f"(bound {1e3 * plan.time_tol:.1f} ms).",
        "- MoveAbsJ interpolates in joint space: the TCP leaves the planned path by up to",
        f"  {1e3 * plan.max_path_dev:.3f} mm between targets (bound {1e3 * plan.path_tol:.2f} "
        f"mm), plus up to {z_mm:g} mm corner cutting in the {plan.zone} zones.",
        "- How the controller changes speed between segments is its own (acceleration",
        "  profile, dynamic model); joulepath cannot know it. Estimates of the motion,",
        "  timed and priced with the robot model (from and to rest: the plan's ramp):",
    ]
    describe = {"zone": f"speed changed within +-{z_mm:g} mm of each target",
                "blended": "speed changed gradually between segment midpoints"}
    for est in plan.estimates:
        de = est.energy - e0
        pct = 100.0 * de / e0 if e0 else float("nan")
        head += [f"  * {describe[est.model]}: cycle time {est.cycle_time:.4f} s, max time",
                 f"    deviation {1e3 * est.time_dev:.2f} ms, energy {est.energy:.3f} J vs "
                 f"{e0:.3f} J planned ({de:+.3f} J, {pct:+.3f} %),"]
        head += ([f"    would exceed: {f}" for f in est.findings] if est.findings
                 else ["    within the robot model's limits."])
    n_ramp = int(np.sum(plan.ramp_segments))
    if n_ramp:
        head.append(f"- {n_ramp} segment(s) ramp from or to rest: programmed at the plan's "
                    "speed at their fast end,")
        head.append("  so their timing is the controller's acceleration, not the plan's.")
    if not plan.tolerances_met:
        head.append("- The target budget was reached before the tolerances were met.")
    if traj.sd[0] > 1e-9:
        head.append("- The plan starts moving (cyclic boundary); this program starts from "
                    "rest at the first target.")
    head += ["Joint values follow the robot model; check they match the controller's "
             "calibration", f"and that {tool} is the TCP the plan used."]
    lines += ["    ! " + _ascii(h) if h else "    !" for h in head]
    lines.append("")
    for n, i in enumerate(plan.indices):
        vals = np.zeros(max(RAPID_AXES, robot.dof))
        vals[:robot.dof] = traj.q[i] * scale
        robax = ",".join(_num(v) for v in vals[:RAPID_AXES])
        eax_a = _num(vals[RAPID_AXES]) if robot.dof > RAPID_AXES else "9E+09"
        lines.append(f"    CONST jointtarget jp{n}:=[[{robax}],"
                     f"[{eax_a},9E+09,9E+09,9E+09,9E+09,9E+09]];")
    lines.append("")
    for n, (vt, vo) in enumerate(zip(plan.v_tcp, plan.v_ori, strict=True), start=1):
        lines.append(f"    CONST speeddata sp{n}:=[{_num(max(vt, 0.01), 3)},"
                     f"{_num(max(vo, 1.0), 3)},5000,1000];")
    lines += ["", "    PROC main()", f"        MoveAbsJ jp0, v100, fine, {tool};",
              "        path_cycle;", "    ENDPROC", "", "    PROC path_cycle()"]
    for n in range(1, k):
        dur = float(plan.times[n] - plan.times[n - 1])
        tz = "fine" if n == k - 1 else plan.zone
        targ = f" \\T:={_num(dur, 4)}" if use_time else ""
        lines.append(f"        MoveAbsJ jp{n}, sp{n}{targ}, {tz}, {tool};  "
                     f"! t = {plan.times[n]:.4f} s")
    lines += ["    ENDPROC", "ENDMODULE", ""]
    return "\n".join(lines)
