"""The jerk-limited industrial baseline (issue 17) against independent oracles.

Oracles: the closed-form duration of the rest-to-rest 7-phase s-curve, the independent
verification (:mod:`joulepath.timelaw.verify`), and finite differences of the exported
CSV samples at the controller rate.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from joulepath import JointPath, sample_trajectory
from joulepath.friction import CoulombViscous
from joulepath.report.export.csv_table import read_csv, write_csv
from joulepath.robots import irb1600
from joulepath.scenario.load import build, load_scenario
from joulepath.timelaw import CycleTime, Problem, Status
from joulepath.timelaw.methods import industrial
from joulepath.timelaw.methods._industrial_grid import ramp_from_rest, spread_min
from joulepath.timelaw.path_box import PathBox

ROOT = Path(__file__).resolve().parents[1]
#: Joint-space line: q(s) = Q0 + s D with |D| = 1, so q'' = q''' = 0 and the joint jerk is
#: D s⃛ alone; joint jerk limits J_j = J_PATH |D_j| make J_PATH the path jerk limit.
D = np.array([0.8, 0.5, -0.33]) / np.linalg.norm([0.8, 0.5, -0.33])
Q0 = np.array([0.0, 0.2, 0.1])
LENGTH, SPEED, ACC, J_PATH = 0.5, 0.3, 1.0, 4.0


def scurve_position(t: np.ndarray, v: float, a: float, j: float, length: float
                    ) -> tuple[np.ndarray, float]:
    """s(t) of the rest-to-rest 7-phase s-curve (acceleration reaching a) and its T.

    Jerk j for a/j, acceleration a for v/a − a/j, jerk −j for a/j; cruise at v; mirrored.
    T = L/v + v/a + a/j.
    """
    t1, t2 = a / j, v / a - a / j
    ta = 2 * t1 + t2
    total = length / v + ta
    s1, v1 = j * t1**3 / 6, j * t1**2 / 2
    s2, v2 = s1 + v1 * t2 + a * t2**2 / 2, v1 + a * t2

    def ramp(x: np.ndarray) -> np.ndarray:
        u, w = x - t1, x - t1 - t2
        return np.where(x <= t1, j * x**3 / 6, np.where(
            x <= t1 + t2, s1 + v1 * u + a * u**2 / 2,
            s2 + v2 * w + a * w**2 / 2 - j * w**3 / 6))

    mid = v * ta / 2 + v * (t - ta)
    s = np.where(t <= ta, ramp(t), np.where(t <= total - ta, mid,
                                             length - ramp(np.maximum(total - t, 0.0))))
    return s, total


def line_problem(jerk_scale: float) -> tuple[Problem, float]:
    """The joint line on a grid graded towards the rest ends, and the closed-form T.

    The nodes are the closed-form s-curve's positions every Δt_c / 4 in the ramps and
    every Δt_c in the cruise: intervals as long as a few controller samples at most, so
    that constant acceleration per interval can follow the continuous jerk.
    """
    robot = irb1600(simplified=True)
    dt = robot.sample_time
    _, total = scurve_position(np.zeros(1), SPEED, ACC, J_PATH, LENGTH)
    ta = SPEED / ACC + ACC / J_PATH
    t = np.concatenate([np.arange(0, ta, dt / 4), np.arange(ta, total - ta, dt),
                        np.arange(total - ta, total, dt / 4), [total]])
    s, _ = scurve_position(t, SPEED, ACC, J_PATH, LENGTH)
    s = np.unique(s)
    s = s[np.concatenate([[True], np.diff(s) > 1e-12])]
    s[-1] = LENGTH
    n = s.shape[0]
    jp = JointPath(s, Q0 + s[:, None] * D, np.tile(D, (n, 1)), np.zeros((n, 3)))
    return Problem.from_path(robot, jp, jerk_max=jerk_scale * J_PATH * np.abs(D)), total


def test_scurve_duration_matches_the_closed_form() -> None:
    # Joint jerk limits 20x what the path jerk needs: the law is the programmed s-curve.
    problem, total = line_problem(20.0)
    sol = industrial.solve(problem, speed=SPEED, acceleration=ACC, jerk=J_PATH)
    assert sol.status is Status.FEASIBLE, sol.reason
    assert sol.info["ramp"] == "scurve"  # the default with jerk limits
    # The grid law differs from the continuous s-curve in its first interval (constant
    # acceleration from rest) and in its last controller sample (constant deceleration
    # to rest, so that no acceleration step falls into the final, shorter sample
    # window): both are faster than the s-curve there, by less than 2 Δt_c together.
    dt = problem.robot.sample_time
    assert total - 2 * dt <= sol.cycle_time <= total + 1e-3 * total
    assert sol.info["ramp_time"] == pytest.approx(SPEED / ACC + ACC / J_PATH, rel=1e-6)


def test_binding_jerk_limits_give_the_closed_form_within_the_sample_rounding() -> None:
    # Joint jerk limits that allow exactly J_PATH along the line; no path jerk given: the
    # baseline takes it from the limits. No law with |s⃛| ≤ J_PATH, |s̈| ≤ A, ṡ ≤ v is
    # faster than the s-curve (up to the grid's ends, as above); the sampled jerk rounds
    # each of the four jerk phases to whole acceleration steps per controller sample,
    # which costs at most one sample each.
    problem, total = line_problem(1.0)
    sol = industrial.solve(problem, speed=SPEED, acceleration=ACC)
    assert sol.status is Status.FEASIBLE, sol.reason
    assert sol.verification is not None and sol.verification.passed
    assert sol.info["ramp_jerk"] == pytest.approx(J_PATH, rel=1e-6)
    dt = problem.robot.sample_time
    assert total - 2 * dt <= sol.cycle_time <= total + 4 * dt
    # the limit is used: the jerk reaches it
    assert sol.verification.utilisation["jerk"].max() > 0.95


@pytest.fixture(scope="module", params=["weld_seam", "glue_bead"])
def process(request: pytest.FixtureRequest) -> tuple[str, Problem]:
    sc = load_scenario(ROOT / "scenarios" / f"{request.param}.yaml", ["limits.jerk=1.0"])
    return request.param, build(sc, ROOT / "scenarios").problem


def test_process_scenarios_with_jerk_limits_pass(process: tuple[str, Problem],
                                                  tmp_path: Path) -> None:
    name, problem = process
    speed = {"weld_seam": 0.05, "glue_bead": 0.15}[name]
    sol = industrial.solve(problem.with_(cycle_time=CycleTime.free()), speed=speed)
    assert sol.status is Status.FEASIBLE, sol.reason
    assert sol.verification is not None and sol.verification.passed, sol.verification
    assert sol.info["ramp"] == "scurve"
    assert sol.info["peak_speed"] == pytest.approx(speed, rel=1e-6)
    # Re-evaluated from the exported CSV at the controller rate, independently of the
    # planner and of verify: difference quotients of the exported joint accelerations,
    # and third differences of the exported joint angles (jerk averaged over three
    # samples); the robot stands still before the start and after the end.
    assert sol.profile is not None
    traj = sample_trajectory(problem.dynamics, sol.profile)
    data = read_csv(write_csv(traj, problem.robot, tmp_path / "industrial.csv"))
    t = data["t"]
    dt = problem.robot.sample_time
    qdd = data["qdd"]
    regular = np.abs(np.diff(t) - dt) < 1e-9
    jerk = np.abs(np.diff(qdd, axis=0))[regular] / dt
    limit = problem.jerk_max
    assert limit is not None
    assert np.all(jerk <= limit * (1 + 5e-3))
    q = data["q"]
    n_reg = t.shape[0] if regular.all() else int(np.argmin(regular)) + 1
    q = np.concatenate([np.repeat(q[:1], 3, axis=0), q[:n_reg]])  # at rest before
    third = np.abs(np.diff(q, n=3, axis=0)) / dt**3
    assert np.all(third <= limit * (1 + 5e-3))
    # and at rest before the start: the first acceleration sample is a step from 0
    assert np.all(np.abs(qdd[0]) / dt <= limit * (1 + 5e-3))


def test_cycle_time_beyond_the_jerk_limit_names_joint_and_place() -> None:
    # Steady circling on a cyclic path: a cycle time whose constant speed breaks the
    # jerk limit q''' ṡ³ is infeasible, and the reason names the joint and the place.
    sc = load_scenario(ROOT / "scenarios" / "irb1600_circle.yaml",
                       ["limits.jerk=0.001", "grid=200"])
    problem = build(sc, ROOT / "scenarios").problem
    sol = industrial.solve(problem.with_(cycle_time=CycleTime.fixed(2.5)), speed=None)
    assert sol.status is Status.INFEASIBLE
    assert "jerk at constant speed limit of 'joint_" in sol.reason
    assert "at s = " in sol.reason


def test_rest_cycle_time_beyond_the_jerk_limit_names_joint_and_place() -> None:
    # (The process speed band is taken off: its cap would bind first.)
    # The weld seam's circular corner blends step the curvature: at any speed the joint
    # acceleration q'' ṡ² steps within one sample, so the jerk caps the speed there, and
    # a cycle time that needs more is refused with that cap named.
    sc = load_scenario(ROOT / "scenarios" / "weld_seam.yaml",
                       ["limits.jerk=1.0", "path.process_speed=null"])
    problem = build(sc, ROOT / "scenarios").problem
    sol = industrial.solve(problem.with_(cycle_time=CycleTime.fixed(1.0)), speed=None)
    assert sol.status is Status.INFEASIBLE
    assert "fastest achievable cycle time" in sol.reason
    assert "jerk at constant speed limit of 'joint_" in sol.reason
    assert "at s = " in sol.reason


def test_ramp_from_rest_survives_a_step_that_takes_longer_than_the_clock_resolves() -> None:
    # a first interval with an acceleration cap of 1e-300 m/s²: its time (~1e150 s) is
    # so large that t − Δt_c == t, which emptied the window of the nodes before and
    # crashed (min() of nothing) the pick-and-place program at its own jerk-limited time
    ds, dt_c, jerk = np.ones(3), 0.004, np.ones(4)
    b = ramp_from_rest(ds, 1.0, np.array([1e-300, 10.0, 10.0]), jerk, dt_c)
    assert b[0] == 0.0 and b[1] == pytest.approx(2e-300)
    # oracle, the jerk rule itself: a_k rises by at most J Δt_c over the node before
    a = np.diff(b[np.isfinite(b)]) / (2.0 * ds[: int(np.sum(np.isfinite(b))) - 1])
    assert np.all(np.diff(a) <= jerk[1:a.size] * dt_c * (1 + 1e-9))
    assert np.all(np.diff(b[np.isfinite(b)]) >= 0)


def test_value_spread_minimum_against_brute_force() -> None:
    # Each value held over its own distance (a speed cap over the path the averaged law
    # covers in τ at that speed), against painting every value's range by hand.
    rng = np.random.default_rng(5)
    for n in (1, 2, 7, 300):
        pos = np.cumsum(rng.uniform(1e-5, 1.0, n))
        x = rng.normal(size=n)
        for scale in (0.0, 0.4, 3.0, 1e3):
            radius = scale * rng.uniform(0.0, 1.0, n)
            want = x.copy()
            for k in range(n):
                lo = max(int(np.searchsorted(pos, pos[k] - radius[k])) - 1, 0)
                hi = min(int(np.searchsorted(pos, pos[k] + radius[k], "right")), n - 1)
                want[lo:hi + 1] = np.minimum(want[lo:hi + 1], x[k])
            np.testing.assert_array_equal(spread_min(pos, x, radius), want)


def test_scurve_law_regains_its_speed_between_two_slow_corners() -> None:
    # A 2 m joint line at 1 m/s, A = 4 m/s², J = 16 m/s³ (τ = A / J = 0.25 s), with two
    # 1 cm stretches capped at 0.05 m/s (tight corners) 1 m apart. The s-curve law runs
    # at its mean trapezoid speed over τ, which covers τ v of path: next to a corner at
    # 0.05 m/s that is 1.25 cm, not τ × 1 m/s = 25 cm. Closed form: from 0.05 m/s the
    # trapezoid is back at 1 m/s after (1 − 0.05²) / (2 A) = 12.5 cm, the s-curve lags it
    # by at most τ v = 25 cm: midway between the corners (50 cm from each) the law runs
    # at the programmed speed. Holding every cap over 25 cm instead kept the whole stretch
    # at 0.05 m/s (the pick-and-place program's second move: 9.7 s against 2.1 s without
    # jerk limits).
    robot = irb1600(simplified=True)
    s = np.linspace(0.0, 2.0, 801)
    n = s.shape[0]
    jp = JointPath(s, Q0 + s[:, None] * D, np.tile(D, (n, 1)), np.zeros((n, 3)))
    v, acc, jerk, v_corner = 1.0, 4.0, 16.0, 0.05
    caps = np.full(n, np.inf)
    for c in (0.5, 1.5):
        caps[np.abs(s - c) <= 0.005] = v_corner**2
    problem = Problem.from_path(robot, jp, jerk_max=20 * jerk * np.abs(D))
    problem = problem.with_(path_box=PathBox(np.zeros(n), caps))
    sol = industrial.solve(problem, speed=v, acceleration=acc, jerk=jerk)
    assert sol.status is Status.FEASIBLE, sol.reason
    assert sol.verification is not None and sol.verification.passed, sol.verification
    assert sol.profile is not None
    speed = np.sqrt(np.asarray(sol.profile.b))
    assert np.all(speed[np.isfinite(caps)] <= v_corner * (1 + 1e-6))
    assert speed[np.argmin(np.abs(s - 1.0))] >= v * (1 - 1e-6)


def test_planners_on_one_path_share_their_static_caps_and_own_their_copies(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The static caps (_industrial_planner.SHARE_STATIC_CAPS) are computed once per path
    and limits: a second planner gets them bit for bit as a planner computing its own,
    and one planner lowering its caps in place (its jerk corrections do) leaves the
    next planner's as they were."""
    from joulepath.timelaw.methods import _industrial_planner as ip

    robot = irb1600()
    q0 = np.radians([0.0, 0.0, 0.0, 0.0, 30.0, 0.0])
    q1 = np.radians([40.0, 10.0, 5.0, 0.0, 30.0, 0.0])
    prob = Problem.from_path(robot, JointPath.from_waypoints(np.array([q0, q1]), n=60),
                             boundary="rest", jerk_max=robot.limits.jerk)
    first = ip.Planner(prob, "scurve", None)
    first.cap[:] = 0.0  # lowered in place
    first.cap_cause[0] = "changed"
    shared = ip.Planner(prob, "scurve", None)
    monkeypatch.setattr(ip, "SHARE_STATIC_CAPS", False)
    own = ip.Planner(prob, "scurve", None)
    assert np.array_equal(shared.cap, own.cap) and shared.cap_cause == own.cap_cause
    assert np.all(own.cap > 0)
    # other limits are other caps: a planner of the half-speed problem gets its own
    monkeypatch.setattr(ip, "SHARE_STATIC_CAPS", True)
    lim = prob.joint_limits
    slow = prob.with_(limits=dataclasses.replace(lim, qd_max=0.5 * np.asarray(lim.qd_max)))
    assert not np.array_equal(ip.Planner(slow, "scurve", None).cap, own.cap)


