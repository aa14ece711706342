"""Time-optimal with jerk limits: what each candidate method costs (issue 17).

IRB 1600 6-DOF thesis circle with the 100 mm tool, cyclic, δ = 0.01 m/s, the robot's
jerk limits, all other limits on; whole ``time_optimal.solve()`` with its verification,
against toppra's raw TOPP-RA (velocity + acceleration, no jerk) timed in the same run,
medians over ``--repeats``:

* ``toppra raw`` and ``time_optimal`` without jerk (the start every variant shares);
* the banded jerk-limited minimum time (``timelaw/solvers/_time_ipm.py``) as it was (TOPP-RA
  slowed uniformly as the start of every round, all torque/acceleration rows, cyclic
  speed to 1e-10) and with each change switched on in turn: the smoothed start, restarts
  from the last answer, row screening (main before the toppspeed branch), the cyclic
  end speed from the controllable sets, the interior rows preset from TOPP-RA, the
  bracketed coarse start search (= the default), and, for the record, spreading each
  tightening over ±5 nodes (one round less, T higher);
* ``--slp``: the sequential-LP candidate (``timelaw/solvers/_jerk_slp.py``, HiGHS through
  scipy) from the same TOPP-RA profile, at ``--slp-n`` grid points (slow);
* ``--reference``: the IPOPT post-pass (``_topp_finish.JERK_FAST = False``);
* ``--growth 250,500,…``: the default at several N, each with toppra raw at that N.

Every profile is re-checked by ``verify`` (sampled jerk at the controller rate).
Prints a table, writes bench/results/bench_topp3.json.

Run: PYTHONPATH=src .venv/bin/python bench/bench_topp3.py [--n 1000] [--repeats 3]
     [--slp] [--slp-n 250] [--reference] [--growth 250,500,1000,2000,4000,8000]
     [--pairs 5 [--no-old]] [--phases 7]
"""

from __future__ import annotations

import argparse
import json
import logging
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_jerk import problem  # noqa: E402
from bench_solver import median_time, toppra_raw  # noqa: E402

from joulepath.timelaw import CycleTime, Problem  # noqa: E402
from joulepath.timelaw.methods import _topp_finish, time_optimal  # noqa: E402
from joulepath.timelaw.solvers import _time_ipm, _topp_common  # noqa: E402
from joulepath.timelaw.verify import verify  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "bench" / "results"

#: (name, settings of _time_ipm and time_optimal) — cumulative, the last but one is the
#: default.
#: The switches of the toppspeed branch off: main as it was before it.
BEFORE_TOPPSPEED: dict[str, Any] = {"CYCLIC_FROM_SETS": False, "INTERIOR_PRESET": None,
                                    "SLOW_BRACKET": False, "START_TOL": 1e-4,
                                    "SPLICE_SETS": False}

#: The switches of this round (topp3) off: main before it.
BEFORE_TOPP3: dict[str, Any] = {"SCALED_ROWS": False, "DENSE_NATIVE_ORDER": False,
                                "JERK_DENSE_CHECK": True}

VARIANTS: list[tuple[str, dict[str, Any]]] = [
    ("IPM as before (TOPP-RA slowed, all rows)",
     {"SMOOTHED_START": False, "RESTART_FROM_ANSWER": False, "ROW_SCREEN": None,
      "TIGHTEN_SPREAD": 0, "JERK_CYCLIC_TOL": 1e-10, **BEFORE_TOPPSPEED, **BEFORE_TOPP3}),
    ("+ smoothed start", {"SMOOTHED_START": True}),
    ("+ restart from the last answer", {"RESTART_FROM_ANSWER": True}),
    ("+ coarse cyclic speed (1e-3)", {"JERK_CYCLIC_TOL": 1e-3}),
    ("+ row screening (main before toppspeed)", {"ROW_SCREEN": 0.5}),
    ("+ cyclic speed from the sets", {"CYCLIC_FROM_SETS": True}),
    ("+ interior rows preset", {"INTERIOR_PRESET": 0.9}),
    ("+ bracketed, coarse start search", {"SLOW_BRACKET": True, "START_TOL": 1e-2}),
    ("+ spliced backward passes (main before topp3)", {"SPLICE_SETS": True}),
    ("+ slow-downs by the rows' scaling law, dense check in native order",
     {"SCALED_ROWS": True, "DENSE_NATIVE_ORDER": True}),
    ("+ no dense check of TOPP-RA's start (default)", {"JERK_DENSE_CHECK": False}),
    ("default + tightening spread ±5 nodes", {"TIGHTEN_SPREAD": 5}),
]


