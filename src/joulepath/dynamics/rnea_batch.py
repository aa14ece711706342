"""Pinocchio's RNEA at many points in one call.

The independent checks (:mod:`joulepath.timelaw.verify`, the sampled trajectory of
:mod:`joulepath.trajectory`) evaluate the rigid-body inverse dynamics at thousands of
points per solve. A Python loop over ``pin.rnea`` spends most of its time converting
arguments; Pinocchio's own batch entry point ``rneaInParallel`` runs the same RNEA over
the columns of (nq, N) matrices in C++ (bit-identical results, measured 4× faster at
N = 2500 on the IRB 1600: ``bench/bench_solver.py`` notes).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def rnea_batch(model: pin.Model, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
               ) -> np.ndarray:
    """τ_i = RNEA(q_i, q̇_i, q̈_i) for every row i: (N, nq), (N, nv), (N, nv) -> (N, nv).

    Runs on one thread with a model pool of its own, so concurrent callers share no
    Pinocchio workspace. The inputs are not checked (callers pass arrays of the model's
    sizes).

    Args:
        model: the Pinocchio model.
        q: joint positions, (N, nq) [rad].
        qd: joint velocities, (N, nv) [rad/s].
        qdd: joint accelerations, (N, nv) [rad/s²].

    Returns:
        Rigid-body torques M q̈ + C q̇ + g (no friction), (N, nv) [N·m].
    """
    n = q.shape[0]
    out = np.zeros((n, model.nv))
    if n == 0:
        return out
    pool = pin.ModelPool(model, 1)
    # (N, k) C-ordered arrays are (k, N) column-major matrices: no copies either way.
    tau = out.T
    pin.rneaInParallel(1, pool, np.asfortranarray(np.asarray(q, dtype=float).T),
                       np.asfortranarray(np.asarray(qd, dtype=float).T),
                       np.asfortranarray(np.asarray(qdd, dtype=float).T), tau)
    return out
