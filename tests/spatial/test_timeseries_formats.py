"""`cdprlab run --format mat / parquet`: the time series read back with scipy.io.loadmat and pyarrow equal the CSV
written beside them (to its 10 significant digits) and the run's arrays (exactly)."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from cdprlab import cli


def _cli(args, capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["cdprlab", *args])
    try:
        cli.main()
        code = 0
    except SystemExit as exc:
        code = exc.code
    return code, capsys.readouterr().err


def _csv(path):
    with open(path) as fh:
        cols = fh.readline().strip().split(",")
    return cols, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


@pytest.mark.parametrize("preset", ["ipanema3-helix", "paper-case2"])
def test_mat_and_parquet_read_back_equal_the_csv(preset, tmp_path, capsys, monkeypatch):
    import pyarrow.parquet as pq
    from scipy.io import loadmat

    out = tmp_path / "run"
    args = ["run", preset, "--out", str(out), "--set", "simulation.duration=0.3", "--format", "mat"]
    code, err = _cli([*args, "--format", "parquet"], capsys, monkeypatch)
    assert code == 0, err
    cols, csv = _csv(out / "timeseries.csv")
    assert csv.shape == (301, len(cols))
    mat = loadmat(out / "timeseries.mat")
    names = [str(np.asarray(c).ravel()[0]) for c in mat["columns"].ravel()]
    assert names == cols
    assert mat["data"].shape == csv.shape
    # the CSV keeps 10 significant digits; the .mat file keeps float64
    np.testing.assert_allclose(mat["data"], csv, rtol=1e-9, atol=1e-300)
    for j, name in enumerate(cols):
        assert mat[name].shape == (csv.shape[0], 1), name
        np.testing.assert_array_equal(mat[name][:, 0], mat["data"][:, j])
    table = pq.read_table(out / "timeseries.parquet")
    assert table.column_names == cols
    np.testing.assert_array_equal(np.column_stack([table[c].to_numpy() for c in cols]), mat["data"])
    # and both equal the run itself, bit for bit (the CSV is the rounded copy)
    from cdprlab.experiment import load_experiment
    from cdprlab.io import timeseries_table
    from cdprlab.simulation import simulate

    again = simulate(load_experiment(out / "experiment.toml"))
    np.testing.assert_array_equal(timeseries_table(again)[1], mat["data"])


def test_default_writes_csv_only_and_a_bad_format_is_one_line(tmp_path, capsys, monkeypatch):
    out = tmp_path / "csv"
    code, err = _cli(["run", "paper-hold", "--out", str(out), "--set", "simulation.duration=0.1"], capsys, monkeypatch)
    assert code == 0, err
    assert not (out / "timeseries.mat").exists() and not (out / "timeseries.parquet").exists()
    bad = tmp_path / "bad"
    code, err = _cli(["run", "paper-hold", "--out", str(bad), "--format", "xlsx"], capsys, monkeypatch)
    assert code == 2
    assert err.count("\n") == 1 and "--format" in err and "xlsx" in err and "mat" in err
    assert "Traceback" not in err and not bad.exists()
