"""``point``: stay at one pose (planar)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from cdprlab.config import field
from cdprlab.core.kernels import JIT_INLINE
from cdprlab.trajectory.base import PathBase, zero


@dataclass(frozen=True)
class Point(PathBase):
    """Stay at one pose."""

    type: str = "point"
    pose: tuple[float, float, float] = field((0.0, 0.0, 0.0), doc="pose [x, y, phi] (m, m, rad)")

    robots: ClassVar[tuple[str, ...]] = ("planar",)
    continuity: ClassVar[int] = 99  # constant: every derivative is continuous
    step: ClassVar[str] = f"{__name__}:point_step"

    def arrays(self, duration: float, dt: float) -> tuple[np.ndarray, ...]:
        """(pose, an unused 1 x 9 table)."""
        return np.array(self.pose, float), np.zeros((1, 9))


@njit(**JIT_INLINE)
def point_step(data, t, out):
    """Loop step of :class:`Point`: out = [X_d, X_d', X_d''] at t."""
    zero(out)
    params = data[0]
    out[0] = params[0]
    out[1] = params[1]
    out[2] = params[2]
