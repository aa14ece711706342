"""``joulepath place``: where should the fixture go, and how fast should the robot run it?

Edge code: the Dask cluster, the results table on disk (appended row by row, so a crash
or Ctrl-C loses nothing and ``--resume`` picks up), the progress bar, placement.json,
the heat map and the full ``optimize`` output of the best placement in ``DIR/best/``.

The output folder follows :mod:`joulepath.output`'s rules, checked before the cluster
starts: a new path, an empty folder or a folder joulepath wrote (marker file) is fine; a
non-empty folder joulepath did not write is refused (``--force`` replaces it); a file,
``.``, an ancestor of the working directory or of an input is refused always. A study
folder (marked, with a table) is continued with ``--resume`` and otherwise refused, since
it may hold hours of rows (``--force`` starts it over). A new study's folder is swapped in
atomically with its marker and study record before the first row, so the folder on disk
is always a study ``--resume`` can continue; ``best/`` goes through the same writer as
``optimize``'s folder, the heat map and placement.json through a temporary file and one
rename (placement.json last: it exists only for a finished study).
"""

from __future__ import annotations

import csv
import fcntl
import hashlib
import io
import json
import math
import os
import signal
import threading
import time
import warnings
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from joulepath._json import dumps as json_dumps
from joulepath.errors import InfeasibleProblem, InvalidInput, OutputRefused
from joulepath.extras import require
from joulepath.output import apply_umask, check_output_dir, is_output_folder, write_folder
from joulepath.placement import COLUMNS, VARIABLES, PlacementContext, Pose
from joulepath.placement.executors import DaskExecutor, Executor, SerialExecutor
from joulepath.placement.fixture import (
    fixture_transform,
    frame_record,
    placed_scenario,
    pose_mm_deg,
    urdf_joint_text,
    wobjdata_text,
)
from joulepath.placement.search import SearchOptions, Space, map_size, search, space_of
from joulepath.scenario.schema import Scenario

TABLE = "placements.csv"
RESULT = "placement.json"
HEATMAP = "placement_map.png"
STUDY = "placement_study.json"

#: Dask's statistical profiler samples every worker thread each 10 ms while holding the
#: GIL; on this Python-heavy work (CasADi graph building, Pinocchio calls) it slowed each
#: placement by 30-60 % (bench/bench_placement.py), so LocalCluster workers run without it.
WORKER_CONFIG = {"distributed.worker.profile.enabled": False}

_TEXT = {"key", "stage", "status", "reason_class", "reason", "backend", "certificate_status",
         "certificate_message"}


# ---------------------------------------------------------------------- the table
#: The pose again in mm and degrees (the SI columns dx … pitch are in m and rad).
POSE_COLUMNS: tuple[str, ...] = ("dx_mm", "dy_mm", "dz_mm", "yaw_deg", "roll_deg",
                                 "pitch_deg")

#: The table's columns: a row's values, the pose in mm/deg, then the row's checksum
#: (:func:`row_checksum`, over every cell before it).
TABLE_COLUMNS: tuple[str, ...] = (*COLUMNS, *POSE_COLUMNS, "checksum")

#: The columns of tables written before the mm/deg columns: read, and continued in the
#: same layout, by ``--resume``.
LEGACY_TABLE_COLUMNS: tuple[str, ...] = (*COLUMNS, "checksum")

#: The longest cell a table may hold (a reason or certificate message is a few hundred
#: characters); csv's own limit (128 KiB) raised an internal error on a longer one.
MAX_CELL = 65536


def _cell(v: Any) -> str:
    """A value as csv writes it (str of a number is its repr: floats round-trip)."""
    return "" if v is None else v if isinstance(v, str) else str(v)


def _pose_cells(row: dict[str, Any]) -> list[str]:
    """A row's pose in mm and degrees, the cells of :data:`POSE_COLUMNS`."""
    try:
        pose = Pose.from_dict({k: float(row[k]) for k in VARIABLES})
    except (KeyError, TypeError, ValueError):
        return [""] * len(POSE_COLUMNS)
    return [_cell(v) for v in pose_mm_deg(pose).values()]


def _table_layout(path: Path) -> tuple[str, ...]:
    """The columns of an existing table (its header), :data:`TABLE_COLUMNS` if none."""
    with path.open(newline="", encoding="utf-8", errors="replace") as f:
        header = next(csv.reader([f.readline()]), [])
    return LEGACY_TABLE_COLUMNS if tuple(header) == LEGACY_TABLE_COLUMNS else TABLE_COLUMNS


def row_checksum(cells: Sequence[str]) -> str:
    """SHA-256 (first 16 hex digits) of a row's cells before the checksum column.

    Written beside each row so that ``--resume`` can tell a row joulepath wrote from one
    edited afterwards (an edited energy was trusted and could become the "best").
    """
    h = hashlib.sha256("\x1f".join(cells).encode("utf-8", "surrogatepass"))
    return h.hexdigest()[:16]


