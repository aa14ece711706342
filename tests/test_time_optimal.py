"""Time-optimal time laws: toppra against our own TOPP-RA pass and closed forms."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from types import ModuleType

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from joulepath import JointPath
from joulepath.errors import InvalidInput
from joulepath.friction import CoulombViscous, NoFriction
from joulepath.path import Circle
from joulepath.profile import Profile
from joulepath.robot import Robot
from joulepath.timelaw import CycleTime, Problem, Solution, Status, verify
from joulepath.timelaw.methods import time_optimal, topp
from joulepath.timelaw.path_box import PathBox
from joulepath.timelaw.solvers._topp_common import active_constraints
from joulepath.trajectory import sample_trajectory

METHODS = [time_optimal, topp]
#: Closed-form accuracy: exact for the own pass; toppra's forward pass lowers every ṡ² by
#: up to 1e-8 m²/s² against numerical trouble, which adds up along a path.
CLOSED_FORM_RTOL = {time_optimal: 1e-6, topp: 1e-10}


def coulomb_only(robot: Robot) -> Robot:
    """The robot with its viscous friction removed (all toppra can model)."""
    return dataclasses.replace(robot, friction=tuple(
        CoulombViscous(f.coulomb(1), 0.0) for f in robot.friction))


def frictionless(robot: Robot) -> Robot:
    return dataclasses.replace(robot, friction=tuple(NoFriction() for _ in robot.friction))


def with_limits(robot: Robot, **scale: float) -> Robot:
    """Scale some limits: ``with_limits(r, tau_max=0.5)``."""
    lim = robot.limits
    return dataclasses.replace(robot, limits=dataclasses.replace(
        lim, **{k: getattr(lim, k) * v for k, v in scale.items()}))


def both(problem: Problem) -> tuple[Solution, Solution]:
    return time_optimal.solve(problem), topp.solve(problem)


def assert_verified(sol: Solution) -> None:
    assert sol.ok, sol.reason
    assert sol.profile is not None
    assert sol.verification is not None and sol.verification.passed


@pytest.fixture(scope="module")
def circle_path(irb3: Robot, thesis_circle: Circle) -> JointPath:
    return JointPath.from_cartesian(irb3, thesis_circle, 300)


# ----------------------------------------------------------------- independent node check


def raised_utilisation(problem: Problem, b: np.ndarray, eps: float) -> np.ndarray:
    """Worst |value|/limit on the two intervals next to node k when b_k alone is raised
    by a factor (1 + eps) (eps = 0: the profile as it is), for every inner node, (N−2,).

    Recomputed from the joint path and Pinocchio's RNEA (plus friction), at both ends of
    each interval with that interval's acceleration, and velocity and acceleration inside
    the intervals on the path's interpolant.
    """
    jp, robot, lim = problem.path, problem.robot, problem.joint_limits
    vmax = problem.velocity_bounds()
    ds = np.diff(jp.s)
    k = np.arange(1, jp.n - 1)
    bk = b[k] * (1.0 + eps)
    a_before = (bk - b[k - 1]) / (2 * ds[k - 1])
    a_after = (b[k + 1] - bk) / (2 * ds[k])
    worst = np.zeros(k.shape)
    for node, bn, a in ((k - 1, b[k - 1], a_before), (k, bk, a_before), (k, bk, a_after),
                        (k + 1, b[k + 1], a_after)):
        qd = jp.dq[node] * np.sqrt(bn)[:, None]
        qdd = jp.dq[node] * a[:, None] + jp.ddq[node] * bn[:, None]
        moving = np.where(bn[:, None] > 0, qd, jp.dq[node] * 1e-12)
        tau = np.array([robot.rnea(q, v, w) for q, v, w in zip(jp.q[node], qd, qdd,
                                                                strict=True)])
        tau += robot.friction_torque(moving)
        for val, limit in ((np.abs(qd), vmax), (np.abs(qdd), lim.qdd_max),
                           (np.abs(tau), lim.tau_max)):
            worst = np.maximum(worst, np.max(val / limit, axis=1))
    # Inside both intervals, on the interpolant the trajectory follows (b linear in s,
    # a constant): velocity and acceleration at 63 points each.
    sigma = np.arange(1, 64) / 64.0
    for i0, b0, b1, a in ((k - 1, b[k - 1], bk, a_before), (k, bk, b[k + 1], a_after)):
        s_in = jp.s[i0, None] + sigma[None, :] * ds[i0, None]
        _, dq, ddq = jp.interpolate(s_in.ravel())
        b_in = ((1 - sigma[None, :]) * b0[:, None] + sigma[None, :] * b1[:, None]).ravel()
        qd = dq * np.sqrt(b_in)[:, None]
        qdd = dq * np.repeat(a, sigma.shape[0])[:, None] + ddq * b_in[:, None]
        for val, limit in ((np.abs(qd), vmax), (np.abs(qdd), lim.qdd_max)):
            u = np.max(val / limit, axis=1).reshape(k.shape[0], sigma.shape[0])
            worst = np.maximum(worst, np.max(u, axis=1))
    return worst


# ----------------------------------------------------------------- toppra vs own pass


def test_toppra_and_own_pass_agree_on_thesis_circle(irb3: Robot,
                                                    circle_path: JointPath) -> None:
    problem = Problem.from_path(coulomb_only(irb3), circle_path)
    a, b = both(problem)
    for sol in (a, b):
        assert_verified(sol)
        assert sol.status is Status.OPTIMAL
        assert sol.info["t_min_s"] == pytest.approx(sol.cycle_time, rel=1e-12)
    assert a.method == "time_optimal" and b.method == "topp_own"
    assert a.cycle_time == pytest.approx(b.cycle_time, rel=1e-5)
    assert b.profile is not None and a.profile is not None
    np.testing.assert_allclose(a.profile.b, b.profile.b, rtol=1e-4, atol=1e-6)


@settings(max_examples=8, deadline=None)
@given(
    offsets=st.lists(st.tuples(*[st.floats(-0.6, 0.6)] * 3), min_size=2, max_size=5),
    coulomb=st.booleans(),
)
def test_toppra_and_own_pass_agree_on_random_joint_paths(
        irb3: Robot, offsets: list[tuple[float, float, float]], coulomb: bool) -> None:
    lim = irb3.limits
    w = 0.5 * (lim.q_min + lim.q_max) + np.array(offsets)
    if np.any(np.linalg.norm(np.diff(w, axis=0), axis=1) < 0.05):
        return  # waypoints too close for a meaningful path
    robot = coulomb_only(irb3) if coulomb else frictionless(irb3)
    problem = Problem.from_path(robot, JointPath.from_waypoints(w, n=400))
    a, b = both(problem)
    assert_verified(a)
    assert_verified(b)
    assert a.cycle_time == pytest.approx(b.cycle_time, rel=1e-5)


def test_agreement_on_tilted_circle_6dof(irb6: Robot, tilted_circle: Circle) -> None:
    path = JointPath.from_cartesian(irb6, tilted_circle, 200)
    a, b = both(Problem.from_path(coulomb_only(irb6), path))
    assert_verified(a)
    assert_verified(b)
    assert a.cycle_time == pytest.approx(b.cycle_time, rel=1e-5)


# ----------------------------------------------------------------- closed forms


def one_axis_problem(irb3: Robot, qd_max: float, qdd_max: float, n: int = 201) -> Problem:
    """Joint 1 turns by 1 rad on a straight joint-space line; only its limits can bind."""
    lim = irb3.limits
    limits = dataclasses.replace(
        lim, qd_max=np.array([qd_max, 1e3, 1e3]), qdd_max=np.array([qdd_max, 1e3, 1e3]),
        tau_max=np.full(3, 1e7))
    robot = dataclasses.replace(frictionless(irb3), limits=limits)
    q0 = np.array([-0.5, 0.2, -0.3])
    path = JointPath.from_waypoints([q0, q0 + [1.0, 0.0, 0.0]], n=n)
    return Problem.from_path(robot, path)


@pytest.mark.parametrize("method", METHODS)
def test_pure_acceleration_limit_is_bang_bang(irb3: Robot, method: ModuleType) -> None:
    a_max, length = 2.0, 1.0
    sol = method.solve(one_axis_problem(irb3, qd_max=1e3, qdd_max=a_max))
    assert_verified(sol)
    rtol = CLOSED_FORM_RTOL[method]
    assert sol.cycle_time == pytest.approx(2.0 * np.sqrt(length / a_max), rel=rtol)
    assert sol.info["active"] == [(0.0, pytest.approx(length), "joint_1", "acceleration")]


@pytest.mark.parametrize("method", METHODS)
def test_velocity_cap_gives_trapezoid(irb3: Robot, method: ModuleType) -> None:
    v, a_max, length = 1.0, 2.0, 1.0  # accelerates over 0.25 rad: kinks on grid nodes
    sol = method.solve(one_axis_problem(irb3, qd_max=v, qdd_max=a_max))
    assert_verified(sol)
    rtol = CLOSED_FORM_RTOL[method]
    assert sol.cycle_time == pytest.approx(length / v + v / a_max, rel=rtol)
    assert sol.profile is not None
    assert np.max(sol.profile.sd) == pytest.approx(v, rel=rtol)
    kinds = {(name, kind) for _, _, name, kind in sol.info["active"]}
    assert kinds == {("joint_1", "acceleration"), ("joint_1", "velocity")}


# ----------------------------------------------------------------- time-optimality


@pytest.mark.parametrize("scale", [{}, {"tau_max": 0.45, "qdd_max": 3.0}],
                         ids=["acceleration-limited", "torque-limited"])
@pytest.mark.parametrize("method", METHODS)
def test_no_node_can_go_faster(irb3: Robot, circle_path: JointPath, method: ModuleType,
                               scale: dict[str, float]) -> None:
    """Time-optimality on the grid: every grid point rides on a limit — raising ṡ at any
    single node breaks some constraint on an interval next to it."""
    problem = Problem.from_path(with_limits(frictionless(irb3), **scale), circle_path)
    sol = method.solve(problem)
    assert_verified(sol)
    assert sol.profile is not None
    b = sol.profile.b
    assert np.max(raised_utilisation(problem, b, 0.0)) <= 1.0 + 1e-6
    # 1e-4: a node held by a limit inside an interval, near its far end (σ → 1), moves
    # that limit's value by only about (1 − σ) · eps.
    assert np.min(raised_utilisation(problem, b, 1e-4)) > 1.0 + 1e-7
    if scale:
        assert any(kind == "torque" for *_, kind in sol.info["active"])


def test_full_friction_profiles_pass_verification(irb3: Robot,
                                                  circle_path: JointPath) -> None:
    """Viscous friction on a torque-limited path: both methods hold the exact friction law
    in their torque rows (toppra with our rows, the own pass with its reachability) and
    find the same minimum, torque binding."""
    problem = Problem.from_path(with_limits(irb3, tau_max=0.45, qdd_max=3.0), circle_path)
    a, b = both(problem)
    assert_verified(a)
    assert_verified(b)
    assert any(kind == "torque" for *_, kind in a.info["active"])
    # toppra leaves ~1e-8 of its limits unused (its solver's tolerance, kept as margin)
    assert a.cycle_time == pytest.approx(b.cycle_time, rel=1e-6)


# ----------------------------------------------------------------- cycle time, boundary


@pytest.mark.parametrize("method", METHODS)
def test_slowed_to_fixed_cycle_time(irb3: Robot, circle_path: JointPath,
                                    method: ModuleType) -> None:
    base = Problem.from_path(irb3, circle_path)
    t_min = method.solve(base).cycle_time
    sol = method.solve(base.with_(cycle_time=CycleTime.fixed(1.7 * t_min)))
    assert_verified(sol)
    assert sol.status is Status.FEASIBLE
    assert sol.cycle_time == pytest.approx(1.7 * t_min, rel=1e-12)
    assert sol.info["t_min_s"] == pytest.approx(t_min, rel=1e-9)


@pytest.mark.parametrize("method", METHODS)
def test_cycle_time_bound_above_minimum_keeps_time_optimal(irb3: Robot,
                                                           circle_path: JointPath,
                                                           method: ModuleType) -> None:
    base = Problem.from_path(irb3, circle_path)
    t_min = method.solve(base).cycle_time
    sol = method.solve(base.with_(cycle_time=CycleTime.at_most(2 * t_min)))
    assert sol.status is Status.OPTIMAL
    assert sol.cycle_time == pytest.approx(t_min, rel=1e-12)


@pytest.mark.parametrize("kind", ["fixed", "max"])
@pytest.mark.parametrize("method", METHODS)
def test_cycle_time_below_minimum_is_infeasible(irb3: Robot, circle_path: JointPath,
                                                method: ModuleType, kind: str) -> None:
    base = Problem.from_path(irb3, circle_path)
    t_min = method.solve(base).cycle_time
    sol = method.solve(base.with_(cycle_time=CycleTime(kind, 0.8 * t_min)))  # type: ignore[arg-type]
    assert sol.status is Status.INFEASIBLE
    assert sol.profile is None
    assert "below the time-optimal minimum" in sol.reason
    assert f"{t_min:.6g} s" in sol.reason
    with pytest.raises(AssertionError, match="infeasible"):
        assert_verified(sol)


def test_cyclic_motion_repeats(irb3: Robot, circle_path: JointPath) -> None:
    a, b = both(Problem.from_path(coulomb_only(irb3), circle_path, boundary="cyclic"))
    for sol in (a, b):
        assert_verified(sol)
        assert sol.profile is not None
        prof: Profile = sol.profile
        assert prof.b[0] == prof.b[-1] > 0
        # a = 0 on the seam intervals (toppra's forward pass leaves ~1e-8 in ṡ² there).
        assert max(abs(prof.a[0]), abs(prof.a[-1])) <= 1e-5 * np.max(np.abs(prof.a))
        assert "seam" in sol.info
    assert a.cycle_time == pytest.approx(b.cycle_time, rel=1e-5)
    rest = topp.solve(Problem.from_path(coulomb_only(irb3), circle_path))
    assert b.cycle_time < rest.cycle_time  # no start and stop


@pytest.mark.parametrize("n", [24, 40])
@pytest.mark.parametrize("boundary", ["rest", "cyclic"])
def test_limits_hold_between_nodes_on_coarse_grids(irb3: Robot, thesis_circle: Circle,
                                                   n: int, boundary: str) -> None:
    """At 24–40 points per revolution q̈ = q'(s) a + q''(s) b(s) peaks between the nodes
    (by 2.2 % / 0.6 % when the limits are imposed at the nodes only): the independent
    check and the trajectory sampled at the controller rate must still keep them."""
    problem = Problem.from_path(irb3, JointPath.from_cartesian(irb3, thesis_circle, n),
                                boundary=boundary)
    a, b = both(problem)
    for sol in (a, b):
        assert_verified(sol)
        assert sol.profile is not None
        traj = sample_trajectory(problem.dynamics, sol.profile)
        assert np.max(np.abs(traj.qdd) / irb3.limits.qdd_max) <= 1.0 + 1e-5
        assert np.max(np.abs(traj.qd) / problem.velocity_bounds()) <= 1.0 + 1e-5
    assert a.cycle_time == pytest.approx(b.cycle_time, rel=1e-6)


def test_limits_hold_between_nodes_near_a_sharp_joint_turn() -> None:
    """Fuzz case (seed 5): a 37-point spline whose joint path turns sharply between two
    nodes; limits at the nodes only gave 470 % of joint 1's acceleration limit there."""
    from joulepath.scenario.load import build, parse_scenario

    sc = {"name": "fuzz", "robot": {"builtin": "irb1600", "simplified": False},
          "path": {"segments": [{"spline": {"points": [
              [0.569, -0.128, 0.05], [0.717, -0.237, 0.295], [0.751, 0.08, 0.415],
              [0.788, -0.214, 0.343]]}}], "orientation": {"tilt": "30 deg"}},
          "boundary": "rest", "grid": 37, "min_speed": 0.01, "methods": ["time_optimal"],
          # jerk off, explicitly: the oracle is toppra's second-order law (both())
          "limits": {"jerk": "off"}}
    problem = build(parse_scenario(sc)).problem
    a, b = both(problem)
    for sol in (a, b):
        assert_verified(sol)
    assert a.cycle_time == pytest.approx(b.cycle_time, rel=1e-5)


