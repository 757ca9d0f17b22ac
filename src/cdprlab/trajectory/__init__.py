"""Desired paths X_d(t) with their first and second derivatives: one registry, one module per path.

Each path is a frozen dataclass (its fields are the keys of ``[trajectory]``) that validates itself
(``check``), builds the arrays its compiled step reads (``arrays``), names that step (``step``,
role ``"reference"`` of the loop) and states its metadata: ``robots`` (planar or spatial), its
``smoothness`` (C^k) and a description (:func:`describe`). :data:`TRAJECTORIES` is the one list of
paths: the experiment parser, the error messages and the docs read it. Adding a path is one new
module plus one line here (docs/extending.md, "Add a trajectory").

A planar reference row is [X_d (3), X_d' (3), X_d'' (3)]; a spatial one [p_d (3), q_d (4), p_d' (3),
omega_d (3), p_d'' (3), omega_d' (3)] (19 values, angular rates in the base frame). Paths that move
start from rest (:func:`cdprlab.trajectory.base.phase`, references, sec. 5).
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

import numpy as np

from cdprlab import config
from cdprlab.core.component import Built
from cdprlab.errors import ConfigError
from cdprlab.trajectory.base import ROW_SIZE, PathBase
from cdprlab.trajectory.circle import Circle
from cdprlab.trajectory.circle3d import Circle3D, Helix
from cdprlab.trajectory.csv_path import CsvPath
from cdprlab.trajectory.csv_pose import CsvPose
from cdprlab.trajectory.lemniscate import Lemniscate
from cdprlab.trajectory.point import Point
from cdprlab.trajectory.point_to_point import PointToPoint
from cdprlab.trajectory.quintic import Quintic

#: type name -> path dataclass (the one registry of trajectories, planar and spatial)
TRAJECTORIES: dict[str, Any] = {
    "point": Point,
    "circle": Circle,
    "lemniscate": Lemniscate,
    "quintic": Quintic,
    "csv": CsvPath,
    "circle-3d": Circle3D,
    "helix": Helix,
    "point-to-point": PointToPoint,
    "csv-pose": CsvPose,
}
#: any registered path (a frozen dataclass deriving from PathBase)
Trajectory = Any
DEFAULT_TYPE = "circle"  # [trajectory] without a type: the paper's path


def names(robot_kind: str | None = None) -> list[str]:
    """The registered path types, all or those for ``robot_kind`` ("planar", "spatial")."""
    return [k for k, cls in TRAJECTORIES.items() if robot_kind is None or robot_kind in cls.robots]


def _known() -> str:
    return "; ".join(f"{kind}: {', '.join(names(kind))}" for kind in ROW_SIZE)


def trajectory_from_mapping(data: dict, source: str, base_dir: Path | None = None) -> Trajectory:
    """The path of a ``[trajectory]`` table (ConfigError naming the file and the key on bad input)."""
    kind = data.get("type", DEFAULT_TYPE)
    if not isinstance(kind, str) or kind not in TRAJECTORIES:
        raise ConfigError(source, "trajectory.type", f"unknown type {config.show(kind)} (known: {_known()})")
    traj: Any = config.build(TRAJECTORIES[kind], {**data, "type": kind}, source, "trajectory")
    return traj.check(source, base_dir)


def check_robot(traj: Trajectory, robot_kind: str, source: str) -> None:
    """ConfigError when ``traj`` is not a path for a ``robot_kind`` robot (the message lists the ones that are)."""
    if robot_kind not in traj.robots:
        raise ConfigError(
            source,
            "trajectory.type",
            f"{traj.type!r} is a path for {' and '.join(traj.robots)} robots; the robot is {robot_kind} "
            f"(its paths: {', '.join(names(robot_kind))})",
        )


def describe(cls: Any) -> dict[str, Any]:
    """A path type's metadata: type, description, robots, smoothness, compiled step, TOML keys."""
    import dataclasses

    proto = cls()
    keys = [f.name for f in dataclasses.fields(cls) if f.name != "type"]
    return {
        "type": proto.type,
        "description": cls.description(),
        "robots": cls.robots,
        "smoothness": proto.smoothness,
        "step": cls.step,
        "keys": keys,
    }


def reference_component(traj: Trajectory, duration: float, dt: float) -> Built:
    """The path as a loop component (role ``"reference"``)."""
    return traj.build(duration, dt)


def step_function(name: str) -> Any:
    """The compiled function a ``"module:function"`` step name names."""
    module, _, func = name.partition(":")
    return getattr(importlib.import_module(module), func)


def sample(traj: Trajectory, times, dt: float = 1e-3) -> np.ndarray:
    """X_d, X_d', X_d'' at the given times (s) by the path's own compiled step.

    Returns shape (len(times), 9) for a planar path, (len(times), 19) for a spatial one (the rows above).
    """
    ts = np.asarray(times, float).ravel()
    data = traj.arrays(float(ts.max(initial=0.0)), dt)
    fn = step_function(traj.step)
    out = np.zeros((ts.size, traj.row_size))
    for k, t in enumerate(ts):
        fn(data, float(t), out[k])
    return out


__all__ = [
    "TRAJECTORIES",
    "Circle",
    "Circle3D",
    "CsvPath",
    "CsvPose",
    "Helix",
    "Lemniscate",
    "PathBase",
    "Point",
    "PointToPoint",
    "Quintic",
    "Trajectory",
    "check_robot",
    "describe",
    "names",
    "reference_component",
    "sample",
    "trajectory_from_mapping",
]
