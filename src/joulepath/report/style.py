"""Names, colours and units shared by the plots and the HTML report (no matplotlib)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from joulepath.run import MethodRun, RunResult

#: One colour per method, the same in every plot and in the report.
METHOD_COLOURS: dict[str, str] = {
    "industrial": "#6e6e6e",
    "time_optimal": "#d62728",
    "fourier": "#1f77b4",
    "energy_optimal": "#2ca02c",
}
_SPARE_COLOURS = ("#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf", "#bcbd22")

#: Joint colours (distinct from the method colours).
JOINT_COLOURS = ("#7b3294", "#e08214", "#008b8b", "#c51b7d", "#8c6d31", "#4d4d4d")

_LABELS = {
    "industrial": "Industrial",
    "time_optimal": "Time-optimal",
    "fourier": "Fourier",
    "energy_optimal": "Energy-optimal",
}

#: Energy model names as people read them.
MODEL_LABELS = {"absolute": "absolute", "no_regen": "no regeneration",
                "electrical": "electrical (DC bus)"}


def method_colour(name: str, index: int = 0) -> str:
    """The colour of a method (a spare colour by position for unknown methods)."""
    return METHOD_COLOURS.get(name, _SPARE_COLOURS[index % len(_SPARE_COLOURS)])


def method_label(name: str, run: MethodRun | None = None) -> str:
    """A method's display name, e.g. ``Fourier-7``."""
    label = _LABELS.get(name, name.replace("_", " ").capitalize())
    if run is not None and name == "fourier" and "order" in run.solution.info:
        label += f"-{run.solution.info['order']}"
    return label


def colours(result: RunResult) -> dict[str, str]:
    """Colour per method of a run, in run order."""
    return {name: method_colour(name, i) for i, name in enumerate(result.methods)}


def s_unit(result: RunResult) -> str:
    """Unit of the path coordinate: m along a Cartesian path, rad along a joint path."""
    return "m" if result.cartesian_path is not None else "rad"


def comparison_time(result: RunResult) -> float:
    """The cycle time the methods are compared at [s] (NaN if none is fixed)."""
    value = result.problem.cycle_time.value
    return float(value) if value is not None else math.nan


def savings_pct(result: RunResult, name: str, model: str | None = None) -> float:
    """Energy saved against the industrial baseline [%] (NaN without a baseline)."""
    model = model or result.problem.energy_model.name
    base = result.methods.get("industrial")
    run = result.methods.get(name)
    if base is None or run is None or not base.solution.ok or not run.solution.ok:
        return math.nan
    e0 = base.solution.energies.get(model)
    e1 = run.solution.energies.get(model)
    if e0 is None or e1 is None or e0.total == 0:
        return math.nan
    return 100.0 * (e0.total - e1.total) / e0.total


def title(result: RunResult, what: str) -> str:
    """Figure title naming the scenario, what is shown and the cycle time."""
    t = comparison_time(result)
    at = f" at T = {t:.3f} s" if math.isfinite(t) else ""
    return f"{result.name}: {what}{at}"
