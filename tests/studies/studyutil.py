"""Helpers shared by the study tests."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq

DATA = Path(__file__).parent / "data"
REPO = Path(__file__).resolve().parents[2]
# columns that depend on the machine's load, not on the study
VOLATILE = {"wall_time"}


def read_rows(path: Path) -> list[dict]:
    rows = pq.read_table(path).to_pylist()
    return [{k: v for k, v in r.items() if k not in VOLATILE} for r in rows]


def same(a, b) -> bool:
    """Equal values, NaN equal to NaN."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def assert_same_rows(a: list[dict], b: list[dict]) -> None:
    assert len(a) == len(b)
    for ra, rb in zip(a, b, strict=True):
        assert ra.keys() == rb.keys()
        bad = [k for k in ra if not same(ra[k], rb[k])]
        assert not bad, (ra["run"], {k: (ra[k], rb[k]) for k in bad})


def cli(*args: str, **kw) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.run(
        [sys.executable, "-m", "cdprlab.cli", *args], capture_output=True, text=True, env=env, cwd=REPO, **kw
    )