# ----------------------------------------------------------------- infeasible problems


@pytest.mark.parametrize("method", METHODS)
def test_torque_below_gravity_is_infeasible(irb3: Robot, circle_path: JointPath,
                                            method: ModuleType) -> None:
    tau = irb3.limits.tau_max.copy()
    g2 = float(np.max(np.abs(Problem.from_path(irb3, circle_path).dynamics.g[:, 1])))
    tau[1] = 0.5 * g2
    robot = dataclasses.replace(irb3, limits=dataclasses.replace(irb3.limits, tau_max=tau))
    sol = method.solve(Problem.from_path(robot, circle_path))
    assert sol.status is Status.INFEASIBLE
    assert sol.profile is None
    assert "'joint_2'" in sol.reason and "holds the robot" in sol.reason
    assert "s in [" in sol.reason or "s = " in sol.reason


@pytest.mark.parametrize("method", METHODS)
def test_unreachable_min_speed_is_infeasible(irb3: Robot, circle_path: JointPath,
                                             method: ModuleType) -> None:
    sol = method.solve(Problem.from_path(irb3, circle_path, min_speed=0.5))
    assert sol.status is Status.INFEASIBLE
    assert "min_speed 0.5 m/s cannot be reached" in sol.reason


@pytest.mark.parametrize("method", METHODS)
def test_inactive_min_speed_changes_nothing(irb3: Robot, circle_path: JointPath,
                                            method: ModuleType) -> None:
    free = method.solve(Problem.from_path(irb3, circle_path))
    slow = method.solve(Problem.from_path(irb3, circle_path, min_speed=0.05))
    assert_verified(slow)
    assert slow.cycle_time == pytest.approx(free.cycle_time, rel=1e-9)
    assert slow.profile is not None and np.min(slow.profile.sd[1:-1]) >= 0.05


