"""cdprlab: model, simulate and control cable-driven parallel robots."""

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

__version__ = "0.1.0"

__all__ = [
    "CdprlabError",
    "Experiment",
    "Result",
    "ConfigError",
    "InfeasibleTensions",
    "KinematicsError",
    "Robot",
    "WorkspaceError",
    "load_experiment",
    "load_robot",
    "simulate",
    "simulate_many",
    "__version__",
]
