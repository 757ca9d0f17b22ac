"""``cdprlab reproduce cables``: how cables that stretch and sag change FO-SMC and SMC (issue 13).

Runs the cases of :mod:`cdprlab.cable_comparison` (IPAnema 3's helix on ideal and on elastic Dyneema
cables; CoGiRo's pick on ideal, hefty and catenary steel cables), each under the presets' FO-SMC
(alpha = 0.8) and the SMC (alpha = 1), the sag compensation of a joint-space controller
(:mod:`cdprlab.sag_comparison`: CoGiRo's joint-space drum PD with the rigid IK against the IK with sag), and the
Monte Carlo study
``cogiro-steel-modulus`` over the steel's Young's modulus in the published 17-120 GPa range (with the
studies engine; its own report lands in ``montecarlo/``). Every run writes its resolved experiment
and time series under ``runs/<name>``; every sentence of the page is generated from the numbers.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console

from cdprlab import cable_comparison as CC
from cdprlab import sag_comparison as SC
from cdprlab.control import FractionalSMC
from cdprlab.errors import ConfigError
from cdprlab.experiment import load_experiment
from cdprlab.io import atomic_folder
from cdprlab.report import findings as fnd
from cdprlab.report import html as H
from cdprlab.report import page as P
from cdprlab.report import spatial as S
from cdprlab.version import __version__

STUDY = "cogiro-steel-modulus"
QUICK_SAMPLES = 3
# the variants' names in the text
LABELS = {
    "ipanema3-helix": "IPAnema 3 helix, ideal cables",
    "ipanema3-elastic": "IPAnema 3 helix, elastic Dyneema",
    "cogiro-pick": "CoGiRo pick, ideal cables",
    "cogiro-hefty": "CoGiRo pick, hefty steel",
    "cogiro-sag": "CoGiRo pick, catenary steel",
}
# (metric, name in the text, scale, unit, lower is better): FO-SMC against SMC on the real cables, the
# spatial report's rows (cdprlab.report.spatial.COMPARED) and two of the cables' own
_SPATIAL = {row[0]: row for row in S.COMPARED}
COMPARED: tuple[tuple[str, str, float, str, bool], ...] = (
    *(_SPATIAL[k] for k in ("rmse", "max_error", "chattering", "tension_min")),
    ("tension_max", "highest cable tension", 1.0, "N", True),
    ("slack_intervals", "number of cable-slack intervals", 1.0, "", True),
)
COUNTERS = S.COUNTERS
GENERIC_ASSUMPTIONS = S.GENERIC_ASSUMPTIONS
CABLE_WORDS = ("cogiro", "ipanema", "cable", "catenary", "dyneema", "steel", "modulus")


@dataclass
class CableRun:
    """One run of the report: its variant (a key of cable_comparison.VARIANTS or a preset), controller, Result."""

    key: str  # e.g. "cogiro-sag-fosmc"
    variant: str
    preset: str
    controller: str  # "FO-SMC"
    ckey: str  # "fosmc"
    result: Any
    _metrics: dict[str, float] | None = field(default=None, repr=False)

    @property
    def metrics(self) -> dict[str, float]:
        """The run's metrics plus the tension range and the number of cable-slack intervals (computed once)."""
        if self._metrics is None:
            m = dict(self.result.metrics(["rmse", "max_error", "chattering", "tension_min", "tension_max"]))
            m["slack_intervals"] = float(sum(e["kind"] == "cable-slack" for e in self.result.events))
            self._metrics = m
        return self._metrics

    @property
    def alpha(self) -> float:
        return float(self.result.experiment.controller.alpha)

    @property
    def name(self) -> str:
        return f"{self.controller} (α = {self.alpha:g})"

    @property
    def case(self) -> str:  # read by cdprlab.report.page.resolved_values
        return LABELS.get(self.variant, self.variant)

    @property
    def condition(self) -> str:
        return self.name

    @property
    def label(self) -> str:
        return f"{self.case}, {self.name}"

    @property
    def cables(self) -> str:
        c = self.result.experiment.cables
        return "ideal" if c is None else str(c.model)


@dataclass
class CableReport:
    """Everything the cables report shows; computed by reproduce_cables(), consumed by render()."""

    overrides: dict[str, Any]
    quick: bool
    runs: dict[str, CableRun] = field(default_factory=dict)
    sag_rows: list[dict[str, Any]] = field(default_factory=list)  # cdprlab.sag_comparison's rows
    sag_results: dict[tuple[str, str], Any] = field(default_factory=dict)  # (variant, ik) -> Result
    study: Any = None  # the Monte Carlo study as run (cdprlab.studies.Study)
    mc_rows: list[dict[str, Any]] = field(default_factory=list)
    mc_text: str = ""  # the study file as run
    sags: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)  # run key -> (t, sag (k, m))
    files: dict[str, list[Path]] = field(default_factory=dict)
    started: float = 0.0
    date: str = ""

    def run(self, variant: str, ckey: str) -> CableRun:
        return self.runs[f"{variant}-{ckey}"]


def _variants(rep: CableReport) -> list[tuple[str, dict[str, Any]]]:
    """(variant, its extra overrides) of every FO-SMC / SMC run, each once."""
    out: dict[str, dict[str, Any]] = {}
    for case in CC.CASES:
        out.setdefault(case.ideal, {})
        out.setdefault(case.real, {})
    return list(out.items())


