"""The path-coordinate NLP shared by the energy-optimal and Fourier methods.

Unknowns are the path speeds v_k = ṡ_k = √b_k at the grid points, given as CasADi
expressions of the method's decision variables (v itself for collocation, Fourier
coefficients for the thesis method). With b = v² and a_k = (b_{k+1} − b_k)/(2Δs_k),
the torques at both ends of every interval are

    τ⁺_k = m_k a_k + c_k b_k + g_k + τ_f(q'_k v_k)
    τ⁻_{k+1} = m_{k+1} a_k + c_{k+1} b_{k+1} + g_{k+1} + τ_f(q'_{k+1} v_{k+1}),

exactly the quantities :func:`joulepath.energy.profile_energy` integrates, so the NLP's
objective is the reported energy. With ``problem.jerk_max`` the joint jerk the controller
samples is bounded by the rows of :mod:`joulepath.timelaw.jerk`. |x| and max(x, 0) are
written with epigraph slacks (t ≥ x, t ≥ −x, minimise t): the NLP stays smooth and the
optimum is exact.
Friction is written along the direction of motion: for v ≥ 0, sign(q̇_j) = sign(q'_j),
so Coulomb and Stribeck terms are smooth functions of the speed |q'_j| v — no tanh
smoothing, and the same one-sided limit at rest as the evaluator.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from joulepath.energy import EnergyModel
from joulepath.energy.base import checked_objective_terms
from joulepath.errors import InvalidInput
from joulepath.friction import FrictionModel
from joulepath.timelaw.jerk import jerk_rows
from joulepath.timelaw.problem import CycleTime, Problem
from joulepath.timelaw.solution import Status
from joulepath.timelaw.solvers._path_friction import friction_of

#: Interior points (fractions of an interval) where the joint-acceleration rows are
#: also written (as in :data:`joulepath.timelaw.solvers._topp_common.INTERIOR`).
INTERIOR = np.arange(1, 8) / 8.0


def friction_along(model: FrictionModel, speed: Any, dq: np.ndarray, direction: np.ndarray
                   ) -> Any:
    """Friction torque of one joint along the path, CasADi SX vector.

    Args:
        model: the joint's friction model.
        speed: path speeds v ≥ 0 at the nodes, SX (M,).
        dq: q'_j at the nodes, (M,).
        direction: sign of q̇_j at the nodes as seen from the interval, (M,) in {−1, 0, 1}.

    Exact for the built-in models (the sign is known, so no smoothing is needed): the
    law is the model's own (:meth:`~joulepath.friction.FrictionModel.magnitude`).
    """
    w = speed * ca.DM(np.abs(dq))
    out = 0.0 * w
    for sgn in (1.0, -1.0):
        mask = (direction == sgn).astype(float)
        if mask.any():
            out = out + ca.DM(sgn * mask) * model.magnitude(w, sgn)
    return out


def _directions(problem: Problem, side: int) -> np.ndarray:
    """sign(q̇) at the nodes as seen from the interval on ``side`` (+1 after, −1 before)."""
    # 0 for joints at rest along the path; computed once per problem
    return friction_of(problem.dynamics).direction(side)


def ipopt_status(return_status: str) -> tuple[Status, str]:
    """Our status and reason for IPOPT's return status (before the independent check)."""
    if return_status == "Solve_Succeeded":
        return Status.OPTIMAL, ""
    if return_status == "Solved_To_Acceptable_Level":
        return Status.FEASIBLE, "IPOPT stopped at its acceptable tolerance"
    return Status.FAILED, f"IPOPT: {return_status}"


@dataclass
class NLPResult:
    """Raw NLP output."""

    x: np.ndarray
    v: np.ndarray
    objective: float
    return_status: str
    success: bool
    iterations: int
    build_time: float
    solve_time: float


