"""Spatial robots' 6-D disturbance wrench, and the former home of the 3-D paths (re-exported).

The 3-D paths (``circle-3d``, ``helix``, ``point-to-point``, ``csv-pose``) live in
:mod:`cdprlab.trajectory` with the planar ones, one registry for both; the names below keep
working. A spatial reference row is [p_d (3), q_d (4), p_d' (3), omega_d (3), p_d'' (3),
omega_d' (3)] (19 values, SI, angular rates in the base frame).

Disturbance (``[disturbance] type = "wrench"``): per axis (fx, fy, fz, mx, my, mz) a sinusoid
a_k sin(2 pi f_k t + phase_k) plus a step ``step_value`` from ``step_time`` on (N, N m, base
frame, torque about the platform origin).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numba import njit

from cdprlab import config
from cdprlab.config import field
from cdprlab.core.component import Built
from cdprlab.core.kernels import JIT
from cdprlab.trajectory import TRAJECTORIES, sample, trajectory_from_mapping
from cdprlab.trajectory.circle3d import Circle3D, Helix
from cdprlab.trajectory.csv_pose import CSV_COLUMNS, CsvPose, load_pose_csv
from cdprlab.trajectory.point_to_point import PointToPoint

SPATIAL_TRAJECTORIES = {k: v for k, v in TRAJECTORIES.items() if "spatial" in v.robots}
SpatialTrajectory = Circle3D | Helix | PointToPoint | CsvPose
__all__ = ["CSV_COLUMNS", "Circle3D", "CsvPose", "Helix", "PointToPoint", "SpatialTrajectory", "load_pose_csv"]

ROW = 19


def spatial_trajectory_from_mapping(data: dict, source: str, base_dir: Path | None = None) -> Any:
    """A 3-D path from its ``[trajectory]`` table (cdprlab.trajectory.trajectory_from_mapping)."""
    return trajectory_from_mapping(data, source, base_dir)


def spatial_reference_component(traj: Any, dt: float = 1e-3) -> Built:
    """The 3-D path as a loop component (role ``"reference"``)."""
    return traj.build(0.0, dt)


def sample_spatial(traj: Any, times, dt: float = 1e-3) -> np.ndarray:
    """Reference rows at the given times (s), shape (len(times), 19) (cdprlab.trajectory.sample)."""
    return sample(traj, times, dt)


# ----- 6-D disturbance wrench -----

Vec6 = tuple[float, float, float, float, float, float]
ZERO6: Vec6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class SpatialWrench:
    """External wrench (fx, fy, fz, mx, my, mz) on a spatial platform: sinusoids plus a step, base frame."""

    type: str = "wrench"
    amplitude: Vec6 = field(ZERO6, doc="sinusoid amplitude per axis (N, N, N, N m, N m, N m)")
    frequency: Vec6 = field((0.5,) * 6, check="nonnegative", doc="sinusoid frequency per axis (Hz)")
    phase: Vec6 = field(ZERO6, doc="sinusoid phase per axis (rad)")
    step_time: float = field(5.0, check="nonnegative", doc="time of the step (s)")
    step_value: Vec6 = field(ZERO6, doc="step size per axis (N, N m)")

    robots: ClassVar[tuple[str, ...]] = ("spatial",)
    step: ClassVar[str] = f"{__name__}:wrench6_step"

    def build(self, duration: float, seed: Any = None) -> Built:
        """The wrench as a loop component (role ``"wrench"``)."""
        return spatial_wrench_component(self)


def spatial_wrench_from_mapping(data: dict, source: str) -> SpatialWrench:
    """The ``[disturbance]`` table of type "wrench"."""
    return config.build(SpatialWrench, data, source, "disturbance")


@njit(**JIT)
def wrench6_step(data, t, out):
    """out (6) = sum of a_k sin(2 pi f_k t + phase_k) + step_k [t >= step_time]."""
    p = data[0]
    step_on = t >= p[24]
    for k in range(6):
        a = p[k]
        v = 0.0
        if a != 0.0:
            v = a * np.sin(p[6 + k] * t + p[12 + k])
        if step_on:
            v += p[18 + k]
        out[k] = v


def spatial_wrench_component(dist: SpatialWrench | None) -> Built:
    """The wrench as a loop component (role ``"wrench"``); ``None`` is no disturbance (all zeros)."""
    d = dist or SpatialWrench()
    p = [*d.amplitude, *(2 * np.pi * np.asarray(d.frequency)), *d.phase, *d.step_value, d.step_time]
    return Built({"wrench": d.step}, (np.array(p, float),))


def sample_wrench(dist: SpatialWrench, times) -> np.ndarray:
    """The wrench at the given times, shape (len(times), 6)."""
    data = spatial_wrench_component(dist).data
    ts = np.asarray(times, float).ravel()
    out = np.zeros((ts.size, 6))
    for k, t in enumerate(ts):
        wrench6_step(data, float(t), out[k])
    return out