def sag_overrides(rep: CableReport) -> dict[str, Any]:
    """The user's overrides that the joint-space runs take: all but the [controller] ones (those are FO-SMC's)."""
    return {k: v for k, v in rep.overrides.items() if k.split(".")[0] != "controller"}


def _check_experiments(rep: CableReport) -> None:
    """Build every experiment first so that a bad override fails before any work."""
    kind = rep.overrides.get("controller.type", "fosmc")
    if kind != "fosmc":
        raise ConfigError("--set", "controller.type", f"the cables report compares the fosmc controllers; got {kind!r}")
    for variant, extra in _variants(rep):
        for ckey, _name, _c in CC.CONTROLLERS:
            exp = CC.experiment(variant, ckey, {**extra, **rep.overrides})
            if not isinstance(exp.controller, FractionalSMC):
                raise ConfigError(
                    "--set", "controller.type", f"the cables report compares the fosmc controllers ({variant})"
                )
            if ckey == "fosmc" and exp.controller.alpha == 1.0:
                raise ConfigError(
                    "--set", "controller.alpha", "the report compares FO-SMC (alpha != 1) with SMC (alpha = 1); got 1"
                )
    for _label, preset in SC.PRESETS:
        for _variant, over in SC.VARIANTS:
            load_experiment(preset, {**sag_overrides(rep), **over})


def montecarlo_study(overrides: dict[str, Any], samples: int | None, fo_alpha: float) -> tuple[Any, str]:
    """The study ``cogiro-steel-modulus`` as this report runs it, and its TOML text: the preset file with
    ``samples`` samples (None: the file's), the FO-SMC's order ``fo_alpha`` and the user's overrides
    appended to its [set] table (the file's last). The text is what runs: it is parsed back here."""
    import re
    import tomllib

    from cdprlab import config
    from cdprlab.studies.spec import resolve_study, study_from_mapping

    path = resolve_study(STUDY)
    text = path.read_text()
    if samples is not None:
        text = re.sub(r"(?m)^samples = \d+", f"samples = {int(samples)}", text, count=1)
    fo_block = r'(?m)^name = "FO-SMC \(alpha=0\.8\)"\n"controller\.alpha" = 0\.8$'
    text = re.sub(fo_block, f'name = "FO-SMC (alpha={fo_alpha:g})"\n"controller.alpha" = {fo_alpha!r}', text, count=1)
    if overrides:
        text += "# cdprlab reproduce cables --set\n" + "".join(
            f'"{k}" = {config.dumps_toml({"v": v})[4:]}' for k, v in overrides.items()
        )
    data = tomllib.loads(text)
    if not re.search(r"(?m)^\[set\]", text) or re.search(r"(?ms)^\[set\].*^\[", text):
        raise RuntimeError(f"{path}: [set] must be the study file's last table")  # the overrides go there
    study = study_from_mapping(data, str(path), path.parent, default_name=STUDY)
    alphas = sorted(float(c.overrides.get("controller.alpha", 1.0)) for c in study.controllers)
    if alphas != sorted([1.0, fo_alpha]):
        raise RuntimeError(f"{path}: expected the controllers alpha = 1 and {fo_alpha:g}, got {alphas}")
    return study, text


def mc_controllers(study: Any) -> tuple[str, str]:
    """(SMC name, FO-SMC name) of the study's two controllers."""
    names = {float(c.overrides.get("controller.alpha", 1.0)) == 1.0: c.name for c in study.controllers}
    return names[True], names[False]


def reproduce_cables(
    out: Path,
    overrides: dict[str, Any] | None = None,
    quick: bool = False,
    console: Console | None = None,
    samples: int | None = None,
) -> Path:
    """Run the cables report into ``out`` (written atomically) and return the folder.

    ``overrides`` (dotted keys) apply to every run, the Monte Carlo's included; ``quick`` runs
    :data:`QUICK_SAMPLES` Monte Carlo samples (``samples`` sets the number either way) and writes PNG
    figures only.
    """
    from cdprlab.simulation import simulate
    from cdprlab.studies.runner import run_study

    out = Path(out)
    rep = CableReport(overrides=dict(overrides or {}), quick=quick, started=time.perf_counter())
    rep.date = P.now()
    _check_experiments(rep)
    fo_alpha = float(CC.experiment("cogiro-sag", "fosmc", rep.overrides).controller.alpha)  # type: ignore[attr-defined]
    n_mc = samples if samples is not None else (QUICK_SAMPLES if quick else None)
    rep.study, rep.mc_text = montecarlo_study(rep.overrides, n_mc, fo_alpha)
    variants = _variants(rep)
    progress = P.progress_bar(console)
    with atomic_folder(out) as tmp, progress:
        t_main = progress.add_task("runs", start=False, total=len(variants) * len(CC.CONTROLLERS))
        t_sag = progress.add_task("sag compensation", start=False, total=len(SC.VARIANTS) * len(SC.PRESETS))
        t_mc = progress.add_task("Monte Carlo over E", start=False, total=rep.study.samples * 2)
        t_rep = progress.add_task("figures and report", start=False, total=1)
        progress.start_task(t_main)
        for variant, extra in variants:
            for ckey, cname, _c in CC.CONTROLLERS:
                exp = CC.experiment(variant, ckey, {**extra, **rep.overrides})
                result = simulate(exp, check=True)
                run = CableRun(
                    f"{variant}-{ckey}", variant, CC.VARIANTS.get(variant, (variant, {}))[0], cname, ckey, result
                )
                rep.runs[run.key] = run
                result.write(tmp / "runs" / run.key)
                progress.advance(t_main)
        progress.start_task(t_sag)
        rep.sag_rows = SC.compare_sag_compensation(
            overrides=sag_overrides(rep), results=rep.sag_results, progress=lambda: progress.advance(t_sag)
        )
        for i, row in enumerate(rep.sag_rows):
            rep.sag_results[(row["variant"], row["ik"])].write(tmp / "runs" / sag_run_key(row, i))
        progress.start_task(t_mc)
        mc = tmp / "montecarlo"
        mc.mkdir()
        (mc / "study.toml").write_text(rep.mc_text)
        run_study(rep.study, mc / "study", progress=lambda done, total: progress.update(t_mc, completed=done))
        rep.mc_rows = read_mc_rows(mc / "study" / "report" / "metrics.parquet")
        progress.start_task(t_rep)
        rep.sags = sags(rep)
        rep.files["figures"] = _figures(rep, tmp / "figures")
        rep.files["tables"] = _tables(rep, tmp)
        (tmp / "report.html").write_text(render(rep, tmp, out))
        progress.advance(t_rep)
    if console is not None:
        console.print(
            f"[bold]{out}[/bold]: report.html, comparison.csv/.md, sag_compensation.csv, findings.json, figures/, "
            "montecarlo/, runs/"
        )
    return out


