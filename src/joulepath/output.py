"""Write a run's output folder atomically: a temporary folder, then one rename."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

from joulepath.errors import JoulepathError
from joulepath.run import RunResult


def write_exports(result: RunResult, folder: Path) -> dict[str, str]:
    """CSV, ROS JointTrajectory YAML and RAPID module per method, each re-checked.

    Every export is re-checked against the robot's limits by code that did not plan it
    (:func:`joulepath.report.recheck`); a trajectory that fails is not exported and the
    reason is returned instead of aborting the whole run.

    Returns:
        Per method, ``"ok"`` or the re-check's reason.
    """
    from joulepath import report

    traj_dir = folder / "trajectories"
    traj_dir.mkdir(parents=True, exist_ok=True)
    status: dict[str, str] = {}
    for name, run in result.methods.items():
        traj = run.trajectory
        if traj is None:
            continue
        sol = run.solution
        note = (f"{result.name}: method {name}, cycle time {sol.cycle_time:.4f} s, "
                f"energy {sol.energy:.3f} J ({result.problem.energy_model.name})")
        try:
            report.write_csv(traj, result.robot, traj_dir / f"{name}.csv")
            report.write_ros_yaml(traj, result.robot, traj_dir / f"{name}.joint_trajectory.yaml",
                                  comment=note)
            report.write_rapid(traj, result.robot, traj_dir / f"{name}.mod",
                               module=f"Jp_{name}", title=note)
            status[name] = "ok"
        except JoulepathError as e:
            for suffix in (".csv", ".joint_trajectory.yaml", ".mod"):
                (traj_dir / f"{name}{suffix}").unlink(missing_ok=True)
            status[name] = f"not exported: {e}"
    return status


def write_outputs(result: RunResult, out_dir: str | Path, summary: dict[str, Any],
                  *, report: bool = True) -> Path:
    """Write summary.json, trajectories/, plots/ and report.html into out_dir.

    Everything goes to a temporary folder beside ``out_dir`` first and is renamed into
    place at the end, so an interrupted or failed run never leaves a half-written folder
    (an existing ``out_dir`` is replaced only once the new one is complete).
    """
    out = Path(out_dir).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    try:
        summary = dict(summary)
        summary["exports"] = write_exports(result, tmp)
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        if report:
            from joulepath import report as rep

            plots = rep.write_plots(result, tmp / "plots")
            rep.write_report(result, tmp, plots)
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
            os.replace(out, old / out.name)
            os.replace(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out
