"""The reproduction: files, numbers consistent with independent runs, overrides, atomic output."""

from __future__ import annotations

import csv
import html as htmllib
import re
import subprocess
import sys

import numpy as np
import pytest

from cdprlab.errors import ConfigError
from cdprlab.experiment import load_experiment
from cdprlab.report import findings as fnd
from cdprlab.report.paper import QUICK_ALPHAS, QUICK_K_FACTORS, QUICK_LAMBDA_FACTORS, reproduce
from cdprlab.simulation import simulate

RUNS = {
    "case1-disturbed": ("paper-case1", {}),
    "case1-undisturbed": ("paper-case1", {"disturbance.type": "none"}),
    "case2-disturbed": ("paper-case2", {}),
    "case2-undisturbed": ("paper-case2", {"disturbance.type": "none"}),
}


def _rows(folder):
    with open(folder / "comparison.csv") as fh:
        return list(csv.DictReader(fh))


def test_files(quick_report):
    for name in ["report.html", "comparison.csv", "comparison.md", "conditions.json", "animation.gif"]:
        assert (quick_report / name).is_file(), name
    for stem in [
        "fig1_case1",
        "fig2_case2",
        "fig1_case1_undisturbed",
        "fig2_case2_undisturbed",
        "gain_sweep",
        "alpha_sweep",
    ]:
        for ext in ("png", "pdf"):
            path = quick_report / "figures" / f"{stem}.{ext}"
            assert path.stat().st_size > 5000, path
    for run in RUNS:
        for name in ("experiment.toml", "timeseries.csv", "metrics.csv", "events.csv"):
            assert (quick_report / "runs" / run / name).is_file()
    assert not list(quick_report.parent.glob(".paper.tmp-*"))  # the atomic build folder is gone


def test_table_matches_independent_runs(quick_report, quick_overrides):
    rows = _rows(quick_report)
    assert len(rows) == 4
    by = {(r["preset"], r["condition"]): r for r in rows}
    for preset, cond, label in [
        ("paper-case1", {}, "with disturbance"),
        ("paper-case2", {"disturbance.type": "none"}, "without disturbance"),
    ]:
        m = simulate(load_experiment(preset, {**quick_overrides, **cond})).metrics()
        row = by[(preset, label)]
        for key in ("rmse", "chattering", "tension_min", "max_error"):
            assert float(row[key]) == pytest.approx(m[key], rel=1e-12, abs=0), key


def test_resolved_experiment_reruns_to_the_same_numbers(quick_report):
    folder = quick_report / "runs" / "case2-undisturbed"
    exp = load_experiment(folder / "experiment.toml")
    assert exp.disturbance.type == "none" and exp.controller.alpha == 0.8 and exp.simulation.duration == 1.0
    m = simulate(exp).metrics()
    with open(folder / "metrics.csv") as fh:
        stored = {r["metric"]: float(r["value"]) for r in csv.DictReader(fh)}
    assert stored["rmse"] == pytest.approx(m["rmse"], rel=1e-12)
    assert stored["chattering"] == pytest.approx(m["chattering"], rel=1e-12)


def test_report_text_follows_the_numbers(quick_report):
    page = htmllib.unescape((quick_report / "report.html").read_text())
    rows = {(r["preset"], r["condition"]): r for r in _rows(quick_report)}
    r1 = float(rows[("paper-case1", "with disturbance")]["rmse"])
    r2 = float(rows[("paper-case2", "with disturbance")]["rmse"])
    word = fnd.verdict(r1, r2)
    sentence = f"With disturbance, Case II (α = 0.8) has a {word} RMSE of the position error than Case I (α = 1)"
    if word == "about the same":
        sentence = "With disturbance, Case II (α = 0.8) and Case I (α = 1) have about the same RMSE"
    assert sentence in page
    assert f"{fnd.fmt('rmse', r2)} against {fnd.fmt('rmse', r1)}" in page
    # the version, the date and the override (resolved from the runs, not hard-coded)
    import cdprlab

    assert f"cdprlab {cdprlab.__version__}" in page
    assert re.search(r"generated \d{4}-\d\d-\d\dT", page)
    assert "simulation.duration = 1 (set by --set)" in page
    # the assumptions register is there, item by item
    from cdprlab.assumptions import load

    for item in load():
        assert htmllib.unescape(item["item"]) in page


def test_sweep_grid_sizes(quick_report):
    with open(quick_report / "sweeps" / "gain_sweep.csv") as fh:
        gains = list(csv.DictReader(fh))
    assert len(gains) == 2 * len(QUICK_LAMBDA_FACTORS) * len(QUICK_K_FACTORS)
    assert {float(r["alpha"]) for r in gains} == {1.0, 0.8}
    with open(quick_report / "sweeps" / "alpha_sweep.csv") as fh:
        orders = list(csv.DictReader(fh))
    assert sorted({float(r["alpha"]) for r in orders}) == sorted(QUICK_ALPHAS)
    # the alpha = 0.8 run of the order sweep with disturbance is Case II (the same experiment, same seed)
    case2 = next(
        r for r in _rows(quick_report) if r["preset"] == "paper-case2" and r["condition"] == "with disturbance"
    )
    row = next(r for r in orders if r["condition"] == "disturbed" and float(r["alpha"]) == 0.8)
    assert float(row["rmse"]) == pytest.approx(float(case2["rmse"]), rel=1e-12)
    # and Lambda = Lambda0, K = K0 of the gain sweep is Case I for alpha = 1
    case1 = next(
        r for r in _rows(quick_report) if r["preset"] == "paper-case1" and r["condition"] == "with disturbance"
    )
    g = next(
        r for r in gains if float(r["alpha"]) == 1.0 and float(r["lambda_factor"]) == 1 and float(r["k_factor"]) == 1
    )
    assert float(g["rmse"]) == pytest.approx(float(case1["rmse"]), rel=1e-12)
    assert np.isfinite(float(g["chattering"]))


def test_bad_override_leaves_the_folder_alone(tmp_path):
    out = tmp_path / "paper"
    out.mkdir()
    (out / "keep.txt").write_text("old")
    with pytest.raises(ConfigError):
        reproduce(out, {"controller.alpha": 1.5}, quick=True)
    with pytest.raises(ConfigError, match="fosmc"):
        reproduce(out, {"controller.type": "hold"}, quick=True)
    assert [p.name for p in out.iterdir()] == ["keep.txt"]
    assert not list(tmp_path.glob(".paper.tmp-*"))


def test_cli_bad_set_is_one_line_and_exit_2(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-c", "from cdprlab.cli import main; main()", "reproduce", "paper", "--out",
         str(tmp_path / "p"), "--quick", "--set", "controller.nonsense=1"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "controller.nonsense" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_process_pool_gives_the_serial_numbers():
    from cdprlab.report.sweeps import run_sweep

    jobs = [
        (f"a{a}", "paper-case2", {"simulation.duration": 0.5, "controller.alpha": a}, {"alpha": a}) for a in (0.7, 0.9)
    ]
    serial = run_sweep(jobs, workers=1)
    pooled = run_sweep(jobs, workers=2)  # the studies' Dask LocalCluster
    assert [r.label for r in pooled] == ["a0.7", "a0.9"]
    for s, p in zip(serial, pooled, strict=True):
        np.testing.assert_equal(s.metrics, p.metrics)  # NaN (e.g. no samples after the transient) equals NaN
        assert s.status == p.status
    assert serial[0].metrics["rmse"] != serial[1].metrics["rmse"]  # the override reached the runs
