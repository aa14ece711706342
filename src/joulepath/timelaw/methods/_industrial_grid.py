"""Grid helpers of the industrial planner: pure functions over the path grid.

Distance windows (each value held over its own distance, not a node count), the path's
interior derivatives free of the interpolant's round-off on very short intervals, and
the jerk-limited ramp from rest as the controller samples it (issue 17). Private to
:mod:`joulepath.timelaw.methods._industrial_planner`.
"""

from __future__ import annotations

import math

import numpy as np

from joulepath.joint_path import JointPath

__all__ = ["inside", "path_jerk_at", "ramp_from_rest", "spread_min"]


def inside(path: JointPath, frac: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """q', q'' of the path's interpolant inside every interval, free of its round-off.

    The quintic Hermite form divides node values by Δs²: on an interval so short that
    its round-off (≈ eps |q| / Δs²) is not small against q'', q' and q'' are taken
    linear between their exact node values instead (the interpolant deviates from that
    by O(Δs q''') there).

    Args:
        path: the joint path.
        frac: fractions of the interval, (M,).

    Returns:
        q', q'', each (N − 1, M, dof).
    """
    dq, ddq = path.inside(frac)
    ds = np.diff(path.s)
    noise = 1e3 * np.finfo(float).eps * (1.0 + float(np.abs(path.q).max())) / ds**2
    tiny = noise > 1e-6 * (1.0 + float(np.abs(path.ddq).max()))
    if tiny.any():
        w = np.asarray(frac, dtype=float)[None, :, None]
        for arr, node in ((dq, path.dq), (ddq, path.ddq)):
            lin = node[:-1, None, :] * (1.0 - w) + node[1:, None, :] * w
            arr[tiny] = lin[tiny]
    return dq, ddq


def spread_min(pos: np.ndarray, x: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """Each value spread over its own distance: min x_k over every k that reaches i.

    Point k reaches every point within ``radius[k]`` of it, and one more each side (a
    distance, not a node count: a 0.03 mm interval at a blend's end must not widen it
    over a whole seam, as a fixed number of neighbours would). Used where a
    value's reach depends on the value itself: a speed cap v² holds the S-curve law
    below it over the distance the law covers in its averaging window, τ v, not τ times
    the path's top speed.

    Args:
        pos: increasing positions, (M,) [m].
        x: values at them, (M,).
        radius: each value's reach, (M,) [m], ≥ 0.

    Returns:
        (M,): min(x_i, min x_k over k with i in [lo_k, hi_k]), lo_k, hi_k the first and
        last index within radius[k] of pos[k], widened by one.
    """
    m = x.shape[0]
    lo = np.maximum(np.searchsorted(pos, pos - radius, side="left") - 1, 0)
    hi = np.minimum(np.searchsorted(pos, pos + radius, side="right"), m - 1)
    lo = np.minimum(lo, np.arange(m))
    hi = np.maximum(hi, np.arange(m))
    level = np.floor(np.log2(hi - lo + 1)).astype(int)
    top = int(level.max()) if m else 0
    # tables[l][i]: the least value applied to all of i … i + 2^l − 1 (a sparse table
    # written from the top: every range is two blocks of its level, then pushed down)
    tables = [np.full(m, np.inf) for _ in range(top + 1)]
    for lev in range(top + 1):
        sel = level == lev
        if sel.any():
            np.minimum.at(tables[lev], lo[sel], x[sel])
            np.minimum.at(tables[lev], hi[sel] - (1 << lev) + 1, x[sel])
    for lev in range(top, 0, -1):
        w = 1 << (lev - 1)
        t = tables[lev][: m - (1 << lev) + 1]
        below = tables[lev - 1]
        below[: t.shape[0]] = np.minimum(below[: t.shape[0]], t)
        below[w: w + t.shape[0]] = np.minimum(below[w: w + t.shape[0]], t)
    return np.minimum(np.asarray(x, dtype=float), tables[0])


def path_jerk_at(jerk_lim: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """The path jerk min_j J_j / |q'_j| the joint jerk limits allow through q' s⃛, (K,).

    Args:
        jerk_lim: joint jerk limits (dof,) [rad/s³].
        speed: |q'| at K places, (K, dof) [rad/m]; a joint with |q'| ≤ 1e-12 there
            does not limit it.

    Returns:
        [m/s³] per place, inf where no joint moves.
    """
    with np.errstate(divide="ignore"):
        per = np.where(speed > 1e-12, jerk_lim / np.maximum(speed, 1e-300), math.inf)
    return np.asarray(per.min(axis=1))


def ramp_from_rest(ds: np.ndarray, target: float, acc: np.ndarray, jerk: np.ndarray,
                    dt_c: float, hold: float = 0.0) -> np.ndarray:
    """Jerk-limited ramp from rest on the grid, as the controller samples it.

    With constant path acceleration a_k per interval the sampled acceleration jumps by
    a_k − a_{k−1} at node k, and a sample window (t, t + Δt_c] holding nodes j … k sees
    a change a_k − a_{j−1}. So the path jerk J holds for every window when
    |a_k − a_{j−1}| ≤ J Δt_c for every node j less than Δt_c before node k (the robot
    is at rest, a = 0, before the start). Node by node, a_k is the largest value within
    those bounds and the acceleration cap from which the ramp can still bring a back to
    zero near the top speed ṡ without passing the target: b_k + 2 (Δs + Δs_max) a +
    Δs_max a² / δ ≤ b_target, with the decrease δ = J Δt_c / ⌈Δt_c ṡ / Δs_max⌉ per
    node on the coarsest intervals (one coarsest step to spare; about ṡ a² / J on a
    fine grid). Where intervals
    last longer than a sample (slow motion on a coarse grid, every rest end) the
    acceleration rises by at most J Δt_c per node, more slowly than in the continuous
    s-curve of the same J; on a grid with intervals much shorter than a sample the ramp
    is that s-curve.

    Args:
        ds: interval lengths from the rest end on, (M,) [m].
        target: b to reach [m²/s²].
        acc: largest path acceleration per interval, (M,) [m/s²].
        jerk: path jerk J at each node from the rest end on, (M + 1,) [m/s³].
        dt_c: controller sample time [s].
        hold: time from rest during which a keeps its first value (no jump) [s]: at the
            end of a motion the last sample window is the remainder of the cycle time
            over Δt_c, as short as it comes, and a jump inside it would count over that.

    Returns:
        b at the nodes from the rest end, (M + 1,) [m²/s²], ``inf`` after the node where
        the ramp reaches the target (no constraint there).
    """
    m = ds.shape[0]
    out = np.full(m + 1, np.inf)
    out[0] = 0.0
    b, t = 0.0, 0.0
    top = math.sqrt(target)
    steps = np.asarray(jerk, dtype=float) * dt_c
    step = float(steps.min())
    h_max = float(ds.max()) if m else 0.0
    # ramp-down at the top speed: a falls by δ = J Δt_c / ⌈Δt_c ṡ / Δs⌉ per node (the
    # jumps a window can hold), b gains Δs a² / δ on the coarsest intervals
    quad = h_max * max(math.ceil(dt_c * top / h_max), 1) / step if m else 0.0
    # Python floats (the same IEEE arithmetic as NumPy's scalars, a few times faster
    # per node: the planner runs this recurrence thousands of times per program)
    h_l = np.asarray(ds, dtype=float).tolist()
    acc_l = np.asarray(acc, dtype=float).tolist()
    steps_l = steps.tolist()
    sqrt = math.sqrt
    # (node time t_j, a_{j−1}) of the nodes less than Δt_c before the current one:
    # times[first:], prev[first:]
    times: list[float] = []
    prev: list[float] = []
    first = 0
    got: list[float] = []
    a_prev = 0.0
    for k in range(m):
        h = h_l[k]
        times.append(t)
        prev.append(a_prev)
        # the current node always stays: at a near-zero target the node times grow so
        # large (1e14 s) that t - dt_c == t in floating point and it would be dropped
        while len(times) - first > 1 and times[first] <= t - dt_c:
            first += 1
        before = prev[first:]
        a_hi = min(before) + steps_l[k]
        a_lo = max(before) - steps_l[k]
        # b gain of this step, 2 h a, and of bringing a back to 0 near the top speed,
        # quad a², plus one coarsest step 2 h_max a for the rounding.
        gap = target - b
        lin = 2.0 * (h + h_max)
        a_brake = 2.0 * gap / (lin + sqrt(lin * lin + 4.0 * quad * gap))
        a = max(min(acc_l[k], a_brake, a_hi), a_lo, 0.0)
        if k > 0 and t < hold:
            a = a_prev
        b_next = min(b + 2.0 * h * a, target)
        if b_next >= target * (1 - 1e-12):
            got.append(target)
            break
        got.append(b_next)
        a_prev = (b_next - b) / (2.0 * h)
        t += 2.0 * h / (sqrt(b) + sqrt(b_next))
        b = b_next
    out[1:1 + len(got)] = got
    return out
