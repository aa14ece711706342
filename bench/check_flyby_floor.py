"""The weld cell's fly-bys with an air part: does the fast solver answer each, at IPOPT's optimum?

The problems of tests/test_program_flyby.py's shipped fly-by test (weld cell program,
grid 100, ``process = "programmed"``) at the front's ends, FRONT_START × T_min and
2 T_min, and at the baseline's time where the front reaches it. Each is solved by the
fast solver alone (``fallback=False``), by ``solve()`` (which falls back to IPOPT) and by
the IPOPT reference; printed: status, energy, iterations and CPU seconds of the fast
solve, the back end ``solve()`` used, and the fast energy relative to IPOPT's.

Run: PYTHONPATH=src OPENBLAS_NUM_THREADS=1 .venv/bin/python bench/check_flyby_floor.py
"""

from __future__ import annotations

import time

from joulepath.cli import SCENARIO_DIR
from joulepath.program.baseline import baseline
from joulepath.program.load import load_program
from joulepath.program.optimize import FRONT_START
from joulepath.program.resolve import resolve
from joulepath.scenario import load_scenario
from joulepath.scenario.load import build_robot, energy_model_of
from joulepath.timelaw.methods import energy_optimal
from joulepath.timelaw.methods.tmin import minimum_time
from joulepath.timelaw.problem import CycleTime


def main() -> None:
    path = SCENARIO_DIR / "programs" / "weld_cell_program.yaml"
    sc = load_scenario(path)
    prog = load_program(sc, path.parent)
    bl = baseline(resolve(prog, build_robot(sc, path.parent), n=100), energy_model_of(sc))
    flybys = [mb for mb in bl.moves if mb.move.flyby is not None
              and any(p.kind == "air" for p in mb.move.flyby.parts)]
    for k, mb in enumerate(flybys):
        prob = mb.problem_for("programmed")
        t_min = float(minimum_time(prob))
        times = [FRONT_START * t_min, 2.0 * t_min]
        if mb.time >= FRONT_START * t_min:
            times.append(mb.time)
        for t in times:
            p = prob.with_(cycle_time=CycleTime.fixed(t))
            c0 = time.process_time()
            fast = energy_optimal.solve(p, fallback=False)
            c1 = time.process_time()
            dflt = energy_optimal.solve(p)
            c2 = time.process_time()
            ref = energy_optimal.solve(p, backend="ipopt")
            rel = fast.energy / ref.energy - 1 if fast.ok and ref.ok else None
            print(f"flyby {k} T {t:.6f} ({t / t_min:.3f} T_min): fast-only {fast.status.value} "
                  f"E {fast.energy if fast.ok else None} {fast.iterations} it CPU {c1 - c0:.2f} s "
                  f"[{(fast.reason or '')[:110]}] | solve() {dflt.info.get('backend')} CPU "
                  f"{c2 - c1:.2f} s | IPOPT E {ref.energy if ref.ok else None} rel {rel}",
                  flush=True)


if __name__ == "__main__":
    main()
