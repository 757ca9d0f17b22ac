"""Grunwald-Letnikov on y = x - x_0: full memory (``gl``) and the short-memory window (``gl-short``).

    D_n = dt^-alpha sum_{k=0}^{K} g_k y_{n-k},   g_0 = 1,  g_k = g_{k-1} (1 - (alpha + 1) / k),

with K = n (``gl``, order 1) or K = min(n, L) (``gl-short``, L = memory / dt: the short-memory principle,
*approximate*: the error grows with t / memory). The history is a ring of L + 1 samples per channel.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numba import njit

from cdprlab.fractional.l1 import FullMemory
from cdprlab.fractional.method import (
    HDR,
    P_C0,
    P_SIZE,
    CaputoMethod,
    MethodArrays,
    OptionError,
    dot_lanes,
    positive_float,
    positive_int,
    view,
)


@njit(cache=True)
def gl_sum(g, ring, idx, kmax, length):
    """sum_{k=0}^{kmax} g_k ring[idx - k mod length]."""
    top = min(idx, kmax)
    return dot_lanes(g, ring, 0, top + 1, idx) + dot_lanes(g, ring, idx + 1, kmax + 1, length + idx)


@njit(cache=True)
def gl_step(params, state, x, out, nch, n):
    """D^alpha x_n by Grunwald-Letnikov over the ring (n >= 1)."""
    length = int(params[P_SIZE])  # ring length = memory + 1
    scale = params[P_C0]
    g = view(params, HDR, length)
    idx = n % length
    kmax = min(n, length - 1)
    rs = 1 + nch
    for c in range(nch):
        ring = view(state, rs + c * length, length)
        ring[idx] = x[c] - state[1 + c]
        out[c] = scale * gl_sum(g, ring, idx, kmax, length)


def gl_weights(alpha: float, length: int) -> np.ndarray:
    """g_k for k < length (the recursion is prefix-stable)."""
    g = np.empty(length)
    g[0] = 1.0
    for k in range(1, length):
        g[k] = g[k - 1] * (1.0 - (alpha + 1.0) / k)
    return g


@dataclass(frozen=True)
class GL(FullMemory):
    """Grunwald-Letnikov with the whole history."""

    name: ClassVar[str] = "gl"
    step: ClassVar[str] = f"{__name__}:gl_step"
    order_text: ClassVar[str] = "1"
    cost: ClassVar[str] = "O(n)"
    storage: ClassVar[str] = "O(horizon)"
    limits: ClassVar[str] = "Grunwald-Letnikov on `x - x0`"

    def accuracy(self, alpha: float) -> float | None:
        return 1.0

    def weights(self, alpha: float, dt: float, start: int, stop: int) -> tuple[float, np.ndarray]:
        return dt ** (-alpha), gl_weights(alpha, stop)[start:]


@dataclass(frozen=True)
class GLShort(CaputoMethod):
    """Grunwald-Letnikov over the last ``memory`` seconds (or ``memory_steps`` samples)."""

    memory: Any = None  # seconds (default 1.0)
    memory_steps: Any = None

    name: ClassVar[str] = "gl-short"
    step: ClassVar[str] = f"{__name__}:gl_step"
    order_text: ClassVar[str] = "1 inside the window"
    cost: ClassVar[str] = "O(L)"
    storage: ClassVar[str] = "O(L)"
    limits: ClassVar[str] = "short-memory principle: **approximate**, error grows with `t/memory`"

    def __post_init__(self) -> None:
        if self.memory is not None and self.memory_steps is not None:
            raise OptionError("memory", "and memory_steps: give either memory (seconds) or memory_steps, not both")
        if self.memory_steps is not None:
            object.__setattr__(self, "memory_steps", positive_int(self.memory_steps, "memory_steps"))
        else:
            memory = 1.0 if self.memory is None else self.memory
            object.__setattr__(self, "memory", positive_float(memory, "memory", " (seconds)"))

    def window(self, dt: float) -> int:
        """The memory L in steps."""
        return self.memory_steps if self.memory_steps is not None else max(1, int(round(self.memory / dt)))

    def build(self, alpha: float, dt: float, channels: int, horizon: int | None) -> MethodArrays:
        length = self.window(dt) + 1
        head = self.header(alpha, dt, channels, -1.0, length, dt ** (-alpha), 0.0)
        params = np.concatenate([head, gl_weights(alpha, length)])
        return MethodArrays(params, np.zeros(1 + channels + channels * length), length, None)
