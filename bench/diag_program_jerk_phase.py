"""Where an optimised program's sampled jerk above 1 comes from: the law, or the phase.

For a program planned at its own jerk-limited cycle time (``--own-time`` of
``bench_program_jerk.py``), every move's law is sampled at the controller period on its
own clock (the samples its solve re-checked, phase 0) and at phases 1/8 … 7/8 of a
period, and on the cycle's clock (:func:`joulepath.program.exports.cycle_jerk`'s
per-move figure). A law above 1 at phase 0 is a failing re-check; one within at phase 0
but above at another phase is the window model of the jerk rows (exact only where rate
and jump are alike over a window).

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 python bench/diag_program_jerk_phase.py \
        scenarios/programs/pick_place_program.yaml
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_program_jerk import variant

from joulepath.commands.program import run_program
from joulepath.program.exports import _move_samples, cycle_jerk, cycle_trajectory

PHASES = tuple(k / 8 for k in range(8))


def main(path: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        scenario = variant(path, Path(tmp), own_time=True, jerk_off=False)
        t0, c0 = time.perf_counter(), time.process_time()
        _, _, plan = run_program(scenario)
        print(f"{path}: planned in {time.perf_counter() - t0:.1f} s wall, "
              f"{time.process_time() - c0:.1f} s CPU; baseline {plan.baseline.energy:.2f} J, "
              f"optimised {plan.energy:.2f} J at {plan.cycle_time:.3f} s")
        robot = plan.moves[0].move.robot
        lim = np.asarray(robot.limits.jerk, dtype=float)
        dt = float(robot.sample_time)
        cj = cycle_jerk(plan, cycle_trajectory(plan), lim)
        print(f"  cycle: {cj.verdict()}")
        for mp, on_cycle in zip(plan.moves, cj.per_move, strict=True):
            sol = mp.solution
            info = {k: sol.info[k] for k in ("solver", "fallback", "jerk_rounds",
                                            "jerk_scale", "verified") if k in sol.info}
            worst = []
            for ph in PHASES:
                t = np.concatenate([[0.0], np.arange(ph * dt, mp.time, dt)[1 if ph == 0
                                                                          else 0:],
                                    [mp.time]])
                tr = _move_samples(mp, np.unique(t))
                steps = np.maximum(np.diff(tr.t), dt)
                u = np.abs(np.diff(tr.qdd, axis=0)) / steps[:, None] / lim
                worst.append(float(np.max(u)))
            print(f"  {mp.move.name}: T = {mp.time:.3f} s, method {sol.method}, "
                  f"status {sol.status.name}, {info}; on the cycle's clock {on_cycle:.3f}, "
                  "own clock at phases 0, 1/8, …: "
                  + ", ".join(f"{w:.3f}" for w in worst))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "scenarios/programs/pick_place_program.yaml")
