r"""Values and derivatives of the banded solver's NLP, in a few array passes per iterate.

The unknowns of :mod:`joulepath.timelaw.solvers.banded_ipm` are b = v² at the N nodes. Every
torque, acceleration and power term of interval k sits at one of its two ends (node k,
"end 0", or node k+1, "end 1") and depends on (b_k, b_{k+1}) alone. Both ends are
stacked on a leading axis of length 2, so one NumPy expression covers every interval and
both ends at once, and each end's derivatives are kept with respect to its *own* node
(index ``o``) and the interval's *other* node (``t``): the friction part of a torque
depends on its own node's speed only, so most second derivatives vanish and are never
formed (:class:`Own`, ``None`` for zero). They are turned into derivatives with respect
to (b_k, b_{k+1}) once, after the sum over the joints (:func:`_to_nodes`).

Everything that depends on the path, the limits and the energy model alone — the
coefficients of τ and q̈ in (b_own, b_other), the limit rows' coefficients, the hinge
groups — is precomputed once in :class:`Structure`; an iterate (:class:`_Eval`) is then
a fixed sequence of about a hundred array operations on (2, M, dof) arrays (M = N − 1),
about a third of that for the values the line search needs.

The hinges h·max(x, 0) of the energy models are eliminated in closed form: their
epigraph slack t* minimises h t − μ log t − μ log(t − x) (:func:`_hinge_slack`).

Why this module is longer than ~500 lines: the precomputed coefficients
(:class:`Structure`) and the iterate built from them (:class:`_Eval`) are one fused
computation whose arrays are laid out for each other; split, each half would have to
document the other's index conventions (ends, own/other node, hinge groups).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from joulepath.energy import ObjectiveTerms
from joulepath.timelaw.solvers._banded_jerk import JerkBlock
from joulepath.timelaw.solvers._path_friction import PathFriction

if TYPE_CHECKING:
    from joulepath.timelaw.problem import Problem


class Unsupported(Exception):
    """The problem has a feature the banded solver does not model (say which)."""


# ------------------------------------------------------------------- second-order values
@dataclass
class Q:
    """A quantity of interval k as a function of (b_k, b_{k+1}), with two derivatives.

    Attributes are arrays broadcastable to (M, ...): value, gradient (g0, g1) and the
    Hessian entries (h00, h01, h11).
    """

    f: Any
    g0: Any
    g1: Any
    h00: Any
    h01: Any
    h11: Any

    def __add__(self, o: Q) -> Q:
        return Q(self.f + o.f, self.g0 + o.g0, self.g1 + o.g1, self.h00 + o.h00,
                 self.h01 + o.h01, self.h11 + o.h11)

    def scale(self, c: Any) -> Q:
        """C · self for a constant array c."""
        return Q(self.f * c, self.g0 * c, self.g1 * c, self.h00 * c, self.h01 * c,
                 self.h11 * c)

    def __mul__(self, o: Q) -> Q:
        return Q(self.f * o.f,
                 self.g0 * o.f + self.f * o.g0,
                 self.g1 * o.f + self.f * o.g1,
                 self.h00 * o.f + 2.0 * self.g0 * o.g0 + self.f * o.h00,
                 self.h01 * o.f + self.g0 * o.g1 + self.g1 * o.g0 + self.f * o.h01,
                 self.h11 * o.f + 2.0 * self.g1 * o.g1 + self.f * o.h11)


Arr = np.ndarray | None


def _add(*terms: Arr) -> Arr:
    """Sum of the terms that are not None (None: all were zero)."""
    out: Arr = None
    for x in terms:
        if x is not None:
            out = x if out is None else out + x
    return out


def _mul(a: Arr, b: Any) -> Arr:
    """The product a · b, None when a or b is None (zero)."""
    return None if a is None or b is None else a * b


@dataclass
class Own:
    """A quantity at both ends of every interval, (2, M, ...), with two derivatives.

    Derivatives are with respect to the end's own node b_own (``o``) and the interval's
    other node b_other (``t``): for end 0 of interval k, own = b_k and other = b_{k+1};
    for end 1, own = b_{k+1} and other = b_k. A derivative that is zero is None.
    """

    f: np.ndarray
    o: Arr
    t: Arr
    oo: Arr
    ot: Arr
    tt: Arr

    def apply(self, fn: Any) -> Own:
        """Fn applied to the value and every non-zero derivative (a linear map)."""
        return Own(fn(self.f), *(None if x is None else fn(x) for x in
                                  (self.o, self.t, self.oo, self.ot, self.tt)))


def _ends(a0: np.ndarray, a1: np.ndarray) -> np.ndarray:
    """(M,) values at end 0 and end 1 as one (2, M, 1) array (np.stack is slower)."""
    out = np.empty((2, a0.shape[0], 1))
    out[0, :, 0] = a0
    out[1, :, 0] = a1
    return out


def _sum_last(a: np.ndarray) -> np.ndarray:
    """Σ over the last (short) axis.

    A matrix-vector product: several times faster than NumPy's reduction over a short
    contiguous axis.
    """
    return a @ np.ones(a.shape[-1])


def _to_nodes(q: Own, m: int) -> Q:
    """Σ over both ends of an (2, M) :class:`Own`, as derivatives in (b_k, b_{k+1})."""
    zero = np.zeros(m)

    def pair(a: Arr, b: Arr, ia: int, ib: int) -> np.ndarray:
        out = _add(None if a is None else a[ia], None if b is None else b[ib])
        return zero if out is None else out

    return Q(q.f[0] + q.f[1], pair(q.o, q.t, 0, 1), pair(q.t, q.o, 0, 1),
             pair(q.oo, q.tt, 0, 1), pair(q.ot, q.ot, 0, 1), pair(q.tt, q.oo, 0, 1))


def _hinge_slack(h: Any, x: np.ndarray, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """t* = argmin_t h t − μ log t − μ log(t − x) and r* = t* − x, both > 0.

    Each is written in the form without cancellation for its sign of h x.
    """
    hx = h * x
    disc = np.sqrt(hx * hx + 4.0 * mu * mu)
    q = hx + 2.0 * mu
    p = hx - 2.0 * mu
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(q >= 0, (q + disc) / (2.0 * h), 2.0 * mu * x / (q - disc))
        r = np.where(p <= 0, (disc - p) / (2.0 * h), 2.0 * mu * x / (p + disc))
    return t, r


@dataclass
class Hinges:
    """The hinges of both ends at their eliminated epigraph slacks, (2, M, G) each.

    Attributes:
        t: t* (≥ 0 part); r: t* − x.
        x_o, x_t: derivatives of the hinge arguments x w.r.t. (b_own, b_other).
        h_o, h_t: those of the weights h (None in the path domain: constant).
    """

    t: np.ndarray
    r: np.ndarray
    x_o: Arr
    x_t: Arr
    h_o: Arr
    h_t: Arr


# ------------------------------------------------------------------------ the structure
class Structure:
    """What depends on the path, the limits and the energy model, not on the cycle time.

    Built once and reused by a Pareto front (the path dynamics as coefficients in b,
    the row layout, the friction laws).

    At each end of every interval (stacked, end 0 = node k, end 1 = node k+1):

        τ = tau_own b_own + tau_other b_other + tau_const + τ_f(v_own),
        q̈ = acc_own b_own + acc_other b_other,

    from τ = m a + c b + g + τ_f and a = (b_{k+1} − b_k)/(2Δs_k), (2, M, dof) each.

    Raises:
        Unsupported: a feature the banded solver does not model.
    """

    def __init__(self, problem: Problem,
                 limit_rows: set[tuple[str, int]] | None = None) -> None:
        """Build the structure.

        Args:
            problem: the problem.
            limit_rows: (kind, joint) of the torque/acceleration limits written as rows
                (kind ``"torque"``, ``"acceleration"`` or ``"jerk"``, the last only
                with ``problem.jerk_max``); default every finite limit.
                The others must be checked afterwards (the caller's job, as for the
                IPOPT reference's screened rows).
        """
        terms = problem.energy_model.objective_terms(problem.robot)
        if terms is None:
            raise Unsupported(f"energy model {problem.energy_model!r} has no objective terms")
        self.terms: ObjectiveTerms = terms
        dyn = problem.dynamics
        jp = dyn.path
        from joulepath.timelaw.solvers._path_friction import UnsupportedFriction, friction_of

        ds = np.diff(jp.s)
        self.ds = ds
        self.n = jp.n
        inv = (1.0 / (2.0 * ds))[:, None]
        m, c, g, dq, ddq = dyn.m, dyn.c, dyn.g, jp.dq, jp.ddq
        try:  # built once per problem (friction_of), shared by every structure
            self.friction: tuple[PathFriction, PathFriction] = (
                friction_of(problem.dynamics).banded())
        except UnsupportedFriction as e:
            raise Unsupported(f"friction model {e}") from None
        # coefficients of b_k (a) and b_{k+1} (b) at end 0 and end 1
        tau_a = (c[:-1] - m[:-1] * inv, -m[1:] * inv)
        tau_b = (m[:-1] * inv, m[1:] * inv + c[1:])
        acc_a = (ddq[:-1] - dq[:-1] * inv, -dq[1:] * inv)
        acc_b = (dq[:-1] * inv, dq[1:] * inv + ddq[1:])
        self.tau_own = np.stack([tau_a[0], tau_b[1]])
        self.tau_other = np.stack([tau_b[0], tau_a[1]])
        self.tau_const = np.stack([g[:-1], g[1:]])
        self.dq = np.stack([dq[:-1], dq[1:]])
        # Friction: None (no friction), affine in v per end (Coulomb + viscous: folded
        # into tau_const and a slope), or the general laws of PathFriction.
        self.friction_slope: np.ndarray | None = None
        self.friction_general = False
        affine = [f.affine() for f in self.friction]
        if all(f.zero for f in self.friction):
            pass
        elif affine[0] is not None and affine[1] is not None:
            self.tau_const = self.tau_const + np.stack([affine[0][0], affine[1][0]])
            self.friction_slope = np.stack([affine[0][1], affine[1][1]])
        else:
            self.friction_general = True

        lim = problem.joint_limits
        self.tau_max = np.asarray(lim.tau_max, dtype=float)
        self.qdd_max = np.asarray(lim.qdd_max, dtype=float)
        acc_rows, tau_rows = np.isfinite(self.qdd_max), np.isfinite(self.tau_max)
        if limit_rows is not None:
            dof = problem.robot.dof
            acc_rows &= np.isin(np.arange(dof), [j for k, j in limit_rows
                                                 if k == "acceleration"])
            tau_rows &= np.isin(np.arange(dof), [j for k, j in limit_rows if k == "torque"])
        self.limit_rows = limit_rows
        # joints with a finite limit, and those whose node rows are written
        self.acc_joints = np.flatnonzero(np.isfinite(self.qdd_max))
        self.tau_joints = np.flatnonzero(np.isfinite(self.tau_max))
        self.row_acc_joints = np.flatnonzero(acc_rows)
        self.row_tau_joints = np.flatnonzero(tau_rows)
        # Limit rows |value| ≤ limit as value/limit, (M, R): per end, the torque rows of
        # tau_joints, then the acceleration rows of acc_joints; end 0 first.
        tj, aj = self.row_tau_joints, self.row_acc_joints
        inv_t, inv_a = 1.0 / self.tau_max[tj], 1.0 / self.qdd_max[aj]
        g_rows = (g[:-1], g[1:])
        blocks_a, blocks_b, blocks_c = [], [], []
        for end in (0, 1):
            blocks_a += [tau_a[end][:, tj] * inv_t, acc_a[end][:, aj] * inv_a]
            blocks_b += [tau_b[end][:, tj] * inv_t, acc_b[end][:, aj] * inv_a]
            aff = affine[end]
            const = g_rows[end] if self.friction_slope is None or aff is None else \
                g_rows[end] + aff[0]
            blocks_c += [const[:, tj] * inv_t, np.zeros((ds.shape[0], aj.size))]
        self.row_a = np.concatenate(blocks_a, axis=1)
        self.row_b = np.concatenate(blocks_b, axis=1)
        self.row_c = np.concatenate(blocks_c, axis=1)
        nr = tj.size + aj.size
        self._row_tau = (slice(0, tj.size), slice(nr, nr + tj.size))
        self._row_inv_t = inv_t
        self._tj_all = tj.size == problem.robot.dof and bool((tj == np.arange(tj.size)).all())
        self.row_limits = np.concatenate([self.tau_max[tj], self.qdd_max[aj]] * 2)
        a_max = float(problem.a_max)
        if np.isfinite(a_max):
            # TCP acceleration (path box): |a_k| ≤ A, one more row per interval after
            # the per-end blocks, a_k / A = (b_{k+1} − b_k) / (2 Δs_k A).
            self.row_a = np.hstack([self.row_a, -inv / a_max])
            self.row_b = np.hstack([self.row_b, inv / a_max])
            self.row_c = np.hstack([self.row_c, np.zeros((ds.shape[0], 1))])
            self.row_limits = np.append(self.row_limits, a_max)

        dof = problem.robot.dof
        groups = [(list(j), w) for j, w in terms.groups if w > 0]
        self.group_matrix = np.zeros((dof, len(groups)))
        for i, (joints, _) in enumerate(groups):
            self.group_matrix[joints, i] = 1.0
        self.group_weight = np.array([w for _, w in groups])
        self.n_groups = len(groups)
        # one hinge per joint, in joint order: x = P without a matrix product
        self._groups_are_joints = self.n_groups == dof and bool(
            np.array_equal(self.group_matrix, np.eye(dof)))
        self.time_domain = terms.domain == "time"
        self._linear = np.asarray(terms.linear, dtype=float)
        self._has_linear = bool((self._linear != 0).any())
        self._rho = np.asarray(terms.resistance, dtype=float)
        self._has_rho = bool((self._rho != 0).any())
        self._p0 = np.asarray(terms.constant, dtype=float)
        self._has_p0 = bool((self._p0 != 0).any())
        self._cyclic: tuple[np.ndarray, list[tuple[str, Any]]] | None = None
        # the last iterate's values, per thread (Structure.values)
        self._values_cache: dict[int, _Values] = {}
        # d(a_{k+1} − a_k)/d(b_k, b_{k+1}, b_{k+2}) of the smoothing term
        self.smoothing_coefficients = (0.5 / ds[:-1], -0.5 / ds[1:] - 0.5 / ds[:-1],
                                       0.5 / ds[1:])
        # Jerk rows (Problem.jerk_max): a row block of three-node rows, appended to the
        # limit rows by the solver (banded_ipm._jerk_rows); screened per joint like the
        # torque rows (limit_rows kind "jerk").
        self.jerk: JerkBlock | None = None
        if problem.jerk_max is not None:
            self.jerk = JerkBlock(problem, None if limit_rows is None else
                                  {j for k, j in limit_rows if k == "jerk"})

    def with_jerk_scale(self, problem: Problem, scale: np.ndarray | None) -> Structure:
        """A copy whose jerk rows have the limits scaled per node and joint (N, dof).

        The scales come from :func:`joulepath.timelaw.jerk.tighten` (the sampled jerk
        above a limit); everything else is shared with this structure.
        """
        import copy

        out = copy.copy(self)
        if self.jerk is not None:
            out.jerk = JerkBlock(problem, set(self.jerk.joints), scale)
        return out

    # ------------------------------------------------------------------ evaluations
    def cyclic_rows(self) -> tuple[np.ndarray, list[tuple[str, Any]]]:
        """Gradients (2, N) of b_0 − b_{N−1} and a_0 − a_{M−1} (linear in b; read-only)."""
        if self._cyclic is None:
            n, ds = self.n, self.ds
            e = np.zeros((2, n))
            e[0, 0], e[0, -1] = 1.0, -1.0
            e[1, 0] -= 0.5 / ds[0]
            e[1, 1] += 0.5 / ds[0]
            e[1, -1] -= 0.5 / ds[-1]
            e[1, -2] += 0.5 / ds[-1]
            e.setflags(write=False)
            self._cyclic = (e, [("none", None), ("none", None)])
        return self._cyclic

    def values(self, b: np.ndarray, mu: float, scale: float) -> _Values:
        """The values of an iterate: what the line search needs (cached per thread).

        The full evaluation at a point the line search has just accepted (the same b,
        μ and scale) reuses them and adds only the derivatives.
        """
        key = threading.get_ident()
        hit = self._values_cache.get(key)
        if hit is not None and hit.mu == mu and hit.scale == scale and \
                np.array_equal(hit.b, b):
            return hit
        sp = _Speeds(b)
        fric, parts = self._friction(sp)
        tau = self.tau_own * sp.b_own + self.tau_other * sp.b_other + self.tau_const
        if fric is not None:
            tau = tau + fric
        u: Any = None
        if self.terms.velocity:
            u = self.dq * sp.v_own if self.time_domain else self.dq
        power = _add(_mul(tau, u), tau * tau * self._rho if self._has_rho else None)
        if self._has_p0:
            power = _add(power, np.broadcast_to(self._p0, tau.shape))
        if power is None:
            power = np.zeros_like(tau)
        dt = 2.0 * self.ds / (sp.v0 + sp.v1)
        w = 0.5 / scale * dt if self.time_domain else 0.5 * self.ds / scale
        total = 0.0
        lin = x = h = t = r = val = None
        if self._has_linear:
            lin = power @ self._linear
            total += float((w * (lin[0] + lin[1])).sum())
        if self.n_groups:
            x = power if self._groups_are_joints else power @ self.group_matrix
            h = w[:, None] * self.group_weight  # (M, G), the same at both ends
            t, r = _hinge_slack(h, x, mu)
            val = h * t - mu * np.log(t * r)  # one log: t, r ∈ (0, ∞) stay far from overflow
            total += float(val.sum())
        rows = self._rows(sp, fric)
        out = _Values(np.array(b), mu, scale, sp, fric, parts, tau, u, power, dt, w, lin, x,
                      h, t, r, val, rows, total)
        self._values_cache = {key: out}
        return out

    def _friction(self, sp: _Speeds) -> tuple[Arr, list[Any] | None]:
        """Friction torque at both ends (2, M, dof) or None, and the general laws' parts."""
        if self.friction_slope is not None:
            return self.friction_slope * sp.v_own, None
        if self.friction_general:
            parts = [f(v) for f, v in zip(self.friction, (sp.v0, sp.v1), strict=True)]
            return np.stack([p[0] for p in parts]), parts
        return None, None

    def _rows(self, sp: _Speeds, fric: Arr) -> np.ndarray:
        """The limit rows' values (2, M, R) at the speeds sp with friction torque fric."""
        rows = self.row_a * sp.b0[:, None] + self.row_b * sp.b1[:, None] + self.row_c
        if fric is not None:
            self._add_tau_rows(rows, fric)
        return rows

    def cycle_time(self, v: np.ndarray) -> float:
        """Cycle time of node speeds v (N,) [m/s] on this grid: Σ_k 2Δs_k/(v_k + v_{k+1}) [s]."""
        return float((2.0 * self.ds / (v[:-1] + v[1:])).sum())

    def row_values(self, b: np.ndarray) -> np.ndarray:
        """The limit rows' values (2, M, R) at b alone (as :meth:`values` computes them)."""
        sp = _Speeds(b)
        return self._rows(sp, self._friction(sp)[0])

    def derivatives(self, vals: _Values, duals: np.ndarray | None
                    ) -> tuple[Q, Q, Q, Hinges | None]:
        """The b derivatives at an iterate: (objective, rows, interval times, hinges).

        Args:
            vals: the iterate's values (:meth:`values`).
            duals: hinge duals (z₁, z₂) per end, (2, 2, M, G), or None (central values).

        Returns:
            The scaled energy per interval (hinges in barrier form) as Q (M,), the limit
            rows as Q (M, R) (h01 = 0), the interval times Δt_k as Q (M,), the hinges.
        """
        sp = vals.sp
        iv = sp.add_derivatives()
        m = sp.v0.shape[0]
        # friction: d/db F(√b) = F'/(2v), d²/db² = (F'' − F'/v)/(4v²)
        f1b: Arr = None
        f2b: Arr = None
        if self.friction_slope is not None:
            f1b, f2b = self.friction_slope * sp.half_iv, self.friction_slope * sp.curv_iv
        elif vals.friction_parts is not None:
            f1 = np.stack([p[1] for p in vals.friction_parts])
            f2 = np.stack([p[2] for p in vals.friction_parts])
            # 0 at rest (F' may be infinite there, e.g. Stribeck with an exponent < 1)
            moving = iv > 0
            with np.errstate(invalid="ignore"):
                f1b = np.where(moving, f1 * sp.half_iv, 0.0)
                f2b = np.where(moving, (f2 - f1 * iv) * (0.25 * iv * iv), 0.0)
        tau = Own(vals.tau, _add(self.tau_own, f1b), self.tau_other, f2b, None, None)
        power = self._power_derivatives(sp, tau, vals)
        # Δt_k = 2Δs_k / (v_k + v_{k+1})
        dt = vals.dt
        s = sp.v0 + sp.v1
        gv = -dt / s  # d/dv_i
        hv = 2.0 * dt / (s * s)  # d²/dv_i dv_j
        iv0, iv1 = iv[0, :, 0], iv[1, :, 0]
        time = Q(dt, gv * (0.5 * iv0), gv * (0.5 * iv1), (hv - gv * iv0) * (0.25 * iv0 * iv0),
                 hv * (0.25 * iv0 * iv1), (hv - gv * iv1) * (0.25 * iv1 * iv1))
        if self.time_domain:
            w = time.scale(0.5 / vals.scale)
            w.f = vals.w
        else:
            w = Q(vals.w, 0.0, 0.0, 0.0, 0.0, 0.0)
        obj: Q | None = None
        if vals.lin is not None:
            lin = power.apply(lambda a: a @ self._linear)
            obj = _to_nodes(lin, m) * w if self.time_domain else _to_nodes(lin, m).scale(w.f)
        hinges = None
        if self.n_groups:
            assert vals.x is not None and vals.h is not None and vals.val is not None
            assert vals.t is not None and vals.r is not None
            gm, gw = self.group_matrix, self.group_weight
            x = power if self._groups_are_joints else power.apply(lambda a: a @ gm)
            h_own: Own | None = None
            if self.time_domain:
                # w's derivatives per end: own = b_k at end 0, b_{k+1} at end 1
                def st(a: Any, b: Any) -> np.ndarray:
                    return _ends(a, b) * gw
                h_own = Own(vals.h, st(w.g0, w.g1), st(w.g1, w.g0), st(w.h00, w.h11),
                            st(w.h01, w.h01), st(w.h11, w.h00))
            psi = _hinge_chain(h_own, x, vals.val, vals.t, vals.r, vals.mu,
                               None if duals is None else (duals[:, 0], duals[:, 1]), sp)
            part = _to_nodes(psi.apply(_sum_last), m)
            obj = part if obj is None else obj + part
            hinges = Hinges(vals.t, vals.r, x.o, x.t, None if h_own is None else h_own.o,
                            None if h_own is None else h_own.t)
        if obj is None:
            obj = Q(np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m),
                    np.zeros(m))
        # limit rows
        g0, g1 = self.row_a.copy(), self.row_b.copy()
        h00, h11 = np.zeros_like(vals.rows), np.zeros_like(vals.rows)
        self._add_tau_rows(g0, f1b, 0)
        self._add_tau_rows(g1, f1b, 1)
        self._add_tau_rows(h00, f2b, 0)
        self._add_tau_rows(h11, f2b, 1)
        rows = Q(vals.rows, g0, g1, h00, 0.0, h11)
        return obj, rows, time, hinges

    def _power_derivatives(self, sp: _Speeds, tau: Own, vals: _Values) -> Own:
        """P = τ u + ρ τ² + p0 (:class:`ObjectiveTerms`) with its derivatives, (2, M, dof)."""
        u = vals.u
        u_o: Arr = None
        u_oo: Arr = None
        if self.terms.velocity and self.time_domain:
            u_o, u_oo = self.dq * sp.half_iv, self.dq * sp.curv_iv
        rho2 = 2.0 * self._rho if self._has_rho else None
        t_o, t_t, t_oo = tau.o, tau.t, tau.oo
        assert t_o is not None and t_t is not None  # τ is affine in both nodes
        o = _add(_mul(t_o, u), _mul(u_o, tau.f),
                 None if rho2 is None else tau.f * t_o * rho2)
        t = _add(_mul(t_t, u), None if rho2 is None else tau.f * t_t * rho2)
        oo = _add(_mul(t_oo, u), None if u_o is None else 2.0 * t_o * u_o,
                  _mul(u_oo, tau.f),
                  None if rho2 is None else
                  (t_o * t_o if t_oo is None else t_o * t_o + t_oo * tau.f) * rho2)
        ot = _add(None if u_o is None else t_t * u_o,
                  None if rho2 is None else t_o * t_t * rho2)
        tt = None if rho2 is None else t_t * t_t * rho2
        return Own(vals.power, o, t, oo, ot, tt)

    def _add_tau_rows(self, out: np.ndarray, x: Arr, end: int | None = None) -> None:
        """Add x/tau_max of end 0, end 1 or both (None) to the torque rows of out."""
        if x is None:
            return
        for e in (0, 1) if end is None else (end,):
            xe = x[e] if self._tj_all else x[e][:, self.row_tau_joints]
            out[:, self._row_tau[e]] += xe * self._row_inv_t


