"""Tension allocation on a structure matrix, for any n degrees of freedom and r = m - n >= 0.

Problem: given the structure matrix A^T (n x m, full rank n), the wrench w (n,) the cables must
apply and per-cable bounds lo_i <= tau_i <= hi_i, find the tensions

    tau = argmin ||tau||_2  subject to  A^T tau = w,  lo <= tau <= hi          (least 2-norm)

or report that none exist. Every method starts from the Householder QR of A = (A^T)^T: A = Q [R; 0],
Q = [Q1 Q2] orthogonal, so tau_p = Q1 R^-T w is the least-norm exact solution and N = Q2 (m x r,
orthonormal) spans the null space of A^T. All solutions are tau = tau_p + N y, and since tau_p is
orthogonal to N, ||tau||^2 = ||tau_p||^2 + ||y||^2: the problem is the projection of y = 0 onto
the convex set {y : lo <= tau_p + N y <= hi}.

* r = 0 (:func:`allocate_r0`): tau = tau_p, the unique solution; infeasible when a tension
  leaves its bounds.
* r = 1 (:func:`allocate_r1`): closed form; the bounds give one interval [L, U] of y, and the
  optimum is 0 clipped to it.
* r = 2 (:func:`allocate_r2`): the feasible-polygon method (Gouttefarde, Lamaury, Reichert,
  Bruckmann, IEEE T-RO 31(6), 2015) with the least-2-norm objective: the 2m half-planes are
  clipped one after the other from a square that contains the whole feasible set (exact
  Sutherland-Hodgman clipping, at most 2m + 4 vertices), then the point of the polygon nearest
  to y = 0 is taken (0 itself or the nearest point of an edge). In a loop it is warm-started from the
  last step's active set: with two bounds active, the 6 free tensions are solved without the QR
  (:func:`_warm_vertex`) and accepted only when the KKT conditions hold, which makes them the unique optimum.
* r > 2 (:func:`allocate_qp`): the dual active-set QP of :func:`cdprlab.tension.qp_project`
  (Goldfarb-Idnani with identity Hessian, exact infeasibility proof), on the null-space
  coordinates.

Tolerance: a bound counts as met when violated by at most ``tol`` (N). An infeasible wrench is
never clipped: the methods return ``feasible = False``, the least-norm exact solution tau_p (so
A^T tau = w still holds) and its largest bound violation; what to do then is the caller's
decision (the closed loop records it as an event).

The kernels allocate nothing; :class:`AllocationWork` holds their scratch for given (n, m).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cdprlab.block_solve import block_apply, block_factor
from cdprlab.jit import NO_RUNTIME
from cdprlab.tension import QP_OPTIMAL, null_basis, qp_project

#: status codes of the kernels
FEASIBLE, INFEASIBLE, SINGULAR = 0, 1, 2


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def wrench_qr(AT, w, H, V, beta, N, Rm, zc, tau_p):
    """Householder QR of A = AT^T (m x n) = Q [R; 0] by :func:`cdprlab.tension.null_basis`: Rm (n, n)
    upper triangular, N (m, r) = the last r = m - n columns of Q (the orthonormal null-space basis of
    AT) and tau_p = Q [R^-T w; 0] (m,), the least-norm solution of AT tau = w.

    H, V (m, n), beta (n,), zc (n,) are scratch. Returns the smallest |R_kk| / largest |R_kk|
    (0 for a rank-deficient AT; N and tau_p are then not valid).
    """
    n, m = AT.shape
    null_basis(AT.T, H, V, beta, N)
    big = 0.0
    small = np.inf
    for a in range(n):
        for b in range(n):
            Rm[a, b] = H[a, b] if b >= a else 0.0
        d = abs(H[a, a])
        big = max(big, d)
        small = min(small, d)
    if not big > 0.0 or small <= 1e-13 * big:
        return 0.0
    # R^T z = w (forward substitution), then tau_p = H_0 ... H_(n-1) [z; 0]
    for a in range(n):
        t = w[a]
        for b in range(a):
            t -= Rm[b, a] * zc[b]
        zc[a] = t / Rm[a, a]
    for i in range(m):
        tau_p[i] = zc[i] if i < n else 0.0
    for k in range(n - 1, -1, -1):
        dot = 0.0
        for i in range(k, m):
            dot += V[i, k] * tau_p[i]
        dot *= beta[k]
        for i in range(k, m):
            tau_p[i] -= dot * V[i, k]
    return small / big


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def bound_violation(tau, lo, hi):
    """Largest bound violation max_i max(lo_i - tau_i, tau_i - hi_i) (N; <= 0 inside the bounds)."""
    v = -np.inf
    for i in range(tau.shape[0]):
        v = max(v, lo[i] - tau[i], tau[i] - hi[i])
    return v


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def _combine(tau_p, N, y, tau):
    """tau = tau_p + N y."""
    m = tau_p.shape[0]
    for i in range(m):
        t = tau_p[i]
        for j in range(N.shape[1]):
            t += N[i, j] * y[j]
        tau[i] = t


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def allocate_r0(AT, w, lo, hi, tol, tau, H, V, beta, N, Rm, zc, tau_p):
    """r = 0 (m = n): the unique tau with AT tau = w. Returns (status, violation (N)).

    status FEASIBLE, INFEASIBLE (a tension leaves [lo - tol, hi + tol]; tau is still the exact
    solution) or SINGULAR (AT is rank-deficient; tau not valid).
    """
    if wrench_qr(AT, w, H, V, beta, N, Rm, zc, tau_p) == 0.0:
        return SINGULAR, np.inf
    for i in range(tau.shape[0]):
        tau[i] = tau_p[i]
    v = bound_violation(tau, lo, hi)
    return (FEASIBLE if v <= tol else INFEASIBLE), v


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def allocate_r1(AT, w, lo, hi, tol, tau, H, V, beta, N, Rm, zc, tau_p):
    """r = 1: closed form on the interval of the null-space coordinate y. Returns (status, violation (N)).

    Each bound lo_i <= tau_p_i + N_i y <= hi_i bounds y on one side; the optimum of
    ||tau||^2 = ||tau_p||^2 + y^2 is 0 clipped to the interval [L, U] of the exact bounds (of the
    bounds widened by ``tol`` when that is empty: marginally feasible). Empty: INFEASIBLE, tau = tau_p.
    """
    if wrench_qr(AT, w, H, V, beta, N, Rm, zc, tau_p) == 0.0:
        return SINGULAR, np.inf
    n, m = AT.shape
    L, U = _interval(N, tau_p, lo, hi, 0.0)
    if not L <= U:
        L, U = _interval(N, tau_p, lo, hi, tol)
    feasible = L <= U
    y = min(max(0.0, L), U) if feasible else 0.0
    for i in range(m):
        tau[i] = tau_p[i] + N[i, 0] * y
    v = bound_violation(tau, lo, hi)
    return (FEASIBLE if feasible else INFEASIBLE), v


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def _interval(N, tau_p, lo, hi, relax):
    """[L, U] of y with lo - relax <= tau_p + N y <= hi + relax, N (m, 1) (empty when L > U)."""
    L = -np.inf
    U = np.inf
    for i in range(tau_p.shape[0]):
        d = N[i, 0]
        a = lo[i] - relax - tau_p[i]
        b = hi[i] + relax - tau_p[i]
        if d > 0.0:
            L = max(L, a / d)
            U = min(U, b / d)
        elif d < 0.0:
            L = max(L, b / d)
            U = min(U, a / d)
        elif a > 0.0 or b < 0.0:
            L = np.inf
            U = -np.inf
    return L, U


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def _clip(P, count, cx, cy, b, out):
    """Sutherland-Hodgman: the part of polygon P[:count] with cx y0 + cy y1 >= b, into out; returns its count,
    or -1 (out untouched) when every vertex satisfies the half-plane, so the caller keeps P as it is."""
    cut = False
    for j in range(count):
        if cx * P[j, 0] + cy * P[j, 1] - b < 0.0:
            cut = True
            break
    if not cut:
        return -1
    k = 0
    for j in range(count):
        j1 = j + 1 if j + 1 < count else 0
        x0, y0 = P[j, 0], P[j, 1]
        x1, y1 = P[j1, 0], P[j1, 1]
        g0 = cx * x0 + cy * y0 - b
        g1 = cx * x1 + cy * y1 - b
        if g0 >= 0.0:
            out[k, 0] = x0
            out[k, 1] = y0
            k += 1
        if (g0 >= 0.0) != (g1 >= 0.0):
            s = g0 / (g0 - g1)
            out[k, 0] = x0 + s * (x1 - x0)
            out[k, 1] = y0 + s * (y1 - y0)
            k += 1
    return k


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def _polygon(N, tau_p, lo, hi, relax, half, P0, P1):
    """Clip the square [-half, half]^2 with lo - relax <= tau_p + N y <= hi + relax; returns (count, in P1)."""
    m = tau_p.shape[0]
    P0[0, 0] = -half
    P0[0, 1] = -half
    P0[1, 0] = half
    P0[1, 1] = -half
    P0[2, 0] = half
    P0[2, 1] = half
    P0[3, 0] = -half
    P0[3, 1] = half
    count = 4
    in_p1 = False
    for i in range(m):
        cx = N[i, 0]
        cy = N[i, 1]
        for side in range(2):
            if side == 0:  # tau_p_i + N_i y >= lo_i - relax
                ax, ay, b = cx, cy, lo[i] - relax - tau_p[i]
            else:  # -(tau_p_i + N_i y) >= -(hi_i + relax)
                ax, ay, b = -cx, -cy, tau_p[i] - hi[i] - relax
            if in_p1:
                got = _clip(P1, count, ax, ay, b, P0)
            else:
                got = _clip(P0, count, ax, ay, b, P1)
            if got < 0:  # the half-plane holds the whole polygon: nothing to cut
                continue
            count = got
            in_p1 = not in_p1
            if count == 0:
                return 0, in_p1
    return count, in_p1


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def _nearest_on_polygon(P, count):
    """The point of the convex polygon P[:count] nearest the origin, when the origin lies outside."""
    best = np.inf
    y0 = 0.0
    y1 = 0.0
    for j in range(count):
        j1 = j + 1 if j + 1 < count else 0
        ax, ay = P[j, 0], P[j, 1]
        ex = P[j1, 0] - ax
        ey = P[j1, 1] - ay
        ee = ex * ex + ey * ey
        s = -(ax * ex + ay * ey) / ee if ee > 0.0 else 0.0
        s = min(max(s, 0.0), 1.0)
        px = ax + s * ex
        py = ay + s * ey
        d = px * px + py * py
        if d < best:
            best = d
            y0 = px
            y1 = py
    return y0, y1


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def _row(N, tau_p, lo, hi, k):
    """Constraint k of the polygon as c . y >= b: (cx, cy, b); k = 2i is tau_i >= lo_i, k = 2i + 1 is tau_i <= hi_i."""
    i = k // 2
    if k % 2 == 0:
        return N[i, 0], N[i, 1], lo[i] - tau_p[i]
    return -N[i, 0], -N[i, 1], tau_p[i] - hi[i]


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def _warm_point(N, tau_p, lo, hi, warm):
    """The KKT point of the active set in ``warm`` = [count, k0, k1] (count 1: the projection of 0 onto
    constraint k0's line, count 2: the vertex of k0 and k1): (accepted, y0, y1).

    Accepted only when every multiplier is >= 0 and every other constraint holds at the exact bounds:
    then it is the KKT point of the strictly convex problem, so its unique optimum.
    """
    count = int(warm[0])
    if count == 0:
        return False, 0.0, 0.0
    k0 = int(warm[1])
    ax, ay, a = _row(N, tau_p, lo, hi, k0)
    k1 = -1
    if count == 1:
        aa = ax * ax + ay * ay
        if not aa > 0.0:
            return False, 0.0, 0.0
        mu = a / aa  # y = mu c_k0, and the multiplier of k0 is mu
        if mu < 0.0:
            return False, 0.0, 0.0
        y0 = mu * ax
        y1 = mu * ay
    else:
        k1 = int(warm[2])
        bx, by, b = _row(N, tau_p, lo, hi, k1)
        det = ax * by - ay * bx
        aa = ax * ax + ay * ay
        bb = bx * bx + by * by
        if not abs(det) > 1e-12 * np.sqrt(aa * bb):  # parallel lines: no vertex
            return False, 0.0, 0.0
        y0 = (a * by - ay * b) / det  # [c_k0; c_k1] y = [a; b]
        y1 = (ax * b - a * bx) / det
        # y = mu0 c_k0 + mu1 c_k1 (stationarity of 1/2 |y|^2): the same 2 x 2 system, transposed
        mu0 = (y0 * by - y1 * bx) / det
        mu1 = (ax * y1 - ay * y0) / det
        if mu0 < 0.0 or mu1 < 0.0:
            return False, 0.0, 0.0
    for k in range(2 * tau_p.shape[0]):
        if k == k0 or k == k1:
            continue
        cx, cy, c = _row(N, tau_p, lo, hi, k)
        if cx * y0 + cy * y1 - c < 0.0:
            return False, 0.0, 0.0
    return True, y0, y1


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def _remember(N, tau_p, lo, hi, y0, y1, warm):
    """The active set of the optimum y (the at most two constraints it lies on, to 1e-9 of the scale) into warm."""
    scale = 1e-9 * (1.0 + np.sqrt(y0 * y0 + y1 * y1))
    best0 = best1 = np.inf
    k0 = k1 = -1
    for k in range(2 * tau_p.shape[0]):
        cx, cy, c = _row(N, tau_p, lo, hi, k)
        norm = np.sqrt(cx * cx + cy * cy)
        if not norm > 0.0:
            continue
        d = abs(cx * y0 + cy * y1 - c) / norm
        if d < best0:
            best1, k1 = best0, k0
            best0, k0 = d, k
        elif d < best1:
            best1, k1 = d, k
    if best1 <= scale:
        warm[0], warm[1], warm[2] = 2.0, k0, k1
    elif best0 <= scale:
        warm[0], warm[1], warm[2] = 1.0, k0, -1.0
    else:
        warm[0] = 0.0


#: the warm vertex's 6 x 6 Gram matrix G = B B^T is refused (the QR answers) when det G <= GRAM_CONDITION prod_a G_aa
#: (Hadamard's ratio, 1 for orthogonal rows, -> 0 as B becomes singular): on random poses of ipanema3 and cogiro it
#: refuses free sets from cond(B) ~150-360 up and keeps the solved tensions within 2.5e-12 of numpy's LU solve of B
#: (relative; docs/performance-log.md, alloc5); the loop's optimal active sets have ratios >= 2e-3
GRAM_CONDITION = 1e-4


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def _free_eliminate(AT, w, i0, i1, F):
    """F[:, n:n + 3] = AT_f^-1 [w | a_i0 | a_i1] by Gaussian elimination with partial pivoting of the augmented
    rows (AT_f: AT without the columns i0, i1, square); False when AT_f is (nearly) singular."""
    n, m = AT.shape
    scale = 0.0
    j = 0
    for i in range(m):  # column by column: AT is often the transposed view of a C-contiguous (m, n) array
        if i == i0 or i == i1:
            continue
        for a in range(n):
            t = AT[a, i]
            F[a, j] = t
            scale = max(scale, abs(t))
        j += 1
    for a in range(n):
        F[a, n] = w[a]
        F[a, n + 1] = AT[a, i0]
        F[a, n + 2] = AT[a, i1]
    # forward elimination with partial pivoting on the augmented rows
    for c in range(n):
        p = c
        best = abs(F[c, c])
        for a in range(c + 1, n):
            if abs(F[a, c]) > best:
                best = abs(F[a, c])
                p = a
        if not best > 1e-12 * scale:  # AT_f (nearly) singular: leave it to the QR
            return False
        if p != c:
            for col in range(c, n + 3):
                F[c, col], F[p, col] = F[p, col], F[c, col]
        inv = 1.0 / F[c, c]
        for a in range(c + 1, n):
            f = F[a, c] * inv
            for col in range(c + 1, n + 3):
                F[a, col] -= f * F[c, col]
    # back substitution, the three right-hand sides together
    for a in range(n - 1, -1, -1):
        inv = 1.0 / F[a, a]
        for col in range(n, n + 3):
            t = F[a, col]
            for c in range(a + 1, n):
                t -= F[a, c] * F[c, col]
            F[a, col] = t * inv
    return True


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def _active_cables(g00, g01, g11, z0, z1, i0, i1, b0, b1, tau, tau_p):
    """The warm vertex's two active cables: tau at their bounds b0, b1 and tau_p = b - c, with c = (Z^T Z)^-1 Z^T tau
    from Z^T Z = [[g00, g01], [g01, g11]] (= I + M^T M, so det >= 1) and Z^T tau = (z0, z1); returns c."""
    det = g00 * g11 - g01 * g01
    c0 = (g11 * z0 - g01 * z1) / det
    c1 = (g00 * z1 - g01 * z0) / det
    tau[i0] = b0
    tau[i1] = b1
    tau_p[i0] = b0 - c0
    tau_p[i1] = b1 - c1
    return c0, c1


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def _warm_vertex6(AT, w, lo, hi, k0, k1, tau, tau_p):
    """:func:`_warm_vertex` for n = 6, pivot-free, in scalars: 1 (accepted: tau, tau_p filled), 0 (not the optimum)
    or -1 (refused: the Gram matrix below is not positive definite or badly conditioned; the QR answers).
    tau and tau_p are scratch unless accepted.

    With B = AT_f (the 6 free cables' columns), B^-1 = B^T G^-1, G = B B^T = sum over the free cables of g g^T
    (symmetric positive definite when B is regular), factored once by 3x3 blocks
    (:func:`cdprlab.block_solve.block_factor`) and solved per right-hand side (``block_apply``).
    G X = w - a_i0 b0 - a_i1 b1 gives the free tensions tau_f = B^T X, and since B tau_f = G X, the products of
    :func:`_warm_vertex` need no M = B^-1 [a_i0 a_i1] = B^T Y (G Y = [a_i0 a_i1]): M^T tau_f = [a_i0 a_i1]^T X,
    Z^T Z = I + M^T M = I + [a_i0 a_i1]^T Y and tau - tau_p = [c; -M c] has free part -B^T Y c. Refused when
    det G <= GRAM_CONDITION prod_a G_aa (cond(G) = cond(B)^2).
    """
    i0 = k0 // 2
    i1 = k1 // 2
    b0 = lo[i0] if k0 % 2 == 0 else hi[i0]
    b1 = lo[i1] if k1 % 2 == 0 else hi[i1]
    lo_i, hi_i = min(i0, i1), max(i0, i1)
    # the 21 sums in three passes of at most 9 running sums: one pass with all of them spills them to memory
    s00 = s01 = s02 = s03 = s04 = s05 = 0.0
    for j in range(6):  # free cable j is cable i, skipping i0 and i1: a constant trip count, unrolled
        i = j + (j >= lo_i)
        i += i >= hi_i
        g0 = AT[0, i]
        s00 += g0 * g0
        s01 += g0 * AT[1, i]
        s02 += g0 * AT[2, i]
        s03 += g0 * AT[3, i]
        s04 += g0 * AT[4, i]
        s05 += g0 * AT[5, i]
    s11 = s12 = s13 = s14 = s15 = s22 = s23 = s24 = s25 = 0.0
    for j in range(6):
        i = j + (j >= lo_i)
        i += i >= hi_i
        g1, g2, g3, g4, g5 = AT[1, i], AT[2, i], AT[3, i], AT[4, i], AT[5, i]
        s11 += g1 * g1
        s12 += g1 * g2
        s13 += g1 * g3
        s14 += g1 * g4
        s15 += g1 * g5
        s22 += g2 * g2
        s23 += g2 * g3
        s24 += g2 * g4
        s25 += g2 * g5
    s33 = s34 = s35 = s44 = s45 = s55 = 0.0
    for j in range(6):
        i = j + (j >= lo_i)
        i += i >= hi_i
        g3, g4, g5 = AT[3, i], AT[4, i], AT[5, i]
        s33 += g3 * g3
        s34 += g3 * g4
        s35 += g3 * g5
        s44 += g4 * g4
        s45 += g4 * g5
        s55 += g5 * g5
    detA, detS, Ai, W, Si = block_factor(
        s00, s01, s02, s11, s12, s22, s03, s04, s05, s13, s14, s15, s23, s24, s25, s33, s34, s35, s44, s45, s55
    )  # fmt: skip
    if not (detA > 0.0 and detS > 0.0 and detA * detS > GRAM_CONDITION * (s00 * s11 * s22 * s33 * s44 * s55)):
        return -1
    B = (s03, s04, s05, s13, s14, s15, s23, s24, s25)
    p0, p1, p2, p3, p4, p5 = AT[0, i0], AT[1, i0], AT[2, i0], AT[3, i0], AT[4, i0], AT[5, i0]
    q0, q1, q2, q3, q4, q5 = AT[0, i1], AT[1, i1], AT[2, i1], AT[3, i1], AT[4, i1], AT[5, i1]
    x0, x1, x2, x3, x4, x5 = block_apply(
        Ai, W, Si, B,
        w[0] - p0 * b0 - q0 * b1, w[1] - p1 * b0 - q1 * b1, w[2] - p2 * b0 - q2 * b1,
        w[3] - p3 * b0 - q3 * b1, w[4] - p4 * b0 - q4 * b1, w[5] - p5 * b0 - q5 * b1,
    )  # fmt: skip
    for j in range(6):  # the free tensions tau_f = B^T X, inside their exact bounds
        i = j + (j >= lo_i)
        i += i >= hi_i
        t = AT[0, i] * x0 + AT[1, i] * x1 + AT[2, i] * x2 + AT[3, i] * x3 + AT[4, i] * x4 + AT[5, i] * x5
        if t < lo[i] or t > hi[i]:
            return 0
        tau[i] = t
    z0 = b0 - (p0 * x0 + p1 * x1 + p2 * x2 + p3 * x3 + p4 * x4 + p5 * x5)  # Z^T tau = b - M^T tau_f
    z1 = b1 - (q0 * x0 + q1 * x1 + q2 * x2 + q3 * x3 + q4 * x4 + q5 * x5)
    mu0 = z0 if k0 % 2 == 0 else -z0
    mu1 = z1 if k1 % 2 == 0 else -z1
    if mu0 < 0.0 or mu1 < 0.0:
        return 0
    y0, y1, y2, y3, y4, y5 = block_apply(Ai, W, Si, B, p0, p1, p2, p3, p4, p5)
    v0, v1, v2, v3, v4, v5 = block_apply(Ai, W, Si, B, q0, q1, q2, q3, q4, q5)
    g00 = 1.0 + (p0 * y0 + p1 * y1 + p2 * y2 + p3 * y3 + p4 * y4 + p5 * y5)  # Z^T Z = I + M^T M
    g01 = p0 * v0 + p1 * v1 + p2 * v2 + p3 * v3 + p4 * v4 + p5 * v5
    g11 = 1.0 + (q0 * v0 + q1 * v1 + q2 * v2 + q3 * v3 + q4 * v4 + q5 * v5)
    c0, c1 = _active_cables(g00, g01, g11, z0, z1, i0, i1, b0, b1, tau, tau_p)
    e0, e1, e2 = y0 * c0 + v0 * c1, y1 * c0 + v1 * c1, y2 * c0 + v2 * c1
    e3, e4, e5 = y3 * c0 + v3 * c1, y4 * c0 + v4 * c1, y5 * c0 + v5 * c1
    for j in range(6):  # tau_p = tau + M c on the free cables, M c = B^T (Y c)
        i = j + (j >= lo_i)
        i += i >= hi_i
        tau_p[i] = tau[i] + (AT[0, i] * e0 + AT[1, i] * e1 + AT[2, i] * e2 + AT[3, i] * e3 + AT[4, i] * e4
                             + AT[5, i] * e5)  # fmt: skip
    return 1


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def _warm_vertex(AT, w, lo, hi, warm, F, tau, tau_p, pivoting=False):
    """The KKT point of the two active bounds in ``warm`` = [2, k0, k1, .] found in tension space, without the QR
    (r = 2 only). Returns True, with tau and tau_p filled, when it is the optimum.

    With the active tensions fixed at their bounds b, the n free ones solve the square system
    AT_f tau_f = w - AT_a b. x = AT_f^-1 w and M = AT_f^-1 AT_a (n, 2), so tau_f = x - M b, by one Gaussian
    elimination with partial pivoting of [AT_f | w | AT_a] (:func:`_free_eliminate`); for n = 6 (unless
    ``pivoting``) the same test by the pivot-free normal equations in 3x3 blocks instead (:func:`_warm_vertex6`).
    Z = [I; -M] (active rows first) spans the null space of AT, so stationarity of 1/2 |tau|^2 projected on it
    gives the multipliers mu_k = s_k (Z^T tau)_k (s_k = +1 for a lower bound, -1 for an upper one). Accepted only
    when both are >= 0 and every free tension is inside its exact bounds: the KKT point of the strictly convex
    problem, so its unique optimum (:func:`_warm_point`'s test, in other coordinates). The least-norm solution
    is tau_p = tau - Z (Z^T Z)^-1 Z^T tau (tau - tau_p is tau's null-space part). F (n, n + 3) is scratch.
    """
    n, m = AT.shape
    k0 = int(warm[1])
    k1 = int(warm[2])
    i0 = k0 // 2
    i1 = k1 // 2
    if i0 == i1 or m != n + 2:
        return False
    if n == 6 and not pivoting:
        return _warm_vertex6(AT, w, lo, hi, k0, k1, tau, tau_p) == 1
    if not _free_eliminate(AT, w, i0, i1, F):
        return False
    b0 = lo[i0] if k0 % 2 == 0 else hi[i0]
    b1 = lo[i1] if k1 % 2 == 0 else hi[i1]
    z0 = b0
    z1 = b1
    g00 = 1.0
    g01 = 0.0
    g11 = 1.0
    j = 0
    for i in range(m):
        if i == i0 or i == i1:
            continue
        x, M0, M1 = F[j, n], F[j, n + 1], F[j, n + 2]
        t = x - M0 * b0 - M1 * b1
        if t < lo[i] or t > hi[i]:
            return False
        F[j, n] = t
        z0 -= M0 * t
        z1 -= M1 * t
        g00 += M0 * M0
        g01 += M0 * M1
        g11 += M1 * M1
        j += 1
    mu0 = z0 if k0 % 2 == 0 else -z0
    mu1 = z1 if k1 % 2 == 0 else -z1
    if mu0 < 0.0 or mu1 < 0.0:
        return False
    c0, c1 = _active_cables(g00, g01, g11, z0, z1, i0, i1, b0, b1, tau, tau_p)
    j = 0
    for i in range(m):
        if i != i0 and i != i1:
            t = F[j, n]
            tau[i] = t
            tau_p[i] = t + F[j, n + 1] * c0 + F[j, n + 2] * c1
            j += 1
    return True


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def allocate_r2(AT, w, lo, hi, tol, tau, H, V, beta, N, Rm, zc, tau_p, P0, P1, warm, F):
    """r = 2: feasible-polygon method, least 2-norm, warm-started. Returns (status, violation (N)).

    The polygon {y in R^2 : lo <= tau_p + N y <= hi} is built by clipping a square of half-width
    ||tau||_max + ||tau_p|| (which holds every solution, since ||y|| = ||tau - tau_p||) with the
    2m half-planes; tau = tau_p + N y* with y* its point nearest the origin. When it is empty, the
    polygon of the bounds widened by ``tol`` decides: non-empty is a marginally feasible wrench
    (its nearest point is used, violation <= tol), empty is INFEASIBLE (tau = tau_p). P0, P1
    (2m + 5, 2) are scratch.

    Warm start: ``warm`` (4,) = [count, k0, k1, how] holds the previous call's active set (constraint
    k = 2i: tau_i >= lo_i, 2i + 1: tau_i <= hi_i; count 0 = none). Two active bounds: their KKT point is
    solved first in tension space, without the QR (:func:`_warm_vertex`; F (n, n + 3) scratch) and taken when
    it passes the optimality test (it is then the unique optimum, the point the polygon would give up to
    rounding; N is then not computed). Otherwise the QR runs and, when 0 is infeasible, the KKT point of a
    one-bound set (:func:`_warm_point`) is tried before the polygon. ``how`` says which answered: 2 the
    QR-free vertex, 1 the KKT point after the QR, 0 the cold method. A zero ``warm`` is a cold start.
    """
    if warm[0] == 2.0 and _warm_vertex(AT, w, lo, hi, warm, F, tau, tau_p):
        warm[3] = 2.0
        # bound_violation(tau, lo, hi) is exactly 0 here: two tensions equal their bounds (b - b = +0) and the
        # vertex was accepted only with every other tension inside its exact bounds
        return FEASIBLE, 0.0
    warm[3] = 0.0
    if wrench_qr(AT, w, H, V, beta, N, Rm, zc, tau_p) == 0.0:
        warm[0] = 0.0
        return SINGULAR, np.inf
    n, m = AT.shape
    inside = True  # is y = 0 feasible?
    for i in range(m):
        if tau_p[i] < lo[i] or tau_p[i] > hi[i]:
            inside = False
            break
    y0 = 0.0
    y1 = 0.0
    feasible = True
    if inside:
        warm[0] = 0.0
    else:
        accepted, y0, y1 = _warm_point(N, tau_p, lo, hi, warm)
        if accepted:
            warm[3] = 1.0
        else:
            big = 0.0
            tp = 0.0
            for i in range(m):
                big += max(lo[i] * lo[i], hi[i] * hi[i])
                tp += tau_p[i] * tau_p[i]
            half = np.sqrt(big) + np.sqrt(tp) + 2.0 * tol + 1.0
            count, in_p1 = _polygon(N, tau_p, lo, hi, 0.0, half, P0, P1)
            if count == 0:
                count, in_p1 = _polygon(N, tau_p, lo, hi, tol, half, P0, P1)
            feasible = count > 0
            if feasible:
                y0, y1 = _nearest_on_polygon(P1 if in_p1 else P0, count)
                _remember(N, tau_p, lo, hi, y0, y1, warm)
            else:
                warm[0] = 0.0
    for i in range(m):
        tau[i] = tau_p[i] + N[i, 0] * y0 + N[i, 1] * y1
    v = bound_violation(tau, lo, hi)
    return (FEASIBLE if feasible else INFEASIBLE), v


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def allocate_qp(AT, w, lo, hi, tol, tau, H, V, beta, N, Rm, zc, tau_p, C, bb, y0, y, Jm, Rq, dq, zq, rv, uq, act):
    """r >= 1 (used for r > 2): least 2-norm by the dual active-set QP of :func:`cdprlab.tension.qp_project`.

    Returns (status, violation (N)). Scratch: C (2m, r), bb (2m,), y0, y, dq, zq, rv (r,),
    Jm, Rq (r, r), uq (r + 1,), act (r,) int64. INFEASIBLE (the QP's exact proof, or its
    iteration limit) gives tau = tau_p.
    """
    if wrench_qr(AT, w, H, V, beta, N, Rm, zc, tau_p) == 0.0:
        return SINGULAR, np.inf
    n, m = AT.shape
    r = m - n
    for i in range(m):
        for j in range(r):
            C[2 * i, j] = N[i, j]
            C[2 * i + 1, j] = -N[i, j]
        bb[2 * i] = lo[i] - tau_p[i]
        bb[2 * i + 1] = tau_p[i] - hi[i]
    for j in range(r):
        y0[j] = 0.0
    status, _ = qp_project(C, bb, y0, tol, y, Jm, Rq, dq, zq, rv, uq, act)
    feasible = status == QP_OPTIMAL
    if not feasible:
        for j in range(r):
            y[j] = 0.0
    _combine(tau_p, N, y, tau)
    v = bound_violation(tau, lo, hi)
    return (FEASIBLE if feasible else INFEASIBLE), v


class AllocationWork:
    """Scratch of the allocation kernels for n degrees of freedom and m cables (allocated once)."""

    def __init__(self, n: int, m: int) -> None:
        if m < n:
            raise ValueError(f"need m >= n cables, got m = {m} < n = {n}")
        r = max(m - n, 1)
        self.n, self.m = n, m
        self.tau = np.empty(m)
        self.H = np.empty((m, n))
        self.V = np.empty((m, n))
        self.beta = np.empty(n)
        self.N = np.empty((m, m - n))
        self.Rm = np.empty((n, n))
        self.zc = np.empty(n)
        self.tau_p = np.empty(m)
        self.P0 = np.empty((2 * m + 5, 2))
        self.P1 = np.empty((2 * m + 5, 2))
        self.warm = np.zeros(4)  # r = 2: the last active set and how it was answered (allocate_r2)
        self.F = np.empty((n, n + 3))  # r = 2: the warm vertex's augmented system (allocate_r2)
        self.C = np.empty((2 * m, r))
        self.bb = np.empty(2 * m)
        self.y0 = np.empty(r)
        self.y = np.empty(r)
        self.Jm = np.empty((r, r))
        self.Rq = np.empty((r, r))
        self.dq = np.empty(r)
        self.zq = np.empty(r)
        self.rv = np.empty(r)
        self.uq = np.empty(r + 1)
        self.act = np.empty(r, dtype=np.int64)

    def qr(self) -> tuple[np.ndarray, ...]:
        return (self.H, self.V, self.beta, self.N, self.Rm, self.zc, self.tau_p)

    def qp(self) -> tuple[np.ndarray, ...]:
        return (self.C, self.bb, self.y0, self.y, self.Jm, self.Rq, self.dq, self.zq, self.rv, self.uq, self.act)


def default_tolerance(lo, hi) -> float:
    """The bound tolerance used by :func:`distribute`: 1e-9 of the largest bound magnitude, at least 1e-9 N."""
    return 1e-9 * max(1.0, float(np.max(np.abs(lo))), float(np.max(np.abs(hi))))


def distribute(AT, wrench, t_min, t_max, tol: float | None = None, method: str = "auto"):
    """Least-2-norm tensions with AT tau = wrench and t_min <= tau <= t_max: (tau (m,), feasible, violation).

    Parameters
    ----------
    AT : array (n, m)
        Structure matrix (n = 3 planar, 6 spatial); AT tau is the cable wrench on the platform.
    wrench : array (n,)
        The wrench the cables must apply (N, N m).
    t_min, t_max : float or array (m,)
        Tension bounds (N).
    tol : float, optional
        Bound tolerance (N); default :func:`default_tolerance`.
    method : str
        "auto" (by r = m - n: r0, r1, r2, qp), or one of "r0", "r1", "r2", "qp" ("qp" needs r >= 1).

    Returns
    -------
    tau : array (m,)
        The optimum when feasible; otherwise the least-norm exact solution (AT tau = wrench holds,
        bounds do not). Never clipped.
    feasible : bool
    violation : float
        Largest bound violation of tau (N; <= tol when feasible).

    Raises
    ------
    ValueError
        For wrong shapes, m < n or a rank-deficient AT.
    """
    AT = np.ascontiguousarray(AT, dtype=float)
    if AT.ndim != 2:
        raise ValueError(f"AT must be a matrix (n, m), got shape {AT.shape}")
    n, m = AT.shape
    w = np.ascontiguousarray(wrench, dtype=float)
    if w.shape != (n,):
        raise ValueError(f"wrench must have shape ({n},), got {w.shape}")
    lo = np.ascontiguousarray(np.broadcast_to(np.asarray(t_min, dtype=float), (m,)))
    hi = np.ascontiguousarray(np.broadcast_to(np.asarray(t_max, dtype=float), (m,)))
    if np.any(lo >= hi):
        raise ValueError("every t_min must be below its t_max")
    tol = default_tolerance(lo, hi) if tol is None else float(tol)
    work = AllocationWork(n, m)
    r = m - n
    if method == "auto":
        method = "r0" if r == 0 else "r1" if r == 1 else "r2" if r == 2 else "qp"
    if method == "r0" and r == 0:
        status, v = allocate_r0(AT, w, lo, hi, tol, work.tau, *work.qr())
    elif method == "r1" and r == 1:
        status, v = allocate_r1(AT, w, lo, hi, tol, work.tau, *work.qr())
    elif method == "r2" and r == 2:
        k = work
        status, v = allocate_r2(
            AT, w, lo, hi, tol, k.tau, k.H, k.V, k.beta, k.N, k.Rm, k.zc, k.tau_p, k.P0, k.P1, k.warm, k.F
        )
    elif method == "qp" and r >= 1:
        k = work
        status, v = allocate_qp(
            AT, w, lo, hi, tol, k.tau, k.H, k.V, k.beta, k.N, k.Rm, k.zc, k.tau_p,
            k.C, k.bb, k.y0, k.y, k.Jm, k.Rq, k.dq, k.zq, k.rv, k.uq, k.act,
        )  # fmt: skip
    else:
        raise ValueError(f"method {method!r} does not apply to r = m - n = {r}")
    if status == SINGULAR:
        raise ValueError("the structure matrix is rank-deficient: the wrench cannot be allocated")
    return work.tau.copy(), bool(status == FEASIBLE), float(v)
