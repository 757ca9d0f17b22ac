"""Integer orders, offline == online, reset / copy, the njit kernel interface, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from cdprlab.fractional import (
    METHOD_CODES,
    Caputo,
    caputo,
    caputo_reset,
    caputo_step,
    mittag_leffler,
)

METHODS = list(METHOD_CODES)
OPTS: dict[str, dict] = {"gl-short": {"memory": 0.05}, "oustaloup": {"order": 4}}


def _signal(n: int, ch: int, dt: float = 1e-2) -> np.ndarray:
    t = np.arange(n) * dt
    return np.column_stack([np.sin((c + 1) * t) + 0.5 * c + t**2 for c in range(ch)])


@pytest.mark.parametrize("method", METHODS)
def test_alpha_zero_is_identity(method):
    x = _signal(300, 3)
    got = caputo(x, 0.0, 1e-2, method=method, **OPTS.get(method, {}))
    assert np.array_equal(got, x)


@pytest.mark.parametrize("method", METHODS)
def test_alpha_one_is_backward_difference(method):
    """alpha = 1: the first backward difference; L1-2 (quadratic interpolation) the second-order one, BDF2."""
    dt = 1e-2
    x = _signal(300, 3, dt)
    got = caputo(x, 1.0, dt, method=method, **OPTS.get(method, {}))
    expected = np.vstack([np.zeros((1, 3)), np.diff(x, axis=0) / dt])
    if method == "l1-2":  # (3 x_n - 4 x_{n-1} + x_{n-2}) / (2 dt) from n = 2 on
        expected[2:] = (3.0 * x[2:] - 4.0 * x[1:-1] + x[:-2]) / (2.0 * dt)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("alpha", [0.0, 0.35, 1.0])
def test_offline_equals_online_and_reset(method, alpha):
    x = _signal(400, 3)
    opts = OPTS.get(method, {})
    offline = caputo(x, alpha, 1e-2, method=method, **opts)
    op = Caputo(alpha, 1e-2, channels=3, method=method, **opts)
    online = np.array([op.step(row) for row in x])
    assert np.array_equal(offline, online)
    assert np.all(online[0] == (x[0] if alpha == 0.0 else 0.0))
    op.reset()
    assert op.n_samples == 0
    again = np.array([op.step(row) for row in x])
    assert np.array_equal(again, online)


def test_copy_is_independent_and_fresh():
    x = _signal(50, 2)
    op = Caputo(0.5, 1e-2, channels=2)
    for row in x[:20]:
        op.step(row)
    twin = op.copy()
    assert twin.n_samples == 0 and op.n_samples == 20
    cont = op.copy(reset=False)
    np.testing.assert_array_equal(cont.step(x[20]), op.step(x[20]))
    assert np.array_equal(np.array([twin.step(r) for r in x]), caputo(x, 0.5, 1e-2))
    assert not np.shares_memory(twin.state, op.state)


@njit(cache=True)
def _two_operator_loop(c1, p1, s1, c2, p2, s2, xs, out1, out2):
    # what a compiled closed loop does: two 3-channel operators, stepped inside njit
    tmp1 = np.zeros(3)
    tmp2 = np.zeros(3)
    for i in range(xs.shape[0]):
        caputo_step(c1, p1, s1, xs[i], tmp1)
        caputo_step(c2, p2, s2, xs[i], tmp2)
        out1[i] = tmp1
        out2[i] = tmp2
    caputo_reset(c1, p1, s1)


def test_kernel_interface_from_njit():
    x = _signal(500, 3)
    a = Caputo(0.6, 1e-2, channels=3)
    b = Caputo(0.4, 1e-2, channels=3, method="oustaloup")
    assert isinstance(a.code, int) and a.code == METHOD_CODES["fast-l1"]
    for arr in (a.params, a.state, b.params, b.state):
        assert arr.dtype == np.float64 and arr.ndim == 1 and arr.flags.c_contiguous
    o1, o2 = np.zeros_like(x), np.zeros_like(x)
    _two_operator_loop(a.code, a.params, a.state, b.code, b.params, b.state, x, o1, o2)
    assert a.n_samples == 0  # reset from inside njit
    assert np.array_equal(o1, caputo(x, 0.6, 1e-2))
    assert np.array_equal(o2, caputo(x, 0.4, 1e-2, method="oustaloup"))


def test_horizon_is_enforced():
    op = Caputo(0.5, 1e-2, method="l1", horizon=10)
    for i in range(11):  # samples 0..10 = 10 steps
        op.step(float(i))
    with pytest.raises(ValueError, match="horizon"):
        op.step(1.0)
    fast = Caputo(0.5, 1e-2, horizon=5)
    for _ in range(6):
        fast.step(0.0)
    with pytest.raises(ValueError, match="horizon"):
        fast.step(0.0)
    with pytest.raises(ValueError, match="horizon"):
        caputo(np.zeros(12), 0.5, 1e-2, method="gl", horizon=10)
    raw = Caputo(0.5, 1e-2, horizon=2)
    out = np.zeros(1)
    for _ in range(3):
        caputo_step(raw.code, raw.params, raw.state, np.zeros(1), out)
    with pytest.raises(ValueError, match="horizon"):  # the compiled kernel raises too
        caputo_step(raw.code, raw.params, raw.state, np.zeros(1), out)


@pytest.mark.parametrize("method", ["l1", "gl"])
def test_full_memory_grows_when_horizon_is_none(method):
    x = _signal(2500, 1)[:, 0]  # past the initial capacity of 1024 steps
    op = Caputo(0.5, 1e-2, method=method)
    online = np.array([op.step(v)[0] for v in x])
    assert np.array_equal(online, caputo(x, 0.5, 1e-2, method=method))


def test_oustaloup_in_band_accuracy_on_sin():
    dt = 1e-3
    t = np.arange(20001) * dt
    late = t >= 1.0
    for alpha in (0.2, 0.5, 0.8):
        exact = t ** (1 - alpha) * mittag_leffler(-(t**2), 2.0, 2.0 - alpha)
        default = caputo(np.sin(t), alpha, dt, method="oustaloup")
        wide = caputo(np.sin(t), alpha, dt, method="oustaloup", band=(1e-4, 1e3), order=8)
        e_def = np.max(np.abs(default - exact)[late])
        e_wide = np.max(np.abs(wide - exact)[late])
        assert e_def <= 6e-3, (alpha, e_def)  # stated: 6e-3 for t in [1, 20]
        assert e_wide <= 1.5e-3, (alpha, e_wide)  # stated: 1.5e-3 with the wider band
    # band-limited: a signal far above the band is not differentiated well
    hi = caputo(np.sin(2e3 * t), 0.5, dt, method="oustaloup", band=(1e-2, 10.0), order=4)
    ref = caputo(np.sin(2e3 * t), 0.5, dt, method="l1")
    assert np.max(np.abs(hi - ref)[late]) > 0.3 * np.max(np.abs(ref)[late])


def test_short_memory_is_less_accurate_than_full_gl():
    dt = 1e-3
    t = np.arange(10001) * dt
    exact = t**0.5 * mittag_leffler(-(t**2), 2.0, 1.5)
    err = {}
    for name, opts in [("gl", {}), ("short1", {"memory": 1.0}), ("short5", {"memory": 5.0})]:
        method = "gl" if name == "gl" else "gl-short"
        got = caputo(np.sin(t), 0.5, dt, method=method, **opts)
        err[name] = np.max(np.abs(got - exact)[t >= 1.0])
    assert err["short1"] > err["short5"] > 10 * err["gl"]
    steps = caputo(np.sin(t), 0.5, dt, method="gl-short", memory_steps=1000)
    assert np.array_equal(steps, caputo(np.sin(t), 0.5, dt, method="gl-short", memory=1.0))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"alpha": -0.1}, "alpha"),
        ({"alpha": 1.5}, "alpha"),
        ({"alpha": float("nan")}, "alpha"),
        ({"dt": 0.0}, "dt"),
        ({"dt": -1e-3}, "dt"),
        ({"channels": 0}, "channels"),
        ({"channels": 2.5}, "channels"),
        ({"method": "l2"}, "method"),
        ({"horizon": 0}, "horizon"),
        ({"tol": 0.0}, "tol"),
        ({"method": "gl-short", "memory": -1.0}, "memory"),
        ({"method": "oustaloup", "band": (10.0, 1.0)}, "band"),
        ({"method": "fast-l1", "memory": 1.0}, "option"),
    ],
)
def test_bad_construction(kwargs, name):
    args = {"alpha": 0.5, "dt": 1e-3, **kwargs}
    with pytest.raises(ValueError, match=name):
        Caputo(**args)


def test_bad_samples():
    op = Caputo(0.5, 1e-3, channels=3)
    with pytest.raises(ValueError, match="channels"):
        op.step([1.0, 2.0])
    with pytest.raises(ValueError, match="NaN"):
        op.step([1.0, np.nan, 2.0])
    assert op.n_samples == 0  # rejected samples do not advance the state
    with pytest.raises(ValueError, match="NaN"):
        caputo(np.array([0.0, np.nan]), 0.5, 1e-3)
    with pytest.raises(ValueError, match="alpha"):
        caputo(np.zeros(3), 2.0, 1e-3)
    with pytest.raises(ValueError, match="samples"):
        caputo(np.zeros((2, 2, 2)), 0.5, 1e-3)


def test_borrowed_view_is_the_slice_and_writes_through():
    """The kernels' reference-count-free views (operators._view) against NumPy slicing."""
    from cdprlab.fractional.method import view as _view

    @njit
    def scale_view(arr, start, length, factor):
        v = _view(arr, start, length)
        for k in range(v.size):
            v[k] *= factor
        return v.copy()

    rng = np.random.default_rng(3)
    for start, length in ((0, 10), (3, 5), (7, 0), (0, 0), (9, 1)):
        arr = rng.standard_normal(10)
        expected = arr.copy()
        expected[start : start + length] *= 2.5
        got = scale_view(arr, start, length, 2.5)
        np.testing.assert_array_equal(arr, expected)  # written through, nothing else touched
        np.testing.assert_array_equal(got, expected[start : start + length])


