"""Jerk limits on the fast path: the banded solver's jerk rows against their oracles.

* the row block (timelaw/solvers/_banded_jerk.py) against :func:`joulepath.timelaw.jerk.jerk_rows`
  (the formula the IPOPT reference and verify's model use) and finite differences;
* jerk-limited minimum time of a rest-to-rest single-joint move against the closed-form
  7-phase (double S) profile;
* the fast energy-optimal solve against the IPOPT reference on the same jerk rows
  (random joint paths);
* the fast jerk-limited answer against the DP certificate without jerk (a relaxation).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from joulepath import JointPath
from joulepath.energy import profile_energy
from joulepath.path import Circle
from joulepath.profile import Profile
from joulepath.robot import Robot
from joulepath.robot.limits import JointLimits
from joulepath.robots import irb1600
from joulepath.timelaw import CycleTime, Problem
from joulepath.timelaw.jerk import jerk_rows
from joulepath.timelaw.methods import energy_optimal, topp
from joulepath.timelaw.methods.tmin import minimum_time_of
from joulepath.timelaw.solvers import banded_ipm
from joulepath.timelaw.solvers._banded_jerk import JerkBlock
from joulepath.timelaw.solvers._nlp import PathNLP
from joulepath.timelaw.verify import verify


@pytest.fixture(scope="module")
def circle(jerk_circle: Problem) -> Problem:
    return jerk_circle


@pytest.mark.parametrize(("boundary", "speed"), [("cyclic", 0.3), ("rest", 0.3),
                                                  ("cyclic", 12.0), ("rest", 12.0)])
def test_jerk_block_is_jerk_rows_with_exact_derivatives(circle: Problem, boundary: str,
                                                        speed: float) -> None:
    # speed 0.3 m/s: intervals far longer than Δt_c; 12 m/s: Δt_c / Δt_k from 0.5 to 2,
    # where the jump counts of the window rows bend (jerk.window_high's kink at 1)
    p = circle.with_(boundary=boundary)
    rng = np.random.default_rng(3)
    v = rng.uniform(speed / 6.0, speed, p.path.n)
    if boundary == "rest":
        v[[0, -1]] = 0.0
    block = JerkBlock(p)
    got = block.values(v**2)
    rows = jerk_rows(p, v)
    assert {key for key in block.kinds} <= {(r.kind, r.joint) for r in rows} | {
        ("window_low", j) for j in range(p.robot.dof)}
    for j in range(p.robot.dof):
        # the same rows (the block packs the last interval's rate into window_low)
        mine = np.sort(np.concatenate([got[block.real[:, c], c] for c, key in
                                       enumerate(block.kinds) if key[1] == j]))
        want = np.sort(np.concatenate([np.asarray(r.expr) / r.bound for r in rows
                                       if r.joint == j]))
        # the same formula in another order: round-off of the row's largest terms
        np.testing.assert_allclose(mine, want, rtol=1e-12,
                                   atol=1e-14 * float(np.max(np.abs(want))))
    # derivatives in b = v² by central differences, at an inner anchor
    b = v**2
    ev = block.evaluate(b)
    assert ev.g is not None and ev.h is not None
    k = 7
    pairs = {(0, 0): 0, (0, 1): 1, (0, 2): 2, (1, 1): 3, (1, 2): 4, (2, 2): 5}
    for i in range(3):
        e = np.zeros_like(b)
        e[k + i] = 1e-6 * b[k + i]
        fd = (block.values(b + e)[k] - block.values(b - e)[k]) / (2 * e[k + i])
        np.testing.assert_allclose(ev.g[i][k], fd, rtol=1e-6, atol=1e-7 * np.max(np.abs(fd)))
        for j in range(i, 3):
            e = np.zeros_like(b)
            e[k + j] = 1e-5 * b[k + j]
            gp, gm = block.evaluate(b + e).g, block.evaluate(b - e).g
            assert gp is not None and gm is not None
            fd2 = (gp[i][k] - gm[i][k]) / (2 * e[k + j])
            np.testing.assert_allclose(ev.h[pairs[(i, j)]][k], fd2, rtol=1e-4,
                                       atol=1e-6 * (np.max(np.abs(fd2)) + 1e-12))
    # the dual-weighted Hessian sum the solver asks for (aggregated coefficients) is
    # the sum of the row Hessians just checked by differences, at every anchor
    wts = rng.standard_normal(ev.f.shape)
    for q, hq in enumerate(block.hessian_sum(b, wts)):
        want = np.sum(wts * ev.h[q], axis=1)
        np.testing.assert_allclose(hq, want, rtol=1e-10, atol=1e-12 * np.max(np.abs(want)))
    assert block.evaluate(b, hessian=False).h is None


def _double_s_time(h: float, v: float, a: float, j: float) -> float:
    """Minimum time of a rest-to-rest move of length h with |q̇| ≤ v, |q̈| ≤ a, |q⃛| ≤ j.

    The 7-phase (double S) profile (Biagiotti & Melchiorri, Trajectory Planning for
    Automatic Machines and Robots, §3.4), case where v and a are both reached.
    """
    assert v * j >= a * a  # a is reached: jerk phases a/j
    ta = a / j + v / a  # accelerating phase
    tv = h / v - ta  # cruise
    assert tv > 0
    return 2.0 * ta + tv


def _single_joint(n: int, dt_c: float) -> tuple[Problem, float]:
    """Joint 1 of the 3-DOF IRB 1600 moves 1 rad on a straight line in s, the others stand.

    v = 1 rad/s, a = 2 rad/s², j = 10 rad/s³ on joint 1 (torques unlimited); the grid
    is graded towards both rest ends (s = (1 − cos π u)/2): near rest the move covers
    j t³/6 in the first jerk phase, so a uniform grid would need thousands of points
    there.
    """
    base = irb1600(simplified=True)
    lim = base.limits
    limits = JointLimits(lim.q_min, lim.q_max, np.array([1.0, 10.0, 10.0]),
                         np.array([2.0, 100.0, 100.0]), np.full(3, 1e6),
                         jerk=np.array([10.0, 1e3, 1e3]))
    robot = Robot(**{**{f: getattr(base, f) for f in ("bare_model", "friction", "name",
                                                      "position_only")},
                     "limits": limits, "sample_time": dt_c})
    s = 0.5 * (1.0 - np.cos(np.pi * np.linspace(0.0, 1.0, n)))
    e = np.array([1.0, 0.0, 0.0])
    jp = JointPath(s, s[:, None] * e, np.tile(e, (n, 1)), np.zeros((n, 3)))
    p = Problem.from_path(robot, jp, boundary="rest", jerk_max=limits.jerk,
                          cycle_time=CycleTime.free())
    return p, _double_s_time(1.0, 1.0, 2.0, 10.0)


def test_jerk_limited_minimum_time_approaches_the_double_s_profile() -> None:
    # The discretisation keeps s̈ piecewise constant: q̈ changes only by jumps at the
    # nodes, which the controller (period Δt_c) sees as jerk jump/Δt_c, so on intervals
    # longer than Δt_c q̈ builds up more slowly than the jerk limit allows (jerk.py).
    # The grid's minimum time therefore lies above the continuous double S by an amount
    # that falls like 1/N (measured with Δt_c = 20 ms: +7.2 %, +3.4 %, +0.3 % at N = 100,
    # 200, 400), and below it by no more than the sampled check's slack (jerk within
    # 1.005 of the limit: T at least 0.995^(1/3) of it; 1 % allowed).
    errors = []
    for n in (100, 200):
        p, t_star = _single_joint(n, 0.02)
        sol = topp.solve(p)
        assert sol.ok, sol.reason
        assert sol.profile is not None and verify(p, sol.profile).passed
        assert "banded interior point" in str(sol.info["jerk"])
        err = sol.cycle_time / t_star - 1.0
        assert -0.01 <= err <= 10.0 / n, (n, sol.cycle_time, t_star)
        errors.append(err)
    assert errors[1] < errors[0]


def _random_path(seed: int, n: int) -> Problem:
    robot = irb1600(simplified=True)
    rng = np.random.default_rng(seed)
    pts = np.cumsum(rng.uniform(-0.4, 0.4, (4, 3)), axis=0) + np.array([0.0, -0.3, 0.2])
    jp = JointPath.from_waypoints(pts, n=n)
    return Problem.from_path(robot, jp, boundary="rest", jerk_max=robot.limits.jerk)


@settings(max_examples=2, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), factor=st.sampled_from([1.3, 2.0]))
def test_fast_jerk_solve_matches_ipopt_on_the_same_rows(seed: int, factor: float) -> None:
    base = _random_path(seed, 40)
    t_min = minimum_time_of(base, jerk=False).t_min
    assert t_min is not None
    p = base.with_(cycle_time=CycleTime.fixed(factor * t_min))
    lo, hi = PathNLP.speed_box(p)
    v0 = energy_optimal.initial_guess(p)
    st_ = banded_ipm.Structure(p, energy_optimal._all_rows(p))
    assert st_.jerk is not None and st_.jerk.r > 0
    res, _ = banded_ipm.solve_time_law(p, st_, v0, lo, hi, smoothing=energy_optimal.SMOOTHING)
    energy_optimal._accept_jerk(p, st_, res)
    ref = energy_optimal._solve_ipopt(p, jerk_fixed=(set(range(3)), np.ones((40, 3))))
    if not ref.ok:
        # the rows (not the sampled check) make the problem infeasible at this T: the
        # fast solver must not claim an answer that meets them
        assert not res.success or np.max(np.abs(st_.jerk.values(res.v**2))) > 1.0 - 1e-6
        return
    assert res.success, res.message
    v = res.v.copy()
    v[[0, -1]] = 0.0
    fast = profile_energy(p.dynamics, Profile(p.s, v**2), p.energy_model).total
    # same NLP, same rows: the fast optimum within the solvers' tolerances or lower
    assert fast <= ref.energy * (1.0 + 1e-6), (fast, ref.energy)
    t_fix = p.cycle_time.value
    assert t_fix is not None
    assert abs(st_.cycle_time(res.v) - t_fix) < 1e-6 * t_fix
    assert np.max(np.abs(st_.jerk.values(res.v**2))) <= 1.0 + 1e-6


def test_fast_jerk_call_matches_ipopt_on_the_same_rows(circle: Problem) -> None:
    # The whole fast call (its first solve stops at the |P| kinks' error floor, its
    # barrier ends at the jerk solves' level, trial points restored onto T = T_fix)
    # against the IPOPT reference with every jerk row written at the plain limits: the
    # fast answer holds every limit (verify, inside solve) and is no worse than the
    # reference's optimum of the same or a larger set of rows.
    t_min = minimum_time_of(circle, jerk=False).t_min
    assert t_min is not None
    p = circle.with_(cycle_time=CycleTime.fixed(1.25 * t_min))
    sol = energy_optimal.solve(p)
    assert sol.ok and sol.info.get("backend") == "fast", sol.info.get("fallback_reason")
    state = sol.info["ipm_state"]
    rows = ((set(state["jerk_joints"].tolist()), state["jerk_scale"]) if "jerk_scale" in state
            else (set(range(p.robot.dof)), np.ones((p.path.n, p.robot.dof))))
    ref = energy_optimal._solve_ipopt(p, jerk_fixed=rows)
    assert ref.ok, ref.reason
    assert sol.energy <= ref.energy * (1.0 + 1e-6), (sol.energy, ref.energy)
    assert abs(sol.cycle_time - p.cycle_time.value) <= 1e-6 * p.cycle_time.value  # type: ignore[operator]


def test_fast_jerk_answer_never_below_the_dp_relaxation(circle: Problem) -> None:
    t_min = minimum_time_of(circle, jerk=False).t_min
    assert t_min is not None
    p = circle.with_(cycle_time=CycleTime.fixed(1.3 * t_min))
    sol = energy_optimal.solve(p)
    assert sol.ok and sol.info.get("backend") == "fast", sol.info.get("fallback_reason")
    cert, out = energy_optimal.certified(p, sol, n_s=20, n_b=40)
    assert cert.nlp_J is not None
    # the DP without jerk limits bounds the jerk-limited problem from below
    assert cert.nlp_J >= cert.dp_dual_bound_J * (1.0 - 1e-9)
    assert cert.status in ("relaxation", "certified"), cert.message
    if cert.status == "relaxation":
        assert out.status == sol.status and "relaxation" in cert.message


def test_scenario_states_and_parses_the_jerk_setting() -> None:
    from types import SimpleNamespace

    from joulepath.errors import InvalidInput
    from joulepath.scenario import build
    from joulepath.scenario.load import jerk_limits, parse_scenario
    from joulepath.summary import jerk_setting

    def raw(jerk: object) -> dict[str, object]:
        limits = {} if jerk is None else {"jerk": jerk}
        return {"name": "jerk", "robot": {"builtin": "irb1600", "simplified": True},
                "path": {"segments": [{"circle": {"center": [0.6, 0.0, 0.13],
                                                  "radius": 0.15,
                                                  "start": [0.75, 0.0, 0.13]}}]},
                "boundary": "cyclic", "grid": 30, "limits": limits}

    built = build(parse_scenario(raw(None)))
    own = built.robot.limits.jerk
    assert own is not None and built.problem.jerk_max is not None  # on by default
    said = {}
    for jerk in (None, "off", False, "on", 0.5):
        sc = parse_scenario(raw(jerk))
        jerk_max = jerk_limits(sc, built.robot)
        want = {None: own, "off": None, False: None, "on": own, 0.5: 0.5 * own}[jerk]
        if want is None:
            assert jerk_max is None
        else:
            assert jerk_max is not None
            np.testing.assert_allclose(jerk_max, want)
        run = SimpleNamespace(problem=SimpleNamespace(jerk_max=jerk_max), robot=built.robot,
                              scenario=sc.model_dump(mode="json"))
        said[jerk] = jerk_setting(run)  # type: ignore[arg-type]
    # False: YAML's reading of an unquoted `jerk: off`
    assert said == {None: "on (robot estimate), the default",
                    "off": "off (limits: {jerk: off})", False: "off (limits: {jerk: off})",
                    "on": "on (robot estimate)", 0.5: "on (robot estimate × 0.5)"}
    for bad in (-1.0, 0.0, "sometimes"):
        with pytest.raises(InvalidInput, match="jerk"):
            parse_scenario(raw(bad))


def test_the_plain_jerk_rows_already_meet_the_sampled_check() -> None:
    # The thesis circle on a grid fine enough that a controller period (4.032 ms) spans
    # more than one interval (N = 300 at 1.25 T_min: Δt_c / Δt ≈ 1.1, windows holding
    # one or two jumps), where the per-interval rows before underestimated the sampled
    # jerk and the answer needed tightening rounds. The optimum of the plain rows (one
    # solve, rows at the limit, from the constant-speed start, as patient as energy_optimal's
    # retry) must pass
    # verify's independent sampled check while the jerk binds.
    robot = irb1600(simplified=True)
    c = Circle(center=(0.60, 0.0, 0.13), radius=0.15, start=(0.75, 0.0, 0.13))
    jp = JointPath.from_cartesian(robot, c, n=300)
    base = Problem.from_path(robot, jp, boundary="cyclic", min_speed=0.01,
                             jerk_max=robot.limits.jerk)
    t_min = minimum_time_of(base, jerk=False).t_min
    assert t_min is not None
    p = base.with_(cycle_time=CycleTime.fixed(1.25 * t_min))
    lo, hi = PathNLP.speed_box(p)
    start = banded_ipm.scaled_start(p, energy_optimal.initial_guess(p), lo, hi)
    st_ = banded_ipm.Structure(p, energy_optimal._all_rows(p))
    res, _ = banded_ipm.solve_time_law(p, st_, start, lo, hi,
                                       smoothing=energy_optimal.SMOOTHING,
                                       options=energy_optimal.PATIENT_OPTIONS)
    energy_optimal._accept_jerk(p, st_, res)
    assert res.success, res.message
    profile = Profile(p.s, np.maximum(res.v, 0.0) ** 2)
    assert np.median(robot.sample_time / profile.durations) > 1.0
    ver = verify(p, profile)
    assert ver.passed, ver.violations
    assert float(np.max(ver.utilisation["jerk"])) > 0.99  # the jerk limits bind


@pytest.mark.parametrize("n", [60, 240])
def test_node_rates_are_the_trajectorys_rate_of_acceleration_at_the_interval_ends(
        n: int) -> None:
    # Oracle: q̈(t) = q'(s) s̈ + q''(s) ṡ² of the executed law (Profile.state_at, exact
    # constant s̈ per interval) on the path's C² quintic interpolant, differentiated by a
    # central difference just inside each end of the first and the last interval, which
    # start and end at rest. There the 3 q'' ṡ a term dominates (a is large), and
    # node_rates agrees within a few per cent (its third derivative is the interval's
    # difference quotient of q''; mid-path, where ṡ³ q''' dominates, the interpolant's
    # own q''' varies by 3x inside an interval at N = 60, so no such check is made
    # there); the secant Δq̈/Δt, which the rows used before, misses the moving end by
    # about half (the rate there is twice the secant).
    from joulepath.timelaw.jerk import node_rates

    robot = irb1600(simplified=True)
    c = Circle(center=(0.60, 0.0, 0.13), radius=0.15, start=(0.75, 0.0, 0.13))
    jp = JointPath.from_cartesian(robot, c, n=n)
    v = 0.2 + 0.05 * np.sin(np.linspace(0.0, 3.0, n))
    v[[0, -1]] = 0.0
    prof = Profile(jp.s, v**2)
    ds = np.diff(jp.s)
    b = v**2
    a = (b[1:] - b[:-1]) / (2.0 * ds)
    times = prof.times

    def rate(t: float) -> np.ndarray:
        h = 1e-6 * (times[1] - times[0])
        s, sd, sdd = prof.state_at(np.array([t - h, t + h]))
        _, dq, ddq = jp.interpolate(s)
        qdd = dq * sdd[:, None] + ddq * sd[:, None] ** 2
        return np.asarray((qdd[1] - qdd[0]) / (2.0 * h))

    tol = 0.05 if n == 60 else 0.015
    for j in range(jp.dof):
        start, end = node_rates(jp.ddq[:, j], a, b, v, ds)
        acc_r = jp.dq[:-1, j] * a + jp.ddq[:-1, j] * b[:-1]
        acc_l = jp.dq[1:, j] * a + jp.ddq[1:, j] * b[1:]
        secant = (acc_l - acc_r) * (v[:-1] + v[1:]) / (2.0 * ds)
        for k in (0, n - 2):
            eps = 1e-3 * (times[k + 1] - times[k])
            for resting, mine, t in ((k == 0, start[k], times[k] + eps),
                                     (k == n - 2, end[k], times[k + 1] - eps)):
                want = rate(t)[j]
                if resting:
                    # ṡ = 0 at the rest end: no rate (the oracle's ṡ(eps) ≈ 0)
                    assert mine == 0.0
                    assert abs(want) <= 1e-2 * max(abs(start[k]), abs(end[k]), 1e-9)
                    continue
                assert abs(mine - want) <= tol * abs(want) + 1e-9, (j, k, mine, want)
        # the secant at the moving end of each rest interval: about half the rate
        for k, moving in ((0, end[0]), (n - 2, start[n - 2])):
            if abs(moving) > 1e-6:
                assert abs(secant[k] - moving) >= 0.3 * abs(moving)
