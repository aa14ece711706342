r"""Time-optimal time law by our own TOPP-RA pass, in NumPy, with the full friction model.

This is the reachability analysis of Pham & Pham (2018, "A new approach to time-optimal
path parameterization based on reachability analysis", IEEE T-RO) on joulepath's
discretisation (:mod:`joulepath.profile`): unknowns b_k = ṡ² ≥ 0 on the nodes, a constant
path acceleration a_k = (b_{k+1} − b_k) / (2Δs_k) per interval, and every constraint
imposed at *both* ends of every interval with that interval's a_k — at node k with
(a_k, b_k) and at node k+1 with (a_k, b_{k+1}) (toppra's "interpolation" scheme):

* joint velocity     |q'_j| √b ≤ v_max,j                 (a bound on b per node)
* joint acceleration |q'_j a + q''_j b| ≤ q̈_max,j
* joint torque       |m_j a + c_j b + g_j + τ_f,j(q'_j √b)| ≤ τ_max,j
* path speed         b ≥ δ² inside the path (``problem.min_speed``), and the path box
  (:mod:`joulepath.timelaw.path_box`): b_lo ≤ b ≤ b_hi per node, |a| ≤ A.

Where friction jumps inside an interval — joint j reverses between two nodes, or the
robot stands still at a rest-to-rest end — the torque rows of the two nodes take the
envelope of the friction values of the interval
(:func:`~joulepath.timelaw.solvers._topp_common.friction_envelope`), so that the trajectory
between the nodes keeps the limit too.

Stage k is written in the two node values (x, y) = (b_k, b_{k+1}); every constraint is
then a row lo ≤ P x + Q y ≤ hi. The backward pass computes the controllable sets
K_k = [x_lo, x_hi] by projecting the stage polygon intersected with {y ∈ K_{k+1}} onto x
— a two-variable LP solved in closed form by Fourier–Motzkin elimination of y. The
pairs of a stage's own rows are combined once for all stages, vectorised (rows sorted by
slope, so that the sign of every pair is known without masks); only the coupling with
K_{k+1} is left to the stage loop, as one small matrix–vector product and one reduction
per stage. The forward pass then takes, stage by stage, the largest y that keeps the
motion controllable — the greedy step that makes the profile time-optimal on the grid.

Friction. τ_f(q'√b) is not linear in b; the torque rows hold the exact law linearised
around the previous pass's profile, and the passes are repeated until it settles
(:mod:`joulepath.timelaw.solvers._friction_passes`, shared with the toppra wrapper). The
returned profile meets the exact constraints at the nodes (to 1e-9 relative); it is
exactly time-optimal on the grid for Coulomb-only friction, and otherwise optimal for
the settled linearisation, which agrees with the exact friction to first order at the
profile.

Boundary ``"cyclic"``: a = 0 on the first and last interval (so that a(0) = a(L)), and
the common end speed is the largest for which the start is controllable: the top of the
start's controllable set for a free end speed, checked (bisection on backward passes
with the rows of the pass only where that check fails).

Public API: :func:`topp` (the pass pair between given end speeds) and :func:`solve` (the
time-law method ``"topp_own"``, with the problem's boundary and cycle time).
The passes on the stage polygons are :mod:`joulepath.timelaw.solvers._reachability`; this
module builds the rows from the problem and runs the friction linearisation.
"""

from __future__ import annotations

import time

import numpy as np

from joulepath.errors import InvalidInput
from joulepath.profile import Profile
from joulepath.timelaw.methods._topp_finish import finish
from joulepath.timelaw.problem import Problem
from joulepath.timelaw.solution import Solution, SolutionInfo, Status, failed
from joulepath.timelaw.solvers._friction_passes import Envelope, Rows, settle, torque_rows
from joulepath.timelaw.solvers._reachability import TOL, backward, forward, stages
from joulepath.timelaw.solvers._topp_common import (
    INTERIOR,
    MAX_REFINE,
    b_caps,
    cyclic_speed_from_sets,
    diagnose_infeasible,
    interior_rows,
    refine_interior,
)

METHOD = "topp_own"

#: Largest b considered [m²/s²] when no velocity limit bounds it (ṡ = 10⁶ m/s).
_B_CAP = 1e12
#: The exact torque may exceed the limit by this fraction of it (rounding; verify allows 1e-6).
_TORQUE_TOL = 1e-9


def _node_rows(problem: Problem, fric: Envelope, mu_hi: np.ndarray,
               mu_lo: np.ndarray) -> Rows:
    """Node rows lo ≤ α a + β b + γ ≤ hi, (N, 3 dof): acceleration, then torque.

    The torque rows are :func:`~joulepath.timelaw.solvers._friction_passes.torque_rows`.
    """
    jp = problem.path
    qdd = np.broadcast_to(problem.joint_limits.qdd_max, jp.dq.shape)
    t_alpha, t_beta, t_gamma, t_lo, t_hi = torque_rows(problem, fric, mu_hi, mu_lo)
    rows = (np.hstack([jp.dq, t_alpha]), np.hstack([jp.ddq, t_beta]),
            np.hstack([np.zeros_like(jp.dq), t_gamma]), np.hstack([-qdd, t_lo]),
            np.hstack([qdd, t_hi]))
    if np.isfinite(problem.a_max):  # TCP acceleration: |s̈| ≤ A, one more node row
        n = jp.n
        extra = (np.ones((n, 1)), np.zeros((n, 1)), np.zeros((n, 1)),
                 np.full((n, 1), -problem.a_max), np.full((n, 1), problem.a_max))
        al, be, ga, lo, hi = (np.hstack([r, e]) for r, e in zip(rows, extra, strict=True))
        rows = (al, be, ga, lo, hi)
    return rows


