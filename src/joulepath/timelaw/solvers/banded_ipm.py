r"""The fast energy-optimal solver: a primal-dual interior-point method on a banded system.

The NLP is the one :mod:`joulepath.timelaw.solvers._nlp` writes for CasADi/IPOPT — there the
unknowns
are the path speeds v_k = ṡ_k, b = v², a_k = (b_{k+1} − b_k)/(2Δs_k), the energy of
:func:`joulepath.energy.profile_energy`, the smoothing term of
:mod:`joulepath.timelaw.methods.energy_optimal`, torque and acceleration limits at both ends of
every interval, box bounds on v, cycle time and boundary conditions — solved by a
hand-written interior-point method that uses its structure. Its unknowns are b = v²
(not v): torques and accelerations are affine in b, and time plus rigid-body copper
losses are convex in b (Verscheure et al. 2009), so on COPP's frictionless problem the
Newton matrix is positive definite at every iterate (no lift, no δ I; measured,
bench/SOLVER_NOTES.md round 5).

* every torque, acceleration and power term of interval k depends on (b_k, b_{k+1})
  alone, and has the form A b_k + B b_{k+1} + C + τ_f(√b_end): its gradient and Hessian
  are 2-vectors and 2×2 blocks, all evaluated at once with NumPy
  (:mod:`joulepath.timelaw.solvers._banded_eval`: values, gradients and the banded Hessian of
  one iterate in a few fused array passes over precomputed coefficients);
* the hinges max(x, 0) of the energy models (:class:`joulepath.energy.ObjectiveTerms`)
  take an epigraph slack t ≥ x, t ≥ 0 whose barrier subproblem
  min_t H t − μ log t − μ log(t − x) is solved in closed form, so the slacks never enter
  the linear algebra;
* limit rows get slacks and duals (primal-dual, infeasible start) that are eliminated
  per row;
* what is left is a symmetric pentadiagonal matrix in b (tridiagonal plus the smoothing
  term's second differences), factorised by LAPACK's banded Cholesky (dpbtrf) in O(N),
  bordered by the few dense rows of the cycle time and the cyclic boundary, which are
  solved through their Schur complement.

Globalisation is an ℓ1 merit function with backtracking and one second-order correction,
Hessian regularisation by a multiple of the identity when the Cholesky factorisation
fails (the problem is not convex), and the monotone barrier update of IPOPT; the
sufficient-decrease test uses the exact change of the slack and box barriers
(:attr:`Options.exact_barrier_decrease`). A free or bounded cycle time starts from the
caller's start scaled to its best uniform speed (:func:`scaled_start`).

Why this module is longer than ~500 lines: it is one algorithm — the iteration
(:func:`_solve_rows`, a single loop whose line search, restoration and barrier update
share its state), the two ways a fixed cycle time is written (:func:`solve_time_law`)
and the interior rows it adds (:class:`_InteriorRows`); the evaluation of an iterate,
the other half, is already :mod:`joulepath.timelaw.solvers._banded_eval`.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy.linalg import LinAlgError, eigvals_banded
from scipy.linalg.lapack import dgbtrf, dgbtrs, dpbtrf, dpbtrs

from joulepath.timelaw.problem import Problem
from joulepath.timelaw.solvers import _banded_jerk
from joulepath.timelaw.solvers._banded_eval import Q as Q
from joulepath.timelaw.solvers._banded_eval import Structure as Structure
from joulepath.timelaw.solvers._banded_eval import Unsupported as Unsupported
from joulepath.timelaw.solvers._banded_eval import _Band as _Band
from joulepath.timelaw.solvers._banded_eval import _Eval as _Eval
from joulepath.timelaw.solvers._banded_eval import _grad as _grad

_DEBUG = bool(os.environ.get("JOULEPATH_IPM_DEBUG"))


_TRACE = bool(os.environ.get("JOULEPATH_IPM_TRACE"))

#: Print the edge search's trials only (:func:`_edge_search`).
_EDGE_TRACE = bool(os.environ.get("JOULEPATH_EDGE_TRACE"))


# --------------------------------------------------------------------------- the solver
@dataclass
class Result:
    """Raw output of :func:`solve`."""

    v: np.ndarray
    success: bool
    message: str
    iterations: int
    mu: float
    solve_time: float
    objective: float
    state: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    # stopped because the row T <= T_max is far from binding (Options.time_exit)
    time_not_binding: bool = False
    # the optimality error of the last iterate (scaled, as the convergence test)
    error: float = float("inf")
    # its parts: (stationarity, primal infeasibility, complementarity), scaled as error
    error_parts: tuple[float, float, float] = (float("inf"), float("inf"), float("inf"))


@dataclass
class Options:
    """Solver settings (see :func:`solve`)."""

    tol: float = 1e-8
    acceptable_tol: float = 1e-6
    # Barrier levels on a grid of `mu_intervals` intervals; on N − 1 intervals the
    # barrier parameter is μ · min(1, mu_intervals / (N − 1)). Every barrier term (hinge slacks,
    # limit rows, speed box) belongs to one interval or node, so the barrier is a
    # quadrature of a continuous one and its weight per term must fall like Δs: with a
    # fixed μ the barrier's share of the objective grew ∝ N (at N = 2000 it was 70 % of
    # the scaled objective at μ_init) and the solves at N ≥ 2000 stalled after the first
    # barrier decrease; scaled, the iteration count no longer grows with N. Coarser
    # grids keep μ itself (a larger one made weld_seam, N = 408, stall).
    mu_init: float = 1e-5
    mu_min: float = 1e-11
    mu_intervals: int = 1000
    # Barrier update μ ← min(mu_linear μ, μ^mu_power) (in the units above).
    mu_linear: float = 0.2
    mu_power: float = 1.5
    # When the Newton matrix is indefinite, first lift the indefinite per-interval
    # blocks of the Lagrangian to PSD, then (if still needed) add δ I.
    convexify_blocks: bool = True
    max_iter: int = 60
    kappa: float = 10.0
    # Fail fast: give up when the optimality error has stayed within a factor
    # 1/progress_factor over the last stall_window iterations at one μ (neither falling
    # nor in a transient) — a stalled attempt then costs a few iterations, not
    # max_iter, before the caller's IPOPT fallback.
    stall_window: int = 8
    progress_factor: float = 0.5
    # ... and the (scaled, barrier) objective has fallen by less than this fraction.
    objective_progress: float = 1e-3
    # ... or when one barrier level has taken this many iterations (slow but not flat).
    mu_budget: int = 25
    # Stop (Result.time_not_binding) at an iterate with an optimality error below
    # time_exit_error where the row T ≤ T_max is slack by more than the fraction
    # time_exit (None: solve on).
    time_exit: float | None = None
    time_exit_error: float = 1e-1
    # Sufficient decrease (Armijo) measured against the exact change of the slack and
    # speed-box barriers along the step, −μ Σ log((x + α dx)/x), instead of their
    # linearisation −μ α Σ dx/x (not in the equality solve, sense 0). A slack at ~μ/z
    # that the step moves by many times itself made the linear term predict a decrease
    # 1e5× the real one, and full Newton steps were cut to 1e-4–3e-2
    # (bench/SOLVER_NOTES.md, round 5).
    exact_barrier_decrease: bool = True
    # Mehrotra's second-order correction of the rows' and the speed box's
    # complementarity, kept where it lengthens the step (never in the equality solve).
    # None: on unless the cycle time is fixed. Measured: COPP's problem (free T)
    # w = 100 W 27/28 → 23/24 iterations (N = 250/1000), w = 10 W N = 1000 18 → 16;
    # pick_place_arc (T ≤ T_max) and weld_seam unchanged; but on the fixed-T thesis
    # circle (6-DOF, N = 1000) absolute 10 → 9 and no_regen 9 → 11, growth N = 250 …
    # 8000 absolute 15/11/10/13/13/10 → 15/12/9/9/9/9, no_regen 8/11/15/15/9/9 →
    # 8/11/10/14/16/9 (bench/SOLVER_NOTES.md, round 5).
    corrector: bool | None = None
    # Stop at the last barrier level, unsuccessful ("stagnated (error floor ...)"), once
    # primal infeasibility and complementarity meet tol, the stationarity error is at
    # most floor_exit and the error has made no new low (by 1/progress_factor) over the
    # last FLOOR_EXIT_WINDOW iterations: a caller that accepts such a floor (energy-
    # optimal with jerk rows, energy_optimal.JERK_FLOOR_ERROR) is told at once instead
    # of after stall_window flat iterations. None: off.
    floor_exit: float | None = None
    # Where the exact restoration of the cycle-time row (the trial point scaled
    # uniformly onto T's linearisation) pushes a few limit rows past their trial slacks,
    # keep the restoration and reset those rows' slacks only (to the merit function's
    # minimiser max(c, μ/ν); their miss is charged as ℓ1 infeasibility) instead of
    # dropping it. Dropped, the trial violated the curved row T ≤ T_fix (merit +inf) and
    # the step was halved: with jerk rows near T_min (cubic in ṡ, moved ~1e-3 by the
    # scaling) the step to the fraction to the boundary, which takes one slack to ~1e-8,
    # failed so in 30 of 46 iterations (thesis circle 6-DOF, N = 1000, 1.25 T_min:
    # 46 → 36; bench/SOLVER_NOTES.md, ipmspeed). Off by default: on the UR5-like arm of
    # tests/test_time_optimal_friction.py at 0.999 T_min it let the fast path answer
    # (torque at 1.000012 of its limit, within verify's tolerance) where the contract is
    # "infeasible below T_min" (the IPOPT path's T_min check); energy_optimal turns it
    # on where jerk rows are written.
    restore_reset: bool = False
    # The hinge duals (the eliminated epigraph slacks' multipliers) take their own
    # fraction-to-the-boundary step instead of sharing the limit rows' and the box's:
    # after a barrier decrease they limited the common dual step to 0.17-0.5 for several
    # iterations. Off by default (every other problem keeps its iterates); energy_optimal
    # turns it on where jerk rows are written: thesis circle 6-DOF at 1.25 T_min,
    # N = 250 / 500 / 1000 / 2000: 25 → 24, 57 → 54, 29 → 28, 33 → 30 iterations, the
    # energies within 1e-12 (docs/jerk.md, ejerk).
    hinge_dual_step: bool = False


#: Iterations without a new low of the error before :attr:`Options.floor_exit` stops.
#: Thesis circle 6-DOF, jerk rows, N = 1000 at 1.25 T_min: the error reaches its floor
#: (4-7e-6, |P| kinks) and then wanders there; the stall rule (8 flat iterations) spent
#: 8 of 36 iterations on it, this rule 3 (bench/SOLVER_NOTES.md, ipmspeed). One: the
#: first iteration at the floor that does not halve the error ends it (Newton's steps
#: there are full, so a quadratic phase halves it at least): the answer's acceptance
#: (energy_optimal._accept_jerk) is unchanged, the energies agree to 3e-13 relative and
#: it costs 2 iterations fewer at N = 250 / 1000 / 2000 (27 → 25, 31 → 29, 35 → 33) and
#: 5 at N = 500 (62 → 57, two tightening rounds) (docs/jerk.md, ejerk).
FLOOR_EXIT_WINDOW = 1

#: With :attr:`Options.floor_exit` set, a barrier level above μ_min also ends (μ falls)
#: where only the stationarity part of the error sits at its floor (at most
#: ``floor_exit``, primal infeasibility and complementarity within ``tol``) and makes no
#: new low over :data:`FLOOR_EXIT_WINDOW` iterations, not only where the whole error is
#: acceptable: with jerk rows the |P| kinks' stationarity floor (1e-5 … 1e-4) lies
#: above ``acceptable_tol``, so κμ was never reached and the level spent its budget.
#: Measured on a fly-by of pick_place_program.yaml (N = 346, T = T_fix an equality):
#: 290 iterations at μ = 2.3e-9 with the error at 1e-5 … 2e-4, then the iteration limit
#: and the IPOPT fallback (docs/program_speed.md).
#: **Off**: on the 3-DOF thesis circle at N = 30 with jerk rows (cyclic, the industrial
#: cycle time; tests/test_place_output.py) it hurried the barrier down and the answer
#: accepted at the floor (stationarity 6.8e-5) was 1.2e-5 above IPOPT's optimum (88.84658
#: against 88.84551 J): a stationarity at 1e-5 … 1e-4 is not always the kinks' floor.
#: Without it the pick-and-place fly-by falls back again (pick_place_program with jerk
#: rows at its own time: 128 s CPU instead of 40 s); the weld cell's solves stay fast.
FLOOR_LEVEL_STATIONARITY = False


#: Fractions of the indefinite blocks' negative eigenvalues tried as the first
#: remedy of an indefinite Newton matrix (see solve). Partial lifts (1/16, 1/4, 1)
#: took fewer iterations on electrical at N = 2000 (85 instead of 137) but led the
#: 3-DOF thesis circle at N = 400 into another basin, 6e-5 above IPOPT's optimum (the
#: problem is not convex there); the full lift reached IPOPT's optimum or a lower one
#: on every case measured.
LIFT_FRACTIONS = (1.0,)

#: Where the Cholesky factorisation of the Newton matrix K fails, first check whether
#: K is positive definite on the null space of the bordering rows (cyclic boundary,
#: cycle time) and, if so, take the unmodified Newton step (:func:`_indefinite_kkt`)
#: instead of lifting the blocks or adding δ I. Measured (3-DOF IRB 1600 circle of
#: tests/test_placement.py, N = 20, cyclic): at the optimum K has one eigenvalue
#: −0.019 while K restricted to the null space of b_0 = b_{N−1}, a_0 = a_{N−1} has its
#: least at +0.076; the δ I of 2e-2 … 1.5e-1 that made K definite kept the step from
#: converging (error 1e-7 … 1e-4 at μ_min for 80 iterations, docs/solver_floor.md).
INERTIA_STEP = True

#: Steps of iterative refinement of every Newton solve (:func:`_refined`). The bordered
#: solve (:func:`_bordered_solve`) forms x = K⁻¹r₁ − K⁻¹Bᵀw, whose product with the
#: cycle-time row nearly cancels when that row binds: at μ = 1e-11 its slack is
#: s_T = μ/z_T ≈ 4e-10 and the solve's residual in that row, 5e-14, moved T by ±5e-15
#: per step — 1e-5 of s_T, so z_T, and with it the stationarity at nodes on the speed
#: floor (where ∂T/∂b ∝ v⁻³ is large), jumped by 1e-5 every iteration: the error floor
#: 1e-7 … 1e-5 that ended coarse placement grids "acceptable only" or "stagnated"
#: (3-DOF circle of tests/test_placement.py, N = 20). One refinement step brings the
#: residual to ~1e-20 and the same solve converges to tol (docs/solver_floor.md).
KKT_REFINE = 1

#: Settings of the solve with T = T_fix as an equality, when the fixed time binds from
#: below (energy falling with speed, e.g. constant drive losses): the Lagrangian is
#: indefinite far from the optimum (the time-domain quadrature of the mechanical power
#: τ q' v Δt/2 has strongly indefinite 2×2 blocks at low speed, and T's multiplier
#: cancels the convexity of the drive losses' P0 T), so the regularised steps are short
#: and the solve needs 100–200 iterations, not 10–20: a larger budget (measured on the
#: thesis circle, N = 400: 134 iterations; the barrier row T ≥ T_fix instead did not
#: converge in 300).
#: Its barrier falls more gently (superlinear power 1.2, not 1.5: μ = 1e-5, 1e-6, 6e-8,
#: 2e-9, … instead of 1e-5, 3e-8, 1e-11): after the merge with the limit rows screened out,
#: the 3-DOF thesis circle at N = 400 went from the 1e-5 central point straight to 3e-8
#: and settled in another strict local minimum, 6.1e-5 above IPOPT's (the first solve's
#: start and every other setting as before; with every limit row written it happened
#: to reach IPOPT's); with 1.2 it reaches IPOPT's (+7.6e-10), the 13 other electrical
#: circle cases measured (3/6-DOF, N = 100 … 2000) reach the same optima as before.
EQUALITY_OPTIONS = Options(max_iter=400, mu_budget=300, stall_window=40, mu_power=1.2)


#: Fraction to the boundary of the cycle-time row's slack. That slack is the row's
#: value, 1 − T/T_max, recomputed after every step (the restoration puts T on it), so
#: it cannot be resolved below the round-off of T (~1e-16 relative); with τ = 1 − μ a
#: step could take it from 9e-7 to 1e-17 (no_regen, thesis circle 6-DOF N = 1000 at
#: μ = 1e-11), where it read 2.2e-16, its dual jumped to 5e4 and the solve stalled.
TIME_SLACK_TAU = 0.99


#: A trial point of the line search that the restoration scales onto the cycle-time
#: row's linearisation is not evaluated itself: its cycle time decides, and its limit
#: rows' values (to move the slacks along) are all of it that is used (as the equality
#: solve already did). One values-only evaluation fewer per trial where T binds.
LAZY_TRIAL = True


#: Settings of the first solve of a fixed cycle time (the row T ≤ T_fix): it stops at
#: the first iterate near a barrier optimum (error ≤ 0.1) where T is more than 1 %
#: below T_fix, since the energy then falls with speed and the equality solve follows
#: from the caller's start anyway (electrical, thesis circle 6-DOF N = 1000: T =
#: 0.17 T_fix). The answer does not depend on it: for a fixed T the equality solve is
#: always valid, the first solve is only its faster path where the row binds (the
#: mechanical models: energy rising with speed, the slack of order μ/z_T ≪ 1 %).
FIRST_OPTIONS = Options(time_exit=1e-2)

#: A solve whose barrier stalls at a level within this factor of μ_min, its error
#: acceptable and without a new low (by 2x) for max(stall_window, 20) iterations, stops
#: there as acceptable only (and energy_optimal's floor retry ends the barrier higher).
FLOOR_FACTOR = 100.0


def _central_duals(ev: _Eval, mu: float) -> np.ndarray:
    """Hinge duals at their central values (μ/t*, μ/(t* − x)), (2, 2, M, G)."""
    if not ev.hinge_tr:
        return np.zeros((0,))
    return np.array([[mu / t, mu / r] for t, r in ev.hinge_tr])


def _clip_duals(zh: np.ndarray, ev: _Eval, mu: float, k: float = 1e10) -> np.ndarray:
    """Hinge duals kept within a factor k of their central values at ev's point."""
    if not zh.size:
        return zh
    c = _central_duals(ev, mu)
    return np.clip(zh, c / k, c * k)


