"""Time-optimal time law by TOPP-RA (the ``toppra`` package), design §4 baseline.

toppra runs on the problem's own joint path and grid: the path is handed over as a
:class:`toppra.interpolator.AbstractGeometricPath` that returns the exact q, q', q'' of
the :class:`~joulepath.joint_path.JointPath` at its nodes (and its C² quintic Hermite
interpolant between them), and ``gridpoints`` is the problem's grid, so toppra's stage
k is joulepath's interval k. With toppra's "interpolation" discretisation every
constraint holds at both ends of every interval with that interval's acceleration —
joulepath's convention (:mod:`joulepath.profile`).

Constraints: toppra's JointVelocityConstraint (the problem's velocity bounds, including
the trusted friction range), JointAccelerationConstraint and JointTorqueConstraint with
Pinocchio's RNEA as inverse dynamics and the friction's breakaway (Coulomb) level as
``fs_coef``. Three extra toppra LinearConstraints carry what those cannot express:
``min_speed`` (bounds on x = ṡ²), the cyclic seam (bounds on u = s̈) and the torque
limit where friction jumps inside an interval (a joint reversing between two nodes, a
rest-to-rest end: see :func:`friction_envelope`), without which the trajectory breaks
the torque limit between the nodes.

toppra cannot model viscous or Stribeck friction. The profile is therefore checked with
the full friction law at both ends of every interval; where a joint's torque exceeds its
limit, that joint's toppra limit (the side that is exceeded) is lowered by the friction
toppra missed at the offending nodes (at least by the excess) and toppra runs again, a
few rounds (``info["derating"]``). The same is done for the ~1e-9 excess toppra's solver
can leave on an acceleration limit. The derating is per joint, along the whole path, so
toppra's profile is slower than necessary where viscous friction matters; the own pass
(:mod:`joulepath.timelaw.topp`) handles the exact friction per node.

Boundary ``"cyclic"``: toppra cannot couple the two ends of the path, so a(0) = a(L) is
imposed as a = 0 on the first and last interval (u bounds) and the largest common end
speed is found by bisection on toppra's controllable sets.

What the two time-optimal methods share (exact interval-end torques, the friction
envelope, active-limit reports, the infeasibility diagnosis) is in
:mod:`joulepath.timelaw._topp_common`; the cycle-time handling in
:func:`joulepath.timelaw._topp_finish.finish`.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from joulepath.errors import InvalidInput
from joulepath.joint_path import JointPath
from joulepath.profile import Profile
from joulepath.timelaw._topp_common import (
    INTERIOR,
    MAX_REFINE,
    b_caps,
    cyclic_speed,
    diagnose_infeasible,
    friction_envelope,
    interior_rows,
    node_friction,
    refine_interior,
    torque_excess,
)
from joulepath.timelaw._topp_finish import finish
from joulepath.timelaw.problem import Problem
from joulepath.timelaw.solution import Solution, SolutionInfo, Status, failed

METHOD = "time_optimal"

#: Finite stand-in for an infinite limit handed to toppra.
_TOPPRA_BIG = 1e9
#: Excess over a limit [fraction of it] accepted without derating (verify allows 1e-6;
#: toppra's solver leaves ~1e-9 on acceleration limits).
_EXCESS_TOL = 1e-8
#: Derating rounds at most.
_MAX_ROUNDS = 8




def _toppra_path(jp: JointPath) -> Any:
    """The joint path as a toppra geometric path (exact node values on the grid)."""
    from toppra.interpolator import AbstractGeometricPath

    class _GridPath(AbstractGeometricPath):
        def __init__(self, path: JointPath) -> None:
            self._jp = path
            self._nodes = (path.q, path.dq, path.ddq)

        def __call__(self, path_positions: Any, order: int = 0) -> np.ndarray:
            x = np.asarray(path_positions, dtype=float)
            flat = np.atleast_1d(x)
            if order not in (0, 1, 2):
                raise InvalidInput("order", "0, 1 or 2", repr(order))
            s = self._jp.s
            k = np.clip(np.searchsorted(s, flat), 0, s.shape[0] - 1)
            on_node = s[k] == flat
            out = np.empty((flat.shape[0], self._jp.dof))
            out[on_node] = self._nodes[order][k[on_node]]
            if not np.all(on_node):
                out[~on_node] = self._jp.interpolate(flat[~on_node])[order]
            return out[0] if x.ndim == 0 else out

        @property
        def dof(self) -> int:
            return self._jp.dof

        @property
        def path_interval(self) -> np.ndarray:
            return np.array([self._jp.s[0], self._jp.s[-1]])

    return _GridPath(jp)


def _bounds_constraint(n: int, x_min: np.ndarray | None, flat_ends: bool) -> Any:
    """A toppra LinearConstraint with only bounds on x = ṡ² (min speed) and u = s̈ (seam)."""
    from toppra.constraint import LinearConstraint

    class _Bounds(LinearConstraint):
        def __init__(self) -> None:
            super().__init__()
            self._format_string = "    joulepath bounds (min speed, cyclic seam)\n"

        def compute_constraint_params(self, path: Any, gridpoints: np.ndarray,
                                      *args: Any, **kwargs: Any) -> tuple[Any, ...]:
            xbound = None
            ubound = None
            if x_min is not None:
                xbound = np.column_stack([x_min, np.full(n, _TOPPRA_BIG)])
            if flat_ends:
                ubound = np.column_stack([np.full(n, -_TOPPRA_BIG), np.full(n, _TOPPRA_BIG)])
                ubound[0] = 0.0
                # toppra's forward pass lowers every ṡ² by up to 1e-8 m²/s² (its TINY), so
                # the last interval cannot be held at exactly a = 0: allow that much.
                slack = 10 * 1e-8 / (2.0 * (gridpoints[-1] - gridpoints[-2]))
                ubound[n - 2] = [-slack, slack]
            return None, None, None, None, None, ubound, xbound

    return _Bounds()


def _finite(a: np.ndarray) -> np.ndarray:
    return np.where(np.isfinite(a), a, _TOPPRA_BIG)


def _envelope_constraint(problem: Problem, p_up: np.ndarray, p_lo: np.ndarray,
                         tau_lim: np.ndarray, disc: Any) -> Any:
    """Torque rows toppra lacks: friction envelope at reversals and rest ends.

    At the nodes where :func:`friction_envelope` differs from toppra's ``fs_coef``
    friction, m a + c b + g + p_up ≤ τ_hi and m a + c b + g + p_lo ≥ τ_lo; elsewhere void
    rows. Same discretisation as the other constraints.
    """
    from toppra.constraint import DiscretizationType, LinearConstraint
    from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

    dyn = problem.dynamics
    dof = problem.robot.dof
    coulomb = _coulomb_model(problem)
    special = (p_up != coulomb) | (p_lo != coulomb)
    a = np.hstack([np.where(special, dyn.m, 0.0), np.where(special, -dyn.m, 0.0)])
    b = np.hstack([np.where(special, dyn.c, 0.0), np.where(special, -dyn.c, 0.0)])
    c = np.hstack([np.where(special, dyn.g + p_up - tau_lim[:, 1], -1.0),
                   np.where(special, tau_lim[:, 0] - dyn.g - p_lo, -1.0)])
    f_mat = np.eye(2 * dof)
    g_vec = np.zeros(2 * dof)

    class _Envelope(LinearConstraint):
        def __init__(self) -> None:
            super().__init__()
            self.set_discretization_type(disc)
            self.identical = True
            self._format_string = "    joulepath torque at joint reversals and rest ends\n"

        def compute_constraint_params(self, path: Any, gridpoints: np.ndarray,
                                      *args: Any, **kwargs: Any) -> tuple[Any, ...]:
            if self.discretization_type == DiscretizationType.Interpolation:
                return canlinear_colloc_to_interpolate(a, b, c, f_mat, g_vec, None, None,
                                                       gridpoints, identical=True)
            return a, b, c, f_mat, g_vec, None, None

    return _Envelope()


def _interior_constraint(problem: Problem, sigma: np.ndarray) -> Any:
    """:func:`interior_rows` as a toppra collocation constraint on stage k's (u, x).

    With x = b_k and b_{k+1} = x + 2Δs_k u, a row lo ≤ P b_k + Q b_{k+1} ≤ hi reads
    lo ≤ 2Δs_k Q u + (P + Q) x ≤ hi; infinite bounds and the last grid point are void.
    """
    from toppra.constraint import DiscretizationType, LinearConstraint

    p, q, lo, hi = interior_rows(problem, sigma)
    ds = np.diff(problem.s)[:, None]
    zero = np.zeros((1, p.shape[1]))
    a_row = np.vstack([2.0 * ds * q, zero])
    b_row = np.vstack([p + q, zero])
    up, down = np.isfinite(np.vstack([hi, zero])), np.isfinite(np.vstack([lo, -np.inf + zero]))
    a = np.hstack([np.where(up, a_row, 0.0), np.where(down, -a_row, 0.0)])
    b = np.hstack([np.where(up, b_row, 0.0), np.where(down, -b_row, 0.0)])
    c = np.hstack([np.where(up, -np.vstack([hi, zero]), -1.0),
                   np.where(down, np.vstack([lo, zero]), -1.0)])
    f_mat = np.eye(a.shape[1])
    g_vec = np.zeros(a.shape[1])

    class _Interior(LinearConstraint):
        def __init__(self) -> None:
            super().__init__()
            self.set_discretization_type(DiscretizationType.Collocation)
            self.identical = True
            self._format_string = "    joulepath velocity/acceleration inside intervals\n"

        def compute_constraint_params(self, path: Any, gridpoints: np.ndarray,
                                      *args: Any, **kwargs: Any) -> tuple[Any, ...]:
            return a, b, c, f_mat, g_vec, None, None

    return _Interior()


def _coulomb_model(problem: Problem) -> np.ndarray:
    """The friction toppra models: fs_coef · sign(q'), (N, dof) [N·m]."""
    return _fs_coef(problem) * np.sign(problem.path.dq)


def _fs_coef(problem: Problem) -> np.ndarray:
    return np.array([0.5 * (f.coulomb(1) + f.coulomb(-1)) for f in problem.robot.friction])


def _excess(problem: Problem, profile: Profile,
            model: tuple[np.ndarray, np.ndarray]
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Exact excess over the true limits per joint and side, and what toppra missed.

    Args:
        problem: the problem.
        profile: toppra's profile.
        model: friction toppra was given on the upper and lower limit, (N, dof) each.

    Returns:
        torque excess (dof, 2) [N·m] (below the lower limit, above the upper one),
        friction toppra did not model at the violating nodes, (dof, 2) [N·m] (the worst
        one, on the harmful side), acceleration excess (dof, 2) [rad/s²], and whether
        anything exceeds the tolerance.
    """
    lim = problem.joint_limits
    jp = problem.path
    up, down = torque_excess(problem, profile)
    phi = node_friction(problem, profile.b)
    p_up, _, p_lo, _ = friction_envelope(problem, phi, np.zeros_like(phi), phi,
                                         bool(profile.b[0] <= 0), bool(profile.b[-1] <= 0))
    tol_t = _EXCESS_TOL * _finite(lim.tau_max)
    missed_up = np.where(up > tol_t, p_up - model[0], -np.inf)
    missed_lo = np.where(down > tol_t, model[1] - p_lo, -np.inf)
    a = profile.a[:, None]
    acc = np.vstack([jp.dq[:-1] * a + jp.ddq[:-1] * profile.b[:-1, None],
                     jp.dq[1:] * a + jp.ddq[1:] * profile.b[1:, None]])
    t_ex = np.column_stack([np.max(down, axis=0), np.max(up, axis=0)])
    missed = np.column_stack([np.max(missed_lo, axis=0), np.max(missed_up, axis=0)])
    a_ex = np.column_stack([np.max(-lim.qdd_max - acc, axis=0),
                            np.max(acc - lim.qdd_max, axis=0)])
    tol_a = _EXCESS_TOL * _finite(lim.qdd_max)[:, None]
    left = bool(np.any(t_ex > tol_t[:, None]) or np.any(a_ex > tol_a))
    return np.maximum(t_ex, 0.0), np.maximum(missed, 0.0), np.maximum(a_ex, 0.0), left


def solve(problem: Problem, *, scheme: str = "interpolation") -> Solution:
    """Time-optimal time law by TOPP-RA through the ``toppra`` package.

    Args:
        problem: the time-law problem. Boundary ``"rest"``: ṡ = 0 at both ends;
            ``"cyclic"``: the largest common end speed, with a = 0 on the first and last
            interval. Cycle time as in :func:`finish`.
        scheme: toppra's discretisation, ``"interpolation"`` (joulepath's convention:
            constraints at both ends of every interval) or ``"collocation"`` (at the
            start of each interval only; the check at both ends may then fail).

    Returns:
        The verified solution (method ``"time_optimal"``). ``info``: ``t_min_s`` [s],
        ``active`` (see :func:`active_constraints`), ``derating`` (how far toppra's
        limits were lowered per joint to absorb friction toppra cannot model),
        ``friction`` and, for cyclic motions, ``seam``.

    Raises:
        InvalidInput: an unknown scheme.
    """
    if scheme not in ("interpolation", "collocation"):
        raise InvalidInput("scheme", "'interpolation' or 'collocation'", repr(scheme))
    import toppra.algorithm as talgo  # imports matplotlib: only when used, and untimed
    import toppra.constraint as tcons

    t0 = time.perf_counter()

    disc = (tcons.DiscretizationType.Interpolation if scheme == "interpolation"
            else tcons.DiscretizationType.Collocation)
    lim = problem.joint_limits
    robot = problem.robot
    n = problem.path.n
    path = _toppra_path(problem.path)
    grid = np.array(problem.s)
    cyclic = problem.boundary == "cyclic"
    x_min = None
    if problem.min_speed > 0:
        x_min = np.full(n, problem.min_speed**2)
        if not cyclic:
            x_min[[0, -1]] = 0.0
    extra = [_bounds_constraint(n, x_min, cyclic)] if (x_min is not None or cyclic) else []
    fs = _fs_coef(problem)
    coulomb = _coulomb_model(problem)
    p_up, _, p_lo, _ = friction_envelope(problem, coulomb, np.zeros_like(coulomb), coulomb,
                                         not cyclic, not cyclic)
    need_envelope = bool(np.any(p_up != coulomb) or np.any(p_lo != coulomb))
    vel = tcons.JointVelocityConstraint(_finite(problem.velocity_bounds()))
    tau_lim = np.column_stack([-_finite(lim.tau_max), _finite(lim.tau_max)])
    acc_lim = np.column_stack([-_finite(lim.qdd_max), _finite(lim.qdd_max)])
    info: SolutionInfo = {
        "scheme": scheme,
        "friction": "toppra models Coulomb friction only (fs_coef); viscous/Stribeck "
                    "excess absorbed by derating the joint's torque limit",
    }
    if cyclic:
        info["seam"] = ("toppra cannot enforce a(0) = a(L) between the two ends; imposed "
                        "as a = 0 on the first and last interval")
    prof: Profile | None = None
    rounds = 0
    reason = ""
    used = tau_lim
    sigma = INTERIOR
    for rounds in range(1, _MAX_ROUNDS + 1):  # noqa: B007 - reported below
        used = tau_lim
        cons = [vel, tcons.JointAccelerationConstraint(acc_lim, disc),
                tcons.JointTorqueConstraint(robot.rnea, tau_lim, fs, disc), *extra,
                _interior_constraint(problem, sigma)]
        if need_envelope:
            cons.append(_envelope_constraint(problem, p_up, p_lo, tau_lim, disc))
        inst = talgo.TOPPRA(cons, path, gridpoints=grid, solver_wrapper="seidel")
        sd = None
        if cyclic:
            # At the largest common speed the controllable sets pinch to a point somewhere;
            # toppra's forward pass (which lowers ṡ² by 1e-8 per step) may not get through,
            # so back off a little until it does.
            x_top = _toppra_cyclic_speed(inst, problem)
            for back in (0.0, 1e-6, 1e-5, 1e-4, 1e-3):
                x = x_top * (1.0 - back)
                sd = inst.compute_parameterization(np.sqrt(x), np.sqrt(x))[1] if x > 0 else None
                if sd is not None and np.all(np.isfinite(sd)):
                    info["cyclic_backoff"] = back
                    break
        else:
            x = 0.0
            sd = inst.compute_parameterization(0.0, 0.0)[1]
        if sd is None or np.any(~np.isfinite(sd)):
            reason = ("no common end speed allows a cyclic motion" if cyclic and x <= 0 else
                      f"toppra: {inst.problem_data.return_code.value}")
            prof = None
            break
        b = np.asarray(sd, dtype=float) ** 2
        b[0] = b[-1] = x
        try:
            prof = Profile(problem.s, b)
        except InvalidInput as e:
            reason = f"toppra's profile stalls: {e}"
            prof = None
            break
        t_ex, missed, a_ex, left = _excess(problem, prof, (p_up, p_lo))
        more = refine_interior(problem, sigma, prof) if rounds < _MAX_ROUNDS else None
        if more is not None and sigma.shape[-1] < INTERIOR.shape[0] + MAX_REFINE - 1:
            sigma = more  # a row at the worst point inside every interval, then again
            continue
        if not left:
            break
        # Lower toppra's limit by the friction it missed where the exact torque breaks the
        # limit (all of it at once: toppra's own row need not bind there), at least by the
        # excess (for the rest, e.g. solver tolerance), plus a hair; then run again.
        derate = np.column_stack([tau_lim[:, 0] + _finite(lim.tau_max),
                                  _finite(lim.tau_max) - tau_lim[:, 1]])
        pad_t = 1e-7 * _finite(lim.tau_max)[:, None]
        pad_a = 1e-7 * _finite(lim.qdd_max)[:, None]
        derate = np.where(t_ex > 0, np.maximum(derate + t_ex, missed) + pad_t, derate)
        tau_lim = np.column_stack([derate[:, 0] - _finite(lim.tau_max),
                                   _finite(lim.tau_max) - derate[:, 1]])
        acc_lim = acc_lim + np.where(a_ex > 0, a_ex + pad_a, 0.0) * np.array([1.0, -1.0])
        if np.any(tau_lim[:, 0] >= tau_lim[:, 1]) or np.any(acc_lim[:, 0] >= acc_lim[:, 1]):
            break
    full = _finite(lim.tau_max)
    info["derating"] = {name: (float(used[j, 0] + full[j]), float(full[j] - used[j, 1]))
                        for j, name in enumerate(robot.joint_names)
                        if used[j, 0] != -full[j] or used[j, 1] != full[j]}
    info["rounds"] = rounds
    elapsed = time.perf_counter() - t0
    if prof is None and rounds > 1:
        # Only the derated limits failed: toppra's friction model, not the problem.
        return failed(METHOD, Status.FAILED,
                      f"toppra found no profile once its torque limits were lowered for the "
                      f"friction it cannot model ({reason}); the own pass (topp_own) handles "
                      "the exact friction", solve_time=elapsed, iterations=rounds, **info)
    if prof is None:
        why = diagnose_infeasible(problem, reason, lambda p: solve(p, scheme=scheme).profile)
        return failed(METHOD, Status.INFEASIBLE, why,
                      solve_time=elapsed, iterations=rounds, **info)
    return finish(problem, prof, METHOD, solve_time=elapsed, iterations=rounds, info=info)


def _toppra_cyclic_speed(inst: Any, problem: Problem) -> float:
    """Largest common end speed² toppra can connect (bisection on its controllable sets)."""
    caps = b_caps(problem)
    top = float(min(caps[0], caps[1], caps[-2], caps[-1], 1e12))

    def ok(x: float) -> bool:
        sd = float(np.sqrt(x))
        k = inst.compute_controllable_sets(sd, sd)
        return bool(np.all(np.isfinite(k)) and k[0, 0] <= x * (1 + 1e-12)
                    and x <= k[0, 1] * (1 + 1e-12))

    return cyclic_speed(ok, top)