def append_row(path: Path, row: dict[str, Any]) -> None:
    """Append one row to the CSV table (header first if the file is new), flushed.

    The row carries its pose in mm and degrees (:data:`POSE_COLUMNS`) and its checksum
    (:func:`row_checksum`); a table begun before the mm/deg columns
    (:data:`LEGACY_TABLE_COLUMNS`) is continued in its own layout. A table that is a symbolic link
    is refused (a resume appended through one into a file outside the study). A last
    line torn by a stopped run (no newline after it: :func:`read_table` drops it, the
    row is computed again) is cut off first, so the new row starts a line of its own
    instead of being glued to the torn one.

    Raises:
        OutputRefused: the table is a symbolic link.
    """
    if path.is_symlink():
        raise OutputRefused("--out", path, "the study's table is a symbolic link; joulepath "
                            "appends only to the study's own file", force_helps=False)
    new = not path.exists() or path.stat().st_size == 0
    if not new:
        with path.open("rb+") as f:
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(0, size - 65536))
            tail = f.read()
            if not tail.endswith(b"\n"):
                cut = tail.rfind(b"\n")
                f.truncate(size - len(tail) + cut + 1 if cut >= 0 else 0)
                new = cut < 0 and size - len(tail) == 0
    layout = TABLE_COLUMNS if new else _table_layout(path)
    cells = [_cell(row.get(k, "")) for k in COLUMNS]
    if layout == TABLE_COLUMNS:
        cells += _pose_cells(row)
    with path.open("a", newline="") as f:
        w = csv.writer(f)
        if new:
            w.writerow(TABLE_COLUMNS)
        w.writerow([*cells, row_checksum(cells)])
        f.flush()
        os.fsync(f.fileno())


def _refuse_line(path: Path, line: int, what: str) -> InvalidInput:
    return InvalidInput(f"{path} line {line}", "a row as joulepath place wrote it",
                        f"{what}; restore the file, delete that line to have the placement "
                        "computed again, or start the study over with --force")


def read_table(path: Path) -> dict[str, dict[str, Any]]:
    """Rows of a table written by :func:`append_row`, by key (a torn last line is dropped).

    Floats round-trip exactly (written with repr), so a resumed search sees the same
    numbers as the run that computed them.

    Raises:
        InvalidInput: a NUL byte, a cell longer than :data:`MAX_CELL`, a cell that does
            not parse, or a row whose checksum does not match (edited after it was
            written), naming the file and line; other columns than :data:`TABLE_COLUMNS`.
    """
    out: dict[str, dict[str, Any]] = {}
    if not path.exists():
        return out
    if not path.is_file():  # a FIFO would block the read forever
        raise InvalidInput(str(path), "the study's table (a regular file)",
                           "a pipe, device or folder")
    text = path.read_text(encoding="utf-8", errors="replace")
    if text and not text.endswith("\n"):
        # The line a stopped run was writing: never trusted (a number cut short still
        # parses), computed again; append_row cuts it off before the next row.
        warnings.warn(f"{path.name}: its last line was torn (a run stopped while writing "
                      "it): that placement is computed again", UserWarning, stacklevel=2)
        text = text[:text.rfind("\n") + 1]
    if not text:
        return out  # created, nothing written yet (a run stopped at its first row)
    if "\0" in text:
        raise _refuse_line(path, text[:text.index("\0")].count("\n") + 1, "a NUL byte")
    limit = csv.field_size_limit()
    try:
        csv.field_size_limit(max(limit, 2 * MAX_CELL))
        with io.StringIO(text, newline="") as f:
            reader = csv.reader(f)
            try:
                header = next(reader, None)
            except csv.Error as e:
                raise _refuse_line(path, reader.line_num, str(e)) from None
            if header is None or tuple(header) not in (TABLE_COLUMNS, LEGACY_TABLE_COLUMNS):
                raise InvalidInput(str(path), "a placements table with columns "
                                   f"{', '.join(TABLE_COLUMNS)}",
                                   "other columns (written by another joulepath version?)")
            while True:
                try:
                    cells = next(reader)
                except StopIteration:
                    break
                except csv.Error as e:
                    why = f"a cell longer than {MAX_CELL} characters" \
                        if "field larger" in str(e) else str(e)
                    raise _refuse_line(path, reader.line_num, why) from None
                line = reader.line_num
                if len(cells) != len(header):
                    raise _refuse_line(path, line, f"{len(cells)} cells, not "
                                       f"{len(header)}")
                if max(map(len, cells)) > MAX_CELL:
                    raise _refuse_line(path, line, f"a cell longer than {MAX_CELL} characters")
                if row_checksum(cells[:-1]) != cells[-1]:
                    raise _refuse_line(path, line, f"the row of '{cells[0][:40]}' does not "
                                       "match the checksum joulepath wrote beside it (edited "
                                       "after it was written?)")
                try:
                    row = _parse_row(cells)
                except ValueError as e:
                    raise _refuse_line(path, line, f"a cell that does not parse ({e})") from None
                out[row["key"]] = row
    finally:
        csv.field_size_limit(limit)
    return out


