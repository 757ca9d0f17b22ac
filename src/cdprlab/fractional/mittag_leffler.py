"""Mittag-Leffler function ``E_{a,b}(z)`` for real arguments (wraps pymittagleffler).

pymittagleffler (MIT, Garrappa's 2015 algorithm) returns complex values; for real ``z``
and real ``a > 0``, ``b`` the function is real, so the real part is returned.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["mittag_leffler"]


def mittag_leffler(z: Any, a: float, b: float = 1.0) -> Any:
    """``E_{a,b}(z) = sum_k z^k / Gamma(a k + b)`` for real ``z`` (scalar or array).

    Returns a float for scalar ``z`` and a float64 array of the same shape otherwise.
    ``a`` must be positive; ``a``, ``b`` and ``z`` finite.
    """
    from pymittagleffler import mittag_leffler as _ml

    try:
        a_f, b_f = float(a), float(b)
    except (TypeError, ValueError):
        raise ValueError(f"a and b must be real numbers, got a={a!r}, b={b!r}") from None
    if not (a_f > 0.0 and math.isfinite(a_f)):
        raise ValueError(f"a must be positive and finite, got {a!r}")
    if not math.isfinite(b_f):
        raise ValueError(f"b must be finite, got {b!r}")
    arr = np.asarray(z)
    if np.iscomplexobj(arr):
        raise ValueError("z must be real (use pymittagleffler directly for complex z)")
    arr = arr.astype(np.float64)
    if not np.all(np.isfinite(arr)):
        raise ValueError("z contains NaN or infinite values")
    if arr.ndim == 0:
        return float(np.real(_ml(float(arr), a_f, b_f)))
    flat = np.ascontiguousarray(arr.reshape(-1))
    out = np.real(np.asarray(_ml(flat, a_f, b_f))).astype(np.float64)
    return out.reshape(arr.shape)