def read_mc_rows(path: Path) -> list[dict[str, Any]]:
    """The Monte Carlo's rows (the studies' metrics table) with E (Pa) from the sampled ``cables.E``."""
    import pyarrow.parquet as pq

    rows = pq.read_table(path).to_pylist()
    for r in rows:
        r["E"] = float(r["cables.E"])
    return rows


# ----------------------------------------------------------------- outputs


def case_runs(rep: CableReport, case: CC.CableCase) -> dict[str, CableRun]:
    """The four runs of a case by role: "fosmc-ideal", "fosmc-real", "smc-ideal", "smc-real"."""
    return {
        f"{ckey}-{role}": rep.run(variant, ckey)
        for ckey, _n, _c in CC.CONTROLLERS
        for role, variant in (("ideal", case.ideal), ("real", case.real))
    }


def sags(rep: CableReport) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The cable sag along every catenary run (cdprlab.report.cables_figures.cable_sags), by run key."""
    from cdprlab.report.cables_figures import cable_sags

    return {k: cable_sags(r.result) for k, r in rep.runs.items() if r.cables == "catenary" and r.result.completed}


def _figures(rep: CableReport, folder: Path) -> list[Path]:
    from cdprlab.report import cables_figures as CF
    from cdprlab.report import spatial_figures as SF
    from cdprlab.report.figures import save_figure

    folder.mkdir(parents=True, exist_ok=True)
    formats = ("png",) if rep.quick else ("png", "pdf")
    dpi = 70 if rep.quick else 130
    files: list[Path] = []
    cases = {}
    for case in CC.CASES:
        runs = case_runs(rep, case)
        cases[case.label] = {f"{r.name}, {r.cables} cables": r.result for r in runs.values()}
    files += save_figure(SF.plot_controller_comparison(cases), folder / "tracking_error", formats, dpi)
    for case in CC.CASES:
        runs = case_runs(rep, case)
        real = {f"{r.name}, {r.cables}": r.result for k, r in runs.items() if k.endswith("real")}
        omega = runs["fosmc-real"].result.info.get("cable_omega")
        fig = CF.plot_tension_figure(real, omega, f"{case.label}: cable tensions and their spectrum")
        files += save_figure(fig, folder / f"tensions_{case.key}", formats, dpi)
    if rep.sags:
        runs = {rep.runs[k].name: rep.runs[k].result for k in rep.sags}
        fig = CF.plot_sags(runs, "catenary cables: sag along the path", rep.sags)
        files += save_figure(fig, folder / "sag", formats, dpi)
    smc, fo = mc_controllers(rep.study)
    fig = CF.plot_montecarlo(rep.mc_rows, (smc, fo), f"{STUDY}: {rep.study.samples} samples of E, paired")
    files += save_figure(fig, folder / "montecarlo", formats, dpi)
    cases = {variant: {ik: rep.sag_results[(variant, ik)] for ik, _p in SC.PRESETS} for variant, _o in SC.VARIANTS}
    fig = SF.plot_controller_comparison(cases)
    fig.suptitle("position and rotation error: the rigid IK against the IK with sag", fontsize=11)
    files += save_figure(fig, folder / "sag_compensation", formats, dpi)
    return files


def comparison_rows(rep: CableReport) -> list[dict[str, Any]]:
    """One row per case, controller and cables (SI units): the metrics, the change against the ideal twin."""
    rows = []
    for case in CC.CASES:
        for role, run in case_runs(rep, case).items():
            ideal = rep.run(case.ideal, run.ckey)
            row: dict[str, Any] = {
                "case": case.label,
                "run": run.key,
                "controller": run.controller,
                "alpha": run.alpha,
                "cables": run.cables,
                "role": role.split("-")[1],
                "status": run.result.status,
            }
            row.update({k: run.metrics[k] for k, *_ in COMPARED})
            row.update(CC.against_ideal(run.result, ideal.result))
            rows.append(row)
    return rows


def _tables(rep: CableReport, folder: Path) -> list[Path]:
    rows = comparison_rows(rep)
    csv_path = P.write_csv(rows, folder / "comparison.csv")
    header = ["case", "controller", "cables"] + [t for _k, t, _s in CC.COLUMNS] + ["cable-slack intervals", "status"]
    cells = [
        [r["case"], f"{r['controller']} (α = {r['alpha']:g})", r["cables"]]
        + [P.number(r[k] * s) for k, _t, s in CC.COLUMNS]
        + [int(r["slack_intervals"]), r["status"]]
        for r in rows
    ]
    md_path = folder / "comparison.md"
    md_path.write_text(
        f"# Ideal against real cables, FO-SMC and SMC (cdprlab {__version__}, {rep.date})\n\n"
        + P.markdown_table(header, cells)
        + "\n\nSI values in comparison.csv.\n"
    )
    if rep.sags:
        sag_rows = [
            {"run": k, "t": float(t[i]), **{f"sag{j + 1}": float(v) for j, v in enumerate(sag[i])}}
            for k, (t, sag) in rep.sags.items()
            for i in range(t.size)
        ]
        rows_path = P.write_csv(sag_rows, folder / "sag.csv")
    sag_path = P.write_csv([{k: v for k, v in r.items() if k != "overrides"} for r in rep.sag_rows],
                           folder / "sag_compensation.csv")  # fmt: skip
    found = [{"section": s, "category": c, "text": f.text} for s, c, f in all_findings(rep)]
    found_path = folder / "findings.json"
    found_path.write_text(json.dumps(found, indent=2, ensure_ascii=False) + "\n")
    return [csv_path, md_path, sag_path, found_path] + ([rows_path] if rep.sags else [])


# ----------------------------------------------------------------- the words, from the numbers


def _change(a: float, b: float) -> str:
    """a -> b as a relative change, or a factor from x 2 on."""
    r = fnd.relative(a, b)
    if not np.isfinite(r):
        return "unchanged" if a == b else "from zero"
    if abs(r) >= 1.0:
        return f"× {b / a:.3g}"
    return ("+" if r > 0 else "") + P.percent(r)


def _verb(a: float, b: float) -> str:
    v = fnd.verdict(a, b)
    return {"higher": "raises", "lower": "lowers"}.get(v, f"leaves about the same (within ±{fnd.TIE * 100:g} %)")


def effect_finding(
    case: str, effect: str, name: str, ideal: dict[str, float], real: dict[str, float], diff: dict[str, float]
) -> fnd.Finding:
    """What the real cables change for one controller: RMS and largest error, tensions, chattering, slack.
    ``ideal``, ``real``: metrics of the two runs (SI); ``diff``: cable_comparison.against_ideal."""
    n = P.number
    a, b = ideal["rmse"], real["rmse"]
    text = (
        f"{case}, {name}: {effect} {_verb(a, b)} the RMS position error, {n(a * 1e3)} → {n(b * 1e3)} mm "
        f"({_change(a, b)}), and {_verb(ideal['max_error'], real['max_error'])} the largest, "
        f"{n(ideal['max_error'] * 1e3)} → {n(real['max_error'] * 1e3)} mm; the tensions span "
        f"{n(real['tension_min'])}-{n(real['tension_max'])} N instead of {n(ideal['tension_min'])}-"
        f"{n(ideal['tension_max'])} N and differ from the ideal-cable run by up to {n(diff['d_tension'])} N "
        f"(RMS {n(diff['rms_d_tension'])} N); the platform is up to {n(diff['d_position'] * 1e3)} mm from the "
        f"ideal-cable run; the chattering index goes {n(ideal['chattering'])} → {n(real['chattering'])} N m "
        f"({_change(ideal['chattering'], real['chattering'])})"
    )
    slack = int(real.get("slack_intervals", 0))
    text += f"; {slack} cable-slack intervals." if slack else "; no cable goes slack."
    kind = "warning" if slack else "neutral"
    return fnd.Finding(text, kind)


def alpha_verdict(
    case: str,
    fo_name: str,
    smc_name: str,
    fo_real: dict[str, float],
    smc_real: dict[str, float],
    fo_ideal: dict[str, float],
    smc_ideal: dict[str, float],
) -> tuple[str, fnd.Finding]:
    """Whether the fractional order helps on the real cables, judged by the RMS position error (with the
    margin), and how much of it each controller loses to the real cables: (category, Finding)."""
    n = P.number
    a, b = smc_real["rmse"], fo_real["rmse"]
    v = fnd.verdict(a, b)
    r = fnd.relative(a, b)
    margin = f"{n(abs(b - a) * 1e3)} mm, {P.percent(abs(r))}" if np.isfinite(r) else f"{n(abs(b - a) * 1e3)} mm"
    alpha = fo_name.split("α = ", 1)[-1].rstrip(")")
    if v == "lower":
        cat, head = "better", f"{case}: α = {alpha} helps: {fo_name} has the lower RMS position error"
    elif v == "higher":
        cat, head = "worse", f"{case}: α = {alpha} does not help: {fo_name} has the higher RMS position error"
    else:
        cat = "same"
        head = f"{case}: α = {alpha} makes no difference beyond ±{fnd.TIE * 100:g} % to the RMS position error"
    lost_fo = fo_real["rmse"] - fo_ideal["rmse"]
    lost_smc = smc_real["rmse"] - smc_ideal["rmse"]
    less = fnd.verdict(abs(lost_smc), abs(lost_fo))
    compare = {"lower": "less than", "higher": "more than"}.get(less, "about as much as")
    text = (
        f"{head}, {n(b * 1e3)} against {n(a * 1e3)} mm for {smc_name} ({margin}); the real cables change "
        f"{fo_name}'s RMS error by {n(lost_fo * 1e3)} mm, {compare} {smc_name}'s {n(lost_smc * 1e3)} mm."
    )
    if "chattering" in fo_real and "chattering" in smc_real:  # the price paid for it, or not
        c_fo, c_smc = fo_real["chattering"], smc_real["chattering"]
        word = fnd.verdict(c_smc, c_fo)
        text += (
            f" Its chattering index is {word} than {smc_name}'s" if word != "about the same" else
            f" Its chattering index is about the same as {smc_name}'s"
        ) + f": {n(c_fo)} against {n(c_smc)} N m ({_change(c_smc, c_fo)})."  # fmt: skip
    kind = {"better": "better", "worse": "not-better"}.get(cat, "neutral")
    return cat, fnd.Finding(text, kind)


def case_findings(rep: CableReport) -> list[tuple[str, str, fnd.Finding]]:
    """(section, category, Finding) per case: the effect of the real cables per controller, the verdict on
    alpha, and FO-SMC against SMC per compared metric on the real cables."""
    out = []
    for case in CC.CASES:
        runs = case_runs(rep, case)
        for ckey, _n, _c in CC.CONTROLLERS:
            ideal, real = runs[f"{ckey}-ideal"], runs[f"{ckey}-real"]
            diff = CC.against_ideal(real.result, ideal.result)
            out.append(
                ("effect", "n/a", effect_finding(case.label, case.effect, real.name, ideal.metrics, real.metrics, diff))
            )
        for ckey, _n, _c in CC.CONTROLLERS:
            real = runs[f"{ckey}-real"]
            if real.key in rep.sags:
                out.append(("effect", "n/a", sag_finding(case.label, real.name, *rep.sags[real.key])))
        fo, smc = runs["fosmc-real"], runs["smc-real"]
        cat, f = alpha_verdict(
            case.label,
            fo.name,
            smc.name,
            fo.metrics,
            smc.metrics,
            runs["fosmc-ideal"].metrics,
            runs["smc-ideal"].metrics,
        )
        out.append(("alpha", cat, f))
        for metric, label, scale, unit, lower in COMPARED:
            cat, f = S.compare_metric(
                fo.metrics[metric], smc.metrics[metric], fo.name, smc.name, case.label, label, scale, unit, lower
            )
            out.append(("metric", cat, f))
    return out


def sag_finding(case: str, name: str, t: np.ndarray, sag: np.ndarray) -> fnd.Finding:
    """The largest sag of a run's cables along the path (normal to the chord), when and on which cable."""
    i, j = np.unravel_index(int(np.argmax(sag)), sag.shape)
    n = P.number
    return fnd.Finding(
        f"{case}, {name}: the cables sag by up to {n(sag[i, j] * 1e3)} mm normal to their chords (cable {j + 1} at "
        f"t = {t[i]:.3g} s; {n(float(sag.min()) * 1e3)} mm the least, {n(float(sag.mean()) * 1e3)} mm the mean over "
        "cables and samples)."
    )