def _parse_row(cells: Sequence[str]) -> dict[str, Any]:
    """A row's typed values from its cells (:data:`COLUMNS` order).

    Raises:
        ValueError: a number column that does not hold a number.
    """
    row: dict[str, Any] = {}
    for k, v in zip(COLUMNS, cells, strict=False):
        if k in _TEXT:
            row[k] = v
        elif k == "grid":
            row[k] = int(v)
        elif k == "verified":
            row[k] = v == "True"
        else:
            row[k] = float(v) if v != "" else math.nan
    return row


# ---------------------------------------------------------------------- executors
#: How long ``--scheduler`` waits for the scheduler's answer, and then for a worker [s].
#: distributed's own ``timeout`` does not cover a server that accepts the connection and
#: stays silent (it hung for ever), and a scheduler without workers never ran a task.
SCHEDULER_TIMEOUT_S = 20.0


def connect(scheduler: str, timeout: float | None = None) -> Any:
    """A ``distributed.Client`` on the scheduler at ``scheduler``, with a worker, or refuse.

    The connection is made in a thread joined with a deadline: a silent server (it
    accepts and never answers), an HTTP server (its reply read as a frame length asked
    for exabytes), a refused port and a scheduler with no worker all end within
    ``timeout`` seconds (default :data:`SCHEDULER_TIMEOUT_S`) in an
    :class:`~joulepath.errors.InvalidInput` naming the address.
    """
    import threading

    from distributed import Client

    wait = SCHEDULER_TIMEOUT_S if timeout is None else timeout
    expected = "the address of a running Dask scheduler with workers (tcp://host:8786)"
    box: dict[str, Any] = {}

    def run() -> None:
        try:
            box["client"] = Client(scheduler, timeout=f"{wait}s")
        except BaseException as e:  # noqa: BLE001 - reported below, whatever it is
            box["error"] = e

    thread = threading.Thread(target=run, name="joulepath-connect", daemon=True)
    thread.start()
    thread.join(wait + 1.0)
    if thread.is_alive():
        raise InvalidInput("--scheduler", expected, f"{scheduler!r} (no answer from a Dask "
                           f"scheduler within {wait:g} s)")
    if "error" in box:
        e = box["error"]
        why = "not a Dask scheduler" if isinstance(e, MemoryError) else \
            f"{type(e).__name__}: {e}"
        raise InvalidInput("--scheduler", expected, f"{scheduler!r} ({why})") from None
    client = box["client"]
    try:
        client.wait_for_workers(1, timeout=wait)
    except BaseException as e:
        client.close()
        if isinstance(e, (TimeoutError, OSError)):
            raise InvalidInput("--scheduler", expected, f"{scheduler!r} (the scheduler has "
                               f"no worker: none joined within {wait:g} s)") from None
        raise
    return client


@contextmanager
def executor_for(workers: int | None, scheduler: str | None) -> Iterator[Executor]:
    """A Dask executor on a new LocalCluster (one process per worker) or an existing one.

    ``workers = 0`` runs serially in this process (no Dask).
    """
    if workers == 0 and scheduler is None:
        yield SerialExecutor()
        return
    import logging

    dask = require("dask", "a Dask placement study (--workers 0 runs without it)")
    distributed = require("distributed", "a Dask placement study (--workers 0 runs without it)")
    Client, LocalCluster = distributed.Client, distributed.LocalCluster

    if scheduler is not None:
        client = connect(scheduler)
        try:
            yield DaskExecutor(client)
        finally:
            client.close()
        return
    n = workers or os.cpu_count() or 1
    with _workers_in_own_session():
        with _sigint_deferred() as interrupted, dask.config.set(WORKER_CONFIG):
            # Silent below CRITICAL: a worker's failure is a failed row, and workers of a
            # cluster closed by Ctrl-C logged heartbeat errors over the message.
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.CRITICAL)
            try:
                client = Client(cluster)
            except BaseException:
                cluster.close()
                raise
        try:
            if interrupted():
                raise KeyboardInterrupt
            yield DaskExecutor(client)
        finally:
            client.close()
            cluster.close()


