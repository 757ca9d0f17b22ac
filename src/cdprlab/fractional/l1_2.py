"""L1-2 (Gao, Sun & Zhang, J. Comput. Phys. 259 (2014) 33-50): y = x - x_0 interpolated linearly on the first
interval and quadratically (through t_{j-2}, t_{j-1}, t_j) on every later one, order 3 - alpha on smooth signals.

The Caputo derivative of that interpolant at t_n, interval by interval (s = t_{j-1} + theta dt, l = n - j):

    D_n = dt^-alpha / Gamma(2-alpha) [ sum_{j=1}^{n} a_{n-j} (y_j - y_{j-1})
                                       + sum_{j=2}^{n} bt_{n-j} (y_j - 2 y_{j-1} + y_{j-2}) ],
    a_l  = (l+1)^(1-alpha) - l^(1-alpha),
    bt_l = (1-alpha) int_0^1 (1/2 - theta) (l + theta)^-alpha dtheta     (bt_0 = alpha / (2 (2-alpha))),

the first sum being L1. As weights on the history: D_n = c (sum_{k=0}^{n-1} w_k y_{n-k} - bt_{n-1} y_1) with
w_0 = 1 + bt_0, w_k = bt_k - 2 bt_{k-1} + bt_{k-2} - d_k (d_k the L1 weights, bt_{-1} = 0); for n = 1 it is L1.
For alpha = 1 it is the second-order backward difference (3 y_n - 4 y_{n-1} + y_{n-2}) / (2 dt) from n = 2 on.
bt_l for l >= 1 is a 16-point Gauss-Legendre sum of a positive integrand (no cancellation). Full memory, like L1.
params data: (w_k, bt_k) interleaved, so that a longer horizon keeps the prefix; state after x_0: the history.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from cdprlab.fractional.l1 import FullMemory, l1_weights
from cdprlab.fractional.method import HDR, P_C0, P_SIZE, rgamma, view


@njit(cache=True)
def l1_2_step(params, state, x, out, nch, n):
    """D^alpha x_n by L1-2 (n >= 1); the history sum in two interleaved lanes."""
    cap = int(params[P_SIZE])
    c_loc = params[P_C0]
    hs = 1 + nch
    tail = params[HDR + 2 * (n - 1) + 1]  # bt_{n-1}
    for c in range(nch):
        hist = view(state, hs + c * cap, cap)
        hist[n] = x[c] - state[1 + c]
        s0 = s1 = 0.0
        k = 0
        while k + 2 <= n:
            s0 += params[HDR + 2 * k] * hist[n - k]
            s1 += params[HDR + 2 * k + 2] * hist[n - k - 1]
            k += 2
        if k < n:
            s0 += params[HDR + 2 * k] * hist[n - k]
        out[c] = c_loc * ((s0 + s1) - tail * hist[1])


_THETA, _WEIGHT = np.polynomial.legendre.leggauss(16)
_THETA = 0.5 * (_THETA + 1.0)  # nodes and weights on [0, 1]
_WEIGHT = 0.5 * _WEIGHT


def l1_2_bt(alpha: float, l: np.ndarray) -> np.ndarray:
    """bt_l (see the module docstring) for integer l >= 0."""
    l = np.asarray(l, dtype=np.float64)
    out = np.full(l.shape, alpha / (2.0 * (2.0 - alpha)))
    pos = l >= 1.0
    mid = l[pos, None] + 0.5
    # (l + theta)^-alpha - (l + 1/2)^-alpha, computed relative to the midpoint value (accurate for large l)
    diff = mid**-alpha * np.expm1(-alpha * np.log1p((_THETA[None, :] - 0.5) / mid))
    out[pos] = (1.0 - alpha) * ((0.5 - _THETA[None, :]) * diff) @ _WEIGHT
    return out


@dataclass(frozen=True)
class L12(FullMemory):
    """L1-2: quadratic interpolation of the history, one order above L1 (full memory)."""

    name: ClassVar[str] = "l1-2"
    per_index: ClassVar[int] = 2
    step: ClassVar[str] = f"{__name__}:l1_2_step"
    order_text: ClassVar[str] = "3 - alpha"
    cost: ClassVar[str] = "O(n)"
    storage: ClassVar[str] = "O(horizon)"
    limits: ClassVar[str] = "full memory like `l1`; for alpha = 1 the second-order backward difference"

    def accuracy(self, alpha: float) -> float | None:
        return 3.0 - alpha

    def weights(self, alpha: float, dt: float, start: int, stop: int) -> tuple[float, np.ndarray]:
        k = np.arange(start, stop)
        bt = l1_2_bt(alpha, np.arange(stop))
        prev1 = np.where(k >= 1, bt[np.maximum(k - 1, 0)], 0.0)
        prev2 = np.where(k >= 2, bt[np.maximum(k - 2, 0)], 0.0)
        w = bt[k] - 2.0 * prev1 + prev2 - l1_weights(alpha, start, stop)
        w = np.where(k == 0, 1.0 + bt[0], w)
        body = np.empty(2 * k.size)
        body[0::2] = w
        body[1::2] = bt[k]
        return dt ** (-alpha) * rgamma(2.0 - alpha), body
