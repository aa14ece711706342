"""Every energy-optimal solve of a program planned with jerk rows: fast or IPOPT, and why.

Plans a program at its own jerk-limited cycle time (``--own-time`` of
``bench_program_jerk.py``) with :func:`joulepath.timelaw.methods.energy_optimal.solve`
wrapped: one line per call (grid N, T, whether the move's jerk-limited T_min was known,
the asked back end, the back end that answered, status, CPU seconds, energy, the fast
solver's stage or its fallback reason), then the counts and CPU per (asked, answered).

``--dump DIR`` pickles (cloudpickle: the robot holds lambdas) every problem whose fast
attempt fell back, ``DIR/fallback_K.pkl`` (the problem, the reason, IPOPT's energy), so
that one solve can be studied alone: ``--replay FILE …`` runs the fast solver on it with
``fallback=False`` and IPOPT's reference. ``--check`` also solves every fast answer's
problem with IPOPT on the fast answer's final jerk rows (``_solve_ipopt(jerk_fixed=…)``,
the oracle of tests/test_jerk_movej_fast.py) and prints the relative energy difference;
its CPU is not counted in the solve's and it slows the run (use a run without it for
timings).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/diag_program_jerk_solves.py \
        scenarios/programs/pick_place_program.yaml [--dump /tmp/pj] [--check]
    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/diag_program_jerk_solves.py \
        --replay /tmp/pj/fallback_0.pkl
"""

from __future__ import annotations

import pickle
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

import cloudpickle
import numpy as np
from bench_program_jerk import variant

from joulepath.commands.program import run_program
from joulepath.timelaw.methods import energy_optimal, tmin
from joulepath.timelaw.methods.tmin import known_minimum_time

LOG: list[dict[str, Any]] = []
CHECKS: list[float] = []


def same_rows_gap(problem: Any, sol: Any) -> float:
    """(fast − IPOPT) / IPOPT energy, IPOPT on the fast answer's final jerk rows (nan: none)."""
    state = sol.info.get("ipm_state") or {}
    rows = ((set(state["jerk_joints"].tolist()), state["jerk_scale"]) if "jerk_scale" in state
            else (set(range(problem.robot.dof)), np.ones((problem.path.n, problem.robot.dof))))
    ref = energy_optimal._solve_ipopt(problem, jerk_fixed=rows)
    return (sol.energy - ref.energy) / ref.energy if ref.ok else float("nan")


def _wrapped(dump: Path | None, check: bool) -> Any:
    inner = energy_optimal.solve

    def solve(problem: Any, **kw: Any) -> Any:
        known = known_minimum_time(problem, jerk=True) is not None
        c0 = time.process_time()
        sol = inner(problem, **kw)
        cpu = time.process_time() - c0
        info = sol.info
        row = {"n": problem.path.n, "T": problem.cycle_time.value, "known": known,
               "asked": kw.get("backend", "fast"), "warm": kw.get("warm_start") is not None,
               "backend": info.get("backend", "-"), "status": sol.status.name, "cpu": cpu,
               "energy": sol.energy if sol.ok else float("nan"),
               "why": info.get("fallback_reason") or info.get("fast_stage") or sol.reason
               or ""}
        LOG.append(row)
        gap = ""
        if check and sol.ok and row["backend"] == "fast" and problem.jerk_max is not None:
            CHECKS.append(same_rows_gap(problem, sol))
            gap = f" (IPOPT same rows {CHECKS[-1]:+.1e})"
        print(f"  solve {len(LOG):3d}: N {row['n']:3d} T {row['T']!s:>10.10} T_min(jerk) "
              f"known {known!s:5} asked {row['asked']:5} warm {row['warm']!s:5} -> "
              f"{row['backend']:5} {row['status']:10} {cpu:6.2f} s  E {row['energy']:.6g}"
              f"{gap}  {str(row['why'])[:150]}", flush=True)
        if dump is not None and info.get("fallback_reason"):
            k = sum(1 for r in LOG if r["backend"] == "ipopt" and r["asked"] == "fast")
            with open(dump / f"fallback_{k - 1}.pkl", "wb") as f:
                cloudpickle.dump({"problem": problem, "reason": info["fallback_reason"],
                                  "ipopt_energy": row["energy"]}, f)
        return sol

    return solve