@contextmanager
def _sigint_deferred() -> Iterator[Callable[[], bool]]:
    """Ctrl-C noted, not raised, meanwhile (the cluster start); yields "was it pressed?".

    A KeyboardInterrupt inside LocalCluster's start left a half-started cluster that
    Dask's atexit hook failed to close (AssertionError: Status.init); noted here, it is
    raised once the cluster can be closed. Outside the main thread it notes nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return
    hits: list[int] = []
    before = signal.signal(signal.SIGINT, lambda *_: hits.append(1))
    try:
        yield lambda: bool(hits)
    finally:
        signal.signal(signal.SIGINT, before)


#: Worker processes started by :func:`_workers_in_own_session` (kept, so that subprocess
#: never reaps one: multiprocessing waits for its own children).
_SPAWNED: list[Any] = []


@contextmanager
def _workers_in_own_session() -> Iterator[None]:
    """LocalCluster worker processes started meanwhile get a session of their own.

    Ctrl-C in a terminal sends SIGINT to the whole foreground process group: each worker
    process died of it printing a KeyboardInterrupt traceback (during the cluster start,
    also an atexit AssertionError and "Nanny failed to start"), over the clean
    "interrupted; N placements saved" message. In a session of their own the workers do
    not get it; this process catches it and closes the cluster, which ends them.
    multiprocessing's spawn (what Dask's nannies use) is given the same command line,
    file descriptors and signal dispositions, with ``start_new_session``.
    """
    import multiprocessing.util as mp_util
    import subprocess

    original = mp_util.spawnv_passfds

    def spawn(path: str, args: Sequence[str], passfds: Sequence[int]) -> int:
        proc = subprocess.Popen(list(args), executable=path, close_fds=True,
                                pass_fds=tuple(sorted(map(int, passfds))),
                                restore_signals=False, start_new_session=True)
        _SPAWNED.append(proc)
        return proc.pid

    mp_util.spawnv_passfds = spawn  # type: ignore[assignment]
    try:
        yield
    finally:
        mp_util.spawnv_passfds = original


# ---------------------------------------------------------------------- the study
def options_of(sc: Scenario, budget: int | None) -> SearchOptions:
    """Search options from the scenario's placement section (budget overridable)."""
    spec = sc.placement
    assert spec is not None
    return SearchOptions(counts=spec.map.model_dump(), budget=budget or spec.budget,
                         coarse_grid=spec.grid, full_grid=sc.grid, refine=spec.refine,
                         seed=spec.seed)


def _pct(a: float, b: float, base: float) -> float:
    return 100.0 * (a - b) / base


def summarise(rows: dict[str, dict[str, Any]], *, wall_s: float, workers: int,
              energy_model: str, space: Space | None = None) -> dict[str, Any]:
    """placement.json: original, best, the saving and its split, counts.

    The split runs industrial@original → energy-optimal@original → industrial@best →
    energy-optimal@best: ``placement_pct`` is what moving the path saves on the
    baseline, ``timing_pct`` what the energy-optimal time law saves on top (both
    relative to the baseline at the original placement; they add up to ``saving_pct``).

    Raises:
        InfeasibleProblem: no placement (or not the original) is feasible at the full grid.
    """
    orig = rows.get("original")
    refined = sorted((r for r in rows.values() if r["stage"] == "refine"
                      and r["status"] == "feasible"), key=lambda r: (r["energy_J"], r["key"]))
    if orig is None or orig["status"] != "feasible":
        why = "not evaluated" if orig is None else f"{orig['reason_class']}: {orig['reason']}"
        raise InfeasibleProblem(f"the original placement is not feasible at the full grid "
                                f"({why}); nothing to compare with")
    if not refined:
        raise InfeasibleProblem("no placement in the range is feasible at the full grid")
    best = refined[0]
    in_space = space is None or space.contains({k: float(orig[k]) for k in VARIABLES})
    if in_space and best["energy_J"] > orig["energy_J"]:
        # The original is a candidate too, where the ranges allow it: a variable fixed
        # at a value (dz: [0.08, 0.08]) or a range without 0 rules it out (it came back
        # as the best with dz = 0).
        best = orig
    base = float(orig["industrial_energy_J"])

    def entry(r: dict[str, Any]) -> dict[str, Any]:
        return {"key": r["key"], "pose": {k: float(r[k]) for k in VARIABLES},
                "pose_mm_deg": pose_mm_deg(Pose.from_dict({k: float(r[k]) for k in VARIABLES})),
                "grid": r["grid"], "energy_J": r["energy_J"],
                "energies_J": {m: r[f"energy_{m}_J"] for m in ("absolute", "no_regen",
                                                                 "electrical")
                               if math.isfinite(r[f"energy_{m}_J"])},
                "industrial_energy_J": r["industrial_energy_J"],
                "cycle_time_s": r["cycle_time_s"], "T_min_s": r["T_min_s"],
                "verified": bool(r["verified"]),
                "backend": r["backend"],
                "certificate": {"status": r["certificate_status"],
                                "message": r["certificate_message"],
                                "gap_pct": r["certificate_gap_pct"]}}

    statuses = Counter(r["status"] for r in rows.values())
    return {
        "energy_model": energy_model,
        "original": entry(orig),
        "best": entry(best),
        "saving_pct": _pct(base, best["energy_J"], base),
        "saving_split": {
            "placement_pct": _pct(base, best["industrial_energy_J"], base),
            "timing_pct": _pct(best["industrial_energy_J"], best["energy_J"], base),
            "timing_at_original_pct": _pct(base, orig["energy_J"], base),
        },
        "evaluated": len(rows),
        "feasible": statuses.get("feasible", 0),
        "failed": statuses.get("failed", 0),
        "infeasible_by_reason": dict(Counter(r["reason_class"] for r in rows.values()
                                             if r["status"] == "infeasible")),
        "wall_s": wall_s,
        "workers": workers,
    }


