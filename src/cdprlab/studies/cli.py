"""The study commands of the CLI: ``cdprlab sweep``, ``cdprlab montecarlo``, ``cdprlab tune``.

Thin: parse options, build the executor, show a progress bar; the work is in cdprlab.studies.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from cdprlab.errors import ConfigError

console = Console()

StudyArg = Annotated[str, typer.Argument(help="study preset name (src/cdprlab/data/studies) or TOML file")]
OutOpt = Annotated[str, typer.Option("--out", help="output folder (resumed if it holds this study)")]
WorkersOpt = Annotated[
    int, typer.Option("--workers", help="worker processes of the embedded Dask LocalCluster (0: run in this process)")
]
SchedulerOpt = Annotated[str | None, typer.Option("--scheduler", help="address of an existing Dask scheduler")]
SchedulerFileOpt = Annotated[Path | None, typer.Option("--scheduler-file", help="scheduler file of a Dask cluster")]
DashboardOpt = Annotated[bool, typer.Option("--dashboard", help="serve the Dask dashboard of the local cluster")]
FreshOpt = Annotated[bool, typer.Option("--fresh", help="discard the results already in --out and start over")]
TimeoutOpt = Annotated[float, typer.Option("--timeout", help="seconds to wait for --scheduler / --scheduler-file")]
LargeOpt = Annotated[bool, typer.Option("--large", help="run a study above 1e6 runs or 1e10 plant steps (hours)")]
CaOpt = Annotated[Path | None, typer.Option("--tls-ca-file", help="CA certificate (PEM) of the --scheduler's cluster")]
CertOpt = Annotated[Path | None, typer.Option("--tls-cert", help="this client's TLS certificate (PEM)")]
KeyOpt = Annotated[Path | None, typer.Option("--tls-key", help="this client's TLS private key (PEM)")]


def _progress() -> Progress:
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("runs  {task.fields[rate]}"),
        TimeElapsedColumn(),
        TextColumn("eta"),
        TimeRemainingColumn(),
        console=console,
        transient=False,
    )


def _run(kind: str, study_name: str, out: str, workers, scheduler, scheduler_file, dashboard, fresh, timeout,
         large: bool = False, tls=None) -> None:  # fmt: skip
    from cdprlab.studies.store import claim

    with claim(out, kind) as folder:
        _run_claimed(
            kind, study_name, folder, workers, scheduler, scheduler_file, dashboard, fresh, timeout, large, tls
        )


def _run_claimed(kind, study_name, out: Path, workers, scheduler, scheduler_file, dashboard, fresh, timeout, large,
                 tls_files) -> None:  # fmt: skip
    from cdprlab.studies import load_study, open_executor, run_study, run_tune
    from cdprlab.studies.engine import TLSFiles

    study = load_study(study_name)
    wanted = {"sweep": ("sweep", "montecarlo"), "montecarlo": ("montecarlo", "sweep"), "tune": ("tune",)}[kind]
    if study.kind not in wanted:
        raise ConfigError(study.source, "kind", f"is {study.kind!r}; run it with `cdprlab {study.kind}`")
    study.check_size(large)
    tls = TLSFiles.from_options(*tls_files) if tls_files else None
    start = time.perf_counter()
    sched_file = str(scheduler_file) if scheduler_file else None
    with open_executor(workers, scheduler, sched_file, dashboard, timeout, tls) as (ex, where):
        console.print(escape(f"{study.name}: {kind} on {where}"))
        with _progress() as bar:
            task = bar.add_task(escape(study.name), total=None, rate="")
            first: list[tuple[float, int]] = []

            def progress(done: int, total: int) -> None:
                now = time.perf_counter()
                if not first:
                    first.append((now, done))
                t0, d0 = first[0]
                rate = f"{(done - d0) / (now - t0):.1f}/s" if now > t0 and done > d0 else ""
                bar.update(task, completed=done, total=total, rate=rate)

            runner = run_tune if kind == "tune" else run_study
            folder = runner(study, out, ex, fresh=fresh, progress=progress)
    report = escape(str(folder / "report" / "report.html"))
    console.print(f"report: [bold]{report}[/bold]  ({time.perf_counter() - start:.1f} s)")


#: the study commands and their help lines; one signature serves all three
COMMANDS = {
    "sweep": "Run a parameter sweep (grid x controllers x samples); resumable.",
    "montecarlo": "Run a Monte Carlo robustness study (uncertain parameters x controllers); resumable.",
    "tune": "Tune each controller with CMA-ES on the same scenarios and budget, then validate; resumable.",
}


def _command(kind: str):
    def command(
        study: StudyArg,
        out: OutOpt,
        workers: WorkersOpt = 2,
        scheduler: SchedulerOpt = None,
        scheduler_file: SchedulerFileOpt = None,
        dashboard: DashboardOpt = False,
        fresh: FreshOpt = False,
        timeout: TimeoutOpt = 10.0,
        large: LargeOpt = False,
        tls_ca_file: CaOpt = None,
        tls_cert: CertOpt = None,
        tls_key: KeyOpt = None,
    ) -> None:
        _run(kind, study, out, workers, scheduler, scheduler_file, dashboard, fresh, timeout, large,
             (tls_ca_file, tls_cert, tls_key))  # fmt: skip

    command.__name__ = kind
    command.__doc__ = COMMANDS[kind]
    return command


def register(app: typer.Typer) -> None:
    """Add the study commands to the ``cdprlab`` app."""
    for kind in COMMANDS:
        app.command(name=kind)(_command(kind))
