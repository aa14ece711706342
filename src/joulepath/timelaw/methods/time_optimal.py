"""Time-optimal time law by TOPP-RA (the ``toppra`` package), design §4 baseline.

toppra runs on the problem's own joint path and grid: the path is handed over as a
:class:`toppra.interpolator.AbstractGeometricPath` that returns the exact q, q', q'' of
the :class:`~joulepath.joint_path.JointPath` at its nodes (and its C² quintic Hermite
interpolant between them), and ``gridpoints`` is the problem's grid, so toppra's stage
k is joulepath's interval k. With toppra's "interpolation" discretisation every
constraint holds at both ends of every interval with that interval's acceleration —
joulepath's convention (:mod:`joulepath.profile`).

Constraints: toppra's JointVelocityConstraint (the problem's velocity bounds, including
the trusted friction range) and JointAccelerationConstraint; the torque limits as a
toppra LinearConstraint holding the robot's full friction law (Coulomb, viscous,
Stribeck, …), linearised per node at the previous pass's profile and settled over a few
passes — the same rows and passes as our own pass
(:mod:`joulepath.timelaw.solvers._friction_passes`), with the envelope of friction where it jumps
inside an interval (a joint reversing between two nodes, a rest-to-rest end). Two more
LinearConstraints carry ``min_speed`` (bounds on x = ṡ²) and the cyclic seam (bounds on
u = s̈), and one the velocity and acceleration limits inside the intervals. Every pass's
profile is checked with the exact friction law at both ends of every interval; the
~1e-9 that toppra's solver can leave on a limit is absorbed by a margin of that size.

Boundary ``"cyclic"``: toppra cannot couple the two ends of the path, so a(0) = a(L) is
imposed as a = 0 on the first and last interval (u bounds) and the largest common end
speed is the top of toppra's controllable set at the start for a free end speed, checked
(bisection on the controllable sets where that check fails).

What the two time-optimal methods share (exact interval-end torques, the friction
envelope, active-limit reports, the infeasibility diagnosis) is in
:mod:`joulepath.timelaw.solvers._topp_common`; the cycle-time handling in
:func:`joulepath.timelaw.methods._topp_finish.finish`.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from joulepath.errors import InvalidInput
from joulepath.joint_path import JointPath
from joulepath.profile import Profile
from joulepath.timelaw.methods._topp_finish import finish
from joulepath.timelaw.problem import Problem
from joulepath.timelaw.solution import Solution, SolutionInfo, Status, failed
from joulepath.timelaw.solvers._friction_passes import Envelope, Rows, settle, torque_rows
from joulepath.timelaw.solvers._reachability import BIG
from joulepath.timelaw.solvers._topp_common import (
    INTERIOR,
    MAX_REFINE,
    b_caps,
    cyclic_speed_from_sets,
    diagnose_infeasible,
    interior_rows,
    refine_interior,
)

METHOD = "time_optimal"

#: Finite stand-in for an infinite limit handed to toppra.
_TOPPRA_BIG = 1e9
#: Excess over a limit [fraction of it] accepted without a margin (verify allows 1e-6;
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


def _bounds_constraint(n: int, x_min: np.ndarray | None, flat_ends: bool,
                      x_max: np.ndarray | None = None, u_max: float = np.inf) -> Any:
    """A toppra LinearConstraint with only bounds on x = ṡ² and u = s̈.

    x: the min speed and the path box's floor (``x_min``) and cap (``x_max``); u: the
    TCP acceleration limit ``u_max`` and the cyclic seam (``flat_ends``).
    """
    from toppra.constraint import LinearConstraint

    class _Bounds(LinearConstraint):
        def __init__(self) -> None:
            super().__init__()
            self._format_string = "    joulepath bounds (min speed, cyclic seam)\n"

        def compute_constraint_params(self, path: Any, gridpoints: np.ndarray,
                                      *args: Any, **kwargs: Any) -> tuple[Any, ...]:
            xbound = None
            ubound = None
            if x_min is not None or x_max is not None:
                xbound = np.column_stack([np.zeros(n) if x_min is None else x_min,
                                          np.full(n, _TOPPRA_BIG) if x_max is None
                                          else np.minimum(x_max, _TOPPRA_BIG)])
            u_top = min(float(u_max), _TOPPRA_BIG)
            if flat_ends or np.isfinite(u_max):
                ubound = np.column_stack([np.full(n, -u_top), np.full(n, u_top)])
            if flat_ends:
                assert ubound is not None
                ubound[0] = 0.0
                # toppra's forward pass lowers every ṡ² by up to 1e-8 m²/s² (its TINY), so
                # the last interval cannot be held at exactly a = 0: allow that much.
                slack = 10 * 1e-8 / (2.0 * (gridpoints[-1] - gridpoints[-2]))
                ubound[n - 2] = [-slack, slack]
            return None, None, None, None, None, ubound, xbound

    return _Bounds()


def _finite(a: np.ndarray) -> np.ndarray:
    return np.where(np.isfinite(a), a, _TOPPRA_BIG)


def _torque_constraint(rows: Rows, disc: Any) -> Any:
    """Torque rows lo ≤ α u + β x + γ ≤ hi at every node as a toppra constraint.

    The rows are :func:`~joulepath.timelaw.solvers._friction_passes.torque_rows` (the exact
    friction law linearised at the last pass, its envelope at reversals and rest ends);
    bounds at ±BIG are void rows. With the interpolation scheme each stage holds the
    rows of both of its nodes, as the other constraints do.
    """
    from toppra.constraint import DiscretizationType, LinearConstraint
    from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

    alpha, beta, gamma, lo, hi = rows
    up, down = hi < BIG, lo > -BIG
    a = np.hstack([np.where(up, alpha, 0.0), np.where(down, -alpha, 0.0)])
    b = np.hstack([np.where(up, beta, 0.0), np.where(down, -beta, 0.0)])
    c = np.hstack([np.where(up, gamma - hi, -1.0), np.where(down, lo - gamma, -1.0)])
    f_mat = np.eye(a.shape[1])
    g_vec = np.zeros(a.shape[1])

    class _Torque(LinearConstraint):
        def __init__(self) -> None:
            super().__init__()
            self.set_discretization_type(disc)
            self.identical = True
            self._format_string = "    joulepath torque rows (exact friction, linearised)\n"

        def compute_constraint_params(self, path: Any, gridpoints: np.ndarray,
                                      *args: Any, **kwargs: Any) -> tuple[Any, ...]:
            if self.discretization_type == DiscretizationType.Interpolation:
                return canlinear_colloc_to_interpolate(a, b, c, f_mat, g_vec, None, None,
                                                       gridpoints, identical=True)
            return a, b, c, f_mat, g_vec, None, None

    return _Torque()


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
        ``active`` (see :func:`active_constraints`), ``rounds`` (interior-row and
        acceleration-margin rounds), ``passes`` (friction passes, all rounds),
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
    n = problem.path.n
    path = _toppra_path(problem.path)
    grid = np.array(problem.s)
    cyclic = problem.boundary == "cyclic"
    x_min = x_max = None
    if problem.has_floor:
        x_min = problem.b_floor()
        if not cyclic:
            x_min[[0, -1]] = 0.0
    box = problem.path_box
    if box is not None and np.any(np.isfinite(box.b_hi)):
        x_max = np.array(box.b_hi, dtype=float)
    boxed = x_min is not None or x_max is not None or np.isfinite(problem.a_max)
    extra = [_bounds_constraint(n, x_min, cyclic, x_max, problem.a_max)] \
        if (boxed or cyclic) else []
    vel = tcons.JointVelocityConstraint(_finite(problem.velocity_bounds()))
    acc_lim = np.column_stack([-_finite(lim.qdd_max), _finite(lim.qdd_max)])
    info: SolutionInfo = {
        "scheme": scheme,
        "friction": "exact law in the torque rows, linearised per node and pass "
                    "(see timelaw/solvers/_friction_passes.py)",
    }
    if cyclic:
        info["seam"] = ("toppra cannot enforce a(0) = a(L) between the two ends; imposed "
                        "as a = 0 on the first and last interval")
    rest = (not cyclic, not cyclic)
    prof: Profile | None = None
    rounds = passes = 0
    reason = ""
    sigma = INTERIOR

    def run(fric: Envelope, mu_hi: np.ndarray, mu_lo: np.ndarray
            ) -> tuple[np.ndarray | None, str]:
        cons = [vel, tcons.JointAccelerationConstraint(acc_lim, disc), *extra,
                _interior_constraint(problem, sigma),
                _torque_constraint(torque_rows(problem, fric, mu_hi, mu_lo), disc)]
        inst = talgo.TOPPRA(cons, path, gridpoints=grid, solver_wrapper="seidel")
        _memoise_sets(inst)
        sd = None
        x = 0.0
        if cyclic:
            # At the largest common speed the controllable sets pinch to a point somewhere;
            # toppra's forward pass (which lowers ṡ² by 1e-8 per step) may not get through,
            # so back off a little until it does.
            x_top = _toppra_cyclic_speed(inst, problem)
            for back in (0.0, 1e-9, 1e-6, 1e-5, 1e-4, 1e-3):
                x = x_top * (1.0 - back)
                sd = inst.compute_parameterization(np.sqrt(x), np.sqrt(x))[1] if x > 0 else None
                if sd is not None and np.all(np.isfinite(sd)):
                    info["cyclic_backoff"] = back
                    break
        else:
            sd = inst.compute_parameterization(0.0, 0.0)[1]
        if sd is None or np.any(~np.isfinite(sd)):
            return None, ("no common end speed allows a cyclic motion" if cyclic and x <= 0
                          else f"toppra: {inst.problem_data.return_code.value}")
        b = np.asarray(sd, dtype=float) ** 2
        b[0] = b[-1] = x
        return b, ""

    for rounds in range(1, _MAX_ROUNDS + 1):  # noqa: B007 - reported below
        prof, reason, k = settle(problem, rest, run, torque_tol=_EXCESS_TOL, pad_excess=True)
        passes += k
        if prof is None:
            break
        dense = rounds < _MAX_ROUNDS and (problem.jerk_max is None or JERK_DENSE_CHECK)
        more = refine_interior(problem, sigma, prof) if dense else None
        if more is not None and sigma.shape[-1] < INTERIOR.shape[0] + MAX_REFINE - 1:
            sigma = more  # a row at the worst point inside every interval, then again
            continue
        a_ex = _acceleration_excess(problem, prof)
        if not np.any(a_ex > _EXCESS_TOL * _finite(lim.qdd_max)[:, None]):
            break
        # toppra's solver leaves ~1e-9 on acceleration limits: tighten by it, run again.
        pad_a = 1e-7 * _finite(lim.qdd_max)[:, None]
        acc_lim = acc_lim + np.where(a_ex > 0, a_ex + pad_a, 0.0) * np.array([1.0, -1.0])
        if np.any(acc_lim[:, 0] >= acc_lim[:, 1]):
            break
    info["rounds"] = rounds
    info["passes"] = passes
    elapsed = time.perf_counter() - t0
    if prof is None and passes > 1:
        # Pass 0 (friction at its breakaway level) found a profile; the exact friction
        # law did not let the linearisation settle within the limits.
        return failed(METHOD, Status.FAILED,
                      f"friction linearisation did not end within the limits after {passes} "
                      f"toppra passes: {reason}", solve_time=elapsed, iterations=rounds,
                      **info)
    if prof is None:
        why = diagnose_infeasible(problem, reason, lambda p: solve(p, scheme=scheme).profile)
        return failed(METHOD, Status.INFEASIBLE, why,
                      solve_time=elapsed, iterations=rounds, **info)
    return finish(problem, prof, METHOD, solve_time=elapsed, iterations=rounds, info=info)


def _acceleration_excess(problem: Problem, profile: Profile) -> np.ndarray:
    """Joint acceleration beyond its limit at the interval ends, (dof, 2) [rad/s²].

    Columns: the worst excess below the lower and above the upper limit (≤ 0 where met).
    """
    lim = problem.joint_limits
    jp = problem.path
    a = profile.a[:, None]
    acc = np.vstack([jp.dq[:-1] * a + jp.ddq[:-1] * profile.b[:-1, None],
                     jp.dq[1:] * a + jp.ddq[1:] * profile.b[1:, None]])
    return np.column_stack([np.max(-lim.qdd_max - acc, axis=0),
                            np.max(acc - lim.qdd_max, axis=0)])


#: Relative precision of the common end speed² when the problem has jerk limits: the
#: TOPP-RA profile is then only the start of the jerk-limited solve, whose end speed is
#: free (33 bisection steps to 1e-10 took 1.5 s of the 1.6 s toppra pass on the 6-DOF
#: circle, N = 1000; 10 steps to 1e-3 suffice for a start).
JERK_CYCLIC_TOL = 1e-3


#: With jerk limits, run the dense check inside the intervals (and the rounds with more
#: interior rows it asks for) on TOPP-RA's profile (True, before), or not (False): that
#: profile is then only the jerk stage's start and the source of its row screening, the
#: jerk stage writes the interior rows of the joints near them itself
#: (:func:`joulepath.timelaw.solvers._time_ipm.jerk_time_optimal`), and its answer is
#: verified on its own (6-DOF circle, N = 1000: ~20 ms of the call).
JERK_DENSE_CHECK = False


#: Splice a backward pass into the first one of the same instance where the two meet
#: (:func:`_memoise_sets`; False: every pass runs to the start).
SPLICE_SETS = True


def _memoise_sets(inst: Any) -> None:
    """Keep toppra's controllable sets per end-speed interval on the instance.

    The cyclic search's last check computes the sets for the end speed it returns, and
    ``compute_parameterization`` computes them again before its forward pass: one
    backward pass of N one-step LPs (~1/3 of a raw toppra solve) saved. And a later
    pass (another end interval) stops where its set equals the first pass's at the same
    node (:data:`SPLICE_SETS`): K_k is a function of K_{k+1} alone, so from there on
    both passes are the same; the rest is copied. Away from the end the sets forget the
    end speed, so the check's pass after the free-end pass covers only the braking
    distance at the end.
    """
    raw = inst.compute_controllable_sets
    memo: dict[tuple[float, float], np.ndarray] = {}
    first: list[np.ndarray] = []

    def sets(sdmin: float, sdmax: float) -> np.ndarray:
        key = (float(sdmin), float(sdmax))
        if key not in memo:
            if SPLICE_SETS and first:
                memo[key] = _spliced_sets(inst, sdmin, sdmax, first[0])
            else:
                memo[key] = np.array(raw(sdmin, sdmax), dtype=float)
                if np.all(np.isfinite(memo[key])):
                    first.append(memo[key])
        return _closed_sets(memo[key])

    inst.compute_controllable_sets = sets


#: A controllable set whose ends cross by at most this fraction of their size is a point
#: that rounding reversed (:func:`_closed_sets`); in the case found (issue 17/18) a
#: 5.4e-3 m²/s² point's ends crossed by 4.3e-18 m²/s² (8e-16 relative).
SET_ROUNDING = 1e-12


def _closed_sets(k_sets: np.ndarray) -> np.ndarray:
    """The controllable sets with the ends of rounding-reversed points joined, (N+1, 2).

    Where a node's speed is fixed (a path box with lo = hi: a fly-by's kept process part),
    K_k is one point. toppra's seidel solver finds its two ends by two 2-D LPs (max x and
    min x) whose optimum it computes on the line of the row it projected on last; with a
    steep acceleration row (large q'' against q') that point's x is off the fixed value
    by a few ulps, so K_k can come out as [x_lo, x_hi] with x_lo > x_hi. Its backward pass
    goes on (a parallel row pair there has a 1e-8 tolerance), but its forward step for
    stage k−1 (x_{k−1} given: a 1-D LP in u, x_{k−1} + 2Δu ∈ K_k) compares the u interval's
    ends without one: the interval is empty, the step is retried 10 times at a lower
    x_{k−1} (off its own fixed value, so again empty) and the pass ends as "Error:
    Unknown issue". A reversal is set to its ends' midpoint (within ulps of the fixed
    value); a set reversed by more than :data:`SET_ROUNDING` of its size is left as it
    is (an empty set stays empty).
    """
    out = np.array(k_sets, dtype=float)
    lo, hi = out[:, 0], out[:, 1]
    rev = (lo > hi) & (lo - hi <= SET_ROUNDING * np.maximum(np.abs(lo), np.abs(hi)))
    if np.any(rev):
        mid = 0.5 * (lo[rev] + hi[rev])
        out[rev, 0] = out[rev, 1] = mid
    return out


def _spliced_sets(inst: Any, sdmin: float, sdmax: float, ref: np.ndarray) -> np.ndarray:
    """The backward pass of toppra (``compute_controllable_sets``) until it meets ref, (N+1, 2).

    The same steps as toppra's own loop (its ``_one_step`` per stage, sets clipped at 0,
    NaN ends the pass); where K_k equals ref_k exactly, K_0 … K_{k−1} are ref's.
    """
    n = int(inst._N)
    k_sets = np.zeros((n + 1, 2))
    k_sets[n] = [sdmin**2, sdmax**2]
    inst.solver_wrapper.setup_solver()
    for i in range(n - 1, -1, -1):
        k_sets[i] = inst._one_step(i, k_sets[i + 1])
        if k_sets[i, 0] < 0:
            k_sets[i, 0] = 0.0
        if np.isnan(k_sets[i]).any():
            return k_sets
        if k_sets[i, 0] == ref[i, 0] and k_sets[i, 1] == ref[i, 1]:
            k_sets[:i] = ref[:i]
            break
    inst.solver_wrapper.close_solver()
    return k_sets


def _toppra_cyclic_speed(inst: Any, problem: Problem) -> float:
    """Largest common end speed² toppra can connect, from its controllable sets.

    :func:`cyclic_speed_from_sets`: the top of K_0 for any end speed bounds the common
    speed, and is the answer where it is feasible (one backward pass and one check
    instead of ~37 bisection steps); else the bisection to 1e-10 relative, or with jerk
    limits to :data:`JERK_CYCLIC_TOL` from below (a slightly slower, still feasible
    common speed).
    """
    caps = b_caps(problem)
    top = float(min(caps[0], caps[1], caps[-2], caps[-1], 1e12))

    def sets(lo: float, hi: float) -> np.ndarray:
        return np.asarray(inst.compute_controllable_sets(float(np.sqrt(lo)),
                                                         float(np.sqrt(hi))))

    def start_top(lo: float, hi: float) -> float | None:
        k = sets(lo, hi)
        return float(k[0, 1]) if np.all(np.isfinite(k)) else None

    def ok(x: float) -> bool:
        k = sets(x, x)
        return bool(np.all(np.isfinite(k)) and k[0, 0] <= x * (1 + 1e-12)
                    and x <= k[0, 1] * (1 + 1e-12))

    tol = 1e-10 if problem.jerk_max is None else JERK_CYCLIC_TOL
    return cyclic_speed_from_sets(start_top, ok, top, tol)
