"""Independent per-move work on several cores: forked workers, results pickled back.

The program optimiser's moves are independent within a stage (each move's front, each
air move's shape, each move's law at its allotted time). :func:`fork_map` runs such a
function over the moves on ``workers`` processes: the workers are forked from the
caller (they inherit its robots, problems and caches, which need not pickle); only the
results travel back, pickled through a pipe. The work is split in interleaved chunks,
the caller runs the first one itself. Where ``fork`` is not available (Windows) or one
worker is asked for, the map runs in the caller, in order: the results are the same
either way (each item's work depends on that item alone).
"""

from __future__ import annotations

import math
import multiprocessing
import os
import pickle
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TypeVar

from joulepath.errors import MethodFailed

T = TypeVar("T")
R = TypeVar("R")


#: Most processes :func:`default_workers` picks. A stage has a handful of independent
#: moves (a cell program's fronts, air shapes, laws, speeddata), and :func:`fork_map`
#: forks no more workers than there are items.
MAX_DEFAULT_WORKERS = 8


def can_fork() -> bool:
    """Whether this platform forks (POSIX)."""
    return hasattr(os, "fork") and "fork" in multiprocessing.get_all_start_methods()


def default_workers() -> int:
    """The processes ``joulepath program`` uses unless told: the CPUs it may run on.

    The CPUs of this process's affinity mask (``os.sched_getaffinity``; else
    ``os.cpu_count()``), fewer where a cgroup's CPU quota allows fewer (a container),
    at most :data:`MAX_DEFAULT_WORKERS`; 1 where :func:`fork_map` cannot fork, and on
    macOS, where forking a process that has loaded native libraries (the BLAS, CasADi,
    Pinocchio) is not safe (``--workers N`` still asks for it). On this project's 2-core
    machine two workers took the shipped programs from 22.9 to 15.7 s (weld cell) and
    from 35.9 to 28.6 s (pick and place) end to end, the same plans to the bit
    (docs/program_speed.md).
    """
    if not can_fork() or sys.platform == "darwin":
        return 1
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # not on every POSIX system
        cpus = os.cpu_count() or 1
    quota = _cgroup_cpus()
    if quota is not None:
        cpus = min(cpus, quota)
    return max(1, min(cpus, MAX_DEFAULT_WORKERS))


def _cgroup_cpus(root: Path = Path("/sys/fs/cgroup")) -> int | None:
    """The CPUs a cgroup's quota allows (rounded up), or None without a quota.

    cgroup v2 (``cpu.max``: "quota period" or "max period") or v1
    (``cpu/cpu.cfs_quota_us`` and ``cpu.cfs_period_us``, −1 for none).
    """
    try:
        v2 = root / "cpu.max"
        if v2.is_file():
            quota, period = v2.read_text(encoding="ascii").split()[:2]
            if quota == "max":
                return None
            return max(1, math.ceil(int(quota) / int(period)))
        v1 = root / "cpu"
        q = int((v1 / "cpu.cfs_quota_us").read_text(encoding="ascii"))
        per = int((v1 / "cpu.cfs_period_us").read_text(encoding="ascii"))
        return None if q <= 0 or per <= 0 else max(1, math.ceil(q / per))
    except (OSError, ValueError):
        return None


def _read_all(fd: int) -> bytes:
    chunks: list[bytes] = []
    while True:
        block = os.read(fd, 1 << 20)
        if not block:
            return b"".join(chunks)
        chunks.append(block)


def _child(fd: int, fn: Callable[[T], R], chunk: Sequence[T]) -> None:
    """Run ``fn`` over ``chunk``, write ("ok", results) or ("error", message) to ``fd``."""
    code = 0
    try:
        try:
            payload = pickle.dumps(("ok", [fn(x) for x in chunk]))
        except BaseException as e:  # reported to the caller, re-raised there
            message = f"{type(e).__name__}: {e}\n{traceback.format_exc()}"
            try:
                payload = pickle.dumps(("error", message, pickle.dumps(e)))
            except Exception:  # an error that does not pickle: its message only
                payload = pickle.dumps(("error", message, b""))
            code = 1
        view = memoryview(payload)
        while view:
            view = view[os.write(fd, view):]
        os.close(fd)
    finally:
        os._exit(code)  # never return into the caller's code (its atexit, its tests)


def _worker_error(message: str, pickled: bytes) -> BaseException:
    """The worker's own exception where it unpickles, else a MethodFailed saying it."""
    if pickled:
        try:
            err = pickle.loads(pickled)
            if isinstance(err, BaseException):
                return err
        except Exception:  # an exception whose constructor does not unpickle
            pass
    return MethodFailed("fork_map", f"a worker failed: {message}")


def fork_map(fn: Callable[[T], R], items: Sequence[T], workers: int = 1) -> list[R]:
    """``[fn(x) for x in items]``, on up to ``workers`` processes.

    Args:
        fn: the work on one item; its result must pickle.
        items: the items (any objects: they are not pickled).
        workers: processes, the caller's included (1: in the caller).

    Returns:
        The results, in the order of ``items``.

    Raises:
        MethodFailed: a worker failed and its exception does not unpickle (its error
            and traceback in the message); else the worker's own exception.
    """
    items = list(items)
    w = max(1, min(int(workers), len(items)))
    if w == 1 or not can_fork():
        return [fn(x) for x in items]
    chunks = [items[k::w] for k in range(w)]
    children: list[tuple[int, int]] = []
    for chunk in chunks[1:]:
        r, wfd = os.pipe()
        pid = os.fork()
        if pid == 0:  # the worker
            os.close(r)
            _child(wfd, fn, chunk)
        os.close(wfd)
        children.append((pid, r))
    try:
        mine = [fn(x) for x in chunks[0]]
    finally:
        payloads = []
        for pid, r in children:
            payloads.append(_read_all(r))
            os.close(r)
            os.waitpid(pid, 0)
    parts = [mine]
    for data in payloads:
        if not data:
            raise MethodFailed("fork_map", "a worker process died without an answer")
        status, value, *error = pickle.loads(data)
        if status != "ok":
            raise _worker_error(value, error[0] if error else b"")
        parts.append(value)
    out: list[R] = [None] * len(items)  # type: ignore[list-item]
    for k, part in enumerate(parts):
        out[k::w] = part
    return out
