"""Studies at scale: sweeps, Monte Carlo robustness and tuning over many runs.

``load_study(name_or_path)`` reads and validates a study file; ``run_study`` runs a sweep
or a Monte Carlo study and ``run_tune`` a tuning study, into an output folder that can
be resumed after any interruption. Both take any ``concurrent.futures.Executor``
(``open_executor`` builds the CLI's Dask one). See docs/studies.md.

The names are imported on first use (PEP 562), so that ``cdprlab run`` does not load
pyarrow and Dask at start-up only because the CLI registers the study commands.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cdprlab.studies.engine import open_executor
    from cdprlab.studies.runner import run_study
    from cdprlab.studies.spec import Study, load_study, preset_names
    from cdprlab.studies.tune import run_tune

_WHERE = {
    "open_executor": "cdprlab.studies.engine",
    "run_study": "cdprlab.studies.runner",
    "Study": "cdprlab.studies.spec",
    "load_study": "cdprlab.studies.spec",
    "preset_names": "cdprlab.studies.spec",
    "run_tune": "cdprlab.studies.tune",
}

__all__ = ["Study", "load_study", "open_executor", "preset_names", "run_study", "run_tune"]


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'cdprlab.studies' has no attribute {name!r}")
    return getattr(importlib.import_module(_WHERE[name]), name)
