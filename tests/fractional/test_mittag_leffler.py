"""cdprlab.fractional.mittag_leffler against an mpmath power series written here."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cdprlab.fractional import mittag_leffler

CASES = [
    (0.2, 1.0, [-2.5, -1.0, -0.1, 0.0, 0.5, 1.0]),
    (0.5, 1.0, [-12.0, -5.0, -1.0, 0.0, 1.0, 2.0]),
    (0.8, 1.0, [-20.0, -4.0, -1.0, 0.3, 2.0]),
    (0.5, 1.5, [-5.0, -0.5, 1.0]),
    (1.0, 1.2, [-10.0, -1.0, 3.0]),
    (2.0, 1.5, [-100.0, -25.0, -1.0, 4.0]),
    (2.0, 2.8, [-64.0, -9.0, -0.25]),
]


@pytest.mark.parametrize(("a", "b", "zs"), CASES)
def test_matches_mpmath_series(mlref, a, b, zs):
    got = mittag_leffler(np.array(zs), a, b)
    for z, g in zip(zs, got, strict=True):
        ref = mlref(z, a, b)
        assert abs(g - ref) <= 1e-12 * max(1.0, abs(ref)), (a, b, z, g, ref)


@pytest.mark.parametrize("a", [0.2, 0.5, 0.8])
def test_matches_mpmath_integral_for_large_negative_z(mlint, a):
    xs = [0.5, 3.0, 10.0, 50.0, 300.0]
    got = mittag_leffler(-np.array(xs), a)
    for x, g in zip(xs, got, strict=True):
        ref = mlint(x, a)
        assert abs(g - ref) <= 1e-12 * max(1.0, abs(ref)), (a, x, g, ref)


def test_special_cases_and_shapes():
    z = np.linspace(-3, 3, 7).reshape(7, 1)
    out = mittag_leffler(z, 1.0)
    assert out.shape == (7, 1) and out.dtype == np.float64
    np.testing.assert_allclose(out, np.exp(z), rtol=1e-13)
    assert isinstance(mittag_leffler(0.5, 2.0), float)
    assert mittag_leffler(-4.0, 2.0) == pytest.approx(math.cos(2.0), abs=1e-13)


def test_bad_input():
    with pytest.raises(ValueError, match="a must be positive"):
        mittag_leffler(1.0, 0.0)
    with pytest.raises(ValueError, match="NaN"):
        mittag_leffler(np.array([1.0, np.nan]), 0.5)
