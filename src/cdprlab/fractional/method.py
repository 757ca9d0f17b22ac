"""What every Caputo method shares: the array layout, the borrowed views, the summation lanes, the base class.

A Caputo method is a frozen dataclass (its options, validated in ``__post_init__``) that

* builds its arrays: ``build(alpha, dt, channels, horizon) -> MethodArrays`` (``params`` and ``state``, 1-D
  float64, laid out as below);
* names its compiled step: ``step = "module:function"``, a numba function
  ``step(params, state, x, out, nch, n)`` that writes ``D^alpha x_n`` for the sample number ``n >= 1`` into
  ``out`` (the first sample, alpha = 0 and the horizon check are common code in the dispatcher);
* carries its metadata: ``accuracy(alpha)`` (the order of accuracy, or None when it has none), and the
  texts ``order_text``, ``cost``, ``storage`` and ``limits`` of the table in docs/fractional.md.

It is registered by one line in :data:`cdprlab.fractional.methods.METHODS`; the dispatcher
``caputo_step(code, params, state, x, out)`` that the controllers call is generated from that registry
(docs/extending.md, "Add a Caputo method").

``params`` layout (float64): ``[code, alpha, dt, channels, identity, horizon (-1 = none), size, c0, c1,
prime, method data...]``; ``state``: ``[n, x_0[channels], method state...]``. ``prime`` is how many
channel blocks of the state after ``n`` the first sample is copied into (fast-l1 keeps x_{n-1} and x_{n-2}
after x_0: 3; the others 1).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

HDR = 10  # header length of params
P_CODE, P_ALPHA, P_DT, P_CH, P_IDENT, P_HORIZON, P_SIZE, P_C0, P_C1, P_PRIME = range(HDR)


class OptionError(ValueError):
    """A method option with a bad value; ``key`` names the option (for the configuration's message)."""

    def __init__(self, key: str, problem: str) -> None:
        super().__init__(f"{key} {problem}")
        self.key = key
        self.problem = problem


@dataclass
class MethodArrays:
    """What a method builds for one operator: its arrays and what the wrapper reports."""

    params: np.ndarray
    state: np.ndarray
    size: int  # length of the method's per-channel data (exponentials, history, sections)
    effective_horizon: int | None  # steps after the first sample the arrays hold (None: unbounded)


@dataclass(frozen=True)
class CaputoMethod:
    """Base of the Caputo methods: the metadata every method states and the helpers they share."""

    name: ClassVar[str]
    step: ClassVar[str]  # "module:function" of the compiled step
    prime: ClassVar[int] = 1
    growable: ClassVar[bool] = False  # a full-memory history the Python wrapper may enlarge (horizon=None)
    order_text: ClassVar[str]
    cost: ClassVar[str]
    storage: ClassVar[str]
    limits: ClassVar[str]

    def accuracy(self, alpha: float) -> float | None:
        """Order of accuracy in dt on smooth signals (None: the method does not converge as dt -> 0)."""
        return None

    @classmethod
    def option_names(cls) -> tuple[str, ...]:
        """The method's options (its dataclass fields)."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_options(cls, **options: Any) -> CaputoMethod:
        """The method from keyword options; an unknown option is an :class:`OptionError`."""
        unknown = sorted(set(options) - set(cls.option_names()))
        if unknown:
            allowed = ", ".join(cls.option_names()) or "none"
            raise OptionError(unknown[0], f"is not an option of method {cls.name!r} (its options: {allowed})")
        return cls(**options)

    def horizon_for(self, n_steps: int) -> int:
        """The horizon a controller builds this method for, for a run of ``n_steps`` steps."""
        return n_steps + 2

    def build(self, alpha: float, dt: float, channels: int, horizon: int | None) -> MethodArrays:
        """The arrays for an operator of order ``alpha`` on ``channels`` channels (see the module docstring)."""
        raise NotImplementedError

    def grow(self, arrays: MethodArrays, alpha: float, dt: float, channels: int, steps: int) -> MethodArrays:
        """Arrays for a horizon of at least ``steps`` that continue ``arrays`` (growable methods only)."""
        raise NotImplementedError(f"method {self.name!r} cannot grow its history")

    def header(self, alpha: float, dt: float, channels: int, horizon: float, size: int, c0: float, c1: float):
        """The common head of ``params``; its code slot is -1 until :class:`cdprlab.fractional.Caputo` writes the
        method's position in the registry (the registry imports the methods, not the other way round)."""
        h = np.zeros(HDR)
        h[P_CODE] = -1.0
        h[P_ALPHA] = alpha
        h[P_DT] = dt
        h[P_CH] = channels
        h[P_IDENT] = 1.0 if alpha == 0.0 else 0.0
        h[P_HORIZON] = horizon
        h[P_SIZE] = size
        h[P_C0] = c0
        h[P_C1] = c1
        h[P_PRIME] = self.prime
        return h


def positive_int(value: Any, key: str) -> int:
    """``value`` as an int >= 1, else an OptionError naming ``key``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise OptionError(key, f"must be an integer >= 1, got {value!r}")
    return int(value)


def positive_float(value: Any, key: str, unit: str = "") -> float:
    """``value`` as a finite float > 0, else an OptionError naming ``key``."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise OptionError(key, f"must be a positive number{unit}, got {value!r}") from None
    if isinstance(value, bool) or not (x > 0.0 and math.isfinite(x)):
        raise OptionError(key, f"must be positive and finite{unit}, got {value!r}")
    return x


def rgamma(x: float) -> float:
    """1 / Gamma(x) for x >= 0 (0 at x = 0, the pole; math.gamma, so no scipy.special import)."""
    return 0.0 if x == 0.0 else 1.0 / math.gamma(x)


# ----------------------------------------------------------------------------- kernels shared by the methods

# The inner loops take views: LLVM vectorises them (separate arrays); indexing the whole
# params / state arrays through offsets does not vectorise (docs/performance-log.md). The views
# are made by `view`, not by slicing: a numba slice increments and decrements the parent's
# reference count, which numba's pruning does not remove here (docs/performance.md).


@intrinsic
def view(typingctx, arr, start, length):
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


# The history sums add in four interleaved lanes (element k goes to lane k % 4, each lane in
# order, then (l0 + l1) + (l2 + l3)), written out, without fastmath: the rounding is then the
# same however LLVM compiles, inlines or vectorises the code (with fastmath="reassoc" a cached
# and a fresh compile differed in the last bit).


@njit(cache=True, inline="always")
def sum_lanes(v):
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


@njit(cache=True, inline="always")
def dot_lanes(g, ring, k, stop, offset):
    """sum over k <= j < stop of g[j] ring[offset - j] (four lanes, see sum_lanes)."""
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
