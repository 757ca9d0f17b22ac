"""Symmetric positive definite 6x6 systems in 3x3 blocks, in scalars: cofactor inverses and the Schur complement.

No square roots, no pivoting, no arrays: the functions take and return scalars and are inlined into their callers
(the spatial plant's and nominal model's M_eq solve, :mod:`cdprlab.models.spatial`; the r = 2 allocation's warm
vertex, :mod:`cdprlab.allocation`), so the compiler keeps every entry in registers. :func:`block_factor` factors
once, :func:`block_apply` solves for one right-hand side (call it once per right-hand side), :func:`block_solve`
is the two for one. A module of its own, below both callers, so that neither imports the other's folder.
"""

from __future__ import annotations

from numba import njit

from cdprlab.jit import NO_RUNTIME


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def sym3_inverse(a00, a01, a02, a11, a12, a22):
    """Inverse of a symmetric 3x3 matrix by cofactors: (det, i00, i01, i02, i11, i12, i22)."""
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    det = a00 * c00 + a01 * c01 + a02 * c02
    inv = 1.0 / det
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    return det, c00 * inv, c01 * inv, c02 * inv, c11 * inv, c12 * inv, c22 * inv


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def block_factor(
    a00, a01, a02, a11, a12, a22,
    c00, c01, c02, c10, c11, c12, c20, c21, c22,
    d00, d01, d02, d11, d12, d22,
):  # fmt: skip
    """The factors of [[A, B], [B^T, C]] (symmetric 6x6 in 3x3 blocks, A and C by their upper triangles, B row-major)
    for :func:`block_apply`: (det A, det S, A^-1, W, S^-1), S = C - B^T A^-1 B the Schur complement, A^-1 and S^-1
    as tuples of their upper triangles (6), W = A^-1 B row-major (9).

    Cofactor inverses of A and S (two divisions, no square roots); both determinants are > 0 exactly when the
    matrix is positive definite (the factors are not valid otherwise).
    """
    detA, p00, p01, p02, p11, p12, p22 = sym3_inverse(a00, a01, a02, a11, a12, a22)
    # W = A^-1 B
    w00 = p00 * c00 + p01 * c10 + p02 * c20
    w01 = p00 * c01 + p01 * c11 + p02 * c21
    w02 = p00 * c02 + p01 * c12 + p02 * c22
    w10 = p01 * c00 + p11 * c10 + p12 * c20
    w11 = p01 * c01 + p11 * c11 + p12 * c21
    w12 = p01 * c02 + p11 * c12 + p12 * c22
    w20 = p02 * c00 + p12 * c10 + p22 * c20
    w21 = p02 * c01 + p12 * c11 + p22 * c21
    w22 = p02 * c02 + p12 * c12 + p22 * c22
    q00 = d00 - (c00 * w00 + c10 * w10 + c20 * w20)
    q01 = d01 - (c00 * w01 + c10 * w11 + c20 * w21)
    q02 = d02 - (c00 * w02 + c10 * w12 + c20 * w22)
    q11 = d11 - (c01 * w01 + c11 * w11 + c21 * w21)
    q12 = d12 - (c01 * w02 + c11 * w12 + c21 * w22)
    q22 = d22 - (c02 * w02 + c12 * w12 + c22 * w22)
    detS, n00, n01, n02, n11, n12, n22 = sym3_inverse(q00, q01, q02, q11, q12, q22)
    Ai = (p00, p01, p02, p11, p12, p22)
    W = (w00, w01, w02, w10, w11, w12, w20, w21, w22)
    Si = (n00, n01, n02, n11, n12, n22)
    return detA, detS, Ai, W, Si


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def block_apply(Ai, W, Si, B, e0, e1, e2, e3, e4, e5):
    """x = [[A, B], [B^T, C]]^-1 e from the factors Ai, W, Si of :func:`block_factor` and B (9, row-major):
    (x0, ..., x5). Tuples rather than scalars: CPython passes a call of more than 30 arguments as one *args tuple,
    which numba cannot inline."""
    p00, p01, p02, p11, p12, p22 = Ai
    w00, w01, w02, w10, w11, w12, w20, w21, w22 = W
    n00, n01, n02, n11, n12, n22 = Si
    c00, c01, c02, c10, c11, c12, c20, c21, c22 = B
    # block solve: x2 = S^-1 (e2 - B^T A^-1 e1), x1 = A^-1 (e1 - B x2)
    z0 = p00 * e0 + p01 * e1 + p02 * e2  # A^-1 e1
    z1 = p01 * e0 + p11 * e1 + p12 * e2
    z2 = p02 * e0 + p12 * e1 + p22 * e2
    g0 = e3 - (c00 * z0 + c10 * z1 + c20 * z2)
    g1 = e4 - (c01 * z0 + c11 * z1 + c21 * z2)
    g2 = e5 - (c02 * z0 + c12 * z1 + c22 * z2)
    y3 = n00 * g0 + n01 * g1 + n02 * g2
    y4 = n01 * g0 + n11 * g1 + n12 * g2
    y5 = n02 * g0 + n12 * g1 + n22 * g2
    x0 = z0 - (w00 * y3 + w01 * y4 + w02 * y5)
    x1 = z1 - (w10 * y3 + w11 * y4 + w12 * y5)
    x2 = z2 - (w20 * y3 + w21 * y4 + w22 * y5)
    return x0, x1, x2, y3, y4, y5


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def block_solve(
    a00, a01, a02, a11, a12, a22,
    c00, c01, c02, c10, c11, c12, c20, c21, c22,
    d00, d01, d02, d11, d12, d22,
    e0, e1, e2, e3, e4, e5,
):  # fmt: skip
    """x of [[A, B], [B^T, C]] x = e for a symmetric positive definite 6x6 matrix in 3x3 blocks (A, C by their
    upper triangles, B row-major): (det A, det S, x0, ..., x5), S = C - B^T A^-1 B the Schur complement
    (:func:`block_factor`, then :func:`block_apply`; both determinants are > 0 exactly when the matrix is
    positive definite, x is not valid otherwise).
    """
    detA, detS, Ai, W, Si = block_factor(
        a00, a01, a02, a11, a12, a22, c00, c01, c02, c10, c11, c12, c20, c21, c22, d00, d01, d02, d11, d12, d22
    )  # fmt: skip
    B = (c00, c01, c02, c10, c11, c12, c20, c21, c22)
    x0, x1, x2, x3, x4, x5 = block_apply(Ai, W, Si, B, e0, e1, e2, e3, e4, e5)
    return detA, detS, x0, x1, x2, x3, x4, x5
