"""The ``cdprlab`` command: a thin shell over the library.

Exit status: 0 done; 2 a user mistake (CdprlabError: bad files, keys, values, output folders,
infeasible requests; also usage errors), one line on stderr; 3 a run ended early on an event
it was asked to stop on or diverged (results written, the reason printed); 130 interrupted by
Ctrl-C (temporary folders removed, studies resumable); 1 a bug (its traceback is kept).
"""

from __future__ import annotations

import errno
import os
import shlex
import signal
import sys
import time
import warnings
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from cdprlab.errors import CdprlabError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Model, simulate and control cable-driven parallel robots.",
)
reproduce_app = typer.Typer(no_args_is_help=True, help="Reproduce published results.")
app.add_typer(reproduce_app, name="reproduce")
console = Console()
err_console = Console(stderr=True)

ForceOpt = Annotated[
    bool, typer.Option("--force", help="replace --out if it holds an earlier cdprlab output (never a folder of yours)")
]
SetOption = Annotated[
    list[str] | None,
    typer.Option("--set", help="override a key: --set controller.alpha=0.9 (repeatable)"),
]


def print_summary(result, out: Path | None) -> None:
    m = result.metrics()
    c = result.counters
    table = Table(title=escape(f"{result.experiment.name}: {result.message}"), show_header=True)
    table.add_column("metric")
    table.add_column("value", justify="right")
    keys = ("rmse", "max_error", "max_error_tracking", "rmse_phi", "settling_time")
    if result.X.shape[1] == 7:  # spatial: position (m) and rotation (rad) errors
        keys = ("rmse", "max_error", "rmse_z", "rmse_rotation", "max_error_rotation")
    for key in (*keys, "tension_min", "tension_max", "chattering"):
        table.add_row(key, f"{m[key]:.4g}")
    table.add_row("slack samples", str(c["slack_samples"]))
    table.add_row("infeasible allocations", str(c["infeasible_steps"]))
    table.add_row("saturated steps", str(c["saturated_steps"]))
    table.add_row("wall time (s)", f"{result.wall_time:.3f}")
    console.print(table)
    from cdprlab.checks import paper_conditions

    cond = paper_conditions(result.experiment, result)
    if cond:
        sw, mat = cond["switching_gain_43"], cond["matignon_48"]
        ok43 = "satisfied" if sw["satisfied"] else "NOT satisfied"
        ok48 = "satisfied" if mat["satisfied"] else "NOT satisfied"
        seen = sw.get("delta_max_observed")
        seen_text = f"observed in the run {seen:.3g}, " if seen is not None else ""
        console.print(
            f"eq. (43): lambda_min(K) = {sw['lambda_min_K']:.3g} vs Delta_max {seen_text}estimated before "
            f"the run {sw['delta_max_estimate']:.3g} -> {ok43};  eq. (48): min |arg eig(-Lambda)| = "
            f"{mat['min_abs_arg']:.3g} > alpha pi/2 = {mat['bound']:.3g} -> {ok48}",
            markup=False,
        )
    if out is not None:
        console.print(f"results written to [bold]{escape(str(out))}[/bold]")


@app.command()
def run(
    experiment: Annotated[str, typer.Argument(help="experiment preset name or TOML file")],
    out: Annotated[str, typer.Option("--out", help="output folder (written atomically)")],
    set_: SetOption = None,
    force: ForceOpt = False,
    format_: Annotated[
        list[str] | None,
        typer.Option(
            "--format", help="time series also as parquet or mat (MATLAB), beside timeseries.csv (repeatable)"
        ),
    ] = None,
) -> None:
    """Run one experiment and write its time series, events, metrics and resolved experiment file.

    Exits 3 (results written) when the run stopped early on an event or diverged.
    """
    from cdprlab.experiment import load_experiment, parse_sets
    from cdprlab.io import check_formats, output_folder
    from cdprlab.simulation import simulate

    folder = Path(out)
    formats = check_formats(format_)
    with output_folder(out, "run", force=force):
        exp = load_experiment(experiment, parse_sets(set_))
        result = simulate(exp, check=True)
        from cdprlab.checks import paper_conditions

        paper_conditions(exp, result)  # kept in result.info: summary.json and the printed summary read it
        result.write(folder, formats)
    print_summary(result, folder)
    if result.status != "completed":
        raise RunEndedEarly(f"the run ended early: {result.message}; results written to {folder}")


robots_app = typer.Typer(invoke_without_command=True, help="List the robot presets (or import a CASPR model).")
app.add_typer(robots_app, name="robots")


