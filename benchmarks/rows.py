"""The rows every benchmark returns, and the two ways the suite prints them (text and Markdown)."""

from __future__ import annotations

import math
from typing import Any

Row = dict[str, Any]


def row(group: str, name: str, value: float, unit: str, target: str = "", ok: bool | None = None, **extra: Any) -> Row:
    return {"group": group, "name": name, "value": value, "unit": unit, "target": target, "meets": ok, **extra}


def fmt(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return "" if value is None else ("yes" if value else "NO")
    if isinstance(value, float):
        if math.isnan(value):
            return "n/a"
        if value == 0 or 0.01 <= abs(value) < 1e5:
            return f"{value:.3g}" if abs(value) < 100 else f"{value:,.0f}"
        return f"{value:.3g}"
    return str(value)


def markdown(rows: list[dict[str, Any]]) -> str:
    lines = ["| group | benchmark | value | unit | target | meets |", "|---|---|---:|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['group']} | {r['name']} | {fmt(r['value'])} | {r['unit']} "
            f"| {r.get('target', '')} | {fmt(r.get('meets'))} |"
        )
    return "\n".join(lines)


def text_table(rows: list[dict[str, Any]]) -> str:
    cols = [
        [r["group"] for r in rows],
        [r["name"] for r in rows],
        [fmt(r["value"]) for r in rows],
        [r["unit"] for r in rows],
        [r.get("target", "") for r in rows],
        [fmt(r.get("meets")) for r in rows],
    ]
    heads = ["group", "benchmark", "value", "unit", "target", "meets"]
    widths = [max(len(h), *(len(c) for c in col)) for h, col in zip(heads, cols, strict=True)]
    out = ["  ".join(h.ljust(w) for h, w in zip(heads, widths, strict=True))]
    out.append("  ".join("-" * w for w in widths))
    for i in range(len(rows)):
        cells = [col[i] for col in cols]
        out.append(
            "  ".join(c.rjust(w) if j == 2 else c.ljust(w) for j, (c, w) in enumerate(zip(cells, widths, strict=True)))
        )
    return "\n".join(out)
