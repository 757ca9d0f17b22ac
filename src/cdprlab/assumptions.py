"""The assumptions register: every value the paper does not fix, with its source.

The data live in ``cdprlab/data/assumptions.toml``; ``docs/assumptions.md`` is generated
from it (``python -m cdprlab.assumptions > docs/assumptions.md``) and the reports read it.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from typing import Any


def load() -> list[dict[str, Any]]:
    """The register: a list of {item, value, source, reason, keys}."""
    text = (resources.files("cdprlab") / "data" / "assumptions.toml").read_text()
    return list(tomllib.loads(text)["item"])


def markdown() -> str:
    rows = [
        "# Assumptions",
        "",
        "Every value the paper (Ansari and Siavashi) does not fix, with its source. Generated from",
        "`src/cdprlab/data/assumptions.toml` by `python -m cdprlab.assumptions`; the reports read the same file.",
        "Sources: **paper** (fixed by the paper), **KNTU** (CASPR's model of the KNTU planar robot),",
        "**assumption** (this project's choice; the reason says why).",
        "",
        "| item | value | source | reason | keys |",
        "|---|---|---|---|---|",
    ]
    for it in load():
        keys = ", ".join(f"`{k}`" for k in it["keys"])
        rows.append(f"| {it['item']} | {it['value']} | {it['source']} | {it['reason']} | {keys} |")
    return "\n".join(rows) + "\n"


if __name__ == "__main__":
    print(markdown(), end="")
