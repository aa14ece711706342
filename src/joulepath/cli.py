"""The ``joulepath`` command line: demo, optimize, pareto, check, robots, schema, methods.

The Typer commands and their exit codes only (a little over 500 lines: one command per
function, their options spelled out for ``--help``); what they print is
:mod:`joulepath.commands.console`, the longer commands' work is in :mod:`joulepath.commands`
and the library.
"""

from __future__ import annotations

import sys
import time
import traceback
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer
from rich.markup import escape
from rich.table import Table
from typer.core import TyperGroup

from joulepath import __version__
from joulepath._json import dumps as json_dumps
from joulepath.commands.console import (
    COARSE_HINT,
    State,
    err_console,
    out_console,
    print_summary,
    report_problems,
)
from joulepath.errors import InfeasibleProblem, JoulepathError, MethodFailed
from joulepath.scenario.load import input_files

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT, EXIT_INFEASIBLE = 0, 1, 2, 3

#: Options of the whole program (``main``), accepted before or after the command.
GLOBAL_FLAGS = ("--quiet", "-q", "--debug", "--no-debug")


class _Group(TyperGroup):
    """The command group, with the global flags moved in front of the command.

    ``joulepath optimize X --quiet`` and ``joulepath --quiet optimize X`` mean the same;
    click alone would refuse the first (the command has no such option). Everything after
    a ``--`` is left alone.
    """

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:
        end = args.index("--") if "--" in args else len(args)
        flags = [a for a in args[:end] if a in GLOBAL_FLAGS]
        rest = [a for a in args[:end] if a not in GLOBAL_FLAGS]
        return super().parse_args(ctx, [*flags, *rest, *args[end:]])


app = typer.Typer(cls=_Group, add_completion=False, no_args_is_help=True,
                  pretty_exceptions_enable=False, rich_markup_mode="rich",
                  help="Energy-optimal time laws along fixed robot paths.")

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"




def _fail(code: int, message: str) -> NoReturn:
    err_console.print(f"[bold red]error:[/] {escape(message)}", highlight=False)
    raise typer.Exit(code)


@contextmanager
def _errors() -> Iterator[None]:
    """Map exceptions to exit codes: 2 bad input, 3 infeasible, 1 internal."""
    try:
        yield
    except typer.Exit:
        raise
    except InfeasibleProblem as e:
        _fail(EXIT_INFEASIBLE, str(e))
    except MethodFailed as e:  # not the input's fault, not proven infeasible
        _fail(EXIT_INTERNAL, str(e))
    except JoulepathError as e:
        _fail(EXIT_INPUT, str(e))
    except FileNotFoundError as e:
        _fail(EXIT_INPUT, f"file not found: {e.filename}")
    except UnicodeDecodeError as e:  # a reader that missed joulepath._textfile
        _fail(EXIT_INPUT, f"a file is not UTF-8 text ({e.reason} at byte {e.start})")
    except OSError as e:
        if e.filename is None:
            _internal(e)
        _fail(EXIT_INPUT, f"{e.filename}: {e.strerror or e}")
    except Exception as e:  # noqa: BLE001 - anything else is our bug, said as such
        _internal(e)


def _internal(e: BaseException) -> NoReturn:
    if State.debug:
        traceback.print_exception(e)
    _fail(EXIT_INTERNAL, f"internal error ({type(e).__name__}: {e}); rerun with --debug "
          "(anywhere on the command line) and report it")


@contextmanager
def _progress(title: str) -> Iterator[Callable[[str], None]]:
    if State.quiet:
        yield lambda _: None
        return
    t0 = time.perf_counter()
    with err_console.status(title) as status:
        def update(step: str) -> None:
            status.update(f"{title}: {step} ({time.perf_counter() - t0:.0f} s)")
        yield update


@app.callback()
def main(
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="print nothing but errors")] = False,
    debug: Annotated[bool, typer.Option(help="print tracebacks of internal errors")] = False,
) -> None:
    """joulepath: the time law along a fixed path that uses the least energy."""
    State.quiet = quiet
    State.debug = debug
    if not debug:
        # Model warnings (an estimate flagged, a limit missing) are for the user: one
        # line each, not a source location.
        def show(message: Warning | str, category: type[Warning], *_: Any, **__: Any) -> None:
            if not State.quiet:
                err_console.print(f"[yellow]warning:[/] {escape(str(message))}", highlight=False)

        warnings.showwarning = show


