"""Cable physics for the true plant: elastic, hefty and Irvine-catenary cables, swivel pulleys, stiffness.

Every model is a compiled scalar kernel (``*_kernel``, numba, no allocation, a status code instead of an
exception) that a plant component calls per cable inside its right-hand side, plus a NumPy wrapper that
broadcasts its arguments, validates them and raises a :class:`~cdprlab.errors.CdprlabError` with a clear
message. The wrapper loops over the kernel: one implementation per equation.

The catenary lives in the vertical plane through the cable's chord (``docs/cables.md``): the platform end
at the origin, x horizontal towards the anchor, z up, s the unstrained arc length from the platform
(s = 0) to the anchor (s = L0). (H, V) is the force the cable exerts on the platform (V > 0 pulls up), so
the tension vector at s is (H, V + w s) and the force on the anchor is -(H, V + w L0). Units: N, m, N/m.
Sources: Irvine, *Cable Structures*, MIT Press 1981 (the elastic catenary); Gouttefarde, Collard, Riehl,
Baradat, ICRA 2012 (the hefty cable); ``/work/shared/field.md`` section 3.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from cdprlab.errors import ConfigError, KinematicsError, WorkspaceError
from cdprlab.jit import NO_RUNTIME
from cdprlab.models.spatial import jacobian_rate_kernel, quat_to_matrix

__all__ = [
    "BAD_INPUT",
    "CABLE_PRESETS",
    "CONVERGED",
    "INFEASIBLE",
    "NOT_CONVERGED",
    "RK4_IMAGINARY_LIMIT",
    "SLACK",
    "SLACK_TENSION",
    "CableData",
    "CatenaryConvergenceError",
    "CatenaryInfo",
    "PULLEY_AUX",
    "PULLEY_COLUMNS",
    "PulleyKinematics",
    "PulleyState",
    "pulley_geometry_kernel",
    "pulley_jacobian_rate",
    "pulley_kinematics",
    "pulley_rate_kernel",
    "pulley_table",
    "catenary_end_forces",
    "catenary_forces",
    "catenary_forces_kernel",
    "catenary_jacobian",
    "catenary_profile",
    "catenary_sag",
    "catenary_span",
    "catenary_span_kernel",
    "catenary_tensions",
    "catenary_unstrained_length",
    "catenary_unstrained_length_kernel",
    "catenary_wrench_kernel",
    "check_rk4_step",
    "elastic_tension",
    "elastic_tension_kernel",
    "hefty_discrepancy",
    "hefty_end_forces",
    "natural_frequencies",
    "platform_stiffness",
    "rk4_amplification",
    "rk4_max_step",
    "rk4_step_ok",
    "sag_compensated_lengths",
    "swivel_pulley",
    "swivel_pulley_kernel",
]

# Status codes the kernels return (the public functions turn 2-4 into exceptions).
CONVERGED = 0  #: solved, the cable is taut (platform-end tension above the slack threshold)
SLACK = 1  #: solved, the platform-end tension is at or below the slack threshold
NOT_CONVERGED = 2  #: Newton stopped without meeting the tolerance
BAD_INPUT = 3  #: a non-physical argument (L0 <= 0, EA <= 0, w < 0, x < 0, NaN ...)
INFEASIBLE = 4  #: no solution exists: no equilibrium, an unreachable tension, a point inside a roller

#: Platform-end tension (N) at or below which a solved cable counts as slack (``SLACK``).
SLACK_TENSION = 1e-6
#: Default relative tolerance of the Newton solvers: |residual| <= tol * (chord + L0) metres.
NEWTON_TOL = 1e-13
#: Default iteration limit of the Newton solvers.
NEWTON_MAX_ITER = 60
#: RK4's stability interval on the imaginary axis is [-2 sqrt(2), 2 sqrt(2)] (Hairer and Wanner,
#: *Solving Ordinary Differential Equations II*, 2nd ed., Springer 1996, Sec. IV.2).
RK4_IMAGINARY_LIMIT = 2.0 * math.sqrt(2.0)

_STATUS_TEXT = {
    NOT_CONVERGED: "Newton did not converge",
    BAD_INPUT: "non-physical input",
    INFEASIBLE: "no solution",
}


class CatenaryConvergenceError(KinematicsError):
    """A catenary solve did not converge or has no solution; the message names the cable's inputs."""


# --------------------------------------------------------------------------------------------------
# Irvine's elastic catenary: closed form, Jacobian, Newton inverse (compiled kernels)
# --------------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _log1p_ratio(y):
    """log1p(y) / y, exact at y = 0 (series below 1e-4, error < 1e-17)."""
    if abs(y) < 1e-4:
        return 1.0 - y * (0.5 - y * (1.0 / 3.0 - 0.25 * y))
    return math.log1p(y) / y


@njit(cache=True, error_model="numpy")
def _asinh_gap(H, V, Vb, Ta, Tb, L0, w):
    """(asinh(Vb / H) - asinh(V / H)) / w for H > 0, Vb = V + w L0, without cancellation as w -> 0.

    Ta, Tb are the end tensions. When V and Vb have one sign the difference is rewritten as a log1p
    of a small quantity (the limit w -> 0 is L0 / T); when they straddle zero (the cable dips below
    its platform end) the two asinh add and nothing cancels.
    """
    if V >= 0.0:
        g = L0 * (1.0 + (V + Vb) / (Ta + Tb)) / (V + Ta)
        return g * _log1p_ratio(w * g)
    if Vb <= 0.0:
        g = L0 * (1.0 - (V + Vb) / (Ta + Tb)) / (Tb - Vb)
        return g * _log1p_ratio(w * g)
    return (math.asinh(Vb / H) - math.asinh(V / H)) / w


@njit(cache=True, error_model="numpy")
def _catenary_eval(H, V, L0, EA, w):
    """Anchor position and flexibility matrix: (x, z, dx/dH, dx/dV = dz/dH, dz/dV) at H > 0.

    Derivatives of the closed form (derived in docs/cables.md); the matrix is symmetric (it is the
    Hessian of the cable's complementary energy) and positive definite for H > 0.
    """
    Vb = V + w * L0
    H2 = H * H
    Ta = math.sqrt(H2 + V * V)  # sqrt, not hypot: forces far below 1e150 N, and it is cheaper
    Tb = math.sqrt(H2 + Vb * Vb)
    S = Ta + Tb
    P = Ta * Tb
    gap = _asinh_gap(H, V, Vb, Ta, Tb, L0, w)
    x = H * L0 / EA + H * gap
    z = V * L0 / EA + 0.5 * w * L0 * L0 / EA + L0 * (V + Vb) / S
    # N = H^2 + Ta Tb - V Vb, rewritten when V Vb >= 0 because Ta Tb - V Vb cancels for small H.
    VVb = V * Vb
    if VVb >= 0.0:
        N = H2 * (1.0 + (H2 + V * V + Vb * Vb) / (P + VVb))
    else:
        N = H2 + P - VVb
    q = L0 / (S * P)
    dxdH = L0 / EA + gap - q * N
    dxdV = -H * q * (V + Vb)
    dzdV = L0 / EA + q * N
    return x, z, dxdH, dxdV, dzdV


@njit(cache=True, error_model="numpy")
def catenary_span_kernel(H, V, L0, EA, w):
    """Compiled closed form of :func:`catenary_span` for one cable: returns (x, z) in m.

    NaN for non-physical input (H < 0, L0 <= 0, EA <= 0, w < 0) or for the undefined massless
    tension-free cable (H = V = w = 0). ``EA = inf`` is the inextensible catenary.
    """
    if not (H >= 0.0 and L0 > 0.0 and EA > 0.0 and w >= 0.0 and math.isfinite(V) and math.isfinite(H)):
        return math.nan, math.nan
    Vb = V + w * L0
    Ta = math.sqrt(H * H + V * V)
    Tb = math.sqrt(H * H + Vb * Vb)
    if Ta + Tb == 0.0:
        return math.nan, math.nan
    x = 0.0
    if H > 0.0:
        x = H * L0 / EA + H * _asinh_gap(H, V, Vb, Ta, Tb, L0, w)
    z = V * L0 / EA + 0.5 * w * L0 * L0 / EA + L0 * (V + Vb) / (Ta + Tb)
    return x, z


@njit(cache=True, error_model="numpy")
def _residual(H, V, L0, EA, w, x, z):
    xs, zs = catenary_span_kernel(H, V, L0, EA, w)
    return math.hypot(xs - x, zs - z)


@njit(cache=True, error_model="numpy")
def _vertical_forces(z, L0, EA, w, slack_tension):
    """Vertical cable (x = 0, H = 0): z(V) is piecewise linear and increasing, so it inverts exactly.

    Regimes: V >= 0 (taut, anchor above), -w L0 <= V <= 0 (the cable hangs folded between its ends),
    V <= -w L0 (taut, anchor below).
    """
    k = L0 / EA
    zc = 0.5 * w * L0 * L0 / EA
    z_top = zc + L0
    z_bot = -k * w * L0 + zc - L0
    if z > z_top:
        if k == 0.0:
            return 0.0, math.nan, 0, INFEASIBLE  # an inextensible cable shorter than the distance
        V = (z - z_top) / k
    elif z >= z_bot:
        if w == 0.0:
            return 0.0, 0.0, 0, SLACK  # a massless cable between closer points carries nothing
        V = (z - zc - L0) / (k + 2.0 / w)
    else:
        if k == 0.0:
            return 0.0, math.nan, 0, INFEASIBLE
        V = (z - zc + L0) / k
    if abs(V) <= slack_tension:
        return 0.0, V, 0, SLACK
    return 0.0, V, 0, CONVERGED


@njit(cache=True, error_model="numpy")
def _newton(x, z, L0, EA, w, H, V, atol, max_iter):
    """Damped Newton on (H, V) from (H, V); returns (H, V, iterations, converged).

    Converged when the anchor residual r is <= atol, or when the next full step is predicted to leave
    less than atol / 100. The prediction K r_k^2 uses K = r_k / r_(k-1)^2, the larger of its last two
    measurements on full steps, and is trusted only when r fell at least 1000-fold in the last step
    (the quadratic regime); it saves the evaluation that would only confirm convergence.
    """
    xs, zs, a, b, d = _catenary_eval(H, V, L0, EA, w)
    rx = xs - x
    rz = zs - z
    r = math.sqrt(rx * rx + rz * rz)
    K = -1.0  # quadratic constant of the last full step; < 0: not measured
    K_prev = -1.0
    r_prev = math.inf
    for it in range(1, max_iter + 1):
        if r <= atol:
            return H, V, it - 1, True
        det = a * d - b * b
        if not (det > 0.0) or not math.isfinite(det):
            return H, V, it, False
        dH = -(d * rx - b * rz) / det
        dV = -(-b * rx + a * rz) / det
        alpha = 1.0
        # H must stay positive (x >= 0 side); shrink the step so H loses at most 90 %.
        if H + dH <= 0.1 * H:
            alpha = 0.9 * H / -dH
        elif K_prev >= 0.0 and r <= 1e-3 * r_prev and max(K, K_prev) * r * r <= 0.01 * atol:
            return H + dH, V + dV, it, True
        accepted = False
        for _ in range(60):
            Hn = H + alpha * dH
            Vn = V + alpha * dV
            xs, zs, a, b, d = _catenary_eval(Hn, Vn, L0, EA, w)
            rxn = xs - x
            rzn = zs - z
            rn = math.sqrt(rxn * rxn + rzn * rzn)
            if math.isfinite(rn) and (rn <= (1.0 - 1e-4 * alpha) * r or rn <= atol):
                accepted = True
                break
            alpha *= 0.5
        if not accepted:
            return H, V, it, False
        if alpha == 1.0:
            K_prev = K
            K = rn / (r * r)
        else:
            K = -1.0
            K_prev = -1.0
        r_prev = r
        H = Hn
        V = Vn
        rx = rxn
        rz = rzn
        r = rn
    return H, V, max_iter, r <= atol


