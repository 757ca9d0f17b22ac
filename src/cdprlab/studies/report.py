"""Products of a study: the metrics table, summary statistics with confidence intervals,
plots and a self-contained HTML page (images inlined as base64).

Confidence intervals are Student-t 95 % intervals of the mean over the completed runs of
a group; paired comparisons (same scenario, two controllers) give the mean difference
with its t-interval and the share of scenarios in which one controller did better.
Everything shown is computed from the rows of the results table.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cdprlab.io import atomic_folder
from cdprlab.studies.spec import Study

# metrics for which a larger value is better (all others: smaller is better)
HIGHER_IS_BETTER = {"tension_min"}


def stats(values: Sequence[float]) -> dict[str, float]:
    """n, mean, std and the t 95 % interval of the mean, median, 5/95 % quantiles, min, max (finite values)."""
    from scipy import stats as st

    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], float)
    n = int(x.size)
    out: dict[str, float] = {"n": n}
    if n == 0:
        return {
            **out,
            **{k: math.nan for k in ("mean", "std", "ci_low", "ci_high", "median", "p05", "p95", "min", "max")},
        }
    mean = float(x.mean())
    std = float(x.std(ddof=1)) if n > 1 else math.nan
    half = float(st.t.ppf(0.975, n - 1) * std / math.sqrt(n)) if n > 1 else math.nan
    out.update(
        mean=mean,
        std=std,
        ci_low=mean - half,
        ci_high=mean + half,
        median=float(np.median(x)),
        p05=float(np.quantile(x, 0.05)),
        p95=float(np.quantile(x, 0.95)),
        min=float(x.min()),
        max=float(x.max()),
    )
    return out


def group_key(row: dict[str, Any], grid_cols: Sequence[str]) -> str:
    parts = [str(row["controller"])]
    parts += [f"{c}={_short(row[c])}" for c in grid_cols if c in row]
    return ", ".join(parts)


def _short(v: Any) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def summarise(rows: list[dict[str, Any]], metrics: Sequence[str], grid_cols: Sequence[str]) -> list[dict[str, Any]]:
    """One summary row per (group, metric): counts of completed and failed runs plus :func:`stats`."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(group_key(r, grid_cols), []).append(r)
    out = []
    for g, members in groups.items():
        done = [r for r in members if r["status"] == "completed"]
        for m in [*metrics, "cost"]:
            out.append(
                {
                    "group": g,
                    "metric": m,
                    "runs": len(members),
                    "failed": len(members) - len(done),
                    **stats([r[m] for r in done]),
                }
            )
    return out


def paired(rows: list[dict[str, Any]], a: str, b: str, metrics: Sequence[str], grid_cols: Sequence[str]):
    """b - a per scenario (same sample and grid point, both completed), per metric."""
    key = lambda r: (r["sample"], *(r.get(c) for c in grid_cols))  # noqa: E731
    ra = {key(r): r for r in rows if r["controller"] == a and r["status"] == "completed"}
    rb = {key(r): r for r in rows if r["controller"] == b and r["status"] == "completed"}
    common = sorted(set(ra) & set(rb), key=str)
    out = []
    for m in [*metrics, "cost"]:
        d = np.array([rb[k][m] - ra[k][m] for k in common], float)
        d = d[np.isfinite(d)]
        better = d > 0 if m in HIGHER_IS_BETTER else d < 0
        out.append(
            {
                "metric": m,
                "reference": a,
                "other": b,
                "pairs": int(d.size),
                "share_other_better": float(better.mean()) if d.size else math.nan,
                **{f"diff_{k}": v for k, v in stats(d.tolist()).items() if k in ("mean", "ci_low", "ci_high")},
            }
        )
    return out


# ---------------------------------------------------------------------------- files


def write_table(rows: list[dict[str, Any]], folder: Path, stem: str) -> None:
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist(rows)
    pq.write_table(table, folder / f"{stem}.parquet")
    pacsv.write_csv(table, folder / f"{stem}.csv")


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return buf.getvalue()


def _figure(*args, **kw):
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt.subplots(*args, **kw)


def plot_distributions(rows, metrics, groups_of, title: str) -> bytes:
    metrics = [*metrics, "cost"]
    cols = 3
    nrow = math.ceil(len(metrics) / cols)
    labels = list(dict.fromkeys(groups_of(r) for r in rows))
    fig, axes = _figure(nrow, cols, figsize=(4.2 * cols, 2.2 + 0.25 * len(labels) * nrow), squeeze=False)
    for ax, m in zip(axes.ravel(), metrics, strict=False):
        data = []
        for g in labels:
            vals = [r[m] for r in rows if groups_of(r) == g and r["status"] == "completed"]
            data.append([v for v in vals if math.isfinite(v)] or [math.nan])
        ax.boxplot(data, orientation="horizontal", tick_labels=labels, showfliers=True, flierprops={"markersize": 2})
        ax.set_title(m, fontsize=9)
        ax.tick_params(labelsize=7)
        ax.locator_params(axis="x", nbins=5)
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[len(metrics) :]:
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _png(fig)


