"""``cdprlab reproduce paper``: Cases I and II with and without disturbance, sweeps, animation, report.

Every run shares the presets' seed and the user's overrides; each main run writes its
resolved ``experiment.toml`` and time series under ``runs/<name>``, so the same command
gives the same numbers and any run can be repeated with ``cdprlab run``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rich.console import Console

from cdprlab import assumptions as assumptions_register
from cdprlab.control import FractionalSMC
from cdprlab.errors import ConfigError
from cdprlab.io import atomic_folder
from cdprlab.report import findings as fnd
from cdprlab.report import html as H
from cdprlab.report import page as P
from cdprlab.report.runs import CASES, CONDITIONS, build_experiment, flat_settings
from cdprlab.report.sweeps import AlphaSweep, GainSweep, alpha_sweep, gain_sweep
from cdprlab.version import __version__

# the sweeps: factors of the resolved Lambda0 and K0, and the orders
LAMBDA_FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0)
K_FACTORS = (0.5, 0.75, 1.0, 1.5, 2.0)
ALPHAS = tuple(round(0.5 + 0.05 * i, 2) for i in range(11))
QUICK_LAMBDA_FACTORS = (1.0, 2.0)
QUICK_K_FACTORS = (1.0, 2.0)
QUICK_ALPHAS = (0.8, 1.0)
ANIMATION_FPS = 20.0
QUICK_ANIMATION = {"fps": 10.0, "duration": 1.0}

TABLE_METRICS: tuple[tuple[str, str, float], ...] = (
    ("rmse", "RMSE (mm)", 1e3),
    ("rmse_tracking", "RMSE, t >= 2 s (mm)", 1e3),
    ("rmse_phi", "RMSE φ (mrad)", 1e3),
    ("max_error", "max error (mm)", 1e3),
    ("max_error_tracking", "max error, t >= 2 s (mm)", 1e3),
    ("iae", "IAE (mm s)", 1e3),
    ("settling_time", "settling time (s)", 1.0),
    ("chattering", "chattering (N m)", 1.0),
    ("effort", "effort (N² m² s)", 1.0),
    ("hf_share", "HF share (%)", 100.0),
    ("tension_min", "min tension (N)", 1.0),
    ("tension_max", "max tension (N)", 1.0),
)
COUNTERS = (
    ("slack_samples", "slack samples"),
    ("infeasible_steps", "infeasible allocations"),
    ("saturated_steps", "saturated steps"),
    ("over_tension_substeps", "over-tension substeps"),
    ("events", "events recorded"),
)


@dataclass
class MainRun:
    key: str  # e.g. "case1-disturbed"
    case: str  # "Case I"
    preset: str
    condition: str  # "with disturbance"
    result: Any

    @property
    def label(self) -> str:
        return f"{self.case} (α = {self.alpha:g}), {self.condition}"

    @property
    def alpha(self) -> float:
        return float(self.result.experiment.controller.alpha)


@dataclass
class Reproduction:
    """Everything the report shows; computed by reproduce(), consumed by the writers."""

    overrides: dict[str, Any]
    quick: bool
    runs: dict[str, MainRun] = field(default_factory=dict)
    conditions: dict[str, dict[str, Any]] = field(default_factory=dict)
    gains: GainSweep | None = None
    orders: AlphaSweep | None = None
    sensing: list[dict[str, Any]] = field(default_factory=list)  # cdprlab.sensing_comparison.compare rows
    files: dict[str, list[Path]] = field(default_factory=dict)
    started: float = 0.0
    date: str = ""

    def run(self, case: str, condition: str) -> MainRun:
        return self.runs[f"{case}-{condition}"]


def _check_experiments(overrides: dict[str, Any]) -> None:
    """Build every main experiment first so that a bad override fails before any work."""
    for _key, preset, _label in CASES:
        for _ckey, _clabel, cond in CONDITIONS:
            exp = build_experiment(preset, {**overrides, **cond})
            if not isinstance(exp.controller, FractionalSMC):
                raise ConfigError(
                    "--set",
                    "controller.type",
                    f"the reproduction compares the paper's fosmc controllers; got {exp.controller.type!r}"  # type: ignore[attr-defined]
                    " (use `cdprlab run` for other controllers)",
                )


def reproduce(
    out: Path,
    overrides: dict[str, Any] | None = None,
    quick: bool = False,
    console: Console | None = None,
    workers: int = 1,
) -> Path:
    """Run the reproduction into ``out`` (written atomically) and return the folder.

    ``overrides`` (dotted keys) apply to every run; ``quick`` uses tiny sweeps and a short
    animation; ``workers`` > 1 runs the sweeps on the studies' Dask LocalCluster of that many processes.
    """
    from cdprlab.checks import paper_conditions
    from cdprlab.simulation import simulate

    out = Path(out)
    overrides = dict(overrides or {})
    rep = Reproduction(overrides=overrides, quick=quick, started=time.perf_counter())
    rep.date = P.now()
    _check_experiments(overrides)
    lam_f, k_f = (QUICK_LAMBDA_FACTORS, QUICK_K_FACTORS) if quick else (LAMBDA_FACTORS, K_FACTORS)
    alphas = QUICK_ALPHAS if quick else ALPHAS
    n_gain = 2 * len(lam_f) * len(k_f)
    n_alpha = len(CONDITIONS) * len(alphas)
    progress = P.progress_bar(console)
    with atomic_folder(out) as tmp, progress:
        t_main = progress.add_task("main runs", start=False, total=len(CASES) * len(CONDITIONS))
        t_gain = progress.add_task("gain sweep", start=False, total=n_gain)
        t_alpha = progress.add_task("order sweep", start=False, total=n_alpha)
        t_sens = progress.add_task("encoders + drives", start=False, total=1)
        t_fig = progress.add_task("figures", start=False, total=7)
        t_anim = progress.add_task("animation", start=False, total=2)
        t_rep = progress.add_task("tables and report", start=False, total=1)

        progress.start_task(t_main)
        for key, preset, case in CASES:
            for ckey, clabel, cond in CONDITIONS:
                exp = build_experiment(preset, {**overrides, **cond})
                result = simulate(exp, check=True)
                paper_conditions(exp, result)  # kept in result.info for the run's summary.json
                run = MainRun(f"{key}-{ckey}", case, preset, clabel, result)
                rep.runs[run.key] = run
                result.write(tmp / "runs" / run.key)
                progress.advance(t_main)
            disturbed = rep.run(key, "disturbed").result
            rep.conditions[case] = paper_conditions(disturbed.experiment, disturbed)

        presets = [p for _k, p, _c in CASES]
        progress.start_task(t_gain)
        rep.gains = gain_sweep(presets, overrides, lam_f, k_f, workers, P.advancer(progress, t_gain))
        progress.start_task(t_alpha)
        rep.orders = alpha_sweep(CASES[-1][1], overrides, alphas, CONDITIONS, workers, P.advancer(progress, t_alpha))

        progress.start_task(t_sens)
        from cdprlab.sensing_comparison import compare  # both cases on encoders and drives (docs/sensing.md)

        labels = [(p, f"{c} (α = {rep.run(k, 'disturbed').alpha:g})") for k, p, c in CASES]
        rep.sensing = compare(cases=labels, overrides=overrides)
        progress.advance(t_sens)

        progress.start_task(t_fig)
        rep.files["figures"] = _figures(rep, tmp / "figures", P.advancer(progress, t_fig))
        progress.start_task(t_anim)
        rep.files["animation"] = _animation(rep, tmp, quick, P.advancer(progress, t_anim))
        progress.start_task(t_rep)
        rep.files["tables"] = _tables(rep, tmp)
        (tmp / "report.html").write_text(render(rep, tmp, out))
        progress.advance(t_rep)
    if console is not None:
        console.print(
            f"[bold]{out}[/bold]: report.html, comparison.csv/.md, sensing.csv, figures/ (PNG + PDF), animation, "
            "sweeps/, runs/"
        )
        for name in sorted((out / "figures").glob("*.png")):
            console.print(f"  figure: {name}")
    return out


# ----------------------------------------------------------------- outputs


def _figures(rep: Reproduction, folder: Path, advance: Callable[[], None]) -> list[Path]:
    from cdprlab.report import figures as F

    folder.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    for number, (key, _preset, _case) in enumerate(CASES, start=1):
        for ckey, _clabel, _cond in CONDITIONS:
            run = rep.run(key, ckey)
            stem = f"fig{number}_{key}" + ("" if ckey == "disturbed" else f"_{ckey}")
            title = f"Fig. {number}: {run.label}"
            files += F.save_figure(F.plot_paper_figure(run.result, title=title), folder / stem)
            advance()
    ax = F.plot_error_comparison({r.label: r.result for r in rep.runs.values()})
    files += F.save_figure(ax.figure, folder / "error_comparison")  # type: ignore[arg-type]
    advance()
    assert rep.gains is not None and rep.orders is not None
    files += F.save_figure(
        F.plot_gain_sweep(
            rep.gains, title="gain sweep with disturbance (* = a slack cable or an infeasible allocation)"
        ),
        folder / "gain_sweep",
    )
    advance()
    files += F.save_figure(F.plot_alpha_sweep(rep.orders), folder / "alpha_sweep")
    advance()
    return files


def _animation(rep: Reproduction, folder: Path, quick: bool, advance: Callable[[], None]) -> list[Path]:
    from cdprlab.report.animation import animate, ffmpeg_available

    run = rep.run(CASES[-1][0], "disturbed")
    opts: dict[str, Any] = dict(QUICK_ANIMATION) if quick else {"fps": ANIMATION_FPS}
    files = [animate(run.result, folder / "animation.gif", title=run.label, **opts)]
    advance()
    if ffmpeg_available() and not quick:
        files.append(animate(run.result, folder / "animation.mp4", title=run.label, **opts))
    advance()
    return files


def comparison_rows(rep: Reproduction) -> list[dict[str, Any]]:
    """One row per case and condition: the metrics (SI units) and the event counts."""
    rows = []
    for run in rep.runs.values():
        m = run.result.metrics()
        row: dict[str, Any] = {
            "case": run.case,
            "preset": run.preset,
            "alpha": run.alpha,
            "condition": run.condition,
            "status": run.result.status,
        }
        row.update({k: m[k] for k, _n, _s in TABLE_METRICS})
        row.update({k: run.result.counters[k] for k, _n in COUNTERS})
        rows.append(row)
    return rows


def _display_rows(rep: Reproduction, counters: bool = True) -> tuple[list[str], list[list[str]]]:
    header = ["case", "α", "condition", "status"] + [n for _k, n, _s in TABLE_METRICS]
    if counters:
        header += [n for _k, n in COUNTERS]
    rows = []
    for r in comparison_rows(rep):
        cells = [r["case"], f"{r['alpha']:g}", r["condition"], r["status"]]
        cells += [_num(r[k] * s) for k, _n, s in TABLE_METRICS]
        if counters:
            cells += [str(r[k]) for k, _n in COUNTERS]
        rows.append(cells)
    return header, rows


def _num(x: float) -> str:
    return f"{x:,.0f}" if abs(x) >= 1e4 else f"{x:.4g}"


def _tables(rep: Reproduction, folder: Path) -> list[Path]:
    csv_path = P.write_csv(comparison_rows(rep), folder / "comparison.csv")
    header, disp = _display_rows(rep)
    md_path = folder / "comparison.md"
    md_path.write_text(
        f"# Cases I and II with and without disturbance (cdprlab {__version__}, {rep.date})\n\n"
        + P.markdown_table(header, disp)
        + "\n\nSI units scaled as in the header; raw values in comparison.csv.\n"
    )
    sweeps = folder / "sweeps"
    sweeps.mkdir(exist_ok=True)
    assert rep.gains is not None and rep.orders is not None
    files = [
        csv_path,
        md_path,
        rep.gains.write_csv(sweeps / "gain_sweep.csv"),
        rep.orders.write_csv(sweeps / "alpha_sweep.csv"),
    ]
    if rep.sensing:
        from cdprlab.report.sensing import write_csv

        files.append(write_csv(rep.sensing, folder / "sensing.csv"))
    cond_path = folder / "conditions.json"
    cond_path.write_text(json.dumps(rep.conditions, indent=2, default=float) + "\n")
    files.append(cond_path)
    return files


# ----------------------------------------------------------------- the report


def all_findings(rep: Reproduction) -> list[fnd.Finding]:
    (k1, _p1, n1), (k2, _p2, n2) = CASES
    name1 = f"{n1} (α = {rep.run(k1, 'disturbed').alpha:g})"
    name2 = f"{n2} (α = {rep.run(k2, 'disturbed').alpha:g})"
    out = [
        fnd.paper_claim(
            rep.run(k1, "disturbed").result.metrics(), rep.run(k2, "disturbed").result.metrics(), name1, name2
        )
    ]
    for ckey, clabel, _cond in CONDITIONS:
        out += fnd.compare_cases(
            rep.run(k1, ckey).result.metrics(), rep.run(k2, ckey).result.metrics(), name1, name2, clabel
        )
    for key, _p, case in CASES:
        out.append(
            fnd.disturbance_effect(
                rep.run(key, "disturbed").result.metrics(), rep.run(key, "undisturbed").result.metrics(), case
            )
        )
    robot = rep.run(k1, "disturbed").result.experiment.robot
    out += fnd.tension_findings(
        {r.label: (r.result.metrics(), r.result.counters) for r in rep.runs.values()}, robot.tension_min
    )
    for r in rep.runs.values():
        if r.result.status != "completed":
            out.append(fnd.Finding(f"{r.label}: {r.result.message}.", "warning"))
    out += fnd.condition_findings(rep.conditions)
    if rep.gains is not None:
        out += fnd.gain_sweep_findings(rep.gains)
    if rep.orders is not None:
        out += fnd.alpha_sweep_findings(rep.orders)
    return out


def render(rep: Reproduction, folder: Path, out: Path | None = None) -> str:
    """The report page; images are read from ``folder`` and embedded; ``out`` is the folder named in the command."""
    out = folder if out is None else out
    figs = folder / "figures"
    (k1, _p1, n1), (k2, _p2, n2) = CASES
    first = rep.run(k1, "disturbed").result.experiment
    cmd = P.command("paper", out, rep.overrides, rep.quick)
    meta = P.meta(rep.date, first.simulation.seed, rep.quick, rep.started, cmd)
    found = all_findings(rep)
    body = []
    body.append(
        H.section(
            "Summary",
            H.paragraph(
                "A reproduction of Section IV of Ansari and Siavashi, “A Fractional-Order Sliding Mode Controller "
                "Design for Cable-Driven Parallel Robots”: the planar four-cable robot of Table 1 tracks a circle "
                f"under the integer-order SMC ({n1}, α = 1) and the fractional-order SMC ({n2}, α = 0.8 in the paper), "
                "with and without disturbance, plus sweeps of the gains and of the order. Every sentence below is "
                "generated by comparing the computed numbers."
            ),
            P.overrides_paragraph(
                rep.overrides, "No overrides: the presets paper-case1 and paper-case2 as shipped.", P.value
            ),
            "<h3>What the numbers show</h3>",
            H.findings_list([f for f in found if f.kind != "not-better"]),
            "<h3>Where the fractional controller is not better</h3>",
            H.findings_list([f for f in found if f.kind == "not-better"])
            if any(f.kind == "not-better" for f in found)
            else H.paragraph(
                "On every compared metric the fractional controller is better by more than the 1 % tie band."
            ),
            H.paragraph(f"Values within {fnd.TIE * 100:g} % of each other are called “about the same”."),
            anchor="summary",
        )
    )
    parts = []
    for number, (key, _p, _case) in enumerate(CASES, start=1):
        run = rep.run(key, "disturbed")
        parts.append(
            H.figure(
                figs / f"fig{number}_{key}.png",
                f"Fig. {number} (as the paper's Fig. {number}): {run.label}. (a) desired and actual path, "
                "(b) tracking errors, (c) cable tensions with t_min and t_max, (d) actuator torques at the drum.",
            )
        )
    parts.append(H.figure(figs / "error_comparison.png", "Position error of the four runs (log scale)."))
    for number, (key, _p, _case) in enumerate(CASES, start=1):
        run = rep.run(key, "undisturbed")
        parts.append(H.figure(figs / f"fig{number}_{key}_undisturbed.png", f"As Fig. {number}, {run.label}."))
    body.append(H.section("Figures", *parts, anchor="figures"))

    header, rows = _display_rows(rep, counters=False)
    body.append(
        H.section(
            "Comparison table",
            H.paragraph("One row per case and condition (comparison.csv has the values in SI units)."),
            H.table(header, rows, numeric=[False, True, False, False] + [True] * (len(header) - 4)),
            "<h3>Event counts</h3>",
            H.table(
                ["run", "status", "slack samples", "infeasible allocations", "saturated steps", "events by kind"],
                [
                    [
                        r.label,
                        r.result.message,
                        r.result.counters["slack_samples"],
                        r.result.counters["infeasible_steps"],
                        r.result.counters["saturated_steps"],
                        P.event_kinds(r.result.events),
                    ]
                    for r in rep.runs.values()
                ],
                numeric=[False, False, True, True, True, False],
            ),
            anchor="tables",
        )
    )
    body.append(H.section("The paper's conditions", _conditions_table(rep), anchor="conditions"))
    body.append(_sweep_section(rep, figs))
    anim = [p for p in rep.files.get("animation", []) if p.suffix == ".gif"]
    if anim:
        run = rep.run(k2, "disturbed")
        body.append(
            H.section(
                "Animation",
                H.figure(
                    anim[0],
                    f"{run.label}: frame and anchors, cables coloured by tension, platform, "
                    "desired path (dashed) and traced path (red).",
                ),
                H.paragraph(
                    "animation.gif"
                    + (" and animation.mp4" if any(p.suffix == ".mp4" for p in rep.files["animation"]) else "")
                    + " in the output folder."
                ),
                anchor="animation",
            )
        )
    if rep.sensing:
        body.append(_sensing_section(rep))
    from cdprlab.report.frequency import frequency_section  # the frequency-domain section (docs/fotf.md)

    body.append(frequency_section(rep.run(k2, "disturbed").result.experiment, figs))
    body.append(_settings_section(rep))
    body.append(_assumptions_section(rep))
    body.append(
        P.files_section(
            folder,
            "runs/<name>/ holds each main run's time series, events, metrics and its resolved experiment.toml; "
            "`cdprlab run runs/<name>/experiment.toml --out DIR` repeats it. comparison.csv/.md, sweeps/*.csv, "
            "conditions.json and figures/ (PNG and PDF) are beside this page.",
            "To change a setting for every run: cdprlab reproduce paper --set key=value (e.g. --set "
            "controller.alpha=0.7 or --set uncertainty.mass_scale=1.5); for one run, edit a TOML file "
            "and use cdprlab run.",
        )
    )
    return H.page("cdprlab: reproduction of the fractional-order SMC paper", meta, body)


def _conditions_table(rep: Reproduction) -> str:
    rows = []
    for case, cond in rep.conditions.items():
        if not cond:
            continue
        sw, mt = cond["switching_gain_43"], cond["matignon_48"]
        per = ", ".join(f"{k} {v:.3g}" for k, v in sw["delta_per_axis"].items())
        if "delta_max_observed" in sw:
            seen = ", ".join(f"{k} {v:.3g}" for k, v in sw["delta_per_axis_observed"].items())
            rows.append(
                [
                    case,
                    "(43) λ_min(K) > Δ_max, Δ observed in the run",
                    f"λ_min(K) = {sw['lambda_min_K']:.4g}",
                    f"Δ_max = {sw['delta_max_observed']:.4g} (per axis: {seen})",
                    "yes" if sw["satisfied"] else "no",
                ]
            )
        rows.append(
            [
                case,
                "(43) λ_min(K) > Δ_max, Δ estimated before the run",
                f"λ_min(K) = {sw['lambda_min_K']:.4g}",
                f"Δ_max ≈ {sw['delta_max_estimate']:.4g} (per axis: {per})",
                "yes" if sw["satisfied_estimate"] else "no",
            ]
        )
        rows.append(
            [
                case,
                "(48) |arg λ_i(−Λ)| > απ/2",
                f"min |arg| = {mt['min_abs_arg']:.4g} rad",
                f"απ/2 = {mt['bound']:.4g} rad",
                "yes" if mt["satisfied"] else "no",
            ]
        )
    note = next((c["switching_gain_43"]["note"] for c in rep.conditions.values() if c), "")
    return H.table(["case", "condition", "left side", "right side", "holds"], rows) + (
        H.paragraph(f"Δ: {note}.") if note else ""
    )


def _join(values) -> str:
    return ", ".join(f"{v:g}" for v in values)


def _sweep_section(rep: Reproduction, figs: Path) -> str:
    assert rep.gains is not None and rep.orders is not None
    g, o = rep.gains, rep.orders
    gain_f = fnd.gain_sweep_findings(g)
    order_f = fnd.alpha_sweep_findings(o)
    return H.section(
        "Sweeps",
        H.paragraph(
            f"Gains “under varying gain parameters”: Λ = f_Λ Λ0 with f_Λ ∈ {{{_join(g.lambda_factors)}}} and "
            f"K = f_K K0 with f_K ∈ {{{_join(g.k_factors)}}} (Λ0 = {g.lambda0_label}, K0 = {g.k0_label}), "
            f"for α = {_join(g.alphas)}, with disturbance. Cells marked * had a slack cable or an "
            "infeasible allocation. The sweep runs skip the pre-run path check (it depends only on robot, path and "
            "duration, which the main runs checked)."
        ),
        H.figure(
            figs / "gain_sweep.png",
            "RMSE and chattering index over the gain grid; the right column is the ratio fractional / integer.",
        ),
        H.findings_list(gain_f),
        H.paragraph(
            f"Order: α ∈ {{{_join(o.alphas)}}} at Λ = {o.lambda_label}, K = {o.k_label}, with and without disturbance."
        ),
        H.figure(figs / "alpha_sweep.png", "RMSE, chattering index and lowest tension against α."),
        H.findings_list(order_f),
        anchor="sweeps",
    )


def _settings_section(rep: Reproduction) -> str:
    (k1, _p1, n1), (k2, _p2, n2) = CASES
    e1 = rep.run(k1, "disturbed").result.experiment
    robot = e1.robot
    robot_rows = [
        ["mass m", f"{robot.mass:g} kg"],
        ["inertia I_z", f"{robot.inertia:g} kg m²"],
        ["gear ratio N", f"{robot.gear_ratio:g}"],
        ["drum radius r", f"{robot.drum_radius:g} m"],
        ["gravity", f"{P.value(list(robot.gravity))} m/s²"],
        ["anchors a_i", P.value([list(a) for a in robot.anchors]) + " m"],
        ["attachments b_i", P.value([list(b) for b in robot.attachments]) + " m (platform frame)"],
        ["tension bounds", f"[{robot.tension_min:g}, {robot.tension_max:g}] N"],
        ["actuator inertia I_m (drum side)", f"{robot.actuator_inertia:g} kg m²"],
        ["actuator damping D (drum side)", f"{robot.actuator_damping:g} N m s/rad"],
        ["drum torque limit", f"{robot.drum_torque_limit:g} N m"],
    ]
    settings = {r.key: flat_settings(r.result.experiment) for r in rep.runs.values()}
    keys = [k for k in settings[f"{k1}-disturbed"] if not k.startswith("robot.")]
    runs = list(rep.runs.values())
    rows = [[k] + [P.value(settings[r.key].get(k, "")) for r in runs] for k in keys]
    return H.section(
        "Robot and experiment settings",
        H.paragraph(
            "The nominal robot (the controller's model); the true plant differs by the [uncertainty] scales. "
            f"Preset {e1.robot_base!r}."
        ),
        H.table(["quantity", "value"], robot_rows),
        "<details><summary>Every resolved setting of the four runs</summary>",
        H.table(["key"] + [r.label for r in runs], rows),
        "</details>",
        anchor="settings",
    )


def _assumptions_section(rep: Reproduction) -> str:
    return P.assumptions_section(
        rep,
        assumptions_register.load(),
        "Assumptions: what the paper does not fix",
        "From the project's assumptions register (cdprlab.assumptions, docs/assumptions.md). The last column is "
        "read from the resolved experiments of this run, so an override shows here.",
        "resolved in this run",
    )


def _sensing_section(rep: Reproduction) -> str:
    from cdprlab.report.sensing import section
    from cdprlab.sensing_comparison import ENCODER_PRESET

    durations = sorted({f"{r.result.experiment.simulation.duration:g}" for r in rep.runs.values()})
    note = (
        f"Both cases with disturbance, as in the comparison table, run twice more: on the true state with ideal "
        f"drives (the presets as they are) and with the [sensing] and [drives] sections of the preset "
        f"{ENCODER_PRESET} (docs/sensing.md; its values and their sources are in the assumptions table), for "
        f"{' / '.join(durations)} s each, the same duration as the main runs, with the same overrides. "
        "python -m cdprlab.sensing_comparison gives the same table for the presets as shipped."
    )
    return section(rep.sensing, note)