def _seconds(x: float | None) -> str:
    return "free" if x is None else f"{x:.3f} s"


def run_file(scenario: Path, out: Path | None, *, json_out: bool = False,
             pareto: bool | None = None, report: bool = True, force: bool = False,
             simulation: bool | None = None, command: str = "optimize",
             overrides: list[str] | None = None) -> dict[str, Any]:
    """Load, plan and write one scenario; returns the summary.

    The output folder is checked before anything is planned (see
    :mod:`joulepath.output`): a refused ``out`` costs no planning time.
    """
    from joulepath.output import check_output_dir, write_outputs
    from joulepath.scenario import build, load_scenario, run_scenario
    from joulepath.summary import build_summary

    sc = load_scenario(scenario, overrides or ())
    if pareto is not None:
        sc = sc.model_copy(update={"pareto": sc.pareto.model_copy(update={"enabled": pareto})})
    if simulation is not None:
        sc = sc.model_copy(update={"simulation": sc.simulation.model_copy(
            update={"enabled": simulation})})
    inputs = input_files(sc, scenario)
    if out is not None:
        out = check_output_dir(out, force=force, inputs=inputs, command=command)
    with _progress(f"planning {sc.name}") as progress:
        progress("joint path")
        built = build(sc, scenario.parent)
        result = run_scenario(built, progress)
        # Exit 3 writes nothing: decided before the output folder is touched. It is for
        # a problem no method can solve; where some can (a fixed T the constant-speed
        # baseline cannot reach, but the time-optimal law can), their results are
        # written and the infeasible ones are reported like any failed method.
        infeasible = [f"{k}: {run.solution.reason}" for k, run in result.methods.items()
                      if run.solution.status.value == "infeasible"]
        if infeasible and not any(run.solution.ok for run in result.methods.values()):
            raise InfeasibleProblem("; ".join(infeasible))
        summary = build_summary(result, __version__)
        if out is not None:
            progress("writing outputs")
            exports: dict[str, str] = {}
            out = write_outputs(result, out, summary, report=report, force=force,
                                command=command, inputs=inputs, exports=exports)
            summary = {**summary, "exports": exports}  # what summary.json holds
    if json_out:
        sys.stdout.write(json_dumps(summary, indent=2) + "\n")
    else:
        print_summary(summary, f"{sc.name} — {summary['energy_model']} energy, "
                       f"T = {_seconds(summary['cycle_time_s'])}, boundary {summary['boundary']}")
        if out is not None and not State.quiet:
            out_console.print(f"wrote {out}/ (summary.json, trajectories/"
                              + (", report.html)" if report else ")"), highlight=False)
    report_problems(summary)
    return summary


ScenarioArg = Annotated[Path, typer.Argument(help="scenario YAML file", show_default=False)]
OutOpt = Annotated[Path, typer.Option("--out", "-o", help="output folder (a new path, or one "
                                      "joulepath wrote before: it is replaced)")]
ForceOpt = Annotated[bool, typer.Option("--force", help="also replace a non-empty folder (or a "
                                        "file) joulepath did not write; never a file where a "
                                        "folder goes, '.', or a folder holding the inputs")]
JsonOpt = Annotated[bool, typer.Option("--json", help="print the summary as JSON on stdout")]
ReportOpt = Annotated[bool, typer.Option("--report/--no-report", help="write report.html and "
                                         "plots/ (--no-report: summary.json and trajectories/ "
                                         "only, e.g. for batch runs: the plots are most of "
                                         "the writing time)")]


SetOpt = Annotated[list[str] | None, typer.Option(
    "--set", help="override a scenario field for this run: KEY=VALUE, dotted key and YAML "
    "value (--set grid=600 --set industrial.speed='0.2 m/s'); repeatable")]
CycleOpt = Annotated[str | None, typer.Option(
    "--cycle-time", help="compare at this fixed cycle time instead of the file's (5s, "
    "'9.4 s'); the same as --set cycle_time='{kind: fixed, value: ...}'")]