def alpha_of(row: dict[str, Any]) -> float:
    if "controller.alpha" in row and row["controller.alpha"] is not None:
        return float(row["controller.alpha"])
    ov = json.loads(row.get("overrides", "{}"))
    return float(ov.get("controller.alpha", math.nan))


def plot_alpha_cost(rows, base_alpha: float, title: str) -> bytes | None:
    pts = [(alpha_of(r), r["cost"]) for r in rows]
    pts = [(a if math.isfinite(a) else base_alpha, c) for a, c in pts]
    alphas = sorted({a for a, _ in pts if math.isfinite(a)})
    if len(alphas) < 2:
        return None
    fig, ax = _figure(figsize=(6, 3.6))
    x = np.array([a for a, _ in pts])
    y = np.array([c for _, c in pts])
    ax.scatter(x, y, s=4, alpha=0.3, color="0.5", label="runs")
    means = [stats(y[x == a].tolist()) for a in alphas]
    ax.errorbar(
        alphas,
        [m["mean"] for m in means],
        yerr=[[m["mean"] - m["ci_low"] if m["n"] > 1 else 0 for m in means],
              [m["ci_high"] - m["mean"] if m["n"] > 1 else 0 for m in means]],
        fmt="o-", color="C0", capsize=3, label="mean, 95 % CI",
    )  # fmt: skip
    ax.set_xlabel("alpha")
    ax.set_ylabel("cost")
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    return _png(fig)


def worst_cases(study: Study, rows, folder: Path) -> tuple[list[dict[str, Any]], bytes | None]:
    """Re-run the worst runs of each controller, keep their time series, plot their errors."""
    from cdprlab.batch import derive, simulate_checked
    from cdprlab.errors import CdprlabError

    if study.worst is None or study.worst.count == 0:
        return [], None
    m = study.worst.metric
    sign = 1.0 if m in HIGHER_IS_BETTER else -1.0
    picked = []
    for ctrl in dict.fromkeys(r["controller"] for r in rows):
        done = [r for r in rows if r["controller"] == ctrl and r["status"] == "completed" and math.isfinite(r[m])]
        done.sort(key=lambda r: sign * r[m])
        picked += done[: study.worst.count]
    out = []
    series = []
    for r in picked:
        try:
            exp = derive(study.base_ref, json.loads(r["overrides"]), int(r["seed"]))
            res = simulate_checked(exp)
        except CdprlabError as exc:  # pragma: no cover - the run completed once
            out.append({"run": r["run"], "controller": r["controller"], m: r[m], "reproduced": False, "note": str(exc)})
            continue
        again = res.metrics()[m]
        res.write(folder / "worst" / f"run-{r['run']:06d}")
        out.append(
            {
                "run": r["run"],
                "controller": r["controller"],
                "sample": r["sample"],
                m: r[m],
                "rerun": again,
                "reproduced": bool(math.isclose(again, r[m], rel_tol=1e-9, abs_tol=1e-15)),
                "folder": f"worst/run-{r['run']:06d}",
            }
        )
        series.append((r, res))
    if not series:
        return out, None
    fig, ax = _figure(figsize=(7, 3.6))
    for r, res in series:
        rho = np.hypot(*(res.Xd[:, :2] - res.X[:, :2]).T)
        ax.plot(res.t, rho * 1000, lw=0.8, label=f"run {r['run']} ({r['controller']})")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("position error (mm)")
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(f"worst {study.worst.count} runs of each controller by {m}", fontsize=10)
    return out, _png(fig)


# ---------------------------------------------------------------------------- HTML


def _html_table(rows: list[dict[str, Any]], cols: Sequence[str] | None = None, digits: int = 4) -> str:
    if not rows:
        return "<p><em>none</em></p>"
    cols = list(cols or rows[0].keys())
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in cols)
    body = []
    for r in rows:
        cells = []
        for c in cols:
            v = r.get(c, "")
            text = f"{v:.{digits}g}" if isinstance(v, float) else str(v)
            cells.append(f"<td>{html.escape(text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _img(png: bytes | None, alt: str) -> str:
    if png is None:
        return ""
    data = base64.b64encode(png).decode()
    return f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}"/><figcaption>{html.escape(alt)}</figcaption></figure>'  # noqa: E501


