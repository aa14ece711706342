"""Time-optimal with jerk limits (time_optimal.solve, its own banded jerk-limited method).

* a rest-to-rest single-joint move against the closed-form minimum time of the
  jerk-limited 7-phase (double S) profile;
* the default method (smoothed TOPP-RA start, restarts from the last answer) against the
  IPOPT reference post-pass on the thesis circle: never slower beyond the tightening
  rounds' spread;
* the smoothed start: nowhere above the TOPP-RA profile, within every jerk row.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from joulepath import JointPath
from joulepath.path import Circle
from joulepath.robot import Robot
from joulepath.robot.limits import JointLimits
from joulepath.robots import irb1600
from joulepath.timelaw import CycleTime, Problem
from joulepath.timelaw.jerk import jerk_rows, jerk_utilisation
from joulepath.timelaw.methods import _topp_finish, time_optimal
from joulepath.timelaw.solvers import _time_ipm
from joulepath.timelaw.verify import verify


def _double_s(h: float, v: float, a: float, j: float) -> float:
    """Closed-form minimum time of a rest-to-rest move h with |q̇| ≤ v, |q̈| ≤ a, |q⃛| ≤ j.

    Seven phases (Biagiotti & Melchiorri §3.4) when v and a are both reached: jerk
    phases of a/j, constant acceleration up to v (v/a − a/j), cruise h/v − (v/a + a/j),
    the mirror image braking; T = h/v + v/a + a/j.
    """
    t_j = a / j
    t_a = v / a + t_j          # the whole acceleration phase
    t_v = h / v - t_a          # cruise
    assert v * j >= a * a and t_v > 0  # both limits reached
    return 2.0 * t_a + t_v


def _single_joint(n: int, v: float, a: float, j: float, dt_c: float) -> Problem:
    """Joint 1 of the 3-DOF IRB 1600 turns 1 rad (s = q_1), the others stand still."""
    base = irb1600(simplified=True)
    lim = base.limits
    limits = JointLimits(lim.q_min, lim.q_max, np.array([v, 10.0, 10.0]),
                         np.array([a, 100.0, 100.0]), np.full(3, 1e6),
                         jerk=np.array([j, 1e3, 1e3]))
    robot = Robot(**{**{f: getattr(base, f) for f in ("bare_model", "friction", "name",
                                                      "position_only")},
                     "limits": limits, "sample_time": dt_c})
    # graded towards the rest ends, where the first jerk phase covers only j t³/6
    s = 0.5 * (1.0 - np.cos(np.pi * np.linspace(0.0, 1.0, n)))
    e = np.array([1.0, 0.0, 0.0])
    jp = JointPath(s, s[:, None] * e, np.tile(e, (n, 1)), np.zeros((n, 3)))
    return Problem.from_path(robot, jp, boundary="rest", jerk_max=limits.jerk,
                             cycle_time=CycleTime.free())


def test_time_optimal_with_jerk_approaches_the_double_s_profile() -> None:
    # v = 0.8 rad/s, a = 1.5 rad/s², j = 8 rad/s³: T* = 1.25 + 0.5333 + 0.1875 s.
    # With piecewise-constant s̈ q̈ changes only by jumps at nodes (seen as jump/Δt_c),
    # so the grid's optimum lies above T* by an error falling like 1/N (tests/
    # test_jerk_fast.py measured +7.2 / +3.4 / +0.3 % at N = 100 / 200 / 400), and
    # below it by no more than the sampled check's slack (jerk ≤ 1.005 × the limit).
    t_star = _double_s(1.0, 0.8, 1.5, 8.0)
    assert t_star == pytest.approx(1.0 / 0.8 + 0.8 / 1.5 + 1.5 / 8.0, rel=1e-12)
    errors = []
    for n in (100, 200):
        p = _single_joint(n, 0.8, 1.5, 8.0, 0.02)
        sol = time_optimal.solve(p)
        assert sol.ok, sol.reason
        assert sol.profile is not None and verify(p, sol.profile).passed
        err = sol.cycle_time / t_star - 1.0
        assert -0.01 <= err <= 10.0 / n, (n, sol.cycle_time, t_star)
        errors.append(err)
    assert errors[1] < errors[0]


def test_rest_to_rest_start_ramps_from_the_rests_near_the_double_s_time() -> None:
    # TOPP-RA's profile leaves a rest at its full acceleration: the rest rows (the jump
    # over one controller sample) miss by ~25×, and slowed uniformly until they hold it
    # takes 2.8 × T* (the closed-form double-S time). Capped by jerk-limited ramps from
    # both rests (RAMPED_START), the start lies below TOPP-RA's, meets every jerk row and
    # rests at both ends, within 1.6 × T*.
    from joulepath.timelaw.solvers import banded_ipm

    t_star = _double_s(1.0, 0.8, 1.5, 8.0)
    for n in (100, 200):
        p = _single_joint(n, 0.8, 1.5, 8.0, 0.02)
        plain = time_optimal.solve(p.with_(jerk_max=None))
        assert plain.profile is not None
        free = p.with_(energy_model=_time_ipm.CycleTimeObjective())
        start, _, ramped = _time_ipm.smoothed_start(free, plain.profile,
                                                    banded_ipm.Structure(free))
        assert start is not None and ramped
        assert start.b[0] == 0.0 and start.b[-1] == 0.0
        assert np.all(start.b <= plain.profile.b * (1.0 + 1e-12))
        assert float(jerk_utilisation(free, np.sqrt(start.b)).max()) <= 0.99 + 1e-12
        assert t_star < start.cycle_time <= 1.6 * t_star
        slowed = _time_ipm.slowed_to_rows(free, plain.profile)
        assert slowed is not None and slowed.cycle_time > 2.5 * t_star


@pytest.fixture(scope="module")
def circle(jerk_circle: Problem) -> Problem:
    return jerk_circle.with_(cycle_time=CycleTime.free())


def test_default_method_matches_the_ipopt_post_pass(circle: Problem,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    fast = time_optimal.solve(circle)
    assert fast.ok, fast.reason
    assert fast.profile is not None and verify(circle, fast.profile).passed
    monkeypatch.setattr(_topp_finish, "JERK_FAST", False)
    ref = time_optimal.solve(circle)
    assert ref.ok, ref.reason
    assert ref.profile is not None and verify(circle, ref.profile).passed
    # Both minimise T over the same grid and rows to 1e-9 (IPOPT) / 1e-6 (the banded
    # solver's acceptable level); the sampled-jerk tightening then scales rows by
    # 0.99 / ratio around each window found above the limit, and which windows are
    # found depends on each solver's intermediate answers. A different round costs at
    # most the 1 % of a rescaled node row spread over a few nodes: 1e-3 of T.
    assert fast.cycle_time <= ref.cycle_time * (1.0 + 1e-3)
    assert fast.cycle_time >= ref.cycle_time * (1.0 - 1e-3)


def test_smoothed_start_lies_below_toppra_and_meets_the_jerk_rows(circle: Problem) -> None:
    plain = time_optimal.solve(circle.with_(jerk_max=None))
    assert plain.profile is not None
    from joulepath.timelaw.solvers import banded_ipm

    free = circle.with_(energy_model=_time_ipm.CycleTimeObjective())
    st = banded_ipm.Structure(free, {("torque", j) for j in range(3)}
                              | {("acceleration", j) for j in range(3)})
    start, _, _ = _time_ipm.smoothed_start(free, plain.profile, st)
    assert start is not None
    # a uniform slow-down of a profile that lies below TOPP-RA's everywhere
    assert np.all(start.b <= plain.profile.b * (1.0 + 1e-12))
    assert float(jerk_utilisation(free, np.sqrt(start.b)).max()) <= 0.99 + 1e-12
    # never slower than the plain uniform slow-down (a candidate of the search)
    plain_slowed = _time_ipm.slowed_to_rows(free, plain.profile)
    assert plain_slowed is not None
    assert start.cycle_time <= plain_slowed.cycle_time * (1.0 + 1e-12)


def test_glue_bead_with_jerk_stays_in_its_band() -> None:
    # The band's floor: every start slowed uniformly leaves the band; the method starts
    # from the industrial law inside it. Oracles: the independent verification (band and
    # sampled jerk at the controller rate) and TOPP-RA without jerk (a relaxation: the
    # jerk-limited T can only be longer).
    from pathlib import Path

    from joulepath.scenario.load import build, load_scenario

    root = Path(__file__).resolve().parents[1] / "scenarios"
    sc = load_scenario(root / "glue_bead.yaml", ["limits.jerk=1.0", "grid=200"])
    p = build(sc, root).problem.with_(cycle_time=CycleTime.free())
    sol = time_optimal.solve(p)
    assert sol.ok, sol.reason
    assert sol.profile is not None
    ver = verify(p, sol.profile)
    assert ver.passed, ver.violations
    assert ver.path["band_holds"] == 1.0
    plain = time_optimal.solve(p.with_(jerk_max=None))
    assert plain.ok
    assert sol.cycle_time >= plain.cycle_time * (1.0 - 1e-9)


def test_band_ramp_with_jerk_is_the_industrial_s_curve_not_the_conservative_length(
) -> None:
    # The floor's ramp at each stop: the industrial law's distance to the band's minimum
    # (+2 %). Oracles: the conservative S-curve length it replaces (half the path jerk:
    # longer), the jerk-limited time-optimal law without the floor (reaches the band
    # sooner, so the floor is reachable), the industrial law with the floor (verified,
    # band held, not pulled up: the same duration as without the floor).
    from pathlib import Path

    from joulepath.scenario.load import build, load_scenario
    from joulepath.timelaw.methods import industrial, topp
    from joulepath.timelaw.path_box import jerk_ramp_length

    root = Path(__file__).resolve().parents[1] / "scenarios"
    sc = load_scenario(root / "glue_bead.yaml", ["limits.jerk=1.0", "grid=150"])
    p = build(sc, root).problem.with_(cycle_time=CycleTime.free())
    box = p.path_box
    assert box is not None and box.ramps
    lengths = [hi - lo for lo, hi in box.ramps]
    v_min = float(np.max(box.band_min))
    bare = p.with_(path_box=box.with_floor(np.zeros(p.path.n), ()))
    fastest, _ = topp.topp(bare.with_(jerk_max=None), 0.0, 0.0)
    assert fastest is not None
    conservative = jerk_ramp_length(p, v_min, fastest.b)
    assert max(lengths) < conservative
    # every method reaches the band within the ramp: the time-optimal law first
    to = time_optimal.solve(bare)
    assert to.ok and to.profile is not None
    reach = np.sqrt(to.profile.b) >= v_min
    s = p.s
    assert s[int(np.argmax(reach))] - s[0] <= lengths[0]
    assert s[-1] - s[len(reach) - 1 - int(np.argmax(reach[::-1]))] <= lengths[1]
    # the industrial law fits: verified with the band, not pulled up by the floor
    speed = sc.industrial.speed
    ind = industrial.solve(p, speed=speed)
    assert ind.ok and ind.verification is not None and ind.verification.passed
    assert ind.verification.path["band_holds"] == 1.0
    ind_bare = industrial.solve(bare, speed=speed)
    assert ind.cycle_time == pytest.approx(ind_bare.cycle_time, rel=1e-9)


def test_interior_rows_written_from_the_start_give_the_same_optimum(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """TOPP-RA's interior rows preset (one solve) vs the solver's own add-and-resolve loop.

    The same NLP either way: T equal to the solver's tolerance, both verified, both by
    the banded solver (at N = 60 it converges in every round; measured 18/15/14
    iterations per round with the preset, 33/29/26 without).
    """
    from joulepath.timelaw.solvers import banded_ipm

    robot = irb1600(simplified=True)
    c = Circle(center=(0.60, 0.0, 0.13), radius=0.15, start=(0.75, 0.0, 0.13))
    circle = Problem.from_path(robot, JointPath.from_cartesian(robot, c, n=60),
                               boundary="cyclic", min_speed=0.01,
                               jerk_max=robot.limits.jerk, cycle_time=CycleTime.free())

    preset_cols: list[int] = []
    raw = banded_ipm._solve_rows

    def spy(*args: object, **kwargs: object) -> banded_ipm.Result:
        inner = kwargs.get("interior")
        if inner is not None:
            preset_cols.append(len(inner[1]))  # type: ignore[index]
        return raw(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(banded_ipm, "_solve_rows", spy)
    fast = time_optimal.solve(circle)
    assert preset_cols and preset_cols[0] > 0  # the preset was used
    monkeypatch.setattr(_time_ipm, "INTERIOR_PRESET", None)
    loop = time_optimal.solve(circle)
    assert fast.ok and loop.ok
    assert "jerk_fast_failed" not in fast.info and "jerk_fast_failed" not in loop.info
    assert fast.profile is not None and loop.profile is not None
    assert verify(circle, fast.profile).passed and verify(circle, loop.profile).passed
    assert fast.cycle_time == pytest.approx(loop.cycle_time, rel=1e-6)


def test_slow_down_bracket_finds_the_doubling_answer(circle: Problem,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    """The bracket by the rows' c²…c³ scaling vs doubling T from TOPP-RA's, same bisection."""
    plain = time_optimal.solve(circle.with_(jerk_max=None))
    assert plain.profile is not None
    fast = _time_ipm.slowed_to_rows(circle, plain.profile)
    monkeypatch.setattr(_time_ipm, "SLOW_BRACKET", False)
    ref = _time_ipm.slowed_to_rows(circle, plain.profile)
    assert fast is not None and ref is not None
    assert float(jerk_utilisation(circle, np.sqrt(fast.b)).max()) <= 0.99 + 1e-12
    assert fast.cycle_time == pytest.approx(ref.cycle_time, rel=2 * _time_ipm.SLOW_TOL)


@pytest.mark.parametrize("boundary", ["cyclic", "rest"])
def test_scaled_rows_follow_the_rows_of_the_scaled_profile(circle: Problem,
                                                           boundary: str) -> None:
    """The rows' c³ R + c² w(c x̄) J against jerk_utilisation of the profile sped up by c.

    Tightened rows (a random tenth of the nodes at 0.8) and both boundaries (rest ends:
    the q̈ jumps from standstill); c from a 10× slow-down to a 12× speed-up, across
    the window counts' integer steps (x = Δt_c/Δt is 0.14–0.20 at N = 40 and c = 1, so
    c = 6 and 12 put windows of one to three jumps on the grid).
    """
    plain = time_optimal.solve(circle.with_(jerk_max=None))
    assert plain.profile is not None
    prob = circle.with_(boundary=boundary)
    b = np.array(plain.profile.b)
    if boundary == "rest":
        b[[0, -1]] = 0.0
    prof = type(plain.profile)(plain.profile.s, b)
    rng = np.random.default_rng(1)
    scale = np.where(rng.random((prob.path.n, prob.robot.dof)) < 0.1, 0.8, 1.0)
    for sc in (None, scale):
        rows = _time_ipm.ScaledJerkRows(prob, np.sqrt(prof.b), sc)
        # the rows' layout (kinds, nodes, bounds) written at other speeds: the same parts
        other = jerk_rows(prob, np.sqrt(0.3 * prof.b + 0.01), scale=sc)
        laid = _time_ipm.ScaledJerkRows(prob, np.sqrt(prof.b), sc, layout=other)
        for c in (0.1, 0.37, 0.8, 1.0, 1.5, 6.0, 12.0):
            ref = float(jerk_utilisation(prob, np.sqrt(prof.scaled_to(prof.cycle_time / c).b),
                                         scale=sc).max())
            assert rows.utilisation(c) == pytest.approx(ref, rel=1e-12)
            assert laid.utilisation(c) == rows.utilisation(c)


def test_slow_down_from_scaled_rows_is_the_rows_own(circle: Problem,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """slowed_to_rows by the scaling law vs writing the rows for every trial: the same T."""
    plain = time_optimal.solve(circle.with_(jerk_max=None))
    assert plain.profile is not None
    fast = _time_ipm.slowed_to_rows(circle, plain.profile)
    monkeypatch.setattr(_time_ipm, "SCALED_ROWS", False)
    ref = _time_ipm.slowed_to_rows(circle, plain.profile)
    assert fast is not None and ref is not None
    # the bisection's decisions agree unless a trial lands within round-off of 0.99
    assert fast.cycle_time == pytest.approx(ref.cycle_time, rel=1e-12)


def test_jerk_stage_from_toppra_without_its_dense_check_gives_the_same_optimum(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """TOPP-RA's profile with and without its dense interior check as the jerk stage's start.

    3-DOF circle at N = 30, where the dense check asks TOPP-RA for three more rounds of
    interior rows: the jerk stage writes the interior rows itself, so the optimum is the
    same to the banded solver's tolerance, both verified, both above the minimum time
    without jerk (a relaxation). Measured 8e-10 apart under numpy's AVX-512, AVX2 and
    baseline kernels (NPY_DISABLE_CPU_FEATURES); before a failed round was retried from
    TOPP-RA's slowed profile, one start or the other stalled in the third round,
    depending on the CPU, and IPOPT's post-pass ended 0.38 % higher.
    """
    robot = irb1600(simplified=True)
    c = Circle(center=(0.60, 0.0, 0.13), radius=0.15, start=(0.75, 0.0, 0.13))
    prob = Problem.from_path(robot, JointPath.from_cartesian(robot, c, n=30),
                             boundary="cyclic", min_speed=0.01,
                             jerk_max=robot.limits.jerk, cycle_time=CycleTime.free())
    fast = time_optimal.solve(prob)
    monkeypatch.setattr(time_optimal, "JERK_DENSE_CHECK", True)
    checked = time_optimal.solve(prob)
    assert fast.ok and checked.ok
    assert fast.profile is not None and checked.profile is not None
    assert verify(prob, fast.profile).passed and verify(prob, checked.profile).passed
    assert fast.cycle_time == pytest.approx(checked.cycle_time, rel=1e-6)
    t_plain = time_optimal.solve(prob.with_(jerk_max=None)).cycle_time
    assert t_plain <= fast.cycle_time and t_plain <= checked.cycle_time


def _program_move(tmp_path: Any, name: str, n: int) -> Problem:
    """A move of pick_place_program.yaml with jerk on, its own time, parts of n points."""
    import shutil
    from pathlib import Path

    from joulepath.commands.program import program_baseline

    src = Path(__file__).resolve().parents[1] / "scenarios" / "programs"
    for f in src.iterdir():
        if f.is_file():
            shutil.copy(f, tmp_path / f.name)
    text = (src / "pick_place_program.yaml").read_text().splitlines()
    keep = [ln for ln in text if not ln.strip().startswith(("limits: {jerk: off}", "takt:"))]
    scn = tmp_path / "pick_place_program.yaml"
    scn.write_text("\n".join(keep) + "\n")
    _, bl = program_baseline(scn, grid=n)
    move = next(m for m in bl.moves if m.move.name == name)
    return move.problem.with_(cycle_time=CycleTime.free())


@pytest.mark.parametrize("one_sided", [False, True])
def test_a_program_fly_by_is_answered_by_the_banded_stage_at_ipopts_minimum_time(
        tmp_path: Any, monkeypatch: pytest.MonkeyPatch, one_sided: bool) -> None:
    # pick_place_program's first fly-by (air0 + the kept process1, lo = hi on its 30
    # nodes), parts of 30 points: with the secant rows (one_sided False) the first
    # barrier level needs more than the solver's 25 iterations from the uniform
    # slow-down, the error falling all the way; the old budget (and the start clipped
    # into the box alone) stagnated there and IPOPT answered. With the rates at the
    # nodes (the default) the rows differ and the old settings converge too. Oracle in
    # both: IPOPT's post-pass from the same TOPP-RA profile on the same rows (T within
    # 1e-6 or faster), the independent verification, the kept nodes exactly at their law.
    from joulepath.timelaw import jerk
    from joulepath.timelaw.methods import topp

    monkeypatch.setattr(jerk, "ONE_SIDED_RATES", one_sided)
    pr = _program_move(tmp_path, "air0+process1", 30)
    box = pr.path_box
    assert box is not None
    fixed = box.b_lo == box.b_hi
    assert fixed.sum() == 30 and not box.has_band
    plain = topp.solve(pr.with_(jerk_max=None))
    assert plain.profile is not None

    def no_planner(problem: Problem) -> None:
        raise AssertionError("the industrial start is tried on a box without a band")

    monkeypatch.setattr(_time_ipm, "_industrial_start", no_planner)
    with monkeypatch.context() as m:
        m.setattr(_time_ipm, "MU_BUDGET", None)
        m.setattr(_time_ipm, "JOIN_START", False)
        old, old_info = _time_ipm.jerk_time_optimal(pr, plain.profile)
    if not one_sided:
        assert old is None and "25 iterations at mu" in old_info["jerk"]
    fast, info = _time_ipm.jerk_time_optimal(pr, plain.profile)
    assert fast is not None, info["jerk"]
    ver = verify(pr, fast)
    assert ver.passed, ver.violations
    assert np.allclose(fast.b[fixed], box.b_lo[fixed], rtol=1e-12, atol=0.0)
    monkeypatch.setattr(_topp_finish, "JERK_FAST", False)
    ref, ref_info = _topp_finish.jerk_post_pass(pr, plain.profile)
    assert ref is not None and "IPOPT" in ref_info["jerk"]
    assert fast.cycle_time <= ref.cycle_time * (1.0 + 1e-6)


def test_the_joined_start_holds_a_fixed_runs_speed_until_the_start_reaches_it() -> None:
    # A start below a run of fixed nodes (lo = hi) on both sides of it. Oracles by
    # construction: the fixed nodes at their value; each free neighbour at
    # min(the run's edge value, top) until the first one the start reaches; every other
    # node the start clipped; nowhere above top or the cap; without fixed nodes, the clip.
    n = 12
    lo = np.full(n, 0.1)
    hi = np.full(n, 2.0)
    lo[[0, -1]] = hi[[0, -1]] = 0.0
    lo[5:8] = hi[5:8] = np.array([1.0, 1.1, 1.2])   # fixed: b = 1, 1.21, 1.44
    top = np.array([0.0, 0.5, 1.5, 2.0, 3.0, 1.0, 1.21, 1.44, 1.3, 2.5, 0.9, 0.0])
    b = 0.5 * top
    v = _time_ipm.joined_start(b, lo, hi, top)
    bj = v**2
    assert np.allclose(bj[5:8], [1.0, 1.21, 1.44], rtol=1e-14)
    # left of the run: hold 1.0 back while the start is below it (b = 1.5 at node 4)
    assert bj[4] == pytest.approx(1.5)            # the start already above: untouched
    # right: hold 1.44 capped by top (1.3 at node 8), node 9 reached (1.25 < 1.44 → 1.44)
    assert bj[8] == pytest.approx(1.3)
    assert bj[9] == pytest.approx(1.44)
    assert bj[10] == pytest.approx(0.9)           # min(1.44, top) = top
    assert bj[11] == 0.0
    assert np.all(bj <= np.maximum(top, lo**2) * (1 + 1e-14)) and np.all(bj <= hi**2 + 1e-14)
    np.testing.assert_allclose(bj[:4], np.clip(b[:4], lo[:4]**2, hi[:4]**2))
    free_lo = np.full(n, 0.1)
    free_lo[[0, -1]] = 0.0
    np.testing.assert_array_equal(_time_ipm.joined_start(b, free_lo, hi, top),
                                  np.clip(np.sqrt(b), free_lo, hi))