def _ramp_reference(ds: np.ndarray, target: float, acc: np.ndarray, jerk: np.ndarray,
                    dt_c: float, hold: float = 0.0) -> np.ndarray:
    """The ramp from rest written plainly, node by node on NumPy scalars (as it was
    before ramp_from_rest ran on Python lists): the oracle of the rewrite below."""
    import math
    from collections import deque

    m = ds.shape[0]
    out = np.full(m + 1, np.inf)
    out[0] = 0.0
    b, t = 0.0, 0.0
    top = math.sqrt(target)
    steps = np.asarray(jerk, dtype=float) * dt_c
    step = float(np.min(steps))
    h_max = float(np.max(ds)) if m else 0.0
    quad = h_max * max(math.ceil(dt_c * top / h_max), 1) / step if m else 0.0
    window: deque[tuple[float, float]] = deque()
    a_prev = 0.0
    for k in range(m):
        h = float(ds[k])
        window.append((t, a_prev))
        while len(window) > 1 and window[0][0] <= t - dt_c:
            window.popleft()
        before = [x for _, x in window]
        a_hi = min(before) + float(steps[k])
        a_lo = max(before) - float(steps[k])
        gap = target - b
        lin = 2.0 * (h + h_max)
        a_brake = 2.0 * gap / (lin + math.sqrt(lin * lin + 4.0 * quad * gap))
        a = max(min(float(acc[k]), a_brake, a_hi), a_lo, 0.0)
        if k > 0 and t < hold:
            a = a_prev
        b_next = min(b + 2.0 * h * a, target)
        out[k + 1] = b_next
        if b_next >= target * (1 - 1e-12):
            out[k + 1] = target
            break
        a_prev = (b_next - b) / (2.0 * h)
        t += 2.0 * h / (math.sqrt(b) + math.sqrt(b_next))
        b = b_next
    return out


