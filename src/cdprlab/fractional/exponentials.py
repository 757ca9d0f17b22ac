"""Sum-of-exponentials (SOE) approximation of the fast-L1 history kernel.

We need, for ``tau`` in ``[1, M]`` (``tau = (t_n - s) / dt`` measured in steps, ``M`` the
horizon in steps),

    tau^(-1-alpha) ~= sum_l w_l exp(-sigma_l tau)       with relative error <= tol,

starting from the exact Laplace representation

    tau^(-1-alpha) = 1/Gamma(1+alpha) int_0^inf sigma^alpha exp(-tau sigma) d sigma
                   = 1/Gamma(1+alpha) int_R exp((1+alpha) u - tau e^u) du,   sigma = e^u.

Construction (trapezoid rule in ``u = log sigma`` plus lumping of the low nodes):

1. **Step** ``h``: the integrand is analytic in the strip ``|Im u| < pi/2`` and the trapezoid
   rule on the whole line has relative error ``2 |Gamma(1+alpha+2 pi i/h)| / Gamma(1+alpha)``
   (Poisson summation), *independent of tau*. ``h`` is the largest step making that
   ``<= tol/4``.
2. **Right truncation**: nodes stop at ``sigma_max`` with ``Q(1+alpha, sigma_max) = tol/4``
   (the neglected tail, relative, at ``tau = 1``; smaller for larger ``tau``).
3. **Left part, lumping**: the infinitely many trapezoid nodes with
   ``sigma <= sigma_c = c0 / M`` are replaced by the ``m``-point Gauss rule of their discrete
   measure (Lanczos on the nodes/weights; it matches their first ``2m`` moments). For
   ``tau <= M`` we have ``tau sigma <= c0``, where ``exp(-tau sigma)`` is close to a polynomial,
   so a handful of lumped nodes replaces the slowly decaying left tail (which, without
   lumping, costs hundreds of nodes for small ``alpha``).
4. **Search and verification**: for ``c0`` in {1, 2, ..., 32} the smallest ``m`` that passes is
   kept and the smallest total ``P`` wins. *Every* candidate is verified: the relative error is
   measured on a dense log grid of ``tau in [1, M]`` (400 points per decade plus the integers
   1..64) against the exact ``tau^(-1-alpha)``. :attr:`SumOfExponentials.max_rel_error` is
   that measured value, always ``<= tol``.

Everything is dimensionless: in physical time ``t^(-1-alpha) = dt^(-1-alpha) sum_l w_l
exp(-(sigma_l / dt) t)`` for ``t`` in ``[dt, M dt]``. ``P`` grows like
``log(M) log(1/tol)``; for ``M = 10^8`` it is 47-51 at ``tol = 1e-7``, 63-67 at ``1e-10``
and 75-79 at ``1e-12`` for ``alpha`` in {0.2, 0.5, 0.8}. Building one set takes ~10-15 ms and
is cached.
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

__all__ = ["SumOfExponentials", "soe_kernel", "DEFAULT_HORIZON"]

#: Default horizon (in steps) of the fast-L1 exponentials when ``horizon=None``:
#: 10^8 steps (27.8 h at 1 kHz). Past it the Python wrapper and the kernel raise.
DEFAULT_HORIZON = 100_000_000


@dataclass(frozen=True)
class SumOfExponentials:
    """``tau^(-1-alpha) ~= sum(weights * exp(-nodes * tau))`` for ``1 <= tau <= horizon``."""

    alpha: float
    horizon: int
    tol: float
    nodes: np.ndarray
    weights: np.ndarray
    max_rel_error: float
    step: float
    n_lumped: int
    c0: float

    @property
    def size(self) -> int:
        """Number of exponentials ``P``."""
        return int(self.nodes.size)

    def __call__(self, tau: np.ndarray | float) -> np.ndarray:
        tau = np.atleast_1d(np.asarray(tau, dtype=np.float64))
        return np.exp(-np.outer(tau, self.nodes)) @ self.weights


def tau_grid(horizon: int) -> np.ndarray:
    """The verification grid: 400 log-spaced points per decade of [1, horizon] + 1..64."""
    decades = math.log10(max(horizon, 1))
    npts = max(int(400 * decades), 50)
    grid = np.logspace(0.0, decades, npts)
    ints = np.arange(1.0, min(64.0, float(horizon)) + 1.0)
    return np.unique(np.concatenate([grid, ints]))


def relative_error(nodes: np.ndarray, weights: np.ndarray, alpha: float, tau: np.ndarray) -> float:
    """``max |sum w exp(-sigma tau) - tau^(-1-alpha)| / tau^(-1-alpha)`` over ``tau``."""
    approx = np.exp(-np.outer(tau, nodes)) @ weights
    exact = tau ** (-1.0 - alpha)
    return float(np.max(np.abs(approx - exact) / exact))


def _trapezoid_step(alpha: float, tol: float) -> float:
    g = math.gamma(1.0 + alpha)

    from scipy import special

    def bound(h: float) -> float:
        return 2.0 * abs(np.exp(special.loggamma(1.0 + alpha + 2j * np.pi / h))) / g

    lo, hi = 1e-3, 4.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if bound(mid) <= 0.25 * tol:
            lo = mid
        else:
            hi = mid
    return lo


def _gauss_of_discrete(x: np.ndarray, w: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """m-point Gauss rule of the discrete measure sum w_i delta(x_i) (Lanczos, reorthogonalised)."""
    n = x.size
    m = min(m, n)
    q = np.sqrt(w)
    q = q / np.linalg.norm(q)
    basis = np.zeros((n, m))
    a = np.zeros(m)
    b = np.zeros(m)
    basis[:, 0] = q
    for j in range(m):
        v = x * basis[:, j]
        a[j] = basis[:, j] @ v
        for _ in range(2):
            v = v - basis[:, : j + 1] @ (basis[:, : j + 1].T @ v)
        if j + 1 < m:
            b[j] = np.linalg.norm(v)
            basis[:, j + 1] = v / b[j]
    jac = np.diag(a) + np.diag(b[: m - 1], 1) + np.diag(b[: m - 1], -1)
    ev, vec = np.linalg.eigh(jac)
    return ev, w.sum() * vec[0, :] ** 2


def _build(alpha: float, horizon: int, tol: float, c0: float, m: int, h: float) -> tuple[np.ndarray, np.ndarray]:
    from scipy import special

    g = math.gamma(1.0 + alpha)
    smax = float(special.gammainccinv(1.0 + alpha, 0.25 * tol))
    uc = math.log(c0 / horizon)
    k = max(int(math.ceil((math.log(smax) - uc) / h)), 0)
    u = uc + h * np.arange(1, k + 1)
    nodes = np.exp(u)
    weights = h * np.exp((1.0 + alpha) * u) / g
    # the left trapezoid nodes u_c, u_c - h, ... down to a negligible weight
    kl = int(math.ceil((math.log(1.0 / tol) + 40.0) / ((1.0 + alpha) * h)))
    ul = uc - h * np.arange(0, kl)
    xl = np.exp(ul - uc)
    wl = h * np.exp((1.0 + alpha) * ul) / g
    xs, ws = _gauss_of_discrete(xl, wl, m)
    return np.concatenate([xs * math.exp(uc), nodes]), np.concatenate([ws, weights])


@lru_cache(maxsize=128)
def soe_kernel(alpha: float, horizon: int, tol: float) -> SumOfExponentials:
    """Build (and verify) the exponentials for ``0 < alpha < 1`` on ``tau in [1, horizon]``.

    Cached per ``(alpha, horizon, tol)`` in the process and on disk (:func:`_disk_files`: the
    next process loads the set in ~0.1 ms instead of importing scipy.special and building it,
    as numba's cache does for the kernels). Raises ``ValueError`` unless ``0 < alpha < 1``,
    ``horizon >= 1`` and ``1e-14 <= tol < 1``.
    """
    alpha = float(alpha)
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must be in (0, 1) for the exponential kernel, got {alpha!r}")
    if int(horizon) < 1:
        raise ValueError(f"horizon must be >= 1 step, got {horizon!r}")
    if not 1e-14 <= tol < 1.0:
        raise ValueError(f"tol must be in [1e-14, 1), got {tol!r}")
    horizon = int(horizon)
    tol = float(tol)
    files = _disk_files(alpha, horizon, tol)
    for path in files:
        found = _load(path, alpha, horizon, tol)
        if found is not None:
            return found
    soe = build_soe(alpha, horizon, tol)
    for path in files:
        if _save(path, soe):
            break
    return soe


# ----- the on-disk cache: one .npz per set, keyed by the arguments and this file's source


def _disk_files(alpha: float, horizon: int, tol: float) -> list[Path]:
    """Where a set may be cached: $CDPRLAB_CACHE_DIR; else beside numba's cache of the kernels
    ($NUMBA_CACHE_DIR/cdprlab, or this package's __pycache__), then $XDG_CACHE_HOME/cdprlab
    (~/.cache/cdprlab)."""
    key = hashlib.sha256(_SOURCE_DIGEST + repr((alpha, horizon, tol)).encode()).hexdigest()[:24]
    name = f"soe-{key}.npz"
    for var, sub in (("CDPRLAB_CACHE_DIR", ""), ("NUMBA_CACHE_DIR", "cdprlab")):
        if os.environ.get(var):
            return [Path(os.environ[var]) / sub / name]
    xdg = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return [Path(__file__).parent / "__pycache__" / name, xdg / "cdprlab" / name]


def _source_digest() -> bytes:
    try:
        return hashlib.sha256(Path(__file__).read_bytes()).digest()
    except OSError:  # pragma: no cover - no source: never match an old file
        return os.urandom(32)


_SOURCE_DIGEST = _source_digest()


def _load(path: Path, alpha: float, horizon: int, tol: float) -> SumOfExponentials | None:
    try:
        with np.load(path) as data:
            nodes, weights, meta = data["nodes"], data["weights"], data["meta"]
    except (OSError, KeyError, ValueError, EOFError):  # absent, unreadable or damaged: build again
        return None
    if nodes.shape != weights.shape or meta.shape != (4,) or not (np.isfinite(meta).all() and meta[0] <= tol):
        return None
    # a damaged but readable file must not pass: check the set on the coarse grid (~0.3 ms)
    if not relative_error(nodes, weights, alpha, tau_grid(horizon)[::8]) <= tol:
        return None
    return SumOfExponentials(
        alpha=alpha,
        horizon=horizon,
        tol=tol,
        nodes=np.ascontiguousarray(nodes, dtype=np.float64),
        weights=np.ascontiguousarray(weights, dtype=np.float64),
        max_rel_error=float(meta[0]),
        step=float(meta[1]),
        n_lumped=int(meta[2]),
        c0=float(meta[3]),
    )


def _save(path: Path, soe: SumOfExponentials) -> bool:
    """Write atomically (a temporary file renamed into place); False if the folder is not writable."""
    tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp.npz")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        meta = np.array([soe.max_rel_error, soe.step, soe.n_lumped, soe.c0])
        np.savez(tmp, nodes=soe.nodes, weights=soe.weights, meta=meta)
        os.replace(tmp, path)
        return True
    except OSError:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:  # e.g. the "folder" is a file
            pass
        return False


def build_soe(alpha: float, horizon: int, tol: float) -> SumOfExponentials:
    """The construction of the module docstring, without any cache (arguments as checked by soe_kernel)."""
    tau = tau_grid(horizon)
    # Every 8th grid point: a candidate failing there fails on the whole grid (its maximum
    # there is no larger), so most candidates are rejected at 1/8 of the cost; the accepted
    # one is verified (and its error measured) on the whole grid as before.
    coarse = tau[::8]
    h = _trapezoid_step(alpha, tol)
    best: tuple[int, float, int, float, np.ndarray, np.ndarray] | None = None
    for _attempt in range(20):
        for c0 in (1.0, 2.0, 4.0, 8.0, 16.0, 32.0):
            for m in range(1, 25):
                nodes, weights = _build(alpha, horizon, tol, c0, m, h)
                if best is not None and nodes.size >= best[0]:
                    break
                if relative_error(nodes, weights, alpha, coarse) > tol:
                    continue
                err = relative_error(nodes, weights, alpha, tau)
                if err <= tol:
                    best = (nodes.size, c0, m, err, nodes, weights)
                    break
        if best is not None:
            break
        h *= 0.95  # nothing passed (should not happen): refine the step and retry
    if best is None:  # pragma: no cover
        raise ValueError(f"could not build exponentials for alpha={alpha}, tol={tol}")
    _, c0, m, err, nodes, weights = best
    order = np.argsort(nodes)
    return SumOfExponentials(
        alpha=alpha,
        horizon=horizon,
        tol=float(tol),
        nodes=np.ascontiguousarray(nodes[order]),
        weights=np.ascontiguousarray(weights[order]),
        max_rel_error=err,
        step=h,
        n_lumped=m,
        c0=c0,
    )
