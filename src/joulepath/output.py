"""Write a run's output folder atomically: a temporary folder, then one rename."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

from joulepath.run import RunResult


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
        from joulepath import report as rep

        # Every export is re-checked against the robot's limits by code that did not
        # plan it; a refused trajectory is reported, not exported.
        refused: dict[str, str] = {}
        rep.write_exports(result, tmp, refused=refused)
        summary["exports"] = {name: refused.get(name, "ok") for name, run
                              in result.methods.items() if run.trajectory is not None}
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        if report:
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
