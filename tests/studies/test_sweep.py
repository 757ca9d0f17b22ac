"""A sweep over alpha: rows recomputed one at a time, and the report's products."""

from __future__ import annotations

import json
import re

import pytest
from studyutil import cli, read_rows

from cdprlab.experiment import load_experiment
from cdprlab.simulation import simulate


def test_sweep_rows_and_report(data, tmp_path):
    proc = cli("sweep", str(data / "small-sweep.toml"), "--out", str(tmp_path / "s"), "--workers", "0")
    assert proc.returncode == 0, proc.stderr
    report = tmp_path / "s" / "report"
    rows = read_rows(report / "metrics.parquet")
    assert [r["controller.alpha"] for r in rows] == [0.6, 0.8, 1.0]
    for r in rows:
        exp = load_experiment(
            "paper-case2",
            {"simulation.duration": 1.0, "disturbance.type": "none", "controller.alpha": r["controller.alpha"],
             "simulation.seed": r["seed"]},
        )  # fmt: skip
        m = simulate(exp).metrics()
        assert r["itae"] == pytest.approx(m["itae"], rel=1e-12)
        assert r["chattering"] == pytest.approx(m["chattering"], rel=1e-12)
    summary = json.loads((report / "summary.json").read_text())
    groups = {s["group"] for s in summary["summary"]}
    assert groups == {f"base, controller.alpha={a}" for a in ("0.6", "0.8", "1")}
    page = (report / "report.html").read_text()
    assert "data:image/png;base64," in page
    assert not re.search(r'src="(?!data:)', page)  # self-contained
    assert (report / "figures" / "alpha_cost.png").is_file()
    assert (report / "metrics.csv").read_text().splitlines()[0].startswith('"run","sample","controller"')
