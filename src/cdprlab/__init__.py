"""cdprlab: model, simulate and control cable-driven parallel robots."""

from cdprlab.errors import (
    CdprlabError,
    ConfigError,
    InfeasibleTensions,
    KinematicsError,
    WorkspaceError,
)
from cdprlab.robot import Robot, load_robot

__version__ = "0.1.0"

__all__ = [
    "CdprlabError",
    "ConfigError",
    "InfeasibleTensions",
    "KinematicsError",
    "Robot",
    "WorkspaceError",
    "load_robot",
    "__version__",
]