def _overrides(sets: list[str] | None, cycle_time: str | None) -> list[str]:
    items = list(sets or [])
    if cycle_time is not None:
        items.append(f"cycle_time={{kind: fixed, value: {json_dumps(cycle_time)}}}")
    return items


@app.command()
def optimize(scenario: ScenarioArg, out: OutOpt = Path("out"), json_: JsonOpt = False,
             force: ForceOpt = False, set_: SetOpt = None, cycle_time: CycleOpt = None,
             report: ReportOpt = True) -> None:
    """Plan every method of a scenario at equal cycle time and write the output folder.

    Reads SCENARIO (YAML; `joulepath schema` lists its fields, --set/--cycle-time
    override them for this run). Prints the comparison table (energy, saving against
    the industrial baseline, certificate).
    Writes --out (a new folder or one joulepath wrote): summary.json, report.html (open
    it in a browser), trajectories/<method>.csv at the controller rate,
    <method>.joint_trajectory.yaml (ROS), <method>.mod (RAPID), plots/*.png
    (--no-report: no report.html, no plots/).
    Exit 0 done, 2 bad input, 3 infeasible, 1 internal error.
    """
    with _errors():
        run_file(scenario, out, json_out=json_, force=force, report=report,
                 overrides=_overrides(set_, cycle_time))


@app.command("pareto")
def pareto_cmd(scenario: ScenarioArg, out: OutOpt = Path("out"), json_: JsonOpt = False,
               force: ForceOpt = False, set_: SetOpt = None, cycle_time: CycleOpt = None,
               report: ReportOpt = True) -> None:
    """Like optimize, with the energy/cycle-time front always computed.

    Prints the front (T, T/T_min, E) up to the operating point; writes what optimize
    writes, with plots/pareto.png and summary.json `pareto`.
    Exit 0 done, 2 bad input, 3 infeasible, 1 internal error.
    """
    with _errors():
        run_file(scenario, out, json_out=json_, pareto=True, force=force, command="pareto",
                 report=report, overrides=_overrides(set_, cycle_time))


def _gain_overrides(path: Path) -> list[str]:
    """``--set`` items for the PD+ gains in a file `joulepath tune` wrote.

    Raises:
        InvalidInput: not such a file (a ``simulation:`` mapping of kp, kd, ki).
    """
    from joulepath._textfile import load_yaml
    from joulepath.errors import InvalidInput

    raw = load_yaml(path, "--gains")
    sim = raw.get("simulation") if isinstance(raw, dict) else None
    if not isinstance(sim, dict) or not sim or set(sim) - {"kp", "kd", "ki"}:
        raise InvalidInput("--gains", "a gains file as `joulepath tune` writes it "
                           "(simulation: {kp, kd, ki})", f"'{path}'")
    return [f"simulation.{k}={json_dumps(v)}" for k, v in sim.items()]


@app.command()
def simulate(scenario: ScenarioArg, out: OutOpt = Path("out"), json_: JsonOpt = False,
             force: ForceOpt = False, set_: SetOpt = None, cycle_time: CycleOpt = None,
             gains: Annotated[Path | None, typer.Option(
                 "--gains", help="PD+ gains from `joulepath tune` (its YAML) instead of the "
                 "scenario's")] = None, report: ReportOpt = True) -> None:
    """Like optimize, and simulate every planned law closed loop on the true robot.

    The true robot differs from the plan by the scenario's `simulation:` section
    (mass_scale, friction_scale, elasticity, ...); --gains takes the YAML `joulepath
    tune` wrote. Prints and writes (summary.json `simulation`, report.html) the measured
    energy, path error and cycle time of every law.
    Exit 0 done, 2 bad input, 3 infeasible, 1 internal error.
    """
    with _errors():
        # Simulation switched on, the mismatch as the file states it.
        items = _overrides(set_, cycle_time) + (_gain_overrides(gains) if gains else [])
        run_file(scenario, out, json_out=json_, simulation=True, force=force,
                 command="simulate", report=report, overrides=items)


KINDS = ("coulomb_viscous", "stribeck", "polynomial")

#: Highest polynomial friction order (a fit of order p per direction needs > p speeds).
MAX_POLY_ORDER = 15


