"""Design studies: one workspace job evaluated for several robot designs (``[[design]]`` tables of
robot overrides), its area / volume and margins compared across the designs.

Why not ``cdprlab sweep``: the studies engine's runs are closed-loop simulations of an
experiment (:func:`cdprlab.batch.run_one`) and its table holds their metrics; a design's
workspace is not a simulation. So a design study reuses the engine's parts that fit: the
executor (``--workers``, ``--scheduler``: one task per design) and the resumable
:class:`~cdprlab.studies.store.ChunkStore` (one chunk per design, written as it lands).
"""

from __future__ import annotations

import dataclasses
import json
import time
from concurrent.futures import Executor, as_completed
from pathlib import Path
from typing import Any

import numpy as np

from cdprlab.workspace.grid import boundary, evaluate, inside_measure


def design_job(job, k: int):
    """The job of design ``k``: the base job with the design's robot overrides."""
    from cdprlab.workspace.pose import load_robot_for_job

    d = job.designs[k]
    robot = load_robot_for_job(job.robot_ref, d["robot_set"], job.source)
    return dataclasses.replace(job, robot=robot, robot_set=d["robot_set"], designs=[], name=f"{job.name}: {d['label']}")


def evaluate_design(job, k: int) -> dict[str, Any]:
    """One design's row: label, overrides, inside count, area / volume (grid and rays), margins,
    and the boundary points (JSON) for the figure."""
    sub = design_job(job, k)
    t = time.perf_counter()
    cols = evaluate(sub.robot, sub.analysis, sub.grid)
    row: dict[str, Any] = {
        "design": k,
        "label": job.designs[k]["label"],
        "robot_set": json.dumps(job.designs[k]["robot_set"], sort_keys=True),
        "poses": sub.grid.size,
        "inside": int(np.count_nonzero(cols["inside"])),
        "measure_grid": inside_measure(sub.grid, cols["inside"]),
        "margin_max": float(np.nanmax(np.where(np.isfinite(cols["margin"]), cols["margin"], np.nan))),
    }
    if sub.boundary:
        b = sub.boundary
        axes = dict(sub.grid.axes)
        box = None
        if all(c in axes for c in b["coords"]):
            box = ([axes[c][0] for c in b["coords"]], [axes[c][-1] for c in b["coords"]])
        kwargs = {key: b[key] for key in ("rays", "subdivisions", "steps", "iterations") if key in b}
        bnd = boundary(sub.robot, sub.analysis, b["centre"], b["coords"], box=box, **kwargs)
        row["measure_rays"] = bnd.measure
        row["rays_on_the_box"] = int(np.count_nonzero(bnd.capped))
        row["boundary_points"] = json.dumps(np.round(bnd.points, 6).tolist())
    else:
        row["measure_rays"] = float("nan")
        row["rays_on_the_box"] = 0
        row["boundary_points"] = "[]"
    row["anchors"] = json.dumps(np.asarray(sub.robot.anchors, float).tolist())
    row["seconds"] = time.perf_counter() - t
    return row


def run_designs(job, out: Path, executor: Executor | None, *, fresh: bool = False, progress=None, products=True):
    """Run (or resume) a design study into ``out``; returns the summary (OUT/report/summary.json)."""
    from cdprlab.batch import SerialExecutor
    from cdprlab.studies.store import ChunkStore, write_atomic

    store = ChunkStore.open(out, job, fresh)
    write_atomic(out / "job.toml", f"# resolved design study; `cdprlab workspace {out / 'job.toml'}` runs it again\n"
                 + job.to_toml())  # fmt: skip
    done = store.done()
    rows: dict[int, dict[str, Any]] = {}
    for k in range(len(job.designs)):
        if f"design-{k:04d}" in done:
            rows[k] = store.read(f"design-{k:04d}")[0]
    if progress is not None:
        progress(len(rows), len(job.designs))
    ex = executor or SerialExecutor()
    futures = {ex.submit(evaluate_design, job, k): k for k in range(len(job.designs)) if k not in rows}
    for fut in as_completed(futures):
        k = futures[fut]
        rows[k] = fut.result()
        store.write(f"design-{k:04d}", [rows[k]])
        if progress is not None:
            progress(len(rows), len(job.designs))
    table = [rows[k] for k in range(len(job.designs))]
    summary = summarise_designs(job, table)
    if products:
        write_design_products(job, table, summary, out / "report")
    return summary


