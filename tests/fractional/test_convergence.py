"""Measured orders: L1 and fast-L1 2 - alpha, Grunwald-Letnikov 1, and every order the registry declares."""

from __future__ import annotations

import numpy as np
import pytest

from cdprlab.fractional import METHOD_CODES, METHODS, caputo, mittag_leffler

NS = (50, 100, 200, 400, 800, 1600)


def _order(method: str, alpha: float) -> float:
    errs, dts = [], []
    for n in NS:
        dt = 1.0 / n
        t = np.arange(n + 1) * dt
        exact = t[-1] ** (1 - alpha) * mittag_leffler(-(t[-1] ** 2), 2.0, 2.0 - alpha)
        got = caputo(np.sin(t), alpha, dt, method=method)
        errs.append(abs(got[-1] - exact))
        dts.append(dt)
    return float(np.polyfit(np.log(dts), np.log(errs), 1)[0])


@pytest.mark.parametrize("alpha", [0.2, 0.5, 0.8])
@pytest.mark.parametrize("method", ["l1", "fast-l1"])
def test_l1_order_is_two_minus_alpha(method, alpha):
    assert abs(_order(method, alpha) - (2 - alpha)) <= 0.1


@pytest.mark.parametrize("alpha", [0.2, 0.5, 0.8])
def test_gl_order_is_one(alpha):
    assert abs(_order("gl", alpha) - 1.0) <= 0.1


def _measured_order(method: str, alpha: float, quadref) -> float:
    """Order at t = 1 on sin t, against mpmath's quadrature of the Caputo integral (not cdprlab's code)."""
    import mpmath as mp

    exact = quadref(mp.cos, 1.0, alpha)
    errs, dts = [], []
    for n in (100, 200, 400, 800):
        dt = 1.0 / n
        got = caputo(np.sin(np.arange(n + 1) * dt), alpha, dt, method=method)
        errs.append(abs(got[-1] - exact))
        dts.append(dt)
    return float(np.polyfit(np.log(dts), np.log(errs), 1)[0])


_WITH_ORDER = [name for name, cls in METHODS.items() if cls().accuracy(0.5) is not None]


@pytest.mark.parametrize("alpha", [0.2, 0.5, 0.8])
@pytest.mark.parametrize("method", _WITH_ORDER)
def test_every_registered_order_is_measured(method, alpha, quadref):
    """The order each method of the registry declares (its metadata) is the order measured."""
    declared = METHODS[method]().accuracy(alpha)
    assert declared is not None
    assert abs(_measured_order(method, alpha, quadref) - declared) <= 0.12


def test_the_new_method_l1_2_is_in_the_registry_and_beats_l1():
    """L1-2 (one file, one registry line) is reachable by name and one order above L1 on a smooth signal."""
    assert "l1-2" in _WITH_ORDER and METHOD_CODES["l1-2"] == list(METHODS).index("l1-2")
    dt = 1e-2
    t = np.arange(101) * dt
    exact = t[-1] ** (1 - 0.5) * mittag_leffler(-(t[-1] ** 2), 2.0, 1.5)
    err_l1 = abs(caputo(np.sin(t), 0.5, dt, method="l1")[-1] - exact)
    err_l12 = abs(caputo(np.sin(t), 0.5, dt, method="l1-2")[-1] - exact)
    assert err_l12 < 0.05 * err_l1
