"""Joint paths from Cartesian paths: the per-point tracker against the vectorised one.

``JointPath.from_cartesian`` on the IRB 1600 thesis circle (centre (0.60, 0, 0.13) m,
radius 0.15 m): the 6-DOF arm with a 100 mm tool pointing down, and the simplified 3-DOF
model. ``pointwise`` is the reference (one closed-form IK call, one Pinocchio Jacobian and
one drift J̇ q' per point); ``batch`` solves the closed form for the whole grid in numpy,
computes J and J̇ q' from the vectorised forward kinematics, and replays the pointwise
tracker's decisions to check it would have chosen the same solution everywhere. Prints a
table (medians of wall clock, the ratio, the batch's median CPU time, the largest
difference of q, q', q'') and writes
bench/results/bench_joint_path.json.

Second table: ``JointPath.from_waypoints`` through three joint waypoints (an air move's
shape candidate, priced hundreds of times per program) on 40 and 300 points, its closed
form natural spline against SciPy's ``CubicSpline(..., bc_type="natural")`` set up and
evaluated (q, q', q'') on the same points.

Run: .venv/bin/python bench/bench_joint_path.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np

from joulepath import JointPath
from joulepath.path import Circle
from joulepath.robot import Robot
from joulepath.robots import irb1600

OUT = Path(__file__).resolve().parents[1] / "bench" / "results"
CIRCLE = Circle(center=(0.60, 0.0, 0.13), radius=0.15, start=(0.75, 0.0, 0.13))


def robots() -> dict[str, Robot]:
    tool = np.eye(4)
    tool[2, 3] = 0.1  # 100 mm tool pointing down (the bare flange crosses q5 = 0)
    return {"6dof": irb1600().with_tool(tool), "3dof": irb1600(simplified=True)}


def median_time(fn: Any, repeats: int) -> tuple[float, float, JointPath]:
    """Median wall-clock and median process CPU time [s] of fn(), and its last result.

    On a shared machine the CPU time is the steadier of the two (wall clock includes
    waiting for a core).
    """
    walls, cpus, out = [], [], None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    assert out is not None
    return statistics.median(walls), statistics.median(cpus), out


def waypoint_rows(repeats: int) -> list[dict[str, Any]]:
    """from_waypoints (3 waypoints, closed form) against SciPy's natural CubicSpline."""
    from scipy.interpolate import CubicSpline

    rng = np.random.default_rng(0)
    w = rng.normal(size=(3, 6))
    u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))])
    rows = []
    print(f"\n{'waypoints':9} {'N':>5} {'scipy µs':>9} {'ours µs':>8} {'speed-up':>9} "
          f"{'max rel Δ':>10}")
    for n in (40, 300):
        s = np.linspace(0.0, u[-1], n)

        def scipy_path(grid: np.ndarray = s) -> JointPath:
            sp = CubicSpline(u, w, axis=0, bc_type="natural")
            return JointPath(grid, sp(grid), sp(grid, 1), sp(grid, 2))

        t_ref, _, ref = median_time(scipy_path, repeats)
        t_new, _, got = median_time(lambda k=n: JointPath.from_waypoints(w, n=k), repeats)
        rel = max(float(np.abs(getattr(got, f) - getattr(ref, f)).max()
                        / np.abs(getattr(ref, f)).max()) for f in ("q", "dq", "ddq"))
        rows.append({"waypoints": 3, "n": n, "scipy_s": t_ref, "ours_s": t_new,
                     "speedup": t_ref / t_new, "max_rel_diff": rel})
        print(f"{3:9d} {n:5d} {1e6 * t_ref:9.1f} {1e6 * t_new:8.1f} {t_ref / t_new:8.1f}× "
              f"{rel:10.1e}", flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    args = ap.parse_args()
    sizes = [250, 1000, 4000]
    rows: list[dict[str, Any]] = []
    print(f"{'robot':5} {'N':>5} {'pointwise ms':>13} {'batch ms':>9} {'speed-up':>9} "
          f"{'batch CPU ms':>12} {'max|Δq|':>9} {'max|Δq′|':>9} {'max|Δq″|':>9}")
    for name, robot in robots().items():
        for n in sizes:
            reps_old = 1 if args.quick or n >= 4000 else 3
            reps_new = 5 if args.quick else 15
            t_old, c_old, ref = median_time(lambda r=robot, k=n: JointPath.from_cartesian(
                r, CIRCLE, n=k, method="pointwise"), reps_old)
            t_new, c_new, got = median_time(lambda r=robot, k=n: JointPath.from_cartesian(
                r, CIRCLE, n=k), reps_new)
            diff = {f: float(np.abs(getattr(got, f) - getattr(ref, f)).max())
                    for f in ("q", "dq", "ddq")}
            row = {"robot": name, "n": n, "pointwise_s": t_old, "batch_s": t_new,
                   "pointwise_cpu_s": c_old, "batch_cpu_s": c_new,
                   "speedup": t_old / t_new, "repeats": [reps_old, reps_new],
                   "max_abs_diff": diff,
                   "max_abs": {f: float(np.abs(getattr(ref, f)).max())
                               for f in ("q", "dq", "ddq")}}
            rows.append(row)
            print(f"{name:5} {n:5d} {1e3 * t_old:13.1f} {1e3 * t_new:9.2f} "
                  f"{t_old / t_new:8.0f}× {1e3 * c_new:12.2f} {diff['q']:9.1e} {diff['dq']:9.1e} "
                  f"{diff['ddq']:9.1e}", flush=True)
    waypoints = waypoint_rows(5 if args.quick else 200)
    OUT.mkdir(parents=True, exist_ok=True)
    out = {"bench": "joint_path", "machine": platform.processor() or platform.machine(),
           "note": "medians; wall clock on a shared machine", "rows": rows,
           "waypoints": waypoints}
    (OUT / "bench_joint_path.json").write_text(json.dumps(out, indent=2))
    print(f"\nwrote {OUT / 'bench_joint_path.json'}")


if __name__ == "__main__":
    main()