@app.command("identify-friction")
def identify_friction_cmd(
    logs: Annotated[list[Path], typer.Argument(help="CSV logs t,q1..,[qd1..],tau1..")],
    out: Annotated[Path, typer.Option("--out", "-o", help="friction YAML to write (a new file, "
                                      "or one joulepath wrote: it is replaced)")] = Path(
        "friction.yaml"),
    model: Annotated[str, typer.Option(help="model written: coulomb_viscous, stribeck or "
                                       "polynomial")] = "coulomb_viscous",
    order: Annotated[int, typer.Option(help="polynomial order per direction")] = 5,
    gravity: Annotated[str, typer.Option(help="symmetric (eq. 4.8), model or none")] =
        "symmetric",
    plot: Annotated[Path | None, typer.Option(help="also write the friction map PNG")] = None,
    json_: JsonOpt = False,
    torque_timing: Annotated[str, typer.Option(
        "--torque-timing", help="sample: torque and position sampled together (controllers); "
        "hold: torque held over the following period (joulepath's simulator)")] = "sample",
    force: Annotated[bool, typer.Option("--force", help="also replace files joulepath did not "
                                        "write (never a folder or an input log)")] = False,
) -> None:
    """Identify joint friction from constant-velocity logs (thesis ch. 4).

    Reads CSV logs (t, q1.., optional qd1.., tau1.., optional experiment column; SI
    units, arm side), finds the constant-velocity windows, cancels gravity and fits the
    model per joint. Writes --out, a friction YAML a scenario loads with `robot:
    {friction_file: ...}`, and with --plot the friction map. Try it on
    examples/friction_log/friction_log.csv --torque-timing hold.
    Exit 0 done, 2 bad input.
    """
    from joulepath.errors import InvalidInput
    from joulepath.output import SIGNATURE, check_output_file, write_file

    with _errors():
        if model not in KINDS:
            raise InvalidInput("--model", " or ".join(KINDS), repr(model))
        if gravity not in ("symmetric", "model", "none"):
            raise InvalidInput("--gravity", "symmetric, model or none", repr(gravity))
        if torque_timing not in ("sample", "hold"):
            raise InvalidInput("--torque-timing", "sample or hold", repr(torque_timing))
        if not 1 <= order <= MAX_POLY_ORDER:
            raise InvalidInput("--order", f"an integer in 1..{MAX_POLY_ORDER}", str(order))
        # Where we write is checked before the logs are read.
        check_output_file(out, force=force, inputs=logs)
        if plot is not None:
            check_output_file(plot, force=force, option="--plot", inputs=logs,
                              others={"--out": out})
        from joulepath.identification import identify_friction, read_log_csv

        robot = None
        if gravity == "model":
            from joulepath.robots import irb1600

            robot = irb1600()
        log = read_log_csv(logs)
        ident = identify_friction(log, robot, gravity=gravity, order=order,  # type: ignore[arg-type]
                                  torque_timing=torque_timing)  # type: ignore[arg-type]
        header = (f"# {SIGNATURE} {__version__} (identify-friction, model {model}, from "
                  f"{', '.join(p.name for p in logs)})\n")

        def write_yaml(tmp: Path) -> None:
            ident.write_yaml(tmp, model)  # type: ignore[arg-type]
            tmp.write_text(header + tmp.read_text(encoding="utf-8"), encoding="utf-8")

        written = write_file(out, write_yaml, force=force, inputs=logs)
        if plot is not None:
            import matplotlib.pyplot as plt

            from joulepath.identification.plots import plot_friction_map

            fig = plot_friction_map(ident)

            def write_png(tmp: Path) -> None:
                fig.savefig(tmp, dpi=120, format="png",
                            metadata={"Software": f"{SIGNATURE} {__version__}"})

            try:
                write_file(plot, write_png, force=force, option="--plot", inputs=logs)
            finally:
                plt.close(fig)
        summary = ident.summary()
        if json_:
            sys.stdout.write(json_dumps(summary, indent=2, default=float) + "\n")
        elif not State.quiet:
            out_console.print(f"identified {len(summary)} joint(s) from {len(logs)} log(s); "
                              f"wrote {written}", highlight=False)


