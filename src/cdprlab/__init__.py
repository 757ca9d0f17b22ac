"""cdprlab: model, simulate and control cable-driven parallel robots."""

from typing import TYPE_CHECKING

from cdprlab.version import __version__

if TYPE_CHECKING:
    from cdprlab.batch import simulate_many
    from cdprlab.errors import (
        CdprlabError,
        ConfigError,
        InfeasibleTensions,
        KinematicsError,
        WorkspaceError,
    )
    from cdprlab.experiment import Experiment, load_experiment
    from cdprlab.robot import Robot, load_robot
    from cdprlab.simulation import Result, simulate
    from cdprlab.stepping import SteppingController, controller_for

#: public name -> the module that defines it (imported on first use: ``import cdprlab.cli`` and the
#: commands that need no simulation stay light)
_WHERE = {
    "simulate_many": "cdprlab.batch",
    "CdprlabError": "cdprlab.errors",
    "ConfigError": "cdprlab.errors",
    "InfeasibleTensions": "cdprlab.errors",
    "KinematicsError": "cdprlab.errors",
    "WorkspaceError": "cdprlab.errors",
    "Experiment": "cdprlab.experiment",
    "load_experiment": "cdprlab.experiment",
    "Robot": "cdprlab.robot",
    "load_robot": "cdprlab.robot",
    "Result": "cdprlab.simulation",
    "simulate": "cdprlab.simulation",
    "SteppingController": "cdprlab.stepping",
    "controller_for": "cdprlab.stepping",
}


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module 'cdprlab' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(_WHERE[name]), name)


__all__ = [
    "CdprlabError",
    "Experiment",
    "Result",
    "ConfigError",
    "InfeasibleTensions",
    "KinematicsError",
    "Robot",
    "SteppingController",
    "WorkspaceError",
    "controller_for",
    "load_experiment",
    "load_robot",
    "simulate",
    "simulate_many",
    "__version__",
]