# ----------------------------------------------------------------- API


def test_own_pass_between_given_end_speeds(irb3: Robot, circle_path: JointPath) -> None:
    problem = Problem.from_path(irb3, circle_path)
    prof, why = topp.topp(problem, b_start=0.04, b_end=0.01)
    assert why == "" and prof is not None
    assert prof.b[0] == 0.04 and prof.b[-1] == 0.01
    check = verify(problem.with_(boundary="cyclic"), prof)  # no rest ends to check
    assert not [v for v in check.violations if v.split()[0] in ("velocity", "acceleration",
                                                                "torque")]
    with pytest.raises(InvalidInput, match="b_start"):
        topp.topp(problem, b_start=-1.0)


def test_unknown_scheme_is_refused(irb3: Robot, circle_path: JointPath) -> None:
    with pytest.raises(InvalidInput, match="scheme"):
        time_optimal.solve(Problem.from_path(irb3, circle_path), scheme="spline")


def test_active_constraint_report(irb3: Robot, circle_path: JointPath) -> None:
    problem = Problem.from_path(irb3, circle_path)
    sol = topp.solve(problem)
    assert sol.profile is not None
    runs = sol.info["active"]
    assert runs == active_constraints(problem, sol.profile)
    for s0, s1, name, kind in runs:
        assert problem.s[0] <= s0 <= s1 <= problem.s[-1]
        assert name in irb3.joint_names and kind in ("velocity", "acceleration", "torque")