def write_design_products(job, table: list[dict[str, Any]], summary: dict[str, Any], folder: Path) -> Path:
    """designs.parquet, designs.csv, summary.json, designs.png (boundaries and anchors of every
    design over one axis pair, and the area / volume per design) and report.html."""
    import csv

    import pyarrow as pa
    import pyarrow.parquet as pq

    from cdprlab.io import atomic_folder

    with atomic_folder(folder) as tmp:
        pq.write_table(pa.Table.from_pylist(table), tmp / "designs.parquet")
        keys = [k for k in table[0] if k not in ("boundary_points",)]
        with open(tmp / "designs.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, keys, extrasaction="ignore")
            w.writeheader()
            w.writerows(table)
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2, default=str) + "\n")
        fig_path = plot_designs(job, table, summary, tmp / "designs.png")
        (tmp / "report.html").write_text(design_page(job, table, summary, fig_path))
    return folder


def plot_designs(job, table, summary, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cdprlab.workspace.output import _label
    from cdprlab.workspace.pose import get_model

    model = get_model(job.robot)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.5, 4.8), gridspec_kw={"width_ratios": [1.3, 1]})
    coords = job.boundary["coords"] if job.boundary else [a for a, _ in job.grid.axes]
    names = list(model.names)
    idx = [names.index(c) for c in coords[:2]]
    colors = plt.get_cmap("viridis")(np.linspace(0.0, 0.9, len(table)))
    for row, col in zip(table, colors, strict=True):
        pts = np.asarray(json.loads(row["boundary_points"]))
        if pts.size:
            ring = np.vstack([pts, pts[:1]])
            ax.plot(ring[:, 0], ring[:, 1], color=col, lw=1.4, label=row["label"])
        anc = np.asarray(json.loads(row["anchors"]))
        if all(i < model.d for i in idx):
            ax.plot(anc[:, idx[0]], anc[:, idx[1]], "s", color=col, ms=6)
    ax.set_xlabel(_label(model, coords[0]))
    ax.set_ylabel(_label(model, coords[1]))
    ax.set_aspect("equal")
    ax.set_title("workspace boundary (rays) and anchors (squares) per design", fontsize=9)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    labels = [r["label"] for r in table]
    y = np.arange(len(table))
    bx.barh(y, [r["measure_grid"] for r in table], color=colors, alpha=0.8, label="grid count")
    bx.plot([r["measure_rays"] for r in table], y, "kx", label="boundary by rays")
    bx.set_yticks(y, labels, fontsize=8)
    bx.invert_yaxis()
    bx.set_xlabel(f"{summary['measure_name']} ({summary['measure_unit']})")
    bx.set_title(f"{job.analysis.kind} workspace {summary['measure_name']} per design", fontsize=9)
    bx.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def design_page(job, table, summary, fig_path: Path) -> str:
    from cdprlab.report.html import figure, page, paragraph, section
    from cdprlab.report.html import table as html_table
    from cdprlab.workspace.output import summary_title

    head = ["design", "overrides", "inside poses", f"{summary['measure_name']} grid ({summary['measure_unit']})",
            f"{summary['measure_name']} rays", "largest margin"]  # fmt: skip
    rows = [(r["label"], r["robot_set"], r["inside"], f"{r['measure_grid']:.4g}", f"{r['measure_rays']:.4g}",
             f"{r['margin_max']:.4g}") for r in table]  # fmt: skip
    body = [
        section(
            "Designs",
            paragraph(f"{summary_title(job).replace(chr(10), '; ')}; margin unit {job.analysis.unit}."),
            html_table(head, rows, [False, False, True, True, True, True]),
        ),  # fmt: skip
        section("Figure", figure(fig_path, "boundaries and areas per design")),
        section(
            "Files",
            paragraph(
                "designs.parquet / designs.csv (one row per design), summary.json; ../job.toml re-runs the study."
            ),
        ),  # fmt: skip
    ]
    return page(f"design study {job.name}", f"cdprlab {summary['cdprlab_version']}", body)


def summarise_designs(job, table: list[dict[str, Any]]) -> dict[str, Any]:
    """The summary of a design study: per design its label, overrides and area / volume."""
    from cdprlab.version import __version__
    from cdprlab.workspace.pose import get_model

    model = get_model(job.robot)
    units = dict(zip(model.names, model.units, strict=True))
    axis_units = [units[a] for a, _ in job.grid.axes]
    q = len(job.grid.axes)
    best = max(table, key=lambda r: r["measure_grid"]) if table else None
    return {
        "name": job.name,
        "robot": job.robot_ref,
        "kind": job.analysis.kind,
        "margin_unit": job.analysis.unit,
        "wrench_set": None if job.analysis.wrench_set is None else job.analysis.wrench_set.describe(),
        "grid": {a: [v[0], v[-1], len(v)] for a, v in job.grid.axes},
        "fixed": dict(job.grid.fixed),
        "measure_name": "area" if q == 2 else "volume",
        "measure_unit": "*".join(axis_units) if len(set(axis_units)) > 1 else f"{axis_units[0]}^{q}",
        "designs": [{k: r[k] for k in ("label", "robot_set", "inside", "measure_grid", "measure_rays")} for r in table],
        "largest": None if best is None else best["label"],
        "cdprlab_version": __version__,
    }