def _node_caps(problem: Problem, b_start: float, b_end: float,
               flat_ends: bool) -> tuple[np.ndarray, np.ndarray]:
    caps = np.minimum(b_caps(problem), _B_CAP)
    floor = np.zeros(problem.path.n)
    if problem.has_floor:
        lo = problem.b_floor()
        if problem.boundary == "cyclic" or flat_ends:
            floor[:] = lo
        else:
            floor[1:-1] = lo[1:-1]
    floor[0] = min(floor[0], b_start)
    floor[-1] = min(floor[-1], b_end)
    return floor, caps


#: A later backward pass of the cyclic search stops where it meets the free-end pass's
#: sets and copies the rest (:func:`joulepath.timelaw.solvers._reachability.backward`'s
#: ``ref``; False: every pass to the start).
SPLICE_SETS = True


def _one_pass(problem: Problem, rows: Rows, b_start: float, b_end: float,
              flat_ends: bool, cyclic: bool = False,
              inner: tuple[np.ndarray, ...] | None = None) -> tuple[np.ndarray | None, str]:
    """Backward and forward pass for fixed rows (``inner``: stage rows, see :func:`_stages`).

    With ``cyclic`` the common end speed² is the largest for which the start is
    controllable (:func:`cyclic_speed_from_sets`; b_start and b_end are ignored).
    """
    s = problem.s
    if cyclic:
        caps = np.minimum(b_caps(problem), _B_CAP)
        b_start = b_end = float(min(caps[0], caps[1], caps[-2], caps[-1]))
    floor, caps = _node_caps(problem, b_start, b_end, flat_ends)
    st = stages(*rows, np.diff(s), floor, caps, flat_ends, inner)
    if st.bad_stage >= 0:
        k = st.bad_stage
        return None, (f"the limits cannot be met on [{s[k]:.6g}, {s[k + 1]:.6g}] m at any "
                      "path speed")

    def start_ok(x: float, k_lo: np.ndarray, k_hi: np.ndarray) -> bool:
        tol = TOL * (x + 1e-2 * float(np.max(k_hi))) + 1e-300
        return bool(k_lo[0] - tol <= x <= k_hi[0] + tol)

    # the passes of the cyclic search, kept: the last feasible one is the answer's
    passes: dict[float, tuple[np.ndarray, np.ndarray, int]] = {}
    ahead: dict[float, tuple[np.ndarray, int]] = {}
    ref: list[tuple[np.ndarray, np.ndarray]] = []
    if cyclic:
        def sets(x: float) -> tuple[np.ndarray, np.ndarray, int]:
            if x not in passes:
                passes[x] = backward(st, x, ref=ref[0] if ref and SPLICE_SETS else None)
            return passes[x]

        def ok(x: float) -> bool:
            # The forward pass too: where the sets pinch to a point at the largest speed,
            # rounding in the (many, nearly parallel) interior rows can stop it there.
            k_lo, k_hi, empty = sets(x)
            if empty >= 0 or not start_ok(x, k_lo, k_hi):
                return False
            ahead[x] = forward(st, k_lo, k_hi, min(max(x, k_lo[0]), k_hi[0]))
            return ahead[x][1] < 0

        def start_top(lo: float, hi: float) -> float | None:
            k_lo, k_hi, empty = backward(st, hi, lo)
            if empty < 0 and not ref:
                ref.append((k_lo, k_hi))  # the free-end pass: later ones splice into it
            return None if empty >= 0 else float(k_hi[0])

        b_start = b_end = cyclic_speed_from_sets(start_top, ok, b_start)
        if b_start <= 0:
            return None, "no common end speed allows a cyclic motion"
    k_lo, k_hi, empty = passes[b_end] if b_end in passes else backward(st, b_end)
    if empty >= 0:
        return None, f"no controllable path speed at s = {s[empty]:.6g} m (backward pass)"
    if not start_ok(b_start, k_lo, k_hi):
        return None, (f"start speed² {b_start:.6g} m²/s² is outside the controllable set "
                      f"[{k_lo[0]:.6g}, {k_hi[0]:.6g}] m²/s²")
    b, stuck = ahead[b_start] if b_start == b_end and b_start in ahead else forward(
        st, k_lo, k_hi, min(max(b_start, k_lo[0]), k_hi[0]))
    if stuck >= 0:
        return None, f"forward pass lost controllability at s = {s[stuck]:.6g} m"
    b[-1] = b_end
    b[0] = b_start
    return b, ""