CSS = """body{font-family:Georgia,serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
h1,h2{font-family:Helvetica,Arial,sans-serif}table{border-collapse:collapse;font-size:12px;margin:1em 0}
td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}th{background:#eee}
figure{margin:1em 0}img{max-width:100%}figcaption{font-size:12px;color:#555}
pre{background:#f6f6f6;padding:.6em;font-size:11px;overflow-x:auto}"""


def _page(title: str, parts: list[str]) -> str:
    return (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
        f"<style>{CSS}</style></head><body>{''.join(parts)}</body></html>\n"
    )


def _study_text(study: Study) -> str:
    try:
        return Path(study.source).read_text()
    except OSError:
        return ""


def _counts(rows) -> list[dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for r in rows:
        c = out.setdefault(r["controller"], {"controller": r["controller"], "runs": 0})
        c["runs"] += 1
        c[r["status"]] = c.get(r["status"], 0) + 1
    keys = ["controller", "runs", *sorted({k for c in out.values() for k in c} - {"controller", "runs"})]
    return [{k: c.get(k, 0) for k in keys} for c in out.values()]


def _wall(rows) -> str:
    w = np.array([r["wall_time"] for r in rows], float)
    med, top = np.median(w) * 1e3, w.max() * 1e3
    return f"wall time per run (in its worker, incl. setup): median {med:.1f} ms, max {top:.1f} ms"


def _base_alpha(study: Study) -> float:
    from cdprlab.batch import load_base

    return float(getattr(load_base(study.base_ref).controller, "alpha", math.nan))


def write_study_report(study: Study, rows: list[dict[str, Any]], folder: Path) -> Path:
    """metrics table, summary (CSV + JSON), worst cases, figures and report.html in ``folder`` (atomically)."""
    grid_cols = [c for c in rows[0] if any(c == k or c.startswith(k + "[") for k in study.grid)] if rows else []
    with atomic_folder(folder) as tmp:
        tmp.chmod(0o755)  # mkdtemp makes it private
        write_table(rows, tmp, "metrics")
        summary = summarise(rows, study.metrics, grid_cols)
        write_table(summary, tmp, "summary")
        names = [c.name for c in study.controllers]
        comparisons = []
        if len(names) > 1:
            for other in names[1:]:
                comparisons += paired(rows, names[0], other, study.metrics, grid_cols)
        worst, worst_png = worst_cases(study, rows, tmp)
        failures = [r for r in rows if r["status"] != "completed"]
        counts = _counts(rows)
        info = {
            "study": study.name,
            "kind": study.kind,
            "runs": len(rows),
            "failed": len(failures),
            "counts": counts,
            "summary": summary,
            "paired": comparisons,
            "worst": worst,
        }
        (tmp / "summary.json").write_text(json.dumps(info, indent=2, default=float) + "\n")
        groups_of = lambda r: group_key(r, grid_cols)  # noqa: E731
        dist_png = plot_distributions(rows, study.metrics, groups_of, f"{study.name}: metric distributions")
        alpha_png = plot_alpha_cost(rows, _base_alpha(study), f"{study.name}: alpha against cost")
        figs = tmp / "figures"
        figs.mkdir()
        for name, png in (("distributions", dist_png), ("alpha_cost", alpha_png), ("worst", worst_png)):
            if png is not None:
                (figs / f"{name}.png").write_bytes(png)
        cols = ["group", "metric", "runs", "failed", "n", "mean", "ci_low", "ci_high", "std", "median", "p05", "p95"]
        parts = [
            f"<h1>{html.escape(study.name)}</h1><p>{html.escape(study.description)}</p>",
            f"<p>{len(rows)} runs ({len(failures)} failed or not completed); {html.escape(_wall(rows))}. "
            "Intervals: Student-t 95 % interval of the mean over the completed runs.</p>",
            "<h2>Runs</h2>",
            _html_table(counts),
            "<h2>Summary statistics</h2>",
            _html_table(summary, cols),
        ]
        if comparisons:
            parts += [
                f"<h2>Paired comparison against {html.escape(names[0])}</h2>",
                "<p>Per scenario (same sampled plant, disturbance and seed): difference other minus reference, "
                "its 95 % interval, and the share of scenarios in which the other controller did better.</p>",
                _html_table(comparisons),
            ]
        parts += [_img(dist_png, "distribution of each metric per controller"), _img(alpha_png, "alpha against cost")]
        if worst:
            parts += ["<h2>Worst cases</h2>", _html_table(worst), _img(worst_png, "position error of the worst runs")]
        if failures:
            parts += [
                "<h2>Failed runs</h2>",
                _html_table(failures[:50], ["run", "controller", "sample", "status", "message"]),
            ]
        parts += ["<h2>Study file</h2>", f"<pre>{html.escape(_study_text(study))}</pre>"]
        (tmp / "report.html").write_text(_page(study.name, parts))
    return folder


def plot_cost_curves(history: dict[str, list[dict[str, Any]]]) -> bytes:
    fig, ax = _figure(figsize=(7, 3.8))
    for i, (name, hist) in enumerate(history.items()):
        c = np.array([h["cost"] for h in hist])
        ax.scatter(np.arange(c.size), c, s=6, alpha=0.4, color=f"C{i}")
        ax.plot(np.minimum.accumulate(c), color=f"C{i}", lw=1.5, label=f"{name}: best so far")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("mean cost over the tuning scenarios")
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title("CMA-ES cost over evaluations", fontsize=10)
    return _png(fig)


def write_tune_report(study: Study, rows, best, history, folder: Path) -> Path:
    valid = [r for r in rows if r["phase"] == "validation"]
    tuning = [r for r in rows if r["phase"] == "tune"]
    with atomic_folder(folder) as tmp:
        tmp.chmod(0o755)  # mkdtemp makes it private
        write_table(rows, tmp, "metrics")
        curve = [
            {"controller": name, "evaluation": h["evaluation"], "generation": h["generation"], "cost": h["cost"],
             **{k: json.dumps(v) if isinstance(v, list) else v for k, v in h["params"].items()}}
            for name, hist in history.items() for h in hist
        ]  # fmt: skip
        write_table(curve, tmp, "cost_curve")
        summary = summarise(valid, study.metrics, [])
        write_table(summary, tmp, "summary")
        variants = list(dict.fromkeys(r["controller"] for r in valid))
        tuned = [v for v in variants if v.endswith(" tuned")]
        comparisons = []
        for other in tuned[1:]:
            comparisons += paired(valid, tuned[0], other, study.metrics, [])
        for c in study.controllers:
            if f"{c.name} initial" in variants:
                comparisons += paired(valid, f"{c.name} initial", f"{c.name} tuned", study.metrics, [])
        info = {
            "study": study.name,
            "kind": "tune",
            "runs": len(rows),
            "tuning_runs": len(tuning),
            "validation_runs": len(valid),
            "best": best,
            "summary": summary,
            "paired": comparisons,
        }
        (tmp / "summary.json").write_text(json.dumps(info, indent=2, default=float) + "\n")
        curve_png = plot_cost_curves(history)
        dist_png = plot_distributions(valid, study.metrics, lambda r: r["controller"], "validation scenarios")
        alpha_png = plot_alpha_cost(tuning, _base_alpha(study), "alpha against cost (tuning evaluations)")
        figs = tmp / "figures"
        figs.mkdir()
        for name, png in (("cost_curve", curve_png), ("validation", dist_png), ("alpha_cost", alpha_png)):
            if png is not None:
                (figs / f"{name}.png").write_bytes(png)
        best_rows = [
            {
                "controller": name,
                "best cost": b["cost"],
                "at evaluation": b["evaluation"],
                "evaluations": b["evaluations"],
                **{f"tuned {k}": _fmt_value(v) for k, v in b["params"].items()},
                **{f"fixed {k}": _fmt_value(v) for k, v in b["fixed"].items()},
                **{f"initial {k}": _fmt_value(v) for k, v in b["initial"].items()},
            }
            for name, b in best.items()
        ]
        cols = ["group", "metric", "runs", "failed", "n", "mean", "ci_low", "ci_high", "std", "median", "p05", "p95"]
        assert study.tune is not None
        parts = [
            f"<h1>{html.escape(study.name)}</h1><p>{html.escape(study.description)}</p>",
            f"<p>CMA-ES with the same budget ({study.tune.budget} evaluations, population {study.tune.popsize}) "
            f"and the same {study.tune.scenarios} tuning scenarios for every controller; validation on "
            f"{study.tune.validation} fresh scenarios. {len(rows)} runs; {html.escape(_wall(rows))}.</p>",
            "<h2>Best parameters</h2>",
            _html_table(best_rows),
            _img(curve_png, "cost over evaluations (dots) and best so far (lines)"),
            "<h2>Validation on fresh scenarios</h2>",
            _html_table(summary, cols),
        ]
        if comparisons:
            parts += ["<h2>Paired comparisons on the validation scenarios</h2>", _html_table(comparisons)]
        parts += [
            _img(dist_png, "distribution of each metric over the validation scenarios"),
            _img(alpha_png, "alpha against cost over the tuning evaluations"),
            "<h2>Study file</h2>",
            f"<pre>{html.escape(_study_text(study))}</pre>",
        ]
        (tmp / "report.html").write_text(_page(study.name, parts))
    return folder


def _fmt_value(v: Any) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(f"{x:.4g}" for x in v) + "]"
    return f"{v:.4g}" if isinstance(v, float) else str(v)
