"""Positive-tension allocation (paper, eqs. 21-24 and 27) and static tension distribution.

Controller side (compiled, one degree of redundancy, m = 4 cables for 3 DOF):
the actuator torques are u = (J^T)^+ v + lambda n, with n spanning the null space of J^T,
so J^T u = v for every lambda (eq. 24). The nominal model predicts the tensions of
eq. (13) as an affine function of lambda, tau = tau_p + lambda d with d = -n / r, and every
bound lo <= tau_i <= hi gives one bound on lambda: the admissible set is one interval,
found in one pass. Adding lambda n to u *lowers* the tensions along n (references, sec. 4).

Methods (``allocation.method``):

* ``min-tension``: the point of the interval with the smallest ||tau||_2 (for n > 0 this
  is the end where one cable sits at the lower bound);
* ``centered``: the middle of the interval;
* ``closed-form``: Pott's (2009) smooth closed form, ||tau - (lo + hi)/2||_2 minimal,
  moved into the interval when it falls outside (it can miss feasible solutions only when
  used alone; here it is always projected onto the exact admissible interval).

An empty interval is an infeasible step: it is counted and recorded as an event, and the
fallback (``allocation.fallback``) applies: ``closest`` (the lambda that equalises the two
binding violations, so the larger violation is smallest), ``hold`` (the previous lambda),
or ``stop`` (end the run).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.optimize import linprog, minimize

from cdprlab.errors import InfeasibleTensions

METHODS = {"min-tension": 0, "centered": 1, "closed-form": 2}
FALLBACKS = {"closest": 0, "hold": 1, "stop": 2}


@njit(cache=True, error_model="numpy")
def _det3(a00, a01, a02, a10, a11, a12, a20, a21, a22):
    return a00 * (a11 * a22 - a12 * a21) - a01 * (a10 * a22 - a12 * a20) + a02 * (a10 * a21 - a11 * a20)


@njit(cache=True, error_model="numpy")
def null_vector_4(J, n):
    """Unit null vector of J^T (J is 4x3) by cofactors, oriented so that sum(n) >= 0."""
    sign = 1.0
    for i in range(4):
        rows = [0, 0, 0]
        k = 0
        for j in range(4):
            if j != i:
                rows[k] = j
                k += 1
        a, b, c = rows[0], rows[1], rows[2]
        n[i] = sign * _det3(J[a, 0], J[b, 0], J[c, 0], J[a, 1], J[b, 1], J[c, 1], J[a, 2], J[b, 2], J[c, 2])
        sign = -sign
    norm = np.sqrt(n[0] ** 2 + n[1] ** 2 + n[2] ** 2 + n[3] ** 2)
    total = n[0] + n[1] + n[2] + n[3]
    if total < 0.0:
        norm = -norm
    for i in range(4):
        n[i] /= norm


@njit(cache=True, error_model="numpy")
def pseudo_inverse_apply(J, v, JtJ, w, out):
    """out = (J^T)^+ v = J (J^T J)^-1 v (minimum-norm torques with J^T out = v)."""
    m = J.shape[0]
    for a in range(3):
        for b in range(3):
            acc = 0.0
            for i in range(m):
                acc += J[i, a] * J[i, b]
            JtJ[a, b] = acc
    # closed-form 3x3 solve
    c00 = JtJ[1, 1] * JtJ[2, 2] - JtJ[1, 2] * JtJ[2, 1]
    c01 = JtJ[1, 2] * JtJ[2, 0] - JtJ[1, 0] * JtJ[2, 2]
    c02 = JtJ[1, 0] * JtJ[2, 1] - JtJ[1, 1] * JtJ[2, 0]
    det = JtJ[0, 0] * c00 + JtJ[0, 1] * c01 + JtJ[0, 2] * c02
    c10 = JtJ[0, 2] * JtJ[2, 1] - JtJ[0, 1] * JtJ[2, 2]
    c11 = JtJ[0, 0] * JtJ[2, 2] - JtJ[0, 2] * JtJ[2, 0]
    c12 = JtJ[0, 1] * JtJ[2, 0] - JtJ[0, 0] * JtJ[2, 1]
    c20 = JtJ[0, 1] * JtJ[1, 2] - JtJ[0, 2] * JtJ[1, 1]
    c21 = JtJ[0, 2] * JtJ[1, 0] - JtJ[0, 0] * JtJ[1, 2]
    c22 = JtJ[0, 0] * JtJ[1, 1] - JtJ[0, 1] * JtJ[1, 0]
    w[0] = (c00 * v[0] + c10 * v[1] + c20 * v[2]) / det
    w[1] = (c01 * v[0] + c11 * v[1] + c21 * v[2]) / det
    w[2] = (c02 * v[0] + c12 * v[1] + c22 * v[2]) / det
    for i in range(m):
        out[i] = J[i, 0] * w[0] + J[i, 1] * w[1] + J[i, 2] * w[2]
    return det


@njit(cache=True, error_model="numpy")
def pseudo_inverse(J, JtJ, w, P):
    """P = (J^T)^+ = J (J^T J)^-1 (m x 3), column by column with :func:`pseudo_inverse_apply`,
    so that P v = (J^T)^+ v (the loop computes it once when the model's J is constant)."""
    v = np.zeros(3)
    col = np.empty(J.shape[0])
    for a in range(3):
        v[:] = 0.0
        v[a] = 1.0
        pseudo_inverse_apply(J, v, JtJ, w, col)
        for i in range(J.shape[0]):
            P[i, a] = col[i]


@njit(cache=True, error_model="numpy")
def lambda_interval(tau_p, d, lo, hi):
    """Admissible interval [L, U] of lambda for lo <= tau_p + lambda d <= hi.

    Returns (L, U, i_low, i_up): the cables that set each end (-1 if unbounded).
    """
    L = -np.inf
    U = np.inf
    iL = -1
    iU = -1
    for i in range(tau_p.shape[0]):
        di = d[i]
        if di > 0.0:
            a = (lo - tau_p[i]) / di
            b = (hi - tau_p[i]) / di
        elif di < 0.0:
            a = (hi - tau_p[i]) / di
            b = (lo - tau_p[i]) / di
        else:
            if tau_p[i] < lo or tau_p[i] > hi:
                return 1.0, -1.0, i, i
            continue
        if a > L:
            L = a
            iL = i
        if b < U:
            U = b
            iU = i
    return L, U, iL, iU


@njit(cache=True, error_model="numpy")
def choose_lambda(tau_p, d, lo, hi, method, fallback, previous):
    """The internal-force coefficient lambda; returns (lambda, feasible)."""
    L, U, iL, iU = lambda_interval(tau_p, d, lo, hi)
    if L <= U:
        dd = 0.0
        for i in range(d.shape[0]):
            dd += d[i] * d[i]
        if method == 1:
            if np.isfinite(L) and np.isfinite(U):
                return 0.5 * (L + U), True
        target = 0.0 if method == 0 else 0.5 * (lo + hi)
        acc = 0.0
        for i in range(d.shape[0]):
            acc += (target - tau_p[i]) * d[i]
        lam = acc / dd
        if lam < L:
            lam = L
        if lam > U:
            lam = U
        return lam, True
    if fallback == 1:
        return previous, False
    wl = abs(d[iL]) if iL >= 0 else 1.0
    wu = abs(d[iU]) if iU >= 0 else 1.0
    if not np.isfinite(L):
        return U, False
    if not np.isfinite(U):
        return L, False
    return (wl * L + wu * U) / (wl + wu), False


@njit(cache=True, error_model="numpy")
def tension_map(Xdot, Xddot_hat, J, Jdot, dyn, u_p, tau_p):
    """Predicted tensions (eq. 13) of u_p under the predicted acceleration Xddot_hat."""
    r = dyn[4]
    Im = dyn[5]
    D = dyn[6]
    Fc = dyn[7]
    vs = dyn[14]
    for i in range(J.shape[0]):
        Ld = J[i, 0] * Xdot[0] + J[i, 1] * Xdot[1] + J[i, 2] * Xdot[2]
        Ldd = (
            J[i, 0] * Xddot_hat[0]
            + J[i, 1] * Xddot_hat[1]
            + J[i, 2] * Xddot_hat[2]
            + Jdot[i, 0] * Xdot[0]
            + Jdot[i, 1] * Xdot[1]
            + Jdot[i, 2] * Xdot[2]
        )
        qdot = Ld / r
        tau_p[i] = (Im * Ldd / r + D * qdot + Fc * np.tanh(qdot / vs) - u_p[i]) / r


# ----- static distribution (plain Python, any number of cables) -----


def wrench_closure(W: np.ndarray) -> bool:
    """True when W (3 x m) has full rank and some strictly positive tau gives W tau = 0."""
    W = np.asarray(W, float)
    if np.linalg.matrix_rank(W) < W.shape[0]:
        return False
    m = W.shape[1]
    # maximise s subject to W tau = 0, sum tau = 1, tau_i >= s
    c = np.zeros(m + 1)
    c[-1] = -1.0
    A_eq = np.zeros((W.shape[0] + 1, m + 1))
    A_eq[: W.shape[0], :m] = W
    A_eq[-1, :m] = 1.0
    b_eq = np.zeros(W.shape[0] + 1)
    b_eq[-1] = 1.0
    A_ub = np.hstack([-np.eye(m), np.ones((m, 1))])
    res = linprog(
        c,
        A_ub=A_ub,
        b_ub=np.zeros(m),
        A_eq=A_eq,
        b_eq=b_eq,
        bounds=[(0, None)] * m + [(None, None)],
    )
    return bool(res.status == 0 and -res.fun > 1e-9)


def distribute_tensions(W: np.ndarray, wrench, t_min: float, t_max: float) -> np.ndarray:
    """Tensions with W tau = wrench and t_min <= tau <= t_max, smallest 2-norm among them.

    One degree of redundancy: closed form on the lambda interval. More: the feasibility
    is decided by a linear program and the least-norm point found by SLSQP from the LP's
    feasible point. Raises InfeasibleTensions exactly when the LP is infeasible.
    """
    W = np.asarray(W, float)
    w = np.asarray(wrench, float)
    if w.shape != (W.shape[0],):
        raise ValueError(f"wrench must have shape ({W.shape[0]},), got {w.shape}")
    if not t_min < t_max:
        raise ValueError(f"t_min must be below t_max, got {t_min} >= {t_max}")
    m = W.shape[1]
    tau_p, *_ = np.linalg.lstsq(W, w, rcond=None)
    if np.linalg.norm(W @ tau_p - w) > 1e-9 * max(1.0, float(np.linalg.norm(w))):
        raise InfeasibleTensions("the structure matrix is singular here: the wrench is not reachable")
    _, _, vt = np.linalg.svd(W)
    null = vt[np.linalg.matrix_rank(W) :].T
    if null.shape[1] == 1:
        n = null[:, 0]
        L, U, _, _ = lambda_interval(tau_p, n, float(t_min), float(t_max))
        if L > U + 1e-12 * max(1.0, abs(L), abs(U)):
            raise InfeasibleTensions(
                f"no tensions in [{t_min}, {t_max}] N produce the wrench {w.tolist()} "
                f"(admissible internal force interval is empty: [{L:.6g}, {U:.6g}])"
            )
        lam, _ = choose_lambda(tau_p, n, float(t_min), float(t_max), 0, 0, 0.0)
        return tau_p + lam * n
    res = linprog(np.zeros(m), A_eq=W, b_eq=w, bounds=[(t_min, t_max)] * m, method="highs")
    if res.status != 0:
        raise InfeasibleTensions(
            f"no tensions in [{t_min}, {t_max}] N produce the wrench {w.tolist()} (linear program: {res.message})"
        )
    start = res.x
    opt = minimize(
        lambda t: 0.5 * t @ t,
        start,
        jac=lambda t: t,
        constraints=[{"type": "eq", "fun": lambda t: W @ t - w, "jac": lambda t: W}],
        bounds=[(t_min, t_max)] * m,
        method="SLSQP",
        options={"ftol": 1e-12, "maxiter": 200},
    )
    if opt.success and np.linalg.norm(W @ opt.x - w) < 1e-8 * max(1.0, float(np.linalg.norm(w))):
        return np.clip(opt.x, t_min, t_max)
    return start
