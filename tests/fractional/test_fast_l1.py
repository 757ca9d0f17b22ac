"""fast-L1 against the exact L1 reference and the exponential kernel against t^(-1-alpha).

Tolerance checked: |fast_n - l1_n| <= tol * S_n + 1e-13 (1 + S_n),
S_n = dt^-alpha / Gamma(1 - alpha) * max_{k < n} |x_k - x_0|   (docs/fractional.md).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import fftconvolve

from cdprlab.fractional import DEFAULT_HORIZON, caputo, soe_kernel


def _scale(x: np.ndarray, alpha: float, dt: float) -> np.ndarray:
    dev = np.abs(x - x[0])
    run = np.concatenate([[0.0], np.maximum.accumulate(dev)[:-1]])
    return dt ** (-alpha) / math.gamma(1 - alpha) * run


def _signal(n: int, dt: float) -> np.ndarray:
    t = np.arange(n) * dt
    return np.sin(t) + 0.3 * np.cos(3.1 * t) + 0.05 * t


@pytest.mark.parametrize("alpha", [0.2, 0.5, 0.8])
@pytest.mark.parametrize("tol", [1e-7, 1e-10, 1e-12])
def test_kernel_relative_error_on_an_independent_grid(alpha, tol):
    soe = soe_kernel(alpha, DEFAULT_HORIZON, tol)
    rng = np.random.default_rng(0)
    tau = np.concatenate(
        [
            10.0 ** rng.uniform(0, 8, 3000),
            np.arange(1.0, 200.0),
            [1.0, 1.5, float(DEFAULT_HORIZON)],
        ]
    )
    approx = np.exp(-np.outer(tau, soe.nodes)) @ soe.weights
    rel = np.abs(approx - tau ** (-1 - alpha)) * tau ** (1 + alpha)
    assert rel.max() <= tol
    assert 30 <= soe.size <= 110
    assert np.all(soe.nodes > 0) and np.all(soe.weights > 0)


def test_exponential_count_grows_like_log_horizon():
    sizes = [soe_kernel(0.5, 10**k, 1e-10).size for k in (2, 4, 6, 8)]
    assert sizes == sorted(sizes)
    steps = np.diff(sizes)
    assert steps.max() - steps.min() <= 3  # about the same number per two decades


@pytest.mark.parametrize(("alpha", "n"), [(0.5, 100_001), (0.2, 20_001), (0.8, 20_001)])
def test_fast_l1_matches_l1_kernel_at_every_step(alpha, n):
    dt, tol = 1e-3, 1e-10
    x = _signal(n, dt)
    ref = caputo(x, alpha, dt, method="l1")
    got = caputo(x, alpha, dt, method="fast-l1", tol=tol)
    s = _scale(x, alpha, dt)
    assert np.all(np.abs(got - ref) <= tol * s + 1e-13 * (1 + s))
    # and the bound is not vacuous: with a loose tolerance the difference is visible
    loose = caputo(x, alpha, dt, method="fast-l1", tol=1e-4)
    assert np.max(np.abs(loose - ref)) > 1e3 * np.max(np.abs(got - ref))


def _l1_via_fft(x: np.ndarray, alpha: float, dt: float) -> np.ndarray:
    """The L1 sum D_n = c sum_{k<n} b_k (x_{n-k} - x_{n-k-1}) as one FFT convolution."""
    n = x.size
    k = np.arange(n, dtype=np.longdouble)
    e = np.longdouble(1 - alpha)
    b = ((k + 1) ** e - k**e).astype(np.float64)
    dx = np.concatenate([[0.0], np.diff(x)])  # dx[j] = x_j - x_{j-1}
    conv = fftconvolve(dx, b)[:n]  # conv[n] = sum_k b_k dx[n-k]
    return dt ** (-alpha) / math.gamma(2 - alpha) * conv


def test_fast_l1_matches_fft_l1_at_every_step_of_1e6_steps():
    alpha, dt, tol, n = 0.5, 1e-3, 1e-10, 1_000_001
    x = _signal(n, dt)
    got = caputo(x, alpha, dt, tol=tol)
    ref = _l1_via_fft(x, alpha, dt)
    s = _scale(x, alpha, dt)
    # FFT rounding is ~1e-16 * sum|b| * max|dx| ~ 1e-13 * S_n here; allow 1e-12 * S_n for it
    assert np.all(np.abs(got - ref) <= (tol + 1e-12) * s + 1e-12)
    # spot-check the FFT reference itself against direct long-double sums at 12 steps
    k = np.arange(n, dtype=np.longdouble)
    b = (k + 1) ** np.longdouble(0.5) - k ** np.longdouble(0.5)
    dx = np.concatenate([[0.0], np.diff(x.astype(np.longdouble))])
    c = np.longdouble(dt) ** np.longdouble(-alpha) / np.longdouble(math.gamma(1.5))
    for m in np.linspace(1, n - 1, 12).astype(int):
        direct = float(c * np.sum(b[:m] * dx[m:0:-1]))
        assert abs(direct - got[m]) <= tol * s[m] + 1e-11


def test_exponentials_cached_on_disk_equal_a_fresh_build(tmp_path, monkeypatch):
    """The next process loads the set from disk: same numbers, and a damaged or unwritable
    cache only means building again."""
    from cdprlab.fractional.exponentials import build_soe

    monkeypatch.setenv("CDPRLAB_CACHE_DIR", str(tmp_path))
    load = soe_kernel.__wrapped__  # past the in-process cache
    fresh = build_soe(0.37, 1000, 1e-8)
    first = load(0.37, 1000, 1e-8)
    (written,) = tmp_path.glob("soe-*.npz")
    second = load(0.37, 1000, 1e-8)  # from the file
    for soe in (first, second):
        np.testing.assert_array_equal(soe.nodes, fresh.nodes)
        np.testing.assert_array_equal(soe.weights, fresh.weights)
        assert (soe.max_rel_error, soe.step, soe.n_lumped, soe.c0) == (
            fresh.max_rel_error, fresh.step, fresh.n_lumped, fresh.c0,
        )  # fmt: skip
    assert len(list(tmp_path.glob("soe-*.npz"))) == 1  # another key would be another file
    written.write_bytes(b"not an npz file")
    np.testing.assert_array_equal(load(0.37, 1000, 1e-8).nodes, fresh.nodes)
    with np.load(written) as data:  # readable, but the weights are wrong
        np.savez(written, nodes=data["nodes"], weights=1.01 * data["weights"], meta=data["meta"])
    np.testing.assert_array_equal(load(0.37, 1000, 1e-8).weights, fresh.weights)
    monkeypatch.setenv("CDPRLAB_CACHE_DIR", str(tmp_path / "file-not-dir"))
    (tmp_path / "file-not-dir").write_text("")
    np.testing.assert_array_equal(load(0.37, 1000, 1e-8).weights, fresh.weights)


# ---------------------------------------------------------------- the multi-channel passes (channels grouped)


def _lanes(v: np.ndarray) -> float:
    """The documented four-lane sum: node k to lane k % 4, the tail to lane 0, each lane in order, then
    (l0 + l1) + (l2 + l3)."""
    m = v.size // 4
    lanes = [np.concatenate([v[0 : 4 * m : 4], v[4 * m :]])] + [v[j : 4 * m : 4] for j in (1, 2, 3)]
    s = [float(np.cumsum(seq)[-1]) if seq.size else 0.0 for seq in lanes]
    return (s[0] + s[1]) + (s[2] + s[3])


def _numpy_fast_l1(x: np.ndarray, alpha: float, dt: float) -> np.ndarray:
    """The kept W form of the fast-L1 recursion in plain NumPy, one channel at a time, from the operator's own
    params (decay, A', c1 after the header), each history summed in the documented four lanes."""
    from cdprlab.fractional import Caputo
    from cdprlab.fractional.method import HDR, P_C0, P_C1, P_SIZE

    params = Caputo(alpha, dt, horizon=DEFAULT_HORIZON).params
    p = int(params[P_SIZE])
    c_loc, c1 = params[P_C0], params[P_C1]
    d, a = params[HDR : HDR + p], params[HDR + p : HDR + 2 * p]
    out = np.zeros_like(x)
    for ch in range(x.shape[1]):
        y = x[:, ch] - x[0, ch]
        w = np.zeros(p)
        for n in range(1, x.shape[0]):
            w = d * w + a * (y[n - 2] if n >= 2 else 0.0)
            out[n, ch] = c_loc * (x[n, ch] - x[n - 1, ch]) + c1 * y[n - 1] - _lanes(w)
    return out


def _numpy_fast_l1_v_form(x: np.ndarray, alpha: float, dt: float) -> np.ndarray:
    """The textbook form of the same recursion (Jiang et al. 2017): V <- e^-sigma V + A y_{n-2} + B y_{n-1},
    D_n = c_loc (x_n - x_{n-1}) + c_prev y_{n-1} - sum V, from the coefficients before the W substitution."""
    from cdprlab.fractional.fast_l1 import fast_l1_coefficients

    c_loc, c_prev, d, a, b = fast_l1_coefficients(alpha, dt, DEFAULT_HORIZON, 1e-10)
    out = np.zeros_like(x)
    for ch in range(x.shape[1]):
        y = x[:, ch] - x[0, ch]
        v = np.zeros(d.size)
        for n in range(1, x.shape[0]):
            v = d * v + a * (y[n - 2] if n >= 2 else 0.0) + b * y[n - 1]
            out[n, ch] = c_loc * (x[n, ch] - x[n - 1, ch]) + c_prev * y[n - 1] - float(np.sum(v))
    return out


@pytest.mark.parametrize("channels", [1, 3, 6])
def test_fast_l1_step_is_the_numpy_recursion_bit_for_bit(channels):
    rng = np.random.default_rng(7)
    x = np.cumsum(rng.normal(size=(120, channels)), axis=0) * 1e-2
    for alpha in (0.8, 0.2):
        got = caputo(x, alpha, 1e-3)
        want = _numpy_fast_l1(x, alpha, 1e-3)
        assert np.array_equal(got, want), np.max(np.abs(got - want))


@pytest.mark.parametrize("alpha", [0.05, 0.2, 0.5, 0.8, 0.95])
def test_the_kept_w_form_is_the_v_form_up_to_rounding(alpha):
    """W = V - B y_{n-1} is an exact substitution: the operator equals the textbook V recursion to rounding (a few
    ulps of the history's size, which is at most c_prev max|y|), over 3000 steps of a rough signal."""
    rng = np.random.default_rng(11)
    x = np.cumsum(rng.normal(size=(3000, 2)), axis=0) * 1e-2
    got = caputo(x, alpha, 1e-3)
    want = _numpy_fast_l1_v_form(x, alpha, 1e-3)
    from cdprlab.fractional.fast_l1 import fast_l1_coefficients

    c_prev = fast_l1_coefficients(alpha, 1e-3, DEFAULT_HORIZON, 1e-10)[1]
    scale = c_prev * np.max(np.abs(x - x[0]))
    err = np.max(np.abs(got - want)) / scale
    assert 0.0 < err < 1e-13, err  # not bit for bit (another rounding), and within rounding


@pytest.mark.parametrize("channels", list(range(1, 14)))
def test_each_channel_is_its_own_operator_for_any_channel_count(channels):
    """The channels are updated in groups (six, three, two, one per pass): every channel must give bit for bit
    what an operator on that channel alone gives, for any count (a grouping bug mixes channels or lanes)."""
    rng = np.random.default_rng(channels)
    x = np.cumsum(rng.normal(size=(400, channels)), axis=0) * 1e-3
    for alpha in (0.8, 0.2, 1.0):
        together = caputo(x, alpha, 1e-3)
        for ch in range(channels):
            assert np.array_equal(together[:, ch], caputo(x[:, ch], alpha, 1e-3)), (alpha, ch)


@pytest.mark.parametrize("channels", [2, 3, 6, 7])
def test_fast_l1_in_place_equals_separate_output(channels):
    """caputo_step(code, params, state, x, x) (the sample overwritten by its derivative) is allowed for fast-l1."""
    from cdprlab.fractional import Caputo, caputo_step

    rng = np.random.default_rng(3)
    xs = np.cumsum(rng.normal(size=(200, channels)), axis=0)
    a, b = Caputo(0.8, 1e-3, channels=channels), Caputo(0.8, 1e-3, channels=channels)
    out = np.zeros(channels)
    for row in xs:
        caputo_step(a.code, a.params, a.state, row.copy(), out)
        buf = row.copy()
        caputo_step(b.code, b.params, b.state, buf, buf)
        assert np.array_equal(out, buf)


@pytest.mark.parametrize("p", [0, 1, 3, 4, 5, 8, 11, 67])
def test_lane_history_is_the_scalar_update_and_four_lane_sum(p):
    """The vector pass against the scalar recursion and the documented four-lane sum, for every p % 4 (the tail
    nodes go to lane 0) and 1, 2, 3, 6 channels starting at an offset into the state."""
    from numba import njit

    from cdprlab.fractional.fast_l1 import lane_history
    from cdprlab.fractional.method import HDR

    @njit
    def one(params, state, p, vs, y):
        return lane_history(params, state, p, vs, (y[0],))

    @njit
    def two(params, state, p, vs, y):
        return lane_history(params, state, p, vs, (y[0], y[1]))

    @njit
    def three(params, state, p, vs, y):
        return lane_history(params, state, p, vs, (y[0], y[1], y[2]))

    @njit
    def six(params, state, p, vs, y):
        return lane_history(params, state, p, vs, (y[0], y[1], y[2], y[3], y[4], y[5]))

    rng = np.random.default_rng(p)
    params = np.concatenate([rng.normal(size=HDR), rng.uniform(0.0, 1.0, p), rng.normal(size=p), [np.nan]])
    d, a = params[HDR : HDR + p], params[HDR + p : HDR + 2 * p]
    m = p // 4
    for ch, f in ((1, one), (2, two), (3, three), (6, six)):
        vs = 5
        state = rng.normal(size=vs + ch * p + 3)
        y = rng.normal(size=ch)
        want_state = state.copy()
        want = []
        for c in range(ch):
            v = want_state[vs + c * p : vs + (c + 1) * p]
            v[:] = d * v + a * y[c]
            lanes = [np.concatenate([v[0 : 4 * m : 4], v[4 * m :]])] + [v[j : 4 * m : 4] for j in (1, 2, 3)]
            s = [0.0, 0.0, 0.0, 0.0]
            for j, seq in enumerate(lanes):
                for value in seq:  # in order, one addition at a time
                    s[j] += value
            want.append((s[0] + s[1]) + (s[2] + s[3]))
        got = f(params, state, p, vs, y)
        assert np.array_equal(np.array(got), np.array(want)), (ch, got, want)
        assert np.array_equal(state, want_state), ch  # the states updated, nothing outside them touched
