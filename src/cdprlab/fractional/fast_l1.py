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


@njit(cache=True, inline="always")
def _update3(decay, a, b, v0, v1, v2, y20, y10, y21, y11, y22, y12):
    """V <- decay V + a y2 + b y1 for three channels in one vectorised pass (decay[k], a[k], b[k] loaded once)."""
    for k in range(v0.size):
        d = decay[k]
        ak = a[k]
        bk = b[k]
        v0[k] = d * v0[k] + ak * y20 + bk * y10
        v1[k] = d * v1[k] + ak * y21 + bk * y11
        v2[k] = d * v2[k] + ak * y22 + bk * y12


@njit(cache=True, inline="always")
def _sums3(v0, v1, v2):
    """sum_lanes of three channels in one pass: the same four lanes per channel, in the same order (so each sum is
    bit for bit sum_lanes'), but twelve independent chains, which the processor overlaps (one chain of four waits on
    the adder's latency)."""
    p0 = p1 = p2 = p3 = 0.0
    q0 = q1 = q2 = q3 = 0.0
    r0 = r1 = r2 = r3 = 0.0
    m = v0.size // 4
    for j in range(m):
        k = 4 * j
        p0 += v0[k]
        q0 += v1[k]
        r0 += v2[k]
        p1 += v0[k + 1]
        q1 += v1[k + 1]
        r1 += v2[k + 1]
        p2 += v0[k + 2]
        q2 += v1[k + 2]
        r2 += v2[k + 2]
        p3 += v0[k + 3]
        q3 += v1[k + 3]
        r3 += v2[k + 3]
    for k in range(4 * m, v0.size):
        p0 += v0[k]
        q0 += v1[k]
        r0 += v2[k]
    return (p0 + p1) + (p2 + p3), (q0 + q1) + (q2 + q3), (r0 + r1) + (r2 + r3)


@njit(cache=True, inline="always")
def history3(decay, a, b, v0, v1, v2, y20, y10, y21, y11, y22, y12):
    """:func:`history` for three channels: one update pass and one summation pass for the three states
    v0, v1, v2; returns the three sums, each bit for bit what history returns for its channel."""
    _update3(decay, a, b, v0, v1, v2, y20, y10, y21, y11, y22, y12)
    return _sums3(v0, v1, v2)


@njit(cache=True, inline="always")
def history2(decay, a, b, v0, v1, y20, y10, y21, y11):
    """:func:`history3` for two channels (the last group when the channel count is not a multiple of 3)."""
    for k in range(v0.size):
        d = decay[k]
        ak = a[k]
        bk = b[k]
        v0[k] = d * v0[k] + ak * y20 + bk * y10
        v1[k] = d * v1[k] + ak * y21 + bk * y11
    p0 = p1 = p2 = p3 = 0.0
    q0 = q1 = q2 = q3 = 0.0
    m = v0.size // 4
    for j in range(m):
        k = 4 * j
        p0 += v0[k]
        q0 += v1[k]
        p1 += v0[k + 1]
        q1 += v1[k + 1]
        p2 += v0[k + 2]
        q2 += v1[k + 2]
        p3 += v0[k + 3]
        q3 += v1[k + 3]
    for k in range(4 * m, v0.size):
        p0 += v0[k]
        q0 += v1[k]
    return (p0 + p1) + (p2 + p3), (q0 + q1) + (q2 + q3)


@njit(cache=True, inline="always")
def _update6(decay, a, b, v0, v1, v2, v3, v4, v5, state, c, x0, xp, xpp):
    """V <- decay V + a y2 + b y1 for the six channels c..c+5 in one pass over the nodes (each node's coefficients
    loaded once for the six; two passes of three measured ~10 % slower on 6 channels)."""
    y20 = state[xpp + c] - state[x0 + c]
    y10 = state[xp + c] - state[x0 + c]
    y21 = state[xpp + c + 1] - state[x0 + c + 1]
    y11 = state[xp + c + 1] - state[x0 + c + 1]
    y22 = state[xpp + c + 2] - state[x0 + c + 2]
    y12 = state[xp + c + 2] - state[x0 + c + 2]
    y23 = state[xpp + c + 3] - state[x0 + c + 3]
    y13 = state[xp + c + 3] - state[x0 + c + 3]
    y24 = state[xpp + c + 4] - state[x0 + c + 4]
    y14 = state[xp + c + 4] - state[x0 + c + 4]
    y25 = state[xpp + c + 5] - state[x0 + c + 5]
    y15 = state[xp + c + 5] - state[x0 + c + 5]
    for k in range(v0.size):
        d = decay[k]
        ak = a[k]
        bk = b[k]
        v0[k] = d * v0[k] + ak * y20 + bk * y10
        v1[k] = d * v1[k] + ak * y21 + bk * y11
        v2[k] = d * v2[k] + ak * y22 + bk * y12
        v3[k] = d * v3[k] + ak * y23 + bk * y13
        v4[k] = d * v4[k] + ak * y24 + bk * y14
        v5[k] = d * v5[k] + ak * y25 + bk * y15


