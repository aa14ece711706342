"""Friction-experiment logs: the CSV format, reading, writing and differentiation.

Log format (one file per experiment, or one file with an ``experiment`` column)::

    t,q1,q2,q3,qd1,qd2,qd3,tau1,tau2,tau3,experiment
    0.000000,0.1,-0.3,0.2,0.0,0.0,0.0,0.4,-236.1,-10.2,joint_1_0.100
    0.004032,...

* ``t`` [s], ``q1..qn`` [rad], ``qd1..qdn`` [rad/s], ``tau1..taun`` [N·m]: SI units,
  arm side (joint angles after the gearbox, joint torques), columns in any order;
* ``qd1..qdn`` are optional (all or none): without them the velocity is obtained by
  differentiating q with a Savitzky–Golay filter (which needs uniform sampling);
* ``experiment`` is optional (any label; rows of one label form one experiment, and t
  must increase strictly within it); without it a file is one experiment, labelled by
  the file name;
* other columns are ignored.
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.signal import savgol_filter

from joulepath.errors import InvalidInput

_COL = re.compile(r"^(q|qd|tau)(\d+)$")


@dataclass(frozen=True, eq=False)
class FrictionLog:
    """Measured joint data of friction experiments.

    Attributes:
        t: sample times, (M,) [s] (restarting per experiment is allowed).
        q: joint angles, (M, n) [rad].
        tau: joint torques, (M, n) [N·m].
        qd: joint velocities, (M, n) [rad/s], or ``None`` (then differentiated).
        experiment: experiment label of each row, (M,) str.
        source: where the log came from (file names), for messages.
    """

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    qd: np.ndarray | None = None
    experiment: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=str))
    source: str = "log"

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        m = t.shape[0]
        q = np.asarray(self.q, dtype=float)
        if q.ndim != 2 or q.shape[0] != m:
            raise InvalidInput(f"{self.source}: q", f"an array of shape ({m}, n)",
                               f"shape {q.shape}")
        tau = np.asarray(self.tau, dtype=float)
        if tau.shape != q.shape:
            raise InvalidInput(f"{self.source}: tau", f"shape {q.shape} like q",
                               f"shape {tau.shape}")
        qd = None if self.qd is None else np.asarray(self.qd, dtype=float)
        if qd is not None and qd.shape != q.shape:
            raise InvalidInput(f"{self.source}: qd", f"shape {q.shape} like q",
                               f"shape {qd.shape}")
        exp = np.asarray(self.experiment, dtype=str)
        if exp.shape[0] == 0:
            exp = np.full(m, Path(self.source).stem or "0")
        if exp.shape != (m,):
            raise InvalidInput(f"{self.source}: experiment", f"{m} labels", f"{exp.shape[0]}")
        for name, arr in (("t", t), ("q", q), ("tau", tau), ("qd", qd)):
            if arr is not None and not np.all(np.isfinite(arr)):
                row = int(np.argmax(~np.isfinite(arr).reshape(m, -1).all(axis=1)))
                raise InvalidInput(f"{self.source}: {name}", "finite numbers",
                                   f"NaN or inf in row {row + 1}")
        # Magnitudes no joint has (a unit slip, a corrupt export): the fit would overflow
        # (1e300 N·m: 'overflow encountered in square', then an internal error).
        for name, arr, top, unit in (("t", t, 1e7, "s"), ("q", q, 1e4, "rad or m"),
                                     ("tau", tau, 1e7, "N·m or N"),
                                     ("qd", qd, 1e4, "rad/s or m/s")):
            if arr is not None and np.any(np.abs(arr) > top):
                row = int(np.argmax((np.abs(arr) > top).reshape(m, -1).any(axis=1)))
                raise InvalidInput(f"{self.source}: {name}", f"values within ±{top:g} {unit} "
                                   "(SI units, arm side)",
                                   f"{np.abs(arr).max():.3g} in row {row + 1}")
        for lab in dict.fromkeys(exp.tolist()):
            tt = t[exp == lab]
            if tt.shape[0] < 2 or np.any(np.diff(tt) <= 0):
                bad = int(np.argmax(np.diff(tt) <= 0)) if tt.shape[0] >= 2 else 0
                raise InvalidInput(f"{self.source}: t", "at least two strictly increasing "
                                   f"times per experiment (experiment {lab!r})",
                                   f"t = {tt[bad]:.6g} s followed by "
                                   f"{tt[bad + 1]:.6g} s" if tt.shape[0] >= 2 else
                                   f"{tt.shape[0]} row(s)")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "tau", tau)
        object.__setattr__(self, "qd", qd)
        object.__setattr__(self, "experiment", exp)

    @property
    def dof(self) -> int:
        """Number of joints n."""
        return int(self.q.shape[1])

    @property
    def experiments(self) -> list[str]:
        """Experiment labels in order of first appearance."""
        return list(dict.fromkeys(self.experiment.tolist()))

    def rows(self, label: str) -> np.ndarray:
        """Row indices of one experiment, (K,)."""
        return np.flatnonzero(self.experiment == label)

    def velocities(self, smooth: float = 0.1) -> np.ndarray:
        """Joint velocities, (M, n) [rad/s]: the logged ones, or Savitzky–Golay derivatives.

        Args:
            smooth: filter window [s] for differentiation (cubic, ≥ 5 samples).

        Raises:
            InvalidInput: no ``qd`` and an experiment that is not uniformly sampled or too
                short for the filter.
        """
        if self.qd is not None:
            return self.qd
        out = np.empty_like(self.q)
        for lab in self.experiments:
            idx = self.rows(lab)
            out[idx] = savgol_derivative(self.t[idx], self.q[idx], smooth,
                                         f"{self.source}: experiment {lab!r}")
        return out

    def write_csv(self, path: str | os.PathLike[str], *, include_qd: bool = True) -> None:
        """Write the log in the documented CSV format (with an ``experiment`` column)."""
        n = self.dof
        with_qd = include_qd and self.qd is not None
        header = ["t"] + [f"q{i}" for i in range(1, n + 1)]
        if with_qd:
            header += [f"qd{i}" for i in range(1, n + 1)]
        header += [f"tau{i}" for i in range(1, n + 1)] + ["experiment"]
        with open(path, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            for i in range(self.t.shape[0]):
                row = [f"{self.t[i]:.6f}"] + [f"{x:.10g}" for x in self.q[i]]
                if with_qd:
                    assert self.qd is not None
                    row += [f"{x:.10g}" for x in self.qd[i]]
                row += [f"{x:.8g}" for x in self.tau[i]] + [str(self.experiment[i])]
                w.writerow(row)


def savgol_derivative(t: np.ndarray, q: np.ndarray, window: float, where: str) -> np.ndarray:
    """dq/dt by a cubic Savitzky–Golay filter over ``window`` seconds, (K, n).

    Raises:
        InvalidInput: non-uniform sampling or fewer samples than the filter needs.
    """
    dt = np.diff(t)
    step = float(np.median(dt))
    if np.max(np.abs(dt - step)) > 1e-3 * step:
        raise InvalidInput(f"{where}: t", "uniformly sampled times to differentiate q "
                           "(or give qd1..qdn columns)",
                           f"steps from {dt.min():.6g} to {dt.max():.6g} s")
    w = max(5, int(round(window / step)) | 1)
    if q.shape[0] < w:
        raise InvalidInput(f"{where}", f"at least {w} samples to differentiate q over "
                           f"{window:g} s", f"{q.shape[0]}")
    out: np.ndarray = savgol_filter(q, w, 3, deriv=1, delta=step, axis=0, mode="interp")
    return out


def read_log_csv(paths: str | os.PathLike[str] | Sequence[str | os.PathLike[str]]
                 ) -> FrictionLog:
    """Read one or several log files (see the module docstring for the format).

    Several files are concatenated; each file's experiments keep their labels (prefixed
    with the file name when several files are given and they have an ``experiment``
    column).

    Raises:
        InvalidInput: a missing or empty file, a missing column, an unparsable number
            (the message names the file, line and column), inconsistent joint counts, or
            times that do not increase within an experiment.
    """
    items = [paths] if isinstance(paths, (str, os.PathLike)) else list(paths)
    if not items:
        raise InvalidInput("paths", "at least one log file", "none")
    parts = [_read_one(Path(p), prefix=len(items) > 1) for p in items]
    dof = {p.dof for p in parts}
    if len(dof) != 1:
        raise InvalidInput("paths", "logs with the same number of joints",
                           ", ".join(f"{p.source}: {p.dof}" for p in parts))
    has_qd = {p.qd is not None for p in parts}
    if len(has_qd) != 1:
        raise InvalidInput("paths", "qd columns in all logs or in none", "a mix")
    if len(parts) == 1:
        return parts[0]
    return FrictionLog(
        t=np.concatenate([p.t for p in parts]),
        q=np.vstack([p.q for p in parts]),
        tau=np.vstack([p.tau for p in parts]),
        qd=None if parts[0].qd is None else np.vstack([p.qd for p in parts if p.qd is not None]),
        experiment=np.concatenate([p.experiment for p in parts]),
        source=", ".join(p.source for p in parts),
    )


def _read_one(path: Path, prefix: bool) -> FrictionLog:
    where = str(path)
    if not path.exists():
        raise InvalidInput(where, "an existing log file (CSV)", "no such file")
    from joulepath._textfile import read_text

    text = read_text(path, "friction log", "a CSV text file")
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        header = next(reader)
    except StopIteration:
        raise InvalidInput(where, "a CSV header t,q1..qn,[qd1..qdn,]tau1..taun",
                           "an empty file") from None
    names = [h.strip() for h in header]
    cols: dict[str, int] = {}
    for i, name in enumerate(names):
        if name in cols:
            raise InvalidInput(f"{where}: column '{name}'", "unique column names",
                               "a duplicate")
        cols[name] = i
    if "t" not in cols:
        raise InvalidInput(f"{where}: header", "a column 't' (time in s)",
                           ",".join(names)[:120])
    nums: dict[str, set[int]] = {"q": set(), "qd": set(), "tau": set()}
    for name in names:
        m = _COL.match(name)
        if m:
            nums[m.group(1)].add(int(m.group(2)))
    n = len(nums["q"])
    if n == 0 or nums["q"] != set(range(1, n + 1)):
        raise InvalidInput(f"{where}: header", "joint angle columns q1..qn",
                           f"q columns {sorted(nums['q'])}")
    if nums["tau"] != set(range(1, n + 1)):
        missing = sorted(set(range(1, n + 1)) - nums["tau"])
        raise InvalidInput(f"{where}: header", f"torque columns tau1..tau{n}",
                           f"missing tau{missing[0]}" if missing else
                           f"tau columns {sorted(nums['tau'])}")
    if nums["qd"] and nums["qd"] != set(range(1, n + 1)):
        missing = sorted(set(range(1, n + 1)) - nums["qd"])
        raise InvalidInput(f"{where}: header", f"all velocity columns qd1..qd{n} or none",
                           f"missing qd{missing[0]}" if missing else
                           f"qd columns {sorted(nums['qd'])}")
    with_qd = bool(nums["qd"])
    numeric = ["t"] + [f"q{i}" for i in range(1, n + 1)] + \
        ([f"qd{i}" for i in range(1, n + 1)] if with_qd else []) + \
        [f"tau{i}" for i in range(1, n + 1)]
    idx = [cols[c] for c in numeric]
    exp_col = cols.get("experiment")
    values: list[list[float]] = []
    labels: list[str] = []
    for line, row in enumerate(reader, start=2):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) < len(names):
            raise InvalidInput(f"{where}, line {line}", f"{len(names)} values",
                               f"{len(row)}")
        vals = []
        for c, i in zip(numeric, idx, strict=True):
            cell = row[i].strip()
            try:
                x = float(cell)
            except ValueError:
                raise InvalidInput(f"{where}, line {line}, column '{c}'", "a number",
                                   repr(cell)[:40]) from None
            if not math.isfinite(x):
                raise InvalidInput(f"{where}, line {line}, column '{c}'",
                                   "a finite number", repr(cell)[:40])
            vals.append(x)
        values.append(vals)
        if exp_col is not None:
            lab = row[exp_col].strip()
            labels.append(f"{path.stem}:{lab}" if prefix else lab)
    if not values:
        raise InvalidInput(where, "at least one data row after the header", "none")
    data = np.array(values)
    o = 1 + n
    qd = data[:, o:o + n] if with_qd else None
    tau = data[:, o + n:] if with_qd else data[:, o:]
    exp = np.array(labels) if exp_col is not None else np.full(data.shape[0], path.stem)
    return FrictionLog(t=data[:, 0], q=data[:, 1:o], tau=tau, qd=qd, experiment=exp,
                       source=where)