@pytest.mark.parametrize("method", METHODS)
def test_min_speed_above_fastest_profile_is_infeasible(irb3: Robot, circle_path: JointPath,
                                                       method: ModuleType) -> None:
    cyclic = Problem.from_path(irb3, circle_path, boundary="cyclic")
    fastest = method.solve(cyclic)
    assert fastest.profile is not None
    delta = 1.1 * float(np.min(fastest.profile.sd))  # the time-optimal is fastest everywhere
    sol = method.solve(cyclic.with_(min_speed=delta))
    assert sol.status is Status.INFEASIBLE
    assert f"min_speed {delta:.4g} m/s is above the fastest possible path speed" in sol.reason


# ----------------------------------------------------------------- fixed speeds (lo = hi)


def _fixed_box(irb3: Robot, path: JointPath, m: int) -> tuple[Problem, float, np.ndarray]:
    """The problem with b fixed (lo = hi) on nodes 0 … m−1 to b_f = 0.8 b*, T* and b_f.

    b* is our own pass's unboxed time-optimal law; b_f, its uniform slow-down, is a law
    within the limits (``verify``) and so a law of the boxed problem.
    """
    free = Problem.from_path(irb3, path)
    fastest = topp.solve(free)
    assert fastest.profile is not None
    b_f = 0.8 * fastest.profile.b
    lo, hi = np.zeros(path.n), np.full(path.n, np.inf)
    lo[:m] = hi[:m] = b_f[:m]
    boxed = free.with_(path_box=PathBox(lo, hi))
    assert verify(boxed, Profile(free.s, b_f)).passed
    return boxed, fastest.cycle_time, b_f