@njit(cache=True, error_model="numpy")
def _parabolic_tension(c, x, L0, EA, w):
    """Chord tension of the elastic parabola (Irvine 1981): L0 (1 + T / EA) - c = w^2 x^2 c / (24 T^2).

    The straight elastic chord corrected by the length its small sag takes up; the left side minus
    the right is increasing and concave in T, so Newton from a lower bound climbs monotonically.
    Returns -1 when no positive root exists (an inextensible cable no longer than its chord).
    """
    a = w * w * x * x * c / 24.0
    k = L0 / EA
    d = L0 - c
    if d <= 0.0:
        if k == 0.0:
            return -1.0
        T = max(-d / k, np.cbrt(a / k))  # both are lower bounds here
    else:
        T = math.sqrt(a / d)  # an upper bound; the first step lands below the root
        if k > 0.0:
            T = min(T, np.cbrt(a / k))
    for _ in range(50):
        g = k * T + d - a / (T * T)
        gp = k + 2.0 * a / (T * T * T)
        Tn = T - g / gp
        if Tn <= 0.1 * T:
            Tn = 0.1 * T
        if abs(Tn - T) <= 1e-6 * T:  # a guess: Newton on the catenary does the rest
            return Tn
        T = Tn
    return T


@njit(cache=True, error_model="numpy")
def catenary_forces_kernel(x, z, L0, EA, w, H0, V0, tol, max_iter, slack_tension):
    """Compiled inverse of the catenary for one cable: returns (H, V, iterations, status).

    Parameters are those of :func:`catenary_forces`; ``H0 > 0`` (finite ``V0``) warm-starts Newton from
    (H0, V0), otherwise the cold guess is the straight elastic chord (tension along the chord, half the
    weight taken off V) with its tension from Irvine's elastic parabola, L0 (1 + T / EA) - c =
    w^2 x^2 c / (24 T^2) (the chord's elastic tension EA (c - L0) / L0 corrected for the length the sag
    takes up), when that sag is small (w x < T); else the inextensible catenary guess of Peyrot and
    Goulois (J. Struct. Div. ASCE 105, 1979). Status: ``CONVERGED``,
    ``SLACK`` (solved, platform-end tension <= ``slack_tension``), ``NOT_CONVERGED``, ``BAD_INPUT``.
    A failed warm start is retried cold, a failed straight guess from the catenary guess.
    """
    ok = (
        x >= 0.0
        and L0 > 0.0
        and EA > 0.0
        and w >= 0.0
        and math.isfinite(x)
        and math.isfinite(z)
        and math.isfinite(L0)
        and math.isfinite(w)
    )
    if not ok:
        return math.nan, math.nan, 0, BAD_INPUT
    c = math.sqrt(x * x + z * z)
    if w == 0.0:
        # Massless: the straight elastic chord is the exact solution; a negative tension means slack.
        if not math.isfinite(EA) or c == 0.0:
            return math.nan, math.nan, 0, BAD_INPUT  # tension not determined by the geometry
        T = EA * (c - L0) / L0
        if T <= slack_tension:
            return 0.0, 0.0, 0, SLACK
        return T * x / c, T * z / c, 0, CONVERGED
    if not math.isfinite(EA) and c >= L0:
        return math.nan, math.nan, 0, INFEASIBLE  # an inextensible heavy cable must sag: no equilibrium
    if x == 0.0:
        return _vertical_forces(z, L0, EA, w, slack_tension)
    atol = tol * (c + L0)
    W = w * L0
    total = 0
    for attempt in range(3):
        if attempt == 0:
            if not (H0 > 0.0 and math.isfinite(H0) and math.isfinite(V0)):
                continue
            H = H0
            V = V0
        elif attempt == 1:
            # the straight elastic chord, its tension corrected for the sag (small sag only)
            T = _parabolic_tension(c, x, L0, EA, w)
            if not (T > 0.0 and w * x < T):
                continue
            H = T * x / c
            V = T * z / c - 0.5 * W
        else:
            if L0 > c:
                lam = math.sqrt(3.0 * ((L0 * L0 - z * z) / (x * x) - 1.0))
            else:
                lam = 0.2
            H = w * x / (2.0 * lam)
            V = 0.5 * w * (z / math.tanh(lam) - L0)
        H, V, it, conv = _newton(x, z, L0, EA, w, H, V, atol, max_iter)
        total += it
        if conv:
            T = math.sqrt(H * H + V * V)
            return H, V, total, SLACK if T <= slack_tension else CONVERGED
    return H, V, total, NOT_CONVERGED


@njit(cache=True, error_model="numpy")
def _span_loop(H, V, L0, EA, w, x, z):
    for i in range(H.size):
        x[i], z[i] = catenary_span_kernel(H[i], V[i], L0[i], EA[i], w[i])


@njit(cache=True, error_model="numpy")
def _jacobian_loop(H, V, L0, EA, w, out):
    for i in range(H.size):
        _, _, a, b, d = _catenary_eval(H[i], V[i], L0[i], EA[i], w[i])
        out[i, 0, 0] = a
        out[i, 0, 1] = b
        out[i, 1, 0] = b
        out[i, 1, 1] = d


@njit(cache=True, error_model="numpy")
def _forces_loop(x, z, L0, EA, w, H0, V0, tol, max_iter, slack_tension, H, V, iters, status):
    for i in range(x.size):
        H[i], V[i], iters[i], status[i] = catenary_forces_kernel(
            x[i], z[i], L0[i], EA[i], w[i], H0[i], V0[i], tol, max_iter, slack_tension
        )


