"""The output side of a run: plots, the self-contained HTML report and exports.

Public API:

* :func:`write_plots` (``plots``): PNG figures of a :class:`~joulepath.run.RunResult`.
* :func:`write_report` (``html``): one self-contained ``report.html``.
* :func:`write_csv`, :func:`write_ros_yaml`, :func:`write_rapid`, :func:`write_exports`
  (``export``): controller-rate CSV, ROS 2 JointTrajectory YAML, ABB RAPID module.
* :func:`recheck` (``recheck``): the independent limit re-check every export runs.

Nothing here is imported by the numerical core, and matplotlib is imported only inside
the plotting functions (importing this package does not load it).
"""

from joulepath.report.export import (
    RapidPlan,
    rapid_plan,
    read_csv,
    write_csv,
    write_exports,
    write_rapid,
    write_ros_yaml,
)
from joulepath.report.html import render_report, report_data, write_report
from joulepath.report.plots import write_plots
from joulepath.report.recheck import recheck, require_within_limits

__all__ = [
    "RapidPlan",
    "rapid_plan",
    "read_csv",
    "recheck",
    "render_report",
    "report_data",
    "require_within_limits",
    "write_csv",
    "write_exports",
    "write_plots",
    "write_rapid",
    "write_report",
    "write_ros_yaml",
]
