"""`cdprlab reproduce cables`: one quick report (0.3 s runs, 2 Monte Carlo samples) checked against numbers
read back from its own run folders and the study's metrics table, the study engine's own plan, words that
flip with the numbers, and headless Chromium (every figure decodes, no console error)."""

from __future__ import annotations

import csv
import html
import json
import re
from pathlib import Path

import numpy as np
import pytest

from cdprlab import cable_comparison as CC
from cdprlab.report import findings as fnd

OVERRIDES = {"simulation.duration": 0.3}
SAMPLES = 2
FIGURES = ("tracking_error", "tensions_elastic", "tensions_hefty", "tensions_catenary", "sag", "montecarlo",
           "sag_compensation")  # fmt: skip


@pytest.fixture(scope="session")
def cables_report(tmp_path_factory) -> Path:
    from cdprlab.report.cables import reproduce_cables

    out = tmp_path_factory.mktemp("cables") / "cables"
    assert reproduce_cables(out, dict(OVERRIDES), quick=True, samples=SAMPLES) == out
    return out


def _metrics(folder: Path) -> dict[str, float]:
    with open(folder / "metrics.csv") as fh:
        return {row["metric"]: float(row["value"]) for row in csv.DictReader(fh)}


def _timeseries(folder: Path) -> dict[str, np.ndarray]:
    with open(folder / "timeseries.csv") as fh:
        rows = list(csv.reader(fh))
    head, data = rows[0], np.array(rows[1:], float)
    return {name: data[:, j] for j, name in enumerate(head)}


def _n(x: float) -> str:  # the page's 4 significant digits, written again here
    text = f"{x:#.4g}"
    return text[:-1] if text.endswith(".") else text


def test_the_folder_holds_every_product(cables_report):
    out = cables_report
    for name in ("report.html", "comparison.csv", "comparison.md", "findings.json", "montecarlo/study.toml"):
        assert (out / name).is_file(), name
    assert (out / "montecarlo" / "study" / "report" / "metrics.parquet").is_file()
    for variant in CC.VARIANTS:
        for ctrl in ("fosmc", "smc"):
            for name in ("timeseries.csv", "experiment.toml", "metrics.csv", "events.csv"):
                assert (out / "runs" / f"{variant}-{ctrl}" / name).is_file(), (variant, ctrl, name)
    assert {p.stem for p in (out / "figures").glob("*.png")} == set(FIGURES)
    assert not list(out.parent.glob(".cables.tmp-*"))  # the atomic build folder is gone
    page = (out / "report.html").read_text()
    assert page.count('<img src="data:image/png;base64,') == len(FIGURES)
    assert 'id="compensation"' in page
    assert (out / "sag_compensation.csv").is_file()


def test_the_runs_are_the_presets_with_ideal_and_real_cables(cables_report):
    from cdprlab.experiment import load_experiment

    cables = {}
    for variant in CC.VARIANTS:
        for ctrl, alpha in (("fosmc", 0.8), ("smc", 1.0)):
            exp = load_experiment(cables_report / "runs" / f"{variant}-{ctrl}" / "experiment.toml")
            assert exp.controller.alpha == alpha and exp.simulation.duration == OVERRIDES["simulation.duration"]
            cables[variant] = "ideal" if exp.cables is None else exp.cables.model
    assert cables == {
        "ipanema3-helix": "ideal",
        "ipanema3-elastic": "elastic",
        "cogiro-pick": "ideal",
        "cogiro-hefty": "hefty",
        "cogiro-sag": "catenary",
    }