def _flat(*arrays: Any) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Broadcast to one shape and return (shape, contiguous float64 1-D copies)."""
    b = np.broadcast_arrays(*[np.asarray(a, dtype=np.float64) for a in arrays])
    shape = b[0].shape
    return shape, [np.array(a, dtype=np.float64, order="C").ravel() for a in b]


def _out(arr: np.ndarray, shape: tuple[int, ...]) -> Any:
    arr = arr.reshape(shape)
    return float(arr) if arr.ndim == 0 else arr


def _check(name: str, values: np.ndarray, test: Any, what: str, source: str) -> None:
    bad = ~test(values)
    if np.any(bad):
        first = values.ravel()[np.flatnonzero(bad.ravel())[0]]
        raise ConfigError(source, name, f"must be {what}, got {first.item()!r}")


def _check_cable(L0: np.ndarray, EA: np.ndarray, w: np.ndarray, source: str) -> None:
    _check("L0", L0, lambda v: np.isfinite(v) & (v > 0), "a finite length > 0 m", source)
    _check("EA", EA, lambda v: ~np.isnan(v) & (v > 0), "> 0 N (inf for an inextensible cable)", source)
    _check("w", w, lambda v: np.isfinite(v) & (v >= 0), "a finite weight per length >= 0 N/m", source)


def catenary_span(H: Any, V: Any, L0: Any, EA: Any, w: Any) -> tuple[Any, Any]:
    """Anchor position of an elastic catenary for a given platform-end force (Irvine's closed form).

    Frame of ``docs/cables.md``: platform end at the origin, x horizontal towards the anchor, z up.

        x = H L0 / EA + (H / w) [asinh((V + w L0) / H) - asinh(V / H)]
        z = V L0 / EA + w L0^2 / (2 EA) + (1 / w) [sqrt(H^2 + (V + w L0)^2) - sqrt(H^2 + V^2)]

    evaluated without cancellation (the limit w -> 0 is the straight elastic cable).

    Parameters
    ----------
    H : array_like
        Horizontal force of the cable on the platform, N, >= 0 (towards the anchor). H = 0 is the
        vertical cable (x = 0).
    V : array_like
        Vertical force of the cable on the platform, N (> 0 pulls up).
    L0 : array_like
        Unstrained length, m, > 0.
    EA : array_like
        Axial stiffness, N, > 0 (``inf``: inextensible).
    w : array_like
        Weight per unstrained length, N/m, >= 0.

    Returns
    -------
    x, z : float or ndarray
        Anchor position relative to the platform end, m, shape of the broadcast arguments.

    Raises
    ------
    ConfigError
        A non-physical argument (names it), or H = V = w = 0 (a massless slack cable has no shape).
    """
    src = "cdprlab.cables.catenary_span"
    shape, (H_, V_, L0_, EA_, w_) = _flat(H, V, L0, EA, w)
    _check("H", H_, lambda v: np.isfinite(v) & (v >= 0), "a finite force >= 0 N", src)
    _check("V", V_, np.isfinite, "a finite force in N", src)
    _check_cable(L0_, EA_, w_, src)
    if np.any((H_ == 0) & (V_ == 0) & (w_ == 0)):
        raise ConfigError(src, "H", "H = V = 0 with w = 0: a massless slack cable has no defined shape")
    x = np.empty_like(H_)
    z = np.empty_like(H_)
    _span_loop(H_, V_, L0_, EA_, w_, x, z)
    return _out(x, shape), _out(z, shape)


def catenary_jacobian(H: Any, V: Any, L0: Any, EA: Any, w: Any) -> np.ndarray:
    """Flexibility matrix d(x, z)/d(H, V) of :func:`catenary_span` (analytic).

    Parameters
    ----------
    H, V, L0, EA, w : array_like
        As in :func:`catenary_span`, with H > 0.

    Returns
    -------
    ndarray, shape (..., 2, 2)
        [[dx/dH, dx/dV], [dz/dH, dz/dV]] in m/N; symmetric, positive definite.
    """
    src = "cdprlab.cables.catenary_jacobian"
    shape, (H_, V_, L0_, EA_, w_) = _flat(H, V, L0, EA, w)
    _check("H", H_, lambda v: np.isfinite(v) & (v > 0), "a finite force > 0 N", src)
    _check("V", V_, np.isfinite, "a finite force in N", src)
    _check_cable(L0_, EA_, w_, src)
    out = np.empty((H_.size, 2, 2))
    _jacobian_loop(H_, V_, L0_, EA_, w_, out)
    return out.reshape(*shape, 2, 2)


class CatenaryInfo(NamedTuple):
    """What a catenary solve found besides (H, V); arrays shaped like the inputs."""

    slack: Any  #: bool: the platform-end tension is at or below ``slack_tension``
    iterations: Any  #: Newton iterations (0 for the closed-form vertical and massless cases)
    tension_platform: Any  #: sqrt(H^2 + V^2), N
    tension_anchor: Any  #: sqrt(H^2 + (V + w L0)^2), N


def catenary_forces(
    x: Any,
    z: Any,
    L0: Any,
    EA: Any,
    w: Any,
    *,
    guess: tuple[Any, Any] | None = None,
    tol: float = NEWTON_TOL,
    max_iter: int = NEWTON_MAX_ITER,
    slack_tension: float = SLACK_TENSION,
    full_output: bool = False,
) -> Any:
    """Platform-end force (H, V) of an elastic catenary whose anchor is at (x, z): the inverse problem.

    Damped Newton on the closed form of :func:`catenary_span` with its analytic Jacobian, from the
    straight elastic chord with its tension corrected for the sag (or a warm start); details in
    :func:`catenary_forces_kernel`. The vertical cable (x = 0) and the massless cable (w = 0) are solved
    exactly. Slackness comes out of the solution: a cable is slack when its platform-end
    tension is at or below ``slack_tension``; a heavy cable between two points always hangs with some
    tension, even when L0 equals the chord. A massless slack cable returns H = V = 0 with ``slack``.

    Parameters
    ----------
    x : array_like
        Horizontal distance from the platform point to the anchor, m, >= 0.
    z : array_like
        Height of the anchor above the platform point, m.
    L0, EA, w : array_like
        Unstrained length (m), axial stiffness (N, ``inf`` allowed when w > 0), weight per length (N/m).
    guess : (H0, V0), optional
        Warm start (e.g. the previous step's solution), N; entries with H0 <= 0 start cold.
    tol : float
        Convergence: |anchor residual| <= tol * (chord + L0) m.
    max_iter : int
        Newton iterations per attempt.
    slack_tension : float
        Threshold of the slack flag, N.
    full_output : bool
        Also return a :class:`CatenaryInfo`.

    Returns
    -------
    H, V : float or ndarray
        Force of the cable on the platform, N, shape of the broadcast inputs.
    info : CatenaryInfo
        Only with ``full_output=True``.

    Raises
    ------
    ConfigError
        A non-physical argument (names it).
    CatenaryConvergenceError
        Newton did not converge, or no equilibrium exists (an inextensible cable no longer than
        its chord); the message gives the first failing cable's inputs.
    """
    src = "cdprlab.cables.catenary_forces"
    H0, V0 = (-1.0, 0.0) if guess is None else guess
    shape, (x_, z_, L0_, EA_, w_, H0_, V0_) = _flat(x, z, L0, EA, w, H0, V0)
    _check("x", x_, lambda v: np.isfinite(v) & (v >= 0), "a finite distance >= 0 m", src)
    _check("z", z_, np.isfinite, "a finite height in m", src)
    _check_cable(L0_, EA_, w_, src)
    if np.any((w_ == 0) & ~np.isfinite(EA_)):
        raise ConfigError(src, "EA", "a massless inextensible cable (w = 0, EA = inf) has no determined tension")
    n = x_.size
    H = np.empty(n)
    V = np.empty(n)
    iters = np.empty(n, dtype=np.int64)
    status = np.empty(n, dtype=np.int64)
    _forces_loop(x_, z_, L0_, EA_, w_, H0_, V0_, float(tol), int(max_iter), float(slack_tension), H, V, iters, status)
    bad = (status != CONVERGED) & (status != SLACK)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise CatenaryConvergenceError(
            f"{src}: {_STATUS_TEXT.get(int(status[i]), 'failure')} for cable {i} of {n} "
            f"(x = {x_[i].item()!r} m, z = {z_[i].item()!r} m, L0 = {L0_[i].item()!r} m, "
            f"EA = {EA_[i].item()!r} N, w = {w_[i].item()!r} N/m) "
            f"after {int(iters[i])} iterations: "
            + (
                "no equilibrium exists (an inextensible heavy cable no longer than its chord)"
                if status[i] == INFEASIBLE
                else "no equilibrium found"
            )
        )
    if not full_output:
        return _out(H, shape), _out(V, shape)
    Ta = np.hypot(H, V)
    Tb = np.hypot(H, V + w_ * L0_)
    info = CatenaryInfo(
        slack=_out(status == SLACK, shape) if shape else bool(status[0] == SLACK),
        iterations=_out(iters, shape) if shape else int(iters[0]),
        tension_platform=_out(Ta, shape),
        tension_anchor=_out(Tb, shape),
    )
    return _out(H, shape), _out(V, shape), info


def catenary_tensions(H: Any, V: Any, L0: Any, w: Any) -> tuple[Any, Any]:
    """Cable tension at the platform end and at the anchor end.

    Parameters
    ----------
    H, V : array_like
        Platform-end force, N.
    L0, w : array_like
        Unstrained length (m) and weight per length (N/m).

    Returns
    -------
    T_platform, T_anchor : float or ndarray
        sqrt(H^2 + V^2) and sqrt(H^2 + (V + w L0)^2), N. The tension along the cable is
        sqrt(H^2 + (V + w s)^2) (:func:`catenary_profile`).
    """
    H_, V_, L0_, w_ = (np.asarray(a, dtype=np.float64) for a in (H, V, L0, w))
    Ta = np.hypot(H_, V_)
    Tb = np.hypot(H_, V_ + w_ * L0_)
    return (float(Ta), float(Tb)) if Ta.ndim == 0 and Tb.ndim == 0 else (Ta, Tb)


def catenary_profile(H: float, V: float, L0: float, EA: float, w: float, s: Any) -> tuple[Any, Any, Any]:
    """Points and tension of one catenary at unstrained arc lengths s from the platform end.

    The closed form of :func:`catenary_span` with L0 replaced by s (the part of the cable between the
    platform and s is itself an elastic catenary with the same platform-end force).

    Parameters
    ----------
    H, V, L0, EA, w : float
        One cable, as in :func:`catenary_span`.
    s : array_like
        Arc lengths in [0, L0], m.

    Returns
    -------
    x, z, T : ndarray
        Position (m, frame of :func:`catenary_span`) and tension (N) at each s, shape of s.
    """
    s_ = np.asarray(s, dtype=np.float64)
    if np.any((s_ < 0) | (s_ > L0)):
        raise ConfigError("cdprlab.cables.catenary_profile", "s", f"must lie in [0, L0 = {L0}] m")
    x = np.zeros_like(s_)
    z = np.zeros_like(s_)
    pos = s_ > 0
    if np.any(pos):
        xp, zp = catenary_span(H, V, s_[pos], EA, w)
        x[pos] = xp
        z[pos] = zp
    return x, z, np.hypot(H, V + w * s_)


@njit(cache=True, error_model="numpy")
def _sag_kernel(H, V, L0, EA, w):
    """Largest vertical distance from the chord down to the cable, m (0 for w = 0 or H = 0)."""
    if w == 0.0 or H == 0.0:
        return 0.0
    xA, zA = catenary_span_kernel(H, V, L0, EA, w)
    slope = zA / xA
    s = (H * slope - V) / w  # where the cable is parallel to the chord
    s = min(max(s, 0.0), L0)
    if s == 0.0:
        return 0.0
    xs, zs = catenary_span_kernel(H, V, s, EA, w)
    return slope * xs - zs


@njit(cache=True, error_model="numpy")
def _sag_loop(H, V, L0, EA, w, out):
    for i in range(H.size):
        out[i] = _sag_kernel(H[i], V[i], L0[i], EA[i], w[i])


def catenary_sag(H: Any, V: Any, L0: Any, EA: Any, w: Any, *, normal: bool = False) -> Any:
    """Sag of an elastic catenary: the largest vertical distance from the chord down to the cable.

    Found where the cable runs parallel to its chord, (V + w s*) / H = z_A / x_A (clipped to the
    cable); about w x^2 / (8 H) for a shallow cable. The distance normal to the chord is largest at
    the same point and equals the vertical one times x_A / chord (``normal=True``); use it for steep
    cables, whose vertical sag grows without bound as the chord turns vertical.

    Parameters
    ----------
    H, V, L0, EA, w : array_like
        As in :func:`catenary_span`.
    normal : bool
        Measure normal to the chord instead of vertically.

    Returns
    -------
    float or ndarray
        Sag in m (>= 0; 0 for a massless or vertical cable).
    """
    src = "cdprlab.cables.catenary_sag"
    shape, (H_, V_, L0_, EA_, w_) = _flat(H, V, L0, EA, w)
    _check("H", H_, lambda v: np.isfinite(v) & (v >= 0), "a finite force >= 0 N", src)
    _check_cable(L0_, EA_, w_, src)
    out = np.empty_like(H_)
    _sag_loop(H_, V_, L0_, EA_, w_, out)
    if normal:
        x, z = catenary_span(H_, V_, L0_, EA_, w_)
        c = np.hypot(x, z)
        out = np.divide(out * x, c, out=np.zeros_like(out), where=c > 0)
    return _out(out, shape)


# --------------------------------------------------------------------------------------------------
# 3-D end forces of a catenary cable between an anchor a and a platform point B
# --------------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def catenary_end_forces_kernel(a, B, up, L0, EA, w, H0, V0, tol, max_iter, slack_tension, f_platform, f_anchor):
    """Compiled 3-D end forces of one catenary cable; returns (H, V, iterations, status).

    a, B, up: (3,) anchor, platform point (base frame, m) and the unit vertical (against gravity);
    f_platform, f_anchor: (3,) outputs, N: H x_hat + V up on the platform and -H x_hat - (V + w L0) up
    on the anchor, x_hat the horizontal unit vector from B towards a. Nothing is allocated.
    """
    d0 = a[0] - B[0]
    d1 = a[1] - B[1]
    d2 = a[2] - B[2]
    z = d0 * up[0] + d1 * up[1] + d2 * up[2]
    h0 = d0 - z * up[0]
    h1 = d1 - z * up[1]
    h2 = d2 - z * up[2]
    x = math.sqrt(h0 * h0 + h1 * h1 + h2 * h2)
    H, V, it, st = catenary_forces_kernel(x, z, L0, EA, w, H0, V0, tol, max_iter, slack_tension)
    if x > 0.0:
        h0 /= x
        h1 /= x
        h2 /= x
    Vb = V + w * L0
    f_platform[0] = H * h0 + V * up[0]
    f_platform[1] = H * h1 + V * up[1]
    f_platform[2] = H * h2 + V * up[2]
    f_anchor[0] = -H * h0 - Vb * up[0]
    f_anchor[1] = -H * h1 - Vb * up[1]
    f_anchor[2] = -H * h2 - Vb * up[2]
    return H, V, it, st


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def catenary_wrench_kernel(
    anchors, points, origin, up, L0, EA, w, H_guess, V_guess, tol, max_iter, slack_tension, f_platform, scratch, wrench
):
    """Compiled wrench of m catenary cables on the platform: what a plant calls per RK4 stage.

    anchors, points: (m, 3) a_i and the platform points B_i in the base frame (m); origin: (3,) the point
    the moments are taken about (the platform origin p); up: (3,) unit vertical; L0, EA, w: (m,) per
    cable; H_guess, V_guess: (m,) warm starts, overwritten with the solutions (H <= 0: cold start);
    f_platform: (m, 3) out, each cable's force on the platform (N); scratch: (3,); wrench: (6,) out,
    [sum f_i ; sum (B_i - origin) x f_i] (N, N m). Returns the number of slack cables, or -(i + 1)
    when cable i has no solution or did not converge (its status is then in H_guess[i] = NaN).
    """
    for k in range(6):
        wrench[k] = 0.0
    slack = 0
    for i in range(anchors.shape[0]):
        fp = f_platform[i]
        H, V, _, st = catenary_end_forces_kernel(
            anchors[i],
            points[i],
            up,
            L0[i],
            EA[i],
            w[i],
            H_guess[i],
            V_guess[i],
            tol,
            max_iter,
            slack_tension,
            fp,
            scratch,
        )
        if st != CONVERGED and st != SLACK:
            H_guess[i] = math.nan
            return -(i + 1)
        if st == SLACK:
            slack += 1
        H_guess[i] = H
        V_guess[i] = V
        r0 = points[i, 0] - origin[0]
        r1 = points[i, 1] - origin[1]
        r2 = points[i, 2] - origin[2]
        wrench[0] += fp[0]
        wrench[1] += fp[1]
        wrench[2] += fp[2]
        wrench[3] += r1 * fp[2] - r2 * fp[1]
        wrench[4] += r2 * fp[0] - r0 * fp[2]
        wrench[5] += r0 * fp[1] - r1 * fp[0]
    return slack


@njit(cache=True, error_model="numpy")
def _end_forces_loop(a, B, up, L0, EA, w, tol, max_iter, slack_tension, fp, fa, status):
    for i in range(a.shape[0]):
        _, _, _, status[i] = catenary_end_forces_kernel(
            a[i], B[i], up, L0[i], EA[i], w[i], -1.0, 0.0, tol, max_iter, slack_tension, fp[i], fa[i]
        )


def _unit_up(up: Any, src: str) -> np.ndarray:
    u = np.asarray(up, dtype=np.float64)
    if u.shape != (3,) or not np.all(np.isfinite(u)) or np.linalg.norm(u) == 0:
        raise ConfigError(src, "up", f"must be a non-zero 3-vector, got {up!r}")
    return np.ascontiguousarray(u / np.linalg.norm(u))


def _points(anchor: Any, point: Any, *scalars: Any) -> tuple[tuple[int, ...], np.ndarray, np.ndarray, list[np.ndarray]]:
    a = np.asarray(anchor, dtype=np.float64)
    B = np.asarray(point, dtype=np.float64)
    if a.shape[-1:] != (3,) or B.shape[-1:] != (3,):
        raise ConfigError("cdprlab.cables", "anchor/point", "must have shape (..., 3)")
    lead = np.broadcast_shapes(a.shape[:-1], B.shape[:-1], *(np.shape(s) for s in scalars))
    a2 = np.ascontiguousarray(np.broadcast_to(a, (*lead, 3))).reshape(-1, 3)
    B2 = np.ascontiguousarray(np.broadcast_to(B, (*lead, 3))).reshape(-1, 3)
    flat = [np.ascontiguousarray(np.broadcast_to(np.asarray(s, dtype=np.float64), lead)).ravel() for s in scalars]
    return lead, a2, B2, flat


def catenary_end_forces(
    anchor: Any,
    point: Any,
    L0: Any,
    EA: Any,
    w: Any,
    up: Any = (0.0, 0.0, 1.0),
    *,
    tol: float = NEWTON_TOL,
    max_iter: int = NEWTON_MAX_ITER,
    slack_tension: float = SLACK_TENSION,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forces of catenary cables on the platform and on the anchors, as 3-D vectors.

    The cable lies in the vertical plane through B and a; the force on the platform is
    H x_hat + V up (not tension times the chord direction: sag turns it), the force on the anchor
    -H x_hat - (V + w L0) up, so the two plus the weight w L0 balance.

    Parameters
    ----------
    anchor, point : array_like, shape (..., 3)
        Anchor a_i and platform point B_i in the base frame, m.
    L0, EA, w : array_like, shape (...)
        Unstrained length (m), axial stiffness (N), weight per length (N/m) per cable.
    up : array_like, shape (3,)
        The vertical, against gravity (default +z of the base frame).
    tol, max_iter, slack_tension
        As in :func:`catenary_forces`.

    Returns
    -------
    f_platform, f_anchor : ndarray, shape (..., 3)
        N.
    slack : ndarray of bool, shape (...)

    Raises
    ------
    ConfigError, CatenaryConvergenceError
        As :func:`catenary_forces`.
    """
    src = "cdprlab.cables.catenary_end_forces"
    upv = _unit_up(up, src)
    lead, a2, B2, (L0_, EA_, w_) = _points(anchor, point, L0, EA, w)
    _check_cable(L0_, EA_, w_, src)
    n = a2.shape[0]
    fp = np.empty((n, 3))
    fa = np.empty((n, 3))
    status = np.empty(n, dtype=np.int64)
    _end_forces_loop(a2, B2, upv, L0_, EA_, w_, float(tol), int(max_iter), float(slack_tension), fp, fa, status)
    bad = (status != CONVERGED) & (status != SLACK)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise CatenaryConvergenceError(
            f"{src}: {_STATUS_TEXT.get(int(status[i]), 'failure')} for cable {i} of {n} "
            f"(anchor {a2[i].tolist()}, point {B2[i].tolist()}, L0 = {L0_[i].item()!r} m, EA = {EA_[i].item()!r} N, "
            f"w = {w_[i].item()!r} N/m): "
            + (
                "no equilibrium exists (an inextensible heavy cable no longer than its chord)"
                if status[i] == INFEASIBLE
                else "no equilibrium found"
            )
        )
    return fp.reshape(*lead, 3), fa.reshape(*lead, 3), (status == SLACK).reshape(lead)


# --------------------------------------------------------------------------------------------------
# Inverse kinematics with sag: the unstrained length that gives a platform-end tension
# --------------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def catenary_unstrained_length_kernel(x, z, T, EA, w, tol, max_iter):
    """Compiled inverse kinematics with sag: returns (L0, H, V, iterations, status).

    Finds the unstrained length L0 and the platform-end force (H, V) = T (cos phi, sin phi) of the
    catenary whose anchor is at (x, z): a damped 2x2 Newton on (phi, L0) with the analytic derivatives
    d(x, z)/dL0 = (H, V + w L0) (1 / EA + 1 / T_anchor). Vertical cables (x = 0) are solved in closed
    form. Status ``INFEASIBLE``: no length gives this tension (e.g. the platform sits above the anchor
    and T is below the weight of the cable hanging from it).
    """
    if not (x >= 0.0 and T > 0.0 and EA > 0.0 and w >= 0.0 and math.isfinite(x) and math.isfinite(z)):
        return math.nan, math.nan, math.nan, 0, BAD_INPUT
    if not (math.isfinite(T) and math.isfinite(w)):
        return math.nan, math.nan, math.nan, 0, BAD_INPUT
    c = math.sqrt(x * x + z * z)
    if c == 0.0:
        return math.nan, math.nan, math.nan, 0, BAD_INPUT
    e = 1.0 + T / EA
    if x == 0.0:
        k = w / EA
        if z > 0.0:  # anchor above: V = T, z = e L0 + k L0^2 / 2
            L0 = 2.0 * z / (e + math.sqrt(e * e + 2.0 * k * z))
            return L0, 0.0, T, 0, CONVERGED
        disc = e * e + 2.0 * k * z  # anchor below: V = -T, |z| = e L0 - k L0^2 / 2, needs w L0 <= T
        if disc < 0.0:
            return math.nan, math.nan, math.nan, 0, INFEASIBLE
        L0 = -2.0 * z / (e + math.sqrt(disc))
        if w * L0 > T:
            return math.nan, math.nan, math.nan, 0, INFEASIBLE
        return L0, 0.0, -T, 0, CONVERGED
    atol = tol * 2.0 * c
    # Start: hefty guess (chord direction with half the weight taken off V), chord shortened by stretch.
    th = math.atan2(z, x)
    phi = math.atan2(T * math.sin(th) - 0.5 * w * c, T * math.cos(th))
    L0 = c / e
    H = T * math.cos(phi)
    V = T * math.sin(phi)
    xs, zs, a, b, d = _catenary_eval(H, V, L0, EA, w)
    rx = xs - x
    rz = zs - z
    r = math.sqrt(rx * rx + rz * rz)
    for it in range(1, max_iter + 1):
        if r <= atol:
            return L0, H, V, it - 1, CONVERGED
        Tb = math.hypot(H, V + w * L0)
        g = 1.0 / EA + 1.0 / Tb
        j11 = -V * a + H * b  # dx/dphi
        j21 = -V * b + H * d  # dz/dphi
        j12 = H * g  # dx/dL0
        j22 = (V + w * L0) * g  # dz/dL0
        det = j11 * j22 - j12 * j21
        if det == 0.0 or not math.isfinite(det):
            return L0, H, V, it, NOT_CONVERGED
        dphi = -(j22 * rx - j12 * rz) / det
        dL = -(-j21 * rx + j11 * rz) / det
        alpha = 1.0
        if L0 + dL <= 0.1 * L0:
            alpha = 0.9 * L0 / -dL
        lim = 0.5 * math.pi - abs(phi)
        if abs(alpha * dphi) > 0.9 * lim:
            alpha = 0.9 * lim / abs(dphi)  # H = T cos(phi) stays positive
        accepted = False
        for _ in range(60):
            phin = phi + alpha * dphi
            Ln = L0 + alpha * dL
            Hn = T * math.cos(phin)
            Vn = T * math.sin(phin)
            xs, zs, a, b, d = _catenary_eval(Hn, Vn, Ln, EA, w)
            rxn = xs - x
            rzn = zs - z
            rn = math.sqrt(rxn * rxn + rzn * rzn)
            if math.isfinite(rn) and (rn <= (1.0 - 1e-4 * alpha) * r or rn <= atol):
                accepted = True
                break
            alpha *= 0.5
        if not accepted:
            return L0, H, V, it, INFEASIBLE
        phi = phin
        L0 = Ln
        H = Hn
        V = Vn
        rx = rxn
        rz = rzn
        r = rn
    if r <= atol:
        return L0, H, V, max_iter, CONVERGED
    return L0, H, V, max_iter, NOT_CONVERGED


@njit(cache=True, error_model="numpy")
def _length_loop(x, z, T, EA, w, tol, max_iter, L0, H, V, iters, status):
    for i in range(x.size):
        L0[i], H[i], V[i], iters[i], status[i] = catenary_unstrained_length_kernel(
            x[i], z[i], T[i], EA[i], w[i], tol, max_iter
        )


def catenary_unstrained_length(
    x: Any, z: Any, tension: Any, EA: Any, w: Any, *, tol: float = NEWTON_TOL, max_iter: int = NEWTON_MAX_ITER
) -> tuple[Any, Any, Any]:
    """Unstrained length that makes a catenary pull the platform with a given tension (sag IK).

    Solves catenary_span(T cos phi, T sin phi, L0, EA, w) = (x, z) for (phi, L0): the cable whose
    platform-end tension is T. The branch found is the taut one continued from the straight chord.

    Parameters
    ----------
    x, z : array_like
        Anchor relative to the platform point (frame of :func:`catenary_span`), m; x >= 0.
    tension : array_like
        Desired platform-end tension sqrt(H^2 + V^2), N, > 0.
    EA, w : array_like
        Axial stiffness (N) and weight per length (N/m).

    Returns
    -------
    L0 : float or ndarray
        Unstrained length, m.
    H, V : float or ndarray
        The platform-end force it produces, N.

    Raises
    ------
    ConfigError
        A non-physical argument.
    CatenaryConvergenceError
        No length gives this tension, or Newton did not converge.
    """
    src = "cdprlab.cables.catenary_unstrained_length"
    shape, (x_, z_, T_, EA_, w_) = _flat(x, z, tension, EA, w)
    _check("x", x_, lambda v: np.isfinite(v) & (v >= 0), "a finite distance >= 0 m", src)
    _check("z", z_, np.isfinite, "a finite height in m", src)
    _check("tension", T_, lambda v: np.isfinite(v) & (v > 0), "a finite tension > 0 N", src)
    _check("EA", EA_, lambda v: ~np.isnan(v) & (v > 0), "> 0 N", src)
    _check("w", w_, lambda v: np.isfinite(v) & (v >= 0), "a finite weight per length >= 0 N/m", src)
    if np.any((x_ == 0) & (z_ == 0)):
        raise ConfigError(src, "x", "the anchor coincides with the platform point")
    n = x_.size
    L0 = np.empty(n)
    H = np.empty(n)
    V = np.empty(n)
    iters = np.empty(n, dtype=np.int64)
    status = np.empty(n, dtype=np.int64)
    _length_loop(x_, z_, T_, EA_, w_, float(tol), int(max_iter), L0, H, V, iters, status)
    bad = status != CONVERGED
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise CatenaryConvergenceError(
            f"{src}: {_STATUS_TEXT.get(int(status[i]), 'failure')} for cable {i} of {n} "
            f"(x = {x_[i].item()!r} m, z = {z_[i].item()!r} m, tension = {T_[i].item()!r} N, "
            f"EA = {EA_[i].item()!r} N, w = {w_[i].item()!r} N/m): "
            "no unstrained length gives this platform-end tension (below the cable's own weight "
            "hanging from the platform?)"
        )
    return _out(L0, shape), _out(H, shape), _out(V, shape)


def sag_compensated_lengths(
    anchor: Any, point: Any, tension: Any, EA: Any, w: Any, up: Any = (0.0, 0.0, 1.0)
) -> tuple[np.ndarray, np.ndarray]:
    """Feed-forward unstrained lengths per cable for a pose and allocated tensions (IK with sag).

    Parameters
    ----------
    anchor, point : array_like, shape (..., 3)
        Anchors a_i and platform points B_i of the desired pose, base frame, m.
    tension : array_like, shape (...)
        Allocated tensions, read as the platform-end tension of each cable, N.
    EA, w : array_like, shape (...)
        Axial stiffness (N) and weight per length (N/m).
    up : array_like, shape (3,)
        The vertical, against gravity.

    Returns
    -------
    L0 : ndarray, shape (...)
        Unstrained lengths, m.
    f_platform : ndarray, shape (..., 3)
        The force each cable then exerts on the platform, N (its magnitude is the tension; its
        direction is turned from the chord by the sag).
    """
    src = "cdprlab.cables.sag_compensated_lengths"
    upv = _unit_up(up, src)
    lead, a2, B2, (T_, EA_, w_) = _points(anchor, point, tension, EA, w)
    d = a2 - B2
    z = d @ upv
    hvec = d - z[:, None] * upv
    x = np.linalg.norm(hvec, axis=1)
    L0, H, V = catenary_unstrained_length(x, z, T_, EA_, w_)
    L0 = np.atleast_1d(L0)
    H = np.atleast_1d(H)
    V = np.atleast_1d(V)
    xhat = np.divide(hvec, x[:, None], out=np.zeros_like(hvec), where=x[:, None] > 0)
    fp = H[:, None] * xhat + V[:, None] * upv
    return L0.reshape(lead), fp.reshape(*lead, 3)


# --------------------------------------------------------------------------------------------------
# Elastic (unilateral Kelvin-Voigt) and hefty cables
# --------------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def elastic_tension_kernel(L, Ldot, L0, L0dot, EA, c):
    """Compiled unilateral Kelvin-Voigt tension of one cable: returns (tension N, slack bool).

    tension = max(0, EA / L0 (L - L0) + c (L' - L0')) while L > L0; a cable no longer than its
    unstrained length is slack (its dashpot is not engaged either).
    """
    if L <= L0:
        return 0.0, True
    t = EA * (L - L0) / L0 + c * (Ldot - L0dot)
    if t <= 0.0:
        return 0.0, True
    return t, False


@njit(cache=True, error_model="numpy")
def _elastic_loop(L, Ldot, L0, L0dot, EA, c, tau, slack):
    for i in range(L.size):
        tau[i], slack[i] = elastic_tension_kernel(L[i], Ldot[i], L0[i], L0dot[i], EA[i], c[i])


def elastic_tension(L: Any, L0: Any, EA: Any, damping: Any = 0.0, Ldot: Any = 0.0, L0dot: Any = 0.0) -> tuple[Any, Any]:
    """Tension of unilateral Kelvin-Voigt cables (elastic, massless, straight), with the slack state.

    tension = max(0, EA / L0 (L - L0) + c (L' - L0')) for L > L0, and 0 (slack) for L <= L0: the
    dashpot acts on the elongation rate, so with a locked drum (L0' = 0) it is c L'. The force on the
    platform is tension * u (u from the platform point towards the anchor).

    Parameters
    ----------
    L : array_like
        Chord length |a - B|, m.
    L0 : array_like
        Unstrained length (set by the drum), m, > 0.
    EA : array_like
        Axial stiffness, N, > 0.
    damping : array_like
        c, N s/m, >= 0.
    Ldot, L0dot : array_like
        Rates of L and L0, m/s.

    Returns
    -------
    tension : float or ndarray
        N, >= 0.
    slack : bool or ndarray of bool
        True where the cable carries nothing.
    """
    src = "cdprlab.cables.elastic_tension"
    shape, (L_, L0_, EA_, c_, Ld_, L0d_) = _flat(L, L0, EA, damping, Ldot, L0dot)
    _check("L", L_, lambda v: np.isfinite(v) & (v >= 0), "a finite length >= 0 m", src)
    _check("L0", L0_, lambda v: np.isfinite(v) & (v > 0), "a finite length > 0 m", src)
    _check("EA", EA_, lambda v: np.isfinite(v) & (v > 0), "a finite stiffness > 0 N", src)
    _check("damping", c_, lambda v: np.isfinite(v) & (v >= 0), "a finite damping >= 0 N s/m", src)
    _check("Ldot", Ld_, np.isfinite, "finite", src)
    _check("L0dot", L0d_, np.isfinite, "finite", src)
    tau = np.empty_like(L_)
    slack = np.empty(L_.size, dtype=np.bool_)
    _elastic_loop(L_, Ld_, L0_, L0d_, EA_, c_, tau, slack)
    if not shape:
        return float(tau[0]), bool(slack[0])
    return tau.reshape(shape), slack.reshape(shape)


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def hefty_end_forces_kernel(a, B, up, tau, w, f_platform, f_anchor):
    """Compiled hefty cable: f_platform = tau u - (w L / 2) up, f_anchor = -tau u - (w L / 2) up.

    Returns the chord length L (m); a, B, up, f_platform, f_anchor are (3,) arrays.
    """
    d0 = a[0] - B[0]
    d1 = a[1] - B[1]
    d2 = a[2] - B[2]
    L = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    half = 0.5 * w * L
    for k in range(3):
        uk = (a[k] - B[k]) / L
        f_platform[k] = tau * uk - half * up[k]
        f_anchor[k] = -tau * uk - half * up[k]
    return L


def hefty_end_forces(
    anchor: Any, point: Any, tension: Any, w: Any, up: Any = (0.0, 0.0, 1.0)
) -> tuple[np.ndarray, np.ndarray]:
    """End forces of hefty cables (Gouttefarde et al., ICRA 2012): inextensible, linear in the tension.

    The chord carries the tension along u and each end takes half the cable's weight:
    f_platform = tau u - (1/2) w L up and f_anchor = -tau u - (1/2) w L up, L = |a - B|. Good for
    forces at working tensions (docs/cables.md measures where it stops agreeing with the catenary);
    not for lengths.

    Parameters
    ----------
    anchor, point : array_like, shape (..., 3)
        Anchor a_i and platform point B_i, m.
    tension : array_like, shape (...)
        Chord tension tau, N.
    w : array_like, shape (...)
        Weight per length rho g, N/m.
    up : array_like, shape (3,)
        The vertical, against gravity.

    Returns
    -------
    f_platform, f_anchor : ndarray, shape (..., 3)
        N.
    """
    src = "cdprlab.cables.hefty_end_forces"
    upv = _unit_up(up, src)
    lead, a2, B2, (tau, w_) = _points(anchor, point, tension, w)
    L = np.linalg.norm(a2 - B2, axis=1)
    if np.any(L == 0):
        raise ConfigError(src, "point", "coincides with its anchor")
    fp = np.empty_like(a2)
    fa = np.empty_like(a2)
    for i in range(a2.shape[0]):
        hefty_end_forces_kernel(a2[i], B2[i], upv, tau[i], w_[i], fp[i], fa[i])
    return fp.reshape(*lead, 3), fa.reshape(*lead, 3)


def hefty_discrepancy(chord: Any, elevation: Any, tension: Any, cable: CableData, gravity: float) -> np.ndarray:
    """How far the hefty cable's end forces are from the elastic catenary's, relative to the tension.

    For each span (chord length c, chord elevation theta: the anchor at (c cos theta, c sin theta)
    from the platform point) and platform-end tension T, the catenary is the one whose unstrained
    length gives that tension (:func:`catenary_unstrained_length`). The hefty cable gets its best
    chord tension, tau = u . (f_platform + (w c / 2) e_z), and the result is
    max(|hefty - catenary| at the platform, at the anchor) / T: the error of the model's form, not of
    a tension choice. Small-sag theory puts it at about (w x / H)^2 / 12.

    Parameters
    ----------
    chord : array_like, shape (a,)
        Chord lengths, m.
    elevation : array_like, shape (b,)
        Chord elevations, rad (> 0: anchor above the platform point).
    tension : array_like, shape (c,)
        Platform-end tensions, N.
    cable : CableData
        The cable (EA, mass per length).
    gravity : float
        g, m/s^2.

    Returns
    -------
    ndarray, shape (a, b, c)
        Relative force discrepancy (dimensionless).
    """
    c = np.asarray(chord, dtype=np.float64)[:, None, None]
    th = np.asarray(elevation, dtype=np.float64)[None, :, None]
    T = np.asarray(tension, dtype=np.float64)[None, None, :]
    c, th, T = np.broadcast_arrays(c, th, T)
    x = c * np.cos(th)
    z = c * np.sin(th)
    w = cable.weight_per_length(gravity)
    L0, H, V = catenary_unstrained_length(x, z, T, cable.EA, w)
    ux = x / c
    uz = z / c
    half = 0.5 * w * c
    tau = ux * H + uz * (V + half)
    e_p = np.hypot(tau * ux - H, tau * uz - half - V)
    e_a = np.hypot(-tau * ux + H, -tau * uz - half + V + w * L0)
    return np.asarray(np.maximum(e_p, e_a) / T)


# --------------------------------------------------------------------------------------------------
# Cable data
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CableData:
    """Material data of one cable type (SI units); the sources are in ``data/assumptions.toml``.

    Attributes
    ----------
    EA : float
        Axial stiffness E times the load-bearing area, N (> 0, finite).
    damping : float
        Kelvin-Voigt damping c, N s/m (>= 0).
    mass_per_length : float
        rho, kg/m (>= 0); the weight per length is w = rho g.
    name : str
        A label for reports.
    """

    EA: float
    damping: float = 0.0
    mass_per_length: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        self.validate("")

    def validate(self, source: str, prefix: str = "cables") -> None:
        """Raise ConfigError (naming ``prefix.key``) for a non-physical value."""
        checks = (
            ("EA", self.EA, math.isfinite(self.EA) and self.EA > 0, "a finite axial stiffness > 0 N"),
            ("damping", self.damping, math.isfinite(self.damping) and self.damping >= 0, "a damping >= 0 N s/m"),
            (
                "mass_per_length",
                self.mass_per_length,
                math.isfinite(self.mass_per_length) and self.mass_per_length >= 0,
                "a mass per length >= 0 kg/m",
            ),
        )
        for key, value, ok, what in checks:
            if not ok:
                raise ConfigError(source, f"{prefix}.{key}", f"must be {what}, got {value!r}")

    def weight_per_length(self, gravity: float) -> float:
        """w = rho g, N/m, for the gravity magnitude g (m/s^2)."""
        return self.mass_per_length * gravity

    def stiffness(self, length: Any) -> Any:
        """Axial stiffness k = EA / L of a cable of length L (m), N/m."""
        return self.EA / np.asarray(length, dtype=np.float64)

    @classmethod
    def from_modulus(
        cls, E: float, area: float, damping: float = 0.0, mass_per_length: float = 0.0, name: str = ""
    ) -> CableData:
        """From Young's modulus E (Pa) and the load-bearing area (m^2)."""
        for key, value in (("E", E), ("area", area)):
            if not (math.isfinite(value) and value > 0):
                raise ConfigError("", f"cables.{key}", f"must be finite and > 0, got {value!r}")
        return cls(EA=E * area, damping=damping, mass_per_length=mass_per_length, name=name)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], source: str = "", prefix: str = "cables") -> CableData:
        """From a ``[cables]`` table: ``preset`` and/or ``EA`` or (``E`` and ``area``), ``damping``,
        ``mass_per_length``, ``name``. Values given override the preset's. Unknown keys, a missing
        stiffness, both EA and E, or a non-physical value raise ConfigError naming ``prefix.key``.
        """
        allowed = {"preset", "EA", "E", "area", "damping", "mass_per_length", "name"}
        for key in data:
            if key not in allowed:
                raise ConfigError(source, f"{prefix}.{key}", f"unknown key (allowed: {', '.join(sorted(allowed))})")
        values: dict[str, Any] = {}
        if "preset" in data:
            p = data["preset"]
            if p not in CABLE_PRESETS:
                known = ", ".join(CABLE_PRESETS)
                raise ConfigError(source, f"{prefix}.preset", f"unknown preset {p!r} (known: {known})")
            base = CABLE_PRESETS[p]
            values = {"EA": base.EA, "damping": base.damping, "mass_per_length": base.mass_per_length, "name": p}
        for key in ("damping", "mass_per_length", "EA", "E", "area"):
            if key in data:
                v = data[key]
                if isinstance(v, bool) or not isinstance(v, int | float):
                    raise ConfigError(source, f"{prefix}.{key}", f"must be a number, got {v!r}")
        if "EA" in data and ("E" in data or "area" in data):
            raise ConfigError(source, f"{prefix}.EA", "give either EA or E and area, not both")
        if ("E" in data) != ("area" in data):
            raise ConfigError(source, f"{prefix}.{'area' if 'E' in data else 'E'}", "E and area go together")
        if "E" in data:
            for key in ("E", "area"):
                if not (math.isfinite(data[key]) and data[key] > 0):
                    raise ConfigError(source, f"{prefix}.{key}", f"must be finite and > 0, got {data[key]!r}")
            values["EA"] = float(data["E"]) * float(data["area"])
        for key in ("EA", "damping", "mass_per_length"):
            if key in data:
                values[key] = float(data[key])
        if "name" in data:
            values["name"] = str(data["name"])
        if "EA" not in values:
            raise ConfigError(source, f"{prefix}.EA", "missing: give a preset, EA, or E and area")
        obj = cls.__new__(cls)
        for key, default in (("damping", 0.0), ("mass_per_length", 0.0), ("name", "")):
            values.setdefault(key, default)
        for key, v in values.items():
            object.__setattr__(obj, key, v)
        obj.validate(source, prefix)
        return obj