@app.command()
def demo(out: OutOpt = Path("out/demo"), json_: JsonOpt = False, force: ForceOpt = False
         ) -> None:
    """The thesis scenario end to end: IRB 1600 3-DOF and 6-DOF on the thesis circle.

    Plans, certifies and simulates both scenarios shipped with joulepath and writes an
    optimize folder for each under --out (<out>/irb1600_circle/report.html first).
    Exit 0 done, 2 --out refused, 1 internal error.
    """
    from joulepath.output import check_output_dir

    names = ("irb1600_circle", "irb1600_circle_6dof")
    with _errors():
        for name in names:  # both folders checked before either is planned
            check_output_dir(out / name, force=force)
        summaries = {}
        for name in names:
            summaries[name] = run_file(SCENARIO_DIR / f"{name}.yaml", out / name,
                                       json_out=False if json_ else json_, force=force,
                                       command="demo")
        if json_:
            sys.stdout.write(json_dumps(summaries, indent=2) + "\n")
        elif not State.quiet:
            out_console.print(f"report: {(out / 'irb1600_circle' / 'report.html').resolve()}",
                              highlight=False)


@app.command()
def check(scenario: ScenarioArg) -> None:
    """Validate a scenario and check it is feasible, without optimising.

    Reads SCENARIO; prints the robot, the path length and grid, T_min and the comparison
    cycle time.
    Writes nothing. Exit 0 valid and feasible, 2 bad input, 3 infeasible.
    """
    from joulepath.scenario import build, load_scenario
    from joulepath.scenario.runner import comparison_problem

    with _errors():
        sc = load_scenario(scenario)
        built = build(sc, scenario.parent)
        problem, ind = comparison_problem(built)
        if not ind.ok:
            raise InfeasibleProblem(f"industrial baseline: {ind.reason}")
        from joulepath.timelaw.methods.tmin import minimum_time_of

        fastest = minimum_time_of(problem)  # our TOPP-RA pass, the one T_min of the run
        if fastest.t_min is None:
            n = built.joint_path.n
            if fastest.status.value == "failed" and "independent check failed" in (
                    fastest.reason or ""):
                # Not infeasibility: the law exists on the grid and misses between points.
                from joulepath.errors import InvalidValue

                raise InvalidValue("grid", f"the time-optimal law failed its independent "
                                   f"check ({fastest.reason}); "
                                   + COARSE_HINT.format(n=n, n2=2 * n))
            raise InfeasibleProblem(f"no time law is feasible: {fastest.reason}")
        t = problem.cycle_time.value
        if t is not None and t < fastest.t_min * (1 - 1e-9):
            raise InfeasibleProblem(f"cycle time {t:.4g} s below the time-optimal minimum "
                                    f"{fastest.t_min:.4g} s")
        if not State.quiet:
            from types import SimpleNamespace

            from joulepath.summary import jerk_setting

            jerk = jerk_setting(SimpleNamespace(  # type: ignore[arg-type]
                problem=problem, robot=built.robot, scenario=sc.model_dump(mode="json")))
            out_console.print(
                f"{sc.name}: ok — {built.robot.name}, path {built.joint_path.length:.4f} m on "
                f"{built.joint_path.n} points, time-optimal {fastest.t_min:.3f} s, "
                f"industrial {ind.cycle_time:.3f} s; jerk: {jerk}", highlight=False)


@app.command()
def robots() -> None:
    """List the built-in robots: joint limits and where their data come from."""
    import numpy as np

    from joulepath.robots import irb1600

    def num(x: float, scale: float = 1.0) -> str:
        return "—" if not np.isfinite(x) else f"{x * scale:.4g}"

    with _errors():
        for r in (irb1600(), irb1600(simplified=True)):
            lim = r.limits
            t = Table(title=f"{r.name} — {r.dof} joints, sample time {r.sample_time * 1e3:g} ms",
                      title_justify="left", caption="angles deg, speeds deg/s, accelerations "
                      "deg/s², torques N·m, rotor inertia n²J_m kg·m²", caption_justify="left")
            for col in ("joint", "q min", "q max", "q̇ max", "q̈ max", "τ max", "n²J_m"):
                t.add_column(col, justify="left" if col == "joint" else "right")
            deg = 180.0 / np.pi
            for j, name in enumerate(r.joint_names):
                t.add_row(name, num(lim.q_min[j], deg), num(lim.q_max[j], deg),
                          num(lim.qd_max[j], deg), num(lim.qdd_max[j], deg),
                          num(lim.tau_max[j]), num(r.rotor_inertia[j]))
            out_console.print(t)
            src = Table(title_justify="left", show_header=True)
            src.add_column("data")
            src.add_column("source")
            for k, v in r.sources.items():
                src.add_row(k, v)
            out_console.print(src)


