"""Energy-optimal without jerk near T_min: the floor retry straight after the screened solve.

``energy_optimal.FLOOR_WITH_EVERY_ROW``: where the screened rows' solve stops at its
error floor (the acceptable tolerance only), the solve with every row ends at
``FLOOR_MU_MIN`` at once instead of first at the default μ_min, where it stopped at the
same floor before the floor retry ran. Both settings, alternated, on the 6-DOF thesis
circle (IRB 1600, 100 mm tool, cyclic, no jerk limits, absolute model) at N = 250 and
1000 and T = 1.05 … 5 T_min: iterations, NLP rounds, energy (which must be the same
bits where both end at the floor retry's call), CPU time of ``solve()``.

Run: PYTHONPATH=src OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/check_floor_every_row.py
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_jerk import problem  # noqa: E402

from joulepath.timelaw import CycleTime  # noqa: E402
from joulepath.timelaw.methods import energy_optimal  # noqa: E402

T_MIN = 0.9647256407953049  # the circle's T_min without jerk (bench_jerk.py)
OUT = Path(__file__).resolve().parents[1] / "bench" / "results" / "check_floor_every_row.json"


def main() -> None:
    rows = []
    for n in (250, 1000):
        base = problem(False, n).with_(jerk_max=None)
        for f in (1.05, 1.15, 1.27, 1.5, 2.0, 5.0):
            p = base.with_(cycle_time=CycleTime.fixed(f * T_MIN))
            row: dict[str, object] = {"N": n, "T_over_T_min": f}
            for label, flag in (("before", False), ("now", True)):
                energy_optimal.FLOOR_WITH_EVERY_ROW = flag
                t0 = time.process_time()
                sol = energy_optimal.solve(p)
                row[label] = {"cpu_s": time.process_time() - t0, "iterations": sol.iterations,
                              "rounds": sol.info.get("nlp_rounds"), "energy_J": sol.energy,
                              "backend": sol.info.get("backend")}
            energy_optimal.FLOOR_WITH_EVERY_ROW = True
            b, a = row["before"], row["now"]
            assert isinstance(b, dict) and isinstance(a, dict)
            print(f"N {n:5} T {f:4} T_min: iterations {b['iterations']:4} -> {a['iterations']:4}, "
                  f"rounds {b['rounds']} -> {a['rounds']}, CPU {b['cpu_s']:.3f} -> "
                  f"{a['cpu_s']:.3f} s, energy {b['energy_J']!r} / {a['energy_J']!r}", flush=True)
            rows.append(row)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(rows, indent=2))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