@pytest.mark.parametrize(("n", "m"), [(41, 14), (41, 32), (61, 39), (61, 48)])
def test_toppra_with_speeds_fixed_on_the_first_nodes(
        irb3: Robot, thesis_joint_path: Callable[[int], JointPath], n: int, m: int) -> None:
    """A path box with lo = hi on nodes 0 … m−1 (a fly-by's kept process part): toppra's
    controllable sets there are points, which its stage LPs can round to [x_lo, x_hi]
    with x_lo > x_hi by a few ulps; its forward pass then found no step into them
    ("Error: Unknown issue", issue 17/18). On the machine where this was written each
    of these four boxes met such a set and all four failed before the fix (rounding:
    another CPU may meet them elsewhere; the next test forces one).

    Oracles: b_f = 0.8 b* is a law of the boxed problem, so T ≤ T(b_f) = T*/√0.8, and
    the box only adds constraints, so T ≥ T*; every free node rides on a limit (raising
    ṡ there alone breaks one, recomputed with RNEA by :func:`raised_utilisation`); the
    fixed nodes keep b_f (``verify`` does not check a box without a band); our own pass
    agrees.
    """
    boxed, t_star, b_f = _fixed_box(irb3, thesis_joint_path(n), m)
    sol = time_optimal.solve(boxed)
    assert_verified(sol)
    assert sol.profile is not None
    b = sol.profile.b
    assert t_star * (1 - 1e-9) <= sol.cycle_time <= t_star / np.sqrt(0.8) * (1 + 1e-9)
    np.testing.assert_allclose(b[:m], b_f[:m], rtol=1e-12)
    inner_free = np.arange(m, n - 1) - 1  # raised_utilisation's rows are nodes 1 … n−2
    assert np.min(raised_utilisation(boxed, b, 1e-4)[inner_free]) > 1.0 + 1e-7
    own = topp.solve(boxed)
    assert own.ok, own.reason
    assert sol.cycle_time == pytest.approx(own.cycle_time, rel=1e-6)


