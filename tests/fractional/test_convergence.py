"""Measured orders: L1 and fast-L1 2 - alpha, Grunwald-Letnikov 1 (error at fixed t = 1)."""

from __future__ import annotations

import numpy as np
import pytest

from cdprlab.fractional import caputo, mittag_leffler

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
