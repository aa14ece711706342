"""Does the fast solver answer the coarse-grid placement problems, and at IPOPT's optimum?

The problems are those of the placement tests' small study (tests/test_placement.py
``_small()``: 3-DOF simplified IRB 1600, thesis-like circle, industrial cycle time at
0.1 m/s, cyclic, min_speed 0.01, absolute energy) on a grid of placements dx × dz, at the
search's coarse grids (20, 30 points), with and without the jerk rows. Each is solved by
``energy_optimal.solve(backend="fast")`` and by the IPOPT reference; printed: the back end
that answered, the fast energy relative to IPOPT's, CPU seconds of each, and a summary.

Run: PYTHONPATH=src OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/check_placement_floor.py
     [--dx -0.1,-0.05,0,0.05,0.1] [--dz -0.1,-0.05,-0.025,0] [--grids 20,30] [--jerk both]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import test_placement as tp  # noqa: E402
from joulepath.dynamics.path_dynamics import PathDynamics  # noqa: E402
from joulepath.joint_path import JointPath  # noqa: E402
from joulepath.placement import PlacementContext  # noqa: E402
from joulepath.placement.pose import Pose  # noqa: E402
from joulepath.scenario.load import Built  # noqa: E402
from joulepath.scenario.runner import comparison_problem  # noqa: E402
from joulepath.timelaw.methods import energy_optimal  # noqa: E402


def small(jerk: bool) -> tuple[Any, Any]:
    """The placement tests' small study (scenario, search options), jerk on or off."""
    orig = tp.parse_scenario

    def parse(raw: dict[str, Any]) -> Any:
        if not jerk:
            raw["limits"] = {"jerk": "off"}
        return orig(raw)

    tp.parse_scenario = parse
    try:
        return tp._small()
    finally:
        tp.parse_scenario = orig


def problem(dx: float, dz: float, grid: int, jerk: bool) -> Any:
    """The comparison problem of one placement of the small study."""
    sc, _ = small(jerk)
    ctx = PlacementContext(sc)
    path = ctx.placed(Pose.from_dict({"dx": dx, "dz": dz}))
    jp = JointPath.from_cartesian(ctx.robot, path, n=grid)
    dyn = PathDynamics.from_joint_path(ctx.robot, jp)
    prob = ctx.problem(jp, dyn)
    return comparison_problem(Built(sc, ctx.robot, path, jp, prob))[0]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dx", default="-0.1,-0.05,0,0.05,0.1")
    ap.add_argument("--dz", default="-0.1,-0.05,-0.025,0")
    ap.add_argument("--grids", default="20,30")
    ap.add_argument("--jerk", default="both", choices=["both", "on", "off"])
    a = ap.parse_args()
    jerks = {"both": (False, True), "on": (True,), "off": (False,)}[a.jerk]
    rows = []
    for jerk in jerks:
        for grid in (int(g) for g in a.grids.split(",")):
            for dx in (float(x) for x in a.dx.split(",")):
                for dz in (float(z) for z in a.dz.split(",")):
                    try:
                        p = problem(dx, dz, grid, jerk)
                    except Exception as e:  # noqa: BLE001 - an infeasible placement
                        print(f"jerk {jerk:d} N {grid} dx {dx:+.3f} dz {dz:+.3f}: {e}"[:120])
                        continue
                    t0 = time.process_time()
                    fast = energy_optimal.solve(p, backend="fast")
                    t1 = time.process_time()
                    ref = energy_optimal.solve(p, backend="ipopt")
                    t2 = time.process_time()
                    if not (fast.ok and ref.ok):
                        print(f"jerk {jerk:d} N {grid} dx {dx:+.3f} dz {dz:+.3f}: "
                              f"fast {fast.status} ipopt {ref.status}")
                        continue
                    rel = (fast.energy - ref.energy) / ref.energy
                    be = fast.info.get("backend")
                    rows.append((be, rel, t1 - t0, t2 - t1))
                    why = fast.info.get("fallback_reason", "") or ""
                    print(f"jerk {jerk:d} N {grid} dx {dx:+.3f} dz {dz:+.3f}: {be:5s} "
                          f"rel {rel:+.1e} cpu fast {t1 - t0:.2f} s ipopt {t2 - t1:.2f} s "
                          f"{why[:90]}", flush=True)
    n_fast = sum(r[0] == "fast" for r in rows)
    worse = sum(r[0] == "fast" and r[1] > 1e-6 for r in rows)
    print(f"{len(rows)} problems: fast answered {n_fast}, of those {worse} above IPOPT by "
          f"> 1e-6; CPU fast path {sum(r[2] for r in rows):.1f} s, IPOPT "
          f"{sum(r[3] for r in rows):.1f} s")


if __name__ == "__main__":
    main()
