"""Implicit fast-L1 solver for the Caputo problem ``D^alpha y = f(t, y)``, ``y(0) = y0``.

At every step ``n >= 1`` the fast-L1 approximation of ``D^alpha y(t_n)`` (the same
coefficients and exponential history as ``Caputo(method="fast-l1")``, built for the horizon
``N = t_end / dt``) is affine in the unknown ``y_n``:

    D_n = c_loc (y_n - y_{n-1}) + c_prev (y_{n-1} - y_0) - H_n,

where ``H_n`` (the exponential history) depends on ``y_0 .. y_{n-1}`` only. The nonlinear
system ``c_loc y_n - f(t_n, y_n) = c_loc y_{n-1} - c_prev (y_{n-1} - y_0) + H_n`` is solved by
Newton's method (finite-difference Jacobian unless ``jac`` is given). Cost per step: O(P d)
for the history plus the Newton iterations; memory O(P d).

Accuracy: order ``2 - alpha`` for smooth solutions (e.g. ``y = t^2``); for the typical
non-smooth solutions (``y ~ y0 + c t^alpha`` near 0, e.g. ``E_alpha(-t^alpha)``) the error at a
fixed ``t > 0`` is O(dt) (the L1 scheme's known behaviour on uniform grids). ``alpha = 1`` is
backward Euler.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from cdprlab.fractional.fast_l1 import fast_l1_coefficients

__all__ = ["solve_fode"]


def _fd_jacobian(f: Callable[[float, np.ndarray], Any], t: float, y: np.ndarray, fy: np.ndarray) -> np.ndarray:
    d = y.size
    jac = np.empty((d, d))
    for j in range(d):
        h = 1e-7 * max(1.0, abs(y[j]))
        yp = y.copy()
        yp[j] += h
        jac[:, j] = (np.asarray(f(t, yp), dtype=np.float64).reshape(-1) - fy) / h
    return jac


def solve_fode(
    f: Callable[[float, np.ndarray], Any],
    y0: Any,
    alpha: float,
    t_end: float,
    dt: float,
    *,
    tol: float = 1e-10,
    jac: Callable[[float, np.ndarray], Any] | None = None,
    newton_tol: float = 1e-12,
    max_iter: int = 50,
) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``D^alpha y = f(t, y)`` on ``[0, t_end]`` with step ``dt``; return ``(t, y)``.

    ``y0`` is a scalar or a vector (``y`` then has shape (N+1, d)); ``0 < alpha <= 1``;
    ``N = round(t_end / dt)`` (``t_end`` must be a multiple of ``dt`` up to 1e-9 relative).
    ``tol`` is the fast-L1 kernel tolerance; Newton stops when the update is below
    ``newton_tol * (1 + |y|)`` and raises ``RuntimeError`` after ``max_iter`` iterations.
    ``jac(t, y)`` (optional) is ``df/dy`` as a (d, d) array.
    """
    try:
        a = float(alpha)
    except (TypeError, ValueError):
        raise ValueError(f"alpha must be a number in (0, 1], got {alpha!r}") from None
    if not 0.0 < a <= 1.0:
        raise ValueError(f"alpha must be in (0, 1], got {alpha!r}")
    h = float(dt)
    if not (h > 0.0 and math.isfinite(h)):
        raise ValueError(f"dt must be positive and finite, got {dt!r}")
    te = float(t_end)
    if not (te > 0.0 and math.isfinite(te)):
        raise ValueError(f"t_end must be positive and finite, got {t_end!r}")
    n_steps = int(round(te / h))
    if n_steps < 1 or abs(n_steps * h - te) > 1e-9 * te:
        raise ValueError(f"t_end={t_end!r} must be a positive multiple of dt={dt!r}")
    scalar = np.ndim(y0) == 0
    y_init = np.atleast_1d(np.asarray(y0, dtype=np.float64)).reshape(-1)
    if not np.all(np.isfinite(y_init)):
        raise ValueError("y0 contains NaN or infinite values")
    d = y_init.size

    c_loc, c_prev, decay, ca, cb = fast_l1_coefficients(a, h, n_steps, tol)
    hist = np.zeros((decay.size, d))
    t = np.arange(n_steps + 1) * h
    y = np.empty((n_steps + 1, d))
    y[0] = y_init
    eye = np.eye(d)
    prev2 = np.zeros(d)  # y_{n-2} - y0 (0 for n = 1)
    for n in range(1, n_steps + 1):
        prev = y[n - 1] - y_init
        hist = decay[:, None] * hist + ca[:, None] * prev2 + cb[:, None] * prev
        rhs = c_loc * y[n - 1] - c_prev * prev + hist.sum(axis=0)
        yn = y[n - 1].copy() if n == 1 else 2.0 * y[n - 1] - y[n - 2]
        tn = float(t[n])
        for it in range(max_iter):
            fy = np.asarray(f(tn, yn), dtype=np.float64).reshape(-1)
            if fy.size != d:
                raise ValueError(f"f(t, y) must return {d} values, got {fy.size}")
            res = c_loc * yn - fy - rhs
            jf = (
                np.asarray(jac(tn, yn), dtype=np.float64).reshape(d, d)
                if jac is not None
                else _fd_jacobian(f, tn, yn, fy)
            )
            delta = np.linalg.solve(c_loc * eye - jf, res)
            yn = yn - delta
            if not np.all(np.isfinite(yn)):
                raise RuntimeError(f"Newton diverged at t={tn:g}; try a smaller dt")
            if np.max(np.abs(delta)) <= newton_tol * (1.0 + np.max(np.abs(yn))):
                break
            if it == max_iter - 1:
                raise RuntimeError(f"Newton did not converge in max_iter={max_iter} iterations at t={tn:g}")
        y[n] = yn
        prev2 = prev
    return t, (y[:, 0] if scalar else y)
