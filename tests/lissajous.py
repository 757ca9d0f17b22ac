"""A newcomer's trajectory (docs/extending.md, "Add a trajectory"): a Lissajous figure for planar robots.

x = cx + A sin(a theta + delta), y = cy + B sin(b theta), phi constant, theta(t) with the library's
smooth start from rest (cdprlab.trajectory.base.phase). Registered by one line in the test.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from cdprlab.config import field
from cdprlab.core.kernels import JIT
from cdprlab.trajectory.base import PathBase, phase, zero


@dataclass(frozen=True)
class Lissajous(PathBase):
    """A Lissajous figure x = A sin(a theta + delta), y = B sin(b theta) after a smooth start from rest."""

    type: str = "lissajous"
    center: tuple[float, float] = field((0.0, 0.0), doc="centre (m)")
    amplitude: tuple[float, float] = field((0.15, 0.1), check="positive", doc="A, B (m)")
    ratio: tuple[float, float] = field((3.0, 2.0), check="positive", doc="a, b: turns of x and y per period")
    delta: float = field(0.5 * np.pi, doc="phase of x (rad)")
    period: float = field(12.0, check="positive", doc="time per figure at full speed (s)")
    ramp: float = field(1.0, check="nonnegative", doc="speed ramp-up time from rest (s)")
    phi: float = field(0.0, doc="platform orientation phi_d (rad), constant")

    robots: ClassVar[tuple[str, ...]] = ("planar",)
    continuity: ClassVar[int] = 3
    step: ClassVar[str] = f"{__name__}:lissajous_step"

    def arrays(self, duration, dt):
        p = [*self.center, *self.amplitude, *self.ratio, self.delta, 2 * np.pi / self.period, self.ramp, self.phi]
        return (np.array(p, float),)


@njit(**JIT)
def lissajous_step(data, t, out):
    p = data[0]
    zero(out)
    th, w, acc = phase(t, p[7], p[8])
    for k in range(2):
        arg = p[4 + k] * th + (p[6] if k == 0 else 0.0)
        s, c = np.sin(arg), np.cos(arg)
        a = p[4 + k]
        out[k] = p[k] + p[2 + k] * s
        out[3 + k] = p[2 + k] * a * c * w
        out[6 + k] = p[2 + k] * (a * c * acc - a * a * s * w * w)
    out[2] = p[9]
