"""The placement tests' small sweep with jerk off and on: back ends, fallbacks, CPU time.

tests/test_placement.py ``_small()`` (3-DOF simplified IRB 1600, thesis-like circle,
map 2 × 2, one CMA-ES generation of 4, the full-grid re-solve of the original and the
best placement), run serially with ``search`` as ``joulepath place`` runs it, once with
``limits: {jerk: off}`` and once with the robot's jerk limits. Printed per sweep: the
rows, which back end answered each (the coarse rows ask for ``fast``; the full-grid
``original`` and ``refine`` rows are IPOPT by design), the sweep's CPU seconds
(``time.process_time``) and each row's energy. ``--repeats 2``: the second pass is warm.

Run from a repository root (it imports that root's tests/test_placement.py):
    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/check_placement_sweep.py
    [--repeats 2]
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path.cwd() / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from check_placement_floor import small  # noqa: E402

from joulepath.placement import PlacementContext  # noqa: E402
from joulepath.placement.executors import SerialExecutor  # noqa: E402
from joulepath.placement.search import search, space_of  # noqa: E402


def sweep(jerk: bool) -> tuple[float, list[dict[str, Any]]]:
    """(CPU seconds, rows) of one serial sweep of ``_small()``."""
    sc, opts = small(jerk)
    c0 = time.process_time()
    rows = list(search(PlacementContext(sc), space_of(sc.placement), opts, SerialExecutor()))
    return time.process_time() - c0, rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2, help="passes (the first is cold)")
    a = ap.parse_args()
    for rep in range(a.repeats):
        for jerk in (False, True):
            cpu, rows = sweep(jerk)
            be = collections.Counter((r.get("stage"), r.get("backend")) for r in rows)
            print(f"rep {rep} jerk {'on ' if jerk else 'off'}: {len(rows)} rows, CPU {cpu:.2f} s, "
                  f"back ends {dict(be)}, load {os.getloadavg()[0]:.2f}", flush=True)
            for r in rows:
                print(f"   {r.get('stage')} {r.get('key', '')} backend {r.get('backend')} "
                      f"E {r.get('energy_J')}", flush=True)


if __name__ == "__main__":
    main()
