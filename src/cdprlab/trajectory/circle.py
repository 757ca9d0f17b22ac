"""``circle``: the paper's path, a circle at constant speed after a smooth start from rest (planar)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from cdprlab.config import field
from cdprlab.core.kernels import JIT, JIT_INLINE
from cdprlab.trajectory.base import PathBase, phase, zero


@dataclass(frozen=True)
class Circle(PathBase):
    """A circle at constant speed after a smooth start from rest (the paper's path)."""

    type: str = "circle"
    center: tuple[float, float] = field((0.0, 0.0), doc="centre (m)")
    radius: float = field(0.2, check="positive", doc="radius (m)")
    period: float = field(5.0, check="positive", doc="time per revolution at full speed (s)")
    ramp: float = field(1.0, check="nonnegative", doc="speed ramp-up time from rest (s); 0 = jump")
    start_angle: float = field(0.0, doc="polar angle of the first point (rad)")
    clockwise: bool = field(False, doc="direction of travel")
    phi: float = field(0.0, doc="platform orientation phi_d (rad), constant")

    robots: ClassVar[tuple[str, ...]] = ("planar",)
    continuity: ClassVar[int] = 3  # the quintic speed ramp (base.phase); ramp = 0 starts with a velocity jump
    step: ClassVar[str] = f"{__name__}:circle_step"

    def arrays(self, duration: float, dt: float) -> tuple[np.ndarray, ...]:
        """([cx, cy, R, omega (signed), ramp, start angle, phi], an unused 1 x 9 table)."""
        direction = -1.0 if self.clockwise else 1.0
        p = [*self.center, self.radius, 2 * np.pi / self.period * direction, self.ramp, self.start_angle, self.phi]
        return np.array(p, float), np.zeros((1, 9))


@njit(**JIT)
def circle(params, t, out):
    """X_d, X_d', X_d'' of the circle into out (9)."""
    th, w, a = phase(t, params[3], params[4])
    ang = params[5] + th
    c = np.cos(ang)
    s = np.sin(ang)
    R = params[2]
    out[0] = params[0] + R * c
    out[1] = params[1] + R * s
    out[2] = params[6]
    out[3] = -R * s * w
    out[4] = R * c * w
    out[6] = -R * s * a - R * c * w * w
    out[7] = R * c * a - R * s * w * w


@njit(**JIT_INLINE)
def circle_step(data, t, out):
    """Loop step of :class:`Circle`."""
    zero(out)
    circle(data[0], t, out)