def _module(key: str) -> Any:
    if key in ("JERK_CYCLIC_TOL", "SPLICE_SETS", "JERK_DENSE_CHECK"):
        return time_optimal
    if key in ("CYCLIC_FROM_SETS", "DENSE_NATIVE_ORDER"):
        return _topp_common
    return _time_ipm


def _set(settings: dict[str, Any]) -> None:
    for key, value in settings.items():
        setattr(_module(key), key, value)


def _defaults() -> dict[str, Any]:
    keys = ("SMOOTHED_START", "RESTART_FROM_ANSWER", "ROW_SCREEN", "TIGHTEN_SPREAD",
            "JERK_CYCLIC_TOL", *BEFORE_TOPPSPEED, *BEFORE_TOPP3)
    return {k: getattr(_module(k), k) for k in keys}


def _problems(n: int) -> tuple[Problem, Problem]:
    base = problem(False, n)
    return base, base.with_(jerk_max=base.robot.limits.jerk, cycle_time=CycleTime.free())


def _jerk_row(name: str, limited: Problem, repeats: int, t_raw: float) -> dict[str, Any]:
    t, all_t, sol = median_time(lambda: time_optimal.solve(limited), repeats)
    ver = verify(limited, sol.profile) if sol.ok and sol.profile is not None else None
    info = sol.info
    return {"case": name, "status": sol.status.value, "T_s": sol.cycle_time if sol.ok else None,
            "time_s": t, "time_s_all": all_t, "ratio_toppra": t / t_raw,
            "verified": None if ver is None else ver.passed,
            "rounds": info.get("jerk_rounds"),
            "round_iterations": info.get("jerk_round_iterations"),
            "ipm_time_s": info.get("jerk_ipm_time_s"),
            "t_start_s": info.get("t_jerk_slowed"), "jerk": info.get("jerk")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--slp", action="store_true", help="also the sequential-LP candidate")
    ap.add_argument("--slp-n", type=int, default=250)
    ap.add_argument("--reference", action="store_true", help="also the IPOPT post-pass")
    ap.add_argument("--growth", default="")
    ap.add_argument("--pairs", type=int, default=0,
                    help="only main before toppspeed, the default and the first version, "
                    "alternated this many times with toppra raw, with and without jerk "
                    "(bench/results/bench_topp3_pairs.json): fair under a drifting load")
    ap.add_argument("--no-old", action="store_true",
                    help="--pairs without the first version (slow)")
    ap.add_argument("--phases", type=int, default=0,
                    help="only the CPU time per phase of the jerk call, medians of this "
                    "many calls (bench/results/bench_topp3_phases.json)")
    ap.add_argument("--main", action="store_true",
                    help="--phases with this round's switches off (main before topp3)")
    ap.add_argument("--growth-only", action="store_true",
                    help="only the growth study (bench/results/bench_topp3_growth.json)")
    args = ap.parse_args()
    logging.getLogger("toppra").setLevel(logging.ERROR)
    default = _defaults()
    out: dict[str, Any] = {"bench": "topp3", "n": args.n, "repeats": args.repeats,
                           "rows": []}
    if args.growth_only:
        out = {"bench": "topp3_growth"}
        growth(args, out)
        return
    if args.pairs:
        pairs(args, default)
        return
    if args.phases:
        if args.main:
            _set(BEFORE_TOPP3)
        phases(args)
        _set(default)
        return
    table(args, out, default)
    growth(args, out)


def pairs(args: argparse.Namespace, default: dict[str, Any]) -> None:
    """main before toppspeed, the default and the first version alternated.

    Each round: toppra raw, then without jerk (before, default), then with jerk (before,
    default, and the first version unless ``--no-old``); wall and CPU time.
    """
    base, limited = _problems(args.n)
    free = base.with_(cycle_time=CycleTime.free())
    toppra_raw(base)
    before = {**default, **BEFORE_TOPPSPEED, **BEFORE_TOPP3}
    main_before = {**default, **BEFORE_TOPP3}
    cases: list[tuple[str, Problem, dict[str, Any]]] = [
        ("no_jerk_before", free, before), ("no_jerk_main", free, main_before),
        ("no_jerk_default", free, default),
        ("before", limited, before), ("main", limited, main_before),
        ("default", limited, default)]
    if not args.no_old:
        cases.append(("old", limited, {**default, **VARIANTS[0][1]}))
    times: dict[str, list[float]] = {"toppra_raw": [], **{c[0]: [] for c in cases}}
    cpu: dict[str, list[float]] = {k: [] for k in times}
    t_sol: dict[str, float] = {}
    for _name, p, settings in cases:  # warm up every path once
        _set(settings)
        time_optimal.solve(p)
    for _ in range(args.pairs):
        t0, c0 = time.perf_counter(), time.process_time()
        toppra_raw(base)
        times["toppra_raw"].append(time.perf_counter() - t0)
        cpu["toppra_raw"].append(time.process_time() - c0)
        for name, p, settings in cases:
            _set(settings)
            t0, c0 = time.perf_counter(), time.process_time()
            sol = time_optimal.solve(p)
            times[name].append(time.perf_counter() - t0)
            cpu[name].append(time.process_time() - c0)
            assert sol.ok and sol.profile is not None and verify(p, sol.profile).passed
            t_sol[name] = sol.cycle_time
    _set(default)
    med = {k: statistics.median(v) for k, v in times.items()}
    med_cpu = {k: statistics.median(v) for k, v in cpu.items()}
    out = {"bench": "topp3_pairs", "n": args.n, "pairs": args.pairs, "times_s": times,
           "cpu_s": cpu, "median_s": med, "median_cpu_s": med_cpu, "T_s": t_sol,
           "ratio_toppra": {k: med[k] / med["toppra_raw"] for k in med if k != "toppra_raw"},
           "ratio_toppra_cpu": {k: med_cpu[k] / med_cpu["toppra_raw"] for k in med_cpu
                                if k != "toppra_raw"},
           "speedup_jerk": med["before"] / med["default"],
           "speedup_no_jerk": med["no_jerk_before"] / med["no_jerk_default"],
           "speedup_jerk_vs_main_cpu": med_cpu["main"] / med_cpu["default"],
           "speedup_no_jerk_vs_main_cpu": med_cpu["no_jerk_main"] / med_cpu["no_jerk_default"]}
    print(json.dumps({k: out[k] for k in ("median_s", "median_cpu_s", "T_s", "ratio_toppra",
                                          "ratio_toppra_cpu", "speedup_jerk",
                                          "speedup_no_jerk", "speedup_jerk_vs_main_cpu",
                                          "speedup_no_jerk_vs_main_cpu")}, indent=1))
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "bench_topp3_pairs.json").write_text(json.dumps(out, indent=2))
    print(f"wrote {OUT / 'bench_topp3_pairs.json'}")


