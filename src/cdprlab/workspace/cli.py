"""``cdprlab workspace``: thin; parse options, build the executor, show progress. The work is in
cdprlab.workspace.job."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from cdprlab.errors import ConfigError
from cdprlab.studies.cli import (
    DashboardOpt,
    FreshOpt,
    SchedulerFileOpt,
    SchedulerOpt,
    TimeoutOpt,
    WorkersOpt,
    _progress,
)

console = Console()

# the option of cdprlab.cli, on the robot's keys here (cdprlab.cli imports this module, so not from there)
SetOption = Annotated[
    list[str] | None,
    typer.Option("--set", help="override a robot key: --set tension_max=80 (repeatable)"),
]


def _pairs(items: list[str] | None, option: str) -> dict[str, str]:
    out = {}
    for item in items or []:
        for part in item.split(","):
            if "=" not in part:
                raise ConfigError(option, part, "expected name=value, e.g. z=0.5")
            k, v = part.split("=", 1)
            out[k.strip()] = v.strip()
    return out


def _float(option: str, key: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ConfigError(option, key, f"{text!r} is not a number") from None


def register(app: typer.Typer) -> None:
    """Add ``cdprlab workspace`` to the app."""

    @app.command()
    def workspace(
        robot: Annotated[str, typer.Argument(help="workspace job preset or file, or a robot preset or file")] = "",
        out: Annotated[Path | None, typer.Option("--out", help="output folder (resumed if it holds this job)")] = None,
        kind: Annotated[str | None, typer.Option("--kind", help="closure | feasible | static | interference")] = None,
        slice_: Annotated[
            list[str] | None, typer.Option("--slice", help="fixed coordinates of a 2-D slice: z=0.5")
        ] = None,
        volume: Annotated[
            bool, typer.Option("--volume", help="a 3-D grid of the position (planar: x, y, phi)")
        ] = False,
        resolution: Annotated[int | None, typer.Option("--resolution", help="points per swept axis")] = None,
        range_: Annotated[list[str] | None, typer.Option("--range", help="axis range: x=-1:1:101 (repeatable)")] = None,
        wrench_set: Annotated[
            str | None, typer.Option("--wrench-set", help="box fmin:fmax,... or a CSV of vertices")
        ] = None,
        payload: Annotated[
            float | None, typer.Option("--payload", help="payload mass (kg) for static / feasible")
        ] = None,
        d_min: Annotated[float | None, typer.Option("--d-min", help="least cable-cable clearance (m)")] = None,
        boundary: Annotated[
            bool, typer.Option("--boundary", help="also bisect rays from the centre to the boundary")
        ] = False,
        centre: Annotated[str | None, typer.Option("--centre", help="centre pose of the rays: 0,0,0")] = None,
        set_: SetOption = None,
        list_: Annotated[bool, typer.Option("--list", help="list the workspace job presets")] = False,
        workers: WorkersOpt = 0,
        scheduler: SchedulerOpt = None,
        scheduler_file: SchedulerFileOpt = None,
        dashboard: DashboardOpt = False,
        fresh: FreshOpt = False,
        timeout: TimeoutOpt = 10.0,
    ) -> None:
        """Compute a workspace (grid, margins, area / volume, boundary mesh, figures, report); resumable."""
        from cdprlab.config import preset_summary
        from cdprlab.experiment import parse_sets
        from cdprlab.studies import open_executor
        from cdprlab.workspace.job import load_job, preset_folder, preset_names, run_job

        if list_:
            for name in preset_names():
                console.print(f"[bold]{name}[/bold]: {preset_summary(preset_folder() / f'{name}.toml')}")
            return
        if not robot:
            raise ConfigError("workspace", "ROBOT", "name a workspace job or a robot (cdprlab workspace --list)")
        if out is None:
            raise ConfigError("workspace", "--out", "give an output folder")
        ranges = {}
        for k, v in _pairs(range_, "--range").items():
            parts = v.split(":")
            if len(parts) != 3:
                raise ConfigError("--range", k, f"expected start:stop:count, got {v!r}")
            try:
                ranges[k] = (float(parts[0]), float(parts[1]), int(parts[2]))
            except ValueError:
                raise ConfigError("--range", k, f"expected start:stop:count of numbers, got {v!r}") from None
        slice_fixed = {k: _float("--slice", k, v) for k, v in _pairs(slice_, "--slice").items()}
        centre_pose = None
        if centre is not None:
            centre_pose = [_float("--centre", str(i), c) for i, c in enumerate(centre.split(","))]
        job = load_job(
            robot, kind=kind, slice=slice_fixed, volume=volume, resolution=resolution, ranges=ranges,
            wrench_set=wrench_set, robot_set=parse_sets(set_), payload_mass=payload, d_min=d_min,
            boundary=True if boundary else None, centre=centre_pose,
        )  # fmt: skip
        start = time.perf_counter()
        sched_file = str(scheduler_file) if scheduler_file else None
        with open_executor(workers, scheduler, sched_file, dashboard, timeout) as (ex, where):
            total = len(job.designs) or job.grid.size
            console.print(f"{job.name}: {f'{total} designs' if job.designs else f'{total} poses'} on {where}")
            with _progress() as bar:
                task = bar.add_task(job.name, total=total, rate="")

                def progress(done: int, total: int) -> None:
                    bar.update(task, completed=done, total=total)

                summary = run_job(job, out, ex, fresh=fresh, progress=progress)
        if "designs" in summary:
            for d in summary["designs"]:
                console.print(
                    f"{d['label']}: {summary['measure_name']} {d['measure_grid']:.4g} {summary['measure_unit']}"
                )
        else:
            console.print(
                f"{summary['inside']} of {summary['poses']} poses inside; {summary['measure_name']} "
                f"{summary['measure_grid']:.4g} {summary['measure_unit']} (grid)"
                + (f", {summary['boundary']['measure']:.4g} (boundary by rays)" if "boundary" in summary else "")
            )
        console.print(f"report: [bold]{out / 'report' / 'report.html'}[/bold]  ({time.perf_counter() - start:.1f} s)")
