"""``lemniscate``: a figure eight (lemniscate of Gerono) after a smooth start from rest (planar)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from cdprlab.config import field
from cdprlab.core.kernels import JIT, JIT_INLINE
from cdprlab.trajectory.base import PathBase, phase, zero


@dataclass(frozen=True)
class Lemniscate(PathBase):
    """Lemniscate of Gerono x = a sin(theta), y = a/2 sin(2 theta), smooth start from rest."""

    type: str = "lemniscate"
    center: tuple[float, float] = field((0.0, 0.0), doc="centre (m)")
    amplitude: float = field(0.2, check="positive", doc="half width a (m)")
    period: float = field(8.0, check="positive", doc="time per figure eight at full speed (s)")
    ramp: float = field(1.0, check="nonnegative", doc="speed ramp-up time from rest (s)")
    phi: float = field(0.0, doc="platform orientation phi_d (rad), constant")

    robots: ClassVar[tuple[str, ...]] = ("planar",)
    continuity: ClassVar[int] = 3  # the quintic speed ramp (base.phase)
    step: ClassVar[str] = f"{__name__}:lemniscate_step"

    def arrays(self, duration: float, dt: float) -> tuple[np.ndarray, ...]:
        """([cx, cy, a, omega, ramp, 0, phi], an unused 1 x 9 table)."""
        p = [*self.center, self.amplitude, 2 * np.pi / self.period, self.ramp, 0.0, self.phi]
        return np.array(p, float), np.zeros((1, 9))


@njit(**JIT)
def lemniscate(params, t, out):
    """X_d, X_d', X_d'' of the lemniscate into out (9)."""
    th, w, a = phase(t, params[3], params[4])
    A = params[2]
    s1 = np.sin(th)
    c1 = np.cos(th)
    s2 = np.sin(2.0 * th)
    c2 = np.cos(2.0 * th)
    out[0] = params[0] + A * s1
    out[1] = params[1] + 0.5 * A * s2
    out[2] = params[6]
    out[3] = A * c1 * w
    out[4] = A * c2 * w
    out[6] = A * (c1 * a - s1 * w * w)
    out[7] = A * (c2 * a - 2.0 * s2 * w * w)


@njit(**JIT_INLINE)
def lemniscate_step(data, t, out):
    """Loop step of :class:`Lemniscate`."""
    zero(out)
    lemniscate(data[0], t, out)
