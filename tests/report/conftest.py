"""One quick reproduction shared by the report tests (1 s runs, tiny sweeps)."""

from __future__ import annotations

from pathlib import Path

import pytest

OVERRIDES = {"simulation.duration": 1.0}


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory) -> Path:
    from cdprlab.report.paper import reproduce

    out = tmp_path_factory.mktemp("repro") / "paper"
    folder = reproduce(out, dict(OVERRIDES), quick=True)
    assert folder == out
    return out


@pytest.fixture(scope="session")
def quick_overrides() -> dict:
    return dict(OVERRIDES)
