"""Studies at scale: sweeps, Monte Carlo robustness and tuning over many runs.

``load_study(name_or_path)`` reads and validates a study file; ``run_study`` runs a sweep
or a Monte Carlo study and ``run_tune`` a tuning study, into an output folder that can
be resumed after any interruption. Both take any ``concurrent.futures.Executor``
(``open_executor`` builds the CLI's Dask one). See docs/studies.md.
"""

from cdprlab.studies.engine import open_executor
from cdprlab.studies.runner import run_study
from cdprlab.studies.spec import Study, load_study, preset_names
from cdprlab.studies.tune import run_tune

__all__ = ["Study", "load_study", "open_executor", "preset_names", "run_study", "run_tune"]
