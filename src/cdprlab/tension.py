"""Positive-tension allocation (paper, eqs. 21-24 and 27) and static tension distribution.

Controller side (compiled). More than one degree of redundancy (m > 4 cables) is handled by
:func:`allocate_redundant` at the end of this file (a QP / LP on the null-space coordinates).
One degree of redundancy (m = 4 cables for 3 DOF), in closed form:
the actuator torques are u = (J^T)^+ v + lambda n, with n spanning the null space of J^T,
so J^T u = v for every lambda (eq. 24). The nominal model predicts the tensions of
eq. (13) as an affine function of lambda, tau = tau_p + lambda d with d = -n / r, and every
bound lo <= tau_i <= hi gives one bound on lambda: the admissible set is one interval,
found in one pass. Adding lambda n to u *lowers* the tensions along n (references, sec. 4).

The objective (``allocation.method``, :mod:`cdprlab.allocation_methods`) reaches the kernels as
data: ``target``, the tension the least-distance problem min ||tau - target||_2 aims at (0 for
``min-tension``, (lo + hi)/2 for Pott's (2009) ``closed-form``, always projected onto the exact
admissible interval), and ``centered`` (the middle of the interval, Chebyshev centre for r > 1).

An empty interval is an infeasible step: it is counted and recorded as an event, and the
fallback (``allocation.fallback``) applies: by default the lambda that equalises the two
binding violations (so the larger violation is smallest, ``closest``); with ``hold`` the
previous lambda; a fallback that ``stops`` ends the run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from cdprlab.core.component import I_CONSTANT, I_RADIUS, M_DYN, M_HEQ, M_INFO, M_J, M_JDOT, M_MEQ, Built
from cdprlab.core.kernels import C_INFEASIBLE, INFEASIBLE, JIT, JIT_INLINE, STOPPED_INFEASIBLE, event
from cdprlab.dynamics import cable_tensions, solve3
from cdprlab.errors import InfeasibleTensions
from cdprlab.jit import NO_RUNTIME


@njit(cache=True, error_model="numpy", inline="always")
def _det3(a00, a01, a02, a10, a11, a12, a20, a21, a22):
    return a00 * (a11 * a22 - a12 * a21) - a01 * (a10 * a22 - a12 * a20) + a02 * (a10 * a21 - a11 * a20)


@njit(cache=True, error_model="numpy")
def null_vector_4(J, n):
    """Unit null vector of J^T (J is 4x3) by cofactors, oriented so that sum(n) >= 0."""
    sign = 1.0
    for i in range(4):
        # the other three rows, without a list (a list is an allocation at every call)
        a = 1 if i == 0 else 0
        b = 2 if i <= 1 else 1
        c = 3 if i <= 2 else 2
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


@njit(cache=True, error_model="numpy", inline="always")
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
def choose_lambda(tau_p, d, lo, hi, centered, target, hold, previous):
    """The internal-force coefficient lambda; returns (lambda, feasible).

    Feasible: the middle of the admissible interval when ``centered`` (and it is bounded), else the
    lambda of least ||tau_p + lambda d - target|| on it. Infeasible: ``previous`` when ``hold``, else
    the least largest violation of the two binding bounds.
    """
    L, U, iL, iU = lambda_interval(tau_p, d, lo, hi)
    feasible = L <= U
    if feasible:
        if centered and np.isfinite(L) and np.isfinite(U):
            lam = 0.5 * (L + U)
        else:
            dd = 0.0
            for i in range(d.shape[0]):
                dd += d[i] * d[i]
            acc = 0.0
            for i in range(d.shape[0]):
                acc += (target - tau_p[i]) * d[i]
            lam = acc / dd
            if lam < L:
                lam = L
            if lam > U:
                lam = U
    elif hold:
        lam = previous
    elif not np.isfinite(L):
        lam = U
    elif not np.isfinite(U):
        lam = L
    else:
        wl = abs(d[iL]) if iL >= 0 else 1.0
        wu = abs(d[iU]) if iU >= 0 else 1.0
        lam = (wl * L + wu * U) / (wl + wu)
    keep = tau_p.shape[0] + d.shape[0]  # noqa: F841 (one exit, last uses here: see trajectory.reference)
    return lam, feasible


# ----- static distribution (plain Python, any number of cables) -----


def wrench_closure(W: np.ndarray) -> bool:
    """True when W (3 x m) has full rank and some strictly positive tau gives W tau = 0."""
    W = np.asarray(W, float)
    if np.linalg.matrix_rank(W) < W.shape[0]:
        return False
    m = W.shape[1]
    if m == W.shape[0] + 1:
        # one degree of redundancy: the LP's optimum below is min(n) / sum(n) for the null
        # vector n of W (tau = n / sum(n) is the only candidate), so no LP (and no ~0.1 s
        # import of scipy.optimize at every start of the CLI for the paper's robot)
        n = np.linalg.svd(W)[2][-1]
        total = n.sum()
        return bool(total != 0.0 and (n / total).min() > 1e-9)
    # maximise s subject to W tau = 0, sum tau = 1, tau_i >= s
    c = np.zeros(m + 1)
    c[-1] = -1.0
    A_eq = np.zeros((W.shape[0] + 1, m + 1))
    A_eq[: W.shape[0], :m] = W
    A_eq[-1, :m] = 1.0
    b_eq = np.zeros(W.shape[0] + 1)
    b_eq[-1] = 1.0
    A_ub = np.hstack([-np.eye(m), np.ones((m, 1))])
    from scipy.optimize import linprog  # imported when needed (~0.1 s)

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
        lam, _ = choose_lambda(tau_p, n, float(t_min), float(t_max), False, 0.0, False, 0.0)  # least 2-norm
        return tau_p + lam * n
    from scipy.optimize import linprog, minimize  # imported when needed (~0.1 s)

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


# ----- more than one degree of redundancy (m > 4 cables): compiled QP / LP -----
#
# With N an orthonormal basis of the null space of J^T (m x r, r = m - 3) the torques
# u = u_p + N z keep J^T u = v, and the predicted tensions are tau = tau_p + D z with
# D = -N / r_drum. The kernels work in the tension-space coordinates y = -z / r_drum, so
# tau = tau_p + N y, and the 2m bounds read C_k y >= b_k with C_(2i) = N_i,
# b_(2i) = lo - tau_p_i and C_(2i+1) = -N_i, b_(2i+1) = tau_p_i - hi.
#
# * ``qp_project``: min ||y - y0||^2 subject to C y >= b (Goldfarb and Idnani's dual
#   active-set method with an identity Hessian: it starts at the unconstrained minimum,
#   adds one violated constraint at a time and drops constraints whose multiplier would
#   turn negative; it stops either at the optimum or with an exact proof of infeasibility,
#   a violated constraint whose normal lies in the cone of the active normals).
# * ``lp_minmax``: min t subject to C_k y + w_k t >= b_k (the dual, a standard-form LP with
#   r + 1 rows, by a dense two-phase tableau simplex with Bland's rule; the primal (y, t) is
#   read from the simplex multipliers). With w = 1, t is the largest bound violation of the
#   best compromise (the ``closest`` fallback); with w_k = ||N_i||, -t is the radius of the
#   largest ball in y (Chebyshev centre, the ``centered`` method).

QP_OPTIMAL, QP_INFEASIBLE, QP_ITERATIONS = 0, 1, 2


@njit(cache=True, error_model="numpy")
def null_basis(J, H, V, beta, N):
    """Orthonormal basis N (m x (m - n)) of the null space of J^T (J is m x n, full rank; n = 3
    for the planar Jacobian, any n for a generic structure matrix transposed).

    Householder QR of J: Q = H_1 ... H_n and N = the last m - n columns of Q, so J^T N = 0
    and N^T N = I. H (m x n), V (m x n) and beta (n) are scratch; on return the upper triangle
    of H holds R and V, beta the reflectors (the workspace kernels read them).
    """
    m = J.shape[0]
    n = J.shape[1]
    for i in range(m):
        for a in range(n):
            H[i, a] = J[i, a]
            V[i, a] = 0.0
    for k in range(n):
        norm = 0.0
        for i in range(k, m):
            norm += H[i, k] * H[i, k]
        norm = np.sqrt(norm)
        alpha = -norm if H[k, k] >= 0.0 else norm
        vn = 0.0
        for i in range(k, m):
            V[i, k] = H[i, k]
        V[k, k] -= alpha
        for i in range(k, m):
            vn += V[i, k] * V[i, k]
        beta[k] = 2.0 / vn if vn > 0.0 else 0.0
        for c in range(k, n):
            dot = 0.0
            for i in range(k, m):
                dot += V[i, k] * H[i, c]
            dot *= beta[k]
            for i in range(k, m):
                H[i, c] -= dot * V[i, k]
    for c in range(m - n):
        for i in range(m):
            N[i, c] = 0.0
        N[n + c, c] = 1.0
        for k in range(n - 1, -1, -1):
            dot = 0.0
            for i in range(k, m):
                dot += V[i, k] * N[i, c]
            dot *= beta[k]
            for i in range(k, m):
                N[i, c] -= dot * V[i, k]


@njit(cache=True, error_model="numpy")
def box_constraints(N, tau_p, lo, hi, C, b):
    """The 2m rows C_k y >= b_k of lo <= tau_p + N y <= hi."""
    m, r = N.shape
    for i in range(m):
        for j in range(r):
            C[2 * i, j] = N[i, j]
            C[2 * i + 1, j] = -N[i, j]
        b[2 * i] = lo - tau_p[i]
        b[2 * i + 1] = tau_p[i] - hi


@njit(cache=True, error_model="numpy")
def _givens(a, b):
    h = np.hypot(a, b)
    if h == 0.0:
        return 1.0, 0.0, 0.0
    return a / h, b / h, h


@njit(cache=True, error_model="numpy")
def qp_project(C, b, y0, tol, y, Jm, R, d, z, rv, uq, act):
    """min ||y - y0||^2 subject to C y >= b (Goldfarb-Idnani, identity Hessian).

    C is (p, r), b (p,); a row counts as satisfied when C_k y >= b_k - tol. Scratch:
    Jm, R (r, r), d, z, rv (r,), uq (r + 1,), act (r,) int. Returns (status, q): status
    QP_OPTIMAL (y is the optimum), QP_INFEASIBLE (no y satisfies C y >= b - tol) or
    QP_ITERATIONS (iteration limit; y is the last iterate), q the number of active rows.
    """
    p, r = C.shape
    for j in range(r):
        y[j] = y0[j]
        for i in range(r):
            Jm[i, j] = 1.0 if i == j else 0.0
            R[i, j] = 0.0
    q = 0
    it = 0
    maxit = 10 * (p + r) + 20
    while True:
        # step 1: the most violated row
        kp = -1
        worst = -tol
        for k in range(p):
            s = -b[k]
            for j in range(r):
                s += C[k, j] * y[j]
            if s < worst:
                worst = s
                kp = k
        if kp < 0:
            return QP_OPTIMAL, q
        uq[q] = 0.0
        while True:
            it += 1
            if it > maxit:
                return QP_ITERATIONS, q
            sp = -b[kp]
            for j in range(r):
                sp += C[kp, j] * y[j]
            # d = Jm^T n_p, z = Jm_2 d_2 (step), rv = R^-1 d_1 (change of the multipliers)
            nn = 0.0
            for j in range(r):
                acc = 0.0
                for i in range(r):
                    acc += Jm[i, j] * C[kp, i]
                d[j] = acc
                nn += C[kp, j] * C[kp, j]
            zz = 0.0
            for i in range(r):
                acc = 0.0
                for j in range(q, r):
                    acc += Jm[i, j] * d[j]
                z[i] = acc
                zz += acc * acc
            for j in range(q - 1, -1, -1):
                acc = d[j]
                for i in range(j + 1, q):
                    acc -= R[j, i] * rv[i]
                rv[j] = acc / R[j, j]
            t1 = np.inf
            ell = -1
            for j in range(q):
                if rv[j] > 1e-14:
                    ratio = uq[j] / rv[j]
                    if ratio < t1:
                        t1 = ratio
                        ell = j
            full = zz > 1e-22 * max(nn, 1e-300)
            t2 = -sp / zz if full else np.inf  # z . n_p = ||z||^2
            if not full and ell < 0:
                return QP_INFEASIBLE, q
            step = min(t1, t2)
            if full:
                for i in range(r):
                    y[i] += step * z[i]
            for j in range(q):
                uq[j] -= step * rv[j]
            uq[q] += step
            if full and t2 <= t1:
                # add row kp: rotate d[q+1:] into d[q], keep Jm^T N_active = [R; 0]
                for j in range(r - 1, q, -1):
                    c, s, h = _givens(d[j - 1], d[j])
                    if h == 0.0:
                        continue
                    d[j - 1] = h
                    d[j] = 0.0
                    for i in range(r):
                        a0 = Jm[i, j - 1]
                        a1 = Jm[i, j]
                        Jm[i, j - 1] = c * a0 + s * a1
                        Jm[i, j] = -s * a0 + c * a1
                for i in range(q + 1):
                    R[i, q] = d[i]
                act[q] = kp
                q += 1
                break
            # drop active row ell, shift, restore the triangle of R
            for j in range(ell, q - 1):
                act[j] = act[j + 1]
                uq[j] = uq[j + 1]
                for i in range(r):
                    R[i, j] = R[i, j + 1]
            uq[q - 1] = uq[q]
            for i in range(r):
                R[i, q - 1] = 0.0
            q -= 1
            for j in range(ell, q):
                c, s, h = _givens(R[j, j], R[j + 1, j])
                if h == 0.0:
                    continue
                for col in range(j, q):
                    a0 = R[j, col]
                    a1 = R[j + 1, col]
                    R[j, col] = c * a0 + s * a1
                    R[j + 1, col] = -s * a0 + c * a1
                R[j + 1, j] = 0.0
                for i in range(r):
                    a0 = Jm[i, j]
                    a1 = Jm[i, j + 1]
                    Jm[i, j] = c * a0 + s * a1
                    Jm[i, j + 1] = -s * a0 + c * a1


@njit(cache=True, error_model="numpy")
def _pivot(T, rows, cols, pr, pc):
    piv = T[pr, pc]
    for j in range(cols):
        T[pr, j] /= piv
    for i in range(rows):
        if i != pr:
            f = T[i, pc]
            if f != 0.0:
                for j in range(cols):
                    T[i, j] -= f * T[pr, j]
            T[i, pc] = 0.0
    T[pr, pc] = 1.0


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def _simplex(T, basis, p, n_allowed, width, tol):
    """Bland's-rule simplex on tableau T (p constraint rows + objective row p); True if optimal."""
    for _ in range(50 * (width + p)):
        pc = -1
        for j in range(n_allowed):
            if T[p, j] < -tol:
                pc = j
                break
        if pc < 0:
            return True
        pr = -1
        best = np.inf
        for i in range(p):
            if T[i, pc] > tol:
                ratio = T[i, width - 1] / T[i, pc]
                eps = 1e-13 * max(1.0, abs(ratio))
                if pr < 0 or ratio < best - eps or (ratio <= best + eps and basis[i] < basis[pr]):
                    best = min(best, ratio)
                    pr = i
        if pr < 0:
            return False  # unbounded dual: the primal is infeasible
        _pivot(T, p + 1, width, pr, pc)
        basis[pr] = pc
    return False


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def lp_minmax(C, b, w, T, basis, y):
    """min t over (y, t) subject to C_k y + w_k t >= b_k; returns (t, ok) and y.

    Solved through its dual, min -b^T mu subject to C^T mu = 0, w^T mu = 1, mu >= 0, by a
    two-phase tableau simplex (Bland's rule, so no cycling); (y, t) are the simplex
    multipliers of the optimal basis. T is scratch of shape (r + 2, p + r + 2), basis (r + 1,).
    """
    p, r = C.shape
    rows = r + 1
    width = p + rows + 1
    rhs = width - 1
    T[:, :] = 0.0
    scale = 1.0
    for k in range(p):
        scale = max(scale, abs(b[k]))
    tol = 1e-12
    for k in range(p):
        for j in range(r):
            T[j, k] = C[k, j]
        T[r, k] = w[k]
    T[r, rhs] = 1.0
    for i in range(rows):
        T[i, p + i] = 1.0
        basis[i] = p + i
    # phase I: minimise the sum of the artificials
    for j in range(width):
        acc = 0.0
        for i in range(rows):
            acc += T[i, j]
        T[rows, j] = -acc if j < p or j == rhs else 0.0
    if not _simplex(T, basis, rows, p, width, tol) or -T[rows, rhs] > 1e-9:
        return np.inf, False
    for i in range(rows):  # drive zero-level artificials out of the basis
        if basis[i] >= p:
            for j in range(p):
                if abs(T[i, j]) > 1e-9:
                    _pivot(T, rows + 1, width, i, j)
                    basis[i] = j
                    break
    # phase II: costs -b on mu, 0 on the artificials
    for j in range(width):
        acc = -b[j] if j < p else 0.0
        for i in range(rows):
            cb = -b[basis[i]] if basis[i] < p else 0.0
            acc -= cb * T[i, j]
        T[rows, j] = acc
    if not _simplex(T, basis, rows, p, width, tol * scale):
        return np.inf, False
    # reduced cost of artificial i = -pi_i; (y, t) = -pi
    for j in range(r):
        y[j] = T[rows, p + j]
    return T[rows, p + r], True


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def allocate_redundant(
    N, tau_p, lo, hi, radius, centered, target, hold, u_null,
    C, b, w, y0, y, ykeep, Jm, R, d, z, rv, uq, act, T, basis,
):  # fmt: skip
    """Internal-force torques u_null = N z for m > 4 cables; returns (feasible, violation).

    The objective (cdprlab.allocation_methods): min ||tau - target|| over the admissible set, or,
    when ``centered``, the Chebyshev centre of that set in null-space coordinates (of the set of
    centres, the point nearest ``target``). On an infeasible step: the least largest bound
    violation, then nearest the target; with ``hold`` the previous u_null projected onto the
    current null space. ``u_null`` holds
    the previous internal torques on entry and the new ones on return. ``violation`` is the
    largest predicted bound violation of the returned allocation (N; <= 0 when feasible).
    Scratch: C (2m, r), b, w (2m,), y0, y, ykeep, d, z, rv (r,), Jm, R (r, r), uq (r + 1,),
    act (r,) int, T (r + 2, 2m + r + 2), basis (r + 1,) int.

    One call site each for the QP and the LP (a loop of at most two stages) keeps the
    compiled loop small: stage 0 is the QP on the bounds; stage 1, when ``centered`` or the
    ``closest`` fallback needs it, the QP on the bounds moved by the LP's optimum t*
    (shrunk to the set of centres, or widened by the least largest violation).
    """
    m, r = N.shape
    box_constraints(N, tau_p, lo, hi, C, b)
    scale = max(1.0, abs(lo), abs(hi))
    tol = 1e-11 * scale
    for j in range(r):
        acc = 0.0
        for i in range(m):
            acc += N[i, j] * (target - tau_p[i])
        y0[j] = acc
    feasible = False
    for stage in range(2):
        status, _ = qp_project(C, b, y0, tol, y, Jm, R, d, z, rv, uq, act)
        if stage == 1:
            if status != QP_OPTIMAL:  # rounding at a degenerate optimum: keep the LP's point
                for j in range(r):
                    y[j] = ykeep[j]
            break
        feasible = status == QP_OPTIMAL
        if feasible and not centered:
            break
        if not feasible and hold:
            break
        if feasible:  # centered: w_k = ||N_i||, -t* is the radius of the largest ball
            for i in range(m):
                nrm = 0.0
                for j in range(r):
                    nrm += N[i, j] * N[i, j]
                w[2 * i] = np.sqrt(nrm)
                w[2 * i + 1] = w[2 * i]
        else:  # closest: w = 1, t* is the least largest violation (N)
            for k in range(2 * m):
                w[k] = 1.0
        t, ok = lp_minmax(C, b, w, T, basis, ykeep)
        if not ok or (feasible and t > 0.0):
            break
        t += tol
        for k in range(2 * m):
            b[k] -= w[k] * t
    if not feasible and hold:
        for j in range(r):
            acc = 0.0
            for i in range(m):
                acc += N[i, j] * u_null[i]
            y[j] = -acc / radius
    violation = -np.inf
    for i in range(m):
        acc = 0.0
        for j in range(r):
            acc += N[i, j] * y[j]
        u_null[i] = -radius * acc
        ti = tau_p[i] + acc
        violation = max(violation, lo - ti, ti - hi)
    return feasible, violation