@dataclass
class _Values:
    """The values of one iterate (:meth:`Structure.values`), kept for its derivatives.

    Arrays over both ends are (2, M, ·); b is a copy (the cache key).
    """

    b: np.ndarray
    mu: float
    scale: float
    sp: _Speeds
    friction: Arr  # τ_f without its affine constant
    friction_parts: list[Any] | None  # general laws: (τ_f, τ_f', τ_f'') per end
    tau: np.ndarray
    u: Any  # P's velocity factor: q' or q' v (None without mechanical power)
    power: np.ndarray
    dt: np.ndarray  # interval times (M,) [s]
    w: np.ndarray  # quadrature weight of each end, scaled, (M,)
    lin: np.ndarray | None  # Σ_j linear_j P_j, (2, M)
    x: np.ndarray | None  # hinge arguments, (2, M, G)
    h: np.ndarray | None  # hinge weights, (M, G)
    t: np.ndarray | None
    r: np.ndarray | None
    val: np.ndarray | None  # the hinges' barrier values, (2, M, G)
    rows: np.ndarray  # limit rows value/limit, (M, R)
    f: float  # scaled energy, hinges in barrier form, without smoothing


def _hinge_chain(h: Own | None, x: Own, val: np.ndarray, t: np.ndarray, r: np.ndarray,
                 mu: float, duals: tuple[np.ndarray, np.ndarray] | None, sp: _Speeds
                 ) -> Own:
    """ψ = min_t h t − μ log t − μ log(t − x) chained through h(b) and x(b), (2, M, G).

    h is None when the weights are constant (path domain). The curvature uses the duals
    (z₁ of t ≥ 0, z₂ of t ≥ x) when given — the primal-dual Newton matrix, whose good
    behaviour near the kink a primal barrier lacks — else their central values μ/t*,
    μ/(t* − x).

    With duals, the curvature is the primal-dual one of the problem in v = √b carried
    over to b by the chain rule (as the solver has always used it): compared with the
    primal-dual form written in b directly it has the extra diagonal term
    (z₂ − μ/r*) x_i / (2 b_i), which vanishes at the central duals.
    """
    if duals is None:
        s1, s2 = mu / (t * t), mu / (r * r)
        z2 = mu / r
    else:
        s1, s2 = duals[0] / t, duals[1] / r
        z2 = duals[1]
    d = s1 + s2
    px = mu / r  # ∂ψ/∂x; ∂ψ/∂h = t
    pxx = s1 * s2 / d
    xo, xt = x.o, x.t
    if h is None:
        def second(xi: Arr, xj: Arr, xij: Arr) -> Arr:
            return _add(None if xi is None or xj is None else pxx * xi * xj, _mul(xij, z2))

        out = Own(val, _mul(xo, px), _mul(xt, px), second(xo, xo, x.oo),
                  second(xo, xt, x.ot), second(xt, xt, x.tt))
    else:
        phh, phx = -1.0 / d, s2 / d

        def second_h(hi: Arr, hj: Arr, xi: Arr, xj: Arr, hij: Arr, xij: Arr) -> Arr:
            return _add(None if hi is None or hj is None else phh * hi * hj,
                        None if hi is None or xj is None else phx * hi * xj,
                        None if xi is None or hj is None else phx * xi * hj,
                        None if xi is None or xj is None else pxx * xi * xj,
                        _mul(hij, t), _mul(xij, z2))

        out = Own(val, _add(_mul(h.o, t), _mul(xo, px)), _add(_mul(h.t, t), _mul(xt, px)),
                  second_h(h.o, h.o, xo, xo, h.oo, x.oo),
                  second_h(h.o, h.t, xo, xt, h.ot, x.ot),
                  second_h(h.t, h.t, xt, xt, h.tt, x.tt))
    if duals is not None:
        gap = z2 - px
        out.oo = _add(out.oo, _mul(xo, gap * sp.inv_2b_own))
        out.tt = _add(out.tt, _mul(xt, gap * sp.inv_2b_other))
    return out


