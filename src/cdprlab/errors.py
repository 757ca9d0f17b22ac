"""Exception types: one per kind of user mistake.

The CLI turns every :class:`CdprlabError` into one line on stderr and exit status 2.
Anything else that escapes is a bug and keeps its traceback.
"""

from __future__ import annotations


class CdprlabError(Exception):
    """Base class of the errors a user can cause (bad files, impossible requests)."""


class ConfigError(CdprlabError, ValueError):
    """A configuration value is wrong: names the file, the key and the problem."""

    def __init__(self, source: str, key: str, problem: str) -> None:
        self.source = source
        self.key = key
        self.problem = problem
        where = f"{source}: " if source else ""
        keypart = f"{key}: " if key else ""
        super().__init__(f"{where}{keypart}{problem}")


class InfeasibleTensions(CdprlabError):
    """No cable tensions inside [t_min, t_max] produce the requested wrench."""


class WorkspaceError(CdprlabError):
    """A pose or a path leaves the wrench-feasible workspace (or the frame)."""


class KinematicsError(CdprlabError):
    """Forward kinematics did not converge, or a pose is singular."""


class OutputError(CdprlabError):
    """An output folder that cannot be created (its parent is a file, no permission, ...)."""
