"""Tuning: fair budget and scenarios, bounds, the reported best recomputed from the table, resume."""

from __future__ import annotations

import json
import math
from collections import defaultdict

from studyutil import assert_same_rows, read_rows

from cdprlab.studies import load_study, run_tune


def independent_cost(row, n_steps):
    # the cost of docs/studies.md, written out again: ITAE + 1e-7 chattering + 0.1 slack + 0.1 infeasible share
    if row["status"] != "completed":
        return 1.0
    return row["itae"] + 1e-7 * row["chattering"] + 0.1 * row["slack_share"] + 0.1 * row["infeasible_steps"] / n_steps


def test_tune_small(data, tmp_path):
    study = load_study(data / "small-tune.toml")
    out = run_tune(study, tmp_path / "t")
    rows = read_rows(out / "report" / "metrics.parquet")
    summary = json.loads((out / "report" / "summary.json").read_text())
    tuning = [r for r in rows if r["phase"] == "tune"]
    valid = [r for r in rows if r["phase"] == "validation"]
    n_steps = 1000  # 1 s at 1 kHz

    # same budget and the same scenarios for both controllers
    per = defaultdict(list)
    for r in tuning:
        per[r["controller"]].append(r)
    assert set(per) == {"SMC", "FO-SMC"}
    assert len(per["SMC"]) == len(per["FO-SMC"]) == 8 * 2
    scen = {c: {(r["sample"], r["seed"], r["uncertainty.mass_scale"]) for r in rs} for c, rs in per.items()}
    assert scen["SMC"] == scen["FO-SMC"] and len(scen["SMC"]) == 2

    # bounds, and alpha fixed at 1 for the integer-order controller
    for r in tuning:
        assert 0.3 <= r["controller.alpha"] <= 1.0 and 2.0 <= r["controller.Lambda"] <= 60.0
        assert all(0.5 <= r[f"controller.K[{i}]"] <= 40.0 for i in range(3))
        if r["controller"] == "SMC":
            assert r["controller.alpha"] == 1.0
    assert len({r["controller.alpha"] for r in per["FO-SMC"]}) > 1

    # the cost of each row, and the reported best = the smallest mean cost over the tuning scenarios
    for r in rows:
        assert math.isclose(r["cost"], independent_cost(r, n_steps), rel_tol=1e-12)
    for ctrl in ("SMC", "FO-SMC"):
        evals = defaultdict(list)
        for r in per[ctrl]:
            evals[r["evaluation"]].append(r["cost"])
        means = {e: sum(v) / len(v) for e, v in evals.items()}
        best_eval = min(means, key=lambda e: means[e])
        best = summary["best"][ctrl]
        assert best["evaluation"] == best_eval and math.isclose(best["cost"], means[best_eval])
        tuned = [r for r in valid if r["controller"] == f"{ctrl} tuned"]
        assert len(tuned) == 4
        assert math.isclose(tuned[0]["controller.Lambda"], best["params"]["controller.Lambda"][0])

    # validation scenarios are fresh: none of the tuning plants reappears
    tuning_plants = {r["uncertainty.mass_scale"] for r in tuning}
    assert not tuning_plants & {r["uncertainty.mass_scale"] for r in valid}
    for name in ("report.html", "cost_curve.csv", "summary.csv", "figures/cost_curve.png"):
        assert (out / "report" / name).is_file()


def test_tune_resumes_to_the_same_table(data, tmp_path):
    study = load_study(data / "small-tune.toml")
    whole = run_tune(study, tmp_path / "whole")
    part = tmp_path / "part"
    run_tune(study, part, report=False)
    # as if killed: the last tuning generation of FO-SMC and some validation chunks never reached the disk
    chunks = part / "chunks"
    removed = [p for p in chunks.glob("*.parquet") if p.name.startswith(("tune-c01-g0001", "valid-v01"))]
    assert removed
    for p in removed:
        p.unlink()
    run_tune(study, part)
    assert_same_rows(read_rows(part / "report" / "metrics.parquet"), read_rows(whole / "report" / "metrics.parquet"))