def test_the_comparison_numbers_come_from_the_saved_runs(cables_report):
    """comparison.csv against the runs' own metrics.csv and against the time series (max |tau - tau_ideal|)."""
    with open(cables_report / "comparison.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 * len(CC.CASES)
    for row in rows:
        m = _metrics(cables_report / "runs" / row["run"])
        for key in ("rmse", "max_error", "chattering"):
            assert float(row[key]) == pytest.approx(m[key], rel=1e-12), (row["run"], key)
    case = next(c for c in CC.CASES if c.key == "catenary")
    for ctrl in ("fosmc", "smc"):
        real = _timeseries(cables_report / "runs" / f"{case.real}-{ctrl}")
        ideal = _timeseries(cables_report / "runs" / f"{case.ideal}-{ctrl}")
        cols = [k for k in real if re.fullmatch(r"tension_?\d+|tau_?\d+", k)]
        assert len(cols) == 8, list(real)
        d = max(np.abs(real[k] - ideal[k]).max() for k in cols)
        row = next(r for r in rows if r["run"] == f"{case.real}-{ctrl}" and r["case"] == case.label)
        assert float(row["d_tension"]) == pytest.approx(d, rel=1e-6)
        assert float(row["tension_min"]) == pytest.approx(min(real[k].min() for k in cols), rel=1e-8)  # 10 digits


def test_the_words_follow_the_numbers_of_the_runs(cables_report):
    """The alpha verdict of each case: its category recomputed from the saved metrics, its values in the text."""
    found = json.loads((cables_report / "findings.json").read_text())
    page = html.unescape((cables_report / "report.html").read_text())
    verdicts = [f for f in found if f["section"] == "alpha"]
    assert len(verdicts) == len(CC.CASES)
    for case, item in zip(CC.CASES, verdicts, strict=True):
        fo = _metrics(cables_report / "runs" / f"{case.real}-fosmc")
        smc = _metrics(cables_report / "runs" / f"{case.real}-smc")
        rel = (fo["rmse"] - smc["rmse"]) / smc["rmse"]
        expect = "same" if abs(rel) < 0.01 else "better" if rel < 0 else "worse"
        assert item["category"] == expect, item
        assert f"{_n(fo['rmse'] * 1e3)} against {_n(smc['rmse'] * 1e3)} mm" in item["text"]
        assert item["text"] in page
    effects = [f for f in found if f["section"] == "effect" and "sag by up to" not in f["text"]]
    assert len(effects) == 2 * len(CC.CASES)
    for item in effects:
        assert item["text"] in page


def test_the_montecarlo_is_the_study_and_its_words_are_its_numbers(cables_report):
    import pyarrow.parquet as pq

    from cdprlab.cables import COGIRO_STEEL, CableData
    from cdprlab.studies import load_study

    # the study as run parses back to the same plan, and its E lies in the published range
    study = load_study(cables_report / "montecarlo" / "study.toml")
    assert study.samples == SAMPLES and len(study.plan()) == 2 * SAMPLES
    rows = pq.read_table(cables_report / "montecarlo" / "study" / "report" / "metrics.parquet").to_pylist()
    E = np.array([r["cables.E"] for r in rows])
    assert np.all((E >= 17e9) & (E <= 120e9))
    # paired: both controllers ran the same E of each sample
    by_sample: dict = {}
    for r in rows:
        by_sample.setdefault(r["sample"], set()).add(r["cables.E"])
    assert all(len(v) == 1 for v in by_sample.values())
    # the study's area with E = 120 GPa is the cogiro-steel preset's EA
    area = study.set["cables.area"]
    assert CableData.from_mapping({"E": 120e9, "area": area}).EA == pytest.approx(COGIRO_STEEL.EA, rel=1e-15)
    found = [
        f["text"] for f in json.loads((cables_report / "findings.json").read_text()) if f["section"] == "montecarlo"
    ]
    assert f"between {_n(E.min() / 1e9)} and {_n(E.max() / 1e9)} GPa" in found[0]
    fo = [r for r in rows if r["controller"].startswith("FO-SMC")]
    smc = {r["sample"]: r for r in rows if r["controller"].startswith("SMC")}
    wins = sum(r["rmse"] < smc[r["sample"]]["rmse"] for r in fo)
    assert any(f"lower RMS position error in {wins} of {SAMPLES} paired samples" in t for t in found), found
    lo = min(r["rmse"] for r in fo) * 1e3
    assert any(f"RMS position error spans {_n(lo)}-" in t for t in found), found
    assert any(t.count("(median ") == 2 for t in found)  # both controllers' spread


def test_effect_words_flip_with_the_numbers():
    from cdprlab.report.cables import effect_finding

    ideal = {"rmse": 1.0e-3, "max_error": 2.0e-3, "chattering": 10.0, "tension_min": 50.0, "tension_max": 300.0}
    real = {**ideal, "rmse": 1.5e-3, "chattering": 40.0, "slack_intervals": 0}
    diff = {"d_tension": 12.0, "rms_d_tension": 3.0, "d_position": 1e-4}
    text = effect_finding("Case", "sag", "FO-SMC", ideal, real, diff).text
    assert "sag raises the RMS position error, 1.000 → 1.500 mm (+50.00 %)" in text
    assert "leaves about the same (within ±1 %) the largest" in text and "(× 4)" in text
    assert "up to 12.00 N (RMS 3.000 N)" in text and "no cable goes slack" in text
    f = effect_finding("Case", "sag", "FO-SMC", ideal, {**real, "rmse": 0.5e-3, "slack_intervals": 3}, diff)
    assert "sag lowers the RMS position error, 1.000 → 0.5000 mm (-50.00 %)" in f.text
    assert "3 cable-slack intervals" in f.text and f.kind == "warning"


def test_alpha_words_flip_with_the_numbers():
    from cdprlab.report.cables import alpha_verdict

    ideal = {"rmse": 1.0e-3}
    fo, smc = {"rmse": 1.1e-3}, {"rmse": 1.3e-3}
    cat, f = alpha_verdict("Case", "FO-SMC (α = 0.8)", "SMC (α = 1)", fo, smc, ideal, ideal)
    assert cat == "better" and f.kind == "better"
    assert "α = 0.8 helps: FO-SMC (α = 0.8) has the lower RMS position error, 1.100 against 1.300 mm" in f.text
    assert "(0.2000 mm, 15.38 %)" in f.text and "by 0.1000 mm, less than SMC (α = 1)'s 0.3000 mm" in f.text
    cat, f = alpha_verdict(
        "Case", "FO-SMC (α = 0.8)", "SMC (α = 1)", {**fo, "chattering": 30.0}, {**smc, "chattering": 20.0}, ideal, ideal
    )
    assert "Its chattering index is higher than SMC (α = 1)'s: 30.00 against 20.00 N m (+50.00 %)." in f.text
    cat, f = alpha_verdict("Case", "FO-SMC (α = 0.8)", "SMC (α = 1)", smc, fo, ideal, ideal)  # swapped
    assert cat == "worse" and "α = 0.8 does not help" in f.text and "more than" in f.text
    same = {"rmse": 1.305e-3}
    cat, f = alpha_verdict("Case", "FO-SMC (α = 0.8)", "SMC (α = 1)", {"rmse": 1.3e-3}, same, ideal, {"rmse": 1.004e-3})
    assert cat == "same" and "makes no difference beyond ±1 %" in f.text and "about as much as" in f.text


def test_montecarlo_words_flip_with_the_numbers():
    from cdprlab.report.cables import montecarlo_findings

    def rows(fo_rmse):
        out = []
        for s, (E, a, b) in enumerate(zip((20e9, 60e9, 110e9), (1e-3, 2e-3, 3e-3), fo_rmse, strict=True)):
            for name, v in (("SMC", a), ("FO", b)):
                out.append({"sample": s, "controller": name, "status": "completed", "E": E, "rmse": v,
                            "chattering": 1.0, "cost": 0.0})  # fmt: skip
        return out

    lower = [f.text for f in montecarlo_findings(rows((0.5e-3, 1.5e-3, 2.5e-3)), "SMC", "FO")]
    assert any("FO has the lower RMS position error in 3 of 3 paired samples" in t for t in lower)
    assert any(
        "FO's RMS position error spans 0.5000-2.500 mm (median 1.500, a width of 133.33 % of the median) "
        "and rises with E" in t
        for t in lower
    )
    higher = [f.text for f in montecarlo_findings(rows((4.0e-3, 3.5e-3, 3.2e-3)), "SMC", "FO")]
    assert any("FO has the lower RMS position error in 0 of 3 paired samples" in t for t in higher)
    assert any(
        "FO's RMS position error spans 3.200-4.000 mm (median 3.500, a width of 22.86 % of the median) and falls with E"
        in t
        for t in higher
    )


def test_the_sag_compensation_rows_are_the_runs_read_back(cables_report):
    """Every row of sag_compensation.csv is the metrics.csv of its run folder (the joint-space runs of
    cdprlab.sag_comparison, with the report's duration), and the page shows its RMS error."""
    from cdprlab import sag_comparison as SC
    from cdprlab.experiment import load_experiment

    with open(cables_report / "sag_compensation.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(SC.VARIANTS) * len(SC.PRESETS)
    page = html.unescape((cables_report / "report.html").read_text())
    for i, row in enumerate(rows):
        folder = cables_report / "runs" / f"{row['preset']}-{i // len(SC.PRESETS) + 1}"
        exp = load_experiment(folder / "experiment.toml")
        assert exp.controller.type == "joint-pd" and exp.simulation.duration == OVERRIDES["simulation.duration"]
        m = _metrics(folder)
        assert float(row["rmse"]) == pytest.approx(m["rmse"], rel=1e-12)
        assert float(row["max_error"]) == pytest.approx(m["max_error"], rel=1e-12)
        assert _n(float(row["rmse"]) * 1e3) in page


def test_the_sag_compensation_words_flip_with_the_numbers():
    from cdprlab import sag_comparison as SC
    from cdprlab.report.cables import compensation_findings

    (rigid, _p), (sag, _q) = SC.PRESETS
    variant = SC.VARIANTS[0][0]

    def rows(rigid_rmse: float, sag_rmse: float) -> list[dict]:
        base = {"variant": variant, "max_error": 1e-2, "final_error": 1e-3, "feedforward_infeasible_steps": 0,
                "sag_ik_failures": 0, "status": "completed"}  # fmt: skip
        return [{**base, "ik": rigid, "rmse": rigid_rmse}, {**base, "ik": sag, "rmse": sag_rmse}]

    better = [f.text for _s, c, f in compensation_findings(rows(15.5e-3, 0.26e-3)) if c == "better"]
    assert any(f"{variant}: the IK with sag has a lower RMS position error than the rigid IK: 0.2600 against "
               "15.50 mm" in t for t in better)  # fmt: skip
    worse = [f.text for _s, c, f in compensation_findings(rows(0.26e-3, 15.5e-3)) if c == "worse"]
    assert any(f"{variant}: the IK with sag has a higher RMS position error than the rigid IK" in t for t in worse)
    failed = rows(1e-3, 1e-3)
    failed[1]["sag_ik_failures"] = 4
    assert any("4 failed catenary IK solves" in f.text for _s, _c, f in compensation_findings(failed))


def test_the_sag_seen_from_the_anchor_is_the_sag_of_the_cable():
    """cable_sags solves each cable from its anchor end with the anchor-end tension: the same cable as the
    forward solution (catenary_forces from the platform end with a known L0) and the same sag."""
    from types import SimpleNamespace

    from cdprlab.cables import catenary_forces, catenary_sag, catenary_tensions
    from cdprlab.experiment import load_experiment
    from cdprlab.report.cables_figures import cable_sags

    exp = load_experiment("cogiro-sag")
    robot, cab = exp.robot, exp.cables
    w = cab.mass_per_length * 9.81
    X = np.array([0.3, -0.2, 1.8, 1.0, 0.0, 0.0, 0.0])
    B = robot.platform_points(X)
    a = np.asarray(robot.anchors, float)
    x = np.linalg.norm((a - B)[:, :2], axis=1)
    z = (a - B)[:, 2]
    L0 = np.hypot(x, z) * (1.0 - 3e-4)  # stretched by 300 N-ish on EA ~ 1e6 N
    H, V = catenary_forces(x, z, L0, cab.EA, w)[:2]
    _ta, tb = catenary_tensions(H, V, L0, w)
    expect = catenary_sag(H, V, L0, cab.EA, w, normal=True)
    run = SimpleNamespace(experiment=exp, t=np.zeros(1), X=X[None, :], tension=np.asarray(tb)[None, :])
    _t, sag = cable_sags(run, samples=1)
    np.testing.assert_allclose(sag[0], expect, rtol=1e-8)
    assert np.all(expect > 1e-4)  # centimetre-scale sag at a few hundred newtons


def test_the_sag_words_are_the_sag_table(cables_report):
    with open(cables_report / "sag.csv") as fh:
        rows = list(csv.DictReader(fh))
    found = [
        f["text"] for f in json.loads((cables_report / "findings.json").read_text()) if "sag by up to" in f["text"]
    ]
    assert len(found) == 2
    for ctrl, text in zip(("fosmc", "smc"), found, strict=True):
        vals = [float(v) for r in rows if r["run"] == f"cogiro-sag-{ctrl}" for k, v in r.items() if k.startswith("sag")]
        assert f"sag by up to {_n(max(vals) * 1e3)} mm" in text


def test_tension_spectrum_finds_a_sine():
    from cdprlab.report.cables_figures import tension_spectrum

    t = np.arange(0.0, 2.0, 1e-3)
    x = np.column_stack([100 + 5 * t + 3.0 * np.sin(2 * np.pi * 40.0 * t), 200 + 0.5 * np.sin(2 * np.pi * 90.0 * t)])
    f, a = tension_spectrum(t, x)
    k = int(np.argmax(a))
    assert f[k] == pytest.approx(40.0) and a[k] == pytest.approx(3.0, rel=0.02)  # the trend is removed
    assert a[np.argmin(np.abs(f - 90.0))] == pytest.approx(0.5, rel=0.02)


def test_bad_overrides_are_one_line_and_leave_no_folder(tmp_path, capsys, monkeypatch):
    from test_spatial_report import _cli

    code, out, _err = _cli(["reproduce", "--help"], capsys, monkeypatch)
    assert code == 0 and "cables" in out
    bad = tmp_path / "bad"
    for setting, key in (("controller.type=pid", "controller.type"), ("controller.alpha=1.0", "controller.alpha"),
                         ("cables.damping=-1", "cables.damping")):  # fmt: skip
        code, _out, err = _cli(["reproduce", "cables", "--out", str(bad), "--set", setting], capsys, monkeypatch)
        assert code == 2 and err.count("\n") == 1 and key in err and "Traceback" not in err, err
        assert not bad.exists()


@pytest.mark.browser
def test_the_report_loads_in_chromium(cables_report, tmp_path):
    import base64
    import io

    from PIL import Image
    from test_browser import CHROMIUM, _chromium, _Collect

    if CHROMIUM is None:
        pytest.skip("no chromium binary installed")
    proc = _chromium(["--dump-dom", (cables_report / "report.html").resolve().as_uri()], tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    console = [line for line in proc.stderr.splitlines() if "CONSOLE" in line]
    assert not console, console
    dom = _Collect()
    dom.feed(proc.stdout)
    assert dom.tables >= 6 and len(dom.images) == len(FIGURES)
    for src in dom.images:
        head, _, data = src.partition(",")
        assert head == "data:image/png;base64"
        with Image.open(io.BytesIO(base64.b64decode(data))) as im:
            assert im.size[0] > 200 and im.size[1] > 200
    assert fnd.TIE == 0.01  # the 1 % band the words above use
