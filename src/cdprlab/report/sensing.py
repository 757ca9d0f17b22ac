"""The report section "On encoders and real drives": how each controller changes when it runs on what a
robot measures (encoders, forward kinematics, a sample of delay) through current-loop drives.

The rows come from :func:`cdprlab.sensing_comparison.compare`; every sentence here compares the numbers
of those rows and picks its words ("higher", "lower", "about the same") from the comparison
(:mod:`cdprlab.report.findings`). Used by the paper reproduction; the spatial report can call the same
functions with its own rows.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cdprlab.report import findings as fnd
from cdprlab.report import html as H
from cdprlab.sensing_comparison import COLUMNS

# the metrics the sentences compare (all lower is better), with their name in the text
COMPARED = (
    ("rmse_tracking", "RMS tracking error after the transient", 1e3, "mm"),
    ("max_error_tracking", "largest tracking error after the transient", 1e3, "mm"),
    ("chattering", "chattering (total variation of u)", 1.0, "N m"),
    ("hf_share", "share of u's power above 15 Hz", 100.0, "%"),
)


def _v(value: float, scale: float, unit: str) -> str:
    return f"{fnd.number(value * scale)} {unit}" if np.isfinite(value) else "n/a"


def _pairs(rows: Sequence[dict[str, Any]]) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """(true-state row, measured row) per controller, in the rows' order."""
    out = []
    for row in rows:
        if row["measured"]:
            continue
        measured = [r for r in rows if r["measured"] and r["controller"] == row["controller"]]
        if measured:
            out.append((row, measured[0]))
    return out


def change_findings(rows: Sequence[dict[str, Any]]) -> list[fnd.Finding]:
    """Per controller: how each compared metric and the estimation error change from the true state to the
    measured condition (generated from the numbers)."""
    out = []
    for ideal, meas in _pairs(rows):
        parts = []
        for key, name, scale, unit in COMPARED:
            a, b = float(ideal[key]), float(meas[key])
            v = fnd.verdict(a, b)
            r = fnd.relative(a, b)
            if v == "about the same":
                parts.append(f"its {name} stays about the same ({_v(b, scale, unit)} against {_v(a, scale, unit)})")
            elif v in ("higher", "lower"):
                ratio = b / a if a > 0 else float("nan")
                factor = f", x{ratio:.3g}" if np.isfinite(ratio) and not 2 / 3 < ratio < 1.5 else ""
                word = "grows" if v == "higher" else "falls"
                parts.append(
                    f"its {name} {word} from {_v(a, scale, unit)} to {_v(b, scale, unit)} ({r * 100:+.0f} %{factor})"
                )
            else:
                parts.append(f"its {name} is {_v(b, scale, unit)} against {_v(a, scale, unit)}")
        est, delay = float(meas["estimation_rmse"]), float(meas["delay_rmse"])
        text = f"On {meas['sensing']}, {meas['label']} ({meas['preset']}): " + "; ".join(parts) + "."
        text += f" The RMS estimation error of the pose it is given is {_v(est, 1e6, 'um')}"
        if delay > 0.0 and est > 0.0:
            text += (
                f", of which a one-sample delay alone explains {_v(delay, 1e6, 'um')} "
                f"(the RMS true motion over one sample, {delay / est * 100:.0f} % of it)"
            )
        out.append(fnd.Finding(text + "."))
        if meas["status"] != "completed":
            out.append(fnd.Finding(f"{meas['label']} on {meas['sensing']}: the run {meas['status']}.", "warning"))
    return out


def ranking_findings(rows: Sequence[dict[str, Any]]) -> list[fnd.Finding]:
    """How the last controller compares with the first one, on the true state and on the measured condition,
    and whether the ranking holds (generated from the numbers)."""
    pairs = _pairs(rows)
    if len(pairs) < 2:
        return []
    (i1, m1), (i2, m2) = pairs[0], pairs[-1]
    out = []
    for key, name, scale, unit in COMPARED[:3]:
        before = fnd.verdict(float(i1[key]), float(i2[key]))
        after = fnd.verdict(float(m1[key]), float(m2[key]))
        r = fnd.relative(float(m1[key]), float(m2[key]))
        pct = f" ({r * 100:+.1f} %)" if np.isfinite(r) else ""
        what = "about the same as" if after == "about the same" else f"{after} than"
        text = (
            f"On {m2['sensing']}, the {name} of {m2['label']} is {what} {m1['label']}'s: "
            f"{_v(float(m2[key]), scale, unit)} against {_v(float(m1[key]), scale, unit)}{pct}"
        )
        was = "about the same as" if before == "about the same" else f"{before} than"
        text += (
            "; the same ranking as on the true state."
            if after == before
            else f"; on the true state it was {was} {m1['label']}'s "
            f"({_v(float(i2[key]), scale, unit)} against {_v(float(i1[key]), scale, unit)})."
        )
        kind = "better" if after == "lower" else "not-better"
        out.append(fnd.Finding(text, kind))
    return out


def table_rows(rows: Sequence[dict[str, Any]]) -> tuple[list[str], list[list[str]]]:
    """Header and display cells (the COLUMNS scaled to their units, plus the delay share and the counts)."""
    header = ["controller", "sensing"] + [t for _, t, _ in COLUMNS]
    header += ["one-sample delay alone (um)", "status", "fk-failed samples", "saturated steps", "rate-limited steps"]
    cells = []
    for r in rows:
        line = [r["controller"], r["sensing"]] + [fnd.number(r[k] * s) for k, _, s in COLUMNS]
        line += [fnd.number(r["delay_rmse"] * 1e6), r["status"]]
        line += [str(r["fk_failed_steps"]), str(r["saturated_steps"]), str(r["rate_limited_steps"])]
        cells.append(line)
    return header, cells


def write_csv(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """The rows in SI units as CSV."""
    from cdprlab.report.page import write_csv as write

    return write(rows, path)


def section(rows: Sequence[dict[str, Any]], note: str, anchor: str = "sensing") -> str:
    """The HTML section: what was run (``note``), the table and the generated sentences."""
    header, cells = table_rows(rows)
    numeric = [False, False] + [True] * len(COLUMNS) + [True, False, True, True, True]
    return H.section(
        "On encoders and real drives",
        H.paragraph(note),
        H.table(header, cells, numeric=numeric),
        "<h3>What changes</h3>",
        H.findings_list(change_findings(rows)),
        "<h3>The two controllers on measurements</h3>",
        H.findings_list(ranking_findings(rows)),
        H.paragraph(
            "Chattering is the total variation of the applied drum torques (sum of |u_k - u_(k-1)|); the "
            "estimation error is |p_measured - p_true| at every control sample. Values within "
            f"{fnd.TIE * 100:g} % of each other are called “about the same”. sensing.csv has the values in SI units."
        ),
        anchor=anchor,
    )
