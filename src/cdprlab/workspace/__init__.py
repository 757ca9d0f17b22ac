"""Workspace analysis: where the cables can hold the platform.

Pose-wise tests and margins (:mod:`cdprlab.workspace.pose`, compiled kernels in
:mod:`cdprlab.workspace.kernels`): :func:`wrench_closure_margin`, :func:`capacity_margin`,
:func:`feasible`, :func:`tension_violation`, :func:`static_margin`, :func:`min_cable_distance`,
:func:`platform_penetration`, with :class:`WrenchSet`. Workspaces over grids, orientation sets
and rays from a centre (:mod:`cdprlab.workspace.grid`), jobs and their outputs
(:mod:`cdprlab.workspace.job`, :mod:`cdprlab.workspace.output`). See docs/workspace.md.

The wrench-feasibility check of a desired path before a simulation is :func:`cdprlab.path_check.check_path`
(a pre-run check the simulation calls, so it lives below the simulation, beside :mod:`cdprlab.spatial_checks`).
Every name is imported on first use (PEP 562), so that the CLI, which registers ``cdprlab workspace``, starts
without loading the kernels.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cdprlab.workspace.pose import (
        WrenchSet,
        capacity_margin,
        feasible,
        min_cable_distance,
        platform_penetration,
        static_margin,
        tension_violation,
        wrench_closure_margin,
    )

_WHERE = {
    "WrenchSet": "cdprlab.workspace.pose",
    "wrench_closure_margin": "cdprlab.workspace.pose",
    "capacity_margin": "cdprlab.workspace.pose",
    "tension_violation": "cdprlab.workspace.pose",
    "feasible": "cdprlab.workspace.pose",
    "static_margin": "cdprlab.workspace.pose",
    "min_cable_distance": "cdprlab.workspace.pose",
    "platform_penetration": "cdprlab.workspace.pose",
}

__all__ = [
    "WrenchSet",
    "capacity_margin",
    "feasible",
    "min_cable_distance",
    "platform_penetration",
    "static_margin",
    "tension_violation",
    "wrench_closure_margin",
]


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'cdprlab.workspace' has no attribute {name!r}")
    return getattr(importlib.import_module(_WHERE[name]), name)