class _Speeds:
    """b, v = √b at both ends of every interval, stacked (2, M, 1) for the end arrays.

    1/v is set to 0 where v = 0 (fixed rest ends): derivatives with respect to those
    nodes, which are not unknowns, vanish.
    """

    def __init__(self, b: np.ndarray) -> None:
        b = np.maximum(b, 0.0)
        v = np.sqrt(b)
        self.b0, self.b1 = b[:-1], b[1:]
        self.v0, self.v1 = v[:-1], v[1:]
        self.b_own = _ends(self.b0, self.b1)
        self.b_other = self.b_own[::-1]
        self.v_own = _ends(self.v0, self.v1)
        self.iv: np.ndarray | None = None

    def add_derivatives(self) -> np.ndarray:
        """The factors the b derivatives need (once); returns 1/v, (2, M, 1)."""
        if self.iv is not None:
            return self.iv
        with np.errstate(divide="ignore"):
            iv = np.where(self.v_own > 0, 1.0 / self.v_own, 0.0)
        self.iv = iv
        self.half_iv = 0.5 * iv  # d√b/db
        self.curv_iv = -0.25 * iv**3  # d²√b/db²
        self.inv_2b_own = 0.5 * iv * iv  # 1/(2b), 0 at rest
        self.inv_2b_other = self.inv_2b_own[::-1]
        return iv


