"""A time law along a path, represented by b(s) = ṡ² on the path grid.

Between grid points the path acceleration a = s̈ is constant (b is linear in s), the
discretisation of TOPP-RA and of Verscheure et al. (2009): b_{k+1} = b_k + 2 a_k Δs_k.
Under it, the motion inside each interval is known exactly, so times and the sampled
trajectory need no numerical integration of 1/√b, and rest-to-rest ends (b = 0) are
handled without dividing by zero.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from joulepath._validation import check_array
from joulepath.errors import InvalidInput


@dataclass(frozen=True, eq=False)
class Profile:
    """Squared path speed on a grid.

    Attributes:
        s: path grid, strictly increasing, (N,) [m].
        b: ṡ² at the grid points, (N,) [m²/s²], non-negative; no two neighbours both zero.
    """

    s: np.ndarray
    b: np.ndarray

    def __post_init__(self) -> None:
        s = check_array(self.s, "s", (None,))
        b = check_array(self.b, "b", (s.shape[0],))
        if s.shape[0] < 2 or (np.diff(s) <= 0).any():
            raise InvalidInput("s", "at least two strictly increasing values", "otherwise")
        if (b < -1e-12).any():
            k = int(np.argmin(b))
            raise InvalidInput("b", "ṡ² >= 0 everywhere", f"b = {b[k]:.3g} at s = {s[k]:.6g}")
        b = np.maximum(b, 0.0)
        stalls = (b[:-1] <= 0) & (b[1:] <= 0)
        if stalls.any():
            k = int(np.argmax(stalls))
            raise InvalidInput("b", "no interval at standstill (the motion would never end)",
                               f"b = 0 on [{s[k]:.6g}, {s[k + 1]:.6g}]")
        s.setflags(write=False)
        b.setflags(write=False)
        object.__setattr__(self, "s", s)
        object.__setattr__(self, "b", b)

    @property
    def n(self) -> int:
        """Number of grid points N."""
        return int(self.s.shape[0])

    @cached_property
    def ds(self) -> np.ndarray:
        """Interval lengths, (N−1,) [m] (read-only: computed once, the grid is fixed)."""
        ds = np.diff(self.s)
        ds.setflags(write=False)
        return ds

    @property
    def sd(self) -> np.ndarray:
        """Path speed ṡ = √b at the grid points, (N,) [m/s]."""
        return np.sqrt(self.b)

    @property
    def a(self) -> np.ndarray:
        """Path acceleration s̈, constant on each interval, (N−1,) [m/s²]."""
        return np.diff(self.b) / (2.0 * self.ds)

    @property
    def durations(self) -> np.ndarray:
        """Time spent in each interval, Δt_k = 2 Δs_k / (√b_k + √b_{k+1}), (N−1,) [s]."""
        sd = self.sd
        return 2.0 * self.ds / (sd[:-1] + sd[1:])

    @property
    def times(self) -> np.ndarray:
        """Time at each grid point, starting at 0, (N,) [s]."""
        return np.concatenate([[0.0], np.cumsum(self.durations)])

    @property
    def cycle_time(self) -> float:
        """Total duration T = ∫ ds/√b [s]."""
        return float(self.durations.sum())

    def a_nodes(self, side: str = "right") -> np.ndarray:
        """Acceleration at the grid points taken from one side, (N,) [m/s²].

        ``"right"`` uses the interval that starts at the node (the last node uses the
        last interval), ``"left"`` the one that ends there.
        """
        a = self.a
        if side == "right":
            return np.concatenate([a, a[-1:]])
        if side == "left":
            return np.concatenate([a[:1], a])
        raise InvalidInput("side", "'right' or 'left'", repr(side))

    def state_at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact s, ṡ, s̈ at times t under constant acceleration per interval.

        Args:
            t: times in [0, cycle_time], (M,) [s].

        Returns:
            s (M,) [m], ṡ (M,) [m/s], s̈ (M,) [m/s²].
        """
        t = np.asarray(t, dtype=float)
        nodes = self.times
        k = np.clip(np.searchsorted(nodes, t, side="right") - 1, 0, self.n - 2)
        tau = np.clip(t - nodes[k], 0.0, self.durations[k])
        v0 = self.sd[k]
        a = self.a[k]
        s = np.minimum(self.s[k] + v0 * tau + 0.5 * a * tau**2, self.s[k + 1])
        sd = np.maximum(v0 + a * tau, 0.0)
        # At an interval's end the node's own values, not v0 + a τ's round-off: a rest
        # end at t = T has ṡ = 0 exactly, as the start has (its friction then agrees).
        end = tau >= self.durations[k]
        s = np.where(end, self.s[k + 1], s)
        sd = np.where(end, self.sd[k + 1], sd)
        return s, sd, a

    def scaled_to(self, cycle_time: float) -> Profile:
        """The same path-speed shape slowed or sped up uniformly to a cycle time.

        Scaling time by λ = T / T_new scales b by λ² (s(t) → s(λ t)).
        """
        if not np.isfinite(cycle_time) or cycle_time <= 0:
            raise InvalidInput("cycle_time", "a positive number of seconds", repr(cycle_time))
        lam = self.cycle_time / float(cycle_time)
        return Profile(self.s, self.b * lam**2)
