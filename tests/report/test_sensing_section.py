"""The reproduction's section on encoders and real drives: its numbers are the runs', its words follow them."""

from __future__ import annotations

import csv
import html as htmllib

import pytest

from cdprlab.report.sensing import change_findings, ranking_findings


def _read(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def test_sensing_rows_repeat_the_main_runs_and_change_on_encoders(quick_report):
    rows = _read(quick_report / "sensing.csv")
    assert len(rows) == 4 and [r["measured"] for r in rows] == ["False", "True", "False", "True"]
    main = {r["preset"]: r for r in _read(quick_report / "comparison.csv") if r["condition"] == "with disturbance"}
    for r in rows:
        if r["measured"] == "False":  # the true-state rows are the main runs with disturbance, recomputed
            for key in ("rmse_tracking", "max_error_tracking", "chattering", "hf_share"):
                assert float(r[key]) == pytest.approx(float(main[r["preset"]][key]), rel=1e-12)
            assert float(r["estimation_rmse"]) == 0.0
        else:  # on encoders: a pose error the controller is given, at least the quantisation
            assert float(r["estimation_rmse"]) > 1e-6
            assert r["status"] == "completed"


def test_the_report_sentences_follow_the_numbers(quick_report):
    rows = _read(quick_report / "sensing.csv")
    page = htmllib.unescape((quick_report / "report.html").read_text())
    assert "On encoders and real drives" in page
    for ideal, meas in zip(rows[::2], rows[1::2], strict=True):
        grew = float(meas["rmse_tracking"]) > float(ideal["rmse_tracking"])
        word = "grows" if grew else "falls"
        assert f"{meas['label']} ({meas['preset']}): its RMS tracking error after the transient {word}" in page


def _rows(a_track, b_track, a_chat, b_chat):
    base = {"max_error_tracking": 1e-3, "hf_share": 0.9, "estimation_rmse": 2e-4, "delay_rmse": 1e-4}
    base |= {"status": "completed", "sensing": "encoders", "preset": "p"}
    out = []
    for label, (t0, t1), (c0, c1) in (("A", a_track, a_chat), ("B", b_track, b_chat)):
        for measured, t, c in ((False, t0, c0), (True, t1, c1)):
            out.append({**base, "controller": label, "label": label, "measured": measured})
            out[-1] |= {"rmse_tracking": t, "chattering": c, "estimation_rmse": 2e-4 if measured else 0.0}
    return out


def test_words_flip_with_the_numbers():
    up = change_findings(_rows((1e-4, 3e-4), (1e-4, 3e-4), (100.0, 50.0), (100.0, 50.0)))
    down = change_findings(_rows((3e-4, 1e-4), (3e-4, 1e-4), (50.0, 100.0), (50.0, 100.0)))
    assert "tracking error after the transient grows from 0.1 mm to 0.3 mm" in up[0].text
    assert "chattering (total variation of u) falls from 100 N m to 50 N m" in up[0].text
    assert "tracking error after the transient falls from 0.3 mm to 0.1 mm" in down[0].text
    assert "of which a one-sample delay alone explains 100 um" in up[0].text and "50 % of it" in up[0].text
    # B better than A on encoders but not on the true state: the ranking sentence says so
    rank = ranking_findings(_rows((1e-4, 4e-4), (0.5e-4, 3e-4), (100.0, 50.0), (100.0, 50.0)))
    assert "of B is lower than A's: 0.3 mm against 0.4 mm" in rank[0].text
    assert "the same ranking as on the true state" in rank[0].text
    rank = ranking_findings(_rows((1e-4, 4e-4), (2e-4, 3e-4), (100.0, 50.0), (100.0, 50.0)))
    assert "on the true state it was higher than A's" in rank[0].text and rank[0].kind == "better"
    same = ranking_findings(_rows((1e-4, 4e-4), (2e-4, 4e-4), (100.0, 50.0), (100.0, 50.0)))
    assert "is about the same as A's" in same[0].text and same[0].kind == "not-better"