def montecarlo_findings(rows: list[dict[str, Any]], smc: str, fo: str) -> list[fnd.Finding]:
    """The Monte Carlo over E in words: samples, range, per controller the spread and the trend with E
    (Spearman's rho), and the paired comparison (cdprlab.studies.report.paired) with its 95 % interval."""
    from scipy.stats import spearmanr

    from cdprlab.studies.report import paired

    n = P.number
    out = []
    done = [r for r in rows if r["status"] == "completed"]
    samples = sorted({r["sample"] for r in rows})
    E = np.array([r["E"] for r in rows], float) / 1e9
    failed = len(rows) - len(done)
    out.append(
        fnd.Finding(
            f"{len(samples)} samples of E between {n(E.min())} and {n(E.max())} GPa, each run by {smc} and {fo} "
            f"(paired: same sample, same seed); {failed} of {len(rows)} runs did not complete.",
            "warning" if failed else "neutral",
        )
    )
    for metric, label, scale, unit in (
        ("rmse", "RMS position error", 1e3, "mm"),
        ("chattering", "chattering index", 1.0, "N m"),
    ):
        parts = []
        for name in (fo, smc):
            pts = [(r["E"], r[metric]) for r in done if r["controller"] == name]
            if not pts:
                continue
            e, y = np.array(pts, float).T
            rho = float(spearmanr(e, y).statistic) if len(pts) > 2 and np.ptp(y) > 0 else float("nan")
            trend = (
                ("rises with E" if rho >= 0.3 else "falls with E" if rho <= -0.3 else "hardly follows E")
                if np.isfinite(rho)
                else "cannot be ranked against E"
            )
            rtext = f", Spearman ρ = {rho:+.2f}" if np.isfinite(rho) else ""
            med = float(np.median(y))
            width = f", a width of {P.percent(float(np.ptp(y)) / abs(med))} of the median" if med else ""
            parts.append(
                f"{name}'s {label} spans {n(y.min() * scale)}-{n(y.max() * scale)} {unit} "
                f"(median {n(med * scale)}{width}) and {trend}{rtext}"
            )
        if parts:
            out.append(fnd.Finding("; ".join(parts) + "."))
        p = next(x for x in paired(rows, smc, fo, [metric], []) if x["metric"] == metric)
        if p["pairs"]:
            k = int(round(p["share_other_better"] * p["pairs"]))
            d, lo, hi = p["diff_mean"], p["diff_ci_low"], p["diff_ci_high"]
            ci = f" (95 % interval {n(lo * scale)} to {n(hi * scale)})" if np.isfinite(lo) else ""
            kind = "better" if k * 2 > p["pairs"] else "not-better" if k * 2 < p["pairs"] else "neutral"
            out.append(
                fnd.Finding(
                    f"{fo} has the lower {label} in {k} of {p['pairs']} paired samples; mean difference "
                    f"{fo} − {smc} = {n(d * scale)} {unit}{ci}.",
                    kind,
                )
            )
    return out