#: CoGiRo steel cable (field.md section 2): d = 4 mm, A = 8.2051e-6 m^2, 0.064 kg/m; E = 120 GPa,
#: the top of the published 17-120 GPa range, so a step size checked with the default holds for the
#: whole range (the cable frequencies grow with sqrt(E)). No published damping: 0.
COGIRO_STEEL = CableData(EA=120e9 * 8.2051e-6, damping=0.0, mass_per_length=0.064, name="cogiro-steel")
#: Dyneema of IPAnema 3 (field.md sections 2-3; cdpyr samples: Liros D-Pro SK78, 6 mm): E = 12 GPa on the
#: nominal 6 mm circle (2.827e-5 m^2); mass from the UHMWPE fibre density 975 kg/m^3 on that circle.
DYNEEMA_6MM = CableData(
    EA=12e9 * math.pi * 0.003**2, damping=0.0, mass_per_length=975.0 * math.pi * 0.003**2, name="dyneema-6mm"
)
#: The presets a ``[cables]`` table can name with ``preset = "..."``.
CABLE_PRESETS: dict[str, CableData] = {"cogiro-steel": COGIRO_STEEL, "dyneema-6mm": DYNEEMA_6MM}


# --------------------------------------------------------------------------------------------------
# Swivel pulleys
# --------------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def swivel_pulley_kernel(p, n, e1, r, B, exit_point, u):
    """Compiled swivel pulley for one cable; returns (swivel angle, wrap angle, free length, status).

    p: (3,) the point where the cable from the winch meets the roller, on the swivel axis; n: (3,) unit
    swivel axis, pointing the way the cable runs there (a cable going on straight has wrap angle 0);
    e1: (3,) unit vector normal to n, the zero of the swivel angle; r: roller radius (m); B: (3,) platform
    point. Writes the exit point (3,) and the unit vector u (3,) from B towards it. Status ``CONVERGED`` or
    ``INFEASIBLE`` (B inside or on the roller circle).
    """
    e2_0 = n[1] * e1[2] - n[2] * e1[1]
    e2_1 = n[2] * e1[0] - n[0] * e1[2]
    e2_2 = n[0] * e1[1] - n[1] * e1[0]
    d0 = B[0] - p[0]
    d1 = B[1] - p[1]
    d2 = B[2] - p[2]
    c1 = d0 * e1[0] + d1 * e1[1] + d2 * e1[2]
    c2 = d0 * e2_0 + d1 * e2_1 + d2 * e2_2
    h = d0 * n[0] + d1 * n[1] + d2 * n[2]
    gamma = math.atan2(c2, c1)
    rho = math.sqrt(c1 * c1 + c2 * c2)
    q_rho = rho - r  # B relative to the roller centre, in the roller plane (along e_gamma, along n)
    qq = q_rho * q_rho + h * h
    if not (qq > r * r):
        for k in range(3):
            exit_point[k] = math.nan
            u[k] = math.nan
        return gamma, math.nan, math.nan, INFEASIBLE
    Lf = math.sqrt(qq - r * r)
    beta = math.atan2(q_rho, h) + math.atan2(r, Lf)
    if beta < 0.0:
        beta += 2.0 * math.pi
    cg = math.cos(gamma)
    sg = math.sin(gamma)
    a_rho = r * (1.0 - math.cos(beta))
    a_h = r * math.sin(beta)
    E0 = p[0] + a_rho * (cg * e1[0] + sg * e2_0) + a_h * n[0]
    E1 = p[1] + a_rho * (cg * e1[1] + sg * e2_1) + a_h * n[1]
    E2 = p[2] + a_rho * (cg * e1[2] + sg * e2_2) + a_h * n[2]
    exit_point[0] = E0
    exit_point[1] = E1
    exit_point[2] = E2
    u[0] = (E0 - B[0]) / Lf
    u[1] = (E1 - B[1]) / Lf
    u[2] = (E2 - B[2]) / Lf
    return gamma, beta, Lf, CONVERGED