class _Band:
    """A symmetric pentadiagonal matrix in LAPACK lower band storage."""

    def __init__(self, n: int) -> None:
        self.ab = np.zeros((3, n))

    def add_intervals(self, h00: np.ndarray, h01: np.ndarray, h11: np.ndarray) -> None:
        self.ab[0, :-1] += h00
        self.ab[0, 1:] += h11
        self.ab[1, :-1] += h01


def _grad(n: int, g0: np.ndarray, g1: np.ndarray) -> np.ndarray:
    out = np.zeros(n)
    out[:-1] += g0
    out[1:] += g1
    return out


def _zero_at_rest(q: Q, i0: np.ndarray, i1: np.ndarray) -> None:
    """Derivatives w.r.t. nodes at v = 0 (fixed, not unknowns) set to 0, in place.

    i0, i1: the intervals whose node k (i0) or k+1 (i1) is at rest.
    """
    for name, idx in (("g0", i0), ("h00", i0), ("h01", i0), ("g1", i1), ("h11", i1),
                      ("h01", i1)):
        a = getattr(q, name)
        if idx.size and isinstance(a, np.ndarray) and a.ndim:
            a[idx] = 0.0


class _Eval:
    """Everything of one iterate that the Newton step and the merit function need.

    The unknowns are b = v² (the torques are affine in b, so the energy is nearly
    convex in b); all derivatives are with respect to b.

    Attributes (``values_only`` sets f, row_f, hinge_tr, t_total, e, E, e_hess, c_t):
        f: the scaled objective incl. smoothing.
        obj: its per-interval part as Q (M,) (no smoothing).
        rows: the limit rows as Q (M, R); row_f: their values.
        time: the interval times as Q (M,); t_total: their sum [s].
        e, E, e_hess: equality values, gradients (E, N), Hessian kinds.
        c_t, g_t: the cycle-time row and its gradient (None without a cycle time).
    """

    #: The jerk rows' third-node derivatives, set by the solver when it appends them
    #: (banded_ipm._JerkTail), else None.
    tail: Any = None

    def __init__(self, st: Structure, problem: Problem, b: np.ndarray, mu: float,
                 fscale: float, smoothing: float, t_ref: float | None,
                 duals: np.ndarray | None = None, sense: float = 1.0,
                 values_only: bool = False) -> None:
        vals = st.values(b, mu, fscale)
        v0, v1 = vals.sp.v0, vals.sp.v1
        self.v0, self.v1 = v0, v1
        n = st.n
        self.f = vals.f
        self.row_f = vals.rows
        hinges: Hinges | None = None
        if vals.t is not None and vals.r is not None:
            hinges = Hinges(vals.t, vals.r, None, None, None, None)
        tq = Q(vals.dt, None, None, None, None, None)
        if not values_only:
            obj, rows, tq, hinges = st.derivatives(vals, duals)
            i0, i1 = np.flatnonzero(v0 <= 0), np.flatnonzero(v1 <= 0)
            if i0.size or i1.size:
                for q in (obj, rows, tq):
                    _zero_at_rest(q, i0, i1)
            self.obj = obj
            self.rows = rows
        self._hinges = hinges
        self.hinge_tr = [] if hinges is None else [(hinges.t[0], hinges.r[0]),
                                                   (hinges.t[1], hinges.r[1])]
        ds = st.ds
        # Smoothing w Σ (a_{k+1} − a_k)², scaled: quadratic in b.
        w = smoothing / fscale
        self.smooth = None
        if w > 0 and n >= 3:
            a = (b[1:] - b[:-1]) / (2.0 * ds)
            da = a[1:] - a[:-1]
            self.f += float(w * (da * da).sum())
            self.smooth = (w, da, st.smoothing_coefficients, (0.0, 0.0, 0.0))
        # Equalities: cyclic boundary (linear in b).
        self.t_total = float(tq.f.sum())
        self.time = tq
        ct = problem.cycle_time
        if problem.boundary == "cyclic":
            a0 = (b[1] - b[0]) / (2.0 * ds[0])
            a1 = (b[-1] - b[-2]) / (2.0 * ds[-1])
            self.e = np.array([float(b[0] - b[-1]), float(a0 - a1)])
            self.E, self.e_hess = st.cyclic_rows()
        else:
            self.e = np.zeros(0)
            self.E = np.zeros((0, n))
            self.e_hess = []
        # Cycle time as the barrier row c_T = σ (1 − T/T_max) ≥ 0: σ = 1 for T ≤ T_max
        # (and a fixed T where the energy falls with T), σ = −1 for a fixed T where it
        # rises with T (the row then binds from the other side).
        self.c_t = None
        if ct.value is not None:
            self.c_t = sense * (1.0 - self.t_total / ct.value)
            if not values_only:
                self.g_t = -sense * _grad(n, tq.g0, tq.g1) / ct.value

    def grad_f(self, n: int) -> np.ndarray:
        g = _grad(n, self.obj.g0, self.obj.g1)
        if self.smooth is not None:
            w, da, gs, _ = self.smooth
            for i, gi in enumerate(gs):
                g[i:n - 2 + i] += 2.0 * w * da * gi
        return g

    def hess_f(self, band: _Band) -> None:
        band.add_intervals(self.obj.h00, self.obj.h01, self.obj.h11)
        if self.smooth is not None:
            w, da, gs, hs = self.smooth
            n = band.ab.shape[1]
            for i in range(3):
                band.ab[0, i:n - 2 + i] += 2.0 * w * gs[i] * gs[i]
            band.ab[1, 0:n - 2] += 2.0 * w * gs[0] * gs[1]
            band.ab[1, 1:n - 1] += 2.0 * w * gs[1] * gs[2]
            band.ab[2, 0:n - 2] += 2.0 * w * gs[0] * gs[2]

    def hinge_dual_step(self, zh: np.ndarray, db: np.ndarray, mu: float) -> np.ndarray:
        """Newton steps of the hinge duals (2, 2, M, G) for the step db (N,) of b."""
        hg = self._hinges
        if not zh.size or hg is None:
            return zh
        d_own = _ends(db[:-1], db[1:])
        d_other = d_own[::-1]
        d_x = _add(_mul(hg.x_o, d_own), _mul(hg.x_t, d_other))
        d_h = _add(_mul(hg.h_o, d_own), _mul(hg.h_t, d_other))
        d_x = np.zeros_like(hg.t) if d_x is None else d_x
        z1, z2 = zh[:, 0], zh[:, 1]
        s1, s2 = z1 / hg.t, z2 / hg.r
        d_t = (s2 * d_x - (0.0 if d_h is None else d_h)) / (s1 + s2)
        out = np.empty_like(zh)
        out[:, 0] = mu / hg.t - z1 - s1 * d_t
        out[:, 1] = mu / hg.r - z2 - s2 * (d_t - d_x)
        return out
