"""``point-to-point``: rest to rest between two poses, quintic position and slerp orientation (spatial)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
from numba import njit

from cdprlab.config import field
from cdprlab.core.kernels import JIT
from cdprlab.trajectory.base import PathBase, unit_quaternion

Pose7 = tuple[float, float, float, float, float, float, float]


@dataclass(frozen=True)
class PointToPoint(PathBase):
    """Rest-to-rest motion between two poses: quintic position, slerp orientation (same time scaling).

    q(s) = exp(s phi) (x) q_0 with phi = log(q_1 (x) q_0*), so omega = s' phi and omega' = s'' phi
    (a fixed axis).
    """

    type: str = "point-to-point"
    start: Pose7 = field((0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0), doc="start pose (x, y, z, qw, qx, qy, qz)")
    goal: Pose7 = field((0.1, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0), doc="goal pose (x, y, z, qw, qx, qy, qz)")
    start_time: float = field(0.5, check="nonnegative", doc="time the motion starts (s)")
    duration: float = field(2.0, check="positive", doc="duration of the motion (s)")

    robots: ClassVar[tuple[str, ...]] = ("spatial",)
    continuity: ClassVar[int] = 2  # the quintic time scaling: the jerk jumps at both ends
    step: ClassVar[str] = f"{__name__}:point_to_point_step"

    def check(self, source: str, base_dir: Path | None = None) -> PointToPoint:
        """Both orientations must be quaternions."""
        unit_quaternion(self.start[3:], source, "trajectory.start")
        unit_quaternion(self.goal[3:], source, "trajectory.goal")
        return self

    def arrays(self, duration: float, dt: float) -> tuple[np.ndarray, ...]:
        """([p0 (3), p1 (3), q0 (4), phi (3), start time, duration] (15),)."""
        from cdprlab.models.spatial import quaternion_log, quaternion_multiply

        q0 = unit_quaternion(self.start[3:], "", "")
        q1 = unit_quaternion(self.goal[3:], "", "")
        phi = quaternion_log(quaternion_multiply(q1, q0 * np.array([1.0, -1.0, -1.0, -1.0])))
        p = [*self.start[:3], *self.goal[:3], *q0, *phi, self.start_time, self.duration]
        return (np.array(p, float),)


@njit(**JIT)
def point_to_point_step(data, t, out):
    """out = reference row (19) of :class:`PointToPoint` at t: quintic s(t), p = p0 + s dp, q = exp(s phi) q0."""
    p = data[0]
    T = p[14]
    x = (t - p[13]) / T
    if x <= 0.0:
        s, ds, dds = 0.0, 0.0, 0.0
    elif x >= 1.0:
        s, ds, dds = 1.0, 0.0, 0.0
    else:
        x2 = x * x
        s = x2 * x * (10.0 - 15.0 * x + 6.0 * x2)
        ds = 30.0 * x2 * (1.0 - 2.0 * x + x2) / T
        dds = 60.0 * x * (1.0 - 3.0 * x + 2.0 * x2) / (T * T)
    for i in range(3):
        d = p[3 + i] - p[i]
        out[i] = p[i] + s * d
        out[7 + i] = ds * d
        out[13 + i] = dds * d
        out[10 + i] = ds * p[10 + i]
        out[16 + i] = dds * p[10 + i]
    # q = exp(s phi) (x) q0
    vx, vy, vz = s * p[10], s * p[11], s * p[12]
    th = np.sqrt(vx * vx + vy * vy + vz * vz)
    if th < 1e-6:
        cw = 1.0 - th * th / 8.0
        kk = 0.5 - th * th / 48.0
    else:
        cw = np.cos(0.5 * th)
        kk = np.sin(0.5 * th) / th
    aw, ax, ay, az = cw, kk * vx, kk * vy, kk * vz
    bw, bx, by, bz = p[6], p[7], p[8], p[9]
    out[3] = aw * bw - ax * bx - ay * by - az * bz
    out[4] = aw * bx + ax * bw + ay * bz - az * by
    out[5] = aw * by - ax * bz + ay * bw + az * bx
    out[6] = aw * bz + ax * by - ay * bx + az * bw