class PulleyState(NamedTuple):
    """A swivel pulley's geometry at a pose; arrays shaped (...) or (..., 3)."""

    swivel_angle: Any  #: gamma, rad, in (-pi, pi], about the axis from the reference direction
    wrap_angle: Any  #: beta, rad, in [0, 2 pi)
    exit_point: Any  #: where the cable leaves the roller, base frame, m, (..., 3)
    free_length: Any  #: |exit - B| = sqrt(|c - B|^2 - r^2), m
    wrapped_length: Any  #: r beta, m
    length: Any  #: r beta + free length: the cable from the axis point p to B, m
    unit_vector: Any  #: from B towards the exit point (the structure matrix's u), (..., 3)


def _frame(axis: np.ndarray, reference: np.ndarray | None, src: str) -> tuple[np.ndarray, np.ndarray]:
    nrm = np.linalg.norm(axis, axis=-1, keepdims=True)
    if np.any(nrm == 0) or not np.all(np.isfinite(axis)):
        raise ConfigError(src, "axis", "must be a finite non-zero 3-vector")
    n = axis / nrm
    if reference is None:
        # Deterministic zero of the swivel angle: base x, or base y where the axis is along x.
        ex = np.broadcast_to([1.0, 0.0, 0.0], n.shape)
        ey = np.broadcast_to([0.0, 1.0, 0.0], n.shape)
        use_y = np.abs(np.sum(n * ex, axis=-1, keepdims=True)) > 0.9
        reference = np.where(use_y, ey, ex)
    ref = np.asarray(reference, dtype=np.float64)
    e1 = ref - np.sum(ref * n, axis=-1, keepdims=True) * n
    m = np.linalg.norm(e1, axis=-1, keepdims=True)
    if np.any(m < 1e-12):
        raise ConfigError(src, "reference", "must not be parallel to the axis")
    return n, e1 / m