def sag_run_key(row: dict[str, Any], index: int) -> str:
    """The runs/ folder of one joint-space run: its preset and its variant's position."""
    return f"{row['preset']}-{index // len(SC.PRESETS) + 1}"


#: (metric, name in the text, scale, unit): the IK with sag against the rigid IK (lower is better)
SAG_COMPARED = (
    ("rmse", "RMS position error", 1e3, "mm"),
    ("max_error", "largest position error", 1e3, "mm"),
    ("final_error", "position error at the goal", 1e3, "mm"),
)


def compensation_findings(rows: list[dict[str, Any]]) -> list[tuple[str, str, fnd.Finding]]:
    """Per variant of :mod:`cdprlab.sag_comparison` and compared metric: the IK with sag against the rigid IK."""
    (rigid, _p), (sag, _q) = SC.PRESETS
    out = []
    for variant, _o in SC.VARIANTS:
        by_ik = {r["ik"]: r for r in rows if r["variant"] == variant}
        if rigid not in by_ik or sag not in by_ik:
            continue
        for metric, label, scale, unit in SAG_COMPARED:
            cat, f = S.compare_metric(
                by_ik[sag][metric], by_ik[rigid][metric], "the IK with sag", "the rigid IK", variant, label, scale,
                unit, True,
            )  # fmt: skip
            out.append(("compensation", cat, f))
        for ik, row in by_ik.items():
            for key, what in (("feedforward_infeasible_steps", "infeasible feed-forward allocations"),
                              ("sag_ik_failures", "failed catenary IK solves")):  # fmt: skip
                if row[key]:
                    out.append(("compensation", "n/a", fnd.Finding(f"{variant}, {ik}: {row[key]} {what}.", "warning")))
    return out


