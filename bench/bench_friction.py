"""Friction identification on simulated logs: how well the lab workflow recovers friction.

The true robot is the simplified IRB 1600 with Stribeck friction (stiction) at levels
20 %, −20 %, 15 % off the default model's. Constant-velocity experiments (thesis eq. 4.1,
joints 1–3, 9 speeds from 0.03 to 1.2 rad/s, ±) are run by the closed-loop simulator
with encoder noise (20 µrad) and torque noise (1 N·m), logged to CSV *without* velocity
columns (differentiated by Savitzky–Golay), read back and identified with both gravity
treatments. Printed: true vs identified parameters (Coulomb + viscous, Stribeck),
residuals, standard errors; a torque-noise sweep; timings. Writes the friction YAML and
the friction-map figure (thesis figures 4.2–4.4) to bench/results/.

Run: .venv/bin/python bench/bench_friction.py  (writes bench/results/friction.json)
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from joulepath.friction import CoulombViscous, Stribeck
from joulepath.identification import (
    design_experiments,
    identify_friction,
    read_log_csv,
    simulate_experiments,
)
from joulepath.robots import irb1600
from joulepath.simulation import SensorNoise, perturbed_robot

RESULTS = Path(__file__).resolve().parent / "results"
POSE = np.array([0.0, 0.3, 0.2])
SPEEDS = [0.03, 0.06, 0.1, 0.2, 0.35, 0.5, 0.7, 0.9, 1.2]


def err(a: float, b: float) -> float:
    return 100.0 * (a - b) / b


def main() -> None:
    RESULTS.mkdir(parents=True, exist_ok=True)
    model = irb1600(simplified=True)
    true = perturbed_robot(irb1600(simplified=True, friction="stribeck"),
                           friction_scale=[1.2, 0.8, 1.15])
    truth = [f for f in true.friction if isinstance(f, Stribeck)]
    assert len(truth) == 3
    report: dict[str, Any] = {"true": {n: f.to_dict() for n, f in
                                       zip(true.joint_names, truth, strict=True)}}
    plan = design_experiments(model, [0, 1, 2], SPEEDS, pose=POSE, travel=1.0)
    report["experiments"] = {"count": len(plan.experiments), "duration_s": plan.duration}
    print(f"plan: {len(plan.experiments)} experiments, {plan.duration:.0f} s of robot time")
    scratch = Path(tempfile.mkdtemp(prefix="joulepath_friction_"))
    plan.write_csv(scratch / "friction_experiments.csv")  # the trajectory to run on a robot

    t0 = time.perf_counter()
    log = simulate_experiments(plan, model, plant=true, include_qd=False,
                               noise=SensorNoise(encoder=2e-5, torque=1.0, seed=11))
    t_sim = time.perf_counter() - t0
    path = scratch / "friction_log.csv"
    log.write_csv(path, include_qd=False)
    t0 = time.perf_counter()
    log = read_log_csv(path)
    t_read = time.perf_counter() - t0
    print(f"simulated logs: {log.t.shape[0]} samples in {t_sim:.1f} s; CSV read in "
          f"{t_read:.2f} s")
    report["timing_s"] = {"simulate": t_sim, "read_csv": t_read}

    for gravity in ("symmetric", "model"):
        t0 = time.perf_counter()
        ident = identify_friction(log, model, gravity=gravity, order=5)
        t_id = time.perf_counter() - t0
        report["timing_s"][f"identify_{gravity}"] = t_id
        print(f"\n== gravity = {gravity} (identification {t_id:.2f} s)")
        print("  joint  | Coulomb+viscous, all points   | C+V, |v| ≥ 0.2 rad/s        | "
              "Stribeck fit (fc, fs, vs, fv)            | true (fc, fs, vs, fv)")
        rows: dict[str, Any] = {}
        for jf, tf in zip(ident.joints, truth, strict=True):
            cv = jf.coulomb_viscous
            fast = CoulombViscous.fit(jf.velocity, jf.torque, min_speed=0.2)
            st = jf.stribeck
            rows[jf.name] = {
                "cv": {"fc": cv.model.fc, "fv": cv.model.fv, "stderr": cv.stderr,
                       "fc_err_pct": err(cv.model.fc, tf.fc), "fv_err_pct": err(cv.model.fv, tf.fv),
                       "residual_rms": cv.residual_rms},
                "cv_fast": {"fc": fast.model.fc, "fv": fast.model.fv,
                            "fc_err_pct": err(fast.model.fc, tf.fc),
                            "fv_err_pct": err(fast.model.fv, tf.fv)},
                "stribeck": None if st is None else {
                    **{k: getattr(st.model, k) for k in ("fc", "fs", "vs", "fv")},
                    "stderr": st.stderr, "residual_rms": st.residual_rms},
                "polynomial_residual_rms": None if jf.polynomial is None else
                jf.polynomial.residual_rms,
                "points": int(jf.velocity.shape[0]), "notes": list(jf.notes)}
            stxt = "-" if st is None else (f"{st.model.fc:6.2f} {st.model.fs:6.2f} "
                                           f"{st.model.vs:6.3f} {st.model.fv:6.2f}")
            print(f"  {jf.name} | {cv.model.fc:6.2f} ({err(cv.model.fc, tf.fc):+5.1f} %) "
                  f"{cv.model.fv:5.2f} ({err(cv.model.fv, tf.fv):+5.1f} %) | "
                  f"{fast.model.fc:6.2f} ({err(fast.model.fc, tf.fc):+5.1f} %) "
                  f"{fast.model.fv:5.2f} ({err(fast.model.fv, tf.fv):+5.1f} %) | {stxt:34s} | "
                  f"{tf.fc:6.2f} {tf.fs:6.2f} {tf.vs:6.3f} {tf.fv:6.2f}")
        report[gravity] = rows
        if gravity == "symmetric":
            ident.write_yaml(RESULTS / "friction_identified.yaml", "stribeck")
            from joulepath.identification.plots import plot_friction_map

            plot_friction_map(ident, RESULTS / "friction_map.png")

    print("\n== torque-noise sweep (symmetric gravity, C+V fit on |v| ≥ 0.2 rad/s): "
          "worst |error| over joints 1-3")
    sweep = []
    fast_plan = design_experiments(model, [0, 1, 2], [0.2, 0.35, 0.5, 0.7, 0.9, 1.2],
                                   pose=POSE, travel=1.0)
    for sigma in (0.5, 2.0, 5.0):
        lg = simulate_experiments(fast_plan, model, plant=true, include_qd=False,
                                  noise=SensorNoise(encoder=2e-5, torque=sigma, seed=5))
        ident = identify_friction(lg, model, gravity="symmetric", order=3)
        e_fc = max(abs(err(jf.coulomb_viscous.model.fc, tf.fc))
                   for jf, tf in zip(ident.joints, truth, strict=True))
        e_fv = max(abs(err(jf.coulomb_viscous.model.fv, tf.fv))
                   for jf, tf in zip(ident.joints, truth, strict=True))
        sweep.append({"torque_noise": sigma, "fc_err_pct": e_fc, "fv_err_pct": e_fv})
        print(f"  σ_τ = {sigma:3.1f} N·m: fc {e_fc:.2f} %, fv {e_fv:.2f} %")
    report["noise_sweep"] = sweep
    (RESULTS / "friction.json").write_text(json.dumps(report, indent=2, default=float))
    print(f"\nwrote {RESULTS / 'friction.json'}, friction_identified.yaml, friction_map.png")


if __name__ == "__main__":
    main()