class PathNLP:
    """Builds and solves the energy NLP for given speed expressions.

    Args:
        problem: the time-law problem (limits, boundary, cycle time, energy model).
        x: decision variables of the method, CasADi SX column.
        v: path speeds at the grid points as expressions of ``x``, SX (N,).
        x_lb: lower bounds of x.
        x_ub: upper bounds of x.
        speed_bounds: enforce the box bounds on v (velocity caps, δ, boundary values)
            as constraints on the expressions (needed when v is not x itself).
        objective_extra: optional extra objective term (e.g. the thesis's penalty).
        minimise_time: minimise the duration instead of the energy model (the
            jerk-limited time-optimal post-pass; no energy slacks).
        jerk_scale: per-node factors on the jerk limits (N, dof) from
            :func:`joulepath.timelaw.jerk.tighten`; default none.
        jerk_joints: joints whose jerk rows to write (see
            :func:`joulepath.timelaw.jerk.screen`); default all.
        limit_rows: which (kind, joint) limits to write as constraints, kind in
            {"torque", "acceleration"}; default all. Leaving out limits that cannot
            bind makes IPOPT's linear systems smaller; the caller must then check the
            answer against the limits it left out (see energy_optimal.solve).
        interior: also write the acceleration rows at :data:`INTERIOR` points inside
            every interval (energy_optimal; the Fourier method keeps nodes only).
    """

    def __init__(
        self,
        problem: Problem,
        x: ca.SX,
        v: ca.SX,
        x_lb: np.ndarray,
        x_ub: np.ndarray,
        *,
        speed_bounds: bool = True,
        objective_extra: ca.SX | None = None,
        limit_rows: set[tuple[str, int]] | None = None,
        minimise_time: bool = False,
        jerk_scale: np.ndarray | None = None,
        jerk_joints: set[int] | None = None,
        interior: bool = False,
    ) -> None:
        t0 = time.perf_counter()
        self.problem = problem
        dyn = problem.dynamics
        jp = dyn.path
        lim = problem.joint_limits
        dof = jp.dof
        ds = np.diff(jp.s)
        b = v**2
        a = (b[1:] - b[:-1]) / ca.DM(2.0 * ds)
        dir_r, dir_l = _directions(problem, +1), _directions(problem, -1)
        friction = problem.robot.friction

        g_list: list[ca.SX] = []
        lbg: list[np.ndarray] = []
        ubg: list[np.ndarray] = []

        def add(expr: ca.SX, lo: np.ndarray | float, hi: np.ndarray | float) -> None:
            size = expr.shape[0]
            g_list.append(expr)
            lbg.append(np.broadcast_to(np.asarray(lo, dtype=float), (size,)).copy())
            ubg.append(np.broadcast_to(np.asarray(hi, dtype=float), (size,)).copy())

        in_dq, in_ddq = jp.inside(INTERIOR)  # (N − 1, M, dof) each, if ``interior``
        # Torques and joint accelerations at both ends of every interval, per joint.
        pi_r, pi_l, tau_r_all, tau_l_all, w_r, w_l = [], [], [], [], [], []
        for j in range(dof):
            dq, ddq = jp.dq[:, j], jp.ddq[:, j]
            fr = friction_along(friction[j], v[:-1], dq[:-1], dir_r[:-1, j])
            fl = friction_along(friction[j], v[1:], dq[1:], dir_l[1:, j])
            tau_r = (ca.DM(dyn.m[:-1, j]) * a + ca.DM(dyn.c[:-1, j]) * b[:-1]
                     + ca.DM(dyn.g[:-1, j]) + fr)
            tau_l = (ca.DM(dyn.m[1:, j]) * a + ca.DM(dyn.c[1:, j]) * b[1:]
                     + ca.DM(dyn.g[1:, j]) + fl)
            if limit_rows is None or ("torque", j) in limit_rows:
                add(tau_r, -lim.tau_max[j], lim.tau_max[j])
                add(tau_l, -lim.tau_max[j], lim.tau_max[j])
            if np.isfinite(lim.qdd_max[j]) and (limit_rows is None
                                                or ("acceleration", j) in limit_rows):
                acc_r = ca.DM(dq[:-1]) * a + ca.DM(ddq[:-1]) * b[:-1]
                acc_l = ca.DM(dq[1:]) * a + ca.DM(ddq[1:]) * b[1:]
                add(acc_r, -lim.qdd_max[j], lim.qdd_max[j])
                add(acc_l, -lim.qdd_max[j], lim.qdd_max[j])
                # Inside the intervals, on the interpolant the trajectory follows:
                # q'(σ) a + q''(σ) ((1 − σ) b_k + σ b_{k+1}) (fuzz: 102 % between nodes).
                for i, sg in enumerate(INTERIOR if interior else ()):
                    add(ca.DM(in_dq[:, i, j]) * a + ca.DM(in_ddq[:, i, j])
                        * ((1.0 - sg) * b[:-1] + sg * b[1:]), -lim.qdd_max[j], lim.qdd_max[j])
            pi_r.append(tau_r * ca.DM(dq[:-1]))
            pi_l.append(tau_l * ca.DM(dq[1:]))
            tau_r_all.append(tau_r)
            tau_l_all.append(tau_l)
            w_r.append(v[:-1] * ca.DM(dq[:-1]))
            w_l.append(v[1:] * ca.DM(dq[1:]))

        # Joint jerk as the controller samples it (rows of joulepath.timelaw.jerk).
        self._jerk_at = len(g_list)
        # a copy: the caller may grow its set for a later NLP (a kept NLP's rows are these)
        self._jerk_joints = None if jerk_joints is None else frozenset(jerk_joints)
        for row in jerk_rows(problem, v, scale=jerk_scale, joints=jerk_joints):
            add(row.expr, -row.bound, row.bound)
        self._jerk_to = len(g_list)

        # Objective with epigraph slacks (or the duration alone).
        model = problem.energy_model
        duration = ca.sum1(ca.DM(2.0 * ds) / (v[:-1] + v[1:]))
        if minimise_time:
            slacks, obj, slack_lb = ca.SX(0, 1), duration, np.zeros(0)
            self._slack_start = ca.SX(0, 1)
        else:
            slacks, obj, slack_lb = self._objective(model, problem, v, ds, pi_r, pi_l,
                                                    tau_r_all, tau_l_all, w_r, w_l, add)
        if objective_extra is not None:
            obj = obj + objective_extra

        # Speed bounds (velocity caps incl. friction range, δ, boundary), cyclic, time.
        v_lo, v_hi = self.speed_box(problem)
        if speed_bounds:
            add(v, v_lo, v_hi)
        if problem.boundary == "cyclic":
            add(ca.vertcat(v[0] - v[-1], a[0] - a[-1]), 0.0, 0.0)
        if np.isfinite(problem.a_max):  # TCP acceleration (PathAccLim): |s̈| ≤ A
            add(a, -problem.a_max, problem.a_max)
        ct = problem.cycle_time
        self.duration = duration
        self._time_row: int | None = None
        if ct.value is not None:
            self._time_row = len(g_list)
            add(duration, ct.value if ct.kind == "fixed" else 0.0, ct.value)

        self.x = x
        self.n_x = x.shape[0]
        self.slacks = slacks
        self.v = v
        self.w = ca.vertcat(x, slacks)
        self.lbw = np.concatenate([x_lb, slack_lb])
        self.ubw = np.concatenate([x_ub, np.full(slacks.shape[0], np.inf)])
        self._row_offsets = np.cumsum([0] + [int(e.shape[0]) for e in g_list])
        self._solver: Any = None
        self.g = ca.vertcat(*g_list) if g_list else ca.SX(0, 1)
        self.lbg = np.concatenate(lbg) if lbg else np.zeros(0)
        self.ubg = np.concatenate(ubg) if ubg else np.zeros(0)
        self.objective = obj
        self._v_fun = ca.Function("v", [x], [v])
        self._slack_init = ca.Function("slack0", [x], [self._slack_start])
        self.build_time = time.perf_counter() - t0

    @staticmethod
    def speed_box(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on v at the grid points from velocity caps, δ and the boundary, (N,) each.

        The caps and the floor include the problem's path box (process band, TCP and
        orientation speed).
        """
        hi = np.sqrt(problem.b_max_velocity())
        lo = problem.speed_floor()
        if problem.boundary == "rest":
            lo[[0, -1]] = 0.0
            hi[[0, -1]] = 0.0
        if np.any(lo > hi):
            k = int(np.argmax(lo > hi))
            what = "process_speed.min" if problem.path_box is not None and \
                problem.path_box.b_lo[k] > problem.min_speed**2 else "min_speed"
            raise InvalidInput(what, f"a speed below the velocity cap {hi[k]:.4g} m/s "
                               f"at s = {problem.s[k]:.4g} m", f"{lo[k]:.4g} m/s")
        return lo, hi

    def _objective(self, model: EnergyModel, problem: Problem, v: ca.SX, ds: np.ndarray,
                   pi_r: list[ca.SX], pi_l: list[ca.SX], tau_r: list[ca.SX],
                   tau_l: list[ca.SX], w_r: list[ca.SX], w_l: list[ca.SX],
                   add: Any) -> tuple[ca.SX, ca.SX, np.ndarray]:
        """The model's :class:`~joulepath.energy.base.ObjectiveTerms` written in CasADi.

        A hinge max(P_j, 0) of one joint in the path domain is the split P_j = p − n
        with p, n ≥ 0 (one equality row; ``linear_j`` P_j folds into the weights of p
        and n); every other hinge max(Σ_g P_j, 0) is an epigraph slack t ≥ Σ_g P_j.
        """
        terms = checked_objective_terms(model, problem.robot)
        if terms is None:
            raise InvalidInput("energy_model", "a model with objective terms (the electrical "
                               f"and copper models need a robot with drive data for "
                               f"'{model.name}')", f"{model.name} on robot "
                               f"'{problem.robot.name}'")
        m = ds.shape[0]
        path = terms.domain == "path"
        half = ca.DM(0.5 * ds) if path else ca.DM(ds) / (v[:-1] + v[1:])
        slack_parts: list[ca.SX] = []
        start_parts: list[ca.SX] = []
        obj: ca.SX = ca.SX(0.0)

        def power(j: int, taus: list[ca.SX], pis: list[ca.SX], ws: list[ca.SX]) -> ca.SX:
            p: Any = 0.0
            if terms.velocity:
                p = pis[j] if path else taus[j] * ws[j]
            if terms.copper is not None:
                res, gain = terms.copper
                p = p + float(res[j]) * (taus[j] / float(gain[j])) ** 2
            elif terms.resistance[j] != 0.0:
                p = p + float(terms.resistance[j]) * taus[j] ** 2
            if terms.constant[j] != 0.0:
                p = p + float(terms.constant[j])
            return p

        def scaled(c: float, x: ca.SX) -> ca.SX:
            return x if c == 1.0 else c * x

        split = path and all(len(joints) == 1 for joints, _ in terms.groups)
        if split:
            weight = {joints[0]: w for joints, w in terms.groups}
            lin = terms.linear
            for j in range(len(pi_r)):
                for taus, pis, ws in ((tau_r, pi_r, w_r), (tau_l, pi_l, w_l)):
                    term = power(j, taus, pis, ws)
                    if j not in weight:
                        if lin[j] != 0.0:
                            obj = obj + ca.dot(half, scaled(float(lin[j]), term))
                        continue
                    pos, neg = ca.SX.sym("p", m), ca.SX.sym("n", m)
                    slack_parts += [pos, neg]
                    add(term - pos + neg, 0.0, 0.0)
                    start_parts += [ca.fmax(term, 0.0), ca.fmax(-term, 0.0)]
                    # linear P + w max(P, 0) = (w + linear) p − linear n.
                    if weight[j] + lin[j] != 0.0:
                        obj = obj + ca.dot(half, scaled(float(weight[j] + lin[j]), pos))
                    if lin[j] != 0.0:
                        obj = obj + ca.dot(half, scaled(float(-lin[j]), neg))
        else:
            lin = terms.linear
            everyone = tuple(range(len(tau_r)))
            # One hinge over all joints with one linear coefficient c (DC bus, regen):
            # w t + c Σ_j P_j in one term.
            shared = (len(terms.groups) == 1 and terms.groups[0][0] == everyone
                      and bool(np.all(lin == lin[0])))
            for taus, pis, ws in ((tau_r, pi_r, w_r), (tau_l, pi_l, w_l)):
                powers = [power(j, taus, pis, ws) for j in range(len(taus))]
                for joints, w in terms.groups:
                    net = sum((powers[j] for j in joints[1:]), powers[joints[0]])
                    t = ca.SX.sym("t", m)
                    slack_parts.append(t)
                    add(t - net, 0.0, np.inf)
                    start_parts.append(ca.fmax(net, 0.0))
                    if shared and lin[0] != 0.0:
                        obj = obj + ca.dot(half, float(w) * t + float(lin[0]) * net)
                    else:
                        obj = obj + ca.dot(half, scaled(float(w), t))
                if shared:
                    continue
                if np.all(lin == lin[0]):  # one coefficient: c Σ_j P_j
                    if lin[0] != 0.0:
                        total = sum(powers[1:], powers[0])
                        obj = obj + ca.dot(half, scaled(float(lin[0]), total))
                else:
                    for j, c in enumerate(lin):
                        if c != 0.0:
                            obj = obj + ca.dot(half, scaled(float(c), powers[j]))
        self._slack_start = ca.vertcat(*start_parts) if start_parts else ca.SX(0, 1)
        slacks = ca.vertcat(*slack_parts) if slack_parts else ca.SX(0, 1)
        return slacks, obj, np.zeros(sum(p.shape[0] for p in slack_parts))

    def rescale_jerk(self, scale: np.ndarray | None) -> None:
        """New per-node factors on the jerk limits (N, dof), keeping the built NLP.

        Only the bounds of the jerk rows change, so the next :meth:`solve` reuses the
        IPOPT solver and its derivative functions.
        """
        lo, hi = int(self._row_offsets[self._jerk_at]), int(self._row_offsets[self._jerk_to])
        if hi == lo:
            return
        v = np.ones(self.problem.path.n)
        bound = np.concatenate([np.broadcast_to(np.asarray(r.bound, dtype=float),
                                                (np.asarray(r.expr).shape[0],))
                                for r in jerk_rows(self.problem, v, scale=scale,
                                                   joints=self._jerk_joints)])
        self.lbg[lo:hi] = -bound
        self.ubg[lo:hi] = bound

    def set_cycle_time(self, cycle_time: CycleTime) -> None:
        """New bounds of the cycle-time row (fixed T or T ≤ T_max), keeping the built NLP.

        Only that row's bounds depend on the cycle time, so the next :meth:`solve`
        reuses the IPOPT solver and its derivative functions (a Pareto front's points).

        Raises:
            InvalidInput: the NLP was built without a cycle-time row, or ``cycle_time``
                is free.
        """
        if self._time_row is None or cycle_time.value is None:
            raise InvalidInput("cycle_time", "a fixed or maximum cycle time, on an NLP built "
                               "with one", str(cycle_time))
        i = int(self._row_offsets[self._time_row])
        self.lbg[i] = cycle_time.value if cycle_time.kind == "fixed" else 0.0
        self.ubg[i] = cycle_time.value

    def solve(self, x0: np.ndarray, *, tol: float = 1e-8, max_iter: int = 3000,
              print_level: int = 0) -> NLPResult:
        """Solve with IPOPT from x0 (slacks initialised to their tight values).

        The IPOPT solver is built on the first call and reused by later ones (with the
        first call's options); the result's ``build_time`` is the NLP's construction on
        the first call and ~0 on later ones.
        """
        t0 = time.perf_counter()
        first = self._solver is None
        if first:
            nlp = {"x": self.w, "f": self.objective, "g": self.g}
            opts: dict[str, Any] = {
                "ipopt.print_level": print_level,
                "print_time": False,
                "ipopt.tol": tol,
                "ipopt.acceptable_tol": 1e-6,
                "ipopt.max_iter": max_iter,
                "ipopt.mu_strategy": "adaptive",
                "ipopt.sb": "yes",
            }
            self._solver = ca.nlpsol("energy_nlp", "ipopt", nlp, opts)
        solver = self._solver
        created = time.perf_counter() - t0
        self.build_time += created
        t1 = time.perf_counter()
        x0 = np.clip(np.asarray(x0, dtype=float), self.lbw[: self.n_x], self.ubw[: self.n_x])
        s0 = np.array(self._slack_init(x0)).ravel() + 1e-6
        res = solver(x0=np.concatenate([x0, s0]), lbx=self.lbw, ubx=self.ubw, lbg=self.lbg,
                     ubg=self.ubg)
        solve_time = time.perf_counter() - t1
        stats = solver.stats()
        w = np.array(res["x"]).ravel()
        x = w[: self.n_x]
        return NLPResult(
            x=x,
            v=np.array(self._v_fun(x)).ravel(),
            objective=float(res["f"]),
            return_status=str(stats.get("return_status", "")),
            success=bool(stats.get("success", False)),
            iterations=int(stats.get("iter_count", 0)),
            build_time=self.build_time if first else created,
            solve_time=solve_time,
        )