def all_findings(rep: CableReport) -> list[tuple[str, str, fnd.Finding]]:
    """Every sentence of the page with its section and category."""
    smc, fo = mc_controllers(rep.study)
    out = case_findings(rep) + compensation_findings(rep.sag_rows)
    out += [("montecarlo", "n/a", f) for f in montecarlo_findings(rep.mc_rows, smc, fo)]
    for run in rep.runs.values():
        if run.result.status != "completed":
            out.append(("warning", "n/a", fnd.Finding(f"{run.label}: {run.result.message}.", "warning")))
    for row in rep.sag_rows:
        if row["status"] != "completed":
            out.append(
                ("warning", "n/a", fnd.Finding(f"{row['preset']} ({row['variant']}): {row['status']}.", "warning"))
            )
    return out


# ----------------------------------------------------------------- the page


def _alpha_table(rep: CableReport) -> str:
    header = ["case", "metric", "unit", "FO-SMC", "SMC", "FO-SMC − SMC", "relative", "FO-SMC is"]
    words = {"better": "better", "same": "about the same", "worse": "worse", "n/a": "n/a"}
    metric_found = [(c, f) for s, c, f in case_findings(rep) if s == "metric"]
    rows = []
    k = 0
    for case in CC.CASES:
        runs = case_runs(rep, case)
        mf, ms = runs["fosmc-real"].metrics, runs["smc-real"].metrics
        for metric, label, scale, unit, _lower in COMPARED:
            a, b = ms[metric], mf[metric]
            r = fnd.relative(a, b)
            rows.append(
                [case.label, label, unit, P.number(b * scale), P.number(a * scale), P.number((b - a) * scale),
                 ("+" if r > 0 else "") + P.percent(r) if np.isfinite(r) else "n/a", words[metric_found[k][0]]]
            )  # fmt: skip
            k += 1
    return H.table(header, rows, numeric=[False, False, False, True, True, True, True, False])