#: (label, module, function) timed by ``--phases``, inclusive of what each calls.
PHASES: list[tuple[str, Any, str]] = [
    ("TOPP-RA passes with the friction rows (settle)", time_optimal, "settle"),
    ("dense interior check (refine_interior)", time_optimal, "refine_interior"),
    ("jerk stage (jerk_post_pass)", _topp_finish, "jerk_post_pass"),
    ("  smoothed start (smoothed_start)", _time_ipm, "smoothed_start"),
    ("  uniform slow-downs (slowed_to_rows, also inside the start)", _time_ipm,
     "slowed_to_rows"),
    ("  banded interior-point solves (_solve)", _time_ipm, "_solve"),
    ("  sampled-jerk check (jerk.tighten)", _time_ipm.jerk, "tighten"),
    ("pricing and verification (evaluate)", _topp_finish, "evaluate"),
]


def phases(args: argparse.Namespace) -> None:
    """CPU time per phase of the jerk-limited call (PHASES), medians of ``--phases`` calls.

    Each phase is timed inclusively with ``time.process_time`` around the named
    function; toppra raw and the whole call are timed in the same loop.
    """
    base, limited = _problems(args.n)
    acc: dict[str, float] = {}

    def timed(label: str, fn: Any) -> Any:
        def run(*a: Any, **k: Any) -> Any:
            c0 = time.process_time()
            try:
                return fn(*a, **k)
            finally:
                acc[label] = acc.get(label, 0.0) + time.process_time() - c0
        return run

    saved = [(mod, name, getattr(mod, name)) for _, mod, name in PHASES]
    for label, mod, name in PHASES:
        setattr(mod, name, timed(label, getattr(mod, name)))
    try:
        toppra_raw(base)
        time_optimal.solve(limited)
        raw, whole, per = [], [], []
        sol = None
        for _ in range(args.phases):
            c0 = time.process_time()
            toppra_raw(base)
            raw.append(time.process_time() - c0)
            acc.clear()
            c0 = time.process_time()
            sol = time_optimal.solve(limited)
            whole.append(time.process_time() - c0)
            per.append(dict(acc))
    finally:
        for mod, name, fn in saved:
            setattr(mod, name, fn)
    assert sol is not None and sol.ok
    med = statistics.median
    out = {"bench": "topp3_phases", "n": args.n, "calls": args.phases,
           "toppra_raw_cpu_s": med(raw), "whole_cpu_s": med(whole),
           "ratio_toppra_cpu": med(whole) / med(raw), "T_s": sol.cycle_time,
           "round_iterations": sol.info.get("jerk_round_iterations"),
           "phases_cpu_s": {label: med(p.get(label, 0.0) for p in per)
                            for label, _, _ in PHASES}}
    print(f"N = {args.n}: toppra raw {1e3 * out['toppra_raw_cpu_s']:.1f} ms CPU, whole call "
          f"{1e3 * out['whole_cpu_s']:.1f} ms ({out['ratio_toppra_cpu']:.1f}×), T "
          f"{sol.cycle_time!r} s, IPM iterations {out['round_iterations']}")
    for label, t in out["phases_cpu_s"].items():
        print(f"  {label:62} {1e3 * t:7.1f} ms  ({100 * t / out['whole_cpu_s']:4.1f} %)")
    OUT.mkdir(parents=True, exist_ok=True)
    name = "bench_topp3_phases_main.json" if args.main else "bench_topp3_phases.json"
    (OUT / name).write_text(json.dumps(out, indent=2))
    print(f"wrote {OUT / name}")