# ----- allocator components of the closed loop (docs/extending.md) -----
#
# An allocator's step is ``allocate(data, model, Xdot, v, u, t, events, counters) -> (status,
# lambda)``: drum torques u with J^T u = v from the controller's v and the nominal model,
# status 0 or cdprlab.core.kernels.STOPPED_INFEASIBLE, lambda the recorded internal force.


@njit(**JIT)
def _predicted_tensions(model, P, JtJ, w, Xdot, v, u_p, tau_p, xdd_hat, vres):
    """u_p = (J^T)^+ v and the tensions eq. (13) predicts for it under the model's acceleration."""
    Meq, heq, J, Jdot, info, dyn = model[M_MEQ], model[M_HEQ], model[M_J], model[M_JDOT], model[M_INFO], model[M_DYN]
    n = heq.shape[0]
    if info[I_CONSTANT] > 0.0:  # the precomputed pseudo-inverse of the constant J
        for i in range(P.shape[0]):
            acc = 0.0
            for a in range(n):
                acc += P[i, a] * v[a]
            u_p[i] = acc
    else:
        pseudo_inverse_apply(J, v, JtJ, w, u_p)
    for a in range(n):
        vres[a] = v[a] - heq[a]
    solve3(Meq, vres, xdd_hat)
    cable_tensions(Xdot, xdd_hat, u_p, J, Jdot, dyn, tau_p)