def _comparison_table(rep: CableReport) -> str:
    header = ["case", "controller", "cables"] + [t for _k, t, _s in CC.COLUMNS]
    header += ["RMS |τ − τ_ideal| (N)", "cable-slack intervals", "status"]
    rows = []
    for r in comparison_rows(rep):
        rows.append(
            [r["case"], f"{r['controller']} (α = {r['alpha']:g})", r["cables"]]
            + [P.number(r[k] * s) for k, _t, s in CC.COLUMNS]
            + [P.number(r["rms_d_tension"]), int(r["slack_intervals"]), r["status"]]
        )
    n = len(CC.COLUMNS)
    return H.table(header, rows, numeric=[False, False, False] + [True] * (n + 2) + [False])


def _modes_table(rep: CableReport) -> str:
    rows = []
    for run in rep.runs.values():
        omega = run.result.info.get("cable_omega")
        if omega:
            hz = np.asarray(omega, float) / (2 * np.pi)
            live = hz[hz > 1e-6 * hz.max()]  # the zero modes: motions of platform and drums that strain no cable
            step = run.result.info.get("cable_rk4_max_step", float("nan"))
            rows.append(
                [run.label, run.cables, hz.size - live.size, P.number(live.min()), P.number(live.max()),
                 P.number(step * 1e3)]
            )  # fmt: skip
    return H.table(
        ["run", "cables", "zero modes", "lowest non-zero mode (Hz)", "highest mode (Hz)", "RK4 step limit (ms)"],
        rows,
        numeric=[False, False, True, True, True, True],
    )


def _runs_table(rep: CableReport) -> str:
    header = ["run", "status", *[n for _k, n in COUNTERS], "events by kind", "command"]
    rows = []
    for run in rep.runs.values():
        c = run.result.counters
        extra = {k: v for k, v in rep.overrides.items()}
        rows.append(
            [run.label, run.result.message, *[c.get(k, 0) for k, _n in COUNTERS], P.event_kinds(run.result.events),
             CC.run_command(run.variant, run.ckey, extra)]
        )  # fmt: skip
    return H.table(header, rows, numeric=[False, False] + [True] * len(COUNTERS) + [False, False])


def _sag_table(rep: CableReport) -> str:
    header = ["variant", "inverse kinematics", *[t for _k, t, _s in SC.COLUMNS], "infeasible feed-forward steps",
              "failed sag IKs", "status", "command"]  # fmt: skip
    rows = [
        [r["variant"], r["ik"], *[P.number(r[k] * sc) for k, _t, sc in SC.COLUMNS], r["feedforward_infeasible_steps"],
         r["sag_ik_failures"], r["status"], CC.preset_command(r["preset"], r["overrides"])]
        for r in rep.sag_rows
    ]  # fmt: skip
    numeric = [False, False] + [True] * (len(SC.COLUMNS) + 2) + [False, False]
    return H.table(header, rows, numeric=numeric)


def _mc_table(rep: CableReport) -> str:
    from cdprlab.studies.report import stats

    rows = []
    done = [r for r in rep.mc_rows if r["status"] == "completed"]
    for name in mc_controllers(rep.study)[::-1]:
        for metric, label, scale in (("rmse", "RMS position error (mm)", 1e3), ("chattering", "chattering (N m)", 1.0),
                                     ("tension_min", "lowest tension (N)", 1.0)):  # fmt: skip
            s = stats([r[metric] for r in done if r["controller"] == name])
            rows.append([name, label, s["n"], *[P.number(s[k] * scale) for k in ("min", "median", "mean", "max")]])
    return H.table(
        ["controller", "metric", "runs", "min", "median", "mean", "max"], rows, numeric=[False, False] + [True] * 5
    )


