"""What every controller shares: gains, the Caputo operators' identity, the model it sees.

A controller is a frozen dataclass (its configuration) with

* ``check(source)``: the rules its fields cannot state (positive definiteness, ...);
* ``build(robot, pose, dt, n_steps) -> Built``: its compiled step (role ``"control"``) and
  the tuple of arrays that step works on, from the *nominal* robot only;
* ``allocates``: True when the step returns the task-space input v (J^T u = v, eq. 25) that the
  allocator turns into drum torques, False when it returns the drum torques u directly.

The step's signature is ``step(data, model, dt, e, edot, xdd_d, out, s)`` (docs/extending.md):
``model`` is the nominal model's tuple (cdprlab.models.planar.M_*), ``out`` receives v (n
values) or u (m values), ``s`` the sliding variable (zeros for controllers without one).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from numba import njit

from cdprlab.config import require_numbers
from cdprlab.core.kernels import JIT_INLINE
from cdprlab.errors import ConfigError
from cdprlab.fractional import METHODS, Caputo, CaputoMethod, OptionError, method_spec
from cdprlab.robot import Robot

#: doc of the controllers' ``fractional_method`` key (its choices are the registry's)
FRACTIONAL_METHOD_DOC = f"Caputo method: {', '.join(METHODS)} (docs/fractional.md)"
FRACTIONAL_OPTIONS_DOC = "the Caputo method's own options, e.g. memory (s) for gl-short, band and order for oustaloup"


def model_jacobian(controller, robot: Robot) -> tuple[bool, np.ndarray]:
    """(constant, J0) of a controller's nominal model: whether it uses the paper's constant J
    (``jacobian = "constant"``, dJ/dt = 0; controllers without the setting do), and J of
    ``robot`` at its ``nominal_pose`` (C-contiguous; used only when constant)."""
    constant = getattr(controller, "jacobian", "constant") == "constant"
    pose = np.asarray(getattr(controller, "nominal_pose", (0.0, 0.0, 0.0)), float)
    return constant, np.ascontiguousarray(robot.jacobian(pose))


def check_jacobian(value: str, source: str) -> None:
    """The controller model's Jacobian setting must be "constant" or "full"."""
    if value not in ("constant", "full"):
        raise ConfigError(source, "controller.jacobian", f'must be "constant" or "full", got {value!r}')


def parse_gain(value, source: str, key: str, positive_definite: bool = True, n: int = 3) -> np.ndarray:
    """A gain given as a scalar, an n-list (diagonal) or an n x n list; checked SPD when asked."""
    try:
        if not isinstance(value, np.ndarray):
            require_numbers(value, source, key)  # numpy would take true or "10" as a number
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(
            source, key, f"expected a number, {n} diagonal entries or a {n}x{n} matrix of numbers, got {value!r}"
        ) from None
    if arr.ndim == 0:
        arr = np.eye(n) * float(arr)
    elif arr.shape == (n,):
        arr = np.diag(arr)
    elif arr.shape != (n, n):
        raise ConfigError(
            source,
            key,
            f"expected a number, {n} diagonal entries or a {n}x{n} matrix, got shape {arr.shape}",
        )
    if not np.all(np.isfinite(arr)):
        raise ConfigError(source, key, "entries must be finite")
    arr = np.ascontiguousarray(arr)
    if positive_definite:
        problem = _spd_problem(arr.tobytes(), n)
        if problem:
            raise ConfigError(source, key, problem)
    return arr


def channel_gains(value, source: str, key: str, n: int = 3) -> np.ndarray:
    """A positive gain per channel, given as a scalar (the same on every channel) or a list of n values.

    Returns shape (n,); a wrong length or a non-positive entry is a ConfigError naming ``key``.
    """
    try:
        if not isinstance(value, np.ndarray):
            require_numbers(value, source, key)
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(source, key, f"expected a number or {n} numbers, got {value!r}") from None
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    elif arr.shape != (n,):
        raise ConfigError(source, key, f"expected a number or {n} numbers (one per channel), got shape {arr.shape}")
    if not np.all(np.isfinite(arr) & (arr > 0.0)):
        raise ConfigError(source, key, f"entries must be finite and positive, got {arr.tolist()}")
    return np.ascontiguousarray(arr)