def _hinge_dual_step(ev: _Eval, zh: np.ndarray, db: np.ndarray, mu: float) -> np.ndarray:
    """Newton steps of the hinge duals for the step db of b, (2, 2, M, G)."""
    return ev.hinge_dual_step(zh, db, mu)


def _cholesky_banded(ab: np.ndarray) -> np.ndarray:
    """L of K = L Lᵀ for K in lower band storage ab, (kd + 1, n) (LAPACK's dpbtrf).

    :func:`scipy.linalg.cholesky_banded`'s routine, called directly: its array-API
    and batching wrappers cost more than the factorisation on the grids of a cell
    program (~3000 factorisations and solves per optimisation of the bench cycle).

    Raises:
        LinAlgError: K is not positive definite.
    """
    chol, info = dpbtrf(ab, lower=1)
    if info > 0:
        raise LinAlgError(f"{info}-th leading minor not positive definite")
    if info < 0:
        raise ValueError(f"illegal value in {-info}-th argument of dpbtrf")
    return np.asarray(chol)


def _cho_solve_banded(chol: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """K⁻¹ rhs for K = L Lᵀ, L from :func:`_cholesky_banded` (LAPACK's dpbtrs), (n,) or (n, k)."""
    x, info = dpbtrs(chol, rhs, lower=1)
    if info != 0:
        raise ValueError(f"illegal value in {-info}-th argument of dpbtrs")
    return np.asarray(x)


def _bordered_solve(chol: np.ndarray, bmat: np.ndarray, dvals: np.ndarray, r1: np.ndarray,
                    r2: np.ndarray, kb_cache: list[np.ndarray] | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Solve [[K, Bᵀ], [B, −D]] [x; w] = [r1; r2] for a banded K = L Lᵀ.

    The few bordering rows B (cycle time, cyclic boundary) go through their Schur
    complement: two banded solves and one tiny dense one. ``kb_cache``: a list kept
    with the factorisation; K⁻¹Bᵀ is solved once per factorisation and kept there
    (the refinement and the corrector solve with the same K: the same bits).
    """
    x1 = _cho_solve_banded(chol, r1)
    if not bmat.shape[0]:
        return x1, np.zeros(0)
    if kb_cache:
        kb = kb_cache[0]
    else:
        kb = _cho_solve_banded(chol, bmat.T)
        if kb_cache is not None:
            kb_cache.append(kb)
    schur = bmat @ kb + np.diag(dvals)
    w = np.linalg.solve(schur, bmat @ x1 - r2)
    return x1 - kb @ w, w


def _band_matvec(ab: np.ndarray, x: np.ndarray) -> np.ndarray:
    """K x for a symmetric K in lower band storage ab, (kd + 1, n)."""
    out = ab[0] * x
    for d in range(1, ab.shape[0]):
        out[d:] += ab[d, :-d] * x[:-d]
        out[:-d] += ab[d, :-d] * x[d:]
    return out


def _refined(solve: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
             ab: np.ndarray, bmat: np.ndarray, dvals: np.ndarray, r1: np.ndarray,
             r2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """[[K, Bᵀ], [B, −D]] [x; w] = [r1; r2] solved with :data:`KKT_REFINE` refinements.

    Each refinement solves the residual of the last answer again and adds the correction.
    """
    x, w = solve(r1, r2)
    for _ in range(KKT_REFINE):
        e1 = r1 - _band_matvec(ab, x) - bmat.T @ w
        e2 = r2 - bmat @ x + dvals * w
        cx, cw = solve(e1, e2)
        x, w = x + cx, w + cw
    return x, w


def _indefinite_kkt(ab: np.ndarray, bmat: np.ndarray, dvals: np.ndarray, scale: float
                    ) -> Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]] | None:
    """A solver of [[K, Bᵀ], [B, −D]] [x; w] = [r1; r2] for an indefinite banded K, or None.

    The Newton step needs K positive definite on the null space of the bordering rows
    (the cyclic boundary, T = T_fix, and with D > 0 the cycle-time row's K + gσgᵀ), not
    K itself: the bordered matrix then has the inertia (n, m, 0) of a step towards a
    minimum (Haynsworth: the negative eigenvalues of K plus those of the Schur
    complement −D − B K⁻¹ Bᵀ number m). Where the Cholesky factorisation of K fails and
    that inertia holds, this is the exact Newton step, solved with a banded LU of K and
    the Schur complement (:func:`_bordered_solve` with LU in place of Cholesky); where it
    does not hold (or K is near singular), None, and the caller regularises as before
    (:data:`INERTIA_STEP`).

    Args:
        ab: K in lower band storage, (kd + 1, n).
        bmat: the bordering rows B, (m, n).
        dvals: D, (m,) (0 for equalities, 1/σ for the cycle-time row).
        scale: the largest |entry| of K (what "near singular" is measured against).
    """
    m = bmat.shape[0]
    if not m:
        return None
    # eigenvalues of K at or below +tiny: none may be near zero (within what round-off
    # of K's largest entries can resolve), at most m negative
    tiny = 1e-13 * scale
    low = eigvals_banded(ab, lower=True, select="v", select_range=(-np.inf, tiny),
                         check_finite=False)
    if not low.size or low.size > m or float(low.max()) > -tiny:
        return None
    kd, n = ab.shape[0] - 1, ab.shape[1]
    gb = np.zeros((3 * kd + 1, n))  # LAPACK general band storage with kd rows for fill
    for d in range(kd + 1):
        gb[2 * kd + d, : n - d] = ab[d, : n - d]  # K[j + d, j]
        if d:
            gb[2 * kd - d, d:] = ab[d, : n - d]  # K[j − d, j]
    lu, piv, info = dgbtrf(gb, kd, kd)
    if info != 0:
        return None

    def k_solve(r: np.ndarray) -> np.ndarray:
        x, info_s = dgbtrs(lu, kd, kd, r, piv)
        return np.asarray(x)

    kb = k_solve(np.ascontiguousarray(bmat.T))
    schur = bmat @ kb + np.diag(dvals)
    schur = 0.5 * (schur + schur.T)
    lam = np.linalg.eigvalsh(schur)
    if _TRACE:
        print(f"    inertia: K negatives {low} schur {lam}")
    # neg(−schur) = pos(schur): with K's negatives they must number m, none near zero
    if int((lam > 0.0).sum()) + low.size != m or \
            float(np.abs(lam).min()) <= 1e-12 * float(np.abs(lam).max()):
        return None

    def solve(r1: np.ndarray, r2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x1 = k_solve(r1)
        w = np.linalg.solve(schur, bmat @ x1 - r2)
        return x1 - kb @ w, w

    return solve


def _psd_lift(h00: np.ndarray, h01: np.ndarray, h11: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What to add to symmetric 2×2 blocks [[h00, h01], [h01, h11]] to make them PSD.

    Σ over the negative eigenvalues λ of −λ u uᵀ (u the unit eigenvector), per block.
    """
    a, c_, d = np.broadcast_arrays(h00, h01, h11)
    h00, h01, h11 = np.asarray(a), np.asarray(c_), np.asarray(d)
    mid = 0.5 * (h00 + h11)
    rad = np.sqrt(0.25 * (h00 - h11) ** 2 + h01 * h01)
    out = [np.zeros_like(mid), np.zeros_like(mid), np.zeros_like(mid)]
    for lam in (mid - rad, mid + rad):
        neg = lam < 0
        if not neg.any():
            continue
        # eigenvector (h01, λ − h00), or (λ − h11, h01), whichever is better scaled
        u0, u1 = h01, lam - h00
        w0, w1 = lam - h11, h01
        use_w = u0 * u0 + u1 * u1 < w0 * w0 + w1 * w1
        u0, u1 = np.where(use_w, w0, u0), np.where(use_w, w1, u1)
        nrm = u0 * u0 + u1 * u1
        ok = neg & (nrm > 0)
        c = np.where(ok, -lam / np.where(nrm > 0, nrm, 1.0), 0.0)
        out[0] += c * u0 * u0
        out[1] += c * u0 * u1
        out[2] += c * u1 * u1
    return out[0], out[1], out[2]


def _exact_decrease(alpha: float, dphi: float, lin_bar: float, mu: float,
                    ratios: tuple[np.ndarray, ...]) -> float:
    """The merit function's model decrease at step alpha (≤ 0), barriers exact.

    dphi is the directional derivative, lin_bar the part of it that is the slack and box
    barriers' linearisation; ratios are their dx/x. −μ Σ log(1 + α dx/x) replaces
    −μ α Σ dx/x (Options.exact_barrier_decrease).
    """
    # log(1 + α dx/x) summed through products (_log_sum): what the products lose for
    # |α dx/x| < 1e-16 is below 1e-16 per entry, far under the test's 1e-12 |φ|
    bars = -mu * sum(_log_sum(1.0 + alpha * r) for r in ratios)
    return min(alpha * (dphi - lin_bar) + bars, 0.0)


def _log_sum(x: np.ndarray) -> float:
    """Σ log x over positive x: the logarithm of products of eight, one log per eight.

    The limit rows' slack barrier in the merit function, (2, M, R) slacks at every
    trial point: the logarithm was 6 % of the jerk-limited solve (N = 1000), a product
    costs a fraction of it. Where a product of eight could leave the floating-point
    range (|log| > 640, slacks far below 1e-35 or above 1e35), the plain sum.
    """
    flat = x.ravel()
    k = flat.size // 8 * 8
    if k < 64:
        return float(np.log(flat).sum())
    p = flat[:k].reshape(8, -1)
    prod = p[0] * p[1]
    for i in range(2, 8):
        prod *= p[i]
    if not (float(prod.min()) > 1e-280 and float(prod.max()) < 1e280):
        return float(np.log(flat).sum())
    return float(np.log(prod).sum() + np.log(flat[k:]).sum())


def _fix_rows(band: _Band, fixed: np.ndarray) -> None:
    """Identity rows and columns of the Newton matrix at the fixed speeds."""
    band.ab[:, fixed] = 0.0
    band.ab[1, np.flatnonzero(fixed[1:])] = 0.0
    band.ab[2, np.flatnonzero(fixed[2:])] = 0.0
    band.ab[0, fixed] = 1.0
    for k in np.flatnonzero(fixed):
        if k >= 1:
            band.ab[1, k - 1] = 0.0
        if k >= 2:
            band.ab[2, k - 2] = 0.0


def _slack_reset(ev: _Eval, mu: float, nu: float) -> np.ndarray:
    """The limit-row slacks that minimise the merit function at ev's point, (2, M, R).

    Each row's part of the merit function, −μ log s + ν |c − s|, is least at
    s = max(c, μ/ν): resetting the trial slacks there removes the infeasibility that the
    rows' curvature (the friction's √b terms, the cycle time's 1/√b) adds along a step.
    """
    c = np.stack([1.0 - ev.row_f, 1.0 + ev.row_f])
    return np.maximum(c, mu / nu)


def _restore_time(st: Structure, b: np.ndarray, c_target: float, t_max: float,
                  lo: np.ndarray, hi: np.ndarray, free: np.ndarray, sense: float
                  ) -> np.ndarray:
    """B scaled uniformly so that 1 − T(b)/T_max equals its linearised value c_target.

    Scaling b by λ² divides T by λ exactly and keeps the cyclic conditions; it is the
    exact second-order correction of the curved cycle-time row (c_target = 0 with
    sense 1: T = T_max, the equality). Returns b unchanged when the target is negative;
    the scaled profile is clipped to the speed box.
    """
    if c_target < 0:
        return b
    top = np.where(np.isfinite(hi), hi - 1e-9 * np.abs(hi), np.inf)
    bottom = lo + 1e-9 * np.maximum(np.abs(lo), 1e-30)
    out = b
    for _ in range(4):
        v = np.sqrt(np.maximum(out, 0.0))
        t = st.cycle_time(v)
        lam2 = (t / (t_max * (1.0 - sense * c_target))) ** 2
        if abs(lam2 - 1.0) < 1e-14:
            break
        out = np.where(free, np.clip(out * lam2, bottom, top), out)
    return out


#: Interior rows of a joint are written when a solution comes this close to its
#: acceleration limit inside an interval. Writing them from the start where the start
#: uses more than 50 % of it (as the reference screens) was measured worse: a Pareto
#: front of 8 points on the 3-DOF circle (N = 200) answered 3 of 8 fast instead of 5.
INTERIOR_NEAR = 1.0 - 1e-3


#: The solve with the interior rows added starts from the nodes-only optimum at this
#: fraction of the barrier's initial value, with the node rows' duals of that optimum
#: (INTERIOR_WARM; the interior rows' duals start central). COPP's problem (w = 100 W,
#: N = 1000, from the scaled start; energy relative to IPOPT's): cold duals, fraction
#: 0.1: 36 iterations in all, +1.3e-6 (1 → 0.1 had taken 54 → 42 before the scaled
#: start); 0.01: 39, +3.3e-8; 0.001: 42, ≈ +3e-8; warm duals 0.1: 35; 0.01: 36;
#: 0.001: 32, +1.4e-8. N = 250: 34 (+2.6e-7) → 31 (+4.5e-9); pick_place_arc 133 → 142
#: (same energy to 1e-11). The cold 0.1 solve ends at a point that passes the
#: convergence test 1.3e-6 above the optimum of this convex problem; the others agree
#: with IPOPT to ~1e-8.
INTERIOR_MU = 1e-3
INTERIOR_WARM = True

#: Where a screened structure's nodes-only answer needs the interior rows of a joint
#: whose node acceleration rows were screened out, return it as unsuccessful (the fast
#: call then writes every row) instead of adding those rows from an answer that
#: violates them: thesis circle 6-DOF N = 400 at 1.81 T_min, no row screened in at the
#: start, the nodes-only optimum at 1.97 of joint 3's acceleration limit inside its
#: intervals; with the interior rows added from there the solve stalled after 79
#: iterations (steps cut to 1e-2 ... 1e-7 by the fraction to the boundary).
INTERIOR_NEEDS_NODE_ROWS = True


class _InteriorRows:
    """Joint-acceleration rows |q̈(σ)| ≤ q̈_max at the INTERIOR points inside each interval.

    The same rows as the IPOPT reference (:class:`~joulepath.timelaw.solvers._nlp.PathNLP` with
    ``interior=True``): on the interpolant the trajectory follows,
    q̈(σ) = q'(σ) a_k + q''(σ) ((1 − σ) b_k + σ b_{k+1}), linear in (b_k, b_{k+1}).
    Coefficients a_coef, b_coef: (M, P, J) over the acceleration-limited joints J, scaled
    by the limits.
    """

    def __init__(self, problem: Problem, st: Structure) -> None:
        from joulepath.timelaw.solvers._nlp import INTERIOR

        joints = st.acc_joints
        self.joints = joints
        in_dq, in_ddq = problem.dynamics.path.inside(INTERIOR)  # (M, P, dof)
        sg = INTERIOR[None, :, None]
        inv = (0.5 / st.ds)[:, None, None]
        lim = st.qdd_max[joints]
        dq, ddq = in_dq[..., joints], in_ddq[..., joints]
        self.a_coef = (-dq * inv + ddq * (1.0 - sg)) / lim
        self.b_coef = (dq * inv + ddq * sg) / lim

    def utilisation(self, b: np.ndarray) -> np.ndarray:
        """Utilisation max |q̈(σ)| / q̈_max per acceleration-limited joint, (J,)."""
        if not self.joints.size:
            return np.zeros(0)
        val = self.a_coef * b[:-1, None, None] + self.b_coef * b[1:, None, None]
        return np.asarray(np.abs(val).max(axis=(0, 1)))

    def rows(self, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(g0, g1) of the rows of the joints at positions ``cols``, each (M, P·len(cols))."""
        m = self.a_coef.shape[0]
        return (self.a_coef[..., cols].reshape(m, -1),
                self.b_coef[..., cols].reshape(m, -1))


def _interior_rows(problem: Problem, structure: Structure) -> _InteriorRows:
    """The structure's interior rows for the problem's path, built once per pair.

    They depend on the path and the structure's grid and limits only, and one fast call
    solves on a structure up to four times (the first solve, the equality solve, the
    edge search's trials; a Pareto front more): building them evaluates the path's
    quintic interpolant inside every interval (~3.4 ms at N = 1000).
    """
    cache: dict[int, tuple[object, _InteriorRows]] = structure.__dict__.setdefault(
        "_interior_rows", {})
    path = problem.dynamics.path
    hit = cache.get(id(path))
    if hit is not None and hit[0] is path:
        return hit[1]
    rows = _InteriorRows(problem, structure)
    cache[id(path)] = (path, rows)
    return rows


# ---------------------------------------------------------------- the jerk row block
@dataclass
class _JerkTail:
    """The third-node part of the jerk rows appended to the limit rows (columns c0:).

    The jerk rows (:class:`~joulepath.timelaw.solvers._banded_jerk.JerkBlock`) of anchor k
    involve b_k, b_{k+1}, b_{k+2}: their (b_k, b_{k+1}) gradients sit in the row block's
    g0, g1 like every other row's, the third node's here, (M, Rj). Their Hessians are
    not formed row by row: the Newton matrix needs only their sum weighted by the duals,
    which the block computes at the iterate b (N,) from aggregated coefficients
    (:meth:`~joulepath.timelaw.solvers._banded_jerk.JerkBlock.hessian_sum`; the six
    (M, Rj) Hessian arrays and their sums were a sixth of an iteration at N = 1000).
    The row block's h00, h11 cover the first c0 columns only.
    """

    c0: int
    g2: np.ndarray
    block: Any
    b: np.ndarray


def _rsum(a: np.ndarray) -> np.ndarray:
    """Σ over the last (short) axis of an (M, R) product, as a matrix-vector product.

    Used where jerk rows are written (a tail): NumPy's reduction over a short contiguous
    axis costs ~4× the product with ones (N = 1000, R = 14: 125 µs vs 28 µs), and the
    limit rows' sums below were ~10 % of a jerk-limited iteration. Without jerk rows
    the reductions stay as they were (those solves bit-identical).
    """
    return np.asarray(a @ np.ones(a.shape[-1]))


#: The row block's Newton kernels (Jᵀw, J dv, the band) compiled where jerk rows are
#: written and ``_banded_jerk.NATIVE`` is there (bench/bench_jerk_native.py switches it).
NATIVE_ROWS = True


def _native_rows() -> Any:
    """The compiled kernels for the row block with a jerk tail, or None."""
    return _banded_jerk.NATIVE if NATIVE_ROWS else None


def _c(a: Any, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """A C-contiguous float64 array of a (broadcast to ``shape`` first), for the kernels."""
    if shape is not None:
        a = np.broadcast_to(a, shape)
    return np.ascontiguousarray(a, dtype=float)


def _rows_t(n: int, rows: Q, w: np.ndarray, tail: _JerkTail | None) -> np.ndarray:
    """Jᵀ w of the limit rows for weights w (M, R), (N,)."""
    if tail is None:
        return _grad(n, (w * rows.g0).sum(axis=1), (w * rows.g1).sum(axis=1))
    native = _native_rows()
    if native is not None:
        m, r = w.shape
        out = np.empty(n)
        native.rows_t(_c(w), _c(rows.g0), _c(rows.g1), _c(tail.g2), tail.c0, m, r, out)
        return out
    out = _grad(n, _rsum(w * rows.g0), _rsum(w * rows.g1))
    out[2:] += _rsum(w[:, tail.c0:] * tail.g2)[:-1]
    return out


def _rows_jv(rows: Q, dv: np.ndarray, tail: _JerkTail | None) -> np.ndarray:
    """J dv of the limit rows for a step dv (N,), (M, R)."""
    native = _native_rows()
    if tail is not None and native is not None:
        m, r = np.shape(rows.f)
        out = np.empty((m, r))
        native.rows_jv(_c(rows.g0), _c(rows.g1), _c(tail.g2), _c(dv), tail.c0, m, r, out)
        return out
    jd = rows.g0 * dv[:-1, None] + rows.g1 * dv[1:, None]
    if tail is not None:
        d2 = np.zeros(dv.shape[0] - 1)
        d2[:-1] = dv[2:]
        jd[:, tail.c0:] += tail.g2 * d2[:, None]
    return np.asarray(jd)


def _rows_band(band: _Band, rows: Q, sig_sum: np.ndarray, curv: np.ndarray,
               tail: _JerkTail | None) -> None:
    """Add Jᵀ Σ J + Σ (z_U − z_L) ∇²r of the limit rows to the Newton matrix."""
    n = band.ab.shape[1]
    if tail is None:
        band.add_intervals((sig_sum * rows.g0**2).sum(axis=1),
                           (sig_sum * rows.g0 * rows.g1).sum(axis=1),
                           (sig_sum * rows.g1**2).sum(axis=1))
        band.add_intervals((curv * rows.h00).sum(axis=1), np.zeros(n - 1),
                           (curv * rows.h11).sum(axis=1))
        return
    c0 = tail.c0
    native = _native_rows()
    if native is not None and tail.block.r:
        m, r = sig_sum.shape
        hs = tail.block._native_hessian(tail.b, curv[:, c0:])
        native.rows_band(_c(sig_sum), _c(curv), _c(rows.g0), _c(rows.g1),
                         _c(rows.h00, (m, c0)), _c(rows.h11, (m, c0)), _c(tail.g2), hs, c0,
                         m, r, band.ab)
        return
    sg0 = sig_sum * rows.g0
    band.add_intervals(_rsum(sg0 * rows.g0), _rsum(sg0 * rows.g1),
                       _rsum(sig_sum * rows.g1**2))
    band.add_intervals(_rsum(curv[:, :c0] * rows.h00), np.zeros(n - 1),
                       _rsum(curv[:, :c0] * rows.h11))
    g2 = tail.g2
    sg2 = sig_sum[:, c0:] * g2
    h00, h01, h02, h11, h12, h22 = tail.block.hessian_sum(tail.b, curv[:, c0:])
    band.add_intervals(h00, h01, h11)
    # lower band storage: ab[i, j] = A[j + i, j]
    band.ab[2, :-2] += (_rsum(sg2 * rows.g0[:, c0:]) + h02)[:-1]
    band.ab[1, 1:-1] += (_rsum(sg2 * rows.g1[:, c0:]) + h12)[:-1]
    band.ab[0, 2:] += (_rsum(sg2 * g2) + h22)[:-1]


def _append_jerk(e: _Eval, block: Any, b: np.ndarray, values_only: bool) -> None:
    """Append the jerk rows at b to e's limit rows (values, or values and derivatives)."""
    if values_only:
        e.row_f = np.concatenate([e.row_f, block.values(b)], axis=1)
        return
    jv = block.evaluate(b, hessian=False)
    assert jv.g is not None
    r = e.rows
    shape = np.shape(r.f)
    c0 = shape[1]
    g0, g1, g2 = jv.g
    # h00, h11 of the first c0 columns only: the jerk rows' curvature is the tail's
    e.rows = Q(np.concatenate([r.f, jv.f], axis=1),
               np.concatenate([np.broadcast_to(r.g0, shape), g0], axis=1),
               np.concatenate([np.broadcast_to(r.g1, shape), g1], axis=1),
               r.h00, 0.0, r.h11)
    e.row_f = e.rows.f
    e.tail = _JerkTail(c0, g2, block, np.array(b))


def solve(problem: Problem, structure: Structure, v0: np.ndarray, lo: np.ndarray,
          hi: np.ndarray, *, smoothing: float, options: Options | None = None,
          warm: dict[str, np.ndarray] | None = None, sense: float = 1.0,
          interior: bool = True, abort: Callable[[np.ndarray, int], bool] | None = None
          ) -> Result:
    """Minimise the energy NLP from v0, with the IPOPT reference's interior rows.

    The acceleration rows inside the intervals (:class:`_InteriorRows`) are added where
    they bind: the nodes-only problem is solved first; when its solution comes within
    :data:`INTERIOR_NEAR` of a row inside an interval, that joint's rows are added and
    the problem is solved again from there (at most three rounds; then the result is a
    failure).

    Args:
        problem: the problem (cycle time, boundary).
        structure: its :class:`Structure`.
        v0: start speeds, (N,) [m/s].
        lo: lower speed bounds, (N,).
        hi: upper speed bounds, (N,).
        smoothing: the regulariser's weight [J s⁴/m²].
        options: solver settings.
        warm: the ``state`` of an earlier result on the same structure.
        sense: how a fixed cycle time is written (see :func:`_solve_rows`).
        interior: whether to write the interior rows (False: nodes only).
        abort: called with the iterate's speeds (N,) [m/s] and the iteration count
            before every iteration; True stops the solve, unsuccessful ("aborted").

    Returns:
        The result of the last round, its iterations those of all rounds.
    """
    inner = _interior_rows(problem, structure) if interior else None
    if inner is None or not inner.joints.size:
        return _solve_rows(problem, structure, v0, lo, hi, smoothing=smoothing,
                           options=options, warm=warm, sense=sense, abort=abort)
    cols = np.zeros(0, dtype=int)
    iterations = 0
    t0 = time.perf_counter()
    names = problem.robot.joint_names
    for _ in range(3):
        res = _solve_rows(problem, structure, v0, lo, hi, smoothing=smoothing,
                          options=options, warm=warm, sense=sense, interior=(inner, cols),
                          abort=abort)
        iterations += res.iterations
        res.iterations = iterations
        res.solve_time = time.perf_counter() - t0
        if not res.success:
            if cols.size:
                res.message = (f"{res.message} with the acceleration rows inside the "
                               f"intervals of {[names[j] for j in inner.joints[cols]]}")
            return res
        util = inner.utilisation(res.v**2)
        util[cols] = 0.0
        more = np.flatnonzero(util > INTERIOR_NEAR)
        if not more.size:
            return res
        if INTERIOR_NEEDS_NODE_ROWS and structure.limit_rows is not None:
            bare = np.setdiff1d(inner.joints[more], structure.row_acc_joints)
            if bare.size:
                # Screened out at the nodes as well: the caller's screening writes every
                # row again (from its start), which is cheaper than these rows from an
                # answer that violates them (see INTERIOR_NEEDS_NODE_ROWS).
                res.success = False
                res.message = (f"acceleration inside the intervals of "
                               f"{[names[j] for j in bare]} at {float(util.max()):.3g} of "
                               f"the limit, whose node rows were screened out")
                return res
        cols = np.union1d(cols, more)
        v0, warm = res.v, None
        base = options or Options()
        if INTERIOR_WARM:
            # the node rows' duals carried over (the interior rows' start central)
            r_nodes = structure.row_a.shape[1]
            r_jerk = structure.jerk.r if structure.jerk is not None else 0
            z_new = np.full((2, structure.n - 1, r_nodes + inner.a_coef.shape[1] * cols.size
                             + r_jerk), np.nan)
            z_new[..., :r_nodes] = res.state["z"][..., :r_nodes]
            if r_jerk:
                z_new[..., -r_jerk:] = res.state["z"][..., -r_jerk:]
            mu_unit = min(1.0, base.mu_intervals / max(structure.n - 1, 1))
            warm = {"z": z_new, "zh": res.state["zh"], "fscale": res.state["fscale"],
                    "mu": np.array(INTERIOR_MU * base.mu_init * mu_unit)}
        # The nodes-only problem converged: this one is its neighbour, so do not fail
        # fast (pick_place_arc: 28 iterations with the rows, the error falling slowly
        # at the last barrier level for 10 of them, then quadratically).
        options = replace(base, stall_window=max(base.stall_window, 40),
                          mu_budget=max(base.mu_budget, 100),
                          max_iter=max(base.max_iter, 150),
                          # from the nodes-only optimum: a barrier 10× lower (COPP's
                          # problem, w = 100, N = 1000: 54 → 42 iterations in all)
                          mu_init=INTERIOR_MU * base.mu_init)
    res.success = False
    res.message = "acceleration rows inside the intervals still left out after three rounds"
    return res


def _solve_rows(problem: Problem, structure: Structure, v0: np.ndarray, lo: np.ndarray,
                hi: np.ndarray, *, smoothing: float, options: Options | None = None,
                warm: dict[str, np.ndarray] | None = None, sense: float = 1.0,
                interior: tuple[_InteriorRows, np.ndarray] | None = None,
                abort: Callable[[np.ndarray, int], bool] | None = None) -> Result:
    """Minimise the energy NLP from v0 (see the module docstring).

    Args:
        problem: the problem (cycle time, boundary).
        structure: its :class:`Structure`.
        v0: start speeds, (N,) [m/s] (moved inside the box).
        lo: lower speed bounds, (N,); equal to ``hi`` where the speed is fixed.
        hi: upper speed bounds, (N,) (inf where unbounded).
        smoothing: the weight of the acceleration-change regulariser [J s⁴/m²].
        options: solver settings.
        warm: the ``state`` of an earlier result on the same structure (duals, barrier).
        sense: +1 to write a fixed cycle time as T ≤ T_fix, −1 as T ≥ T_fix (the caller
            checks that the row binds and retries with the other sense if not), 0 as
            the equality T = T_fix (a bordered row of the Newton system).
        interior: the interior rows and which of their joints (positions in
            ``rows.joints``) to write as limit rows.
        abort: see :func:`solve`.
    """
    opt = options or Options()
    t0 = time.perf_counter()
    st = structure
    n = st.n
    # The unknowns are b = v²; `v` below holds b.
    v0 = np.asarray(v0, dtype=float) ** 2
    lo, hi = np.asarray(lo, dtype=float) ** 2, np.asarray(hi, dtype=float) ** 2
    fixed = lo >= hi
    free = ~fixed
    width = np.where(np.isfinite(hi), hi - lo, np.inf)
    margin = np.minimum(1e-2 * np.minimum(width, np.maximum(np.abs(v0), 1e-3)), 1e-2 * width)
    v = np.where(fixed, lo, np.clip(v0, lo + margin, np.where(np.isfinite(hi), hi - margin,
                                                                np.inf)))
    has_hi = np.isfinite(hi) & free
    ct = problem.cycle_time
    t_ref = ct.value if ct.kind == "fixed" else None

    # μ in the units of a grid of opt.mu_intervals intervals (see Options).
    mu_unit = min(1.0, opt.mu_intervals / max(n - 1, 1))
    mu_min = opt.mu_min * mu_unit
    mu = opt.mu_init * mu_unit if warm is None else float(warm["mu"])
    fscale = 1.0
    equality = sense == 0 and ct.value is not None
    t_fix = float(ct.value) if equality else 0.0  # type: ignore[arg-type]
    extra = interior[0].rows(interior[1]) if interior is not None and interior[1].size \
        else None
    zero_in = np.zeros_like(extra[0]) if extra is not None else None
    jerk_block = st.jerk if st.jerk is not None and st.jerk.r else None
    if equality:
        # Start on T = T_fix (uniform scaling keeps the cyclic rows): a Newton step from
        # a start far off the curved row fails the line search (3-DOF thesis circle: the
        # free optimum's T is 17 % of T_fix).
        v = _restore_time(st, v, 0.0, t_fix, lo, hi, free, 1.0)

    def evaluate(b: np.ndarray, duals: np.ndarray | None, values_only: bool = False
                 ) -> _Eval:
        """_Eval at b, plus the interior rows and T = T_fix as an equality (sense 0)."""
        e = _Eval(st, problem, b, mu, fscale, smoothing, t_ref, duals, sense or 1.0,
                  values_only)
        if extra is not None:
            # the interior rows, linear in b: appended to the limit rows
            f_in = extra[0] * b[:-1, None] + extra[1] * b[1:, None]
            if values_only:
                e.row_f = np.concatenate([e.row_f, f_in], axis=1)
            else:
                r = e.rows
                shape = np.shape(r.f)
                e.rows = Q(np.concatenate([r.f, f_in], axis=1),
                           np.concatenate([np.broadcast_to(r.g0, shape), extra[0]], axis=1),
                           np.concatenate([np.broadcast_to(r.g1, shape), extra[1]], axis=1),
                           np.concatenate([np.broadcast_to(r.h00, shape), zero_in], axis=1),
                           0.0,
                           np.concatenate([np.broadcast_to(r.h11, shape), zero_in], axis=1))
                e.row_f = e.rows.f
        if jerk_block is not None:
            _append_jerk(e, jerk_block, b, values_only)
        if equality:
            e.c_t = None
            e.e = np.append(e.e, e.t_total / t_fix - 1.0)
            e.E = np.vstack([e.E, _grad(n, e.time.g0, e.time.g1)[None, :] / t_fix]
                            if not values_only else [e.E, np.zeros((1, n))])
            e.e_hess = [*e.e_hess, ("time", 1.0 / t_fix)]
        return e

    def trial_rows(b: np.ndarray) -> np.ndarray:
        """The limit rows' values at b (2, M, R), as evaluate() appends them."""
        f_t = st.row_values(b)
        if extra is not None:
            f_t = np.concatenate([f_t, extra[0] * b[:-1, None] + extra[1] * b[1:, None]],
                                 axis=1)
        if jerk_block is not None:
            f_t = np.concatenate([f_t, jerk_block.values(b)], axis=1)
        return f_t

    ev = _Eval(st, problem, v, 1e-12, 1.0, 0.0, t_ref, None, sense or 1.0)
    fscale = max(abs(ev.f), 1e-8)
    if warm is not None:
        fscale = float(warm["fscale"])
    ev = evaluate(v, None, True)
    zh = _central_duals(ev, mu)
    if warm is not None and "zh" in warm and warm["zh"].shape == zh.shape:
        zh = warm["zh"].copy()
    ev = evaluate(v, zh)

    c = np.stack([1.0 - ev.rows.f, 1.0 + ev.rows.f])
    s = np.maximum(c, 1e-2)
    z = mu / s
    if warm is not None and warm["z"].shape == z.shape:
        # NaN: a row without a warm dual (e.g. interior rows just added) keeps μ/s
        z = np.where(np.isnan(warm["z"]), z, np.maximum(warm["z"], 1e-12))
    dl = np.where(free, v - lo, 1.0)
    du = np.where(has_hi, hi - v, 1.0)
    zl = np.where(free, mu / dl, 0.0)
    zu = np.where(has_hi, mu / du, 0.0)
    y = np.zeros(ev.e.shape[0])
    if y.size:
        # Least-squares multipliers of the equalities at the start (as IPOPT).
        g_start = ev.grad_f(n) - np.where(free, zl, 0.0) + np.where(has_hi, zu, 0.0)
        e_mat = ev.E[:, free]
        y = -np.linalg.lstsq(e_mat.T, g_start[free], rcond=None)[0]
    s_t = z_t = 0.0
    if ev.c_t is not None:
        if ev.c_t <= 0:
            # Start strictly inside the cycle-time row: scale the start's speed.
            v = v * (1.0 + sense * (1e-3 - ev.c_t)) ** 2
            v = np.where(fixed, lo, v)
            ev = evaluate(v, None)
        s_t = max(float(ev.c_t or 0.0), 1e-12)
        z_t = mu / s_t
    nu = 1.0
    stalls = acceptable = 0
    prox = 1e-6
    delta_last = 0.0
    iterations = 0
    message = "iteration limit"
    success = False
    history: list[float] = []
    f_history: list[float] = []
    last_err = float("inf")
    last_parts = (last_err, last_err, last_err)

    corrector = (opt.corrector if opt.corrector is not None else ct.kind != "fixed") \
        and not equality
    # (μ, barrier objective, ℓ1 infeasibility) of the accepted trial point, which is
    # the next iterate: its merit is not computed again
    merit_here: tuple[float, float, float] | None = None

    def merit_parts(e: _Eval, vv: np.ndarray, ss: np.ndarray, sst: float) -> tuple[float,
                                                                                    float]:
        """(barrier objective, ℓ1 infeasibility) at a point."""
        dl_ = vv[free] - lo[free]
        du_ = hi[has_hi] - vv[has_hi]
        if (dl_ <= 0).any() or (du_ <= 0).any() or (ss <= 0).any():
            if _TRACE:
                print(f"      merit inf: lo {(dl_ <= 0).sum()} hi {(du_ <= 0).sum()} "
                      f"slacks {(ss <= 0).sum()} {np.argwhere(ss <= 0)[:3].tolist()}")
            return np.inf, np.inf
        bar = e.f - mu * (np.log(dl_).sum() + np.log(du_).sum() + _log_sum(ss))
        # Σ|c − s| with c = (1 − r, 1 + r), without stacking c: |1 − r − s₀| + |1 + r − s₁|
        rf = e.row_f
        inf = float(np.abs((1.0 - ss[0]) - rf).sum() + np.abs((1.0 - ss[1]) + rf).sum()
                    + np.abs(e.e).sum())
        if e.c_t is not None:
            if e.c_t <= 0:
                if _TRACE:
                    print(f"      merit inf: c_t {e.c_t:.3e}")
                return np.inf, np.inf
            bar -= mu * np.log(e.c_t)
        return float(bar), inf

    while iterations < opt.max_iter:
        # ----- residuals and convergence test
        rows = ev.rows
        c = np.stack([1.0 - rows.f, 1.0 + rows.f])
        gf = ev.grad_f(n)
        # Jᵀ z for the rows: ∇c_U = −∇r, ∇c_L = +∇r.
        zdiff = z[1] - z[0]
        jz = _rows_t(n, rows, zdiff, ev.tail)
        grad_l = gf - jz - zl + zu
        if ev.e.size:
            grad_l += ev.E.T @ y
        if ev.c_t is not None:
            grad_l -= z_t * ev.g_t
        grad_l[fixed] = 0.0
        primal = max(float(np.abs(c - s).max(initial=0.0)),
                     float(np.abs(ev.e).max(initial=0.0)),
                     abs(ev.c_t - s_t) if ev.c_t is not None else 0.0)
        comp = max(float(np.abs(s * z - mu).max(initial=0.0)),
                   float(np.abs(dl * zl - mu)[free].max(initial=0.0)),
                   float(np.abs(du * zu - mu)[has_hi].max(initial=0.0)))
        sd = max(1.0, (z.sum() + zl.sum() + zu.sum() + np.abs(y).sum())
                 / max(1, z.size + 2 * n + y.size) / 100.0)
        err = max(float(np.abs(grad_l).max()) / sd, primal, comp / sd)
        last_err = err
        last_parts = (float(np.abs(grad_l).max()) / sd, primal, comp / sd)
        at_min = mu <= mu_min * 1.0001
        acceptable = acceptable + 1 if at_min and err <= opt.acceptable_tol else 0
        if at_min and err <= opt.tol:
            success, message = True, "converged"
            break
        if acceptable >= 5 or (stalls >= 3 and acceptable):
            success, message = True, "converged to the acceptable tolerance"
            break
        if opt.time_exit is not None and ev.c_t is not None and sense > 0 \
                and ev.c_t > opt.time_exit and err <= opt.time_exit_error:
            message = "the cycle-time row does not bind"
            break
        # With the floor exit on, a level whose error is acceptable but has made no new
        # low for FLOOR_EXIT_WINDOW iterations ends as well: its error floor lies above
        # κμ (N = 8000, jerk rows: 1.7e-7 at μ = 4e-9, the level's budget spent there).
        floor_level = (opt.floor_exit is not None and not at_min
                       and (err <= opt.acceptable_tol
                            or (FLOOR_LEVEL_STATIONARITY
                                and last_parts[0] <= opt.floor_exit
                                and max(last_parts[1], last_parts[2]) <= opt.tol))
                       and len(history) > FLOOR_EXIT_WINDOW
                       and min(history[-FLOOR_EXIT_WINDOW:])
                       > opt.progress_factor * min(history[:-FLOOR_EXIT_WINDOW]))
        if (err <= opt.kappa * mu or floor_level) and not at_min:
            history, f_history = [], []
            mu_ref = mu / mu_unit
            mu = max(mu_min, mu_unit * min(opt.mu_linear * mu_ref, mu_ref**opt.mu_power))
            ev = evaluate(v, None, True)
            zh = _clip_duals(zh, ev, mu)
            ev = evaluate(v, zh)
            continue
        history.append(err)
        f_history.append(ev.f)
        if (opt.floor_exit is not None and at_min and len(history) > FLOOR_EXIT_WINDOW
                and max(last_parts[1], last_parts[2]) <= opt.tol
                and last_parts[0] <= opt.floor_exit
                and min(history[-FLOOR_EXIT_WINDOW:])
                > opt.progress_factor * min(history[:-FLOOR_EXIT_WINDOW])):
            message = (f"stagnated (error floor {err:.1e}: no new low over "
                       f"{FLOOR_EXIT_WINDOW} iterations at mu {mu:.1e})")
            break
        window = history[-opt.stall_window - 1:]
        # The error floor a few barrier levels above μ_min (see energy_optimal's
        # FLOOR_MU_MIN): err ≤ κμ cannot be reached, so μ no longer falls, while the
        # error is already acceptable and only round-off noise (1e-9-4e-8). Said as
        # acceptable (the caller counts
        # it unsuccessful and ends the barrier higher) instead of spending the level's
        # whole budget: frictionless 3-DOF circle, N = 30, T = 20 s: 1350 iterations and
        # the IPOPT fallback, 2.3 s -> the floor retry, 0.15 s (tests/test_placement.py).
        floor_w = max(opt.stall_window, 20)
        if (mu <= FLOOR_FACTOR * mu_min and err <= opt.acceptable_tol
                and len(history) > 2 * floor_w
                and min(history[-floor_w:]) > opt.progress_factor * min(history[:-floor_w])):
            # no new low of the (noisy) error for floor_w iterations at this level
            success, message = True, "converged to the acceptable tolerance"
            break
        # Flat error and a flat objective: a stall. A flat error alone is not one when
        # the objective still falls (short steps cut by the fraction to the boundary
        # move the equality multipliers slowly; random joint paths fell back so after
        # 8 iterations with the objective down 16 %).
        f_window = f_history[-opt.stall_window - 1:]
        if (len(window) > opt.stall_window
                and opt.progress_factor * max(window) <= min(window)
                and f_window[0] - f_window[-1] <= opt.objective_progress * abs(f_window[0])):
            if mu <= FLOOR_FACTOR * mu_min and err <= opt.acceptable_tol:
                # The floor above, met by the stall rule first (a stall window of 40 or
                # more, as EQUALITY_OPTIONS': floor_w would need 80 flat iterations):
                # acceptable, so the caller's FLOOR_MU_MIN retry ends the barrier higher
                # (weld cell fly-by at 2 T_min on AMD EPYC, OpenBLAS Haswell: error 1e-9
                # flat at μ = 4.3e-11 ≈ 4 μ_min, κμ below the round-off floor).
                success, message = True, "converged to the acceptable tolerance"
                break
            message = (f"stagnated (error {err:.1e} flat over {opt.stall_window} "
                       f"iterations at mu {mu:.1e})")
            break
        if len(history) > opt.mu_budget:
            message = (f"stagnated ({opt.mu_budget} iterations at mu {mu:.1e}, error "
                       f"{err:.1e})")
            break
        if abort is not None and abort(np.sqrt(np.maximum(v, 0.0)), iterations):
            message = "aborted"
            break
        iterations += 1

        # ----- the Newton system
        band = _Band(n)
        ev.hess_f(band)
        # the Lagrangian's per-interval 2×2 blocks, for the convexification below
        blocks = [np.asarray(ev.obj.h00), np.asarray(ev.obj.h01), np.asarray(ev.obj.h11)]
        sig = z / s
        sig_sum = sig[0] + sig[1]
        curv = z[0] - z[1]  # −z_U ∇²c_U − z_L ∇²c_L = (z_U − z_L) ∇²r
        _rows_band(band, rows, sig_sum, curv, ev.tail)
        for yi, (kind, data) in zip(y, ev.e_hess, strict=True):
            if kind == "time":
                band.add_intervals(yi * data * ev.time.h00, yi * data * ev.time.h01,
                                   yi * data * ev.time.h11)
                blocks = [blocks[0] + yi * data * ev.time.h00,
                          blocks[1] + yi * data * ev.time.h01,
                          blocks[2] + yi * data * ev.time.h11]
            elif kind == "diag":
                band.ab[0] += yi * data
        if ev.c_t is not None:
            # −z_t ∇²c_T with c_T = σ (1 − T/T_max): σ z_t ∇²T / T_max (T is convex in b,
            # so the row T ≥ T_fix, σ = −1, bends the other way).
            zt_t = sense * z_t / float(ct.value)  # type: ignore[arg-type]
            band.add_intervals(zt_t * ev.time.h00, zt_t * ev.time.h01, zt_t * ev.time.h11)
        band.ab[0] += np.where(free, zl / dl, 0.0) + np.where(has_hi, zu / du, 0.0)
        # rhs = −∇f + Jᵀ(z + (μ − z c)/s) + μ/dl − μ/du
        wv = z + (mu - z * c) / s
        wdiff = wv[1] - wv[0]
        rhs = -gf + _rows_t(n, rows, wdiff, ev.tail)
        rhs += np.where(free, mu / dl, 0.0) - np.where(has_hi, mu / du, 0.0)
        border = [ev.E[i] for i in range(ev.e.shape[0])]
        r2 = list(-ev.e)
        dvals = [0.0] * len(border)
        if ev.c_t is not None:
            if not (s_t > 0 and z_t > 0):
                message = "cycle-time row left its domain"
                break
            sig_t = z_t / s_t
            w_t = z_t + (mu - z_t * ev.c_t) / s_t
            rhs += w_t * ev.g_t
            border.append(ev.g_t)
            r2.append(0.0)
            dvals.append(1.0 / sig_t)
        # fixed speeds: identity rows
        _fix_rows(band, fixed)
        rhs[fixed] = 0.0
        bmat = np.array(border).reshape(len(border), n)
        bmat[:, fixed] = 0.0
        if not np.isfinite(band.ab).all() or not np.isfinite(rhs).all():
            message = "non-finite Newton system"
            break
        scale_diag = float(np.mean(np.abs(band.ab[0]))) + 1e-300
        # Proximal term ρ Σ (Δb_k / b_k)²: keeps steps inside the region where the
        # quadratic model holds along the problem's flat directions; ρ adapts to the
        # step length the line search accepts (it does not move the solution).
        band.ab[0, free] += prox / np.maximum(v[free], 1e-300) ** 2
        delta = 0.0
        chol = None
        # First remedy for an indefinite matrix: lift the indefinite 2×2 blocks of the
        # intervals towards PSD by the smallest of LIFT_FRACTIONS of their negative
        # eigenvalues that makes the matrix positive definite — local, unlike δ I, so
        # the well-conditioned directions keep their Newton scaling (the price: a
        # modified Newton step converges linearly where the true blocks are indefinite;
        # electrical at N = 2000 takes 104 iterations at the first barrier level).
        lifts = list(LIFT_FRACTIONS) if opt.convexify_blocks else []
        lift = None
        base_ab = band.ab
        inertia: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None
        for _ in range(40):
            ab = base_ab.copy()
            if delta > 0:
                ab[0, free] += delta
            try:
                chol = _cholesky_banded(ab)
                break
            except LinAlgError:
                if INERTIA_STEP and lift is None and delta == 0 and border:
                    # K indefinite, but perhaps not on the bordering rows' null space:
                    # then the unmodified Newton step (see _indefinite_kkt)
                    inertia = _indefinite_kkt(ab, bmat, np.array(dvals),
                                              float(np.abs(ab).max()))
                    if inertia is not None:
                        break
                if lifts:
                    if lift is None:
                        lift = _psd_lift(*blocks)
                    theta = lifts.pop(0)
                    lifted = _Band(n)
                    lifted.ab = band.ab.copy()
                    lifted.add_intervals(theta * lift[0], theta * lift[1], theta * lift[2])
                    _fix_rows(lifted, fixed)
                    base_ab = lifted.ab
                    continue
                delta = max(1e-10 * scale_diag, delta_last / 3.0) if delta == 0 else delta * 8.0
        if chol is None and inertia is None:
            message = "Newton matrix could not be regularised"
            break
        delta_last = delta

        kb_cache: list[np.ndarray] = []  # K⁻¹Bᵀ of this factorisation, once solved

        def kkt_solve(r1: np.ndarray, r2v: np.ndarray, chol: np.ndarray | None = chol,
                      ab: np.ndarray = ab, bmat: np.ndarray = bmat,
                      dvals: list[float] = dvals, inertia: Any = inertia,
                      kb_cache: list[np.ndarray] = kb_cache
                      ) -> tuple[np.ndarray, np.ndarray]:
            d_arr = np.array(dvals)

            def once(q1: np.ndarray, q2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
                if chol is None:
                    return inertia(q1, q2)
                return _bordered_solve(chol, bmat, d_arr, q1, q2, kb_cache)

            return _refined(once, ab, bmat, d_arr, r1, r2v)

        # The Newton step; with Options.corrector also Mehrotra's second-order
        # correction of the complementarity of the limit rows and the speed box,
        # (s + ds)(z + dz) = μ − ds·dz (same μ, same factorisation), kept where it
        # lets the step go further.
        tau = max(0.99, 1.0 - mu)

        def max_step(x: np.ndarray, dx: np.ndarray, tau: float = tau) -> float:
            if x.size > 64:
                # τ / max(−dx/x) over the shrinking entries (x > 0): one quotient pass and
                # one reduction, no masked division or fill (the (2, M, R) slacks and
                # duals: 9 calls an iteration, 6 % of the jerk-limited solve)
                worst = -float((dx / x).min(initial=0.0))
                return 1.0 if worst <= 0.0 else float(min(1.0, tau / worst))
            neg = dx < 0
            if not neg.any():
                return 1.0
            return float(min(1.0, (-tau * x[neg] / dx[neg]).min()))

        mu_r: float | np.ndarray = mu
        mu_l: float | np.ndarray = mu
        mu_u: float | np.ndarray = mu
        first: tuple[Any, ...] | None = None
        for attempt in range(2 if corrector else 1):
            if attempt:
                assert first is not None
                d_r = -first[2] * first[3]  # −ds·dz of the predictor
                d_l, d_u = -first[4] * first[6], -first[5] * first[7]
                mu_r, mu_l, mu_u = mu + d_r, mu + d_l, mu + d_u
                wc = d_r / s
                wcd = wc[1] - wc[0]
                rhs_c = rhs + _rows_t(n, rows, wcd, ev.tail)
                rhs_c += np.where(free, d_l / dl, 0.0) - np.where(has_hi, d_u / du, 0.0)
                rhs_c[fixed] = 0.0
                dv, wsol = kkt_solve(rhs_c, np.array(r2))
            else:
                dv, wsol = kkt_solve(rhs, np.array(r2))
            dv[fixed] = 0.0
            y_new = wsol[: ev.e.shape[0]] if ev.e.size else y

            # ----- steps of slacks and duals
            jd = _rows_jv(rows, dv, ev.tail)
            dc = np.stack([-jd, jd])
            ds_ = dc + (c - s)
            dz = (mu_r - s * z - z * ds_) / s
            ddl = np.where(free, dv, 0.0)
            ddu = np.where(has_hi, -dv, 0.0)
            dzl = np.where(free, (mu_l - zl * dl - zl * ddl) / dl, 0.0)
            dzu = np.where(has_hi, (mu_u - zu * du - zu * ddu) / du, 0.0)
            if ev.c_t is not None:
                dct = float(ev.g_t @ dv)
                dst = dct + (ev.c_t - s_t)
                dzt = (mu - s_t * z_t - z_t * dst) / s_t
            else:
                dst = dzt = 0.0
            dzh = _hinge_dual_step(ev, zh, dv, mu)

            a_p = min(max_step(s.ravel(), ds_.ravel()), max_step(dl[free], ddl[free]),
                      max_step(du[has_hi], ddu[has_hi]),
                      max_step(np.array([s_t]), np.array([dst]), TIME_SLACK_TAU)
                      if ev.c_t is not None else 1.0)
            a_h = max_step(zh.ravel(), dzh.ravel()) if zh.size else 1.0
            a_d = min(1.0 if opt.hinge_dual_step else a_h,
                      max_step(z.ravel(), dz.ravel()), max_step(zl[free], dzl[free]),
                      max_step(zu[has_hi], dzu[has_hi]),
                      max_step(np.array([z_t]), np.array([dzt]))
                      if ev.c_t is not None else 1.0)
            step = (dv, y_new, ds_, dz, ddl, ddu, dzl, dzu, dst, dzt, dzh, a_p, a_d, a_h)
            if attempt == 0:
                first = step
                if a_p >= 1.0:
                    break
            elif first is not None and min(a_p, a_d) <= min(first[11], first[12]):
                (dv, y_new, ds_, dz, ddl, ddu, dzl, dzu, dst, dzt, dzh, a_p, a_d, a_h) = first
        if _TRACE:
            # which block's fraction to the boundary limits the step, and where
            parts = {"rows": max_step(s.ravel(), ds_.ravel()),
                     "lo": max_step(dl[free], ddl[free]), "hi": max_step(du[has_hi], ddu[has_hi]),
                     "zh": max_step(zh.ravel(), dzh.ravel()) if zh.size else 1.0,
                     "z": max_step(z.ravel(), dz.ravel()), "zl": max_step(zl[free], dzl[free]),
                     "zu": max_step(zu[has_hi], dzu[has_hi])}
            which = min(parts, key=parts.__getitem__)
            prim = min(("rows", "lo", "hi"), key=parts.__getitem__)
            print(f"    limits: {which} {parts[which]:.2e} a_d {a_d:.2e} (primal: {prim} "
                  f"{parts[prim]:.2e})")
            if which == "rows" and s.size:  # no rows written: nothing to point at
                neg = ds_ < 0
                ratio = np.where(neg, -s / np.where(neg, ds_, -1.0), np.inf)
                i = np.unravel_index(int(np.argmin(ratio)), ratio.shape)
                print(f"    row (end, interval, row) {tuple(int(k) for k in i)} s {s[i]:.2e} "
                      f"ds {ds_[i]:.2e} z {z[i]:.2e} dz {dz[i]:.2e} mu/s {mu / s[i]:.2e}")

        # ----- line search on the ℓ1 merit function
        # the merit function at this point: the accepted trial's, unless μ changed since
        if merit_here is not None and merit_here[0] == mu:
            bar0, inf0 = merit_here[1], merit_here[2]
        else:
            bar0, inf0 = merit_parts(ev, v, s, s_t)
        merit_here = None
        dbar = float((gf - np.where(free, mu / dl, 0.0) + np.where(has_hi, mu / du, 0.0)) @ dv
                     - (mu / s * ds_).sum() - (mu / s_t * dst if ev.c_t is not None else 0.0))
        if inf0 > 1e-14:
            nu_need = dbar / (0.5 * inf0)
            if nu < nu_need:
                nu = nu_need + 1.0
        phi0 = bar0 + nu * inf0
        dphi = dbar - nu * inf0
        exact = opt.exact_barrier_decrease and not equality
        if exact:
            # the slack and box barriers' part of dbar, replaced by their exact change
            lin_bar = float((np.where(has_hi, mu / du, 0.0) - np.where(free, mu / dl, 0.0)) @ dv
                            - (mu / s * ds_).sum())
            ratios = (ds_.ravel() / s.ravel(), ddl[free] / dl[free], ddu[has_hi] / du[has_hi])

        alpha = a_p
        accepted = False
        soc_done = False
        for _ in range(40):
            armijo = 1e-4 * (_exact_decrease(alpha, dphi, lin_bar, mu, ratios) if exact
                             else alpha * min(dphi, 0.0))
            vt = v + alpha * dv
            st_ = s + alpha * ds_
            stt = s_t + alpha * dst
            et_: _Eval | None = None
            if equality:
                # T = T_fix: the trial point is always restored (below), so only its
                # cycle time and row values are needed, not a whole evaluation.
                restored: _Eval | None = None
                t_trial = st.cycle_time(np.sqrt(np.maximum(vt, 0.0)))
                if abs(t_trial / t_fix - 1.0) > 1e-15:
                    vr = _restore_time(st, vt, 0.0, t_fix, lo, hi, free, 1.0)
                    er = evaluate(vr, None, True)
                    f_t = trial_rows(vt)
                    sr = st_ + np.stack([f_t - er.row_f, er.row_f - f_t])
                    if (sr > 0).all():
                        vt, st_, restored = vr, sr, er
                et = restored if restored is not None else evaluate(vt, None, True)
                restore = False
            else:
                if LAZY_TRIAL and ev.c_t is not None:
                    # only the trial's cycle time decides whether it is restored, and a
                    # restored trial needs only its row values (below)
                    t_trial = st.cycle_time(np.sqrt(np.maximum(vt, 0.0)))
                    restore = sense * (1.0 - t_trial / float(ct.value)) < stt  # type: ignore[arg-type]
                else:
                    et_ = evaluate(vt, None, True)
                    restore = ev.c_t is not None and et_.c_t is not None and et_.c_t < stt
            if restore:
                # the exact correction of the curved row: T back on its linearisation
                vr = _restore_time(st, vt, stt, float(ct.value), lo, hi,  # type: ignore[arg-type]
                                   free, sense)
                er = evaluate(vr, None, True)
                f_t = trial_rows(vt) if et_ is None else et_.row_f
                # move the slacks with the rows so the restoration adds no infeasibility
                sr = st_ + np.stack([f_t - er.row_f, er.row_f - f_t])
                if _TRACE:
                    print(f"      restore: c_t -> {er.c_t:.3e} target {stt:.3e} slacks <= 0 "
                          f"{(sr <= 0).sum()} min {st_.min(initial=np.inf):.2e}")
                if opt.restore_reset and not (sr > 0).all() and er.c_t is not None \
                        and er.c_t > 0:
                    # the few rows the scaling pushed past their slack: reset those slacks
                    # (Options.restore_reset); the merit function charges what they miss
                    sr = np.where(sr > 0, sr, _slack_reset(er, mu, nu))
                if (sr > 0).all():
                    vt, st_, et_ = vr, sr, er
            if not equality:
                et = et_ if et_ is not None else evaluate(vt, None, True)
            bt, it = merit_parts(et, vt, st_, stt)
            if bt + nu * it > phi0 + armijo + 1e-12 * abs(phi0):
                # The rows' curvature made the step infeasible: try the slacks that
                # minimise the merit function at the trial point (slack reset).
                sr_ = _slack_reset(et, mu, nu)
                br, ir = merit_parts(et, vt, sr_, stt)
                if br + nu * ir < bt + nu * it:
                    st_, bt, it = sr_, br, ir
            if _TRACE:
                print(f"      trial alpha {alpha:.3e} dbar {bt - bar0:.3e} dinf {it - inf0:.3e} "
                      f"armijo {armijo:.3e} df {et.f - ev.f:.3e} restore {restore}")
            if bt + nu * it <= phi0 + armijo + 1e-12 * abs(phi0):
                accepted = True
                merit_here = (mu, bt, it)
                break
            if not soc_done and alpha == a_p and it > inf0 and border:
                # Second-order correction for the curved equalities (cycle time).
                soc_done = True
                e_t = np.zeros(len(border))
                e_t[: et.e.shape[0]] = et.e
                corr, _ = kkt_solve(np.zeros(n), -e_t)
                corr[fixed] = 0.0
                vs = vt + corr
                if (vs[free] > lo[free]).all() and (vs[has_hi] < hi[has_hi]).all():
                    es = evaluate(vs, None, True)
                    jd_s = _rows_jv(rows, alpha * dv + corr, ev.tail)
                    ss_ = s + np.stack([-jd_s, jd_s]) + alpha * (c - s)
                    if (ss_ > 0).all():
                        bs, is_ = merit_parts(es, vs, ss_, stt)
                        if bs + nu * is_ <= phi0 + armijo:
                            vt, st_, et = vs, ss_, es
                            accepted = True
                            merit_here = (mu, bs, is_)
                            break
            alpha *= 0.5
        if not accepted:
            # Take the tiny step anyway and regularise more next time.
            delta_last = max(delta_last * 10.0, 1e-8 * scale_diag)
            prox = min(prox * 10.0, 1e6)
            vt = v + alpha * dv
            st_ = s + alpha * ds_
            stt = s_t + alpha * dst
            et = evaluate(vt, None, True)
        # Steps the merit function can no longer resolve (round-off) count as stalls.
        stalls = stalls + 1 if alpha < 1e-6 else 0
        if alpha >= 0.999 * a_p:
            prox = max(prox / 10.0, 1e-12)
        elif alpha >= 0.49 * a_p:
            prox = max(prox / 2.0, 1e-12)
        elif alpha < 0.3 * a_p:
            prox = min(prox * 10.0, 1e6)
        if _TRACE:
            print(f"it {iterations:3d} mu {mu:.1e} err {err:.2e} p {primal:.1e} c {comp / sd:.1e}"
                  f" a_p {a_p:.2e} alpha {alpha:.2e} acc {accepted:d} delta {delta:.1e} "
                  f"prox {prox:.1e} nu {nu:.1e} f {ev.f:.10f} inf {inf0:.1e}")
        v, s, ev = vt, st_, et
        if ev.c_t is not None:
            s_t = ev.c_t
        z = z + a_d * dz
        if zh.size:
            zh = _clip_duals(zh + (a_h if opt.hinge_dual_step else a_d) * dzh, ev, mu)
        ev = evaluate(v, zh)
        zl = zl + a_d * dzl
        zu = zu + a_d * dzu
        z_t = z_t + a_d * dzt
        y = y + alpha * (y_new - y)
        # keep duals within a factor of their central values
        k_sigma = 1e10
        z = np.clip(z, mu / (k_sigma * s), k_sigma * mu / s)
        dl = np.where(free, v - lo, 1.0)
        du = np.where(has_hi, hi - v, 1.0)
        zl = np.where(free, np.clip(zl, mu / (k_sigma * dl), k_sigma * mu / dl), 0.0)
        zu = np.where(has_hi, np.clip(zu, mu / (k_sigma * du), k_sigma * mu / du), 0.0)

    state = {"z": z, "zh": zh, "mu": np.array(mu), "fscale": np.array(fscale)}
    return Result(v=np.sqrt(np.maximum(v, 0.0)), success=success, message=message,
                  iterations=iterations, mu=mu, solve_time=time.perf_counter() - t0,
                  objective=ev.f * fscale, state=state,
                  time_not_binding=message == "the cycle-time row does not bind",
                  error=last_err, error_parts=last_parts)


def solve_time_law(problem: Problem, structure: Structure, v0: np.ndarray, lo: np.ndarray,
                   hi: np.ndarray, *, smoothing: float,
                   warm: dict[str, np.ndarray] | None = None,
                   options: Options | None = None,
                   equality_options: Options | None = None) -> tuple[Result, int]:
    """The energy-optimal solve of a problem, whichever side its fixed cycle time binds.

    A fixed T is first written as the row T ≤ T_fix (it binds from above where the
    energy rises with speed: the mechanical models); if the optimum is faster than
    T_fix, the energy falls with speed (constant drive losses) and the problem is
    solved again from v0 with T = T_fix as an equality (:data:`EQUALITY_OPTIONS`),
    whose answer the edge search (:data:`EDGE_SEARCH`, :func:`_edge_search`) then tries
    to lower by moving the edges of its runs of nodes at the speed floor.

    Args:
        problem: the problem.
        structure: its :class:`Structure`.
        v0: start speeds, (N,) [m/s].
        lo: lower speed bounds, (N,).
        hi: upper speed bounds, (N,).
        smoothing: the regulariser's weight [J s⁴/m²].
        warm: the ``state`` of an earlier result on the same structure.
        options: settings of the first solve (default :data:`FIRST_OPTIONS` for a
            fixed cycle time, else :class:`Options`).
        equality_options: settings of the equality solve (default
            :data:`EQUALITY_OPTIONS`).

    Returns:
        (result, number of solves): iterations and time of both solves summed. A solve
        that stopped at the acceptable tolerance only is unsuccessful (the caller falls
        back to the reference: a random path where the error stayed at 2–4e-8 against
        tol 1e-8 is Solve_Succeeded for IPOPT, so the fast answer would have been the
        weaker verdict for the same optimum).
    """
    ct = problem.cycle_time
    fixed = ct.kind == "fixed" and ct.value is not None
    if options is None:
        options = FIRST_OPTIONS if fixed else None
    res = _exact(solve(problem, structure, v0, lo, hi, smoothing=smoothing, warm=warm,
                       options=options))
    if not res.time_not_binding:
        if not (res.success and fixed):
            return res, 1
        t = structure.cycle_time(res.v)
        if t >= ct.value * (1.0 - 1e-7):  # type: ignore[operator]
            return res, 1
    if equality_options is None:
        again = _solve_equality(problem, structure, v0, lo, hi, smoothing=smoothing,
                                coarse=warm is None)
    else:  # the caller's settings (energy_optimal's floor retry): one direct solve
        again = _exact(solve(problem, structure, v0, lo, hi, smoothing=smoothing, sense=0.0,
                             options=equality_options))
    if EDGE_SEARCH and again.success:
        again = _edge_search(problem, structure, again, lo, hi, smoothing=smoothing)
    again.iterations += res.iterations
    again.solve_time += res.solve_time
    return again, 2


#: Grid continuation of the T = T_fix solve (:func:`_solve_equality`): a grid of
#: N ≥ COARSE_FROM points is first solved on max(COARSE_POINTS, N / COARSE_STEP) of its
#: points (the problem sampled, :func:`~joulepath.timelaw.certificate.subsample`;
#: recursively) up to the barrier level at which this grid's solve
#: (:data:`FINE_OPTIONS`) then starts from that answer interpolated. None: off.
COARSE_POINTS: int | None = 150
COARSE_STEP = 8.0
COARSE_FROM = 1000

#: Settings of a T = T_fix solve from a coarser grid's answer: it starts near the
#: optimum, at a lower barrier that falls faster than EQUALITY_OPTIONS'.
FINE_OPTIONS = replace(EQUALITY_OPTIONS, mu_init=1e-6, mu_power=1.5)

#: Settings of the coarsest grid's solve from the caller's start.
COARSE_OPTIONS = EQUALITY_OPTIONS


def _solve_equality(problem: Problem, structure: Structure, v0: np.ndarray, lo: np.ndarray,
                    hi: np.ndarray, *, smoothing: float, coarse: bool = True,
                    stop_mu: float | None = None) -> Result:
    """The solve with T = T_fix as an equality, from v0 or through coarser grids.

    With :data:`COARSE_POINTS` set (and ``coarse``) and a fine enough grid, the problem
    sampled on fewer grid points is solved first (recursively, from v0 at those
    points) up to the barrier level at which this grid's solve starts; its speeds,
    interpolated in b = v², start the solve on this grid (:data:`FINE_OPTIONS`). If
    that fails, the grid is solved from v0 (:data:`EQUALITY_OPTIONS`) as without it;
    iterations and time of every solve are summed.

    Args:
        problem: the problem (a fixed cycle time).
        structure: its :class:`Structure` (a coarser grid's is built with the same
            limit rows).
        v0: the caller's start, (N,) [m/s].
        lo: lower speed bounds, (N,).
        hi: upper speed bounds, (N,).
        smoothing: the regulariser's weight [J s⁴/m²].
        coarse: whether a coarser grid may start it (False: a warm start was given).
        stop_mu: stop on the central path at this barrier level (tolerance 1e-6): the
            start of a finer grid's solve; None: solve to the end.
    """
    n = structure.n
    spent = 0
    spent_time = 0.0

    def finish(options: Options) -> Options:
        return options if stop_mu is None else replace(options, mu_min=stop_mu, tol=1e-6)

    m = 0 if COARSE_POINTS is None else max(COARSE_POINTS, round(n / COARSE_STEP))
    if coarse and m and n >= COARSE_FROM and n >= 1.5 * m:
        from joulepath.timelaw.certificate.subgrid import subsample
        from joulepath.timelaw.solvers._nlp import PathNLP

        sub = subsample(problem, m)
        lo_c, hi_c = PathNLP.speed_box(sub)
        first = _solve_equality(sub, Structure(sub, structure.limit_rows),
                                np.interp(sub.s, problem.s, v0), lo_c, hi_c,
                                smoothing=smoothing, stop_mu=FINE_OPTIONS.mu_init)
        spent, spent_time = first.iterations, first.solve_time
        if first.success:
            start = np.clip(np.sqrt(np.interp(problem.s, sub.s, first.v**2)), lo, hi)
            fine = _exact(solve(problem, structure, start, lo, hi, smoothing=smoothing,
                                sense=0.0, options=finish(FINE_OPTIONS)))
            fine.iterations += spent
            fine.solve_time += spent_time
            if fine.success:
                return fine
            spent, spent_time = fine.iterations, fine.solve_time
    res = _exact(solve(problem, structure, v0, lo, hi, smoothing=smoothing, sense=0.0,
                       options=finish(EQUALITY_OPTIONS if stop_mu is None
                                      else COARSE_OPTIONS)))
    res.iterations += spent
    res.solve_time += spent_time
    return res


#: Local search over the waiting regions' edges after a successful T = T_fix solve
#: (:func:`_edge_search`). With drive losses the optimum waits at the speed floor δ on
#: a run of nodes, and the discrete problem has a strict local minimum for each choice
#: of those nodes, 1e-6 … 1e-4 apart in energy; where the barrier path ends depends on
#: the grid (3-DOF thesis circle, N = 250/300/500/700: +1.2e-4/+7.1e-5/+4.1e-5/+5e-5
#: above IPOPT's optimum without it, −7.2e-5/−1.3e-5/−1.1e-5/−1.9e-6 with it;
#: bench/SOLVER_NOTES.md, "Round 5: basin").
EDGE_SEARCH = True

#: Most trial solves of one edge search.
EDGE_TRIALS = 8

#: Settings of an edge search's trial solve: from a converged optimum with nodes moved
#: onto the floor, at a low barrier. μ_init (16 check_electrical cases, the edges in
#: one trial): 1e-8 / 3e-8 / 1e-7: 2360 / 2166 / 2360 iterations in all, 6-DOF N = 1000
#: 66 / 64 / 61, the same 16 energies (one trial per edge, 6-DOF N = 1000, no give-up:
#: 1e-9 96, 1e-10 110).
EDGE_OPTIONS = replace(EQUALITY_OPTIONS, mu_init=3e-8, mu_power=1.5)

#: Settings of the solve again from a trial that reached a lower energy at the
#: acceptable tolerance only (3-DOF circle N = 2000: EDGE_OPTIONS again stopped at
#: the acceptable tolerance, FINE_OPTIONS converged in 21 iterations).
EDGE_AGAIN = FINE_OPTIONS

#: A trial is given up when, at its EDGE_PROBE-th iteration, its moved node has gone
#: back more than the fraction EDGE_RETURN of the way from the floor to its speed in
#: the answer (it is returning to the answer it came from). Measured at the 8th
#: iteration (3/6-DOF circle, N = 100 … 2000): trials that end on the floor or in
#: another basin 0–0.15 of the way back, trials that return 0.38–1.11 (monotonically;
#: one given up at 0.26);
#: a fixed margin above δ did not separate them (a trial that ended on the floor
#: went up to 1.19 δ first, one that returned started from 1.19 δ).
EDGE_PROBE = 8
EDGE_RETURN = 0.25

#: Whether the first trial of a round moves every edge node at once (each alone only
#: where that is not lower and several stayed on the floor): the runs' edges are far
#: apart and each moved node goes back or stays on its own. 6-DOF circle N = 1000:
#: 74 → 66 iterations (one trial instead of two), 6-DOF N = 100 … 2000 901 → 739
#: iterations in all, 3-DOF 1570 → 1621, the same 16 energies.
EDGE_TOGETHER = True


def _waiting(v: np.ndarray, lo: np.ndarray, free: np.ndarray) -> np.ndarray:
    """Which free nodes wait at their (positive) lower speed bound, (N,) bool."""
    return np.asarray(free & (lo > 0) & (v <= lo * (1.0 + 1e-3)))


def _waiting_runs(v: np.ndarray, lo: np.ndarray, free: np.ndarray) -> list[tuple[int, int]]:
    """Maximal runs (first, last) of nodes waiting at the floor (:func:`_waiting`)."""
    edges = np.diff(np.concatenate([[0], _waiting(v, lo, free).astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(),
                    (np.flatnonzero(edges == -1) - 1).tolist(), strict=True))


def _edge_search(problem: Problem, structure: Structure, res: Result, lo: np.ndarray,
                 hi: np.ndarray, *, smoothing: float) -> Result:
    """A converged T = T_fix optimum improved by moving its waiting regions' edges.

    Trial starts (each solved with :data:`EDGE_OPTIONS`): for every run of nodes at
    the speed floor, the node before it and the node after it moved onto the floor —
    all of them in one trial first (:data:`EDGE_TOGETHER`), each alone where that
    trial is not lower and more than one of them stayed on the floor. A trial whose
    moved nodes all go back up is given up (:data:`EDGE_PROBE`); one that
    converges to a lower energy replaces the answer (one that reaches a lower energy
    at the acceptable tolerance only is solved once more from there), and the search
    starts again from it; at most :data:`EDGE_TRIALS` trials. (Lifting a whole run to its
    neighbours' mean b was also tried: it never improved on the cases measured and cost
    34–65 iterations per trial.) Iterations and time of the trials are added to the
    result's. A local search: it finds the best of the neighbouring waiting sets, not
    the global optimum.

    Args:
        problem: the problem (a fixed cycle time).
        structure: its :class:`Structure`.
        res: the converged equality solve.
        lo: lower speed bounds, (N,) [m/s].
        hi: upper speed bounds, (N,) [m/s].
        smoothing: the regulariser's weight [J s⁴/m²].

    Returns:
        The result with the lowest energy found.
    """
    free = lo < hi
    n = structure.n

    def energy(v: np.ndarray) -> float:
        return float(structure.values(v * v, 1e-12, 1.0).f)

    best, best_e = res, energy(res.v)
    spent, spent_time = res.iterations, res.solve_time
    tried = {_waiting(res.v, lo, free).tobytes()}
    trials = 0
    improved = True
    while improved and trials < EDGE_TRIALS:
        improved = False
        v = best.v
        edge = [k for i, j in _waiting_runs(v, lo, free) for k in (i - 1, j + 1)
                if 0 <= k < n and free[k]]
        queue = [np.array(edge)] if EDGE_TOGETHER and len(edge) > 1 else \
            [np.array([k]) for k in edge]
        while queue and not improved and trials < EDGE_TRIALS:
            nodes = queue.pop(0)
            start = v.copy()
            start[nodes] = lo[nodes]
            key = _waiting(start, lo, free).tobytes()
            if key in tried:
                continue
            tried.add(key)
            trials += 1

            def returning(vv: np.ndarray, it: int, nodes: np.ndarray = nodes,
                          back: np.ndarray = v[nodes] - lo[nodes]) -> bool:
                return it == EDGE_PROBE and bool(
                    (vv[nodes] - lo[nodes] > EDGE_RETURN * back).all())

            trial = _exact(solve(problem, structure, start, lo, hi, smoothing=smoothing,
                                 sense=0.0, options=EDGE_OPTIONS, abort=returning))
            spent += trial.iterations
            spent_time += trial.solve_time
            e = energy(trial.v)
            if _TRACE or _EDGE_TRACE:
                print(f"edge trial {trials}, nodes {nodes.tolist()} onto the floor: "
                      f"{trial.message}, {trial.iterations} it, energy "
                      f"{e / best_e - 1.0:+.2e}")
            if not trial.success and trial.message.startswith("converged") \
                    and e < best_e * (1.0 - 1e-9) and trials < EDGE_TRIALS:
                # lower, but only to the acceptable tolerance: solved again from there
                trials += 1
                trial = _exact(solve(problem, structure, trial.v, lo, hi,
                                     smoothing=smoothing, sense=0.0, options=EDGE_AGAIN))
                spent += trial.iterations
                spent_time += trial.solve_time
                e = energy(trial.v)
                if _TRACE or _EDGE_TRACE:
                    print(f"edge trial {trials}, again: {trial.message}, "
                          f"{trial.iterations} it, energy {e / best_e - 1.0:+.2e}")
            if trial.success and e < best_e * (1.0 - 1e-9):
                best, best_e, improved = trial, e, True
                tried.add(_waiting(trial.v, lo, free).tobytes())
            elif nodes.size > 1 and trial.message != "aborted":
                # Not lower: where one moved node stayed on the floor and the others went
                # back, the answer is that node's own trial; where several stayed (or
                # the trial failed), each is tried alone.
                stayed = nodes[_waiting(trial.v, lo, free)[nodes]] if trial.success \
                    else nodes
                if stayed.size > 1:
                    queue += [np.array([k]) for k in stayed]
    best.iterations, best.solve_time = spent, spent_time
    return best


def _exact(res: Result) -> Result:
    """The result, unsuccessful unless it converged to the tolerance itself."""
    if res.success and res.message != "converged":
        res.success = False
        res.message = f"{res.message} only"
    return res


# ------------------------------------------------------------------ the scaled start
#: Whether a free or bounded cycle time starts from the caller's start profile scaled
#: uniformly to its best speed (:func:`scaled_start`). COPP's problem (3-DOF thesis
#: circle, time + copper losses, rest to rest, bench/bench_copp.py): the default start
#: (0.1 m/s plateau) is 7–8× slower than the optimum; Newton steps in b grow a speed by
#: a bounded factor per iteration where the 1/√b of the cycle time dominates, and the
#: rows screened at the slow start missed the limits that bind, so a second solve with
#: every row followed. Scaled: 15/15/77/15/49/80 → 7/8/34/7/19/36 iterations
#: (N = 250, 1000; w = 1, 10, 100 W), same optima (≤ 1.4e-10 relative).
SCALED_START = True

#: The scaled start keeps every finite limit row at most this fraction of its limit
#: (a start near a row's bound makes the first steps short).
SCALED_START_ROWS = 0.95


def scaled_start(problem: Problem, v0: np.ndarray, lo: np.ndarray, hi: np.ndarray
                 ) -> np.ndarray:
    """V0 scaled by the factor λ that minimises the objective along λ v0.

    Only for a free cycle time or a bound T ≤ T_max (a fixed one fixes λ): scaling the
    speeds by λ divides the cycle time by λ exactly, so min over λ of the objective at
    λ² b0 is a one-dimensional problem (convex for the rigid-body models in b, see
    Verscheure et al. 2009), solved by :func:`scipy.optimize.minimize_scalar` on log λ
    within the speed box, T ≤ T_max and the limit rows (each at most
    :data:`SCALED_START_ROWS` of its limit; the largest such λ by bisection).

    Args:
        problem: the problem.
        v0: start speeds, (N,) [m/s].
        lo: lower speed bounds, (N,) [m/s].
        hi: upper speed bounds, (N,) [m/s].

    Returns:
        The scaled speeds (N,) [m/s]; v0 itself when there is nothing to scale (fixed
        cycle time, a start standing still, rows already over the cap at the smallest λ,
        or a model the banded solver does not evaluate).
    """
    from scipy.optimize import minimize_scalar

    ct = problem.cycle_time
    v0 = np.asarray(v0, dtype=float)
    moving = (v0 > 0) & (hi > lo)
    if ct.kind == "fixed" or not moving.any():
        return v0
    try:
        st = Structure(problem)
    except Unsupported:
        return v0
    b0 = v0 * v0
    with np.errstate(divide="ignore", invalid="ignore"):
        x_hi = float(np.log(hi[moving] / v0[moving]).min())
        x_lo = float(np.log(np.maximum(lo[moving], 0.0) / v0[moving]).max(initial=-np.inf))
    x_lo = max(x_lo, np.log(1e-3))
    x_hi = min(x_hi, np.log(1e3))
    if ct.kind == "max" and ct.value is not None:
        t0 = st.cycle_time(v0)
        x_lo = max(x_lo, float(np.log(t0 / (ct.value * (1.0 - 1e-3)))))
    if not x_lo < x_hi:
        return v0

    def values(x: float) -> Any:
        return st.values(b0 * np.exp(2.0 * x), 1e-12, 1.0)

    def rows_ok(x: float) -> bool:
        r = values(x).rows
        if st.jerk is not None and st.jerk.r:
            # the jerk rows too (they grow like λ² … λ³ with the scale)
            jr = st.jerk.values(b0 * np.exp(2.0 * x))
            if float(np.abs(jr).max()) > SCALED_START_ROWS:
                return False
        return not r.size or float(np.abs(r).max()) <= SCALED_START_ROWS

    if not rows_ok(x_lo):
        return v0
    if not rows_ok(x_hi):
        a, b = x_lo, x_hi
        while b - a > 1e-2:
            mid = 0.5 * (a + b)
            a, b = (mid, b) if rows_ok(mid) else (a, mid)
        x_hi = a
    if x_hi - x_lo < 1e-2:
        return np.asarray(v0 * np.exp(x_lo))
    best = minimize_scalar(lambda x: values(x).f, bounds=(x_lo, x_hi), method="bounded",
                           options={"xatol": 1e-2})
    return np.asarray(v0 * np.exp(float(best.x)))
