"""``circle-3d`` and ``helix``: a circle in any plane, or a helix about its normal (spatial).

Reference row (19 values, as :mod:`cdprlab.models.spatial_model` reads it): [p_d (3), q_d (4),
p_d' (3), omega_d (3), p_d'' (3), omega_d' (3)], SI, angular rates in the base frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
from numba import njit

from cdprlab.config import field
from cdprlab.core.kernels import JIT
from cdprlab.errors import ConfigError
from cdprlab.trajectory.base import PathBase, phase, unit_quaternion

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


@dataclass(frozen=True)
class Circle3D(PathBase):
    """A circle (pitch = 0) or a helix in any plane, at constant speed after a smooth start from rest."""

    type: str = "circle-3d"
    center: Vec3 = field((0.0, 0.0, 0.0), doc="centre of the first turn (m)")
    radius: float = field(0.2, check="positive", doc="radius (m)")
    normal: Vec3 = field((0.0, 0.0, 1.0), doc="normal of the circle's plane (the helix axis); any length > 0")
    pitch: float = field(0.0, doc="advance along the normal per turn (m); 0 = circle")
    period: float = field(5.0, check="positive", doc="time per turn at full speed (s)")
    ramp: float = field(1.0, check="nonnegative", doc="speed ramp-up time from rest (s); 0 = jump")
    start_angle: float = field(0.0, doc="angle of the first point in the plane (rad), from the plane's first axis")
    orientation: Quat = field((1.0, 0.0, 0.0, 0.0), doc="platform orientation (qw, qx, qy, qz), constant")

    robots: ClassVar[tuple[str, ...]] = ("spatial",)
    continuity: ClassVar[int] = 3  # the quintic speed ramp (base.phase)
    step: ClassVar[str] = f"{__name__}:circle3d_step"

    def check(self, source: str, base_dir: Path | None = None) -> Circle3D:
        """The normal must be non-zero and the orientation a quaternion."""
        if not np.linalg.norm(self.normal) > 0.0:
            raise ConfigError(source, "trajectory.normal", "must be a non-zero vector")
        unit_quaternion(self.orientation, source, "trajectory.orientation")
        return self

    def arrays(self, duration: float, dt: float) -> tuple[np.ndarray, ...]:
        """([centre, e1, e2, n, R, pitch / 2 pi, omega, ramp, start angle, q] (21),)."""
        e1, e2, n = plane(self.normal)
        q = unit_quaternion(self.orientation, "", "")
        omega = 2 * np.pi / self.period
        p = [*self.center, *e1, *e2, *n, self.radius, self.pitch / (2 * np.pi), omega, self.ramp, self.start_angle, *q]
        return (np.array(p, float),)


@dataclass(frozen=True)
class Helix(Circle3D):
    """A helix about ``normal`` (default z), ``pitch`` metres per turn."""

    type: str = "helix"
    pitch: float = field(0.1, doc="advance along the axis per turn (m)")


def plane(normal) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An orthonormal (e1, e2, n) with n along ``normal`` (e1 in the x-z plane when possible)."""
    n = np.asarray(normal, float)
    n = n / np.linalg.norm(n)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = helper - n * (helper @ n)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(n, e1), n


@njit(**JIT)
def circle3d_step(data, t, out):
    """out = reference row (19) of :class:`Circle3D` at t."""
    p = data[0]
    th, w, a = phase(t, p[14], p[15])
    ang = p[16] + th
    c = np.cos(ang)
    s = np.sin(ang)
    R = p[12]
    k = p[13]  # pitch / (2 pi): advance per radian
    for i in range(3):
        e1 = p[3 + i]
        e2 = p[6 + i]
        n = p[9 + i]
        out[i] = p[i] + R * (c * e1 + s * e2) + k * th * n
        out[7 + i] = R * (-s * e1 + c * e2) * w + k * w * n
        out[13 + i] = R * (-s * e1 + c * e2) * a - R * (c * e1 + s * e2) * w * w + k * a * n
        out[10 + i] = 0.0
        out[16 + i] = 0.0
    for i in range(4):
        out[3 + i] = p[17 + i]