@functools.lru_cache(maxsize=256)
def _spd_problem(matrix: bytes, n: int = 3) -> str:
    """ "" if the n x n float64 matrix (as bytes) is symmetric positive definite, else the problem
    (memoised: a batch checks the same gains at every run)."""
    arr = np.frombuffer(matrix).reshape(n, n)
    if not np.abs(arr - arr.T).max() <= 1e-12 * max(1.0, np.abs(arr).max()):
        return "must be symmetric"
    eig = np.linalg.eigvalsh(arr)
    if eig.min() <= 0:
        return f"must be positive definite (smallest eigenvalue {eig.min():.4g})"
    return ""


def caputo_method(name: str, options: Any, tolerance: float, source: str = "") -> CaputoMethod:
    """The controller's Caputo method from ``fractional_method``, ``fractional_options`` and ``tolerance``
    (the fast-l1 tolerance, kept as its own key); a ConfigError naming the key otherwise."""
    if name not in METHODS:
        raise ConfigError(source, "controller.fractional_method", f"unknown {name!r} (known: {', '.join(METHODS)})")
    if not isinstance(options, dict):
        raise ConfigError(source, "controller.fractional_options", f"expected a table, got {options!r}")
    opts = dict(options)
    if "tol" in METHODS[name].option_names():
        if "tol" in opts:
            raise ConfigError(source, "controller.fractional_options.tol", "give the tolerance as controller.tolerance")
        opts["tol"] = tolerance
    try:
        return method_spec(name, opts)
    except OptionError as exc:
        key = "controller.tolerance" if exc.key == "tol" else f"controller.fractional_options.{exc.key}"
        raise ConfigError(source, key, exc.problem) from None


def fractional_operator(method: CaputoMethod, alpha: float, dt: float, n_steps: int, n: int = 3) -> Caputo:
    """D^alpha on n channels for a run of ``n_steps`` control steps (the horizon is the method's choice)."""
    return Caputo(alpha, dt, channels=n, method=method, horizon=method.horizon_for(n_steps))


def identity_operator(dt: float, channels: int = 3) -> Caputo:
    """An operator of order 0 (the identity), for controllers without fractional terms."""
    return Caputo(0.0, dt, channels=channels, method="fast-l1")


def scratch(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Three n-vectors of scratch for a controller step."""
    return np.zeros(n), np.zeros(n), np.zeros(n)


@njit(cache=True, error_model="numpy", inline="always")
def matvec(A, x, out):
    """out = A x, each row summed left to right."""
    n = x.shape[0]
    for a in range(n):
        acc = 0.0
        for b in range(n):
            acc += A[a, b] * x[b]
        out[a] = acc


def diagonal_flag(A: np.ndarray) -> float:
    """1.0 when the square gain ``A`` is diagonal (every off-diagonal entry 0), else 0.0 (for :func:`gain_times`)."""
    return 1.0 if not np.any(A - np.diag(np.diag(A))) else 0.0


@njit(cache=True, error_model="numpy", inline="always")
def gain_times(A, diagonal, x, out):
    """out = A x; with ``diagonal`` != 0 (A diagonal, :func:`diagonal_flag`) out_a = A_aa x_a.

    For a diagonal A and finite x the two give the same values: the row sum of :func:`matvec` adds only zeros
    to A_aa x_a (exact), so only the sign of a zero result can differ (0.0 + -0.0 is +0.0). A non-finite x_b
    stays in its channel on the diagonal path (the row sums would turn 0 x_b into NaN on every channel).
    """
    if diagonal != 0.0:
        for a in range(x.shape[0]):
            out[a] = A[a, a] * x[a]
    else:
        matvec(A, x, out)


@njit(cache=True, error_model="numpy", inline="always")
def model_output(Meq, heq, acc, v):
    """v = M_eq_hat acc + h_eq_hat (eq. 33's outer structure)."""
    n = acc.shape[0]
    a = 0
    while a + 3 <= n:  # three rows per pass, so three sums run side by side (each in column order: the same bits)
        t0 = t1 = t2 = 0.0
        for b in range(n):
            x = acc[b]
            t0 += Meq[a, b] * x
            t1 += Meq[a + 1, b] * x
            t2 += Meq[a + 2, b] * x
        v[a] = t0 + heq[a]
        v[a + 1] = t1 + heq[a + 1]
        v[a + 2] = t2 + heq[a + 2]
        a += 3
    for row in range(a, n):
        total = 0.0
        for b in range(n):
            total += Meq[row, b] * acc[b]
        v[row] = total + heq[row]


@njit(**JIT_INLINE)
def constant_torques(data, model, dt, e, edot, xdd_d, out, s):
    """u = the constant torques in ``data[0]`` (no feedback)."""
    u = data[0]
    for i in range(u.shape[0]):
        out[i] = u[i]
    for a in range(s.shape[0]):
        s[a] = 0.0