def test_toppra_with_every_fixed_set_reversed_by_rounding(
        irb3: Robot, thesis_joint_path: Callable[[int], JointPath],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The reversal forced: every fixed node's set K_k = [b, b] handed on as
    [b (1 + 4e-16), b] (2 ulps), on any CPU. Unjoined, toppra's forward pass fails
    there (the failure of issue 17/18); joined, the answer is the one without the
    forced reversal."""
    from toppra.algorithm.reachabilitybased.reachability_algorithm import (
        ReachabilityAlgorithm,
    )

    n, m = 41, 14
    boxed, _, _ = _fixed_box(irb3, thesis_joint_path(n), m)
    plain = time_optimal.solve(boxed)
    assert_verified(plain)
    raw = ReachabilityAlgorithm.compute_controllable_sets

    def reversed_sets(self: ReachabilityAlgorithm, sdmin: float, sdmax: float) -> np.ndarray:
        k_sets = np.array(raw(self, sdmin, sdmax), dtype=float)
        top = k_sets[1:m, 1]
        k_sets[1:m, 0] = top * (1.0 + 4e-16)
        assert np.all(k_sets[1:m, 0] > k_sets[1:m, 1])
        return k_sets

    monkeypatch.setattr(ReachabilityAlgorithm, "compute_controllable_sets", reversed_sets)
    joined = time_optimal.solve(boxed)
    assert_verified(joined)
    assert joined.cycle_time == pytest.approx(plain.cycle_time, rel=1e-12)
    monkeypatch.setattr(time_optimal, "SET_ROUNDING", -1.0)  # the join off: as before
    unjoined = time_optimal.solve(boxed)
    assert unjoined.status is Status.INFEASIBLE
    assert "toppra: Error: Unknown issue" in unjoined.reason


def test_closed_sets_join_only_rounding_reversals() -> None:
    """A point reversed by ulps is joined at its midpoint; a set reversed by more (empty:
    no law reaches the node) and ordinary sets are left as they are."""
    b = 5.411595062444689e-03
    sets = np.array([[0.0, 1.0], [b + 4.3e-18, b], [2e-3, 1e-3], [b, b]])
    out = time_optimal._closed_sets(sets)
    np.testing.assert_array_equal(out[[0, 2, 3]], sets[[0, 2, 3]])
    assert out[1, 0] == out[1, 1] == pytest.approx(b, rel=1e-15)