def render(rep: CableReport, folder: Path, out: Path | None = None) -> str:
    """The report page; images read from ``folder`` and embedded; ``out`` is the folder named in the command."""
    out = folder if out is None else out
    figs = folder / "figures"
    first = next(iter(rep.runs.values()))
    cmd = P.command("cables", out, rep.overrides, rep.quick)
    meta = P.meta(rep.date, first.result.experiment.simulation.seed, rep.quick, rep.started, cmd)
    found = all_findings(rep)
    smc, fo = mc_controllers(rep.study)
    body = [
        H.section(
            "Summary",
            H.paragraph(
                "Cables that stretch and sag in the true plant, the controllers keeping their rigid, ideal-cable "
                "model: IPAnema 3 tracks its helix on elastic Dyneema cables, the suspended CoGiRo moves point to "
                "point on hefty and on catenary steel cables, each against the same run on ideal cables, under the "
                "fractional-order SMC of the presets and under the integer-order SMC (controller.alpha = 1). A Monte "
                "Carlo over the steel's Young's modulus in the published 17-120 GPa range follows. Every sentence is "
                "generated by comparing the computed numbers."
            ),
            P.overrides_paragraph(rep.overrides, "No overrides: the presets as shipped.", P.value),
            "<h3>Does α = 0.8 help with real cables?</h3>",
            H.findings_list([f for s, _c, f in found if s == "alpha"]),
            "<h3>What the real cables change</h3>",
            H.findings_list([f for s, _c, f in found if s == "effect"]),
            "<h3>Monte Carlo over E</h3>",
            H.findings_list([f for s, _c, f in found if s == "montecarlo"]),
            *(
                [H.findings_list([f for s, _c, f in found if s == "warning"])]
                if any(s == "warning" for s, _c, _f in found)
                else []
            ),
            anchor="summary",
        ),
        H.section(
            "Ideal against real cables",
            H.paragraph(
                "One row per case, controller and cables; the last columns compare a real-cable run with the "
                "ideal-cable run of the same controller at the same samples (comparison.csv has SI values)."
            ),
            _comparison_table(rep),
            H.figure(
                figs / "tracking_error.png",
                "|p_d − p| and |log(R_d R^T)| of every run, per case: each controller on ideal and on real cables.",
            ),  # fmt: skip
            anchor="comparison",
        ),
        H.section(
            f"{rep.run('cogiro-sag', 'fosmc').name} against {rep.run('cogiro-sag', 'smc').name} on the real cables",
            H.paragraph(
                f"“better” means lower, except for the lowest cable tension (higher is further from slack). Values "
                f"within ±{fnd.TIE * 100:g} % of each other are called “about the same”."
            ),
            _alpha_table(rep),
            H.findings_list([f for s, _c, f in found if s == "metric"]),
            anchor="alpha",
        ),
    ]
    parts = [
        H.paragraph(
            'The cable-platform natural frequencies at the start pose (result.info["cable_omega"]: platform and '
            "drums on straight elastic cables, an upper bound for a sagging one; the hefty cable is inextensible "
            "and has none) and the largest stable RK4 step they allow:"
        ),
        _modes_table(rep),
    ]
    for case in CC.CASES:
        parts.append(
            H.figure(
                figs / f"tensions_{case.key}.png",
                f"{case.label}: the cable tensions of both controllers with t_min and t_max, and the amplitude "
                "spectrum of the tensions about their linear trend (Hann window, largest over the cables) with "
                "the natural frequencies as dotted lines.",
            )
        )
    if rep.sags:
        parts.append(
            H.figure(
                figs / "sag.png",
                "The sag of the catenary cables along the path, normal to each chord (largest over the cables and "
                "their mean), from the recorded pose and anchor-end tensions (sag.csv).",
            )
        )
    body.append(H.section("Tensions and the cable modes", *parts, anchor="tensions"))
    body.append(
        H.section(
            "Monte Carlo over the steel's Young's modulus",
            H.paragraph(
                f"The study {STUDY} (src/cdprlab/data/studies): cogiro-sag's catenary plant with E uniform in "
                f"17-120 GPa on the 4 mm cable's area, {rep.study.samples} samples, each run by {smc} and {fo} "
                "with the same seed, through the studies engine (cdprlab.studies.run_study). Its own report, "
                "metrics table and summary are in montecarlo/study/report/; montecarlo/study.toml is the study "
                "as run, so `cdprlab montecarlo montecarlo/study.toml --out DIR` repeats it."
            ),
            H.findings_list([f for s, _c, f in found if s == "montecarlo"]),
            _mc_table(rep),
            H.figure(
                figs / "montecarlo.png",
                "RMS position error and chattering index against E; a grey line "
                "joins the two controllers' runs of the same sample.",
            ),  # fmt: skip
            anchor="montecarlo",
        )
    )
    body.append(
        H.section(
            "A controller that knows about sag",
            H.paragraph(
                "What large suspended robots run: the drum encoders servoed to the drum angles that the inverse "
                "kinematics gives for the desired pose, with the allocated tensions as feed-forward (the joint-space "
                "drum PD of cdprlab.control.joint). CoGiRo moves point to point on the catenary steel of cogiro-sag "
                "(payload 10 % heavier than the controller's model) with the rigid IK (the chord, cogiro-sag-joint) "
                "and with the IK with sag (the catenary's unstrained length under the allocated tension, "
                "cogiro-sag-compensated); the exact payload and a 10x stiffer drum loop separate the sag from the "
                "model error. The report's --set overrides apply here except the [controller] ones (FO-SMC's). "
                "`python -m cdprlab.sag_comparison` prints the same table."
            ),
            H.findings_list([f for s, _c, f in found if s == "compensation"]),
            _sag_table(rep),
            H.figure(
                figs / "sag_compensation.png",
                "Position error |p_d - p| and rotation error against time, one row per variant: the rigid IK "
                "against the IK with sag.",
            ),
            anchor="compensation",
        )
    )
    body.append(H.section("Runs, events and the commands that repeat them", _runs_table(rep), anchor="runs"))
    body.append(
        P.assumptions_section(
            rep,
            P.relevant_assumptions(rep, CABLE_WORDS, GENERIC_ASSUMPTIONS),
            "Assumptions used",
            "From the project's assumptions register (cdprlab.assumptions, docs/assumptions.md): the items about "
            "these robots, presets and cables and those that hold for every closed-loop run. The last column is "
            "read from the resolved experiments of these runs, so an override shows here.",
            "resolved in these runs",
        )
    )
    body.append(
        P.files_section(
            folder,
            "runs/<name>/ holds each run's time series, events, metrics and its resolved experiment.toml; "
            "`cdprlab run runs/<name>/experiment.toml --out DIR` repeats it. comparison.csv/.md, findings.json, "
            "figures/ and montecarlo/ (the study as run and its results) are beside this page.",
            "To change a setting for every run, the Monte Carlo's included: cdprlab reproduce cables --set key=value "
            "(e.g. --set simulation.duration=2 or --set controller.boundary_layer=0.05); for one run, use the "
            "command in the runs table.",
        )
    )
    return H.page("cdprlab: cables that stretch and sag, FO-SMC against SMC", meta, body)
