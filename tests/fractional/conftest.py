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
    with mp.workdps(dps + extra):
        zz = mp.mpf(z)
        s = mp.mpf(0)
        k = 0
        term_prev = mp.inf
        while True:
            term = zz**k * mp.rgamma(a * k + b)
            s += term
            if k > 10 and abs(term) < mp.mpf(10) ** (-(dps + 5)) and abs(term) <= term_prev:
                break
            term_prev = abs(term)
            k += 1
            if k > 100000:  # pragma: no cover
                raise RuntimeError("series did not converge")
        return float(s)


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
def quadref():
    return caputo_quad
