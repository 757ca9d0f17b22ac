"""Oustaloup: s^alpha approximated on a frequency band by 2N + 1 first-order sections, Tustin-discretised.

Zeros ``wb (wh/wb)^((k + N + (1 - alpha)/2) / (2N + 1))`` and poles ``... (1 + alpha)/2 ...``, k = -N..N, the gain
set so that ``|G(j wu)| = wu^alpha`` at the band's geometric centre ``wu``. It has no order of accuracy: it
approximates ``s^alpha`` only in ``[wb, wh]`` and does not improve as dt -> 0. The filter runs on
y = x - x_0, so it approximates Caputo's derivative; for alpha = 1 it is the exact backward difference.
params data: ``b0[S], b1[S], a1[S]`` (gain in c1); state after x_0: the section memories (S + 1 per channel).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numba import njit

from cdprlab.fractional.method import HDR, P_C1, P_SIZE, CaputoMethod, MethodArrays, OptionError, positive_int


@njit(cache=True)
def oustaloup_step(params, state, x, out, nch, n):
    """The cascade of sections on y = x - x_0 (n >= 1)."""
    ns = int(params[P_SIZE])
    gain = params[P_C1]
    ob0 = HDR
    ob1 = HDR + ns
    oa1 = HDR + 2 * ns
    ps = 1 + nch
    w = ns + 1
    for c in range(nch):
        base = ps + c * w
        v = gain * (x[c] - state[1 + c])
        for k in range(ns):
            nv = params[ob0 + k] * v + params[ob1 + k] * state[base + k] - params[oa1 + k] * state[base + k + 1]
            state[base + k] = v
            v = nv
        state[base + ns] = v
        out[c] = v


def oustaloup_sections(
    alpha: float, dt: float, band: tuple[float, float], order: int
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """Tustin-discretised Oustaloup cascade: gain and (b0, b1, a1) per first-order section."""
    if alpha == 1.0:
        return 1.0, np.array([1.0 / dt]), np.array([-1.0 / dt]), np.array([0.0])
    wb, wh = band
    ks = np.arange(-order, order + 1)
    nsec = 2 * order + 1
    ratio = wh / wb
    zeros = wb * ratio ** ((ks + order + 0.5 * (1.0 - alpha)) / nsec)
    poles = wb * ratio ** ((ks + order + 0.5 * (1.0 + alpha)) / nsec)
    # gain so that |G(j wu)| = wu^alpha at the geometric centre of the band
    wu = math.sqrt(wb * wh)
    mag = np.prod(np.abs((1j * wu + zeros) / (1j * wu + poles)))
    gain = wu**alpha / float(mag)
    c = 2.0 / dt
    den = c + poles
    return gain, (c + zeros) / den, (zeros - c) / den, (poles - c) / den


@dataclass(frozen=True)
class Oustaloup(CaputoMethod):
    """Oustaloup's band-limited filter: ``band = (wb, wh)`` in rad/s (default (1e-3, min(1e3, 0.2/dt))), ``order`` N."""

    band: Any = None
    order: Any = 5

    name: ClassVar[str] = "oustaloup"
    step: ClassVar[str] = f"{__name__}:oustaloup_step"
    order_text: ClassVar[str] = "none (band-limited)"
    cost: ClassVar[str] = "O(2N+1)"
    storage: ClassVar[str] = "O(2N+1)"
    limits: ClassVar[str] = "approximates `s^alpha` only in `[wb, wh]`; does not improve as `dt -> 0`"

    def __post_init__(self) -> None:
        if self.band is not None:
            try:
                wb, wh = (float(self.band[0]), float(self.band[1]))
            except (TypeError, ValueError, IndexError, KeyError):
                raise OptionError("band", f"must be a pair (wb, wh) in rad/s, got {self.band!r}") from None
            if len(self.band) != 2 or not (0.0 < wb < wh and math.isfinite(wh)):
                raise OptionError("band", f"must be a pair with 0 < wb < wh (rad/s), got {self.band!r}")
            object.__setattr__(self, "band", (wb, wh))
        object.__setattr__(self, "order", positive_int(self.order, "order"))

    def bounds(self, dt: float) -> tuple[float, float]:
        """The band (rad/s) for the sample time dt."""
        return self.band if self.band is not None else (1e-3, min(1e3, 0.2 / dt))

    def build(self, alpha: float, dt: float, channels: int, horizon: int | None) -> MethodArrays:
        gain, b0, b1, a1 = oustaloup_sections(alpha, dt, self.bounds(dt), self.order)
        ns = b0.size
        head = self.header(alpha, dt, channels, -1.0, ns, 0.0, gain)
        params = np.concatenate([head, b0, b1, a1])
        return MethodArrays(params, np.zeros(1 + channels + channels * (ns + 1)), ns, None)