def table(args: argparse.Namespace, out: dict[str, Any], default: dict[str, Any]) -> None:
    """The comparison table at N = args.n (see the module docstring)."""
    base, limited = _problems(args.n)
    toppra_raw(base)  # imports, first call
    t_raw, raw_all, t_tp = median_time(lambda: toppra_raw(base), max(5, args.repeats))
    out.update(toppra_raw_s=t_raw, toppra_raw_s_all=raw_all, toppra_raw_T_s=t_tp)
    print(f"N = {args.n}; toppra raw (v + a, no jerk): {1e3 * t_raw:.1f} ms, T {t_tp:.5f} s")
    free = base.with_(cycle_time=CycleTime.free())
    t_nj, nj_all, nj = median_time(lambda: time_optimal.solve(free), args.repeats)
    out["rows"].append({"case": "time_optimal without jerk", "T_s": nj.cycle_time,
                        "time_s": t_nj, "time_s_all": nj_all, "ratio_toppra": t_nj / t_raw})
    print(f"{'case':44} {'T [s]':>11} {'time [s]':>9} {'× toppra':>9}  rounds / IPM iterations")
    print(f"{'time_optimal without jerk':44} {nj.cycle_time:11.6f} {t_nj:9.3f} "
          f"{t_nj / t_raw:9.1f}")
    for name, settings in VARIANTS:
        _set(settings)
        row = _jerk_row(name, limited, args.repeats, t_raw)
        out["rows"].append(row)
        print(f"{name:44} {row['T_s']:11.8f} {row['time_s']:9.3f} {row['ratio_toppra']:9.1f}"
              f"  {row['rounds']} / {row['round_iterations']} (start T "
              f"{row['t_start_s']:.4f} s, verified {row['verified']})", flush=True)
    _set(default)
    if args.reference:
        _topp_finish.JERK_FAST = False
        t_ref, _, ref = median_time(lambda: time_optimal.solve(limited), 1)
        _topp_finish.JERK_FAST = True
        out["rows"].append({"case": "IPOPT post-pass", "T_s": ref.cycle_time if ref.ok else None,
                            "time_s": t_ref, "ratio_toppra": t_ref / t_raw})
        print(f"{'IPOPT post-pass':44} {ref.cycle_time:11.8f} {t_ref:9.3f} "
              f"{t_ref / t_raw:9.1f}", flush=True)
    if args.slp:
        from joulepath.timelaw.solvers._jerk_slp import jerk_slp

        b_s, l_s = _problems(args.slp_n)
        t_raw_s, _, _ = median_time(lambda: toppra_raw(b_s), 5)
        plain = time_optimal.solve(b_s.with_(cycle_time=CycleTime.free()))
        fast = time_optimal.solve(l_s)
        slp_free = l_s.with_(energy_model=_time_ipm.CycleTimeObjective())
        assert plain.profile is not None
        t0 = time.perf_counter()
        prof, info = jerk_slp(slp_free, plain.profile)
        t_slp = time.perf_counter() - t0
        ok = prof is not None and verify(l_s, prof).passed
        out["slp"] = {"N": args.slp_n, "toppra_raw_s": t_raw_s, "slp_only_s": t_slp,
                      "ratio_toppra": t_slp / t_raw_s, "T_s": None if prof is None
                      else prof.cycle_time, "default_T_s": fast.cycle_time,
                      "verified": ok, "lps": info.get("jerk_lp"),
                      "rows_max": info.get("jerk_lp_rows"), "rounds": info.get("jerk_rounds")}
        print(f"SLP at N = {args.slp_n} (the jerk step alone, from TOPP-RA): {t_slp:.2f} s "
              f"= {t_slp / t_raw_s:.0f}× toppra raw, T {out['slp']['T_s']} s (default "
              f"method {fast.cycle_time:.6f} s), {info.get('jerk_lp')} LPs, verified {ok}",
              flush=True)


