"""The energy-optimal time law: direct collocation in the path coordinate.

Two back ends solve the same NLP: ``"fast"`` (default), the banded interior-point method
of :mod:`joulepath.timelaw.solvers.banded_ipm`, and ``"ipopt"``, the CasADi + IPOPT reference
(the fast one converges on absolute/no_regen, cyclic and rest to rest, and on electrical
with drive losses, where the fixed time binds from below and is solved as an equality).
The fast one falls back to the reference —
and says why in ``solution.info["fallback_reason"]`` — for problems it does not model
(an energy model or friction law without the terms it needs) or when it does not
converge to a verified answer; it never returns a wrong one. Jerk limits are rows of
the fast solver too (:mod:`joulepath.timelaw.solvers._banded_jerk`), tightened where the sampled
jerk still exceeds a limit, as the reference does (:func:`_tighten_jerk`).

Unknowns are the path speeds v_k = ṡ at the N grid points (b = v², a linear in b per
interval, design §3); the objective is the energy of the chosen model integrated exactly
as :func:`joulepath.energy.profile_energy` does, with epigraph slacks for |·| and
max(·, 0); viscous and Stribeck friction sit inside the torque, and every limit (joint
velocity incl. the friction model's trusted range, acceleration, torque, path speed ≥ δ,
cycle time, boundary) is a constraint at both ends of every interval. The result is
re-checked by :func:`joulepath.timelaw.verify.verify` before it is returned.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from joulepath.errors import InvalidInput, JoulepathError
from joulepath.profile import Profile
from joulepath.timelaw import jerk
from joulepath.timelaw.methods._topp_finish import slowed_to
from joulepath.timelaw.methods.tmin import MinimumTime, known_minimum_time, minimum_time_of
from joulepath.timelaw.problem import Problem
from joulepath.timelaw.solution import Solution, SolutionInfo, Status, evaluate, failed
from joulepath.timelaw.solvers import banded_ipm
from joulepath.timelaw.solvers._casadi_lock import casadi_serialised
from joulepath.timelaw.solvers._nlp import PathNLP, ipopt_status

if TYPE_CHECKING:
    from joulepath.timelaw.certificate import Certificate

NAME = "energy_optimal"

#: Arguments of :func:`certified` whose InvalidInput is the caller's error (raised),
#: not a failure of the DP on this problem (reported in the certificate).
_CALLER_OPTIONS = frozenset({"n_s", "n_b"})

#: Weight of a small penalty on changes of path acceleration between intervals. Without
#: it the optimiser can trade kinetic energy between joints at grid scale — speed that
#: chatters from interval to interval — which the grid's energy quadrature prices
#: slightly lower than the continuous motion costs (0.1 % on the thesis circle, while
#: the sampled trajectory says the chatter costs more). A real controller could not
#: follow it either. On smooth profiles the penalty is ~1e-7 J.
SMOOTHING = 1e-3

#: Limits used beyond this fraction at the start point (or at an intermediate optimum)
#: are written into the NLP; the others cannot bind nearby and are only verified.
SCREEN_UTILISATION = 0.5


def initial_guess(problem: Problem) -> np.ndarray:
    """A cheap starting speed profile (N,) [m/s]: constant speed with √-ramps at rest ends.

    The speed meets a fixed/max cycle time if there is one (else 0.1 m/s), capped by the
    velocity bounds; ramps take 10 % of the path at each rest end.
    """
    s = problem.s
    length = float(s[-1] - s[0])
    lo, hi = PathNLP.speed_box(problem)
    ct = problem.cycle_time
    if ct.value is not None:
        # Ramps with b linear in s cost 4/3 of their length at the plateau speed.
        stretch = 1.0 + (0.2 * (4.0 / 3.0 - 1.0) if problem.boundary == "rest" else 0.0)
        v_plateau = stretch * length / ct.value
    else:
        v_plateau = 0.1
    v = np.full(s.shape[0], v_plateau)
    if problem.boundary == "rest":
        ramp = 0.1 * length
        x = np.minimum(s - s[0], s[-1] - s) / ramp
        v = v_plateau * np.sqrt(np.clip(x, 0.0, 1.0))
    return np.clip(v, lo, hi)


BACKENDS = ("fast", "ipopt")


@dataclasses.dataclass
class Reuse:
    """What repeated solves on one path, limits and energy model share (Pareto fronts).

    Only the cycle time may differ between the problems solved with one ``Reuse``: the
    path dynamics are the problem's own (shared by :meth:`Problem.with_`), and the IPOPT
    reference keeps each NLP it built (CasADi graph, derivative functions, IPOPT's
    sparsity) by its limit rows and settings: a later fallback with the same rows only
    moves the cycle-time row's bounds
    (:meth:`~joulepath.timelaw.solvers._nlp.PathNLP.set_cycle_time`). Thesis circle 6-DOF
    N = 400: the build is 2.3-3.6 s of a 3.5-5.9 s reference solve. With
    ``share_structure`` the fast solver's
    :class:`~joulepath.timelaw.solvers.banded_ipm.Structure` with every limit row is built once
    and used for every point instead of each point's screened rows (see
    :data:`joulepath.timelaw.methods.pareto.SHARE_STRUCTURE` for what it measured).

    Attributes:
        problem: the problem it was made for (any cycle time).
        structure: the fast solver's structure with every row (None until first used,
            or when the fast solver does not support the problem).
        nlps: the reference's built NLPs by (limit rows, smoothing, tol, max_iter).
        share_structure: use :attr:`structure` for every fast solve.
        floor_hint: how the last point was answered when it took the floor retry (see
            :data:`FLOOR_MU_MIN`): its start and settings, tried first on the next
            point (:data:`USE_FLOOR_HINT`).
        neighbour_laws: (T, speeds (N,) [m/s]) of the points the fast solver answered with
            jerk rows (or any, with ``neighbour_start``), for the next points' start
            (:data:`JERK_START_NEIGHBOUR`).
        neighbour_start: start a point without jerk rows from its nearest solved
            neighbour at or below T, slowed smoothly to T as the jerk rows' start is
            (:func:`_jerk_start`), instead of the constant-speed guess. The program
            optimiser's moves (``program.optimize.NEIGHBOUR_STARTS``): pick_place_program.yaml
            (jerk off, one worker) spent 39.4–41.9 s CPU in its 22 solves from the
            constant-speed guess, 25.2–25.5 s from the neighbours (two runs; two IPOPT
            fallbacks → one), the plan 3e-8 J lower.
    """

    problem: Problem
    structure: banded_ipm.Structure | None = None
    nlps: dict[tuple[object, ...], PathNLP] = dataclasses.field(default_factory=dict)
    share_structure: bool = False
    floor_hint: tuple[str, banded_ipm.Options, banded_ipm.Options] | None = None
    neighbour_laws: list[tuple[float, np.ndarray]] = dataclasses.field(default_factory=list)
    neighbour_start: bool = False

    def check(self, problem: Problem) -> None:
        """Raise InvalidInput unless ``problem`` differs from :attr:`problem` in T only."""
        p = self.problem
        jerk_same = (problem.jerk_max is None and p.jerk_max is None) or (
            problem.jerk_max is not None and p.jerk_max is not None
            and np.array_equal(problem.jerk_max, p.jerk_max))
        if not (problem.dynamics is p.dynamics and problem.energy_model is p.energy_model
                and problem.limits is p.limits and problem.boundary == p.boundary
                and problem.min_speed == p.min_speed and jerk_same
                and problem.path_box is p.path_box
                and problem.friction_range == p.friction_range):
            raise InvalidInput("reuse", "a Reuse made for this problem (only the cycle time "
                               "may differ)", "one made for another path, limits or model")

    def fast_structure(self) -> banded_ipm.Structure:
        """The shared structure (built on first use; raises Unsupported as Structure)."""
        if self.structure is None:
            self.structure = banded_ipm.Structure(self.problem)
        return self.structure

#: Where the fast call from :func:`initial_guess` fails, try once more from the
#: time-optimal profile (T_min's, cached; the IPOPT fallback needs that pass anyway)
#: slowed to T, which meets every limit, before falling back. Random 3-DOF waypoint
#: paths, min_speed 0, 1.3/2/3 T_min (bench/check_coverage.py): 15/24 fast without, the
#: 8 that ended "cycle-time row left its domain after 6 iterations" (a failed line
#: search from a start violating the limits) converge from it, 7/9 of the failures
#: fast, energies within 6.5e-9 of IPOPT's. Not used with a caller's warm start.
TIME_OPTIMAL_START = True

#: Where a fast solve ends "acceptable only" (its optimality error flat at 3-8e-8 against
#: tol 1e-8 at μ_min = 1e-11), end the barrier at this μ_min instead, from that point and
#: its duals. The floor is round-off: near T_min the optimum holds some joints' power at
#: exactly zero over long stretches, on the kinks of |P|, where the eliminated hinge's
#: curvature is ~h²/(4μ) and a 1e-16 round-off of b moves ∇f by 5e-8
#: (bench/check_floor.py). At μ = 1e-10 the floor is 10x lower and the solve converges to
#: tol 1e-8 with complementarity 1e-10 (IPOPT's optimality error counts both, and it
#: stops at any μ where they are below tol). It is a second solve from the same start
#: (a restart from the acceptable point re-initialises the binding rows' slacks and
#: crawled). Measured energies against IPOPT's: thesis circle 6-DOF N = 400 at
#: 1.001/1.22/1.49 T_min +1.1e-7/+4.4e-8/+5.6e-8 (at 1e-11, acceptable only:
#: +3.8e-8/+6e-9/+5e-9), 3-DOF N = 100 at 1.001/1.44 T_min +1.3e-7/+1.7e-8. None: fall
#: back to IPOPT instead.
FLOOR_MU_MIN: float | None = 1e-10

#: Where the screened rows' solve stops at its error floor and every row is written
#: again, that solve ends at :data:`FLOOR_MU_MIN` at once (the floor retry's call)
#: instead of first at the default μ_min, where it stopped at the same floor: 6-DOF
#: thesis circle without jerk at 1.15-1.5 T_min (N = 250, 1000), one whole solve fewer,
#: -35 … -41 % iterations, the same energies (bench/check_floor_every_row.py,
#: docs/benchmarks.md). False: the default solve, then the retry.
FLOOR_WITH_EVERY_ROW = True

#: In a Pareto front (a :class:`Reuse`), start a point at the stage that answered its
#: neighbour when that was the floor retry (see :func:`_hinted`).
USE_FLOOR_HINT = True

#: Settings of one more fast attempt with every row written, before the IPOPT fallback,
#: when the last one stopped by the fail-fast rules ("stagnated": the error flat over
#: a short window, or a barrier level's budget spent). Near T_min those rules stop
#: solves that still converge: thesis circle 6-DOF N = 400 at 1.81 T_min, the error
#: fell 8e-2 -> 5e-2 over 8 iterations at μ = 1e-11 (steps α ≈ a_p/2) and was declared
#: flat; with a 40-iteration window the same solve converged in 64 iterations (0.3 s,
#: against IPOPT's 5-13 s). Fixed cycle times only (where it was measured; with a free T
#: and min_speed 0 the optimum is to stand still and a patient solve creeps towards
#: it). None: no such retry.
PATIENT_OPTIONS: banded_ipm.Options | None = banded_ipm.Options(
    stall_window=40, mu_budget=150, max_iter=400, time_exit=1e-2)


def solve(problem: Problem, *, backend: str = "fast", warm_start: Profile | None = None,
          tol: float = 1e-8, max_iter: int = 3000, smoothing: float = SMOOTHING,
          structure: banded_ipm.Structure | None = None,
          warm_state: dict[str, np.ndarray] | None = None,
          reuse: Reuse | None = None, fallback: bool = True,
          acceptable: bool = False) -> Solution:
    """Minimise the problem's energy model over all time laws on the grid.

    Args:
        problem: the problem.
        backend: ``"fast"`` (banded interior point, falls back to IPOPT when needed;
            default) or ``"ipopt"`` (the CasADi reference).
        structure: the fast solver's :class:`~joulepath.timelaw.solvers.banded_ipm.Structure`
            of this path, limits and energy model, if already built (Pareto fronts).
        warm_state: ``solution.info["ipm_state"]`` of a neighbouring fast solve.
        reuse: what earlier solves of this path, limits and model built
            (:class:`Reuse`; a Pareto front's points); filled in by this call.
        warm_start: a profile on the same grid to start from (e.g. the time-optimal one
            slowed to T); default :func:`initial_guess`.
        tol: IPOPT tolerance.
        max_iter: IPOPT iteration budget.
        smoothing: weight w of the regulariser w Σ_k (a_{k+1} − a_k)² [J s⁴/m²]; see
            :data:`SMOOTHING`. The reported energy never includes it.
        fallback: with ``backend="fast"``, fall back to the reference when the fast
            solver does not answer (default); ``False``: return status ``failed`` with
            the reason instead (a caller with a cheaper retry of its own, e.g. a warm
            start tried before the cold chain).
        acceptable: with ``backend="fast"``, where no fast attempt converges to the
            tolerance but one ends at the acceptable level (:func:`_acceptable_attempt`,
            :data:`ACCEPTABLE_ERROR`), take that answer instead of falling back (the
            program optimiser's front points and laws, :mod:`joulepath.program.optimize`),
            with status ``feasible`` (IPOPT's Solved_To_Acceptable_Level maps there too);
            its ``fast_stage`` says so.

    Returns:
        The solution; status ``optimal`` when the solver converged and the independent
        check passed, ``infeasible`` with a reason when no time law meets the
        requirements. ``info["backend"]`` says which back end produced it.
    """
    if backend not in BACKENDS:
        raise InvalidInput("backend", "'fast' or 'ipopt'", repr(backend))
    if reuse is not None:
        reuse.check(problem)
    too_slow = _beyond_the_band(problem)
    if too_slow:
        return failed(NAME, Status.INFEASIBLE, too_slow, 0.0)
    # T_min where some caller already computed it (the runner, a front, a test): below it,
    # or with no time law at all, the answer is known before any solve.
    refused = _refusal(problem, known_minimum_time(problem, jerk=False))
    if refused is not None:
        return failed(NAME, Status.INFEASIBLE, refused, 0.0)
    if backend == "ipopt":
        sol = _solve_ipopt(problem, warm_start=warm_start, tol=tol, max_iter=max_iter,
                           smoothing=smoothing, reuse=reuse)
        sol.info["backend"] = "ipopt"
        return sol
    t_start = time.perf_counter()
    if structure is None and reuse is not None and reuse.share_structure:
        try:
            structure = reuse.fast_structure()
        except banded_ipm.Unsupported:
            structure = None  # _solve_fast says why
    fast, reason = _solve_fast(problem, warm_start, smoothing, structure, warm_state, reuse,
                               acceptable)
    if fast is not None:
        return fast
    if not fallback:
        return failed(NAME, Status.FAILED, reason, time.perf_counter() - t_start,
                      backend="fast")
    sol = _solve_ipopt(problem, warm_start=warm_start, tol=tol, max_iter=max_iter,
                       smoothing=smoothing, reuse=reuse)
    sol.info["backend"] = "ipopt"
    sol.info["fallback_reason"] = reason
    object.__setattr__(sol, "solve_time", time.perf_counter() - t_start)
    return sol


def _solve_fast(problem: Problem, warm_start: Profile | None, smoothing: float,
                structure: banded_ipm.Structure | None,
                warm_state: dict[str, np.ndarray] | None,
                reuse: Reuse | None = None, acceptable: bool = False
                ) -> tuple[Solution | None, str]:
    """The banded interior-point solve, or (None, why not) when it must fall back.

    ``acceptable``: see :func:`solve`.
    """
    t_start = time.perf_counter()
    lo, hi = PathNLP.speed_box(problem)
    v0 = np.sqrt(warm_start.b) if warm_start is not None else initial_guess(problem)
    first = "guess"
    neighbours = reuse is not None and reuse.neighbour_start and bool(reuse.neighbour_laws)
    if warm_start is None and JERK_START and (problem.jerk_max is not None or neighbours):
        js = _jerk_start(problem, lo, hi, reuse)
        if js is not None:
            v0, first = js, "jerk_time_optimal" if problem.jerk_max is not None else "neighbour"
    if first == "guess" and warm_start is None and banded_ipm.SCALED_START:
        v0 = banded_ipm.scaled_start(problem, v0, lo, hi)
    cold = warm_start is None and warm_state is None and structure is None
    earlier: _Attempt | None = None  # a failed attempt from another start
    try:
        hinted = _hinted(problem, v0, lo, hi, smoothing, reuse) if cold else None
        if hinted is not None and hinted.success:
            att = hinted
        else:
            att = _attempt(problem, v0, lo, hi, smoothing, structure, warm_state)
            att.start = first
            if hinted is not None:  # its iterations count
                att.spent_after(hinted)
        if not att.success and TIME_OPTIMAL_START and warm_start is None:
            start = _time_optimal_start(problem)
            if start is not None:
                # Where the constant-speed start is poor (limits binding near T_min,
                # min_speed 0), the time-optimal profile slowed to T meets every limit.
                again = _attempt(problem, start, lo, hi, smoothing, structure, None)
                again.start = "time_optimal"
                again.spent_after(att)
                named = {"guess": "constant-speed", "neighbour": "slowed neighbour's"}.get(
                    first, "jerk-limited time-optimal")
                again.message += f" (from the {named} start: {att.message})"
                earlier, att = att, again
        if acceptable and not att.success:
            att = _acceptable_attempt(problem, att, earlier)
        if att.success and problem.jerk_max is not None:
            start = v0 if att.start == first else _time_optimal_start(problem)
            _tighten_jerk(problem, att, v0 if start is None else start, lo, hi, smoothing)
    except banded_ipm.Unsupported as e:
        return None, f"not supported by the fast solver: {e}"
    if reuse is not None and cold:
        reuse.floor_hint = ((att.start, *att.floor) if att.success and att.floor is not None
                            else None)
    if (JERK_START_NEIGHBOUR and reuse is not None and att.success and att.res is not None
            and (problem.jerk_max is not None or reuse.neighbour_start)
            and problem.cycle_time.value is not None):
        reuse.neighbour_laws.append((float(problem.cycle_time.value), np.maximum(att.res.v, 0.0)))
    if att.fatal:
        return None, att.fatal
    res, st, iterations, rounds, ipm_time, senses = (att.res, att.structure, att.iterations,
                                                     att.rounds, att.ipm_time, att.senses)
    assert res is not None and st is not None
    if not att.success:
        return None, f"fast solver: {att.message} after {iterations} iterations"
    v = np.maximum(res.v, 0.0)
    if problem.boundary == "rest":
        v[[0, -1]] = 0.0
    try:
        profile = Profile(problem.s, v**2)
    except InvalidInput as e:
        return None, f"fast solver returned an unusable profile: {e}"
    # solve_time_law succeeds only at the tolerance itself (acceptable-only is a failure),
    # unless the caller asked for the acceptable level: then the weaker verdict
    status = Status.FEASIBLE if att.acceptable_level else Status.OPTIMAL
    sol = evaluate(problem, profile, NAME, status,
                   solve_time=time.perf_counter() - t_start, iterations=iterations,
                   backend="fast", ipm_time_s=ipm_time, ipm_state=res.state,
                   cycle_time_senses=senses, nlp_rounds=rounds,
                   fast_stage=att.message, fast_start=att.start,
                   fast_mu_min=(att.floor[0].mu_min if att.floor is not None
                                else banded_ipm.Options().mu_min),
                   limit_rows=sorted(f"{k}:{problem.robot.joint_names[j]}"
                                     for k, j in (st.limit_rows if st.limit_rows is not None
                                                  else _all_rows(problem))))
    if st.jerk is not None:
        sol.info["jerk_rows"] = [problem.robot.joint_names[j] for j in st.jerk.joints]
    if not sol.ok:
        return None, f"fast solver: {sol.reason}"
    return sol, ""


#: With jerk rows written, a fast solve that stops at its error floor is accepted when
#: only the *stationarity* part of its optimality error sits there: the rows and the
#: cycle time hold and complementarity is met to :data:`JERK_FEASIBLE` (the limits the
#: answer claims are met), and the scaled dual residual is at most
#: :data:`JERK_FLOOR_ERROR`. The floor comes from the kinks of |P| (the hinge slacks'
#: multipliers are not unique where P_j = 0; with the copper-loss model, which has no
#: kinks, the same jerk rows converge to 1e-8), with the jerk rows' degenerate active
#: set on top; measured at the floor (thesis circle 6-DOF, 1.25 T_min, N = 250 … 2000):
#: stationarity 5e-8 … 7e-5, primal infeasibility ≤ 2e-13, complementarity ≤ 5e-16. What
#: a stationarity floor costs in energy is measured against IPOPT on the same rows
#: (tests/test_jerk_fast.py, docs/jerk.md), not assumed.
JERK_ACCEPTABLE = True

#: Largest stationarity error (scaled, as the solver's convergence test) of an answer
#: accepted at its floor (the last barrier level, or the acceptable tolerance).
JERK_FLOOR_ERROR = 1e-4

#: Primal infeasibility and complementarity an answer accepted at its floor must meet:
#: the solver's own tolerance (Options.tol).
JERK_FEASIBLE = 1e-8


#: Largest stationarity error (scaled, as the solver's convergence test) of an answer
#: without jerk rows taken at the acceptable level where the caller asks for it
#: (``solve(acceptable=True)``): IPOPT's own ``acceptable_tol`` (and the fast solver's,
#: ``banded_ipm.Options.acceptable_tol``). Primal infeasibility and complementarity must
#: still meet the tolerance (:data:`JERK_FEASIBLE`). Measured on pick_place_program.yaml
#: (jerk off), whose N = 223 fly-by's front points ended "acceptable only" at stationarity
#: 1.6e-7 … 3.3e-7 and fell back to IPOPT (3.7-4.4 s each, 8 of the program's 14 solves,
#: 25 s CPU): the acceptable answers' energies are +7.3e-9, −1.0e-9 and −9.7e-9 (relative)
#: from IPOPT's, after 0.6-0.9 s.
ACCEPTABLE_ERROR = 1e-6


def _acceptable_attempt(problem: Problem, last: _Attempt,
                        earlier: _Attempt | None = None) -> _Attempt:
    """The attempt to take at the acceptable level, or ``last`` where none qualifies.

    Of ``last`` and ``earlier`` (an attempt from another start before it), the one whose
    answer ended "acceptable only" and meets :func:`_floor_holds` at
    :data:`ACCEPTABLE_ERROR`, with the lower stationarity error; its counts include the
    other's work, and it is marked :attr:`_Attempt.acceptable_level` (the solution's
    status is then ``feasible``). Only without jerk rows (those have their own floor
    rule, :func:`_accept_jerk`). A failed hinted attempt or floor retry is not among the
    candidates (a few acceptable answers are missed that way, none taken wrongly).
    """
    if problem.jerk_max is not None:
        return last
    ok = [a for a in (last, earlier) if a is not None and not a.fatal and a.res is not None
          and a.structure is not None and a.res.message == "converged to the acceptable "
          "tolerance only" and _floor_holds(problem, a.structure, a.res, ACCEPTABLE_ERROR)]
    if not ok:
        return last
    best = min(ok, key=lambda a: a.res.error_parts[0])  # type: ignore[union-attr]
    assert best.res is not None
    if best is earlier:
        best.iterations, best.rounds, best.ipm_time = last.iterations, last.rounds, \
            last.ipm_time  # last's counts include earlier's (spent_after)
    dual, primal, comp = best.res.error_parts
    best.res.success = True
    best.acceptable_level = True
    best.message = (f"converged to the acceptable tolerance (stationarity {dual:.1e}, "
                    f"primal {primal:.0e}, complementarity {comp:.0e}: taken at the "
                    f"acceptable level; the ladder: {last.message})")
    return best


def _floor_holds(problem: Problem, st: banded_ipm.Structure, res: banded_ipm.Result,
                 max_dual: float) -> bool:
    """Whether an answer at its error floor meets everything but the stationarity tolerance.

    Its stationarity error is at most ``max_dual``, its complementarity at most
    :data:`JERK_FEASIBLE`, a fixed cycle time holds to 1e-6 relative, and its primal
    infeasibility is at most JERK_FEASIBLE or, where that residual is the equality
    T = T_fix's, the limit and jerk rows themselves hold to JERK_FEASIBLE
    (:func:`_rows_violation`).
    """
    dual, primal, comp = res.error_parts
    if dual > max_dual or comp > JERK_FEASIBLE:
        return False
    ct = problem.cycle_time
    if ct.kind == "fixed" and ct.value is not None and \
            abs(st.cycle_time(res.v) / ct.value - 1.0) > 1e-6:
        return False
    # the primal part may be the equality T = T_fix alone (its residual at 1e-8
    # relative, checked to 1e-6 above); the limits themselves must hold
    return primal <= JERK_FEASIBLE or _rows_violation(st, res.v) <= JERK_FEASIBLE


def _accept_jerk(problem: Problem, st: banded_ipm.Structure, res: banded_ipm.Result) -> None:
    """Mark a solve with jerk rows successful at its error floor (:data:`JERK_ACCEPTABLE`).

    Only where the jerk rows are written, the answer stands at the acceptable tolerance
    or stagnated at the last barrier level, its stationarity error is at most
    :data:`JERK_FLOOR_ERROR`, its complementarity at most :data:`JERK_FEASIBLE`, a fixed
    cycle time holds to 1e-6 relative (a first solve's T ≤ T_fix row could still be
    slack), and its primal infeasibility is at most :data:`JERK_FEASIBLE` or, where that
    residual is the equality T = T_fix's, the limit and jerk rows themselves hold to
    JERK_FEASIBLE (:func:`_rows_violation`). A fly-by of pick_place_program.yaml at its
    own time (N = 346, T = 3.77 s, the equality written): stationarity 1.2e-5, the
    rows within their bounds, T off by 1.05e-8 relative; its short steps did not close
    that, and at 1.1e-8 the answer was refused, then the iteration limit of two more
    starts and the IPOPT fallback (19 s).
    """
    if not (JERK_ACCEPTABLE and st.jerk is not None and st.jerk.r and not res.success):
        return
    at_floor = res.message == "converged to the acceptable tolerance only" or (
        res.message.startswith("stagnated") and res.mu <= 1e-10)
    if not at_floor or not _floor_holds(problem, st, res, JERK_FLOOR_ERROR):
        return
    dual, primal, comp = res.error_parts
    res.success = True
    res.message = (f"converged to the acceptable tolerance (jerk rows, stationarity "
                   f"{dual:.1e}, primal {primal:.0e}, complementarity {comp:.0e})")


def _rows_violation(st: banded_ipm.Structure, v: np.ndarray) -> float:
    """How far speeds v (N,) [m/s] leave the structure's limit and jerk rows (|r| ≤ 1).

    0 inside; the largest |r| − 1 beyond (rows scaled to their bounds, as the solver
    writes them). A fixed T's equality residual is not part of it (see
    :func:`_accept_jerk`).
    """
    b = np.maximum(np.asarray(v, dtype=float), 0.0) ** 2
    worst = float(np.max(np.abs(st.row_values(b)), initial=0.0))
    if st.jerk is not None and st.jerk.r:
        worst = max(worst, float(np.max(np.abs(st.jerk.values(b)), initial=0.0)))
    return max(worst - 1.0, 0.0)


#: With jerk rows, the first solve's stall window (iterations of a flat error before
#: it gives up; the solver's default is 8). At N = 4000 (thesis circle 6-DOF, 1.25 T_min)
#: the error sat at 9.3e-2 for 5-8 iterations at the last barrier level and then fell
#: to its floor in three; with 8 the solve was declared stalled, the patient retry and
#: the time-optimal start failed as well and the call fell back to IPOPT.
JERK_STALL_WINDOW = 20

#: With jerk rows, the last barrier level in absolute terms: JERK_MU_MIN on grids of up
#: to JERK_MU_GRID intervals, growing in proportion to N − 1 beyond (the solver's
#: μ_min is per interval of a 1000-interval grid, so it fell as 1/N on finer grids).
#: The error floor of the |P| kinks rises as μ falls and as the grid is refined (see
#: :data:`FLOOR_MU_MIN`); thesis circle 6-DOF at 1.25 T_min, stationarity at μ = 1e-11:
#: 4e-6 / 2.5e-5 / 7.5e-5 / 1.5e-4 at N = 1000 / 2000 / 4000 / 8000, the last above
#: :data:`JERK_FLOOR_ERROR`; at 4e-11, N = 8000: 2.7e-5. The scaled μ_min (2.5e-12) left
#: N = 4000 at 2-4e-4 (bench/SOLVER_NOTES.md, ipmspeed). Grids up to 1001 points are
#: unchanged.
JERK_MU_MIN = 1e-11
JERK_MU_GRID = 2000


def _jerk_options(problem: Problem, st: banded_ipm.Structure,
                  options: banded_ipm.Options | None) -> banded_ipm.Options | None:
    """The first solve's options where jerk rows are written; else ``options``.

    An answer at its error floor is accepted there (:func:`_accept_jerk`), so the solver
    may stop as soon as it is at one (:attr:`banded_ipm.Options.floor_exit`) rather than
    after ``stall_window`` flat iterations; the restoration keeps its step
    (:attr:`banded_ipm.Options.restore_reset`); the hinge duals take their own step
    (:attr:`banded_ipm.Options.hinge_dual_step`); the stall window is
    :data:`JERK_STALL_WINDOW` at least and the last barrier level at least
    :data:`JERK_MU_MIN` in absolute terms. ``None`` stands for the solver's default
    (:data:`banded_ipm.FIRST_OPTIONS` for a fixed cycle time).
    """
    if not (JERK_ACCEPTABLE and st.jerk is not None and st.jerk.r):
        return options
    if options is None:
        fixed = problem.cycle_time.kind == "fixed" and problem.cycle_time.value is not None
        options = banded_ipm.FIRST_OPTIONS if fixed else banded_ipm.Options()
    intervals = max(problem.path.n - 1, 1)
    mu_unit = min(1.0, options.mu_intervals / intervals)
    floor = JERK_MU_MIN * max(1.0, intervals / JERK_MU_GRID)  # absolute
    return dataclasses.replace(options, floor_exit=JERK_FLOOR_ERROR, restore_reset=True,
                               hinge_dual_step=True,
                               stall_window=max(options.stall_window, JERK_STALL_WINDOW),
                               mu_min=max(options.mu_min, floor / mu_unit))


#: With jerk rows, the T = T_fix equality solve (where the energy falls with speed, the
#: electrical model's drive losses) gets the first solve's jerk settings
#: (:func:`_jerk_options`: the floor exit, the absolute μ_min) on top of
#: :data:`banded_ipm.EQUALITY_OPTIONS`. Without them it ran on past the |P| kinks'
#: stationarity floor: a fly-by of pick_place_program.yaml (N = 346, 1.3 T_min) spent
#: 400 iterations at its floor (stationarity 1e-5, primal 5e-9) and ended at the
#: iteration limit, then the IPOPT fallback. Grids below
#: :data:`banded_ipm.COARSE_FROM` only (finer ones keep the coarse-grid continuation).
JERK_EQUALITY = True


def _jerk_equality_options(problem: Problem, st: banded_ipm.Structure
                           ) -> banded_ipm.Options | None:
    """The equality solve's options where jerk rows are written (see :data:`JERK_EQUALITY`).

    None (the solver's default, :func:`banded_ipm._solve_equality`) without jerk rows,
    with JERK_EQUALITY off or on a grid of :data:`banded_ipm.COARSE_FROM` points or more.
    """
    if not (JERK_EQUALITY and JERK_ACCEPTABLE and st.jerk is not None and st.jerk.r
            and problem.path.n < banded_ipm.COARSE_FROM):
        return None
    return _jerk_options(problem, st, banded_ipm.EQUALITY_OPTIONS)


#: Where a tightening round from the attempt's start does not converge, solve it once
#: more from the last answer (which meets every row but the few tightened ones, by a
#: few per cent there, late in the rounds).
TIGHTEN_FROM_LAST = True


#: Solve a tightening round first from the last answer with its duals, the barrier
#: restarted at :data:`TIGHTEN_WARM_MU` (per interval of a 1000-interval grid, as the
#: solver's μ): the rows changed at a few nodes only, and a cold solve from the start
#: spent its 80-300 iterations walking the whole barrier path again. Measured on the
#: fly-bys of pick_place_program.yaml at their own time (N = 223 / 346, 1.3 T_min, four
#: problems): 0.34 / 3.46 / 1.30 s CPU → 0.18 / 2.12 / 0.60 s for three, 0.91 → 1.16 s
#: for one, the answers within 1.1e-8 of IPOPT's on the same rows. Where it does not
#: converge, the round is solved cold as before.
TIGHTEN_WARM = True
TIGHTEN_WARM_MU = 1e-8


def _warm_round(problem: Problem, st: banded_ipm.Structure, res: banded_ipm.Result,
                senses: int, lo: np.ndarray, hi: np.ndarray, smoothing: float
                ) -> banded_ipm.Result | None:
    """A tightening round solved from the last answer ``res``, warm (:data:`TIGHTEN_WARM`).

    The barrier restarts at :data:`TIGHTEN_WARM_MU` (per interval of a 1000-interval
    grid) or the answer's own μ if higher; the cycle time is written as the last solve
    that answered wrote it (``senses`` 2: the equality T = T_fix, with
    :func:`_jerk_equality_options`; else T ≤ T_fix, which must then bind). The caller
    counts the work and, where it did not converge, solves the round cold.

    Returns:
        The result (successful or not), or None where it is not tried (no duals kept, a
        free cycle time, no jerk options).
    """
    if not res.state or "z" not in res.state:
        return None
    fixed = problem.cycle_time.kind == "fixed" and problem.cycle_time.value is not None
    if not fixed:
        return None
    n = problem.path.n
    mu_unit = min(1.0, banded_ipm.Options().mu_intervals / max(n - 1, 1))
    warm = dict(res.state)
    warm["mu"] = np.array(max(float(res.state["mu"]), TIGHTEN_WARM_MU * mu_unit))
    if senses == 2:
        opts = _jerk_equality_options(problem, st)
        if opts is None:
            return None
        sense = 0.0
    else:
        opts = _jerk_options(problem, st, banded_ipm.FIRST_OPTIONS)
        sense = 1.0
    if opts is None:
        return None
    opts = dataclasses.replace(opts, time_exit=None)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        try:
            out = banded_ipm._exact(banded_ipm.solve(
                problem, st, np.maximum(res.v, 0.0), lo, hi, smoothing=smoothing,
                sense=sense, options=opts, warm=warm))
        except (ArithmeticError, ValueError, np.linalg.LinAlgError):
            return None
    _accept_jerk(problem, st, out)
    if out.success and sense > 0 and abs(st.cycle_time(out.v) / float(
            problem.cycle_time.value) - 1.0) > 1e-6:  # type: ignore[arg-type]
        out.success = False
        out.message = "the cycle-time row does not bind"
    return out


#: Most tightening rounds of the fast solver's sampled-jerk loop (:func:`_tighten_jerk`):
#: twice :data:`joulepath.timelaw.jerk.ROUNDS` (the reference's and the time-optimal
#: post-pass's). Its rounds are warm and cheap (0.02-0.2 s at N = 346), and where 8 did
#: not suffice the IPOPT fallback cost 8-20 s: the weld cell's N = 346 fly-by
#: (process16+air17+pOutfeed, jerk on, its own time) needed 8-11 rounds at 6 of its 8
#: front points; with 8, three fell back (weld_cell_program at its own time 59.7 s CPU),
#: with 16 all 47 solves of the program were fast (18.7 s CPU, the plan's energy the
#: same, 646.7086 J; bench/diag_program_jerk_solves.py).
FAST_TIGHTEN_ROUNDS = 2 * jerk.ROUNDS


def _tighten_jerk(problem: Problem, att: _Attempt, v0: np.ndarray, lo: np.ndarray,
                  hi: np.ndarray, smoothing: float) -> None:
    """Tighten the jerk rows where the sampled jerk exceeds a limit, and solve again.

    As the reference does (:func:`joulepath.timelaw.jerk.tighten`, at most
    :data:`FAST_TIGHTEN_ROUNDS` solves): the rows model the jerk the
    controller samples; where the samples still exceed a limit the rows there are
    scaled down and the problem is solved again from the attempt's start v0 (N,)
    [m/s]. Not from the last answer: it violates the tightened rows by up to 75 %
    (thesis circle, N = 300, 1.25 T_min) and the interior-point method, whose slacks
    then start far from their rows, stagnated there (40 iterations, error 3e3), while
    the solve from v0 converged in 37. Joints whose rows were screened out and come
    close get their rows at the plain limit first. ``att`` is updated in place
    (unsuccessful when a round fails).
    """
    assert att.res is not None and att.structure is not None
    st = att.structure
    scale: np.ndarray | None = None
    # A tightened problem differs from one that converged only in a few rows' bounds:
    # not failed fast (the circle at 1.3 T_min, N = 40: the 4th round stalled 25
    # iterations at the first barrier level, then converged).
    # The barrier ends at FLOOR_MU_MIN: the error floor of an optimum on the kinks of
    # |P| (see FLOOR_MU_MIN) is higher with the jerk rows binding (thesis circle 6-DOF,
    # N = 1000, 1.25 T_min: flat at 2.8e-6 over 40 iterations at μ = 1e-11; with the
    # copper-loss model, which has no kinks, the same rows converge to 1e-8 in 14).
    fixed = problem.cycle_time.kind == "fixed"
    options = dataclasses.replace(
        banded_ipm.FIRST_OPTIONS if fixed else banded_ipm.Options(), stall_window=40,
        mu_budget=100, max_iter=200,
        mu_min=FLOOR_MU_MIN if FLOOR_MU_MIN is not None else banded_ipm.Options().mu_min)
    for _ in range(FAST_TIGHTEN_ROUNDS):
        res = att.res
        if st.jerk is not None:
            res.state["jerk_scale"] = st.jerk.scale
            res.state["jerk_joints"] = np.array(st.jerk.joints, dtype=int)
        scale = jerk.tighten(problem, res.v, scale)
        if scale is None:
            return
        assert st.jerk is not None
        joints = set(st.jerk.joints)
        need = jerk.screen(problem, res.v, SCREEN_UTILISATION, scale) - joints
        if need:
            scale[:, sorted(need)] = 1.0
            rows = (set(st.limit_rows) if st.limit_rows is not None else _all_rows(problem))
            st = banded_ipm.Structure(problem, rows | {("jerk", j) for j in need})
        st = st.with_jerk_scale(problem, scale)
        starts = [("the start", v0)]
        if TIGHTEN_FROM_LAST:
            last = ("the last answer", np.maximum(res.v, 0.0))
            starts = [*starts, last]
        tried = []
        warm_eq = _warm_round(problem, st, res, att.senses, lo, hi, smoothing) \
            if TIGHTEN_WARM else None
        if warm_eq is not None:
            att.iterations += warm_eq.iterations
            att.ipm_time += warm_eq.solve_time
            att.rounds += 1
            if not warm_eq.success:
                tried.append(f"warm from the last answer: {warm_eq.message}")
                warm_eq = None
        for label, start in ([] if warm_eq is not None else starts):
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                res2, senses = banded_ipm.solve_time_law(
                    problem, st, start, lo, hi, smoothing=smoothing,
                    options=_jerk_options(problem, st, options),
                    equality_options=_jerk_equality_options(problem, st))
            _accept_jerk(problem, st, res2)
            att.iterations += res2.iterations
            att.ipm_time += res2.solve_time
            att.rounds += 1
            att.senses = senses
            if res2.success:
                break
            tried.append(f"from {label}: {res2.message}")
        if warm_eq is not None:
            res2, label = warm_eq, "the last answer, warm"
        again = f", from {label} ({'; '.join(tried)})" if tried and res2.success else ""
        att.res, att.structure = res2, st
        att.message = f"{res2.message} (jerk rows tightened, round {att.rounds}{again})"
        if not res2.success:
            return
    att.res.success = False
    att.message = (f"sampled jerk still above a limit after {FAST_TIGHTEN_ROUNDS} "
                   "tightening rounds")


@dataclasses.dataclass
class _Attempt:
    """One fast attempt from one start (see :func:`_attempt`)."""

    res: banded_ipm.Result | None = None
    structure: banded_ipm.Structure | None = None
    iterations: int = 0
    rounds: int = 0
    ipm_time: float = 0.0
    senses: int = 0
    message: str = ""
    fatal: str = ""
    # how the solve that answered started and ended, when it was the floor retry:
    # (start, first-solve options, equality options) for Reuse.floor_hint
    start: str = "guess"
    floor: tuple[banded_ipm.Options, banded_ipm.Options] | None = None
    # taken at the acceptable level, not the tolerance (_acceptable_attempt)
    acceptable_level: bool = False

    @property
    def success(self) -> bool:
        return self.res is not None and self.res.success and not self.fatal

    def spent_after(self, earlier: _Attempt) -> None:
        """Count an earlier, unsuccessful attempt's work in this one's."""
        self.iterations += earlier.iterations
        self.rounds += earlier.rounds
        self.ipm_time += earlier.ipm_time


def _attempt(problem: Problem, v0: np.ndarray, lo: np.ndarray, hi: np.ndarray,
             smoothing: float, structure: banded_ipm.Structure | None,
             warm_state: dict[str, np.ndarray] | None) -> _Attempt:
    """The banded solve from v0: screened rows, every row, a patient retry.

    Raises:
        Unsupported: the fast solver does not model the problem.
    """
    # As in the IPOPT reference, torque and acceleration limits far from binding at the
    # start are first left out (each row costs slacks and duals at both ends of every
    # interval, most of an iteration's work); verify() checks every limit regardless.
    # If the answer comes close to a left-out limit, or that solve does not converge,
    # the problem is solved again with every row from the same start (the rows added
    # one round at a time, as IPOPT's path does, converged worse from the intermediate
    # point). A structure passed in (Pareto fronts) keeps the rows it was built with.
    rows = None if structure is not None else _screen_fast(
        problem, v0, SCREEN_UTILISATION, JERK_SCREEN_UTILISATION)
    st = structure if structure is not None else banded_ipm.Structure(problem, rows)
    out = _Attempt(structure=st)
    options: banded_ipm.Options | None = None
    retried = ""
    floor_tried = False
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        while True:
            out.rounds += 1
            res: banded_ipm.Result | None
            try:
                res, out.senses = banded_ipm.solve_time_law(
                    problem, st, v0, lo, hi, smoothing=smoothing, warm=warm_state,
                    options=_jerk_options(problem, st, options),
                    equality_options=_jerk_equality_options(problem, st))
                _accept_jerk(problem, st, res)
                out.iterations += res.iterations
                out.ipm_time += res.solve_time
            except (ArithmeticError, ValueError, np.linalg.LinAlgError) as e:
                if st.limit_rows is None:
                    out.fatal = (f"fast solver: numerical failure ({type(e).__name__}: "
                                 f"{e})")
                    out.message = out.fatal
                    return out
                # said in the answer's fast_stage, so a swallowed error stays visible
                retried += f" (screened rows: {type(e).__name__}: {e})"
                res = None
            out.res, out.structure = res, st
            if st.limit_rows is None:
                assert res is not None  # a numerical failure with every row returned above
                # (Not after the T = T_fix equality solve, senses 2: PATIENT_OPTIONS
                # change the first solve only, so it would stagnate again the same way.)
                if (res.success or options is not None or PATIENT_OPTIONS is None
                        or problem.cycle_time.kind != "fixed" or out.senses == 2
                        or not res.message.startswith("stagnated")):
                    break
                # Every row written and stopped by the fail-fast rules: once more, patient.
                retried = f" (first: {res.message})"
                options = PATIENT_OPTIONS
                warm_state = None
                continue
            if res is not None and res.success and not (
                    _screen_fast(problem, np.maximum(res.v, 0.0), 1.0 - 1e-3)
                    - st.limit_rows):
                break
            st = banded_ipm.Structure(problem)  # every row, from the same start
            if FLOOR_WITH_EVERY_ROW and not floor_tried and res is not None \
                    and _at_floor(res):
                # The screened solve stopped at its error floor, which is the |P| kinks'
                # (FLOOR_MU_MIN), not the rows': every row's solve at the default μ_min
                # would stop there too, so it ends at FLOOR_MU_MIN at once, as the
                # floor retry after it would (the same call); only if that fails is the
                # default solve tried (and then not retried).
                floor_tried = True
                retried += _floor_retry(problem, st, v0, lo, hi, smoothing, options, out)
                if out.success:
                    break
    assert out.res is not None
    if not floor_tried and _at_floor(out.res):
        retried += _floor_retry(problem, out.structure or st, v0, lo, hi, smoothing,
                                options, out)
    out.message = f"{out.res.message}{retried}"
    return out


def _at_floor(res: banded_ipm.Result) -> bool:
    """Whether a solve stopped at its error floor (the acceptable tolerance only)."""
    return (FLOOR_MU_MIN is not None and not res.success and bool(res.state)
            and res.message == "converged to the acceptable tolerance only")


def _floor_retry(problem: Problem, st: banded_ipm.Structure, v0: np.ndarray,
                 lo: np.ndarray, hi: np.ndarray, smoothing: float,
                 options: banded_ipm.Options | None, out: _Attempt) -> str:
    """The solve from v0 with the barrier ending at :data:`FLOOR_MU_MIN` (see there).

    The error floor of an optimum on the kinks of |P|: solved again from the same start
    (a restart from the acceptable point re-initialises the binding rows' slacks at
    1e-2, 1e-2 of primal infeasibility, and crawled: measured, not used). Its work is
    counted in ``out``, and on success its result, structure and settings replace
    ``out``'s. Returns what the attempt's message adds.
    """
    assert FLOOR_MU_MIN is not None
    fixed = problem.cycle_time.kind == "fixed"
    base = options or (banded_ipm.FIRST_OPTIONS if fixed else banded_ipm.Options())
    floor_options = dataclasses.replace(base, mu_min=FLOOR_MU_MIN)
    eq_options = dataclasses.replace(banded_ipm.EQUALITY_OPTIONS, mu_min=FLOOR_MU_MIN)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        try:
            res, senses = banded_ipm.solve_time_law(
                problem, st, v0, lo, hi, smoothing=smoothing, options=floor_options,
                equality_options=eq_options)
        except (ArithmeticError, ValueError, np.linalg.LinAlgError) as e:
            return f" (the mu_min {FLOOR_MU_MIN:g} retry failed: {type(e).__name__}: {e})"
    out.iterations += res.iterations
    out.ipm_time += res.solve_time
    out.rounds += 1
    if not res.success:
        return ""
    out.res, out.senses, out.structure = res, senses, st
    out.floor = (floor_options, eq_options)
    return (f" (ended at mu_min {FLOOR_MU_MIN:g}: the error stayed at its floor at the "
            f"default mu_min)")


def _hinted(problem: Problem, v0: np.ndarray, lo: np.ndarray, hi: np.ndarray,
            smoothing: float, reuse: Reuse | None) -> _Attempt | None:
    """The neighbouring point's last stage (``reuse.floor_hint``) tried first, or None.

    When the previous point of a front was answered by the floor retry, its faster
    neighbour often is too (the error floor grows towards T_min); that stage is then
    run directly: the same kind of start, every row, the same settings as the ladder's
    last solve, without the attempts before it. Its answer can differ from an
    independent solve's (which may reach that stage from another start): by ~1e-10
    relative on the 6-DOF circle near T_min. None without a hint;
    an unsuccessful attempt when it did not converge (the caller runs the whole ladder
    and counts its iterations).
    """
    if not USE_FLOOR_HINT or reuse is None or reuse.floor_hint is None:
        return None
    kind, options, eq_options = reuse.floor_hint
    start = (v0 if kind in ("guess", "jerk_time_optimal", "neighbour")
             else _time_optimal_start(problem))
    if start is None:
        return None
    st = reuse.fast_structure()
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        try:
            res, senses = banded_ipm.solve_time_law(problem, st, start, lo, hi,
                                                    smoothing=smoothing, options=options,
                                                    equality_options=eq_options)
        except (ArithmeticError, ValueError, np.linalg.LinAlgError):
            return None
    if not res.success:
        return _Attempt(res=res, structure=st, iterations=res.iterations, rounds=1,
                        ipm_time=res.solve_time, message=res.message)
    return _Attempt(res=res, structure=st, iterations=res.iterations, rounds=1,
                    ipm_time=res.solve_time, senses=senses,
                    message=f"{res.message} (the neighbouring point's last stage)",
                    start=kind, floor=(options, eq_options))


def _beyond_the_band(problem: Problem) -> str:
    """Why a fixed T is longer than a process band's slowest law allows, or ""."""
    ct = problem.cycle_time
    box = problem.path_box
    if ct.kind != "fixed" or ct.value is None or box is None or not np.any(box.b_lo > 0):
        return ""
    slowest = problem.slowest_cycle_time()
    if ct.value > slowest * (1 + 1e-9):
        return (f"cycle time {ct.value:.6g} s is above the slowest law the process speed "
                f"band allows ({slowest:.6g} s at the band's minimum)")
    return ""


#: With jerk rows and a fixed T, start the fast solver from the *jerk-limited*
#: time-optimal law (:func:`~joulepath.timelaw.methods.tmin.minimum_time_of` with jerk,
#: where a caller already computed it: a program's fronts do) slowed to T by a smooth
#: time warp (:func:`_jerk_start`), which keeps its jerk near the rows, instead of the
#: constant-speed guess or the second-order law slowed to T: those violate the jerk rows
#: many times over, and the interior-point method, whose slacks then start far outside
#: the rows, stagnated at the first barrier level. Measured on the fly-by moves of
#: pick_place_program.yaml at their own time (N = 223, 1.3 T_min): the rows at 37.9 ×
#: (guess) and 21.8 × (second-order law slowed, a step at the process band's edge) at the
#: start, both stagnated at μ = 1e-5 and fell back to IPOPT; from this start (2.1 ×) the
#: first solve and 6 tightening rounds converged (bench/diag_program_jerk_solves.py,
#: docs/program_speed.md). False: the starts as before.
JERK_START = True

#: In a Pareto front (a :class:`Reuse`), the warp of :func:`_jerk_start` starts from the
#: fast answer of the nearest point at or below T already solved (its law meets the
#: rows after its tightening rounds, and lies nearer this point's optimum) instead of
#: the T_min law. pick_place_program.yaml at its own time: its 24 fly-by solves 35.5 →
#: 26.7 s CPU, the plan 52.1 → 43.7 s (docs/program_speed.md).
JERK_START_NEIGHBOUR = True

#: Widths δ of the slow-down's edges tried in turn (fractions of a run of free nodes, see
#: :func:`_jerk_start`): 1/2 is a bump over the whole run; narrower edges slow more of
#: it (a plateau at the floor), where a long T asks for it.
JERK_START_WIDTHS = (0.5, 0.25, 0.125, 0.0625, 0.03125)


def _jerk_start(problem: Problem, lo: np.ndarray, hi: np.ndarray,
                reuse: Reuse | None = None) -> np.ndarray | None:
    """Speeds (N,) of the jerk-limited time-optimal law slowed smoothly to T, or None.

    v = (1 − c w) v* + c w f on each run of free nodes: v*(s) the jerk-limited T_min law
    (only if already computed: :func:`~joulepath.timelaw.methods.tmin.known_minimum_time`;
    with ``reuse``, the fast answer of the nearest point at or below T already solved,
    :data:`JERK_START_NEIGHBOUR`),
    f the run's highest speed floor, w(σ) = S(σ/δ) S((1 − σ)/δ) a plateau over the run
    (σ its progress, S the smoothstep 10x³ − 15x⁴ + 6x⁵ clipped to [0, 1], flat to second
    order where the run meets a node the speed box fixes: rest ends, a process band's
    pinned speeds), c ∈ [0, 1) by bisection so that the law lasts T, δ = 1/2 (a bump) or
    narrower (1/4 … 1/32) where a bump cannot slow it enough. The slow-down is smooth in
    s, so the law's jerk stays near v*'s (which meets the rows), unlike a uniform
    slow-down clipped at a band's floor; a blend of v* and f it stays above every floor.
    None: rest-to-rest moves only; no fixed T, no known jerk-limited law, T below its
    T_min or beyond what the floors allow.

    Args:
        problem: the problem (fixed T, jerk limits).
        lo: lower speed bounds (N,) [m/s].
        hi: upper speed bounds (N,) [m/s].
        reuse: the front's :class:`Reuse` (its ``neighbour_laws``), or None.
    """
    ct = problem.cycle_time
    if ct.kind != "fixed" or ct.value is None or problem.boundary != "rest":
        return None
    m = known_minimum_time(problem, jerk=True)
    if m is None or m.t_min is None or m.profile is None or ct.value < m.t_min:
        return None
    s = problem.s
    if m.profile.b.shape != s.shape:
        return None
    v_star = np.clip(np.sqrt(np.maximum(m.profile.b, 0.0)), lo, hi)
    if JERK_START_NEIGHBOUR and reuse is not None:
        below = [(t, v) for t, v in reuse.neighbour_laws if t <= ct.value and v.shape == s.shape]
        if below:
            v_star = np.clip(max(below, key=lambda tv: tv[0])[1], lo, hi)
    fixed = lo >= hi
    n = s.size
    runs: list[tuple[int, int]] = []
    k = 0
    while k < n:
        if fixed[k]:
            k += 1
            continue
        a = k
        while k < n and not fixed[k]:
            k += 1
        runs.append((a, k - 1))  # a free run a..k-1 between fixed nodes (or the ends)
    if not runs:
        return None
    floor = np.zeros(n)
    for a, b in runs:
        floor[a:b + 1] = float(np.max(lo[a:b + 1]))
    ds2 = 2.0 * np.diff(s)
    t_fix = float(ct.value)

    def smoothstep(x: np.ndarray) -> np.ndarray:
        x = np.clip(x, 0.0, 1.0)
        return x**3 * (10.0 - 15.0 * x + 6.0 * x**2)

    for delta in JERK_START_WIDTHS:
        w = np.zeros(n)
        for a, b in runs:
            if a == 0 or b == n - 1:
                w[a:b + 1] = 1.0
                continue
            sig = (s[a:b + 1] - s[a - 1]) / (s[b + 1] - s[a - 1])
            w[a:b + 1] = smoothstep(sig / delta) * smoothstep((1.0 - sig) / delta)

        def law(c: float, w: np.ndarray = w) -> np.ndarray:
            return np.clip((1.0 - c * w) * v_star + c * w * floor, lo, hi)

        def duration(c: float) -> float:
            v = law(c)
            with np.errstate(divide="ignore"):
                return float(np.sum(ds2 / (v[:-1] + v[1:])))

        c_lo, c_hi = 0.0, 1.0 - 1e-12
        if duration(c_hi) < t_fix:
            continue
        for _ in range(60):
            mid = 0.5 * (c_lo + c_hi)
            if duration(mid) < t_fix:
                c_lo = mid
            else:
                c_hi = mid
        v = law(c_hi)
        if abs(duration(c_hi) / t_fix - 1.0) <= 1e-9:
            return v
    return None


def _time_optimal_start(problem: Problem) -> np.ndarray | None:
    """Speeds (N,) of the time-optimal profile slowed to the problem's T, or None.

    The profile is T_min's (:func:`joulepath.timelaw.methods.tmin.minimum_time_of`, cached: the
    IPOPT fallback's early check runs the same pass). None for a free cycle time, a T
    below T_min, or no time-optimal law.
    """
    ct = problem.cycle_time
    if ct.value is None:
        return None
    m = minimum_time_of(problem, jerk=False)
    if m.t_min is None or m.profile is None or ct.value < m.t_min:
        return None
    # under a process band, slowed above its floor (a uniform slow-down leaves the band)
    slowed, _ = slowed_to(problem, m.profile, float(ct.value))
    if slowed is None:
        return None
    return np.sqrt(slowed.b)


#: Keep the reference's NLPs with jerk rows in a :class:`Reuse` too (keyed by the jerk
#: rows' joints as well as the limit rows): a later solve of the same move sets the
#: cycle-time row's and the jerk rows' bounds again
#: (:meth:`~joulepath.timelaw.solvers._nlp.PathNLP.rescale_jerk`) instead of building
#: the CasADi graph anew. A fly-by of pick_place_program.yaml with jerk rows (N = 346):
#: the build was 6.5 s of an 11.9 s reference solve (three NLP rounds), and the
#: program sends the move's later points to the reference (program.sticky).
KEEP_JERK_NLPS = True


@casadi_serialised
def _solve_ipopt(problem: Problem, *, warm_start: Profile | None = None, tol: float = 1e-8,
                 max_iter: int = 3000, smoothing: float = SMOOTHING,
                 reuse: Reuse | None = None,
                 jerk_fixed: tuple[set[int], np.ndarray] | None = None) -> Solution:
    """The CasADi + IPOPT reference (its NLPs kept in ``reuse`` when given)."""
    t_start = time.perf_counter()
    n = problem.path.n
    t_min = _time_optimal_minimum(problem)
    ct = problem.cycle_time
    refused = _refusal(problem, minimum_time_of(problem, jerk=False))
    if refused is not None:
        return failed(NAME, Status.INFEASIBLE, refused, time.perf_counter() - t_start)
    x = ca.SX.sym("v", n)
    lo, hi = PathNLP.speed_box(problem)
    v0 = np.sqrt(warm_start.b) if warm_start is not None else initial_guess(problem)
    # Torque and acceleration limits that are far from binding at the start point are
    # left out of the NLP (smaller KKT systems); any the optimum then comes close to are
    # added and the NLP is solved again from there. The final answer is checked against
    # every limit by verify() regardless.
    rows = _screen(problem, v0, SCREEN_UTILISATION)
    build = solve_t = 0.0
    iterations = rounds = 0
    # Jerk rows likewise (screened per joint), tightened where the sampled trajectory
    # still exceeds a limit (joulepath.timelaw.jerk).
    jerk_joints = jerk.screen(problem, v0, SCREEN_UTILISATION)
    jerk_scale = None
    if jerk_fixed is not None:
        # the caller's jerk rows and scales, not tightened (a comparison on one NLP)
        jerk_joints, jerk_scale = set(jerk_fixed[0]), np.array(jerk_fixed[1], dtype=float)
    nlp: PathNLP | None = None
    while True:
        rounds += 1
        if nlp is None:
            # A kept NLP differs only in the cycle-time row's bounds and, with jerk rows
            # (the same joints'), in their bounds: both are set again (KEEP_JERK_NLPS).
            key = (frozenset(rows), frozenset(jerk_joints), ct.value is None, smoothing,
                   tol, max_iter)
            keep = reuse is not None and jerk_fixed is None and (
                problem.jerk_max is None or KEEP_JERK_NLPS)
            nlp = reuse.nlps.get(key) if keep and reuse is not None else None
            if nlp is not None and ct.value is not None:
                nlp.set_cycle_time(ct)
            if nlp is not None and problem.jerk_max is not None:
                nlp.rescale_jerk(jerk_scale)
            if nlp is None:
                nlp = PathNLP(problem, x, x, lo, hi, speed_bounds=False, limit_rows=rows,
                              interior=True,
                              objective_extra=_smoothing(problem, x, smoothing),
                              jerk_scale=jerk_scale, jerk_joints=jerk_joints)
                if keep and reuse is not None:
                    reuse.nlps[key] = nlp
        else:
            nlp.rescale_jerk(jerk_scale)  # same rows, tighter jerk bounds: reuse the NLP
        res = nlp.solve(v0, tol=tol, max_iter=max_iter)
        build += res.build_time
        solve_t += res.solve_time
        iterations += res.iterations
        missing = _screen(problem, np.maximum(res.v, 0.0), 1.0 - 1e-3) - rows
        if problem.jerk_max is not None and not missing and res.success \
                and jerk_fixed is None:
            jerk_scale = jerk.tighten(problem, res.v, jerk_scale)
            if jerk_scale is not None and rounds < 4 + jerk.ROUNDS:
                v0 = res.v
                need = jerk.screen(problem, res.v, SCREEN_UTILISATION, jerk_scale)
                if not need <= jerk_joints:
                    # Joints without rows get them at the plain limit first.
                    jerk_scale[:, sorted(need - jerk_joints)] = 1.0
                    jerk_joints = jerk_joints | need  # a new set: the kept NLP's is its own
                    nlp = None
                continue
        if not missing or rounds >= 4:
            break
        rows |= _screen(problem, np.maximum(res.v, 0.0), SCREEN_UTILISATION)
        v0 = res.v
        nlp = None
    elapsed = time.perf_counter() - t_start
    info: SolutionInfo = {
        "ipopt_status": res.return_status, "build_time_s": build, "ipopt_time_s": solve_t,
        "t_min_s": t_min, "nlp_rounds": rounds,
        "limit_rows": sorted(f"{k}:{problem.robot.joint_names[j]}" for k, j in rows)}
    if problem.jerk_max is not None:
        info["jerk_rows"] = [problem.robot.joint_names[j] for j in sorted(jerk_joints)]
    if res.return_status in ("Infeasible_Problem_Detected", "Restoration_Failed") and \
            not res.success:
        from joulepath.timelaw.methods.time_optimal import diagnose_infeasible

        # Name the limit, the joint and the place where a cause can be found.
        why = diagnose_infeasible(problem, "IPOPT found no time law that meets every "
                                  f"limit ({res.return_status}); check torque limits "
                                  "against gravity and the cycle time")
        return failed(NAME, Status.INFEASIBLE, why, elapsed, res.iterations, **info)
    v = np.maximum(res.v, 0.0)
    if problem.boundary == "rest":
        v[[0, -1]] = 0.0
    try:
        profile = Profile(problem.s, v**2)
    except Exception as e:  # noqa: BLE001 - an unusable optimiser output is a failure
        if ct.kind == "free" and problem.min_speed <= 0 and _stands_still(v):
            return failed(NAME, Status.FAILED, STANDSTILL, elapsed, res.iterations, **info)
        return failed(NAME, Status.FAILED, f"IPOPT returned an unusable profile: {e}",
                      elapsed, res.iterations, **info)
    status, reason = ipopt_status(res.return_status)
    return evaluate(problem, profile, NAME, status, solve_time=elapsed,
                    iterations=iterations, reason=reason, **info)


#: Why a free cycle time with min_speed 0 can have no energy-optimal time law.
STANDSTILL = ("with a free cycle time and min_speed 0 this energy model keeps falling as "
              "the motion slows down (no loss grows with time): the optimum is to stand "
              "still, which never ends the motion; set a cycle time (fixed or max) or "
              "min_speed > 0")


def _stands_still(v: np.ndarray) -> bool:
    """Whether some interval has both end speeds at zero (IPOPT's 1e-8 bound slack)."""
    return bool(np.any(np.maximum(v[:-1], v[1:]) <= 1e-7))


def _smoothing(problem: Problem, v: ca.SX, weight: float) -> ca.SX | None:
    """The regulariser w Σ (a_{k+1} − a_k)², a_k = (v_{k+1}² − v_k²) / (2 Δs_k)."""
    if weight <= 0:
        return None
    ds = np.diff(problem.s)
    b = v**2
    a = (b[1:] - b[:-1]) / ca.DM(2.0 * ds)
    da = a[1:] - a[:-1]
    return weight * ca.sumsqr(da)


def _screen(problem: Problem, v: np.ndarray, threshold: float) -> set[tuple[str, int]]:
    """(kind, joint) of torque/acceleration limits used beyond ``threshold`` by speeds v."""
    b = np.maximum(v, 0.0) ** 2
    b[~np.isfinite(b)] = 0.0
    dyn = problem.dynamics
    lim = problem.joint_limits
    ds = np.diff(problem.s)
    a = np.diff(b) / (2.0 * ds)
    a_r = np.concatenate([a, a[-1:]])
    a_l = np.concatenate([a[:1], a])
    out: set[tuple[str, int]] = set()
    jp = problem.path
    for a_n in (a_r, a_l):
        tau = np.abs(dyn.torque(a_n, b)) / lim.tau_max
        acc = np.abs(jp.dq * a_n[:, None] + jp.ddq * b[:, None]) / lim.qdd_max
        out |= {("torque", int(j)) for j in np.flatnonzero(tau.max(axis=0) > threshold)}
        out |= {("acceleration", int(j)) for j in np.flatnonzero(acc.max(axis=0) > threshold)}
    return out


def _screen_fast(problem: Problem, v: np.ndarray, threshold: float,
                 jerk_threshold: float | None = None) -> set[tuple[str, int]]:
    """:func:`_screen` plus ("jerk", j) of the jerk rows used beyond ``threshold``.

    ``jerk_threshold`` (default ``threshold``) is the jerk rows' own threshold.

    The fast solver's jerk rows are one more row kind of its structure; the reference
    screens them separately (``jerk_joints``), as before.
    """
    out = _screen(problem, v, threshold)
    if problem.jerk_max is not None:
        vv = np.maximum(np.asarray(v, dtype=float), 0.0)
        vv[~np.isfinite(vv)] = 0.0
        cut = threshold if jerk_threshold is None else jerk_threshold
        out |= {("jerk", j) for j in jerk.screen(problem, vv, cut)}
    return out


#: Utilisation at the start above which a joint's jerk rows are written in the first
#: (screened) fast solve; the check of its answer keeps the common 1 − 1e-3. Far below
#: SCREEN_UTILISATION: the energy-optimal law moves the speed away from the
#: constant-speed start and the jerk, ∝ ṡ³, rises by factors of 3–6 where it does
#: (thesis circle, N = 1000, 1.25 T_min: joints at 0.18 / 0.36 / 0.17 of their jerk
#: limits at the start ended on them, and the every-row re-solve doubled the time).
JERK_SCREEN_UTILISATION = 0.1


def _all_rows(problem: Problem) -> set[tuple[str, int]]:
    """(kind, joint) of every finite torque and acceleration limit."""
    lim = problem.joint_limits
    out = ({("torque", int(j)) for j in np.flatnonzero(np.isfinite(lim.tau_max))}
           | {("acceleration", int(j)) for j in np.flatnonzero(np.isfinite(lim.qdd_max))})
    if problem.jerk_max is not None:
        out |= {("jerk", int(j)) for j in np.flatnonzero(np.isfinite(problem.jerk_max))}
    return out


def _time_optimal_minimum(problem: Problem) -> float | None:
    """Second-order T_min for the early infeasibility check, or None (free T, or no T_min).

    Without jerk limits: a lower bound of the jerk-limited minimum (the jerk post-pass is
    an NLP of its own; IPOPT decides the rest). Cached per path and limits
    (:func:`joulepath.timelaw.methods.tmin.minimum_time_of`), so a Pareto front runs one pass.
    """
    if problem.cycle_time.kind == "free":
        return None
    return minimum_time_of(problem, jerk=False).t_min


def _refusal(problem: Problem, m: MinimumTime | None) -> str | None:
    """Why the problem has no time law, from the second-order T_min pass ``m``, or None.

    The pass (our own TOPP-RA, cached per path and limits) holds every limit row of this
    problem but the jerk rows, the speed floor and the cycle time: a relaxation. So where
    its controllable sets are empty there is no time law at any cycle time, and a fixed
    cycle time (or bound) below its T_min admits none either; IPOPT need not spend
    seconds finding out. The reason names the limit, the joint and where
    (:func:`~joulepath.timelaw.methods.time_optimal.diagnose_infeasible`), or both times.
    """
    if m is None:
        return None
    if m.status is Status.INFEASIBLE:
        from joulepath.timelaw.methods.time_optimal import diagnose_infeasible

        return diagnose_infeasible(problem, f"the time-optimal pass found none ({m.reason})")
    ct = problem.cycle_time
    if m.t_min is None or ct.value is None or ct.value >= m.t_min * (1 - 1e-9):
        return None
    if ct.kind == "fixed":
        return (f"cycle time {ct.value:.6g} s is below the time-optimal minimum "
                f"{m.t_min:.6g} s under these limits")
    if ct.kind == "max":
        return (f"cycle-time bound {ct.value:.6g} s is below the time-optimal minimum "
                f"{m.t_min:.6g} s under these limits")
    return None


#: How often :func:`certified` doubles a subgrid on which the NLP fails before it says
#: the certificate was not run (and why).
REFINE_SUBGRID = 2


def certified(problem: Problem, solution: Solution | None = None, *, n_s: int = 120,
              n_b: int = 300, tolerance_pct: float | None = None, **dp_options: Any
              ) -> tuple[Certificate, Solution]:
    """Solve (or take) the energy-optimal law, certify it by the DP, and act on a gap.

    The NLP is solved on the DP's subsampled grid and the DP's level grid is refined
    around that answer (:func:`~joulepath.timelaw.certificate.dp_optimum` ``around``);
    both honour the same cycle-time rule (T = T_fix is an equality in both). For cyclic
    problems a second DP with the free junction (a relaxation) gives the lower bound. When the DP
    finds a time law cheaper than the NLP's by more than the tolerance
    (certificate status ``"gap"``), or the NLP failed on the subgrid, the NLP is solved
    again from the DP's profile — the DP searched the whole level grid, the NLP only
    the basin of its starting point — on the subgrid and, if that improves, on the full
    grid from the improved profile (interpolated in s). The certificate is then redone
    for the new answer. A gap that remains is never hidden behind ``optimal``: the
    returned solution is downgraded to ``feasible`` with the certificate's message as
    its reason. A DP that fails (raises: no path through its level grid meets the
    limits, a model it cannot price, a numerical failure) stops nothing: the certificate
    is :func:`~joulepath.timelaw.certificate.dp_failed` (``"not_tight"``, or
    ``"not_run"`` without a subgrid NLP) with the error in its message, and the solution
    is returned as it came, with its own status and verification.

    Args:
        problem: the problem on its full grid.
        solution: this method's solution on ``problem`` (solved here when None).
        n_s: grid points of the DP's subsampled problem.
        n_b: uniform b levels per node of the DP.
        tolerance_pct: relative tolerance of the certificate's verdict [%]; default
            :data:`~joulepath.timelaw.certificate.GAP_TOLERANCE_PCT`.
        **dp_options: further options of :func:`~joulepath.timelaw.certificate.dp_optimum`.

    Returns:
        (certificate, solution): the solution is ``solution`` itself, a better one
        re-solved from the DP's profile (``info["resolved_from_dp"]`` True), or a copy
        downgraded to ``feasible``.

    Raises:
        InvalidInput: ``n_s``, ``n_b`` or a DP option is not valid.
    """
    from joulepath.timelaw import certificate as cert

    tol = cert.GAP_TOLERANCE_PCT if tolerance_pct is None else float(tolerance_pct)
    if solution is None:
        solution = solve(problem)
    sub = cert.subsample(problem, n_s)

    # The DP cannot impose jerk rows (three nodes): it solves the problem without them,
    # a relaxation whose optimum and dual bound stay lower bounds (status "relaxation"
    # where the jerk limits bind).
    jerk_relaxed = problem.jerk_max is not None
    dp_problem = problem.with_(jerk_max=None) if jerk_relaxed else problem

    def check(nlp: Solution) -> Certificate:
        around = nlp.profile if nlp.ok and nlp.profile else None
        try:
            dp = cert.dp_optimum(dp_problem, n_s=n_s, n_b=n_b, around=around, **dp_options)
            relaxation = None
            if problem.boundary == "cyclic" and around is not None:
                # The flat junction (a(0) = a(L) = 0) restricts; its bound holds only for
                # such laws. The free junction relaxes a(0) = a(L): its bound holds for all.
                options = {k: v for k, v in dp_options.items() if k != "cyclic_junction"}
                relaxation = cert.dp_optimum(dp_problem, n_s=n_s, n_b=n_b, around=around,
                                             cyclic_junction="free", **options)
            return cert.certify(problem, nlp.energy if nlp.ok else None, dp=dp,
                                tolerance_pct=tol, relaxation=relaxation,
                                jerk_relaxed=jerk_relaxed)
        except InvalidInput as e:
            if e.name in _CALLER_OPTIONS or e.name in dp_options:
                raise  # the caller's option is wrong: bad input, not a failed DP
            failure: Exception = e
        except (JoulepathError, ArithmeticError, ValueError) as e:
            # The DP could not solve this problem (no path through its level grid, a
            # model it does not price, a numerical failure): energy_optimal keeps its
            # own status and verification; the certificate says it certified nothing.
            failure = e
        return cert.dp_failed(problem, nlp.energy if nlp.ok else None,
                              f"{type(failure).__name__}: {failure}", n_s=sub.dynamics.n,
                              n_b=n_b, tolerance_pct=tol)

    nlp = solve(sub)
    # A subgrid too coarse for the NLP (it fails, e.g. its law misses a limit between the
    # coarse points): refine it on its own, doubling the points (the DP's cost grows
    # with them linearly) at most REFINE_SUBGRID times, and say so.
    tried: list[str] = []
    while not nlp.ok and len(tried) < REFINE_SUBGRID and sub.dynamics.n < problem.path.n:
        tried.append(f"{sub.dynamics.n} points: {nlp.status.value}, {nlp.reason}")
        n_s = min(2 * sub.dynamics.n, problem.path.n)
        sub = cert.subsample(problem, n_s)
        nlp = solve(sub)
    result = check(nlp)
    if tried or (result.status == "not_run" and not nlp.ok):
        history = "; ".join(tried)
        if result.status == "not_run":
            why = (f"the energy-optimal NLP failed on the {sub.dynamics.n}-point subgrid "
                   f"({nlp.status.value}: {nlp.reason})"
                   + (f" after refining from {history}" if tried else "")
                   + "; a finer grid (certificate n_s) may certify it")
        else:
            why = f"subgrid refined ({history}) to {sub.dynamics.n} points"
        result = dataclasses.replace(result, message=f"{result.message} — {why}")
    if (result.status in ("gap", "not_run") and result.dp is not None
            and result.dp.solution.ok):
        again = solve(sub, warm_start=result.dp.profile)
        if again.ok and (not nlp.ok or again.energy < nlp.energy):
            result = check(again)
            assert again.profile is not None
            warm = Profile(problem.s, np.interp(problem.s, sub.s, again.profile.b))
            full = solve(problem, warm_start=warm)
            if full.ok and (not solution.ok or full.energy < solution.energy):
                solution = dataclasses.replace(
                    full, info={**full.info, "resolved_from_dp": True})
            elif solution.status == Status.OPTIMAL:
                # The subgrid found a better basin from the DP's law; the full grid did
                # not follow: the full-grid answer is a local optimum, not the global one.
                return result, dataclasses.replace(
                    solution, status=Status.FEASIBLE,
                    reason=f"certificate: re-solved from the DP's time law the subgrid NLP "
                           f"improved to {again.energy:.6g} J, the full grid did not "
                           f"({full.status.value}, {full.energy:.6g} J)")
    if result.status == "gap" and solution.status == Status.OPTIMAL:
        solution = dataclasses.replace(solution, status=Status.FEASIBLE,
                                       reason=f"certificate: {result.message}")
    return result, solution
