"""The studies (sweep, Monte Carlo, tune) run on spatial experiments unchanged: the same commands and study
files, a spatial base; every row equals a direct `simulate` of the same experiment (short runs, tiny grids)."""

from __future__ import annotations

import json

import pytest
from studyutil import cli, read_rows

from cdprlab.experiment import load_experiment
from cdprlab.simulation import simulate

SWEEP = """
name = "spatial-sweep"
kind = "sweep"
base = "ipanema3-helix"
seed = 5
chunk_size = 2
metrics = ["rmse", "rmse_rotation", "chattering", "tension_min"]

[set]
"simulation.duration" = 0.3

[grid]
"controller.alpha" = [0.8, 1.0]
"""

MONTECARLO = """
name = "spatial-mc"
kind = "montecarlo"
base = "ipanema3-helix-disturbed"
samples = 2
seed = 7
chunk_size = 2
metrics = ["rmse", "max_error", "rmse_rotation", "chattering"]

[set]
"simulation.duration" = 0.3

[distributions]
"uncertainty.mass_scale" = { dist = "uniform", low = 1.0, high = 1.3 }
"disturbance.amplitude" = { dist = "uniform", low = [10.0, 10.0, 0.0, 0.5, 0.0, 0.0], high = HIGH }

[[controllers]]
name = "SMC"
"controller.alpha" = 1.0

[[controllers]]
name = "FO-SMC"
"controller.alpha" = 0.8
""".replace("HIGH", "[40.0, 40.0, 0.0, 1.5, 0.0, 0.0]")

TUNE = """
name = "spatial-tune"
kind = "tune"
base = "cogiro-pick"
seed = 3
chunk_size = 2
metrics = ["rmse", "itae", "chattering"]

[set]
"simulation.duration" = 0.3

[distributions]
"uncertainty.mass_scale" = { dist = "uniform", low = 1.0, high = 1.2 }

[[controllers]]
name = "FO-SMC"

[tune]
scenarios = 1
validation = 2
budget = 4
popsize = 4
sigma0 = 0.2

[tune.parameters]
"controller.alpha" = { low = 0.5, high = 1.0, initial = 0.8 }
"controller.Lambda" = { low = 5.0, high = 20.0, initial = 10.0, log = true }
"""


def _direct(base: str, row: dict, keys: list[str]) -> dict:
    overrides = {"simulation.duration": 0.3, "simulation.seed": row["seed"], **{k: row[k] for k in keys}}
    return simulate(load_experiment(base, overrides)).metrics()


def test_sweep_on_a_spatial_experiment(tmp_path):
    spec = tmp_path / "sweep.toml"
    spec.write_text(SWEEP)
    proc = cli("sweep", str(spec), "--out", str(tmp_path / "s"), "--workers", "0")
    assert proc.returncode == 0, proc.stderr
    rows = read_rows(tmp_path / "s" / "report" / "metrics.parquet")
    assert [r["controller.alpha"] for r in rows] == [0.8, 1.0]
    for r in rows:
        m = _direct("ipanema3-helix", r, ["controller.alpha"])
        for key in ("rmse", "rmse_rotation", "chattering", "tension_min"):
            assert r[key] == pytest.approx(m[key], rel=1e-12), key
    assert rows[0]["rmse"] != rows[1]["rmse"]  # the swept order reaches the spatial controller


def test_montecarlo_on_a_spatial_experiment(tmp_path):
    spec = tmp_path / "mc.toml"
    spec.write_text(MONTECARLO)
    proc = cli("montecarlo", str(spec), "--out", str(tmp_path / "m"), "--workers", "0")
    assert proc.returncode == 0, proc.stderr
    rows = read_rows(tmp_path / "m" / "report" / "metrics.parquet")
    assert len(rows) == 4 and {r["controller"] for r in rows} == {"SMC", "FO-SMC"}
    alpha = {"SMC": 1.0, "FO-SMC": 0.8}
    for r in rows:
        overrides = json.loads(r["overrides"])  # the row's sampled values (a 6-vector amplitude included)
        assert overrides["controller.alpha"] == alpha[r["controller"]]
        assert len(overrides["disturbance.amplitude"]) == 6
        assert overrides["disturbance.amplitude"][0] == r["disturbance.amplitude[0]"]
        exp = load_experiment(
            "ipanema3-helix-disturbed", {"simulation.duration": 0.3, "simulation.seed": r["seed"], **overrides}
        )
        m = simulate(exp).metrics()
        for key in ("rmse", "max_error", "rmse_rotation", "chattering"):
            assert r[key] == pytest.approx(m[key], rel=1e-12), key


def test_tune_on_a_spatial_experiment(tmp_path):
    spec = tmp_path / "tune.toml"
    spec.write_text(TUNE)
    proc = cli("tune", str(spec), "--out", str(tmp_path / "t"), "--workers", "0")
    assert proc.returncode == 0, proc.stderr
    best = json.loads((tmp_path / "t" / "report" / "summary.json").read_text())["best"]["FO-SMC"]
    assert best["evaluations"] == 4
    assert 0.5 <= best["params"]["controller.alpha"] <= 1.0 and 5.0 <= best["params"]["controller.Lambda"] <= 20.0
    rows = read_rows(tmp_path / "t" / "report" / "metrics.parquet")
    assert len(rows) == 8
    for r in rows:  # tuning and validation runs alike: the spatial run of the row's own overrides
        exp = load_experiment(
            "cogiro-pick", {"simulation.duration": 0.3, "simulation.seed": r["seed"], **json.loads(r["overrides"])}
        )
        m = simulate(exp).metrics()
        for key in ("rmse", "itae", "chattering"):
            assert r[key] == pytest.approx(m[key], rel=1e-12), key