def swivel_pulley(position: Any, axis: Any, radius: Any, point: Any, reference: Any | None = None) -> PulleyState:
    """Swivel angle, exit point, free and wrapped lengths of swivel pulleys at a pose.

    The pulley swivels about its axis through ``position`` so that its roller (radius r, tangent to
    the axis at ``position``) lies in the plane of the axis and the platform point B; the cable comes
    along the axis, wraps the roller by beta and leaves it tangentially at the exit point towards B
    (``docs/cables.md``; cdpyr ``analysis/kinematics/pulley.py`` and WireX use the same geometry).

    Parameters
    ----------
    position : array_like, shape (..., 3)
        Point p where the cable meets the roller, on the swivel axis, base frame, m.
    axis : array_like, shape (..., 3)
        Swivel axis, pointing the way the cable runs at p (normalised here).
    radius : array_like, shape (...)
        Roller radius r, m, > 0.
    point : array_like, shape (..., 3)
        Platform point B, m.
    reference : array_like, shape (..., 3), optional
        Direction of zero swivel angle (projected normal to the axis); default base x (base y for an
        axis along x).

    Returns
    -------
    PulleyState

    Raises
    ------
    ConfigError
        A bad frame or radius.
    WorkspaceError
        B inside the roller circle.
    """
    src = "cdprlab.cables.swivel_pulley"
    p = np.asarray(position, dtype=np.float64)
    ax = np.asarray(axis, dtype=np.float64)
    B = np.asarray(point, dtype=np.float64)
    r = np.asarray(radius, dtype=np.float64)
    _check("radius", r, lambda v: np.isfinite(v) & (v > 0), "a finite radius > 0 m", src)
    ref = None if reference is None else np.asarray(reference, dtype=np.float64)
    ref_lead = () if ref is None else ref.shape[:-1]
    lead = np.broadcast_shapes(p.shape[:-1], ax.shape[:-1], B.shape[:-1], r.shape, ref_lead)
    n, e1 = _frame(np.broadcast_to(ax, (*lead, 3)), None if ref is None else np.broadcast_to(ref, (*lead, 3)), src)
    p2, n2, e12, B2 = (np.ascontiguousarray(np.broadcast_to(v, (*lead, 3))).reshape(-1, 3) for v in (p, n, e1, B))
    r2 = np.ascontiguousarray(np.broadcast_to(r, lead)).ravel()
    m = p2.shape[0]
    E = np.empty((m, 3))
    u = np.empty((m, 3))
    gamma = np.empty(m)
    beta = np.empty(m)
    Lf = np.empty(m)
    status = np.empty(m, dtype=np.int64)
    _pulley_loop(p2, n2, e12, r2, B2, E, u, gamma, beta, Lf, status)
    if np.any(status != CONVERGED):
        i = int(np.flatnonzero(status != CONVERGED)[0])
        raise WorkspaceError(
            f"{src}: platform point {B2[i].tolist()} is inside the roller of pulley {i} (radius {r2[i]} m)"
        )
    wrapped = r2 * beta
    return PulleyState(
        swivel_angle=_out(gamma, lead),
        wrap_angle=_out(beta, lead),
        exit_point=E.reshape(*lead, 3),
        free_length=_out(Lf, lead),
        wrapped_length=_out(wrapped, lead),
        length=_out(wrapped + Lf, lead),
        unit_vector=u.reshape(*lead, 3),
    )


