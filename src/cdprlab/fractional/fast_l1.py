"""fast-L1: the L1 scheme with its history kernel replaced by a sum of exponentials (the default method).

Jiang, Zhang, Zhang & Zhang, CiCP 21 (2017) 650-678. With ``y = x - x_0``, the L1 scheme (y piecewise
linear) integrated by parts on the history ``[0, t_{n-1}]`` is exactly

    D_n = c_loc (x_n - x_{n-1}) + c_prev y_{n-1}
          - alpha / Gamma(1-alpha) int_0^{t_{n-1}} y(s) (t_n - s)^(-1-alpha) ds,

``c_loc = dt^-alpha / Gamma(2-alpha)``, ``c_prev = dt^-alpha / Gamma(1-alpha)``. The kernel on
``[dt, horizon dt]`` is replaced by the sum of exponentials of :mod:`cdprlab.fractional.exponentials`
(relative error ``<= tol``); each exponential's part of the history is
``V <- e^-sigma V + A y_{n-2} + B y_{n-1}`` (the exact integral of the piecewise-linear y against the
exponential over the newest history interval). The state kept is ``W = V - B y_{n-1}``, which obeys
``W <- e^-sigma W + (A + e^-sigma B) y_{n-2}`` (substitute ``V``): one product fewer per node and channel, and
the newest interval's ``sum(B) y_{n-1}`` moves into the constant ``c1 = c_prev - sum(B)``:

    D_n = c_loc (x_n - x_{n-1}) + c1 y_{n-1} - sum_k W_k.

The same numbers as the ``V`` form up to rounding. Since the kernel error is relative and the integrand is
``y``, the difference to L1 is bounded by

    |fast_n - l1_n| <= tol * S_n,   S_n = dt^-alpha / Gamma(1-alpha) * max_{k<n} |x_k - x_0|

(times ``1 - n^-alpha <= 1``), plus rounding. This is the documented tolerance.

params data: ``decay[P], A'[P]`` (``A' = A + decay B``), ``c1`` in the header; state after x_0:
``x_{n-1}[ch], x_{n-2}[ch], W[ch][P]``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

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
)


@intrinsic
def lane_history(typingctx, params, state, p, vs, ys):
    """W <- decay W + a y2 and sum(W) for C channels in one pass over the nodes, in 4-wide vectors.

    ``params`` holds decay, a (each of length ``p``) from ``HDR``; the channels' states are
    ``state[vs + c p : vs + (c + 1) p]``; ``ys`` is the tuple ``(y2_0, ..., y2_{C-1})``. Returns the C sums. Every
    lane does the scalar update's operations in its order (decay W + a y2, no fused multiply-add), and each
    channel's sum runs in four lanes, node k into lane k % 4 in node order, the last p % 4 nodes into lane 0, then
    (l0 + l1) + (l2 + l3): bit for bit the scalar recursion summed by ``cdprlab.fractional.method.sum_lanes``.
    Written as LLVM vector code (update and sum fused in one pass), since numba vectorised neither the fused loop
    nor the lanes (docs/performance-log.md, section fo13). The bounds (``HDR + 2 p <= params.size``,
    ``vs + C p <= state.size``) are not checked, as a kernel's indexing is not.
    """
    if not (isinstance(ys, types.UniTuple) and ys.dtype == types.float64 and ys.count >= 1):
        return None
    if not (isinstance(p, types.Integer) and isinstance(vs, types.Integer)):
        return None
    for arr in (params, state):
        if not (isinstance(arr, types.Array) and arr.ndim == 1 and arr.layout == "C" and arr.dtype == types.float64):
            return None
    ch = ys.count
    signature = types.UniTuple(types.float64, ch)(params, state, p, vs, ys)

    def codegen(context, builder, sig, args):
        intp = context.get_value_type(types.intp)
        i32 = ir.IntType(32)
        vec = ir.VectorType(ir.DoubleType(), 4)
        vptr = vec.as_pointer()
        pa = context.make_array(sig.args[0])(context, builder, args[0])
        sa = context.make_array(sig.args[1])(context, builder, args[1])
        size = context.cast(builder, args[2], sig.args[2], types.intp)
        start = context.cast(builder, args[3], sig.args[3], types.intp)
        yv = cgutils.unpack_tuple(builder, args[4], ch)
        dptr = builder.gep(pa.data, [ir.Constant(intp, HDR)])
        aptr = builder.gep(dptr, [size])
        vptrs = [builder.gep(sa.data, [builder.add(start, builder.mul(size, ir.Constant(intp, c)))]) for c in range(ch)]

        def splat(x):
            out = ir.Constant(vec, ir.Undefined)
            for i in range(4):
                out = builder.insert_element(out, x, ir.Constant(i32, i))
            return out

        y2 = [splat(y) for y in yv]
        accs = [cgutils.alloca_once_value(builder, ir.Constant(vec, [0.0] * 4)) for _ in range(ch)]
        blocks = builder.udiv(size, ir.Constant(intp, 4))
        with cgutils.for_range(builder, blocks, intp=intp) as loop:
            off = builder.mul(loop.index, ir.Constant(intp, 4))
            dk = builder.load(builder.bitcast(builder.gep(dptr, [off]), vptr), align=8)
            ak = builder.load(builder.bitcast(builder.gep(aptr, [off]), vptr), align=8)
            for c in range(ch):
                ptr = builder.bitcast(builder.gep(vptrs[c], [off]), vptr)
                v = builder.fadd(builder.fmul(dk, builder.load(ptr, align=8)), builder.fmul(ak, y2[c]))
                builder.store(v, ptr, align=8)
                builder.store(builder.fadd(builder.load(accs[c]), v), accs[c])
        lane0 = [
            cgutils.alloca_once_value(builder, builder.extract_element(builder.load(a), ir.Constant(i32, 0)))
            for a in accs
        ]
        first = builder.mul(blocks, ir.Constant(intp, 4))
        with cgutils.for_range(builder, size, start=first, intp=intp) as loop:
            k = loop.index
            dk = builder.load(builder.gep(dptr, [k]))
            ak = builder.load(builder.gep(aptr, [k]))
            for c in range(ch):
                ptr = builder.gep(vptrs[c], [k])
                v = builder.fadd(builder.fmul(dk, builder.load(ptr)), builder.fmul(ak, yv[c]))
                builder.store(v, ptr)
                builder.store(builder.fadd(builder.load(lane0[c]), v), lane0[c])
        sums = []
        for c in range(ch):
            acc = builder.load(accs[c])
            l1, l2, l3 = (builder.extract_element(acc, ir.Constant(i32, i)) for i in (1, 2, 3))
            sums.append(builder.fadd(builder.fadd(builder.load(lane0[c]), l1), builder.fadd(l2, l3)))
        return context.make_tuple(builder, sig.return_type, sums)

    return signature, codegen


@njit(cache=True, inline="always")
def _y2(state, c, x0, xpp):
    """y_{n-2} of channel c (y = x - x_0)."""
    return state[xpp + c] - state[x0 + c]


@njit(cache=True, inline="always")
def _emit(state, x, out, j, h, c_loc, c1, x0, xp, xpp):
    """out_j = c_loc (x_n - x_{n-1}) + c1 y_{n-1} - h, then x_{n-1} -> x_{n-2}, x_n -> x_{n-1} (x may be out)."""
    r = c_loc * (x[j] - state[xp + j]) + c1 * (state[xp + j] - state[x0 + j]) - h
    state[xpp + j] = state[xp + j]
    state[xp + j] = x[j]
    out[j] = r


# inline='always' (numba IR inlining into the dispatcher, compiled once per process and shared by every loop): a
# call would reference-count its array arguments at every step.
@njit(cache=True, inline="always")
def fast_l1_step(params, state, x, out, nch, n):
    """D^alpha x_n by fast-L1 (n >= 1; x_{n-1}, x_{n-2} start as x_0, copied there at the first sample).

    The exponentials' states are channels x P lanes (channel-major, contiguous). Channels go through
    :func:`lane_history` six at a time (the spatial controllers' six axes: one pass over the nodes, each node's
    coefficients loaded once for the six), then three, then two or one; every channel's sum is ``sum_lanes``' (four
    lanes in a fixed order), so the result does not depend on the grouping.
    """
    p = int(params[P_SIZE])
    c_loc = params[P_C0]
    c1 = params[P_C1]
    x0 = 1
    xp = 1 + nch
    xpp = 1 + 2 * nch
    vs = 1 + 3 * nch
    c = 0
    while c + 6 <= nch:
        h = lane_history(
            params,
            state,
            p,
            vs + c * p,
            (
                _y2(state, c, x0, xpp),
                _y2(state, c + 1, x0, xpp),
                _y2(state, c + 2, x0, xpp),
                _y2(state, c + 3, x0, xpp),
                _y2(state, c + 4, x0, xpp),
                _y2(state, c + 5, x0, xpp),
            ),
        )
        for i in range(6):
            _emit(state, x, out, c + i, h[i], c_loc, c1, x0, xp, xpp)
        c += 6
    if c + 3 <= nch:
        h3 = lane_history(
            params,
            state,
            p,
            vs + c * p,
            (_y2(state, c, x0, xpp), _y2(state, c + 1, x0, xpp), _y2(state, c + 2, x0, xpp)),
        )
        for i in range(3):
            _emit(state, x, out, c + i, h3[i], c_loc, c1, x0, xp, xpp)
        c += 3
    if c + 2 == nch:
        h2 = lane_history(params, state, p, vs + c * p, (_y2(state, c, x0, xpp), _y2(state, c + 1, x0, xpp)))
        _emit(state, x, out, c, h2[0], c_loc, c1, x0, xp, xpp)
        _emit(state, x, out, c + 1, h2[1], c_loc, c1, x0, xp, xpp)
    elif c + 1 == nch:
        h1 = lane_history(params, state, p, vs + c * p, (_y2(state, c, x0, xpp),))
        _emit(state, x, out, c, h1[0], c_loc, c1, x0, xp, xpp)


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
        # the W form of the history (module docstring): A' = A + decay B, c1 = c_prev - sum(B)
        head = self.header(alpha, dt, channels, hz, p, c_loc, c_prev - math.fsum(bb))
        params = np.concatenate([head, decay, aa + decay * bb])
        return MethodArrays(params, np.zeros(1 + 3 * channels + channels * p), p, hz)
