"""The compiled jerk rows (``timelaw/solvers/_jerk_native.c``) against their NumPy original.

Issue 17's problem: IRB 1600 6-DOF thesis circle with the 100 mm tool, N = 1000, cyclic,
the robot's jerk limits. Two tables, both paths in one run, medians:

* the kernels per call (values, values + gradients, the dual-weighted Hessian sum) on
  the jerk rows the energy solve writes (joints 1, 2, 3, 5, 6);
* the whole solves with verification — time-optimal with jerk, energy-optimal with jerk
  at T = 1.25 T_min(jerk) — alternated NumPy / compiled, CPU time of the process, with
  toppra's raw TOPP-RA timed in the same run for the ratios of issue 17. The answers
  agree to round-off: the kernels of the jerk block do NumPy's operations in its order
  (the same bits), the row block's band sums left to right where NumPy calls BLAS, so
  the plans move by ~1e-14 relative; the table prints the largest relative difference.

Writes bench/results/bench_jerk_native.json.

Run: PYTHONPATH=src OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/bench_jerk_native.py
     [--n 1000] [--rounds 7] [--calls 200]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import timeit
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_jerk import problem  # noqa: E402
from bench_solver import toppra_raw  # noqa: E402

from joulepath.timelaw import CycleTime  # noqa: E402
from joulepath.timelaw.methods import energy_optimal, time_optimal  # noqa: E402
from joulepath.timelaw.solvers import _banded_jerk  # noqa: E402
from joulepath.timelaw.solvers._banded_jerk import JerkBlock  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "bench" / "results"
NATIVE = _banded_jerk.NATIVE


def kernels(n: int, calls: int) -> list[dict[str, Any]]:
    base = problem(False, n)
    p = base.with_(jerk_max=base.robot.limits.jerk)
    block = JerkBlock(p, {0, 1, 2, 4, 5})
    rng = np.random.default_rng(0)
    b = rng.uniform(0.01, 0.1, n)
    duals = rng.standard_normal((n - 1, 4 + block.r))
    rows = []
    for name, fn in (("values", lambda: block.values(b)),
                     ("values + gradients", lambda: block.evaluate(b, hessian=False)),
                     ("Hessian sum", lambda: block.hessian_sum(b, duals[:, 4:]))):
        times = {}
        for label, mod in (("numpy", None), ("native", NATIVE)):
            _banded_jerk.NATIVE = mod
            runs = timeit.repeat(fn, number=calls, repeat=7)
            times[label] = statistics.median(runs) / calls
        _banded_jerk.NATIVE = NATIVE
        rows.append({"kernel": name, "M": n - 1, "R": block.r, "numpy_us": times["numpy"] * 1e6,
                     "native_us": times["native"] * 1e6,
                     "speed_up": times["numpy"] / times["native"]})
        print(f"{name:20} numpy {times['numpy'] * 1e6:7.1f} µs  compiled "
              f"{times['native'] * 1e6:7.1f} µs  ×{times['numpy'] / times['native']:.1f}",
              flush=True)
    return rows


def solves(n: int, rounds: int) -> dict[str, Any]:
    base = problem(False, n)
    lim = base.with_(jerk_max=base.robot.limits.jerk)
    free = lim.with_(cycle_time=CycleTime.free())
    t_min = time_optimal.solve(free).cycle_time
    fixed = lim.with_(cycle_time=CycleTime.fixed(1.25 * t_min))
    cases = {"time-optimal with jerk": lambda: time_optimal.solve(free),
             "energy-optimal with jerk, 1.25 T_min": lambda: energy_optimal.solve(fixed)}
    cpu: dict[tuple[str, str], list[float]] = {}
    answers: dict[tuple[str, str], set[float]] = {}
    tp: list[float] = []
    for _ in range(rounds):
        t0 = time.process_time()
        toppra_raw(base)
        tp.append(time.process_time() - t0)
        for label, mod in (("numpy", None), ("native", NATIVE)):
            _banded_jerk.NATIVE = mod
            for case, fn in cases.items():
                t0 = time.process_time()
                sol = fn()
                cpu.setdefault((case, label), []).append(time.process_time() - t0)
                value = sol.cycle_time if case.startswith("time") else sol.energy
                answers.setdefault((case, label), set()).add(float(value))
        _banded_jerk.NATIVE = NATIVE
    t_tp = statistics.median(tp)
    print(f"\ntoppra raw (v + a, no jerk): {t_tp * 1e3:.1f} ms CPU (median of {rounds})")
    out: dict[str, Any] = {"toppra_raw_cpu_s": t_tp, "toppra_raw_cpu_s_all": tp,
                           "T_min_s": t_min, "cases": []}
    for case in cases:
        med = {lab: statistics.median(cpu[(case, lab)]) for lab in ("numpy", "native")}
        values = answers[(case, "numpy")] | answers[(case, "native")]
        rel = (max(values) - min(values)) / min(values)
        out["cases"].append({"case": case, **{f"{lab}_cpu_s": med[lab] for lab in med},
                             **{f"{lab}_cpu_s_all": cpu[(case, lab)] for lab in med},
                             "answers": {lab: sorted(answers[(case, lab)]) for lab in med},
                             "relative_difference": rel, "speed_up": med["numpy"] / med["native"],
                             "native_over_toppra_raw": med["native"] / t_tp})
        print(f"{case:40} numpy {med['numpy']:.3f} s  compiled {med['native']:.3f} s  "
              f"×{med['numpy'] / med['native']:.2f}  ({med['native'] / t_tp:.1f}× toppra raw)"
              f"  answers apart by {rel:.1e} (relative)", flush=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--calls", type=int, default=200)
    args = ap.parse_args()
    if NATIVE is None:
        sys.exit("the compiled kernels are not built (or JOULEPATH_NO_NATIVE is set): "
                 "`pip install -e .` with a C compiler")
    out = {"bench": "jerk_native", "n": args.n, "kernels": kernels(args.n, args.calls),
           "solves": solves(args.n, args.rounds)}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "bench_jerk_native.json").write_text(json.dumps(out, indent=2))
    print(f"\nwrote {OUT / 'bench_jerk_native.json'}")


if __name__ == "__main__":
    main()
