"""solve_fode against Mittag-Leffler solutions and a nonlinear problem with y = t^2."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cdprlab.fractional import mittag_leffler, solve_fode


@pytest.mark.parametrize("alpha", [0.3, 0.6, 0.9])
def test_linear_vector_problem_decays_as_mittag_leffler(alpha, mlref):
    lam = np.array([1.0, 5.0, 20.0])
    t, y = solve_fode(lambda t, y: -lam * y, np.ones(3), alpha, 2.0, 1e-3)
    assert y.shape == (2001, 3)
    exact = np.column_stack([mittag_leffler(-lv * t**alpha, alpha) for lv in lam])
    late = t >= 0.2
    assert np.max(np.abs(y - exact)[late]) <= 5e-3
    # spot check against the mpmath series (independent of pymittagleffler)
    i = 1000
    assert abs(y[i, 0] - mlref(-(t[i] ** alpha), alpha, 1.0)) <= 5e-3
    assert np.all(np.diff(y[:, 2]) < 0)  # monotone decay


@pytest.mark.parametrize("alpha", [0.3, 0.6, 0.9])
def test_linear_problem_first_order_at_fixed_time(alpha):
    """Non-smooth solution (~ t^alpha at 0): the L1 error at t = 1 is O(dt)."""
    errs, dts = [], []
    for n in (50, 100, 200, 400):
        dt = 1.0 / n
        t, y = solve_fode(lambda t, y: -y, 1.0, alpha, 1.0, dt)
        errs.append(abs(y[-1] - mittag_leffler(-1.0, alpha)))
        dts.append(dt)
    order = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert 0.85 <= order <= 1.3, order


@pytest.mark.parametrize("alpha", [0.2, 0.5, 0.8])
def test_nonlinear_problem_with_smooth_solution_has_order_two_minus_alpha(alpha):
    g = math.gamma(3) / math.gamma(3 - alpha)

    def f(t, y):
        return g * t ** (2 - alpha) - y**2 + t**4

    errs, dts = [], []
    for n in (25, 50, 100, 200, 400):
        dt = 1.0 / n
        t, y = solve_fode(f, 0.0, alpha, 1.0, dt)
        errs.append(np.max(np.abs(y - t**2)))
        dts.append(dt)
    order = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert abs(order - (2 - alpha)) <= 0.1, order


def test_alpha_one_is_backward_euler():
    t, y = solve_fode(lambda t, y: -2.0 * y, 1.0, 1.0, 1.0, 0.01)
    np.testing.assert_allclose(y, (1.0 + 0.02) ** -np.arange(101), rtol=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="alpha"):
        solve_fode(lambda t, y: -y, 1.0, 0.0, 1.0, 0.1)
    with pytest.raises(ValueError, match="dt"):
        solve_fode(lambda t, y: -y, 1.0, 0.5, 1.0, -0.1)
    with pytest.raises(ValueError, match="multiple of dt"):
        solve_fode(lambda t, y: -y, 1.0, 0.5, 1.0, 0.3)
