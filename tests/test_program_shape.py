"""The program optimiser's independent checks: the air shape against a brute force."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from joulepath.dynamics import PathDynamics
from joulepath.energy import Electrical
from joulepath.joint_path import JointPath
from joulepath.program.air_shape import descend_air, optimise_air
from joulepath.program.baseline import baseline
from joulepath.program.model import Air, JointTarget, PoseTarget, Process, Program, Source
from joulepath.program.resolve import resolve
from joulepath.robots import irb1600
from joulepath.timelaw.methods import energy_optimal
from joulepath.timelaw.methods.tmin import minimum_time
from joulepath.timelaw.problem import CycleTime, Problem
from joulepath.trajectory import sample_trajectory


def test_air_shape_is_no_worse_than_a_brute_force_over_its_knot() -> None:
    # Gravity off, a long swing of axis 1 while axis 3 folds the arm in monotonically:
    # where along the swing axis 3 moves is a real trade-off (inertia about axis 1
    # against axis 3's own motion; its Coulomb friction is the same for every monotone
    # shape), with an optimum inside. One free coordinate (axis 3 at the knot), so a
    # grid over it, each point priced by its own energy-optimal solve, is the oracle.
    robot = irb1600()
    for m in (robot.bare_model, robot.model):
        m.gravity.linear = np.zeros(3)
    q0 = np.radians([-80.0, 40.0, -40.0, 0.0, 30.0, 0.0])
    q1 = np.radians([80.0, 40.0, 20.0, 0.0, 30.0, 0.0])
    assert np.allclose(robot.gravity(q0), 0.0)
    n = 40
    bl = baseline(resolve(Program("a", (Air(JointTarget(q1), Source("t.mod", 1)),),
                                  start=q0), robot, n=n), Electrical())
    (mb,) = bl.moves
    duration = 1.2 * mb.time
    shape = optimise_air(robot, q0, q1, duration, mb.problem, joints=(2,), budget=12)

    def brute(offset: float) -> float:
        w = np.vstack([q0, 0.5 * (q0 + q1) + offset * np.eye(6)[2], q1])
        prob = Problem(PathDynamics.from_joint_path(robot, JointPath.from_waypoints(w, n=n)),
                       energy_model=Electrical(), boundary="rest",
                       cycle_time=CycleTime.fixed(duration))
        sol = energy_optimal.solve(prob)
        assert sol.ok
        return float(sol.energy)

    grid = np.linspace(-0.2, 0.1, 13)  # 0.025 rad apart, the optimum inside
    energies = [brute(float(x)) for x in grid]
    k = int(np.argmin(energies))
    assert 0 < k < grid.size - 1  # a real interior optimum, not the straight line
    assert energies[k] < brute(0.0) - 1e-3
    # no worse than the brute force's best (the solver's tolerance, relative 1e-6, and
    # the grid's own spacing both favour the brute force only below that)
    assert shape.energy <= energies[k] + 1e-4 * abs(energies[k])
    assert shape.energy < shape.straight_energy
    assert shape.solution.cycle_time == pytest.approx(duration, rel=1e-6)
    np.testing.assert_allclose(shape.waypoints[[0, -1]], [q0, q1], atol=1e-12)

    # The majorise-minimise search (the planner's default) against the same oracle: a
    # solve per round, the rounds' neighbours priced by the current law carried over.
    from joulepath.program.optimize import _carried_bound, _neighbour_solver

    mm = descend_air(robot, q0, q1, duration, mb.problem, start=mb.solution,
                     solve=_neighbour_solver(duration), bound=_carried_bound(duration),
                     joints=(2,), budget=8)
    assert mm.energy <= energies[k] + 1e-4 * abs(energies[k])
    assert mm.energy < mm.straight_energy - 1e-3
    assert mm.evaluations <= 9  # the straight line and at most ``budget`` rounds
    assert mm.solution.cycle_time == pytest.approx(duration, rel=1e-6)
    np.testing.assert_allclose(mm.path.q[[0, -1]], [q0, q1], atol=1e-12)


# ---------------------------------------------------------------- v_ori
def _max_angular_speed(robot, dyn, profile) -> tuple[float, float]:
    """Largest |ω| [rad/s] of a law by finite differences of the TCP rotations, and its T."""
    traj = sample_trajectory(dyn, profile)
    rot = np.array([robot.fk(q)[:3, :3] for q in traj.q])
    ang = np.array([np.linalg.norm(pin.log3(a.T @ b)) for a, b in zip(rot[:-1], rot[1:],
                                                                       strict=True)])
    return float(np.max(ang / np.diff(traj.t))), float(traj.t[-1])


def test_orientation_speed_caps_the_baseline_and_the_optimised_law() -> None:
    # A MoveL that turns the tool by 60° over 50 mm: at v_tcp = 0.2 m/s the tool would
    # turn at ~4.2 rad/s; v_ori = 1 rad/s caps the TCP speed at ~0.048 m/s.
    robot = irb1600()
    q0 = np.radians([0.0, 20.0, 10.0, 0.0, 60.0, 0.0])
    pose0 = robot.fk(q0)
    angle, length, v_ori = np.radians(60.0), 0.05, 1.0
    rot1 = pose0[:3, :3] @ pin.exp3(np.array([0.0, 0.0, angle]))
    target = PoseTarget(pose0[:3, 3] + np.array([length, 0.0, 0.0]), rot1)
    step = Process(None, target, 0.2, Source("t.mod", 1), orientation_speed=v_ori)
    bl = baseline(resolve(Program("o", (step,), start=q0), robot, n=150), Electrical())
    (mb,) = bl.moves
    w_base, t_base = _max_angular_speed(robot, mb.problem.dynamics, mb.solution.profile)
    assert w_base <= v_ori * (1 + 5e-3)
    assert w_base >= 0.95 * v_ori  # it binds (where the orientation law turns fastest)
    # turning by the angle at no more than v_ori takes at least angle / v_ori
    assert t_base >= angle / v_ori
    # the energy-optimal law close to the fastest time the box allows keeps v_ori too
    t_min = float(minimum_time(mb.problem))
    assert t_min >= angle / v_ori * (1 - 1e-6)
    sol = energy_optimal.solve(mb.problem.with_(cycle_time=CycleTime.fixed(1.1 * t_min)))
    assert sol.ok
    w_opt, _ = _max_angular_speed(robot, mb.problem.dynamics, sol.profile)
    assert w_opt <= v_ori * (1 + 5e-3)
    assert w_opt >= 0.9 * v_ori


# ---------------------------------------------------------------- the speed-ups' premise
def test_a_move_gone_to_ipopt_gets_the_fast_solvers_answer() -> None:
    # optimize.STICKY_FALLBACK sends a move's further points to IPOPT once the fast
    # solver gave up on it: that only saves time if IPOPT answers what the fast solver
    # would have (two independent solvers, agreeing to their stopping tolerance).
    from joulepath.program import optimize

    robot = irb1600()
    q0 = np.radians([-30.0, 5.0, 10.0, 0.0, 45.0, 0.0])
    q1 = q0 + np.radians([50.0, 10.0, -8.0, 0.0, 0.0, 0.0])
    bl = baseline(resolve(Program("a", (Air(JointTarget(q1), Source("t.mod", 1)),),
                                  start=q0), robot, n=40), Electrical())
    (mb,) = bl.moves
    move = optimize._Move(mb, mb.problem, 2, 4.0 * mb.time)
    move.backend = "ipopt"  # as after a fallback
    t = 2.0 * move.t_min
    sticky = move.solve(t)
    assert sticky.ok and sticky.info["backend"] == "ipopt"
    fast = energy_optimal.solve(mb.problem.with_(cycle_time=CycleTime.fixed(t)))
    assert fast.ok and fast.info["backend"] == "fast"
    assert sticky.energy == pytest.approx(fast.energy, rel=1e-5)
    assert sticky.cycle_time == pytest.approx(t, rel=1e-6)
