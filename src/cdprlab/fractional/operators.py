"""Online Caputo derivatives: one numba kernel, five methods, a thin Python wrapper.

=============  ===========  ================  =================  ===============================
method         order        cost per step     memory             limits
=============  ===========  ================  =================  ===============================
``fast-l1``    2 - alpha    O(P), P ~ 45-80   O(P) per channel   ``|fast - l1| <= tol * S_n``
               (as L1)      (log(M) log 1/tol)                   (below); ``n <= horizon``
                                                                 (default 10^8 steps)
``l1``         2 - alpha    O(n)              O(horizon)         exact L1 reference; needs a
                                                                 capacity (``horizon``)
``gl``         1            O(n)              O(horizon)         Grunwald-Letnikov on x - x0
``gl-short``   1 in memory  O(L)              O(L)               short memory principle:
               window                                            *approximate*, the error grows
                                                                 with t / memory
``oustaloup``  none (band   O(2N+1)           O(2N+1)            approximates s^alpha only in
               limited)                                          ``[wb, wh]``; does not improve
                                                                 as dt -> 0
=============  ===========  ================  =================  ===============================

``n`` is the number of the current sample (0, 1, 2, ...), ``t_n = n dt``. Every method returns
0 at the first sample (``n = 0``), 0 for constant signals, works on ``y = x - x_0`` (so the
Grunwald-Letnikov and Oustaloup operators, which approximate the Riemann-Liouville
derivative on a raw signal, give Caputo's), and treats the two integer orders the same way:

* ``alpha = 1``: the backward difference ``(x_n - x_{n-1}) / dt`` (0 at ``n = 0``); for L1,
  fast-L1 and GL this is what the general formula reduces to; for Oustaloup the filter is
  replaced by the exact backward difference.
* ``alpha = 0``: the identity ``x_n`` (a branch inside :func:`caputo_step`; note that the
  limit ``alpha -> 0+`` of Caputo's derivative is ``x_n - x_0``, not ``x_n``).

**fast-L1** (Jiang, Zhang, Zhang & Zhang, CiCP 21 (2017) 650-678). With ``y = x - x_0``, the
L1 scheme (y piecewise linear) integrated by parts on the history ``[0, t_{n-1}]`` is exactly

    D_n = c_loc (x_n - x_{n-1}) + c_prev y_{n-1}
          - alpha / Gamma(1-alpha) int_0^{t_{n-1}} y(s) (t_n - s)^(-1-alpha) ds,

``c_loc = dt^-alpha / Gamma(2-alpha)``, ``c_prev = dt^-alpha / Gamma(1-alpha)``. The kernel on
``[dt, horizon dt]`` is replaced by the sum of exponentials of
:mod:`cdprlab.fractional.exponentials` (relative error ``<= tol``); each exponential keeps one
state per channel, updated by ``V <- e^-sigma V + A y_{n-2} + B y_{n-1}`` (the exact integral
of the piecewise-linear y against the exponential over the newest history interval). Since
the kernel error is relative and the integrand is ``y``, the difference to L1 is bounded by

    |fast_n - l1_n| <= tol * S_n,   S_n = dt^-alpha / Gamma(1-alpha) * max_{k<n} |x_k - x_0|

(times ``1 - n^-alpha <= 1``), plus rounding. This is the documented tolerance.

Kernel interface (for use inside other ``@njit`` code)::

    caputo_step(op.code, op.params, op.state, x, out)   # x, out: float64[channels]
    caputo_reset(op.code, op.params, op.state)

``params`` layout (float64): ``[code, alpha, dt, channels, identity, horizon (-1 = none),
size, c_loc, c_prev_or_gain, reserved, method data...]``; ``state``: ``[n, x_0[channels],
method state...]``. Both are plain 1-D C-contiguous arrays, no allocation per call.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from cdprlab.fractional.exponentials import DEFAULT_HORIZON, soe_kernel
from cdprlab.jit import NO_RUNTIME

__all__ = [
    "Caputo",
    "caputo",
    "caputo_step",
    "caputo_reset",
    "caputo_run",
    "METHOD_CODES",
    "FAST_L1",
    "L1",
    "GL",
    "GL_SHORT",
    "OUSTALOUP",
    "DEFAULT_L1_CAPACITY",
]

FAST_L1 = 0
L1 = 1
GL = 2
GL_SHORT = 3
OUSTALOUP = 4

#: name -> integer code used by the kernel
METHOD_CODES: dict[str, int] = {
    "fast-l1": FAST_L1,
    "l1": L1,
    "gl": GL,
    "gl-short": GL_SHORT,
    "oustaloup": OUSTALOUP,
}

#: initial capacity (steps) of l1 / gl when ``horizon=None``; the Python wrapper doubles it
#: as needed (the raw kernel cannot grow and raises instead).
DEFAULT_L1_CAPACITY = 1024

HDR = 10  # header length of params
P_CODE, P_ALPHA, P_DT, P_CH, P_IDENT, P_HORIZON, P_SIZE, P_C0, P_C1 = range(9)


# ----------------------------------------------------------------------------- kernels


# The inner loops take views: LLVM vectorises them (separate arrays); indexing the whole
# params / state arrays through offsets measured 2-3x slower (no vectorisation). The views
# are made by `_view`, not by slicing: a numba slice increments and decrements the parent's
# reference count (two atomic operations each), which numba's pruning does not remove here;
# the 6 slices of one fast-l1 step cost ~90 ns of a ~215 ns step (Intel Xeon, 3 channels,
# P = 67), the views nothing (same results, bit for bit). See docs/performance.md.


@intrinsic
def _view(typingctx, arr, start, length):
    """``arr[start : start + length]`` of a 1-D C-contiguous array, without reference counting.

    The view borrows ``arr``'s memory (no meminfo): use it only while ``arr`` is alive, inside
    the kernel that made it, and only with ``0 <= start <= start + length <= arr.size`` (not
    checked, as a kernel's indexing is not).
    """
    if not (isinstance(arr, types.Array) and arr.ndim == 1 and arr.layout == "C"):
        return None
    view_type = types.Array(arr.dtype, 1, "C")

    def codegen(context, builder, signature, args):
        src = context.make_array(signature.args[0])(context, builder, args[0])
        out = context.make_array(view_type)(context, builder)
        first = context.cast(builder, args[1], signature.args[1], types.intp)
        count = context.cast(builder, args[2], signature.args[2], types.intp)
        itemsize = context.get_constant(types.intp, context.get_abi_sizeof(context.get_data_type(arr.dtype)))
        context.populate_array(
            out,
            data=builder.gep(src.data, [first]),
            shape=cgutils.pack_array(builder, [count]),
            strides=cgutils.pack_array(builder, [itemsize]),
            itemsize=itemsize,
            meminfo=None,
        )
        return out._getvalue()

    return view_type(arr, start, length), codegen


# The history sums below add in four interleaved lanes (element k goes to lane k % 4, each
# lane in order, then (l0 + l1) + (l2 + l3)), written out, without fastmath: the rounding is
# then the same however LLVM compiles, inlines or vectorises the code. With
# fastmath="reassoc" it was not: caputo_run and Caputo.step differed in the last bit when one
# of them had been compiled in another process (numba links a cached callee differently from
# a fresh one). The updates of V are a separate elementwise loop, which vectorises as it is.


@njit(cache=True, inline="always")
def _sum_lanes(v):
    """sum(v) in four interleaved lanes (see above)."""
    s0 = s1 = s2 = s3 = 0.0
    m = v.size // 4
    for j in range(m):
        k = 4 * j
        s0 += v[k]
        s1 += v[k + 1]
        s2 += v[k + 2]
        s3 += v[k + 3]
    for k in range(4 * m, v.size):
        s0 += v[k]
    return (s0 + s1) + (s2 + s3)


@njit(cache=True)
def _fast_l1_history(decay, a, b, v, y2, y1):
    """V <- decay V + a y2 + b y1 ; returns sum(V). Contiguous, vectorisable."""
    for k in range(v.size):
        v[k] = decay[k] * v[k] + a[k] * y2 + b[k] * y1
    return _sum_lanes(v)


@njit(cache=True)
def _fast_l1_history3(decay, a, b, v0, v1, v2, y20, y10, y21, y11, y22, y12):
    """:func:`_fast_l1_history` for three channels in one pass (decay[k], a[k], b[k] loaded
    once for the three states v0, v1, v2); returns the three sums, each exactly what
    _fast_l1_history returns for its channel."""
    for k in range(v0.size):
        d = decay[k]
        ak = a[k]
        bk = b[k]
        v0[k] = d * v0[k] + ak * y20 + bk * y10
        v1[k] = d * v1[k] + ak * y21 + bk * y11
        v2[k] = d * v2[k] + ak * y22 + bk * y12
    return _sum_lanes(v0), _sum_lanes(v1), _sum_lanes(v2)


# inline='always' (numba IR inlining into caputo_step): the call kept ~25 ns of reference
# counting on the array arguments per step; its loop stays in _fast_l1_history3 (vectorised).
@njit(cache=True, inline="always")
def _fast_l1_step(params, state, x, out, nch):
    p = int(params[P_SIZE])
    c_loc = params[P_C0]
    c_prev = params[P_C1]
    decay = _view(params, HDR, p)
    a = _view(params, HDR + p, p)
    b = _view(params, HDR + 2 * p, p)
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
        h0, h1, h2 = _fast_l1_history3(
            decay, a, b, _view(state, o, p), _view(state, o + p, p), _view(state, o + 2 * p, p),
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
            h = _fast_l1_history(decay, a, b, _view(state, vs + j * p, p), y2, y1)
        r = c_loc * (x[j] - state[xp + j]) + c_prev * y1 - h
        state[xpp + j] = state[xp + j]
        state[xp + j] = x[j]
        out[j] = r


@njit(cache=True, inline="always")
def _dot_lanes(g, ring, k, stop, offset):
    """sum over k <= j < stop of g[j] ring[offset - j] (four lanes, see _fast_l1_history)."""
    s0 = s1 = s2 = s3 = 0.0
    while k + 4 <= stop:
        s0 += g[k] * ring[offset - k]
        s1 += g[k + 1] * ring[offset - k - 1]
        s2 += g[k + 2] * ring[offset - k - 2]
        s3 += g[k + 3] * ring[offset - k - 3]
        k += 4
    while k < stop:
        s0 += g[k] * ring[offset - k]
        k += 1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True)
def _dot_backward(d, hist, n):
    """sum_{k=1}^{n-1} d[k] hist[n-k]."""
    return _dot_lanes(d, hist, 1, n, n)


@njit(cache=True)
def _l1_step(params, state, x, out, nch, n):
    cap = int(params[P_SIZE])  # history length per channel = horizon + 1
    c_loc = params[P_C0]
    d = _view(params, HDR, cap)
    hs = 1 + nch
    for c in range(nch):
        hist = _view(state, hs + c * cap, cap)
        y = x[c] - state[1 + c]
        hist[n] = y
        out[c] = c_loc * (y - _dot_backward(d, hist, n))


@njit(cache=True)
def _gl_sum(g, ring, idx, kmax, length):
    top = min(idx, kmax)
    return _dot_lanes(g, ring, 0, top + 1, idx) + _dot_lanes(g, ring, idx + 1, kmax + 1, length + idx)


@njit(cache=True)
def _gl_step(params, state, x, out, nch, n):
    length = int(params[P_SIZE])  # ring length = memory + 1
    scale = params[P_C0]
    g = _view(params, HDR, length)
    idx = n % length
    kmax = min(n, length - 1)
    rs = 1 + nch
    for c in range(nch):
        ring = _view(state, rs + c * length, length)
        ring[idx] = x[c] - state[1 + c]
        out[c] = scale * _gl_sum(g, ring, idx, kmax, length)


@njit(cache=True)
def _oustaloup_step(params, state, x, out, nch):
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


# Compiled once and called (not inlined into every generated loop, which cost most of the cold
# compile); without numba's runtime, so the call does no reference counting on its arrays.
@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def caputo_step(code, params, state, x, out):
    """Write D^alpha x_n into ``out`` and advance ``state`` (see the module docstring).

    ``x`` and ``out`` may be the same array for fast-l1 and the identity.
    """
    nch = int(params[P_CH])
    n = state[0]
    hmax = params[P_HORIZON]
    if hmax >= 0.0 and n > hmax:
        raise ValueError("caputo_step: more steps than the operator's horizon")
    if n == 0.0:
        for c in range(nch):
            state[1 + c] = x[c]
        if code == FAST_L1:
            for c in range(nch):
                state[1 + nch + c] = x[c]
                state[1 + 2 * nch + c] = x[c]
        if params[P_IDENT] != 0.0:
            for c in range(nch):
                out[c] = x[c]
        else:
            for c in range(nch):
                out[c] = 0.0
        state[0] = 1.0
        return
    if params[P_IDENT] != 0.0:
        for c in range(nch):
            out[c] = x[c]
    elif code == FAST_L1:
        _fast_l1_step(params, state, x, out, nch)
    elif code == L1:
        _l1_step(params, state, x, out, nch, int(n))
    elif code == GL or code == GL_SHORT:
        _gl_step(params, state, x, out, nch, int(n))
    elif code == OUSTALOUP:
        _oustaloup_step(params, state, x, out, nch)
    else:
        raise ValueError("caputo_step: unknown method code")
    state[0] = n + 1.0


@njit(cache=True)
def caputo_reset(code, params, state):
    """Return ``state`` to "no samples seen" (every method's state is all zeros then)."""
    for i in range(state.size):
        state[i] = 0.0


@njit(cache=True)
def caputo_run(code, params, state, xs, outs):
    """Apply :func:`caputo_step` to every row of ``xs`` (shape (N, channels)) into ``outs``."""
    for i in range(xs.shape[0]):
        caputo_step(code, params, state, xs[i], outs[i])


# ----------------------------------------------------------------------------- builders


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


def _rgamma(x: float) -> float:
    """1 / Gamma(x) for x >= 0 (0 at x = 0, the pole; math.gamma, so no scipy.special import)."""
    return 0.0 if x == 0.0 else 1.0 / math.gamma(x)


@functools.lru_cache(maxsize=64)
def fast_l1_coefficients(
    alpha: float, dt: float, horizon: int, tol: float
) -> tuple[float, float, np.ndarray, np.ndarray, np.ndarray]:
    """(c_loc, c_prev, decay, A, B) of the fast-L1 recursion (weights folded into A, B).

    Memoised (a batch builds the same operators at every run); the arrays are read-only.
    """
    c_loc, c_prev, decay, a, b = _fast_l1_coefficients(float(alpha), float(dt), int(horizon), float(tol))
    for arr in (decay, a, b):
        arr.flags.writeable = False
    return c_loc, c_prev, decay, a, b


def _fast_l1_coefficients(
    alpha: float, dt: float, horizon: int, tol: float
) -> tuple[float, float, np.ndarray, np.ndarray, np.ndarray]:
    scale = dt ** (-alpha)
    c_loc = scale * _rgamma(2.0 - alpha)
    c_prev = scale * _rgamma(1.0 - alpha)
    if alpha <= 0.0 or alpha >= 1.0:
        empty = np.zeros(0)
        return c_loc, c_prev, empty, empty.copy(), empty.copy()
    soe = soe_kernel(float(alpha), int(horizon), float(tol))
    sig = soe.nodes
    w = alpha * c_prev * soe.weights
    a = w * np.exp(-2.0 * sig) * _phi2(sig)  # int_0^1 e^{-s(2-th)} (1-th) dth
    b = w * np.exp(-sig) * _phi2(-sig)  # int_0^1 e^{-s(2-th)} th dth
    return c_loc, c_prev, np.exp(-sig), a, b


def _l1_b(alpha: float, k: np.ndarray) -> np.ndarray:
    """b_k = (k+1)^(1-a) - k^(1-a) without cancellation (b_0 = 1)."""
    e = 1.0 - alpha
    out = np.ones_like(k)
    pos = k >= 1
    kp = k[pos]
    out[pos] = kp**e * np.expm1(e * np.log1p(1.0 / kp))
    return out


def _l1_weights(alpha: float, start: int, stop: int) -> np.ndarray:
    """d_k = b_{k-1} - b_k for k in [start, stop) (d_0 = 0 is unused)."""
    k = np.arange(start, stop, dtype=np.float64)
    d = _l1_b(alpha, np.maximum(k - 1.0, 0.0)) - _l1_b(alpha, k)
    return np.where(k == 0, 0.0, d)


def _gl_weights(alpha: float, length: int) -> np.ndarray:
    g = np.empty(length)
    g[0] = 1.0
    for k in range(1, length):
        g[k] = g[k - 1] * (1.0 - (alpha + 1.0) / k)
    return g


def _oustaloup_sections(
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


# ----------------------------------------------------------------------------- wrapper


def _check_alpha_dt(alpha: Any, dt: Any) -> tuple[float, float]:
    try:
        a = float(alpha)
    except (TypeError, ValueError):
        raise ValueError(f"alpha must be a number in [0, 1], got {alpha!r}") from None
    if not (0.0 <= a <= 1.0):
        raise ValueError(f"alpha must be in [0, 1], got {alpha!r}")
    try:
        h = float(dt)
    except (TypeError, ValueError):
        raise ValueError(f"dt must be a positive number, got {dt!r}") from None
    if not (h > 0.0 and math.isfinite(h)):
        raise ValueError(f"dt must be positive and finite, got {dt!r}")
    return a, h


class Caputo:
    """Online Caputo derivative ``D^alpha`` of a sampled signal with ``channels`` components.

    ``Caputo(alpha, dt, channels=1, method="fast-l1", horizon=None, tol=1e-10, **options)``

    * ``alpha`` in [0, 1]; ``dt`` > 0 the sample time (s); ``channels`` >= 1.
    * ``method``: ``"fast-l1"`` (default), ``"l1"``, ``"gl"``, ``"gl-short"``, ``"oustaloup"``.
    * ``horizon``: maximal number of steps after the first sample.
      fast-l1: the exponentials are built for ``[dt, horizon dt]``; ``None`` means
      ``DEFAULT_HORIZON = 10^8`` steps. l1 / gl: the preallocated history; ``None`` means
      start at 1024 steps and let :meth:`step` double it as needed (only the Python wrapper
      grows; the raw kernel raises). gl-short and oustaloup ignore it (unbounded).
      Stepping past an explicit horizon raises ``ValueError`` naming ``horizon``.
    * ``tol``: fast-l1 kernel tolerance, see the module docstring for what it bounds.
    * options: gl-short: ``memory`` (seconds, default 1.0) or ``memory_steps`` (int);
      oustaloup: ``band=(wb, wh)`` in rad/s (default ``(1e-3, min(1e3, 0.2 / dt))``) and
      ``order=N`` (default 5, i.e. 2N+1 = 11 poles and zeros).

    Attributes used by compiled code: ``code`` (int), ``params`` and ``state`` (1-D float64).
    """

    def __init__(
        self,
        alpha: float,
        dt: float,
        channels: int = 1,
        method: str = "fast-l1",
        horizon: int | None = None,
        tol: float = 1e-10,
        **method_options: Any,
    ) -> None:
        self.alpha, self.dt = _check_alpha_dt(alpha, dt)
        if isinstance(channels, bool) or not isinstance(channels, int | np.integer):
            raise ValueError(f"channels must be an integer >= 1, got {channels!r}")
        if channels < 1:
            raise ValueError(f"channels must be >= 1, got {channels!r}")
        self.channels = int(channels)
        if method not in METHOD_CODES:
            raise ValueError(f"method must be one of {sorted(METHOD_CODES)}, got {method!r}")
        self.method = method
        self.code = METHOD_CODES[method]
        if horizon is not None:
            if isinstance(horizon, bool) or not isinstance(horizon, int | np.integer):
                raise ValueError(f"horizon must be a positive integer or None, got {horizon!r}")
            if horizon < 1:
                raise ValueError(f"horizon must be >= 1 step, got {horizon!r}")
        self.horizon = None if horizon is None else int(horizon)
        try:
            tol_f = float(tol)
        except (TypeError, ValueError):
            raise ValueError(f"tol must be a number in [1e-14, 1), got {tol!r}") from None
        if not 1e-14 <= tol_f < 1.0:
            raise ValueError(f"tol must be in [1e-14, 1), got {tol!r}")
        self.tol = tol_f
        self.options = dict(method_options)
        self._auto_grow = False
        self._build(method_options)
        self._out = np.zeros(self.channels)

    # -- construction -------------------------------------------------------------------

    def _header(self, horizon: float, size: int, c0: float, c1: float) -> np.ndarray:
        h = np.zeros(HDR)
        h[P_CODE] = self.code
        h[P_ALPHA] = self.alpha
        h[P_DT] = self.dt
        h[P_CH] = self.channels
        h[P_IDENT] = 1.0 if self.alpha == 0.0 else 0.0
        h[P_HORIZON] = horizon
        h[P_SIZE] = size
        h[P_C0] = c0
        h[P_C1] = c1
        return h

    def _build(self, opts: dict[str, Any]) -> None:
        a, dt, nch = self.alpha, self.dt, self.channels
        allowed = {"gl-short": {"memory", "memory_steps"}, "oustaloup": {"band", "order"}}
        unknown = set(opts) - allowed.get(self.method, set())
        if unknown:
            raise ValueError(
                f"unknown option(s) {sorted(unknown)} for method {self.method!r}; "
                f"allowed: {sorted(allowed.get(self.method, set()))}"
            )
        self.size = 0
        if self.method == "fast-l1":
            hz = DEFAULT_HORIZON if self.horizon is None else self.horizon
            self.effective_horizon: int | None = hz
            c_loc, c_prev, decay, aa, bb = fast_l1_coefficients(a, dt, hz, self.tol)
            p = decay.size
            self.size = p
            self.params = np.concatenate([self._header(hz, p, c_loc, c_prev), decay, aa, bb])
            self.state = np.zeros(1 + 3 * nch + nch * p)
        elif self.method in ("l1", "gl"):
            self._auto_grow = self.horizon is None
            hz = DEFAULT_L1_CAPACITY if self.horizon is None else self.horizon
            self._make_full_memory(hz)
        elif self.method == "gl-short":
            if "memory" in opts and "memory_steps" in opts:
                raise ValueError("give either memory (seconds) or memory_steps, not both")
            if "memory_steps" in opts:
                ms = opts["memory_steps"]
                if isinstance(ms, bool) or not isinstance(ms, int | np.integer) or ms < 1:
                    raise ValueError(f"memory_steps must be an integer >= 1, got {ms!r}")
                steps = int(ms)
            else:
                mem = opts.get("memory", 1.0)
                try:
                    mem_f = float(mem)
                except (TypeError, ValueError):
                    raise ValueError(f"memory must be a positive number (s), got {mem!r}") from None
                if not (mem_f > 0.0 and math.isfinite(mem_f)):
                    raise ValueError(f"memory must be positive (seconds), got {mem!r}")
                steps = max(1, int(round(mem_f / dt)))
            self.memory_steps = steps
            self.effective_horizon = None
            length = steps + 1
            self.size = length
            g = _gl_weights(a, length)
            self.params = np.concatenate([self._header(-1.0, length, dt ** (-a), 0.0), g])
            self.state = np.zeros(1 + nch + nch * length)
        else:  # oustaloup
            band = opts.get("band", (1e-3, min(1e3, 0.2 / dt)))
            order = opts.get("order", 5)
            try:
                wb, wh = (float(band[0]), float(band[1]))
            except (TypeError, ValueError, IndexError):
                raise ValueError(f"band must be a pair (wb, wh) in rad/s, got {band!r}") from None
            if not (0.0 < wb < wh and math.isfinite(wh)):
                raise ValueError(f"band must satisfy 0 < wb < wh, got {band!r}")
            if isinstance(order, bool) or not isinstance(order, int | np.integer) or order < 1:
                raise ValueError(f"order must be an integer >= 1, got {order!r}")
            self.band = (wb, wh)
            self.order = int(order)
            self.effective_horizon = None
            gain, b0, b1, a1 = _oustaloup_sections(a, dt, (wb, wh), int(order))
            ns = b0.size
            self.size = ns
            self.params = np.concatenate([self._header(-1.0, ns, 0.0, gain), b0, b1, a1])
            self.state = np.zeros(1 + nch + nch * (ns + 1))
        self.params = np.ascontiguousarray(self.params, dtype=np.float64)

    def _full_memory_params(self, hz: int, old: np.ndarray | None) -> np.ndarray:
        a, dt = self.alpha, self.dt
        cap = hz + 1
        if self.method == "l1":
            c0 = dt ** (-a) * _rgamma(2.0 - a)
            if old is None:
                body = _l1_weights(a, 0, cap)
            else:  # keep the old prefix bit for bit
                prev = old[HDR:]
                body = np.concatenate([prev, _l1_weights(a, prev.size, cap)])
        else:
            c0 = dt ** (-a)
            body = _gl_weights(a, cap)  # the recursion is prefix-stable
        return np.concatenate([self._header(hz, cap, c0, 0.0), body])

    def _make_full_memory(self, hz: int) -> None:
        self.effective_horizon = hz
        self.size = hz + 1
        self.params = self._full_memory_params(hz, None)
        self.state = np.zeros(1 + self.channels + self.channels * (hz + 1))

    def _grow(self, needed_steps: int) -> None:
        old_hz = int(self.params[P_HORIZON])
        hz = old_hz
        while hz < needed_steps:
            hz *= 2
        old_cap, cap, nch = old_hz + 1, hz + 1, self.channels
        params = self._full_memory_params(hz, self.params)
        state = np.zeros(1 + nch + nch * cap)
        state[: 1 + nch] = self.state[: 1 + nch]
        for c in range(nch):  # rings have not wrapped (n <= old horizon)
            src = self.state[1 + nch + c * old_cap : 1 + nch + (c + 1) * old_cap]
            state[1 + nch + c * cap : 1 + nch + c * cap + old_cap] = src
        self.params, self.state = params, state
        self.effective_horizon = hz
        self.size = cap

    def ensure_capacity(self, steps: int) -> None:
        """Make room for ``steps`` more steps (l1 / gl with ``horizon=None``); else check."""
        needed = int(self.state[0]) + steps - 1  # index of the last sample
        hmax = self.params[P_HORIZON]
        if hmax < 0 or needed <= hmax:
            return
        if self._auto_grow:
            self._grow(needed)
            return
        raise ValueError(
            f"horizon exceeded: the operator was built for horizon={int(hmax)} steps "
            f"(method {self.method!r}) and sample {needed} was requested; "
            "construct it with a larger horizon"
        )

    # -- stepping -----------------------------------------------------------------------

    def _as_samples(self, x: Any) -> np.ndarray:
        arr = np.ascontiguousarray(x, dtype=np.float64).reshape(-1)
        if arr.size != self.channels:
            raise ValueError(f"x must have channels={self.channels} values, got shape {np.shape(x)}")
        if not np.all(np.isfinite(arr)):
            raise ValueError("x contains NaN or infinite samples")
        return arr

    def step(self, x: Any) -> np.ndarray:
        """Feed one sample (``channels`` values); return D^alpha x at it (a new array)."""
        arr = self._as_samples(x)
        self.ensure_capacity(1)
        out = self._out
        try:
            caputo_step(self.code, self.params, self.state, arr, out)
        except ValueError as exc:  # pragma: no cover - ensure_capacity catches it first
            raise ValueError(f"horizon exceeded ({exc})") from exc
        return out.copy()

    def reset(self) -> None:
        """Forget all samples (the next sample is the first again)."""
        caputo_reset(self.code, self.params, self.state)

    def fresh_state(self) -> np.ndarray:
        """A new zeroed ("no samples seen") state array for independent runs on ``params``."""
        return np.zeros_like(self.state)

    def copy(self, reset: bool = True) -> Caputo:
        """An independent operator (own params and state); reset unless ``reset=False``."""
        new = object.__new__(Caputo)
        new.__dict__.update(self.__dict__)
        new.options = dict(self.options)
        new.params = self.params.copy()
        new.state = self.fresh_state() if reset else self.state.copy()
        new._out = np.zeros(self.channels)
        return new

    @property
    def n_samples(self) -> int:
        """Number of samples seen since construction / the last reset."""
        return int(self.state[0])

    def __repr__(self) -> str:
        return (
            f"Caputo(alpha={self.alpha}, dt={self.dt}, channels={self.channels}, "
            f"method={self.method!r}, horizon={self.horizon}, size={self.size})"
        )


def caputo(samples: Any, alpha: float, dt: float, method: str = "fast-l1", **opts: Any) -> np.ndarray:
    """D^alpha of a whole signal ``samples`` (shape (N,) or (N, channels)), same shape.

    Exactly what :class:`Caputo` (built with the same arguments) returns sample by sample:
    the same kernel runs over the rows. For l1 / gl with ``horizon=None`` the history is
    sized to the signal.
    """
    x = np.asarray(samples, dtype=np.float64)
    if x.ndim not in (1, 2):
        raise ValueError(f"samples must have shape (N,) or (N, channels), got {x.shape}")
    if x.shape[0] == 0:
        raise ValueError("samples must contain at least one sample")
    one_d = x.ndim == 1
    xs = np.ascontiguousarray(x.reshape(x.shape[0], -1))
    if "channels" in opts:
        raise ValueError("channels is taken from samples.shape[1]; do not pass it")
    if not np.all(np.isfinite(xs)):
        raise ValueError("samples contain NaN or infinite values")
    op = Caputo(alpha, dt, channels=xs.shape[1], method=method, **opts)
    op.ensure_capacity(xs.shape[0])
    outs = np.zeros_like(xs)
    caputo_run(op.code, op.params, op.state, xs, outs)
    return outs[:, 0] if one_d else outs
