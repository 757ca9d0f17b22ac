"""L1: y = x - x_0 piecewise linear, the exact Caputo derivative of the interpolant (full memory).

    D_n = dt^-alpha / Gamma(2-alpha) (y_n - sum_{k=1}^{n-1} d_k y_{n-k}),   d_k = b_{k-1} - b_k,
    b_k = (k+1)^(1-alpha) - k^(1-alpha),

order 2 - alpha on smooth signals; O(n) work per step and the whole history in memory (``horizon``).
params data: ``d_k`` (k < horizon + 1); state after x_0: the history of y per channel.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from cdprlab.fractional.method import HDR, P_C0, P_SIZE, CaputoMethod, MethodArrays, dot_lanes, rgamma, view


@njit(cache=True)
def dot_backward(d, hist, n):
    """sum_{k=1}^{n-1} d[k] hist[n-k]."""
    return dot_lanes(d, hist, 1, n, n)


@njit(cache=True)
def l1_step(params, state, x, out, nch, n):
    """D^alpha x_n by L1 (n >= 1)."""
    cap = int(params[P_SIZE])  # history length per channel = horizon + 1
    c_loc = params[P_C0]
    d = view(params, HDR, cap)
    hs = 1 + nch
    for c in range(nch):
        hist = view(state, hs + c * cap, cap)
        y = x[c] - state[1 + c]
        hist[n] = y
        out[c] = c_loc * (y - dot_backward(d, hist, n))


def l1_b(alpha: float, k: np.ndarray) -> np.ndarray:
    """b_k = (k+1)^(1-a) - k^(1-a) without cancellation (b_0 = 1)."""
    e = 1.0 - alpha
    out = np.ones_like(k)
    pos = k >= 1
    kp = k[pos]
    out[pos] = kp**e * np.expm1(e * np.log1p(1.0 / kp))
    return out


def l1_weights(alpha: float, start: int, stop: int) -> np.ndarray:
    """d_k = b_{k-1} - b_k for k in [start, stop) (d_0 = 0 is unused)."""
    k = np.arange(start, stop, dtype=np.float64)
    d = l1_b(alpha, np.maximum(k - 1.0, 0.0)) - l1_b(alpha, k)
    return np.where(k == 0, 0.0, d)


@dataclass(frozen=True)
class FullMemory(CaputoMethod):
    """A method that keeps the whole history (its capacity is the horizon; the Python wrapper can grow it)."""

    growable: ClassVar[bool] = True
    per_index: ClassVar[int] = 1  # entries of method data per history index

    def weights(self, alpha: float, dt: float, start: int, stop: int) -> tuple[float, np.ndarray]:
        """(c0, method data for the history indices [start, stop)); prefix-stable in ``stop``."""
        raise NotImplementedError

    def _arrays(self, alpha, dt, channels, hz, old: np.ndarray | None) -> MethodArrays:
        cap = hz + 1
        prev = np.zeros(0) if old is None else old[HDR:]
        c0, body = self.weights(alpha, dt, prev.size // self.per_index, cap)
        head = self.header(alpha, dt, channels, hz, cap, c0, 0.0)
        params = np.concatenate([head, prev, body])  # the old prefix kept bit for bit
        return MethodArrays(params, np.zeros(1 + channels + channels * cap), cap, hz)

    def build(self, alpha: float, dt: float, channels: int, horizon: int | None) -> MethodArrays:
        return self._arrays(alpha, dt, channels, horizon, None)

    def grow(self, arrays: MethodArrays, alpha: float, dt: float, channels: int, steps: int) -> MethodArrays:
        hz = old_hz = int(arrays.effective_horizon or 1)
        while hz < steps:
            hz *= 2
        new = self._arrays(alpha, dt, channels, hz, arrays.params)
        old_cap, cap = old_hz + 1, hz + 1
        new.state[: 1 + channels] = arrays.state[: 1 + channels]
        for c in range(channels):  # the histories have not wrapped (n <= old horizon)
            src = arrays.state[1 + channels + c * old_cap : 1 + channels + (c + 1) * old_cap]
            new.state[1 + channels + c * cap : 1 + channels + c * cap + old_cap] = src
        return new


@dataclass(frozen=True)
class L1(FullMemory):
    """L1 (exact on piecewise-linear signals): the reference fast-l1 approximates."""

    name: ClassVar[str] = "l1"
    step: ClassVar[str] = f"{__name__}:l1_step"
    order_text: ClassVar[str] = "2 - alpha"
    cost: ClassVar[str] = "O(n)"
    storage: ClassVar[str] = "O(horizon)"
    limits: ClassVar[str] = "exact L1 reference; needs a capacity (`horizon`)"

    def accuracy(self, alpha: float) -> float | None:
        return 2.0 - alpha

    def weights(self, alpha: float, dt: float, start: int, stop: int) -> tuple[float, np.ndarray]:
        return dt ** (-alpha) * rgamma(2.0 - alpha), l1_weights(alpha, start, stop)
