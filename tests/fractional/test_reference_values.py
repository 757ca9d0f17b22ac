"""D^alpha of signals with known Caputo derivatives (values from mpmath, written here)."""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest

from cdprlab.fractional import caputo, mittag_leffler

ALPHAS = [0.2, 0.5, 0.8]
ALL_METHODS = ["fast-l1", "l1", "gl", "gl-short", "oustaloup"]


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("k", [1, 2, 3])
@pytest.mark.parametrize("method", ["l1", "fast-l1"])
def test_powers(alpha, k, method):
    dt, n = 1e-3, 2001
    t = np.arange(n) * dt
    got = caputo(t**k, alpha, dt, method=method)
    exact = math.gamma(k + 1) / math.gamma(k + 1 - alpha) * t ** (k - alpha)
    err = np.max(np.abs(got - exact))
    if k == 1:  # L1 interpolates linearly: exact up to rounding (and the SOE tolerance)
        assert err <= 1e-9
    else:
        # L1 truncation error ~ max|f"| dt^(2-alpha); f" = k (k-1) t^(k-2), t <= 2
        assert err <= 0.5 * k * (k - 1) * 2.0 ** (k - 2) * dt ** (2 - alpha), err


@pytest.mark.parametrize("method", ALL_METHODS)
@pytest.mark.parametrize("alpha", [0.3, 0.7])
def test_constant_has_zero_derivative(method, alpha):
    x = np.full((500, 2), [3.7, -1e3])
    got = caputo(x, alpha, 1e-2, method=method)
    assert np.all(got == 0.0)


def _ml_column(zs, a, b, mlref):
    return np.array([mlref(float(z), a, b) for z in zs])


@pytest.mark.parametrize("alpha", ALPHAS)
def test_sin_cos_exp_against_mpmath_mittag_leffler(alpha, mlref):
    dt, n = 1e-3, 5001  # t in [0, 5]
    t = np.arange(n) * dt
    idx = np.arange(0, n, 125)
    ts = t[idx]
    ref_sin = ts ** (1 - alpha) * _ml_column(-(ts**2), 2.0, 2.0 - alpha, mlref)
    ref_cos = -(ts ** (2 - alpha)) * _ml_column(-(ts**2), 2.0, 3.0 - alpha, mlref)
    ref_exp = ts ** (1 - alpha) * _ml_column(ts, 1.0, 2.0 - alpha, mlref)
    bound = dt ** (2 - alpha)
    for method in ("fast-l1", "l1"):
        got = caputo(np.column_stack([np.sin(t), np.cos(t), np.exp(t)]), alpha, dt, method=method)
        assert np.max(np.abs(got[idx, 0] - ref_sin)) <= bound
        assert np.max(np.abs(got[idx, 1] - ref_cos)) <= bound
        assert np.max(np.abs(got[idx, 2] - ref_exp) / np.exp(ts)) <= bound


@pytest.mark.parametrize("alpha", [0.2, 0.5, 0.8])
def test_direct_mpmath_quadrature_of_caputo_integral(alpha, quadref, mlref):
    """f = exp(-t) cos 2t (no closed-form derivative) and sin (cross-check of the references)."""
    dt, n = 5e-4, 4001  # t in [0, 2]
    t = np.arange(n) * dt
    x = np.exp(-t) * np.cos(2 * t)
    got = caputo(x, alpha, dt)
    for ti in (0.25, 1.0, 2.0):
        i = int(round(ti / dt))
        ref = quadref(lambda u: -mp.exp(-u) * (mp.cos(2 * u) + 2 * mp.sin(2 * u)), ti, alpha)
        assert abs(got[i] - ref) <= 2 * dt ** (2 - alpha), (ti, got[i], ref)
    # the quadrature and the Mittag-Leffler series agree on sin to 1e-13
    for ti in (0.5, 3.0):
        q = quadref(mp.cos, ti, alpha)
        s = ti ** (1 - alpha) * mlref(-(ti**2), 2.0, 2.0 - alpha)
        assert abs(q - s) <= 1e-13


@pytest.mark.parametrize("alpha", ALPHAS)
def test_mittag_leffler_eigenfunction(alpha):
    """D^alpha E_alpha(-lam t^alpha) = -lam E_alpha(-lam t^alpha) (non-smooth at t = 0)."""
    lam, dt, n = 2.0, 1e-3, 3001
    t = np.arange(n) * dt
    e = mittag_leffler(-lam * t**alpha, alpha)
    got = caputo(e, alpha, dt)
    late = t >= 0.5
    err = np.max(np.abs(got[late] + lam * e[late]))
    # L1 on a t^alpha-type signal: O(dt) error away from t = 0
    assert err <= 20 * dt, err
    assert np.max(np.abs(got + lam * e)) > err  # the start layer is where the error lives