def growth(args: argparse.Namespace, out: dict[str, Any]) -> None:
    """The default method at the grid sizes of ``--growth``; writes the JSON."""
    if args.growth:
        rows = []
        for n in (int(x) for x in args.growth.split(",")):
            b_n, l_n = _problems(n)
            toppra_raw(b_n)
            t_rn, _, _ = median_time(lambda b_n=b_n: toppra_raw(b_n), 3)
            c0 = time.process_time()
            for _ in range(3):
                toppra_raw(b_n)
            c_rn = (time.process_time() - c0) / 3
            c0 = time.process_time()
            r = _jerk_row(f"default N = {n}", l_n, 1, t_rn)
            # CPU of the call and its verify re-check (_jerk_row runs both)
            c_jn = time.process_time() - c0
            r.update(N=n, toppra_raw_s=t_rn, toppra_raw_cpu_s=c_rn)
            rows.append(r)
            print(f"growth N = {n:5d}: {r['time_s']:7.2f} s ({r['ratio_toppra']:5.1f}× toppra "
                  f"raw {1e3 * t_rn:.0f} ms), T {r['T_s']}, {r['rounds']} rounds "
                  f"{r['round_iterations']}, verified {r['verified']}; CPU with the check "
                  f"{c_jn:.3f} s, toppra raw {1e3 * c_rn:.1f} ms CPU", flush=True)
            r["cpu_with_verify_s"] = c_jn
        pts = [(r["N"], r["time_s"]) for r in rows if r["verified"]]
        slope = float(np.polyfit(np.log([p[0] for p in pts]), np.log([p[1] for p in pts]),
                                 1)[0]) if len(pts) >= 2 else None
        cpts = [(r["N"], r["cpu_with_verify_s"]) for r in rows if r["verified"]]
        cslope = float(np.polyfit(np.log([p[0] for p in cpts]),
                                  np.log([p[1] for p in cpts]), 1)[0]) \
            if len(cpts) >= 2 else None
        out["growth"] = {"rows": rows, "exponent": slope, "exponent_cpu": cslope}
        print(f"growth exponent: {slope} (wall), {cslope} (CPU)")
    OUT.mkdir(parents=True, exist_ok=True)
    name = "bench_topp3_growth.json" if args.growth_only else "bench_topp3.json"
    (OUT / name).write_text(json.dumps(out, indent=2, default=str))
    print(f"wrote {OUT / name}")


if __name__ == "__main__":
    main()