@njit(**JIT)
def _infeasible(events, counters, t, value, stops):
    """Count and record an infeasible step; the run's new status (stop, or go on)."""
    counters[C_INFEASIBLE] += 1
    event(events, counters, t, INFEASIBLE, -1, value)
    return STOPPED_INFEASIBLE if stops else 0


@njit(**JIT_INLINE)
def allocate_one(data, model, Xdot, v, u, t, events, counters):
    """One degree of redundancy: u = u_p + lambda n, lambda on its admissible interval (closed form)."""
    opts, lam, nvec, dvec, P, JtJ, w, u_p, tau_p, xdd_hat, vres = data
    J = model[M_J]
    if model[M_INFO][I_CONSTANT] == 0.0:
        null_vector_4(J, nvec)
        radius = model[M_INFO][I_RADIUS]
        for i in range(nvec.shape[0]):
            dvec[i] = -nvec[i] / radius
    _predicted_tensions(model, P, JtJ, w, Xdot, v, u_p, tau_p, xdd_hat, vres)
    value, feasible = choose_lambda(tau_p, dvec, opts[0], opts[1], opts[2] > 0.0, opts[3], opts[4] > 0.0, lam[0])
    lam[0] = value
    for i in range(u.shape[0]):
        u[i] = u_p[i] + value * nvec[i]
    status = 0 if feasible else _infeasible(events, counters, t, value, opts[5] > 0.0)
    return status, value


