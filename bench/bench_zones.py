"""Zones on the shipped programs: what flies by, what stops and why, what it costs.

For each program in scenarios/programs/: the baseline's and the optimised cycle (grid
100, electrical model, the default options), every move's kind, time and energy, the
programmed zones planned as stops with their reason (``zone_as_stop``), the I/O events
fly-bys run through, and for every blend between two process parts the TCP's largest
distance from the corner (≤ the zone radius) and from the programmed paths (the
parts' own lines and arcs, sampled densely).

Run: ``PYTHONPATH=src python bench/bench_zones.py [grid [name]]``; against another checkout
``PYTHONPATH=/work/main/src python bench/bench_zones.py`` (the fields it lacks print
as "-").
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from joulepath.commands.program import run_program

ROOT = Path(__file__).resolve().parents[1] / "scenarios" / "programs"


def _tcp(robot, q: np.ndarray) -> np.ndarray:
    return np.array([robot.fk(x)[:3, 3] for x in np.atleast_2d(q)])


def blend_deviations(move) -> list[tuple[float, float, float]]:
    """(zone radius, max |p − corner|, max distance from the programmed paths) [m]."""
    fb = move.flyby
    out = []
    for k, ((a, b), centre, r) in enumerate(zip(fb.blends, fb.corner_tcp, fb.radii,
                                               strict=True)):
        p = _tcp(move.robot, move.path.interpolate(np.linspace(a, b, 401))[0])
        ref = []
        for part in fb.parts[k:k + 2]:  # the parts' own paths within 2 r of the corner
            s = np.linspace(float(part.path.s[0]), float(part.path.s[-1]), 4001)
            near = np.linalg.norm(_tcp(part.robot, part.path.interpolate(s)[0]) - centre,
                                  axis=1) < 2 * r
            fine = np.linspace(s[near][0], s[near][-1], 20001)
            ref.append(_tcp(part.robot, part.path.interpolate(fine)[0]))
        pts = np.concatenate(ref)
        dev = np.min(np.linalg.norm(p[:, None, :] - pts[None, :, :], axis=2), axis=1)
        out.append((r, float(np.max(np.linalg.norm(p - centre, axis=1))),
                    float(np.max(dev))))
    return out


def main(grid: int = 100, only: str = "") -> None:
    for sc in sorted(ROOT.glob(f"*{only}*.yaml" if only else "*.yaml")):
        t0 = time.perf_counter()
        _, bl, plan = run_program(sc, grid=grid)
        wall = time.perf_counter() - t0
        print(f"{sc.name}: baseline {bl.program_time:.4f} s program "
              f"({bl.cycle_time:.4f} s cycle), {bl.energy:.3f} J; optimised "
              f"{plan.cycle_time:.4f} s, {plan.energy:.3f} J, saving "
              f"{100 * (bl.energy - plan.energy) / bl.energy:.2f} % ({wall:.1f} s wall)")
        for mb, mp in zip(bl.moves, plan.moves, strict=True):
            m = mb.move
            stop = getattr(m, "zone_stop", None)
            events = getattr(m.flyby, "events", ()) if m.flyby is not None else ()
            print(f"  {m.kind:8s} line {m.source.line:3d} {m.name:28s} members "
                  f"{m.members!s:14s} T {mb.time:7.3f} -> {mp.time:7.3f} s  E "
                  f"{mb.energy:8.2f} -> {mp.energy:8.2f} J  zone {1e3 * m.zone:g} mm"
                  + (f"  zone_as_stop: {stop}" if stop else "")
                  + (f"  events: {[ev.step.name for _, ev in events]}" if events else ""))
            if m.flyby is not None and all(p.kind == "process" for p in m.flyby.parts):
                for r, d_c, d_p in blend_deviations(m):
                    print(f"      blend r {1e3 * r:.3f} mm: TCP up to {1e3 * d_c:.4f} mm "
                          f"from the corner, {1e3 * d_p:.4f} mm from the programmed path")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100, sys.argv[2] if len(sys.argv) > 2
         else "")
