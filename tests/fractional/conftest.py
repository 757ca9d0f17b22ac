"""Independent references for the fractional tests: mpmath only (no cdprlab code)."""

from __future__ import annotations

import mpmath as mp
import pytest


def ml_series(z: float, a: float, b: float, dps: int = 40) -> float:
    """E_{a,b}(z) = sum z^k / Gamma(a k + b) by the power series at high precision.

    The working precision is raised by the size of the largest term (cancellation for z < 0).
    """
    with mp.workdps(dps):
        zz = mp.mpf(z)
        # the largest term is about exp(|z|^(1/a)); add that many digits
        extra = int(float(abs(zz)) ** (1.0 / a) / 2.3) + 10
    if extra > 400:
        raise ValueError("series reference limited to |z|^(1/a) < ~900; use ml_integral")
    with mp.workdps(dps + extra):
        zz = mp.mpf(z)
        aa, bb = mp.mpf(a), mp.mpf(b)  # the exact doubles, arithmetic in mpmath
        s = mp.mpf(0)
        k = 0
        term_prev = mp.inf
        while True:
            term = zz**k * mp.rgamma(aa * k + bb)
            s += term
            if k > 10 and abs(term) < mp.mpf(10) ** (-(dps + 5)) and abs(term) <= term_prev:
                break
            term_prev = abs(term)
            k += 1
            if k > 100000:  # pragma: no cover
                raise RuntimeError("series did not converge")
        return float(s)


def ml_integral(x: float, a: float, dps: int = 30) -> float:
    """E_a(-x) for 0 < a < 1, x >= 0, from the completely monotone representation

    E_a(-t^a) = int_0^inf e^(-r t) K_a(r) dr,
    K_a(r) = r^(a-1) sin(a pi) / (pi (r^(2a) + 2 r^a cos(a pi) + 1)).
    With r = s^(1/a) the r^(a-1) end singularity disappears:
    E_a(-t^a) = sin(a pi)/(a pi) int_0^inf exp(-s^(1/a) t) / (s^2 + 2 s cos(a pi) + 1) ds.
    """
    with mp.workdps(dps):
        aa = mp.mpf(a)
        t = mp.mpf(x) ** (1 / aa)
        c = mp.cos(aa * mp.pi)

        def g(s):
            return mp.exp(-(s ** (1 / aa)) * t) / (s**2 + 2 * s * c + 1)

        val = mp.quad(g, sorted({mp.mpf(0), 1 / (1 + mp.mpf(x)), mp.mpf(1), mp.mpf(10), mp.inf}))
        return float(val * mp.sin(aa * mp.pi) / (aa * mp.pi))


def caputo_quad(df, t: float, alpha: float, dps: int = 30) -> float:
    """Caputo D^alpha f(t) by mpmath quadrature with the endpoint singularity removed.

    D^alpha f(t) = 1/Gamma(1-alpha) int_0^t f'(u) (t-u)^(-alpha) du; with
    u = t - v^(1/(1-alpha)) this is 1/Gamma(2-alpha) int_0^{t^(1-alpha)} f'(t - v^(1/(1-alpha))) dv.
    ``df`` is f' written with mpmath functions.
    """
    with mp.workdps(dps):
        a = mp.mpf(alpha)
        tt = mp.mpf(t)
        e = 1 / (1 - a)
        val = mp.quad(lambda v: df(tt - v**e), [0, tt ** (1 - a)])
        return float(val / mp.gamma(2 - a))


@pytest.fixture(scope="session")
def mlref():
    return ml_series


@pytest.fixture(scope="session")
def mlint():
    return ml_integral


@pytest.fixture(scope="session")
def quadref():
    return caputo_quad