@app.command()
def schema() -> None:
    """Print the JSON schema of scenario files."""
    from joulepath.scenario.schema import Scenario

    sys.stdout.write(json_dumps(Scenario.model_json_schema(), indent=2) + "\n")


def entry() -> None:
    """Console-script entry point."""
    app()


@app.command()
def tune(
    scenario: ScenarioArg,
    out: Annotated[Path, typer.Option("--out", "-o", help="gains YAML to write")] = Path(
        "gains.yaml"),
    plot: Annotated[Path | None, typer.Option(help="also write the search plot PNG")] = None,
    evals: Annotated[int, typer.Option(help="simulations budget of CMA-ES")] = 24,
    laws: Annotated[str, typer.Option(help="comma-separated methods to tune on")] =
        "energy_optimal",
    min_margin: Annotated[float, typer.Option(help="gain factor the tuned gains must "
                                              "survive")] = 2.0,
    json_: JsonOpt = False,
    force: Annotated[bool, typer.Option("--force", help="also replace files joulepath did not "
                                        "write (never a folder or an input)")] = False,
) -> None:
    r"""Tune per-joint PD+ gains on the scenario's true robot (CMA-ES), write them as YAML.

    Plans --laws, then searches Kp, Kd (Ki = Kd Kp / 8) that minimise path error, energy
    overrun and torque rate and survive --min-margin times their value. Writes --out,
    a `simulation: {kp, kd, ki}` YAML that `simulate --gains` reads (the default gains
    when no trial beats them, said as a warning), and with --plot the search plot.
    Needs the tune extra (pip install 'joulepath\[tune]'). Exit 0 done, 2 bad input or
    extra missing, 3 infeasible.
    """
    import yaml

    from joulepath.errors import InvalidInput
    from joulepath.output import SIGNATURE, check_output_file, write_file
    from joulepath.scenario import build, load_scenario
    from joulepath.scenario.runner import comparison_problem, elasticity_of, solve_method
    from joulepath.simulation import PathReference, perturbed_robot
    from joulepath.simulation.tune import tune as tune_gains
    from joulepath.timelaw.methods import INDUSTRIAL, method_names

    with _errors():
        from joulepath.extras import require

        require("cma", "joulepath tune (CMA-ES gain search)", "tune")
        sc = load_scenario(scenario)
        # Where we write is checked before anything is planned (joulepath.output's rules).
        inputs = input_files(sc, scenario)
        check_output_file(out, force=force, inputs=inputs)
        if plot is not None:
            check_output_file(plot, force=force, option="--plot", inputs=inputs,
                              others={"--out": out})
        names = [n.strip() for n in laws.split(",") if n.strip()]
        unknown = [n for n in names if n not in method_names()]
        if unknown or not names:
            raise InvalidInput("--laws", f"methods among {', '.join(method_names())}", laws)
        with _progress(f"tuning {sc.name}") as progress:
            progress("planning")
            built = build(sc, scenario.parent)
            problem, ind = comparison_problem(built)
            refs: dict[str, tuple[PathReference, float]] = {}
            from joulepath.scenario.runner import path_reference

            for name in names:
                sol = ind if name == INDUSTRIAL else solve_method(name, problem, sc)
                if not sol.ok:
                    raise InfeasibleProblem(f"{name}: {sol.reason}")
                refs[name] = (path_reference(problem, sol), sol.energy)
            spec = sc.simulation
            plant = perturbed_robot(problem.robot, mass_scale=spec.mass_scale,
                                    friction_scale=spec.friction_scale)
            progress("gain search (CMA-ES)")
            res = tune_gains(refs, problem.robot, plant, friction_ff=spec.friction_feedforward,
                             elasticity=elasticity_of(problem, plant, sc),
                             drive_bandwidth=spec.drive_bandwidth, evals=evals,
                             mass_scale=spec.mass_scale, friction_scale=spec.friction_scale,
                             min_margin=min_margin)
        text = (f"# {SIGNATURE} {__version__}: PD+ gains from `joulepath tune` (merge into "
                "the scenario's simulation: section)\n"
                + yaml.safe_dump(res.gains_yaml(problem.robot.joint_names), sort_keys=False))
        write_file(out, lambda tmp: tmp.write_text(text, encoding="utf-8"), force=force,
                   inputs=inputs)
        if plot is not None:
            from joulepath.report.tuning import plot_tuning

            write_file(plot, lambda tmp: plot_tuning(
                res, tmp, metadata={"Software": f"{SIGNATURE} {__version__}"}), force=force,
                option="--plot", inputs=[*inputs, out])
        summary = res.summary()
        from joulepath.commands.console import warn

        if res.best is res.default:
            warn(f"no trial cheaper than the default gains kept the stability margin "
                 f"x{min_margin:g}: the default gains are written")
        if res.margin_tuned < min_margin:
            warn(f"the written gains survive a gain factor of x{res.margin_tuned:g} only, "
                 f"less than --min-margin x{min_margin:g}")
        if json_:
            sys.stdout.write(json_dumps(summary, indent=2, default=float) + "\n")
        elif not State.quiet:
            d, b = res.default, res.best
            out_console.print(
                f"default: path error RMS {1e3 * d.path_error_rms:.3f} mm, energy "
                f"{100 * (d.energy_ratio - 1):+.2f} % over plan, margin x{res.margin_default:g}"
                f"; tuned: {1e3 * b.path_error_rms:.3f} mm, {100 * (b.energy_ratio - 1):+.2f} "
                f"%, margin x{res.margin_tuned:g} ({len(res.trials)} trials); wrote {out}",
                highlight=False)