_FIRST = """
import numpy as np
from cdprlab.fractional import caputo
x = np.sin(np.linspace(0.0, 3.0, 400))[:, None] * np.array([1.0, 0.5, 0.2])
caputo(x, 0.5, 1e-3)  # compiles caputo_run (and its callees) into the fresh cache
"""
_SECOND = """
import numpy as np
from cdprlab.fractional import Caputo, caputo
x = np.sin(np.linspace(0.0, 3.0, 400))[:, None] * np.array([1.0, 0.5])
whole = caputo(x, 0.5, 1e-2)  # caputo_run loaded from the cache
op = Caputo(0.5, 1e-2, channels=2)
stepped = np.array([op.step(r) for r in x])  # caputo_step compiled here
print(int(np.array_equal(stepped, whole)), float(np.abs(stepped - whole).max()))
"""


@pytest.mark.slow
def test_step_and_whole_signal_agree_bitwise_across_processes(tmp_path):
    """caputo() loaded from a cache another process wrote = Caputo.step compiled here, to the bit.

    With fastmath reassociation in the history sums they differed by ~2e-15 in this order (the
    cache written by a 3-channel run, then caputo() before the first step), which also made
    test_copy_is_independent_and_fresh fail after `make bench`."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    subprocess.run([sys.executable, "-c", _FIRST], env=env, check=True)
    out = subprocess.run([sys.executable, "-c", _SECOND], env=env, check=True, capture_output=True, text=True)
    equal, diff = out.stdout.split()
    assert equal == "1", f"largest difference {diff}"
