"""The whole-cycle plot of a program: supply power and TCP speed, segments marked."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from joulepath.report.plots import _figure, _save

if TYPE_CHECKING:
    from joulepath.program.timeline import Timeline

_KIND_COLOURS = {"process": "#d9ead3", "air": "#cfe2f3", "wait": "#fce5cd",
                 "flyby": "#d9d2e9"}


def plot_program_power(baseline: Timeline, optimised: Timeline, path: Path, *,
                       title: str = "") -> Path:
    """Two panels over the cycle time: supply power [W] and TCP speed [m/s].

    The baseline is dashed, the optimised program solid; the optimised segments are
    shaded by kind (process, air, wait; legend in the lower panel) in both panels, their
    starts drawn as thin lines and the moves named above the upper panel; the optimised
    cycle's I/O events are dotted red lines (inside a fly-by: the middle of its blend).
    """
    fig = _figure(10.0, 5.5)
    ax_p, ax_v = fig.subplots(2, 1, sharex=True)
    for ax in (ax_p, ax_v):
        for t0, t1, kind, _ in optimised.spans:
            ax.axvspan(t0, t1, color=_KIND_COLOURS.get(kind, "#eeeeee"), alpha=0.6, lw=0)
    ax_p.plot(baseline.t, baseline.power, "--", color="#777777", lw=1.0,
              label=f"baseline ({baseline.energy:.1f} J)")
    ax_p.plot(optimised.t, optimised.power, "-", color="#1f77b4", lw=1.2,
              label=f"optimised ({optimised.energy:.1f} J)")
    ax_v.plot(baseline.t, baseline.tcp_speed, "--", color="#777777", lw=1.0)
    ax_v.plot(optimised.t, optimised.tcp_speed, "-", color="#1f77b4", lw=1.2)
    # segment boundaries and names (those wide enough to carry a label)
    total = optimised.spans[-1][1] if optimised.spans else 0.0
    for t0, t1, kind, label in optimised.spans:
        for ax in (ax_p, ax_v):
            ax.axvline(t0, color="#999999", lw=0.4)
        if kind != "wait" and total > 0 and (t1 - t0) > 0.04 * total:
            ax_p.text(0.5 * (t0 + t1), 1.0, label, transform=ax_p.get_xaxis_transform(),
                      ha="center", va="bottom", fontsize=6, clip_on=False)
    for t_e, label in optimised.events:  # I/O events: zero time, a dotted line each
        for ax in (ax_p, ax_v):
            ax.axvline(t_e, color="#cc0000", lw=0.6, ls=":")
        ax_v.text(t_e, 0.02, label, transform=ax_v.get_xaxis_transform(), rotation=90,
                  ha="right", va="bottom", fontsize=5, color="#cc0000")
    from matplotlib.patches import Patch

    kinds = list(dict.fromkeys(k for _, _, k, _ in optimised.spans))
    ax_v.legend(handles=[Patch(color=_KIND_COLOURS.get(k, "#eeeeee"), alpha=0.6, label=k)
                         for k in kinds], loc="upper right", fontsize=7)
    ax_p.set_ylabel("supply power [W]")
    ax_v.set_ylabel("TCP speed [m/s]")
    ax_v.set_xlabel("time in the cycle [s]")
    ax_p.legend(loc="upper right", fontsize=8)
    if title:
        ax_p.set_title(title, fontsize=10, pad=14)
    return _save(fig, path)
