"""The page building the reports share (``reproduce paper``, ``spatial``, ``cables``).

The progress display, the date and command of the header line, the CSV and markdown tables beside
the page, the resolved value of a dotted key across a report's runs, the assumptions table read from
the register and the closing "Files and how to change something" section. A report object passed
here has ``overrides`` (dotted keys) and ``runs`` (name -> run with ``result``, ``case`` and
``condition``); everything else stays in the report's own module.
"""

from __future__ import annotations

import csv
import datetime as _dt
import json
import shlex
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

from cdprlab import assumptions as assumptions_register
from cdprlab.report import html as H
from cdprlab.report.runs import flat_settings
from cdprlab.version import __version__


def progress_bar(console: Console | None) -> Progress:
    """The reports' progress display (silent when ``console`` is None)."""
    return Progress(
        SpinnerColumn(),
        TextColumn("{task.description:<22}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        disable=console is None,
    )


def advancer(progress: Progress, task: Any) -> Callable[[], None]:
    """A callback that advances ``task`` by one."""
    return lambda: progress.advance(task)


def now() -> str:
    """The local date and time to the second, ISO 8601 with the offset."""
    return _dt.datetime.now().astimezone().isoformat(timespec="seconds")


def command(report: str, out: Path, overrides: dict[str, Any], quick: bool) -> str:
    """The shell command that writes this report again: ``cdprlab reproduce REPORT --out OUT [--set k=v] [--quick]``."""
    parts = ["cdprlab", "reproduce", report, "--out", str(out)]
    for k, v in overrides.items():
        parts += ["--set", f"{k}={json.dumps(v) if not isinstance(v, str) else v}"]
    if quick:
        parts.append("--quick")
    return shlex.join(parts)


def meta(date: str, seed: int, quick: bool, started: float, cmd: str) -> str:
    """The header line (HTML): version, date, seed, mode, the time the runs took and the command."""
    elapsed = time.perf_counter() - started
    return (
        f"cdprlab {H.esc(__version__)} · generated {H.esc(date)} · seed {seed} · "
        f"{'quick mode · ' if quick else ''}computed in {elapsed:.1f} s before this page was written · "
        f"command <code>{H.esc(cmd)}</code>"
    )


def overrides_paragraph(overrides: dict[str, Any], none_text: str, show: Callable[[Any], str] = str) -> str:
    """The paragraph naming the ``--set`` overrides applied to every run (``none_text`` when there are none)."""
    if overrides:
        listed = ", ".join(f"{k} = {show(v)}" for k, v in overrides.items())
        return H.paragraph(f"Overrides applied to every run: {listed}.")
    return H.paragraph(none_text)


def write_csv(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """``rows`` (dicts with the same keys) as a CSV file with a header line."""
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return path


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A markdown table (cells converted with str), without a trailing newline."""
    md = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    md += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(md)


def number(x: float) -> str:
    """4 significant digits, trailing zeros kept (the controllers differ by about 1 %: 0.9100 against 0.9180),
    whole numbers with thousands separators from 10^4 on."""
    if not np.isfinite(x):
        return "∞" if x > 0 else "n/a"
    if abs(x) >= 1e4:
        return f"{x:,.0f}"
    text = f"{x:#.4g}"
    return text[:-1] if text.endswith(".") else text


def percent(r: float) -> str:
    """A relative difference in percent: two decimals, or two significant digits below 0.01 %."""
    x = r * 100
    return f"{x:.2f} %" if abs(x) >= 0.01 or x == 0 else f"{x:.2g} %"


def value(v: Any) -> str:
    """A setting as the tables show it: floats with %g, lists in brackets."""
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, list):
        return "[" + ", ".join(value(x) for x in v) + "]"
    return str(v)


def event_kinds(events: list[dict[str, Any]]) -> str:
    """The events of a run counted by kind, e.g. "slack: 3, cable-slack: 1", or "none"."""
    counts: dict[str, int] = {}
    for ev in events:
        counts[ev["kind"]] = counts.get(ev["kind"], 0) + 1
    return ", ".join(f"{k}: {v}" for k, v in counts.items()) or "none"


def resolved_values(rep: Any, key: str) -> str:
    """The value of a dotted key in every run of ``rep``, collapsed where the runs agree."""
    seen: dict[str, list[str]] = {}
    for run in rep.runs.values():
        settings = flat_settings(run.result.experiment)
        text = value(settings[key]) if key in settings else "(not a key of this experiment)"
        seen.setdefault(text, []).append(f"{run.case}, {run.condition}")
    mark = " (set by --set)" if key in rep.overrides else ""
    if len(seen) == 1:
        return next(iter(seen)) + mark
    return "; ".join(f"{v} ({', '.join(who)})" for v, who in seen.items()) + mark


def relevant_assumptions(rep: Any, words: Sequence[str], generic: Sequence[str]) -> list[dict[str, Any]]:
    """The register's items whose title names one of ``words`` (an item about a preset "(preset NAME)" only
    when NAME is a preset or robot of the runs) and the items titled in ``generic``."""
    used = {r.preset for r in rep.runs.values()} | {r.result.experiment.robot_base for r in rep.runs.values()}
    out = []
    for item in assumptions_register.load():
        title = item["item"]
        if "(preset " in title and title.split("(preset ", 1)[1].rstrip(")") not in used:
            continue
        if title in generic or any(w in title.lower() for w in words):
            out.append(item)
    return out


def assumptions_section(rep: Any, items: Iterable[dict[str, Any]], title: str, intro: str, resolved_header: str) -> str:
    """The assumptions table: item, value, source, reason and the value of its keys in the runs of ``rep``."""
    rows = []
    for item in items:
        keys = item.get("keys", [])
        resolved = "; ".join(f"{k} = {resolved_values(rep, k)}" for k in keys) or "(no key)"
        rows.append([item["item"], item["value"], item["source"], item["reason"], resolved])
    return H.section(
        title,
        H.paragraph(intro),
        H.table(["item", "value", "source", "reason", resolved_header], rows),
        anchor="assumptions",
    )


def files_section(folder: Path, what: str, change: str) -> str:
    """The closing section: what the folder holds (``what``), how to change a setting (``change``), the files."""
    return H.section(
        "Files and how to change something",
        H.paragraph(what),
        H.paragraph(change),
        H.files_table(folder),
        anchor="files",
    )