TMIN_CPU = [0.0, 0]


def _timed_topp() -> None:
    """Count the CPU of the time-optimal passes behind T_min (tmin's cache misses)."""
    inner = tmin.topp.solve

    def solve(problem: Any, *a: Any, **kw: Any) -> Any:
        c0 = time.process_time()
        try:
            return inner(problem, *a, **kw)
        finally:
            TMIN_CPU[0] += time.process_time() - c0
            TMIN_CPU[1] += 1

    tmin.topp.solve = solve  # type: ignore[assignment]


def main(path: str, dump: Path | None, check: bool) -> None:
    if dump is not None:
        dump.mkdir(parents=True, exist_ok=True)
    energy_optimal.solve = _wrapped(dump, check)  # type: ignore[assignment]
    _timed_topp()
    with tempfile.TemporaryDirectory() as tmp:
        scenario = variant(path, Path(tmp), own_time=True, jerk_off=False)
        t0, c0 = time.perf_counter(), time.process_time()
        _, _, plan = run_program(scenario)
        cpu = time.process_time() - c0
    by = Counter((r["asked"], r["backend"]) for r in LOG)
    cpu_by: Counter[tuple[str, str]] = Counter()
    for r in LOG:
        cpu_by[(r["asked"], r["backend"])] += r["cpu"]
    print(f"{path}: {time.perf_counter() - t0:.1f} s wall, {cpu:.1f} s CPU; baseline "
          f"{plan.baseline.energy:.4f} J, optimised {plan.energy:.4f} J at "
          f"{plan.cycle_time:.3f} s; {len(LOG)} solves")
    for k, c in sorted(by.items()):
        print(f"  asked {k[0]} answered by {k[1]}: {c} solves, {cpu_by[k]:.1f} s CPU")
    print(f"  T_min passes (tmin's time-optimal pass, jerk post-pass included): "
          f"{TMIN_CPU[1]}, {TMIN_CPU[0]:.1f} s CPU")
    if CHECKS:
        gaps = np.array(CHECKS)
        print(f"  fast against IPOPT on the same rows: {gaps.size} solves, relative energy "
              f"difference {np.nanmin(gaps):+.2e} … {np.nanmax(gaps):+.2e}, "
              f"{int(np.sum(np.isnan(gaps)))} without an IPOPT answer")


def replay(file: str) -> None:
    with open(file, "rb") as f:
        d = pickle.load(f)
    p = d["problem"]
    print(f"{file}: N {p.path.n}, T {p.cycle_time.value}, {p.boundary}; logged: "
          f"{d['reason']}")
    c0 = time.process_time()
    fast = energy_optimal.solve(p, fallback=False)
    print(f"  fast: {fast.status.name} {time.process_time() - c0:.2f} s, E "
          f"{fast.energy if fast.ok else float('nan'):.8g}; "
          f"{fast.info.get('fast_stage') or fast.reason}")
    c0 = time.process_time()
    ref = energy_optimal.solve(p, backend="ipopt")
    print(f"  ipopt: {ref.status.name} {time.process_time() - c0:.2f} s, E "
          f"{ref.energy if ref.ok else float('nan'):.8g}; {ref.reason}")
    if fast.ok:
        print(f"  fast against IPOPT on its rows: {same_rows_gap(p, fast):+.2e}")


if __name__ == "__main__":
    args = sys.argv[1:]
    if args and args[0] == "--replay":
        for a in args[1:]:
            replay(a)
    else:
        dump = Path(args[args.index("--dump") + 1]) if "--dump" in args else None
        rest = [a for a in args if a.endswith(".yaml")]
        main(rest[0] if rest else "scenarios/programs/pick_place_program.yaml", dump,
             "--check" in args)