@njit(cache=True, error_model="numpy")
def _pulley_loop(p, n, e1, r, B, E, u, gamma, beta, Lf, status):
    for i in range(p.shape[0]):
        gamma[i], beta[i], Lf[i], status[i] = swivel_pulley_kernel(p[i], n[i], e1[i], r[i], B[i], E[i], u[i])


#: Columns of the pulley table the plant kernels take, (m, PULLEY_COLUMNS): unit axis n (3), the swivel
#: angle's zero e1 (3, unit, normal to n), roller radius r (m).
PULLEY_COLUMNS = 7
#: Columns of the per-cable pulley scratch :func:`pulley_geometry_kernel` fills, (m, PULLEY_AUX): exit point
#: (3, m), e_perp = n x e_gamma (3), k = r (1 - cos beta) / (rho L_free) (1/m, the swivel term of u'), swivel
#: angle gamma (rad), wrap angle beta (rad), platform point B (3, m).
PULLEY_AUX = 12


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def pulley_geometry_kernel(X, geom, pul, R, lengths, units, arms, J, free, aux):
    """Cable geometry of a spatial robot whose cables leave swivel pulleys, at pose X (7,).

    geom (m, 6): the swivel-axis points p_i (where the anchors are) and the platform points b_i;
    pul (m, 7): the pulley table (:data:`PULLEY_COLUMNS`). Fills R(q) (3, 3), the total lengths
    r beta + L_free (m, m), the unit vectors u from B towards the exit point (m, 3), the arms R b_i (m, 3),
    J (m, 6) with rows -[u, (R b) x u] (L' = J X', the wrapped-length change cancelling the exit point's
    motion: tested by finite differences), the free lengths (m) and ``aux`` (m, :data:`PULLEY_AUX`).
    With r = 0 it is :func:`cdprlab.models.spatial.cable_geometry`. Returns the shortest free length,
    or -1 when a platform point is inside or on its roller (the pose is not admissible).
    """
    quat_to_matrix(X[3:7], R)
    shortest = np.inf
    for i in range(geom.shape[0]):
        bx, by, bz = geom[i, 3], geom[i, 4], geom[i, 5]
        rbx = R[0, 0] * bx + R[0, 1] * by + R[0, 2] * bz
        rby = R[1, 0] * bx + R[1, 1] * by + R[1, 2] * bz
        rbz = R[2, 0] * bx + R[2, 1] * by + R[2, 2] * bz
        arms[i, 0] = rbx
        arms[i, 1] = rby
        arms[i, 2] = rbz
        aux[i, 9] = X[0] + rbx
        aux[i, 10] = X[1] + rby
        aux[i, 11] = X[2] + rbz
        r = pul[i, 6]
        gamma, beta, Lf, status = swivel_pulley_kernel(
            geom[i, 0:3], pul[i, 0:3], pul[i, 3:6], r, aux[i, 9:12], aux[i, 0:3], units[i]
        )
        if status != CONVERGED:
            return -1.0
        ux, uy, uz = units[i, 0], units[i, 1], units[i, 2]
        lengths[i] = r * beta + Lf
        free[i] = Lf
        if Lf < shortest:
            shortest = Lf
        J[i, 0] = -ux
        J[i, 1] = -uy
        J[i, 2] = -uz
        J[i, 3] = -(rby * uz - rbz * uy)
        J[i, 4] = -(rbz * ux - rbx * uz)
        J[i, 5] = -(rbx * uy - rby * ux)
        # the roller plane's normal e_perp = n x e_gamma and the swivel's share of u' (pulley_rate_kernel)
        n0, n1, n2 = pul[i, 0], pul[i, 1], pul[i, 2]
        d0 = aux[i, 9] - geom[i, 0]
        d1 = aux[i, 10] - geom[i, 1]
        d2 = aux[i, 11] - geom[i, 2]
        h = d0 * n0 + d1 * n1 + d2 * n2
        q0 = d0 - h * n0
        q1 = d1 - h * n1
        q2 = d2 - h * n2
        rho = np.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
        if rho > 0.0:
            q0 /= rho
            q1 /= rho
            q2 /= rho
            aux[i, 6] = r * (1.0 - math.cos(beta)) / (rho * Lf)
        else:
            aux[i, 6] = 0.0  # B on the swivel axis: the swivel angle is undefined (a measure-zero set)
        aux[i, 3] = n1 * q2 - n2 * q1
        aux[i, 4] = n2 * q0 - n0 * q2
        aux[i, 5] = n0 * q1 - n1 * q0
        aux[i, 7] = gamma
        aux[i, 8] = beta
    return shortest


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def pulley_rate_kernel(Xdot, free, units, arms, aux, Jdot):
    """dJ/dt (m, 6) along the twist Xdot (6,) of a robot with swivel pulleys (after :func:`pulley_geometry_kernel`).

    u = (E - B) / L_free with E the exit point. E moves along u as the wrap angle changes (that part
    leaves u unchanged) and normal to the roller plane as the pulley swivels, at gamma' a_rho with
    a_rho = r (1 - cos beta) and gamma' = (B' . e_perp) / rho, so
    u' = (-(I - u u^T) B' + a_rho (B' . e_perp) e_perp / rho) / L_free: the point-anchor rate
    (:func:`cdprlab.models.spatial.jacobian_rate_kernel` on the free length) plus the swivel term.
    """
    jacobian_rate_kernel(Xdot, free, units, arms, Jdot)
    vx, vy, vz = Xdot[0], Xdot[1], Xdot[2]
    wx, wy, wz = Xdot[3], Xdot[4], Xdot[5]
    for i in range(free.shape[0]):
        rbx, rby, rbz = arms[i, 0], arms[i, 1], arms[i, 2]
        Bd0 = vx + wy * rbz - wz * rby
        Bd1 = vy + wz * rbx - wx * rbz
        Bd2 = vz + wx * rby - wy * rbx
        e0, e1, e2 = aux[i, 3], aux[i, 4], aux[i, 5]
        s = aux[i, 6] * (Bd0 * e0 + Bd1 * e1 + Bd2 * e2)
        du0 = s * e0
        du1 = s * e1
        du2 = s * e2
        Jdot[i, 0] -= du0
        Jdot[i, 1] -= du1
        Jdot[i, 2] -= du2
        Jdot[i, 3] -= rby * du2 - rbz * du1
        Jdot[i, 4] -= rbz * du0 - rbx * du2
        Jdot[i, 5] -= rbx * du1 - rby * du0


def pulley_table(radius: Any, axis: Any, source: str = "cdprlab.cables.pulley_table") -> np.ndarray:
    """The (m, :data:`PULLEY_COLUMNS`) table of the plant kernels from per-cable radii (m,) (m) and unit axes (m, 3).

    The swivel angle's zero e1 is :func:`swivel_pulley`'s default (base x, base y for an axis along x).
    """
    r = np.asarray(radius, dtype=np.float64)
    ax = np.asarray(axis, dtype=np.float64)
    _check("radius", r, lambda v: np.isfinite(v) & (v >= 0), "a finite radius >= 0 m", source)
    n, e1 = _frame(np.broadcast_to(ax, (r.shape[0], 3)), None, source)
    out = np.empty((r.shape[0], PULLEY_COLUMNS))
    out[:, 0:3] = n
    out[:, 3:6] = e1
    out[:, 6] = r
    return out


class PulleyKinematics(NamedTuple):
    """Kinematics of a robot whose cables leave swivel pulleys, at one pose (m cables)."""

    lengths: np.ndarray  #: total lengths r beta + L_free from the swivel-axis points, (m,), m
    free_lengths: np.ndarray  #: exit point to platform point, (m,), m
    wrapped_lengths: np.ndarray  #: r beta, (m,), m
    exit_points: np.ndarray  #: base frame, (m, 3), m
    swivel_angles: np.ndarray  #: gamma, (m,), rad
    wrap_angles: np.ndarray  #: beta, (m,), rad
    unit_vectors: np.ndarray  #: from the platform point towards the exit point, (m, 3)
    jacobian: np.ndarray  #: J (m, 6), L' = J X' for the twist (p', omega (base frame))


def pulley_kinematics(
    geom: Any, table: Any, X: Any, source: str = "cdprlab.cables.pulley_kinematics"
) -> PulleyKinematics:
    """Lengths, exit points, swivel angles and J of a spatial robot with swivel pulleys at pose X.

    Parameters
    ----------
    geom : array_like, shape (m, 6)
        Swivel-axis points p_i (m, base frame) and platform points b_i (m, platform frame).
    table : array_like, shape (m, 7)
        :func:`pulley_table`.
    X : array_like, shape (7,)
        Pose (x, y, z (m), qw, qx, qy, qz); the quaternion is normalised.

    Returns
    -------
    PulleyKinematics

    Raises
    ------
    WorkspaceError
        A platform point inside its roller.
    """
    g = np.ascontiguousarray(geom, dtype=np.float64)
    pul = np.ascontiguousarray(table, dtype=np.float64)
    X_ = np.array(X, dtype=np.float64)
    X_[3:7] /= np.linalg.norm(X_[3:7])
    m = g.shape[0]
    L, free, J = np.empty(m), np.empty(m), np.empty((m, 6))
    units, arms, aux = np.empty((m, 3)), np.empty((m, 3)), np.empty((m, PULLEY_AUX))
    if pulley_geometry_kernel(X_, g, pul, np.empty((3, 3)), L, units, arms, J, free, aux) < 0:
        raise WorkspaceError(f"{source}: a platform point is inside its pulley's roller at the pose {X_.tolist()}")
    return PulleyKinematics(
        lengths=L,
        free_lengths=free,
        wrapped_lengths=L - free,
        exit_points=aux[:, 0:3].copy(),
        swivel_angles=aux[:, 7].copy(),
        wrap_angles=aux[:, 8].copy(),
        unit_vectors=units,
        jacobian=J,
    )


