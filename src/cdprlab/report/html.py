"""A self-contained HTML page: inline CSS, images embedded as base64 data URIs, no scripts."""

from __future__ import annotations

import base64
import html
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

MIME = {".png": "image/png", ".gif": "image/gif", ".svg": "image/svg+xml", ".jpg": "image/jpeg"}

CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; max-width: 1200px; margin: 2em auto;
       padding: 0 1em; color: #222; line-height: 1.45; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 2em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.88em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.55em; text-align: left; vertical-align: top; }
th { background: #f2f2f2; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
figure { margin: 1.2em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #444; }
.meta { color: #555; font-size: 0.92em; }
ul.findings li { margin: 0.25em 0; }
li.better::marker { content: "▲ "; color: #2a7; }
li.not-better::marker { content: "▼ "; color: #c33; }
li.warning::marker { content: "! "; color: #c80; }
code { background: #f5f5f5; padding: 0 0.2em; }
details { margin: 0.6em 0; }
.scroll { overflow-x: auto; }
"""


def esc(value: Any) -> str:
    return html.escape(str(value), quote=True)


def data_uri(path: Path) -> str:
    path = Path(path)
    mime = MIME.get(path.suffix.lower(), "application/octet-stream")
    return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def figure(path: Path, caption: str, alt: str = "") -> str:
    return (
        f'<figure><img src="{data_uri(path)}" alt="{esc(alt or caption)}">'
        f"<figcaption>{esc(caption)}</figcaption></figure>"
    )


def table(header: Sequence[str], rows: Iterable[Sequence[Any]], numeric: Sequence[bool] | None = None) -> str:
    """An HTML table; cells are escaped; ``numeric`` right-aligns columns."""
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = []
    for row in rows:
        cells = []
        for k, cell in enumerate(row):
            cls = ' class="num"' if numeric and k < len(numeric) and numeric[k] else ""
            cells.append(f"<td{cls}>{esc(cell)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f'<div class="scroll"><table><thead><tr>{head}</tr></thead><tbody>{"".join(body)}</tbody></table></div>'


def files_table(folder: Path) -> str:
    """The table of the files a report wrote beside its page (sizes in kB), the per-run folders left out."""
    files = sorted(p for p in folder.rglob("*") if p.is_file() and "runs" not in p.relative_to(folder).parts[:1])
    rows = [[str(p.relative_to(folder)), f"{p.stat().st_size / 1e3:.0f}"] for p in files]
    return table(["file", "size (kB)"], rows, numeric=[False, True])


def findings_list(findings: Iterable[Any]) -> str:
    items = "".join(f'<li class="{esc(f.kind)}">{esc(f.text)}</li>' for f in findings)
    return f'<ul class="findings">{items}</ul>'


def section(title: str, *parts: str, anchor: str = "") -> str:
    ident = f' id="{esc(anchor)}"' if anchor else ""
    return f"<section{ident}><h2>{esc(title)}</h2>{''.join(parts)}</section>"


def paragraph(text: str) -> str:
    return f"<p>{esc(text)}</p>"


def page(title: str, meta: str, body: Sequence[str]) -> str:
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{esc(title)}</title><style>{CSS}</style></head>"
        f'<body><h1>{esc(title)}</h1><p class="meta">{meta}</p>{"".join(body)}</body></html>\n'
    )