def write_best(ctx: PlacementContext, pose: Pose, out: Path, version: str,
               placement: dict[str, Any] | None = None, *, force: bool = False,
               inputs: Sequence[Path] = (), report: bool = True) -> dict[str, Any]:
    """The full ``optimize`` output (summary.json, report.html, exports) of one placement.

    ``placement`` (the study's result and heat map) adds a placement section to the report;
    ``report=False`` leaves out report.html and plots/ (the files ``best_files`` adds and
    summary.json are written either way).
    Written by :func:`joulepath.output.write_outputs` (atomic, marker, refusals).
    """
    from joulepath.joint_path import JointPath
    from joulepath.output import write_outputs
    from joulepath.scenario.load import Built
    from joulepath.scenario.runner import run_scenario
    from joulepath.summary import build_summary

    sc = ctx.scenario
    path = ctx.placed(pose)
    jp = JointPath.from_cartesian(ctx.robot, path, n=sc.grid)
    result = run_scenario(Built(sc, ctx.robot, path, jp, ctx.problem(jp)))
    if placement is not None:
        result.extra["placement"] = placement
    summary = build_summary(result, version)
    frame = fixture_transform(pose, ctx.pivot)
    ends = path.position(np.array([0.0, path.length]))
    summary["placement"] = {
        "pose": pose.as_dict(), "pivot_m": ctx.pivot.tolist(),
        "pose_mm_deg": pose_mm_deg(pose), "pivot_mm": (ctx.pivot * 1e3).tolist(),
        "path_first_point_mm": (ends[0] * 1e3).tolist(),
        "path_last_point_mm": (ends[1] * 1e3).tolist(),
        "fixture_frame": frame_record(frame),
        "files": {"scenario": BEST_SCENARIO, "wobjdata": BEST_WOBJ, "urdf": BEST_URDF,
                  "frame": BEST_FRAME}}
    written = write_outputs(result, out, summary, force=force, command="place",
                            inputs=inputs, report=report,
                            extra_files=best_files(ctx, pose, frame))
    summary = json.loads((written / "summary.json").read_text())
    return summary


#: Files ``best/`` holds besides optimize's output: the placed scenario and the fixture
#: frame (RAPID wobjdata, URDF joint, YAML).
BEST_SCENARIO, BEST_WOBJ, BEST_URDF, BEST_FRAME = ("scenario.yaml", "wobj.mod",
                                                   "fixture.urdf", "fixture_frame.yaml")


def best_files(ctx: PlacementContext, pose: Pose, frame: Any) -> dict[str, str]:
    """The placed scenario and the fixture frame files of ``best/`` (name → text)."""
    import yaml

    moved = placed_scenario(ctx.scenario, frame, Path(ctx.base_dir))
    pose_line = ", ".join(f"{k} {v:.6g}" for k, v in pose_mm_deg(pose).items())
    head = (f"# joulepath place: the best placement ({pose_line}) with the path moved into\n"
            "# the fixture frame; run it with `joulepath optimize scenario.yaml`.\n")
    rec = {"fixture_frame": frame_record(frame), "pose_mm_deg": pose_mm_deg(pose),
           "pivot_mm": [float(v) * 1e3 for v in ctx.pivot]}
    return {BEST_SCENARIO: head + yaml.safe_dump(moved, sort_keys=False, allow_unicode=True),
            BEST_WOBJ: wobjdata_text(frame),
            BEST_URDF: urdf_joint_text(frame),
            BEST_FRAME: "# the fixture frame in the robot base frame (joulepath place)\n"
                        + yaml.safe_dump(rec, sort_keys=False)}


def _is_study(out: Path) -> bool:
    return is_output_folder(out) and (out / TABLE).exists()


def check_out(out: Path, *, resume: bool, force: bool, inputs: Sequence[Path]) -> Path:
    """Validate ``--out`` (and ``best/`` in it) before anything runs; the resolved folder.

    Raises:
        OutputRefused: see the module docstring.
    """
    target = check_output_dir(out, force=force, inputs=inputs, command="place")
    if _is_study(target) and not resume and not force:
        raise OutputRefused("--out", target, f"it holds a placement study ({TABLE}); pass "
                            "--resume to continue it, --force to start it over, or choose a "
                            "new folder", force_helps=False)
    if target.is_dir():
        check_output_dir(target / "best", force=force, option="--out (best/)", inputs=inputs,
                         command="place")
    return target


def _study_record(sc: Scenario, opts: SearchOptions) -> dict[str, Any]:
    return {"scenario": sc.model_dump(mode="json"), "budget": opts.budget}


def _check_study(path: Path, sc: Scenario, opts: SearchOptions) -> None:
    """A resume must continue the study the folder records (same scenario and budget)."""
    study = _study_record(sc, opts)
    before = read_record(path) if path.exists() else {}
    if not _same_scenario(before.get("scenario"), study["scenario"]) \
            or before.get("budget") != opts.budget:
        raise InvalidInput("--resume", "the scenario and budget the study in this folder "
                           f"was started with (budget {before.get('budget')})",
                           "a changed scenario or budget (start a new --out)")