@app.command()
def place(
    scenario: ScenarioArg,
    out: OutOpt = Path("out/place"),
    budget: Annotated[int | None, typer.Option(help="placements for map and search "
                                               "(default the scenario's)")] = None,
    workers: Annotated[int | None, typer.Option(help="LocalCluster worker processes "
                                                "(default one per core; 0: serial)")] = None,
    scheduler: Annotated[str | None, typer.Option(help="existing Dask scheduler, e.g. "
                                                  "tcp://host:8786")] = None,
    resume: Annotated[bool, typer.Option(help="continue the study in --out")] = False,
    json_: JsonOpt = False,
    force: Annotated[bool, typer.Option("--force", help="replace a non-empty folder joulepath "
                                        "did not write, or start the study in --out over; "
                                        "never a file, '.', or a folder holding the "
                                        "inputs")] = False,
    report: ReportOpt = True,
) -> None:
    r"""Where should the path sit? Map, CMA-ES and re-solve of placements on Dask.

    Reads a scenario with a `placement:` section (free pose ranges, keep-out boxes,
    budget). Writes --out: placements.csv (one row per placement, as it arrives;
    --resume continues it), placement.json (original, best, saving and its split),
    placement_map.png and best/ (an optimize folder of the winner). A folder joulepath
    did not write is refused, not replaced (--force replaces it); --no-report: best/
    without report.html and plots/. Needs the place
    extra (pip install 'joulepath\[place]'). Exit 0 done, 2 bad input or extra
    missing, 3 no feasible placement.
    """
    from joulepath.commands.place import place_command

    with _errors():
        if workers is not None and scheduler is not None:
            from joulepath.errors import InvalidInput

            raise InvalidInput("--workers/--scheduler", "one of them", "both")
        place_command(scenario, out, budget=budget, workers=workers, scheduler=scheduler,
                      resume=resume, json_out=json_, quiet=State.quiet,
                      out_console=out_console, err_console=err_console, force=force,
                      report=report)


