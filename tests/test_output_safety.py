"""Output safety: --out creates, replaces only what joulepath wrote, refuses the rest.

Each test checks what is on disk afterwards (the user's files intact, no temporary
folder or file left, permissions from the umask), not what the code says it did.
"""

from __future__ import annotations

import json
import os
import stat
import textwrap
from collections.abc import Iterator
from pathlib import Path

import pytest
from typer.testing import CliRunner

from joulepath.cli import app
from joulepath.errors import OutputRefused
from joulepath.output import (
    MARKER,
    SIGNATURE,
    check_output_dir,
    write_file,
    write_folder,
)

runner = CliRunner()


def _listing(folder: Path) -> dict[str, bytes]:
    """Every file under folder with its bytes (what the user would lose)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


def _write_a(tmp: Path) -> None:
    (tmp / "a.txt").write_text("new\n")
    (tmp / "sub").mkdir()
    (tmp / "sub" / "b.csv").write_text("1,2\n")


def _no_temporaries(folder: Path) -> None:
    left = [p.name for p in folder.iterdir() if ".tmp" in p.name or ".old-" in p.name]
    assert not left, left


@pytest.fixture()
def umask022() -> Iterator[None]:
    old = os.umask(0o022)
    try:
        yield
    finally:
        os.umask(old)


def test_new_folder_created_with_marker_and_umask_modes(tmp_path: Path, umask022: None) -> None:
    out = write_folder(tmp_path / "deep" / "out", _write_a, command="test")
    assert out == (tmp_path / "deep" / "out").resolve()
    assert (out / "a.txt").read_text() == "new\n"
    marker = json.loads((out / MARKER).read_text())
    assert marker["tool"] == "joulepath" and marker["command"] == "test"
    # mkdtemp makes 0700 and mkstemp 0600; the result must look like plain writes.
    assert stat.S_IMODE(out.stat().st_mode) == 0o755
    assert stat.S_IMODE((out / "sub").stat().st_mode) == 0o755
    assert stat.S_IMODE((out / "a.txt").stat().st_mode) == 0o644
    assert stat.S_IMODE((out / "sub" / "b.csv").stat().st_mode) == 0o644
    _no_temporaries(tmp_path / "deep")


def test_modes_follow_a_strict_umask(tmp_path: Path) -> None:
    old = os.umask(0o077)
    try:
        out = write_folder(tmp_path / "out", _write_a)
    finally:
        os.umask(old)
    assert stat.S_IMODE((out / "a.txt").stat().st_mode) == 0o600
    assert stat.S_IMODE(out.stat().st_mode) == 0o700


def test_own_folder_replaced_atomically(tmp_path: Path) -> None:
    out = write_folder(tmp_path / "out", lambda t: (t / "old.txt").write_text("old"))
    write_folder(out, _write_a)
    assert sorted(_listing(out)) == [MARKER, "a.txt", "sub/b.csv"]  # old.txt gone
    _no_temporaries(tmp_path)


def test_empty_folder_is_used(tmp_path: Path) -> None:
    (tmp_path / "out").mkdir()
    write_folder(tmp_path / "out", _write_a)
    assert (tmp_path / "out" / "a.txt").exists()


def test_foreign_folder_refused_unless_force(tmp_path: Path) -> None:
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "chapter1.tex").write_text("months of work")
    before = _listing(out)
    with pytest.raises(OutputRefused, match=r"non-empty folder joulepath did not write.*--force"):
        write_folder(out, _write_a)
    assert _listing(out) == before
    _no_temporaries(tmp_path)
    write_folder(out, _write_a, force=True)
    assert (out / "a.txt").exists() and not (out / "chapter1.tex").exists()
    _no_temporaries(tmp_path)


def test_a_file_is_never_replaced_by_a_folder(tmp_path: Path) -> None:
    f = tmp_path / "notes.txt"
    f.write_text("keep")
    for force in (False, True):
        with pytest.raises(OutputRefused, match=r"it is a file, and joulepath writes a folder"):
            write_folder(f, _write_a, force=force)
    assert f.read_text() == "keep"
    _no_temporaries(tmp_path)


def test_cwd_and_its_ancestors_refused_even_with_force(tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    work = tmp_path / "a" / "work"
    work.mkdir(parents=True)
    (work / ".git").mkdir()
    (work / ".git" / "HEAD").write_text("ref")
    monkeypatch.chdir(work)
    before = _listing(tmp_path)
    for target, why in ((".", "it is the current directory"), ("..", "holds the current"),
                        (str(tmp_path), "holds the current"), ("/", "holds the current"),
                        ("sub/../.", "it is the current directory")):
        with pytest.raises(OutputRefused, match=why):
            write_folder(target, _write_a, force=True)
    assert _listing(tmp_path) == before
    assert not (work / "sub").exists()


def test_folder_holding_an_input_refused_even_with_force(tmp_path: Path) -> None:
    scen = tmp_path / "cell" / "s.yaml"
    scen.parent.mkdir()
    scen.write_text("x")
    for target in (scen.parent, tmp_path):
        with pytest.raises(OutputRefused, match=r"it holds the input file"):
            write_folder(target, _write_a, force=True, inputs=[scen])
    assert scen.read_text() == "x"


def test_path_under_a_file_refused(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputRefused, match=r"f is a file, not a folder"):
        write_folder(tmp_path / "f" / "out", _write_a)


def test_dotdot_through_a_missing_folder_is_resolved_first(tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch
                                                           ) -> None:
    monkeypatch.chdir(tmp_path)
    out = write_folder("missing/../out", _write_a)
    assert out == (tmp_path / "out").resolve()
    assert (tmp_path / "out" / "a.txt").exists()
    assert not (tmp_path / "missing").exists()


def test_error_while_writing_leaves_the_old_folder_and_no_temporary(tmp_path: Path) -> None:
    out = write_folder(tmp_path / "out", _write_a)
    before = _listing(out)

    def boom(tmp: Path) -> None:
        (tmp / "half.csv").write_text("1,")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        write_folder(out, boom)
    assert _listing(out) == before
    _no_temporaries(tmp_path)


def test_target_changed_during_the_run_is_rechecked(tmp_path: Path) -> None:
    out = tmp_path / "out"

    def meanwhile(tmp: Path) -> None:
        out.mkdir()
        (out / "user.txt").write_text("written while we planned")
        (tmp / "a.txt").write_text("new")

    with pytest.raises(OutputRefused, match="non-empty folder"):
        write_folder(out, meanwhile)
    assert (out / "user.txt").read_text() == "written while we planned"
    _no_temporaries(tmp_path)


def test_single_file_rules(tmp_path: Path, umask022: None) -> None:
    def sign(text: str):  # noqa: ANN202
        return lambda p: p.write_text(f"# {SIGNATURE} test\n{text}")

    f = tmp_path / "friction.yaml"
    write_file(f, sign("one"))
    assert f.read_text().endswith("one") and stat.S_IMODE(f.stat().st_mode) == 0o644
    write_file(f, sign("two"))  # ours: replaced
    assert f.read_text().endswith("two")
    user = tmp_path / "mine.yaml"
    user.write_text("joint_1: hand-tuned\n")
    with pytest.raises(OutputRefused, match=r"a file joulepath did not write.*--force"):
        write_file(user, sign("x"))
    assert user.read_text() == "joint_1: hand-tuned\n"
    write_file(user, sign("x"), force=True)
    assert user.read_text().endswith("x")
    for force in (False, True):
        with pytest.raises(OutputRefused, match=r"it is a folder; give a file name"):
            write_file(tmp_path, sign("x"), force=force)
    with pytest.raises(OutputRefused, match=r"it is the input file"):
        write_file(f, sign("x"), force=True, inputs=[f])

    def boom(p: Path) -> None:
        p.write_text("half")
        raise RuntimeError("no")

    with pytest.raises(RuntimeError):
        write_file(tmp_path / "new.yaml", boom)
    assert not (tmp_path / "new.yaml").exists()
    _no_temporaries(tmp_path)


def test_check_output_dir_needs_no_write(tmp_path: Path) -> None:
    target = check_output_dir(tmp_path / "x" / "y")
    assert target == (tmp_path / "x" / "y").resolve() and not (tmp_path / "x").exists()


# ------------------------------------------------------------------------------ the CLI
SCEN = """
name: t
robot: {builtin: irb1600, simplified: true}
path:
  segments:
    - circle: {center: [0.60, 0.0, 0.13], radius: 0.15, start: [0.75, 0.0, 0.13]}
