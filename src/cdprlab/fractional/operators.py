"""Online Caputo derivatives: the methods of one registry behind a thin Python wrapper.

The methods, with their order of accuracy, cost per step, memory and limits, are the registry's
(:func:`cdprlab.fractional.methods.method_table`, the table of docs/fractional.md).

``n`` is the number of the current sample (0, 1, 2, ...), ``t_n = n dt``. Every method returns
0 at the first sample (``n = 0``), 0 for constant signals, works on ``y = x - x_0`` (so the
Grunwald-Letnikov and Oustaloup operators, which approximate the Riemann-Liouville
derivative on a raw signal, give Caputo's), and treats the two integer orders the same way:

* ``alpha = 1``: the backward difference ``(x_n - x_{n-1}) / dt`` (0 at ``n = 0``); for L1,
  fast-L1 and GL this is what the general formula reduces to; for Oustaloup the filter is
  replaced by the exact backward difference; L1-2 gives the second-order backward difference from n = 2.
* ``alpha = 0``: the identity ``x_n`` (a branch of the dispatcher; note that the
  limit ``alpha -> 0+`` of Caputo's derivative is ``x_n - x_0``, not ``x_n``).

The methods, their formulas and their options are in their own modules (:mod:`cdprlab.fractional.fast_l1`,
``l1``, ``gl``, ``oustaloup``, ``l1_2``), registered in :data:`cdprlab.fractional.methods.METHODS`.

Kernel interface (for use inside other ``@njit`` code)::

    caputo_step(op.code, op.params, op.state, x, out)   # x, out: float64[channels]
    caputo_reset(op.code, op.params, op.state)

``params`` and ``state`` are laid out as :mod:`cdprlab.fractional.method` describes: plain 1-D
C-contiguous arrays, no allocation per call.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from cdprlab.fractional.method import P_CODE, P_HORIZON, CaputoMethod, MethodArrays
from cdprlab.fractional.methods import METHOD_CODES, METHODS, caputo_run, caputo_step, method_spec

__all__ = [
    "Caputo",
    "caputo",
    "caputo_step",
    "caputo_reset",
    "caputo_run",
    "METHOD_CODES",
    "DEFAULT_L1_CAPACITY",
]

#: initial capacity (steps) of the full-memory methods when ``horizon=None``; the Python wrapper
#: doubles it as needed (the raw kernel cannot grow and raises instead).
DEFAULT_L1_CAPACITY = 1024


@njit(cache=True)
def caputo_reset(code, params, state):
    """Return ``state`` to "no samples seen" (every method's state is all zeros then)."""
    for i in range(state.size):
        state[i] = 0.0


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
    * ``method``: a name of :data:`cdprlab.fractional.methods.METHODS` (``"fast-l1"`` by default) or a
      method object (e.g. ``GLShort(memory=0.5)``), which carries its own options.
    * ``horizon``: maximal number of steps after the first sample.
      fast-l1: the exponentials are built for ``[dt, horizon dt]``; ``None`` means
      ``DEFAULT_HORIZON = 10^8`` steps. Full-memory methods (l1, gl, l1-2): the preallocated history;
      ``None`` means start at 1024 steps and let :meth:`step` double it as needed (only the Python
      wrapper grows; the raw kernel raises). gl-short and oustaloup ignore it (unbounded).
      Stepping past an explicit horizon raises ``ValueError`` naming ``horizon``.
    * ``tol``: fast-l1 kernel tolerance, see :mod:`cdprlab.fractional.fast_l1` for what it bounds.
    * options: the method's own (its dataclass fields): gl-short: ``memory`` (seconds, default 1.0) or
      ``memory_steps`` (int); oustaloup: ``band=(wb, wh)`` in rad/s (default ``(1e-3, min(1e3, 0.2 / dt))``)
      and ``order=N`` (default 5, i.e. 2N+1 = 11 poles and zeros).

    Attributes used by compiled code: ``code`` (int), ``params`` and ``state`` (1-D float64).
    """

    def __init__(
        self,
        alpha: float,
        dt: float,
        channels: int = 1,
        method: str | CaputoMethod = "fast-l1",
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
        options = dict(method_options)
        if isinstance(method, str) and method in METHODS and "tol" in METHODS[method].option_names():
            options["tol"] = tol_f
        self.spec = method_spec(method, options)
        self.method = self.spec.name
        self.code = METHOD_CODES[self.method]
        self.options = dict(method_options)
        self._auto_grow = self.horizon is None and self.spec.growable
        hz = DEFAULT_L1_CAPACITY if self._auto_grow else self.horizon
        self._take(self.spec.build(self.alpha, self.dt, self.channels, hz))
        self._out = np.zeros(self.channels)

    def _take(self, arrays: MethodArrays) -> None:
        self.params = np.ascontiguousarray(arrays.params, dtype=np.float64)
        self.params[P_CODE] = self.code
        self.state = arrays.state
        self.size = arrays.size
        self.effective_horizon = arrays.effective_horizon

    def ensure_capacity(self, steps: int) -> None:
        """Make room for ``steps`` more steps (full-memory methods with ``horizon=None``); else check."""
        needed = int(self.state[0]) + steps - 1  # index of the last sample
        hmax = self.params[P_HORIZON]
        if hmax < 0 or needed <= hmax:
            return
        if self._auto_grow:
            now = MethodArrays(self.params, self.state, self.size, self.effective_horizon)
            self._take(self.spec.grow(now, self.alpha, self.dt, self.channels, needed))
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