@njit(**JIT)
def allocate_qp(data, model, Xdot, v, u, t, events, counters):
    """More than one degree of redundancy: u = u_p + N z with z from the QP / LP (allocate_redundant);
    the recorded internal force is ||N z||."""
    opts, N, P, JtJ, w, u_p, tau_p, xdd_hat, vres, u_null, H, V, beta = data[:13]
    C, b, wq, y0, y, ykeep, Jm, R, d, z, rv, uq, act, T, basis = data[13:]
    if model[M_INFO][I_CONSTANT] == 0.0:
        null_basis(model[M_J], H, V, beta, N)
    _predicted_tensions(model, P, JtJ, w, Xdot, v, u_p, tau_p, xdd_hat, vres)
    radius = model[M_INFO][I_RADIUS]
    feasible, value = allocate_redundant(
        N, tau_p, opts[0], opts[1], radius, opts[2] > 0.0, opts[3], opts[4] > 0.0, u_null,
        C, b, wq, y0, y, ykeep, Jm, R, d, z, rv, uq, act, T, basis,
    )  # fmt: skip
    lam = 0.0
    for i in range(u.shape[0]):
        u[i] = u_p[i] + u_null[i]
        lam += u_null[i] * u_null[i]
    lam = np.sqrt(lam)
    status = 0 if feasible else _infeasible(events, counters, t, value, opts[5] > 0.0)
    return status, lam