def pulley_jacobian_rate(geom: Any, table: Any, X: Any, Xdot: Any) -> np.ndarray:
    """dJ/dt (m, 6) of a robot with swivel pulleys at pose X (7,) along the twist Xdot (6,).

    :func:`pulley_rate_kernel` after :func:`pulley_geometry_kernel`; WorkspaceError when a platform point is in its
    roller.
    """
    g = np.ascontiguousarray(geom, dtype=np.float64)
    pul = np.ascontiguousarray(table, dtype=np.float64)
    X_ = np.array(X, dtype=np.float64)
    X_[3:7] /= np.linalg.norm(X_[3:7])
    m = g.shape[0]
    L, free, J, Jdot = np.empty(m), np.empty(m), np.empty((m, 6)), np.empty((m, 6))
    units, arms, aux = np.empty((m, 3)), np.empty((m, 3)), np.empty((m, PULLEY_AUX))
    if pulley_geometry_kernel(X_, g, pul, np.empty((3, 3)), L, units, arms, J, free, aux) < 0:
        src = "cdprlab.cables.pulley_jacobian_rate"
        raise WorkspaceError(f"{src}: a platform point is inside its roller at {X_.tolist()}")
    pulley_rate_kernel(np.ascontiguousarray(Xdot, dtype=np.float64), free, units, arms, aux, Jdot)
    return Jdot


# --------------------------------------------------------------------------------------------------
# Stiffness, natural frequencies, and the explicit step size they allow
# --------------------------------------------------------------------------------------------------


def _skew(v: np.ndarray) -> np.ndarray:
    """[v]x for an array of 3-vectors, shape (..., 3, 3)."""
    out = np.zeros((*v.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def platform_stiffness(
    W: Any,
    k: Any,
    *,
    tensions: Any | None = None,
    lengths: Any | None = None,
    unit_vectors: Any | None = None,
    moment_arms: Any | None = None,
) -> np.ndarray:
    """Stiffness matrix of the platform held by straight elastic cables, K = -d(wrench)/d(pose).

    Always: the axial stiffness W diag(k) W^T (exact for the structure matrix W, L' = -W^T X'; for the
    Kelvin-Voigt cable k_i = EA / L0_i). With ``tensions``, ``lengths`` and ``unit_vectors``: the
    translational geometric stiffness sum_i tau_i / L_i (I - u_i u_i^T) on the translation block (the
    first d rows and columns, d the dimension of u). With ``moment_arms`` r_i = R b_i as well (spatial,
    n = 6): the full geometric stiffness at constant tension, for pose increments (dp, dtheta) with the
    rotation increment in the base frame (R -> exp([dtheta]x) R); with P_i = I - u_i u_i^T,

        K_pp = sum tau P / L,          K_ptheta = -sum tau P [r]x / L,
        K_thetap = sum tau [r]x P / L, K_thetatheta = -sum tau ([u]x [r]x + [r]x P [r]x / L).

    That matrix is not symmetric away from equilibrium (the moments' own geometric terms), so
    :func:`natural_frequencies` refuses it; use the translational term for frequencies.

    Parameters
    ----------
    W : array_like, shape (n, m)
        Structure matrix (columns [u_i; r_i x u_i]), n = 3 (planar) or 6 (spatial).
    k : array_like, shape (m,)
        Axial stiffness per cable, N/m.
    tensions, lengths : array_like, shape (m,), optional
        Cable tensions (N) and lengths (m) for the geometric term; give both with ``unit_vectors``.
    unit_vectors : array_like, shape (m, d), optional
        u_i, d = 2 or 3.
    moment_arms : array_like, shape (m, 3), optional
        r_i = R b_i, m (spatial only): adds the rotational geometric terms.

    Returns
    -------
    ndarray, shape (n, n)
        In N/m, N/rad and N m/rad blocks; symmetric unless ``moment_arms`` is given.
    """
    src = "cdprlab.cables.platform_stiffness"
    W_ = np.asarray(W, dtype=np.float64)
    k_ = np.asarray(k, dtype=np.float64)
    if W_.ndim != 2 or k_.shape != (W_.shape[1],):
        raise ConfigError(src, "k", f"needs one stiffness per column of W {W_.shape}, got shape {k_.shape}")
    _check("k", k_, lambda v: np.isfinite(v) & (v >= 0), "a finite stiffness >= 0 N/m", src)
    K = (W_ * k_) @ W_.T
    given = [v is not None for v in (tensions, lengths, unit_vectors)]
    if any(given) and not all(given):
        raise ConfigError(src, "tensions", "the geometric term needs tensions, lengths and unit_vectors together")
    if moment_arms is not None and not all(given):
        raise ConfigError(src, "moment_arms", "needs tensions, lengths and unit_vectors too")
    if all(given):
        tau = np.asarray(tensions, dtype=np.float64)
        L = np.asarray(lengths, dtype=np.float64)
        u = np.asarray(unit_vectors, dtype=np.float64)
        d = u.shape[-1]
        if u.shape != (W_.shape[1], d) or tau.shape != k_.shape or L.shape != k_.shape or d > W_.shape[0]:
            raise ConfigError(src, "unit_vectors", "tensions, lengths (m,) and unit_vectors (m, d) must match W")
        _check("lengths", L, lambda v: np.isfinite(v) & (v > 0), "finite lengths > 0 m", src)
        g = tau / L
        K[:d, :d] += np.eye(d) * g.sum() - (u * g[:, None]).T @ u
        if moment_arms is not None:
            r = np.asarray(moment_arms, dtype=np.float64)
            if r.shape != (W_.shape[1], 3) or d != 3 or W_.shape[0] != 6:
                raise ConfigError(src, "moment_arms", "needs shape (m, 3) with a spatial W (6, m) and u (m, 3)")
            P = np.eye(3) - u[:, :, None] * u[:, None, :]
            Rx = _skew(r)
            Ux = _skew(u)
            K[:3, 3:] -= np.einsum("i,ijk,ikl->jl", g, P, Rx)
            K[3:, :3] += np.einsum("i,ijk,ikl->jl", g, Rx, P)
            K[3:, 3:] -= np.einsum("i,ijk,ikl->jl", tau, Ux, Rx) + np.einsum("i,ijk,ikl,ilm->jm", g, Rx, P, Rx)
    return K


def natural_frequencies(K: Any, M: Any) -> np.ndarray:
    """Undamped natural angular frequencies sqrt(eig(M^-1 K)) of the platform on its cables.

    Parameters
    ----------
    K : array_like, shape (n, n)
        Symmetric stiffness matrix (e.g. :func:`platform_stiffness`).
    M : array_like, shape (n, n)
        Symmetric positive definite mass matrix, kg and kg m^2 blocks (drive inertias reflected to the
        cable if the drums move with the platform).

    Returns
    -------
    ndarray, shape (n,)
        omega in rad/s, ascending (0 for a mode the cables do not hold).

    Raises
    ------
    ConfigError
        M not positive definite, K not symmetric, or K with a clearly negative eigenvalue (an
        unstable pose).
    """
    from scipy.linalg import eigh

    src = "cdprlab.cables.natural_frequencies"
    K_ = np.asarray(K, dtype=np.float64)
    M_ = np.asarray(M, dtype=np.float64)
    if K_.ndim != 2 or K_.shape[0] != K_.shape[1] or M_.shape != K_.shape:
        raise ConfigError(src, "M", f"K and M must be square of one shape, got {K_.shape} and {M_.shape}")
    if np.linalg.eigvalsh(0.5 * (M_ + M_.T)).min() <= 0:
        raise ConfigError(src, "M", "must be positive definite")
    if np.abs(K_ - K_.T).max() > 1e-9 * max(float(np.abs(K_).max()), 1e-300):
        raise ConfigError(src, "K", "must be symmetric (the full geometric stiffness is not, away from equilibrium)")
    lam = eigh(0.5 * (K_ + K_.T), 0.5 * (M_ + M_.T), eigvals_only=True)
    scale = max(float(np.abs(lam).max()), 1e-300)
    if lam.min() < -1e-9 * scale:
        raise ConfigError(src, "K", f"has a negative eigenvalue {lam.min():.3g} (the pose is statically unstable)")
    return np.sqrt(np.clip(lam, 0.0, None))


def rk4_amplification(z: Any) -> Any:
    """|R(z)| of the classical RK4 for y' = lambda y, z = h lambda: stable where <= 1.

    Parameters
    ----------
    z : array_like (complex)
        h times the eigenvalues of the linearised plant.

    Returns
    -------
    float or ndarray
        |1 + z + z^2/2 + z^3/6 + z^4/24|.
    """
    z_ = np.asarray(z, dtype=np.complex128)
    R = np.abs(1.0 + z_ * (1.0 + z_ * (0.5 + z_ * (1.0 / 6.0 + z_ / 24.0))))
    return float(R) if R.ndim == 0 else R


def rk4_max_step(omega_max: float, margin: float = 0.8) -> float:
    """Largest RK4 step for an undamped mode omega_max: margin * 2 sqrt(2) / omega_max, s.

    Parameters
    ----------
    omega_max : float
        Highest natural frequency, rad/s (> 0).
    margin : float
        Fraction in (0, 1] of RK4's imaginary-axis limit h omega <= 2 sqrt(2).
    """
    if not (0 < margin <= 1):
        raise ConfigError("cdprlab.cables.rk4_max_step", "margin", f"must lie in (0, 1], got {margin!r}")
    if not (math.isfinite(omega_max) and omega_max > 0):
        return math.inf if omega_max == 0 else math.nan
    return margin * RK4_IMAGINARY_LIMIT / omega_max


def rk4_step_ok(h: float, omega_max: float, margin: float = 0.8) -> bool:
    """Whether h * omega_max <= margin * 2 sqrt(2): the step is inside RK4's stability limit."""
    return bool(h * omega_max <= margin * RK4_IMAGINARY_LIMIT)


def check_rk4_step(
    h: float, omega_max: float, *, margin: float = 0.8, key: str = "timing.plant_substeps", source: str = ""
) -> None:
    """Refuse an explicit RK4 step too large for the stiffest cable mode (ConfigError naming ``key``).

    Parameters
    ----------
    h : float
        Plant step, s.
    omega_max : float
        Highest natural frequency at the start pose, rad/s (:func:`natural_frequencies`).
    margin : float
        Fraction of RK4's limit h omega <= 2 sqrt(2) that is allowed.
    key, source : str
        The configuration key and file named in the message.
    """
    if not rk4_step_ok(h, omega_max, margin):
        hmax = rk4_max_step(omega_max, margin)
        raise ConfigError(
            source,
            key,
            f"RK4 step {h:.3g} s is unstable for the stiffest cable mode ({omega_max:.4g} rad/s, "
            f"{omega_max / (2 * math.pi):.4g} Hz): h * omega = {h * omega_max:.3g} > {margin:g} * 2 sqrt(2); "
            f"use a step <= {hmax:.3g} s (more plant sub-steps)",
        )
