"""Friction maps with the measured points (like thesis figures 4.2–4.4).

Matplotlib is imported only when a plot is made, and only its object-oriented API with
the Agg canvas (no pyplot, no global backend change), so the numerical core never needs
it.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from joulepath.identification.identify import FrictionIdentification, JointFriction


def plot_friction_map(ident: FrictionIdentification | JointFriction,
                      path: str | os.PathLike[str] | None = None, *,
                      joint: int | str | None = None) -> Any:
    """Plot identified friction: measured points with error bars and the fitted curves.

    Args:
        ident: an identification (all its joints, or ``joint``) or one joint's result.
        path: write the figure there (PNG, SVG, PDF by extension); ``None`` to only return it.
        joint: plot only this joint (index or name).

    Returns:
        The :class:`matplotlib.figure.Figure`.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if isinstance(ident, JointFriction):
        items = [ident]
    elif joint is not None:
        items = [ident.joint(joint)]
    else:
        items = list(ident.joints)
    fig = Figure(figsize=(5.0 * len(items), 3.8), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(items), squeeze=False)[0]
    styles = (("coulomb_viscous", "Coulomb + viscous", "-"), ("stribeck", "Stribeck", "--"),
              ("polynomial", "polynomial per direction", ":"))
    for ax, jf in zip(axes, items, strict=True):
        vmax = float(np.max(np.abs(jf.velocity))) * 1.05
        for side in (1.0, -1.0):
            v = side * np.linspace(1e-4, vmax, 200)
            for kind, label, ls in styles:
                fit = getattr(jf, kind)
                if fit is None:
                    continue
                ax.plot(v, fit.model.torque(v), ls, lw=1.4,
                        label=label if side > 0 else None,
                        color={"coulomb_viscous": "C0", "stribeck": "C1",
                               "polynomial": "C2"}[kind])
        ax.errorbar(jf.velocity, jf.torque, yerr=jf.stderr, fmt="x", color="k", ms=5,
                    label="measured (window means)")
        ax.axhline(0.0, color="0.8", lw=0.8)
        ax.axvline(0.0, color="0.8", lw=0.8)
        ax.set_xlabel("joint velocity [rad/s]")
        ax.set_ylabel("friction torque [N·m]")
        ax.set_title(f"{jf.name} (gravity: {jf.gravity})")
        ax.legend(fontsize="small")
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