@robots_app.callback()
def robots(ctx: typer.Context) -> None:
    """List the robot presets."""
    if ctx.invoked_subcommand is not None:
        return
    from cdprlab.config import preset_summary
    from cdprlab.robot import Robot, load_robot, preset_names, preset_path

    for name in preset_names():
        r = load_robot(name)
        if isinstance(r, Robot):
            console.print(
                f"{name}: {r.cables} cables, m = {r.mass} kg, I_z = {r.inertia} kg m^2, r = {r.drum_radius} m"
            )
        else:
            console.print(
                f"{name}: spatial, {r.cables} cables, 6 DOF, m = {r.mass} kg, r = {r.drum_radius} m. "
                f"{preset_summary(preset_path(name))}",
                markup=False,
            )


@robots_app.command("import")
def robots_import(
    bodies: Annotated[Path, typer.Argument(help="CASPR bodies XML (one link_rigid)")],
    cables: Annotated[Path, typer.Argument(help="CASPR cables XML")],
    out: Annotated[Path, typer.Option("--out", help="robot TOML file to write")],
    cable_set: Annotated[str | None, typer.Option("--cable-set", help="cable set id (default: the file's)")] = None,
) -> None:
    """Import a single-link CASPR model (bodies + cables XML) as a spatial robot file."""
    from cdprlab.caspr import import_caspr

    robot = import_caspr(bodies, cables, out, cable_set)
    console.print(
        f"{out}: spatial robot '{robot.name}', {robot.cables} cables, m = {robot.mass} kg", markup=False, soft_wrap=True
    )


@app.command()
def experiments() -> None:
    """List the experiment presets."""
    from cdprlab.config import preset_summary
    from cdprlab.experiment import preset_names, resolve_experiment

    for name in preset_names():
        console.print(f"[bold]{name}[/bold]: {preset_summary(resolve_experiment(name))}")


@app.command()
def studies() -> None:
    """List the study presets (for sweep, montecarlo and tune)."""
    from importlib import resources

    from cdprlab.config import preset_summary
    from cdprlab.studies import preset_names

    folder = resources.files("cdprlab") / "data" / "studies"
    for name in preset_names():
        console.print(f"[bold]{name}[/bold]: {preset_summary(Path(str(folder / f'{name}.toml')))}")


@reproduce_app.command("paper")
def reproduce_paper(
    out: Annotated[str, typer.Option("--out", help="output folder")] = "results/paper",
    set_: SetOption = None,
    quick: Annotated[bool, typer.Option(help="smaller sweeps (for tests)")] = False,
    force: ForceOpt = False,
) -> None:
    """Reproduce the paper: Cases I and II with and without disturbance, sweeps, animation, report."""
    from cdprlab.report.paper import reproduce

    _reproduce("paper", reproduce, out, set_, quick, force)


@reproduce_app.command("spatial")
def reproduce_spatial(
    out: Annotated[str, typer.Option("--out", help="output folder")] = "results/spatial",
    set_: SetOption = None,
    quick: Annotated[bool, typer.Option(help="short animation, coarse 3-D slider, no PDF (for tests)")] = False,
    force: ForceOpt = False,
) -> None:
    """The spatial robots: IPAnema 3 helix (nominal, disturbed, on encoders) and CoGiRo, FO-SMC against SMC."""
    from cdprlab.report.spatial import reproduce_spatial

    _reproduce("spatial", reproduce_spatial, out, set_, quick, force)


def _reproduce(kind: str, build, out: str, set_: list[str] | None, quick: bool, force: bool) -> None:
    """Build one report into ``out`` atomically (cdprlab.io.output_folder) and print where it is."""
    from cdprlab.experiment import parse_sets
    from cdprlab.io import output_folder

    start = time.perf_counter()
    with output_folder(out, f"reproduce {kind}", force=force):
        folder = build(Path(out), parse_sets(set_), quick=quick, console=console)
    report = escape(str(folder / "report.html"))
    console.print(f"report: [bold]{report}[/bold]  (total {time.perf_counter() - start:.1f} s)")


@reproduce_app.command("cables")
def reproduce_cables(
    out: Annotated[str, typer.Option("--out", help="output folder")] = "results/cables",
    set_: SetOption = None,
    quick: Annotated[bool, typer.Option(help="3 Monte Carlo samples, PNG figures only (for tests)")] = False,
    force: ForceOpt = False,
) -> None:
    """Cables that stretch and sag: ideal against elastic, hefty and catenary cables, FO-SMC vs SMC, E Monte Carlo."""
    from cdprlab.report.cables import reproduce_cables

    _reproduce("cables", reproduce_cables, out, set_, quick, force)


