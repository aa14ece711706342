"""The report page of a whole program: segment table, saving split, exports, cycle plot.

Self-contained like :mod:`joulepath.report.html` (its CSS, the plot as a base64 PNG
data URI, no scripts, no external URLs): ``report.html`` opens offline.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from joulepath.report import _assets
from joulepath.report.html import _e, _img


def _n(v: Any, fmt: str) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return format(float(v), fmt)


def _table(head: list[str], rows: list[list[str]]) -> str:
    th = "".join(f"<th{' class=l' if i < 2 else ''}>{_e(h)}</th>" for i, h in enumerate(head))
    body = "".join("<tr>" + "".join(f"<td{' class=l' if i < 2 else ''}>{c}</td>"
                                    for i, c in enumerate(r)) + "</tr>" for r in rows)
    return f"<table><thead><tr>{th}</tr></thead><tbody>{body}</tbody></table>"


def render_program_report(summary: Mapping[str, Any], plot: Path | None = None) -> str:
    """The page as one HTML string.

    Args:
        summary: summary.json as written (its ``program`` section and ``scenario``).
        plot: the whole-cycle plot (PNG), embedded if given.
    """
    p = summary["program"]
    seg_rows = [[_e(f"{s['kind']} {s['name']}") + (
                 f"<br><small>zone planned as a stop: {_e(s['zone_as_stop'])}</small>"
                 if s.get("zone_as_stop") else ""), _e(s["source"]),
                 _n(s["baseline_time_s"], ".3f"), _n(s["time_s"], ".3f"),
                 _n(s["baseline_energy_J"], ".2f"), _n(s["energy_J"], ".2f")]
                for s in p["segments"]]
    seg_rows += [[("wait (brakes)" if w["brakes"] else "wait"), _e(w["source"]),
                  _n(w["baseline_time_s"], ".3f"), _n(w["time_s"], ".3f"),
                  _n(w["baseline_energy_J"], ".2f"), _n(w["energy_J"], ".2f")]
                 for w in p["waits"] if w["baseline_time_s"] > 0 or w["time_s"] > 1e-9]
    seg_rows.append(["<b>total</b>", "", _n(p["baseline_cycle_time_s"], ".3f"),
                     _n(p["cycle_time_s"], ".3f"), _n(p["baseline_energy_J"], ".2f"),
                     _n(p["energy_J"], ".2f")])
    segs = _table(["segment", "source", "T baseline [s]", "T [s]", "E baseline [J]",
                   "E [J]"], seg_rows)
    split = _table(["stage", "", "saving [J]"],
                   [[_e(k.removesuffix("_J").replace("_", " ")), "", _n(v, ".3f")]
                    for k, v in p["saving_split"].items()])
    ex_rows = [[_e(name), _e(e.get("form", "")), _n(e.get("cycle_time_s"), ".3f"),
                _n(e.get("energy_J"), ".2f")] for name, e in p.get("exports", {}).items()]
    exports = _table(["file", "form", "cycle time [s]", "E [J]"], ex_rows)
    fig = (f"<figure><img alt='power and TCP speed over the cycle' src='{_img(plot)}'>"
           "<figcaption>Supply power and TCP speed over the cycle: baseline dashed, "
           "optimised solid, segments shaded (process, air, wait).</figcaption></figure>"
           if plot is not None else "")
    title = f"{summary.get('scenario', '')}: program {p['name']}"
    notes = "".join(f"<li>{_e(n)}</li>" for n in p.get("notes", []))
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>{_e(title)}</title>
<style>{_assets.CSS}</style>
</head><body>
<h1>{_e(title)}</h1>
<p>Energy per cycle {_n(p['baseline_energy_J'], '.2f')} J (controller-like baseline) &rarr;
{_n(p['energy_J'], '.2f')} J optimised at a cycle time of {_n(p['cycle_time_s'], '.3f')} s:
saving {_n(p['saving_pct'], '.2f')} % ({_e(p['energy_model'])} model).</p>
<h2>Segments</h2>{segs}
<h2>Saving split</h2>{split}
<h2>Exports</h2>{exports}
<p>Jerk: {_e(str(p.get('jerk', '')))}.</p>
{fig}
{f'<h2>Notes</h2><ul>{notes}</ul>' if notes else ''}
</body></html>
"""