#: Placement keys added after studies were first recorded, with their defaults: a study
#: recorded without them is the same study where they are at the default.
_ADDED_PLACEMENT_KEYS: dict[str, float] = {"tool_radius": 0.0, "link_radius": 0.05}


def _same_scenario(before: Any, now: dict[str, Any]) -> bool:
    """A study record's scenario is this one (keys added since at their defaults aside)."""
    if before == now or not isinstance(before, dict):
        return before == now
    old_spec = before.get("placement")
    new_spec = now.get("placement")
    if not isinstance(old_spec, dict) or not isinstance(new_spec, dict):
        return False
    trimmed = {k: v for k, v in new_spec.items()
               if not (k in _ADDED_PLACEMENT_KEYS and k not in old_spec
                       and v == _ADDED_PLACEMENT_KEYS[k])}
    return before == {**now, "placement": trimmed}


def read_record(path: Path) -> dict[str, Any]:
    """A JSON object joulepath wrote into a study (the study record, placement.json).

    Raises:
        InvalidInput: the file is not UTF-8 JSON, or holds something else than an object
            (a list, a number), naming the file.
    """
    from joulepath._textfile import read_text

    what = "a JSON object written by joulepath place"
    try:
        value = json.loads(read_text(path, str(path), "a JSON file"))
    except (ValueError, RecursionError) as e:
        why = e.msg if isinstance(e, json.JSONDecodeError) else type(e).__name__
        raise InvalidInput(str(path), what, f"a file that is not JSON ({why}); restore it "
                           "or start the study over with --force") from None
    if not isinstance(value, dict):
        raise InvalidInput(str(path), what, f"a JSON {type(value).__name__}; restore it or "
                           "start the study over with --force")
    return value


def _start_study(out: Path, sc: Scenario, opts: SearchOptions, *, force: bool,
                 inputs: Sequence[Path]) -> None:
    """A new study folder: marker and study record, swapped in atomically."""
    text = json_dumps(_study_record(sc, opts), indent=2) + "\n"

    def write(tmp: Path) -> None:
        (tmp / STUDY).write_text(text, encoding="utf-8")

    write_folder(out, write, force=force, command="place", inputs=inputs)


def _write_atomic(path: Path, write: Callable[[Path], Any]) -> Any:
    """``write(tmp)`` beside ``path`` (same suffix), then one rename; no temporary left."""
    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}{path.suffix}")
    try:
        value = write(tmp)
        if tmp.exists():
            apply_umask(tmp)
            os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return value


def _inputs(sc: Scenario, scenario_file: Path) -> list[Path]:
    from joulepath.scenario.load import input_files

    return input_files(sc, scenario_file)


@contextmanager
def study_lock(out: Path) -> Iterator[None]:
    """Hold the study at ``out`` for this process (an exclusive ``flock``), or refuse.

    Two ``place`` runs (or ``--resume`` runs) into the same study both passed the output
    checks while their clusters started and both appended to one table (60 rows, 29
    duplicate keys, 2 lost). The lock is a file ``.<name>.lock`` beside the study (the
    study folder itself is renamed into place); the operating system releases it when
    the process ends, however it ends, and the small file stays.

    Raises:
        OutputRefused: another process holds the study.
    """
    target = Path(os.path.abspath(out))
    target.parent.mkdir(parents=True, exist_ok=True)
    lock = target.parent / f".{target.name}.lock"
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 64).decode("ascii", "replace").strip() or "?"
            raise OutputRefused("--out", target, f"another joulepath place (pid {holder}) is "
                                "writing this study; wait for it, or choose another folder",
                                force_helps=False) from None
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        yield
    finally:
        os.close(fd)  # releases the lock


def run_place(scenario_file: Path, out: Path, *, budget: int | None = None,
              workers: int | None = None, scheduler: str | None = None, resume: bool = False,
              force: bool = False,
              on_row: Callable[[dict[str, Any], int], None] | None = None,
              on_total: Callable[[int], None] | None = None, version: str = "",
              report: bool = True) -> dict[str, Any]:
    """The whole study, holding its lock (:func:`study_lock`); see :func:`_run_place`."""
    with study_lock(out):
        return _run_place(scenario_file, out, budget=budget, workers=workers,
                          scheduler=scheduler, resume=resume, force=force, on_row=on_row,
                          on_total=on_total, version=version, report=report)