grid: 40
boundary: cyclic
methods: [industrial]
certificate: {enabled: false}
pareto: {enabled: false}
"""


def _scenario(tmp_path: Path, extra: str = "") -> Path:
    p = tmp_path / "s.yaml"
    p.write_text(textwrap.dedent(SCEN) + extra)
    return p


@pytest.mark.parametrize("command", ["optimize", "pareto", "simulate"])
def test_cli_refuses_before_planning_and_writes_nothing(command: str, tmp_path: Path) -> None:
    scen = _scenario(tmp_path)
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "x.txt").write_text("keep")
    (tmp_path / "file").write_text("keep")
    before = _listing(tmp_path)
    for out, extra, why in (("data", [], "did not write"), ("file", ["--force"], "is a file"),
                            (".", ["--force"], "holds the input file"),
                            ("s.yaml", ["--force"], "is the input file")):
        res = runner.invoke(app, [command, str(scen), "--out", str(tmp_path / out), *extra])
        assert res.exit_code == 2, res.output
        assert why in " ".join(res.output.split()) and "Traceback" not in res.output
        assert "planning" not in res.output
    assert _listing(tmp_path) == before  # simulate wrote no temporary scenario either
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data", "file", "s.yaml"]


def test_cli_rerun_replaces_its_own_output(tmp_path: Path) -> None:
    scen = _scenario(tmp_path)
    out = write_folder(tmp_path / "o", lambda t: (t / "stale.csv").write_text("old run"))
    res = runner.invoke(app, ["optimize", str(scen), "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert (out / MARKER).exists() and (out / "summary.json").exists()
    assert not (out / "stale.csv").exists()
    _no_temporaries(tmp_path)


def test_free_cycle_time_runs_and_prints(tmp_path: Path) -> None:
    """cycle_time: free used to crash the summary table (T is None there)."""
    scen = _scenario(tmp_path, "cycle_time: {kind: free}\n")
    scen.write_text(scen.read_text().replace("methods: [industrial]",
                                             "methods: [industrial, time_optimal]")
                    .replace("grid: 40", "grid: 60"))
    res = runner.invoke(app, ["optimize", str(scen), "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    assert "T = free" in res.output
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["cycle_time_s"] is None
    to = summary["methods"]["time_optimal"]
    assert to["verified"] and to["cycle_time_s"] < summary["methods"]["industrial"]["cycle_time_s"]


def test_identify_friction_file_rules(tmp_path: Path) -> None:
    from joulepath.identification import design_experiments, simulate_experiments
    from joulepath.robots import irb1600

    robot = irb1600(simplified=True)
    plan = design_experiments(robot, [0], [0.2, 0.4, 0.8], pose=[0.0, 0.9, 0.3], travel=0.8)
    simulate_experiments(plan, robot, include_qd=False).write_csv(tmp_path / "log.csv")
    log = str(tmp_path / "log.csv")
    out, png = tmp_path / "f.yaml", tmp_path / "map.png"
    for _ in range(2):  # the second run replaces the files the first wrote
        res = runner.invoke(app, ["identify-friction", log, "--out", str(out), "--plot", str(png)])
        assert res.exit_code == 0, res.output
    assert out.read_text().startswith(f"# {SIGNATURE}")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and SIGNATURE.encode() in png.read_bytes()
    user = tmp_path / "hand.yaml"
    user.write_text("joint_1: {type: coulomb_viscous, fc: 1, fv: 1}\n")
    res = runner.invoke(app, ["identify-friction", log, "--out", str(user)])
    assert res.exit_code == 2 and "did not write" in " ".join(res.output.split())
    assert user.read_text().startswith("joint_1")
    res = runner.invoke(app, ["identify-friction", log, "--out", str(user), "--force"])
    assert res.exit_code == 0 and user.read_text().startswith(f"# {SIGNATURE}")
    _no_temporaries(tmp_path)


def test_demo_checks_both_folders_before_planning(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("keep")
    res = runner.invoke(app, ["demo", "--out", str(tmp_path / "f")])
    assert res.exit_code == 2 and "f is a file, not a folder" in " ".join(res.output.split())
    demo = tmp_path / "d"
    (demo / "irb1600_circle_6dof").mkdir(parents=True)
    (demo / "irb1600_circle_6dof" / "notes.md").write_text("mine")
    res = runner.invoke(app, ["demo", "--out", str(demo)])
    assert res.exit_code == 2 and "did not write" in " ".join(res.output.split())
    # The 3-DOF folder, first in line, was not written either.
    assert sorted(p.name for p in demo.iterdir()) == ["irb1600_circle_6dof"]
    assert (tmp_path / "f").read_text() == "keep"


@pytest.mark.parametrize("pointee", ["foreign", "joulepath"])
def test_force_through_a_symlink_replaces_the_link_never_its_target(
        tmp_path: Path, pointee: str) -> None:
    """--out a link: refused without --force (naming the link); with it the link is
    replaced by the new folder and the folder it pointed to is left as it was."""
    real = tmp_path / "elsewhere"
    if pointee == "joulepath":
        write_folder(real, lambda t: (t / "old.txt").write_text("old"))
    else:
        real.mkdir()
        (real / "thesis.tex").write_text("months of work")
    before = _listing(real)
    link = tmp_path / "out"
    link.symlink_to(real, target_is_directory=True)
    with pytest.raises(OutputRefused, match="symbolic link"):
        write_folder(link, _write_a)
    assert link.is_symlink() and _listing(real) == before
    write_folder(link, _write_a, force=True)
    assert not link.is_symlink() and (link / "a.txt").exists()
    assert _listing(real) == before  # the pointee untouched
    _no_temporaries(tmp_path)
    # a single file through a link: the same rule
    target = tmp_path / "real.yaml"
    target.write_text("mine\n")
    flink = tmp_path / "f.yaml"
    flink.symlink_to(target)
    with pytest.raises(OutputRefused, match="symbolic link"):
        write_file(flink, lambda p: p.write_text(f"# {SIGNATURE}\n"))
    write_file(flink, lambda p: p.write_text(f"# {SIGNATURE}\n"), force=True)
    assert not flink.is_symlink() and target.read_text() == "mine\n"


def test_optimize_does_not_replace_a_placement_study(tmp_path: Path) -> None:
    """A place study (its marker says so) is replaced by place only, or with --force."""
    study = write_folder(tmp_path / "study", lambda t: (t / "placements.csv").write_text(
        "key\n"), command="place")
    before = _listing(study)
    with pytest.raises(OutputRefused, match="placement study"):
        check_output_dir(study, command="optimize")
    assert _listing(study) == before
    check_output_dir(study, command="place")  # its own command may
    check_output_dir(study, command="optimize", force=True)  # and --force


def test_plot_and_out_the_same_file_is_said_as_such(tmp_path: Path) -> None:
    log = Path(__file__).resolve().parents[1] / "examples" / "friction_log" / "friction_log.csv"
    same = tmp_path / "f.yaml"
    res = runner.invoke(app, ["identify-friction", str(log), "--out", str(same), "--plot",
                              str(same)])
    assert res.exit_code == 2, res.output
    text = " ".join(res.output.split())
    assert "it is also --out" in text and "input file" not in text
    assert not same.exists()


def test_an_output_where_nothing_can_be_created_names_the_place(tmp_path: Path) -> None:
    """--out /proc/x: the message names /proc, not a temporary folder's name."""
    if not Path("/proc/self").exists():
        pytest.skip("no /proc on this system")
    with pytest.raises(OutputRefused, match=r"no folder can be created in /proc") as e:
        write_folder("/proc/joulepath_test_x", _write_a)
    assert ".tmp" not in str(e.value)


def test_a_killed_runs_temporaries_are_cleaned_by_the_next(tmp_path: Path) -> None:
    """A run killed mid-write leaves .out.tmp-*; the next run into out removes it once it
    is old (a run writing right now keeps its own), and nothing else."""
    import time

    stale = tmp_path / ".out.tmp-abcd1234"
    fresh = tmp_path / ".out.tmp-efgh5678"
    other = tmp_path / ".other.tmp-abcd1234"  # another output's: not ours to judge here
    mine = tmp_path / "notes.tmp-abcd1234"
    for p in (stale, fresh, other, mine):
        p.mkdir()
        (p / "x").write_text("x")
    old = time.time() - 3600
    for p in (stale, other, mine):
        os.utime(p, (old, old))
    write_folder(tmp_path / "out", _write_a)
    assert not stale.exists()
    assert fresh.exists() and other.exists() and mine.exists()