@njit(**JIT_INLINE)
def pass_through(data, model, Xdot, v, u, t, events, counters):
    """The controller's output is already the drum torques."""
    for i in range(u.shape[0]):
        u[i] = v[i]
    return 0, 0.0


@dataclass(frozen=True)
class Allocator:
    """Positive-tension allocation as a loop component: the strategy is chosen from the degree of
    redundancy r = m - n (closed form for r = 1, the QP / LP for r > 1) or, for controllers that
    output torques, none. ``method`` and ``fallback`` name entries of
    :data:`cdprlab.allocation_methods.OBJECTIVES` and :data:`~cdprlab.allocation_methods.FALLBACKS`,
    which reach the compiled step as data (opts = [lo, hi, centered, target, holds, stops])."""

    method: str = "min-tension"
    fallback: str = "closest"
    lo: float = 0.0
    hi: float = np.inf

    def build(self, nominal: Built, allocates: bool) -> Built:
        """Arrays for the nominal model ``nominal`` (its J, constant or not, sets m and n)."""
        if not allocates:
            return Built({"allocate": f"{__name__}:pass_through"}, (np.zeros(1),), {"strategy": "none"})
        model = nominal.data
        J = model[M_J]
        m, n = J.shape
        from cdprlab.allocation_methods import fallback, kernel_args, objective

        centered, target = kernel_args(objective(self.method), self.lo, self.hi)
        fb = fallback(self.fallback)
        opts = np.array([self.lo, self.hi, float(centered), target, float(fb.holds), float(fb.stops)], float)
        constant = model[M_INFO][I_CONSTANT] > 0.0
        P = np.empty((m, n))
        JtJ, w = np.empty((n, n)), np.empty(n)
        if constant:
            pseudo_inverse(J, JtJ, w, P)
        common = (P, JtJ, w, np.empty(m), np.empty(m), np.empty(n), np.empty(n))
        if m == n + 1:
            nvec, dvec = np.empty(m), np.empty(m)
            if constant:
                null_vector_4(J, nvec)
                dvec[:] = -nvec / model[M_INFO][I_RADIUS]
            data = (opts, np.zeros(1), nvec, dvec, *common)
            return Built({"allocate": f"{__name__}:allocate_one"}, data, {"strategy": "closed form, r = 1"})
        r = m - n
        H, V, beta, N = np.empty((m, n)), np.empty((m, n)), np.empty(n), np.zeros((m, r))
        if constant:
            null_basis(J, H, V, beta, N)
        qp: tuple[Any, ...] = (
            np.empty((2 * m, r)),
            np.empty(2 * m),
            np.empty(2 * m),
            np.empty(r),
            np.empty(r),
            np.empty(r),
        )
        qp = qp + (np.empty((r, r)), np.empty((r, r)), np.empty(r), np.empty(r), np.empty(r), np.empty(r + 1))
        qp = qp + (np.empty(r, dtype=np.int64), np.empty((r + 2, 2 * m + r + 2)), np.empty(r + 1, dtype=np.int64))
        data = (opts, N, *common, np.zeros(m), H, V, beta, *qp)
        return Built({"allocate": f"{__name__}:allocate_qp"}, data, {"strategy": f"QP / LP, r = {r}"})