def _run_place(scenario_file: Path, out: Path, *, budget: int | None = None,
               workers: int | None = None, scheduler: str | None = None,
               resume: bool = False, force: bool = False,
               on_row: Callable[[dict[str, Any], int], None] | None = None,
               on_total: Callable[[int], None] | None = None, version: str = "",
               report: bool = True) -> dict[str, Any]:
    """The whole study: sweep (appending to the table), summary, heat map, best/ output.

    Args:
        scenario_file: scenario with a ``placement:`` section.
        out: output folder.
        budget: placements for map and search (default the scenario's).
        workers: LocalCluster workers (default one per core; 0: serial, no Dask).
        scheduler: address of an existing Dask scheduler (instead of a LocalCluster).
        resume: continue a study in ``out`` (rows in the table are not recomputed).
        force: replace a non-empty folder joulepath did not write, or start a study in
            ``out`` over (see the module docstring).
        on_row: called with each new row and the number of rows so far.
        on_total: called once with the expected number of rows.
        version: joulepath version for best/summary.json.
        report: write best/report.html and best/plots/ (False: best/ without them, as
            ``optimize --no-report``; placement_map.png is written either way).

    Returns:
        The content of placement.json.
    """
    from joulepath.scenario import load_scenario

    sc = load_scenario(scenario_file)
    if sc.placement is None:
        raise InvalidInput(f"{scenario_file.name}: placement", "a placement section (ranges "
                           "dx, dy, dz, yaw, ... and keep-out boxes)", "none")
    from joulepath.scenario.schema import PLACEMENT_MAX_BUDGET

    if budget is not None and not 1 <= budget <= PLACEMENT_MAX_BUDGET:
        raise InvalidInput("--budget", f"1 to {PLACEMENT_MAX_BUDGET} placements (each "
                           "~0.3-2 s: a working day at most)", str(budget))
    if workers is not None and workers < 0:
        raise InvalidInput("--workers", "0 (serial) or more workers", str(workers))
    inputs = _inputs(sc, scenario_file)
    ctx = PlacementContext(sc, str(scenario_file.parent.resolve()))
    if sc.boundary == "cyclic":
        # What optimize and check refuse, place refuses too (before any output): a
        # cyclic law on an open path, wherever it is placed.
        from joulepath.scenario.load import check_closed

        check_closed(ctx.path)
    out = check_out(out, resume=resume, force=force, inputs=inputs)
    space: Space = space_of(sc.placement)
    opts = options_of(sc, budget)
    n_map = map_size(space, opts)
    if n_map > opts.budget:
        raise InvalidInput("--budget", f"at least the map's {n_map} placements (or fewer "
                           "placement.map points per variable)", str(opts.budget))
    table = out / TABLE
    continuing = resume and _is_study(out)
    done = read_table(table) if continuing else {}
    if continuing:
        _check_study(out / STUDY, sc, opts)
    with executor_for(workers, scheduler) as ex:
        # The folder is made once the cluster is there: a bad address writes nothing.
        if not continuing:
            _start_study(out, sc, opts, force=force, inputs=inputs)
        if on_total is not None:
            on_total(_expected(space, opts))
        t0 = time.perf_counter()
        count = len(done)
        n_workers = ex.workers
        for row in search(ctx, space, opts, ex, done):
            append_row(table, row)
            count += 1
            if on_row is not None:
                on_row(row, count)
    wall = time.perf_counter() - t0
    if continuing and count == len(done) and (out / RESULT).exists() \
            and is_output_folder(out / "best"):
        # A finished study resumed: nothing new, so its result and best/ stand (a
        # damaged placement.json is written again from the table).
        try:
            return read_record(out / RESULT)
        except InvalidInput:
            warnings.warn(f"{out / RESULT} is not the JSON object joulepath wrote: it is "
                          f"written again from {TABLE}", UserWarning, stacklevel=2)
    rows = read_table(table)
    result = summarise(rows, wall_s=wall, workers=n_workers, energy_model=sc.energy_model,
                       space=space)
    result["scenario"] = sc.name
    result["pivot_m"] = ctx.pivot.tolist()
    from joulepath.report.placement_plots import plot_placement_map

    best_row = rows[result["best"]["key"]]
    plot = _write_atomic(out / HEATMAP,
                         lambda tmp: plot_placement_map(list(rows.values()), best_row, tmp))
    plot = None if plot is None else out / HEATMAP
    result["heatmap"] = None if plot is None else HEATMAP
    best_pose = Pose.from_dict(result["best"]["pose"])
    best_summary = write_best(ctx, best_pose, out / "best", version,
                              placement={"result": result,
                                         "heatmap": None if plot is None else str(plot)},
                              force=force, inputs=inputs, report=report)
    eo = best_summary["methods"].get("energy_optimal", {})
    result["best"]["optimize"] = {
        "energy_optimal_J": eo.get("energy_J"), "verified": eo.get("verified"),
        "certificate": best_summary.get("certificate"), "folder": "best/"}
    result["best"]["verified"] = bool(result["best"]["verified"] and eo.get("verified"))
    result["best"]["fixture_frame"] = best_summary["placement"]["fixture_frame"]
    text = json_dumps(result, indent=2, default=float) + "\n"
    _write_atomic(out / RESULT, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    return result


def _expected(space: Space, opts: SearchOptions) -> int:
    """Rows a full study writes (map + search generations + original + refine)."""
    m = 1
    for k in space.names:
        m *= opts.counts.get(k, 1)
    remaining = max(0, opts.budget - m)
    if space.dim >= 2:
        pop = opts.popsize or 4 + int(3 * math.log(space.dim))
        remaining = (remaining // pop) * pop
    return 1 + m + remaining + 1 + opts.refine


def place_command(scenario: Path, out: Path, *, budget: int | None, workers: int | None,
                  scheduler: str | None, resume: bool, json_out: bool, quiet: bool,
                  out_console: Any, err_console: Any, force: bool = False,
                  report: bool = True) -> dict[str, Any]:
    """``joulepath place``: the study with a Rich progress bar and a closing table."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from joulepath import __version__

    # The extra is checked before anything is read or planned (joulepath[place]).
    require("cma", "joulepath place (CMA-ES search)")
    if workers != 0 or scheduler is not None:
        for module in ("dask", "distributed"):
            require(module, "joulepath place on Dask (--workers 0 runs without it)")
    state = {"feasible": 0, "best": math.inf}
    progress = Progress(TextColumn("placements"), BarColumn(), MofNCompleteColumn(),
                        TextColumn("{task.fields[info]}"), TimeElapsedColumn(),
                        console=err_console, disable=quiet, transient=False)
    task = progress.add_task("place", total=None, info="")

    def on_total(n: int) -> None:
        progress.update(task, total=n)

    def on_row(row: dict[str, Any], count: int) -> None:
        if row["status"] == "feasible":
            state["feasible"] += 1
            if row["stage"] != "refine" and row["key"] != "original":
                state["best"] = min(state["best"], float(row["energy_J"]))
        best = "—" if math.isinf(state["best"]) else f"{state['best']:.3f} J"
        progress.update(task, completed=count,
                        info=f"feasible {state['feasible']}  best {best}  ({row['stage']})")

    try:
        with progress:
            result = run_place(scenario, out, budget=budget, workers=workers,
                               scheduler=scheduler, resume=resume, force=force, on_row=on_row,
                               on_total=on_total, version=__version__, report=report)
    except KeyboardInterrupt:
        import typer

        err_console.print(interrupted_message(out), highlight=False)
        raise typer.Exit(130) from None
    if json_out:
        import sys

        sys.stdout.write(json_dumps(result, indent=2, default=float) + "\n")
    elif not quiet:
        o, b, split = result["original"], result["best"], result["saving_split"]
        pose = ", ".join(_pose_text(k, v) for k, v in b["pose"].items() if v != 0.0)
        out_console.print(
            f"{result['scenario']}: {result['evaluated']} placements ({result['feasible']} "
            f"feasible) on {result['workers']} worker(s) in {result['wall_s']:.1f} s\n"
            f"original: industrial {o['industrial_energy_J']:.3f} J, energy-optimal "
            f"{o['energy_J']:.3f} J\n"
            f"best ({pose or 'the original'}): industrial {b['industrial_energy_J']:.3f} J, "
            f"energy-optimal {b['energy_J']:.3f} J, verified {'yes' if b['verified'] else 'no'}\n"
            f"saving {result['saving_pct']:.2f} % = placement {split['placement_pct']:.2f} % "
            f"+ timing {split['timing_pct']:.2f} %\n"
            f"{_frame_text(result)}"
            f"wrote {out}/ ({RESULT}, {TABLE}, {HEATMAP}, best/ with {BEST_SCENARIO}, "
            f"{BEST_WOBJ}, {BEST_URDF}, {BEST_FRAME})", highlight=False)
    return result


def interrupted_message(out: Path) -> str:
    """What Ctrl-C leaves: the placements saved in the study's table, or that none is.

    The table is named only where it exists (Ctrl-C during the cluster start pointed at a
    placements.csv that did not exist).
    """
    table = Path(os.path.abspath(out)) / TABLE
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a torn last row: said on --resume
            n = len(read_table(table)) if table.is_file() and not table.is_symlink() else 0
    except (InvalidInput, OSError):
        n = -1
    if table.is_file() and n != 0:
        saved = "the placements so far are" if n < 0 else \
            f"{n} placement{'s' if n != 1 else ''} saved"
        return f"interrupted; {saved} in {table}, resume with --resume"
    if os.path.lexists(out):
        return (f"interrupted before any placement was saved in {out}; nothing to resume "
                "(run the same command again)")
    return "interrupted before the study started; nothing was written"


def _frame_text(result: dict[str, Any]) -> str:
    """The fixture frame line of the closing text (mm, deg), or nothing."""
    frame = result["best"].get("fixture_frame")
    if not frame:
        return ""
    xyz = ", ".join(f"{v:.1f}" for v in frame["xyz_mm"])
    rpy = ", ".join(f"{v:.2f}" for v in frame["rpy_deg"])
    return f"fixture frame in the base: xyz [{xyz}] mm, rpy [{rpy}] deg\n"


def _pose_text(name: str, value: float) -> str:
    if name in ("yaw", "roll", "pitch"):
        return f"{name} {math.degrees(value):+.1f}°"
    return f"{name} {value * 1e3:+.1f} mm"