@app.command("program-check")
def program_check(
    file: Annotated[Path, typer.Argument(help="RAPID module (.mod) or scenario YAML with a "
                                         "program: section", show_default=False)],
    routine: Annotated[str, typer.Option(help="entry PROC of a RAPID module")] = "main",
) -> None:
    """Read a whole robot program (RAPID or scenario steps) and list its steps."""
    from joulepath.commands.program_check import read_any, steps_table

    with _errors():
        prog = read_any(file, routine)
        if not State.quiet:
            out_console.print(steps_table(prog))


@app.command("program")
def program_cmd(
    scenario: ScenarioArg,
    out: OutOpt = Path("out/program"),
    grid: Annotated[int, typer.Option(min=20, max=2000, help="grid points per move")] = 100,
    points: Annotated[int, typer.Option(min=2, max=20, help="energy-time front points per "
                                        "move")] = 5,
    air_budget: Annotated[int, typer.Option(min=0, max=1000, help="air-move shapes priced "
                                            "per move (0: keep the straight joint line)")] = 15,
    process_speed: Annotated[str, typer.Option(help="process moves (MoveL/MoveC) without a "
                                               "band: 'programmed' (each keeps its "
                                               "speeddata, e.g. a weld seam; banded moves "
                                               "stay in their band) or 'free' (any speed "
                                               "the limits allow)")] = "programmed",
    brakes: Annotated[bool, typer.Option(help="let the optimised program engage the "
                                         "brakes at standstill")] = True,
    brake_delay: Annotated[float, typer.Option(min=0.0, help="standstill before the brakes "
                                               "are on [s]")] = 0.5,
    workers: Annotated[int | None, typer.Option(min=1, max=256, help="processes for the "
                                                "moves' independent work (forked, POSIX; "
                                                "the same plan on any number; default: the "
                                                "CPUs joulepath may use, at most 8, 1 on "
                                                "macOS; where other jobs keep the cores "
                                                "busy, 1 can be faster: "
                                                "docs/program_speed.md)")] = None,
    json_: JsonOpt = False,
    force: ForceOpt = False,
) -> None:
    """Price a whole robot program as the controller runs it and optimise it at equal cycle time."""
    from joulepath.commands.program import program_command
    from joulepath.program.optimize import Options
    from joulepath.program.parallel import default_workers
    from joulepath.program.standstill import Standstill

    with _errors():
        if process_speed not in ("free", "programmed"):
            from joulepath.errors import InvalidInput

            raise InvalidInput("--process-speed", "'free' or 'programmed'", repr(process_speed))
        opts = Options(points=points, air_shapes=air_budget > 0, air_budget=max(air_budget, 1),
                       brakes=brakes, process=process_speed,  # type: ignore[arg-type]
                       workers=default_workers() if workers is None else workers)
        program_command(scenario, out, grid=grid, options=opts,
                        standstill=Standstill(brake_delay=brake_delay, brakes=brakes),
                        force=force, json_out=json_, quiet=State.quiet,
                        out_console=out_console)


@app.command()
def methods() -> None:
    """List the registered time-law methods and energy models (what scenarios may name)."""
    from joulepath.energy.registry import energy_model_names, energy_model_spec
    from joulepath.timelaw.methods import method_names, method_spec

    with _errors():
        from joulepath.scenario.schema import Scenario

        t = Table(title="time-law methods (scenario `methods:`)", title_justify="left")
        for col in ("method", "scenario section", "its options", "boundary", "what"):
            t.add_column(col)
        for name in method_names():
            m = method_spec(name)
            # What a scenario file accepts: the fields of the method's section (the
            # Python keywords of joulepath.solve are a superset, documented there).
            opts = "—"
            if m.section:
                section = Scenario.model_fields[m.section].annotation
                fields = getattr(section, "model_fields", {})
                opts = ", ".join(fields) or "—"
            t.add_row(name, m.section or "—", opts, "cyclic only" if m.needs_cyclic else
                      "rest, cyclic", m.description)
        e = Table(title="energy models (scenario `energy_model:`)", title_justify="left")
        for col in ("model", "scenario section", "what"):
            e.add_column(col)
        for name in energy_model_names():
            spec = energy_model_spec(name)
            e.add_row(name, spec.section or "—", spec.description)
        out_console.print(t)
        out_console.print(e)