@app.command()
def home(
    robot: Annotated[str, typer.Argument(help="robot preset or robot file")],
    readings: Annotated[Path, typer.Argument(help="CSV: rough pose columns and dl1..dlm (m) per row")],
    out: Annotated[Path, typer.Option("--out", help="TOML file for l0, the poses and the residual")] = Path(
        "homing.toml"
    ),
    force: ForceOpt = False,
) -> None:
    """Estimate the initial cable lengths of relative encoders from readings at several poses (homing)."""
    from cdprlab.homing import home as run_home
    from cdprlab.homing import write
    from cdprlab.robot import load_robot

    model = load_robot(robot)
    result = run_home(model, readings)
    write(result, robot, readings, out, force=force)
    l0 = ", ".join(f"{v:.9f}" for v in result["l0"])
    console.print(f"l0 = [{l0}] m, rms residual {result['rms_residual']:.3g} m: [bold]{out}[/bold]")


from cdprlab.studies.cli import register as _register_studies  # noqa: E402  (commands defined in studies/)

_register_studies(app)

from cdprlab.workspace.cli import register as _register_workspace  # noqa: E402  (command in workspace/)

_register_workspace(app)


ENVIRONMENT_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EFBIG}


class RunEndedEarly(Exception):
    """A run stopped on an event it was asked to stop on, or diverged: exit status 3."""


def error_line(text: str) -> None:
    """Print ``cdprlab: error: TEXT`` as one plain line on stderr (no markup, no emoji codes)."""
    one = " ".join(str(text).split())
    sys.stderr.write(f"cdprlab: error: {one}\n")
    sys.stderr.flush()


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``cdprlab`` command: returns when done, else ``SystemExit`` with the status above."""
    from cdprlab import io

    args = sys.argv[1:] if argv is None else list(argv)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:  # not when started with SIGINT ignored
        signal.signal(signal.SIGINT, _interrupted)
    if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:  # a job scheduler's stop cleans up like Ctrl-C
        signal.signal(signal.SIGTERM, _terminated)
    # overflow in a user's absurd value is refused or recorded as an event; numpy's warning is a second voice
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    io.COMMAND = shlex.join(["cdprlab", *args])
    command = typer.main.get_command(app)
    try:
        with command.make_context("cdprlab", args) as ctx:
            command.invoke(ctx)
    except CdprlabError as exc:
        error_line(str(exc))
        sys.exit(2)
    except RunEndedEarly as exc:
        error_line(str(exc))
        sys.exit(3)
    except Terminated:
        error_line("terminated (SIGTERM); temporary folders removed, a study resumes with the same command")
        sys.exit(128 + signal.SIGTERM)
    except KeyboardInterrupt:
        error_line("interrupted (Ctrl-C); temporary folders removed, a study resumes with the same command")
        sys.exit(130)
    except BrokenPipeError:
        # the reader of stdout went away (`cdprlab robots | head`): stop quietly, as a Unix filter does
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(128 + signal.SIGPIPE)
    except OSError as exc:
        # the machine refused a write (full disk, read-only, no permission): not a bug of cdprlab
        if exc.errno not in ENVIRONMENT_ERRNOS:
            raise
        where = f"{exc.filename}: " if exc.filename else ""
        error_line(f"{where}{os.strerror(exc.errno)}")
        sys.exit(2)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except typer.Abort:
        sys.exit(1)
    except Exception as exc:  # click's usage errors (typer vendors its own click) carry exit code 2
        code = getattr(exc, "exit_code", None)
        if callable(getattr(exc, "format_message", None)) and isinstance(code, int):
            if type(exc).__name__ == "NoArgsIsHelpError":
                exc.show()  # type: ignore[attr-defined]
            else:
                hint = f" (see `{ctx_name(exc)} --help`)"
                error_line(exc.format_message() + hint)  # type: ignore[attr-defined]
            sys.exit(code)
        raise


def _interrupted(signum, frame) -> None:
    """Ctrl-C: silence Dask's log records of the cancelled work first, then interrupt as usual."""
    if "distributed" in sys.modules:
        from cdprlab.studies.dask_quiet import quiet_dask

        quiet_dask()
    raise KeyboardInterrupt


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C would be so that the same clean-up (temporary folders, locks, cluster) runs."""


def _terminated(signum, frame) -> None:
    """SIGTERM (a scheduler or ``kill``): silence Dask as for Ctrl-C, then unwind through the same clean-up."""
    if "distributed" in sys.modules:
        from cdprlab.studies.dask_quiet import quiet_dask

        quiet_dask()
    raise Terminated


def ctx_name(exc: Exception) -> str:
    ctx = getattr(exc, "ctx", None)
    path = getattr(ctx, "command_path", None)
    return path if isinstance(path, str) and path else "cdprlab"


if __name__ == "__main__":
    main()
