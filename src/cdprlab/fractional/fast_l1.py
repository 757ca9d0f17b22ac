"""fast-L1: the L1 scheme with its history kernel replaced by a sum of exponentials (the default method).

Jiang, Zhang, Zhang & Zhang, CiCP 21 (2017) 650-678. With ``y = x - x_0``, the L1 scheme (y piecewise
linear) integrated by parts on the history ``[0, t_{n-1}]`` is exactly

    D_n = c_loc (x_n - x_{n-1}) + c_prev y_{n-1}
          - alpha / Gamma(1-alpha) int_0^{t_{n-1}} y(s) (t_n - s)^(-1-alpha) ds,

``c_loc = dt^-alpha / Gamma(2-alpha)``, ``c_prev = dt^-alpha / Gamma(1-alpha)``. The kernel on
``[dt, horizon dt]`` is replaced by the sum of exponentials of :mod:`cdprlab.fractional.exponentials`
(relative error ``<= tol``); each exponential keeps one state per channel, updated by
``V <- e^-sigma V + A y_{n-2} + B y_{n-1}`` (the exact integral of the piecewise-linear y against the
exponential over the newest history interval). Since the kernel error is relative and the integrand is
``y``, the difference to L1 is bounded by

    |fast_n - l1_n| <= tol * S_n,   S_n = dt^-alpha / Gamma(1-alpha) * max_{k<n} |x_k - x_0|

(times ``1 - n^-alpha <= 1``), plus rounding. This is the documented tolerance.

params data: ``decay[P], A[P], B[P]``; state after x_0: ``x_{n-1}[ch], x_{n-2}[ch], V[ch][P]``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from cdprlab.fractional.exponentials import DEFAULT_HORIZON, soe_kernel
from cdprlab.fractional.method import (
    HDR,
    P_C0,
    P_C1,
    P_SIZE,
    CaputoMethod,
    MethodArrays,
    OptionError,
    rgamma,
    sum_lanes,
    view,
)


@njit(cache=True)
def history(decay, a, b, v, y2, y1):
    """V <- decay V + a y2 + b y1 ; returns sum(V). Contiguous, vectorisable."""
    for k in range(v.size):
        v[k] = decay[k] * v[k] + a[k] * y2 + b[k] * y1
    return sum_lanes(v)


@njit(cache=True)
def history3(decay, a, b, v0, v1, v2, y20, y10, y21, y11, y22, y12):
    """:func:`history` for three channels in one pass (decay[k], a[k], b[k] loaded once for the three
    states v0, v1, v2); returns the three sums, each exactly what history returns for its channel."""
    for k in range(v0.size):
        d = decay[k]
        ak = a[k]
        bk = b[k]
        v0[k] = d * v0[k] + ak * y20 + bk * y10
        v1[k] = d * v1[k] + ak * y21 + bk * y11
        v2[k] = d * v2[k] + ak * y22 + bk * y12
    return sum_lanes(v0), sum_lanes(v1), sum_lanes(v2)


# inline='always' (numba IR inlining into the dispatcher): the call kept ~25 ns of reference
# counting on the array arguments per step; its loop stays in history3 (vectorised).
@njit(cache=True, inline="always")
def fast_l1_step(params, state, x, out, nch, n):
    """D^alpha x_n by fast-L1 (n >= 1; x_{n-1}, x_{n-2} start as x_0, copied there at the first sample)."""
    p = int(params[P_SIZE])
    c_loc = params[P_C0]
    c_prev = params[P_C1]
    decay = view(params, HDR, p)
    a = view(params, HDR + p, p)
    b = view(params, HDR + 2 * p, p)
    x0 = 1
    xp = 1 + nch
    xpp = 1 + 2 * nch
    vs = 1 + 3 * nch
    c = 0
    while c + 3 <= nch:  # channels three at a time (the controllers' 3 axes): one pass over P
        y10 = state[xp + c] - state[x0 + c]
        y11 = state[xp + c + 1] - state[x0 + c + 1]
        y12 = state[xp + c + 2] - state[x0 + c + 2]
        y20 = state[xpp + c] - state[x0 + c]
        y21 = state[xpp + c + 1] - state[x0 + c + 1]
        y22 = state[xpp + c + 2] - state[x0 + c + 2]
        o = vs + c * p
        h0, h1, h2 = history3(
            decay, a, b, view(state, o, p), view(state, o + p, p), view(state, o + 2 * p, p),
            y20, y10, y21, y11, y22, y12,
        )  # fmt: skip
        r0 = c_loc * (x[c] - state[xp + c]) + c_prev * y10 - h0
        r1 = c_loc * (x[c + 1] - state[xp + c + 1]) + c_prev * y11 - h1
        r2 = c_loc * (x[c + 2] - state[xp + c + 2]) + c_prev * y12 - h2
        for j in range(c, c + 3):
            state[xpp + j] = state[xp + j]
            state[xp + j] = x[j]
        out[c] = r0
        out[c + 1] = r1
        out[c + 2] = r2
        c += 3
    for j in range(c, nch):
        y1 = state[xp + j] - state[x0 + j]
        y2 = state[xpp + j] - state[x0 + j]
        h = 0.0
        if p > 0:
            h = history(decay, a, b, view(state, vs + j * p, p), y2, y1)
        r = c_loc * (x[j] - state[xp + j]) + c_prev * y1 - h
        state[xpp + j] = state[xp + j]
        state[xp + j] = x[j]
        out[j] = r


def _phi2(z: np.ndarray) -> np.ndarray:
    """(e^z - 1 - z) / z^2, accurate for all real z (series for |z| < 0.1)."""
    z = np.asarray(z, dtype=np.float64)
    out = np.empty_like(z)
    small = np.abs(z) < 0.1
    zs = z[small]
    acc = np.zeros_like(zs)
    term = np.full_like(zs, 0.5)
    for k in range(2, 22):
        acc += term
        term = term * zs / (k + 1)
    out[small] = acc
    zl = z[~small]
    out[~small] = (np.expm1(zl) - zl) / zl**2
    return out


@functools.lru_cache(maxsize=64)
def fast_l1_coefficients(
    alpha: float, dt: float, horizon: int, tol: float
) -> tuple[float, float, np.ndarray, np.ndarray, np.ndarray]:
    """(c_loc, c_prev, decay, A, B) of the fast-L1 recursion (weights folded into A, B).

    Memoised (a batch builds the same operators at every run); the arrays are read-only.
    """
    c_loc, c_prev, decay, a, b = _coefficients(float(alpha), float(dt), int(horizon), float(tol))
    for arr in (decay, a, b):
        arr.flags.writeable = False
    return c_loc, c_prev, decay, a, b


def _coefficients(alpha: float, dt: float, horizon: int, tol: float):
    scale = dt ** (-alpha)
    c_loc = scale * rgamma(2.0 - alpha)
    c_prev = scale * rgamma(1.0 - alpha)
    if alpha <= 0.0 or alpha >= 1.0:
        empty = np.zeros(0)
        return c_loc, c_prev, empty, empty.copy(), empty.copy()
    soe = soe_kernel(float(alpha), int(horizon), float(tol))
    sig = soe.nodes
    w = alpha * c_prev * soe.weights
    a = w * np.exp(-2.0 * sig) * _phi2(sig)  # int_0^1 e^{-s(2-th)} (1-th) dth
    b = w * np.exp(-sig) * _phi2(-sig)  # int_0^1 e^{-s(2-th)} th dth
    return c_loc, c_prev, np.exp(-sig), a, b


@dataclass(frozen=True)
class FastL1(CaputoMethod):
    """fast-L1 (default): L1's accuracy at a constant cost per step; ``tol`` bounds ``|fast - l1|``."""

    tol: float = 1e-10

    name: ClassVar[str] = "fast-l1"
    step: ClassVar[str] = f"{__name__}:fast_l1_step"
    prime: ClassVar[int] = 3  # x_0, x_{n-1}, x_{n-2} all start as the first sample
    order_text: ClassVar[str] = "2 - alpha (as L1)"
    cost: ClassVar[str] = "O(P), P = 45-80"
    storage: ClassVar[str] = "O(P)"
    limits: ClassVar[str] = "`|fast - l1| <= tol S_n` (below); at most `horizon` steps (default 10^8)"

    def __post_init__(self) -> None:
        try:
            tol = float(self.tol)
        except (TypeError, ValueError):
            raise OptionError("tol", f"must be a number in [1e-14, 1), got {self.tol!r}") from None
        if isinstance(self.tol, bool) or not 1e-14 <= tol < 1.0:
            raise OptionError("tol", f"must be in [1e-14, 1), got {self.tol!r}")
        object.__setattr__(self, "tol", tol)

    def accuracy(self, alpha: float) -> float | None:
        return 2.0 - alpha

    def horizon_for(self, n_steps: int) -> int:
        # Exponentials for a fixed horizon (10^8 steps, 28 h at 1 kHz), not the run's own:
        # the cost per step is the same for a 10 s and a 600 s run, and runs share one build.
        return max(DEFAULT_HORIZON, n_steps + 2)

    def build(self, alpha: float, dt: float, channels: int, horizon: int | None) -> MethodArrays:
        hz = DEFAULT_HORIZON if horizon is None else horizon
        c_loc, c_prev, decay, aa, bb = fast_l1_coefficients(alpha, dt, hz, self.tol)
        p = decay.size
        head = self.header(alpha, dt, channels, hz, p, c_loc, c_prev)
        params = np.concatenate([head, decay, aa, bb])
        return MethodArrays(params, np.zeros(1 + 3 * channels + channels * p), p, hz)