@pytest.mark.parametrize("seed", range(12))
def test_ramp_from_rest_equals_the_plain_recurrence_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    m = int(rng.integers(1, 400))
    ds = rng.uniform(1e-4, 2e-2, m) * (rng.uniform(0.1, 1.0) if seed % 2 else 1.0)
    acc = rng.uniform(0.05, 20.0, m)
    acc[rng.random(m) < 0.1] = np.inf  # blends: no ramp cap
    jerk = rng.uniform(5.0, 200.0, m + 1)
    target = float(10.0 ** rng.uniform(-8, 1))
    hold = 0.004 if seed % 3 == 0 else 0.0
    got = ramp_from_rest(ds, target, acc, jerk, 0.004, hold)
    ref = _ramp_reference(ds, target, acc, jerk, 0.004, hold)
    assert np.array_equal(got, ref)


def test_the_torque_cap_at_constant_speed_is_the_first_root_of_its_quadratic() -> None:
    """At constant speed a Coulomb + viscous joint needs τ(u) = c u² + f_v q' u + g +
    f_c sign(q') at ṡ = u: the planner's torque cap at a node is u² at the first u > 0
    where |τ| reaches the limit (its margin included), for the joint that reaches it
    first; at every other node that first root lies beyond the node's cap (the nodes the
    planner skips because a bound of |τ| stays below the limit there, too)."""
    from joulepath.timelaw.methods import _industrial_planner as ip

    robot = irb1600()
    q0 = np.radians([0.0, 0.0, 0.0, 0.0, 30.0, 0.0])
    q1 = np.radians([40.0, -40.0, 50.0, 0.0, 30.0, 0.0])
    prob = Problem.from_path(robot, JointPath.from_waypoints(np.array([q0, q1]), n=60),
                             boundary="rest")
    lim = prob.joint_limits
    tau_max = np.asarray(lim.tau_max, dtype=float).copy()
    # joint 2 holds −48 … 131 N·m against gravity along the move: at 100 N·m its torque
    # binds at some nodes, and at others even the bound stays below it (not scanned)
    tau_max[1] = 100.0
    prob = prob.with_(limits=dataclasses.replace(lim, tau_max=tau_max))
    planner = ip.Planner(prob, "trapezoid", None)
    dyn = prob.dynamics
    tau_lim = tau_max * (1.0 - ip.LIMIT_MARGIN)

    def first_root(i: int, j: int) -> float:
        f = robot.friction[j]
        assert isinstance(f, CoulombViscous)
        dq = float(prob.path.dq[i, j])
        c, beta = float(dyn.c[i, j]), f.fv * dq
        gamma = float(dyn.g[i, j]) + f.fc * np.sign(dq)
        roots = [r.real for side in (-1.0, 1.0)
                 for r in np.roots([c, beta, gamma - side * tau_lim[j]])
                 if abs(r.imag) < 1e-12 and r.real > 0]
        return min(roots, default=np.inf)

    bound = 0
    for i, cause in enumerate(planner.cap_cause):
        if i in (0, prob.path.n - 1):
            continue  # the rest ends: b = 0
        u = np.array([first_root(i, j) for j in range(robot.dof)])
        if cause.startswith("torque at constant speed"):
            bound += 1
            j = int(np.argmin(u))
            assert cause.endswith(f"'{robot.joint_names[j]}'")
            np.testing.assert_allclose(planner.cap[i], u[j] ** 2, rtol=1e-10)
        else:
            assert np.all(u**2 >= planner.cap[i] * (1 - 1e-10))
    assert bound >= 3