def topp(problem: Problem, b_start: float = 0.0, b_end: float = 0.0, *,
         flat_ends: bool = False) -> tuple[Profile | None, str]:
    """Time-optimal profile on the problem's grid between given end speeds.

    The problem's velocity, acceleration and torque limits (with its full friction
    model) and its ``min_speed`` are enforced at both ends of every interval; its
    ``boundary`` and ``cycle_time`` are ignored here (see :func:`solve`).

    Args:
        problem: the time-law problem.
        b_start: ṡ² at the first node [m²/s²].
        b_end: ṡ² at the last node [m²/s²].
        flat_ends: also impose a = 0 on the first and last interval (the seam of a
            cyclic motion, so that a(0) = a(L)).

    Returns:
        (profile, "") on success, or (None, why not).

    Raises:
        InvalidInput: a negative or non-finite end speed.
    """
    for name, val in (("b_start", b_start), ("b_end", b_end)):
        if not np.isfinite(val) or val < 0:
            raise InvalidInput(name, "ṡ² >= 0 and finite", repr(val))
    prof, reason, _ = _topp(problem, float(b_start), float(b_end), flat_ends)
    return prof, reason


def _topp(problem: Problem, b_start: float, b_end: float, flat_ends: bool,
          cyclic: bool = False) -> tuple[Profile | None, str, int]:
    """:func:`topp` with the number of passes it took; ``cyclic``: see :func:`_one_pass`.

    Velocity and acceleration also hold inside the intervals: at the fixed
    :data:`~joulepath.timelaw.solvers._topp_common.INTERIOR` points, and where a dense check of
    the result still finds an excess, at that interval's worst point (a few rounds).
    """
    sigma: np.ndarray | None = INTERIOR
    passes = 0
    prof: Profile | None = None
    reason = ""
    for _ in range(MAX_REFINE):
        assert sigma is not None
        prof, reason, k = _topp_rows(problem, b_start, b_end, flat_ends, cyclic,
                                     interior_rows(problem, sigma))
        passes += k
        if prof is None:
            break
        sigma = refine_interior(problem, sigma, prof)
        if sigma is None:
            break
    return prof, reason, passes


def _topp_rows(problem: Problem, b_start: float, b_end: float, flat_ends: bool,
               cyclic: bool, inner: tuple[np.ndarray, ...]) -> tuple[Profile | None, str, int]:
    """:func:`_topp` for fixed interior rows."""
    rest = (not cyclic and b_start <= 0.0, not cyclic and b_end <= 0.0)

    def run(fric: Envelope, mu_hi: np.ndarray, mu_lo: np.ndarray
            ) -> tuple[np.ndarray | None, str]:
        return _one_pass(problem, _node_rows(problem, fric, mu_hi, mu_lo), b_start, b_end,
                         flat_ends, cyclic, inner)

    return settle(problem, rest, run, torque_tol=_TORQUE_TOL)


def solve(problem: Problem) -> Solution:
    """Time-optimal time law by our own TOPP-RA pass (method ``"topp_own"``).

    Boundary ``"rest"``: b = 0 at both ends. Boundary ``"cyclic"``: the largest common
    end speed (one backward pass, bisection as a fallback) with a = 0 on the first and
    last interval, so that b(0) = b(L) and a(0) = a(L) hold exactly. Cycle time:
    ``free`` returns the time-optimal profile (status optimal); ``max`` returns it too
    when T_min ≤ the bound; ``fixed`` slows it uniformly to T (status feasible); a
    required T below T_min is infeasible.

    Args:
        problem: the time-law problem.

    Returns:
        The verified solution (status infeasible, with the limit, joint and place, when
        no time law exists; failed when the friction iteration does not settle within
        the limits). ``info``: ``t_min_s`` [s], ``active`` (see
        :func:`joulepath.timelaw.solvers._topp_common.active_constraints`), ``passes``,
        ``friction`` and, for cyclic motions, ``seam``.
    """
    t0 = time.perf_counter()
    info: SolutionInfo = {"friction": "exact law, linearised per pass (see topp.py)"}
    if problem.boundary == "cyclic":
        info["seam"] = "a(0) = a(L) = 0 (first and last interval at constant speed)"
        prof, reason, passes = _topp(problem, 0.0, 0.0, True, cyclic=True)
    else:
        prof, reason, passes = _topp(problem, 0.0, 0.0, False)
    info["passes"] = passes
    elapsed = time.perf_counter() - t0
    if prof is None and passes > 1:
        # Pass 0 (friction at its breakaway level) found a profile; the exact friction
        # law did not let the linearisation settle within the limits. That is this
        # method's failure, not proof that no time law exists.
        return failed(METHOD, Status.FAILED,
                      f"friction linearisation did not end within the limits after {passes} "
                      f"passes: {reason}", solve_time=elapsed, iterations=passes, **info)
    if prof is None:
        return failed(METHOD, Status.INFEASIBLE,
                      diagnose_infeasible(problem, reason, lambda p: solve(p).profile),
                      solve_time=elapsed, iterations=passes, **info)
    return finish(problem, prof, METHOD, solve_time=elapsed, iterations=passes, info=info)
