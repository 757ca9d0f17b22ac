"""``quintic``: rest-to-rest point-to-point motion with a quintic time scaling (planar)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from cdprlab.config import field
from cdprlab.core.kernels import JIT, JIT_INLINE
from cdprlab.trajectory.base import PathBase, zero


@dataclass(frozen=True)
class Quintic(PathBase):
    """Rest-to-rest point-to-point motion with a quintic time scaling."""

    type: str = "quintic"
    start: tuple[float, float, float] = field((0.0, 0.0, 0.0), doc="start pose (m, m, rad)")
    goal: tuple[float, float, float] = field((0.2, 0.1, 0.0), doc="goal pose (m, m, rad)")
    start_time: float = field(0.5, check="nonnegative", doc="time the motion starts (s)")
    duration: float = field(2.0, check="positive", doc="duration of the motion (s)")

    robots: ClassVar[tuple[str, ...]] = ("planar",)
    continuity: ClassVar[int] = 2  # s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5: the jerk jumps at both ends
    step: ClassVar[str] = f"{__name__}:quintic_step"

    def arrays(self, duration: float, dt: float) -> tuple[np.ndarray, ...]:
        """([start (3), goal (3), start time, duration], an unused 1 x 9 table)."""
        return np.array([*self.start, *self.goal, self.start_time, self.duration], float), np.zeros((1, 9))


@njit(**JIT)
def quintic(params, t, out):
    """X_d, X_d', X_d'' of the quintic motion into out (9)."""
    T = params[7]
    tau = (t - params[6]) / T
    if tau < 0.0:
        tau = 0.0
    if tau > 1.0:
        tau = 1.0
    inside = 1.0 if 0.0 < tau < 1.0 else 0.0
    tau2 = tau * tau
    s = tau2 * tau * (10.0 - 15.0 * tau + 6.0 * tau2)
    ds = tau2 * (30.0 - 60.0 * tau + 30.0 * tau2) / T * inside
    dds = tau * (60.0 - 180.0 * tau + 120.0 * tau2) / (T * T) * inside
    for k in range(3):
        delta = params[3 + k] - params[k]
        out[k] = params[k] + delta * s
        out[3 + k] = delta * ds
        out[6 + k] = delta * dds


@njit(**JIT_INLINE)
def quintic_step(data, t, out):
    """Loop step of :class:`Quintic`."""
    zero(out)
    quintic(data[0], t, out)