@njit(cache=True, inline="always")
def _result(state, x, j, h, c_loc, c_prev, x0, xp):
    """D^alpha x_n of channel j: c_loc (x_n - x_{n-1}) + c_prev y_{n-1} - h."""
    return c_loc * (x[j] - state[xp + j]) + c_prev * (state[xp + j] - state[x0 + j]) - h


# inline='always' (numba IR inlining into the dispatcher, compiled once per process and shared by every loop): a
# call kept ~25 ns of reference counting on the array arguments per step; the history passes inlined measured
# ~5 % faster than called on 6 channels.
@njit(cache=True, inline="always")
def fast_l1_step(params, state, x, out, nch, n):
    """D^alpha x_n by fast-L1 (n >= 1; x_{n-1}, x_{n-2} start as x_0, copied there at the first sample).

    The exponentials' states are channels x P lanes (channel-major, contiguous). Six channels are updated in one
    pass over the nodes (each node's coefficients loaded once for the six), other counts three, two or one per pass;
    every channel's sum is sum_lanes' (four lanes in a fixed order), so the result does not depend on the grouping.
    Each group's results are computed, then x_{n-1} -> x_{n-2}, x_n -> x_{n-1}, then out is written (x and out
    may be the same array).
    """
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
    if nch == 6:  # the spatial controllers' six axes: one pass (constant offsets measured faster than a loop of 6s)
        v0 = view(state, vs, p)
        v1 = view(state, vs + p, p)
        v2 = view(state, vs + 2 * p, p)
        v3 = view(state, vs + 3 * p, p)
        v4 = view(state, vs + 4 * p, p)
        v5 = view(state, vs + 5 * p, p)
        _update6(decay, a, b, v0, v1, v2, v3, v4, v5, state, 0, x0, xp, xpp)
        h0, h1, h2 = _sums3(v0, v1, v2)
        h3, h4, h5 = _sums3(v3, v4, v5)
        r0 = _result(state, x, 0, h0, c_loc, c_prev, x0, xp)
        r1 = _result(state, x, 1, h1, c_loc, c_prev, x0, xp)
        r2 = _result(state, x, 2, h2, c_loc, c_prev, x0, xp)
        r3 = _result(state, x, 3, h3, c_loc, c_prev, x0, xp)
        r4 = _result(state, x, 4, h4, c_loc, c_prev, x0, xp)
        r5 = _result(state, x, 5, h5, c_loc, c_prev, x0, xp)
        for j in range(6):
            state[xpp + j] = state[xp + j]
            state[xp + j] = x[j]
        out[0] = r0
        out[1] = r1
        out[2] = r2
        out[3] = r3
        out[4] = r4
        out[5] = r5
        c = 6
    while c + 3 <= nch:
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
    if c + 2 == nch:
        y10 = state[xp + c] - state[x0 + c]
        y11 = state[xp + c + 1] - state[x0 + c + 1]
        y20 = state[xpp + c] - state[x0 + c]
        y21 = state[xpp + c + 1] - state[x0 + c + 1]
        o = vs + c * p
        h0, h1 = history2(decay, a, b, view(state, o, p), view(state, o + p, p), y20, y10, y21, y11)
        r0 = c_loc * (x[c] - state[xp + c]) + c_prev * y10 - h0
        r1 = c_loc * (x[c + 1] - state[xp + c + 1]) + c_prev * y11 - h1
        for j in range(c, c + 2):
            state[xpp + j] = state[xp + j]
            state[xp + j] = x[j]
        out[c] = r0
        out[c + 1] = r1
    elif c + 1 == nch:
        y1 = state[xp + c] - state[x0 + c]
        y2 = state[xpp + c] - state[x0 + c]
        h = 0.0
        if p > 0:
            h = history(decay, a, b, view(state, vs + c * p, p), y2, y1)
        r = c_loc * (x[c] - state[xp + c]) + c_prev * y1 - h
        state[xpp + c] = state[xp + c]
        state[xp + c] = x[c]
        out[c] = r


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
