"""What a real cable robot measures and how its drives respond (issue 14's building blocks).

* Forward kinematics: the pose from cable lengths by Levenberg-Marquardt on the squared
  length residuals (Pott, ARK 2010; Patel, Nguyen, Caverly, Mech. Mach. Theory 183, 2023),
  with an analytic Jacobian, warm-started from a previous pose, or from the linear
  least-squares "intersection" guess (Schmidt and Pott, IROS 2015) when there is none.
* Homing: the unknown initial lengths of relative encoders, estimated jointly with the poses
  over several samples (as CASPR's FKLeastSquares.ComputeInitialLengths does).
* Encoders: counts per revolution, quantisation, absolute or relative with an unknown offset,
  cable length from the drum angle with an optional groove pitch.
* Velocity from the encoder stream: a first-order low-pass on the backward difference.
* Drives: a current loop as a first-order lag of a given bandwidth with torque and torque-rate
  limits, evaluated in closed form at any time inside a sub-step (exact for the lag).

Geometry arrays: planar robots use ``geom`` of shape (m, 4) = (a_x, a_y, b_x, b_y) as
:func:`cdprlab.kinematics.pack_geometry`; spatial robots (m, 6) = (a_x, a_y, a_z, b_x, b_y, b_z).
Poses: planar X = (x, y, phi); spatial X = (x, y, z, qw, qx, qy, qz), a unit quaternion that
rotates the platform frame into the base frame. Rotation increments are taken in the base frame
(R <- exp([d theta]x) R), the frame of the spatial twist (docs/conventions.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from cdprlab.core.kernels import JIT, JIT_INLINE
from cdprlab.errors import ConfigError, KinematicsError
from cdprlab.models.spatial import quat_exp, quat_log, quat_multiply, quat_to_matrix

# status codes of the compiled FK
FK_CONVERGED, FK_MAX_ITER, FK_SINGULAR = 0, 1, 2
FK_STATUS = {FK_CONVERGED: "converged", FK_MAX_ITER: "no convergence", FK_SINGULAR: "singular"}


@njit(**JIT_INLINE)
def _rotate_quat(q, dx, dy, dz, tmp):
    """q <- exp(d theta / 2) (x) q, renormalised: a base-frame rotation increment (tmp: 8 floats)."""
    tmp[4] = dx
    tmp[5] = dy
    tmp[6] = dz
    quat_exp(tmp[4:7], tmp[0:4])
    quat_multiply(tmp[0:4], q, tmp[4:8])
    norm = np.sqrt(tmp[4] * tmp[4] + tmp[5] * tmp[5] + tmp[6] * tmp[6] + tmp[7] * tmp[7])
    for c in range(4):
        q[c] = tmp[4 + c] / norm


# ----------------------------------------------------------------------------- forward kinematics
@njit(**JIT)
def _fk_residual(geom, lengths, X, R, res, G):
    """Scaled squared residuals r_i = (|B_i - a_i|^2 - l_i^2) / (2 l_i) and their Jacobian G (m, n).

    The scaling makes r_i ~ L_i - l_i near the solution, so that a least-squares fit of
    inconsistent (quantised) lengths weights every cable alike; returns sum r_i^2.
    """
    m = geom.shape[0]
    cost = 0.0
    if geom.shape[1] == 4:
        c = np.cos(X[2])
        s = np.sin(X[2])
        for i in range(m):
            rbx = c * geom[i, 2] - s * geom[i, 3]
            rby = s * geom[i, 2] + c * geom[i, 3]
            dx = X[0] + rbx - geom[i, 0]
            dy = X[1] + rby - geom[i, 1]
            inv = 0.5 / lengths[i]
            r = (dx * dx + dy * dy - lengths[i] * lengths[i]) * inv
            res[i] = r
            cost += r * r
            G[i, 0] = 2.0 * dx * inv
            G[i, 1] = 2.0 * dy * inv
            G[i, 2] = 2.0 * (rbx * dy - rby * dx) * inv
    else:
        quat_to_matrix(X[3:7], R)
        for i in range(m):
            rb0 = R[0, 0] * geom[i, 3] + R[0, 1] * geom[i, 4] + R[0, 2] * geom[i, 5]
            rb1 = R[1, 0] * geom[i, 3] + R[1, 1] * geom[i, 4] + R[1, 2] * geom[i, 5]
            rb2 = R[2, 0] * geom[i, 3] + R[2, 1] * geom[i, 4] + R[2, 2] * geom[i, 5]
            d0 = X[0] + rb0 - geom[i, 0]
            d1 = X[1] + rb1 - geom[i, 1]
            d2 = X[2] + rb2 - geom[i, 2]
            inv = 0.5 / lengths[i]
            r = (d0 * d0 + d1 * d1 + d2 * d2 - lengths[i] * lengths[i]) * inv
            res[i] = r
            cost += r * r
            G[i, 0] = 2.0 * d0 * inv
            G[i, 1] = 2.0 * d1 * inv
            G[i, 2] = 2.0 * d2 * inv
            G[i, 3] = 2.0 * (rb1 * d2 - rb2 * d1) * inv
            G[i, 4] = 2.0 * (rb2 * d0 - rb0 * d2) * inv
            G[i, 5] = 2.0 * (rb0 * d1 - rb1 * d0) * inv
    return cost


@njit(**JIT)
def _cholesky_solve(A, b, n, x):
    """Solve the SPD system A x = b in place of a copy (A is overwritten by its factor); False if not SPD."""
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= A[j, k] * A[j, k]
        if not d > 0.0:
            return False
        d = np.sqrt(d)
        A[j, j] = d
        for i in range(j + 1, n):
            v = A[i, j]
            for k in range(j):
                v -= A[i, k] * A[j, k]
            A[i, j] = v / d
    for i in range(n):
        v = b[i]
        for k in range(i):
            v -= A[i, k] * x[k]
        x[i] = v / A[i, i]
    for i in range(n - 1, -1, -1):
        v = x[i]
        for k in range(i + 1, n):
            v -= A[k, i] * x[k]
        x[i] = v / A[i, i]
    return True


@njit(**JIT)
def _apply_step(X, step, n, out, tmp):
    """out = X moved by the increment step (n,): translation added, rotation applied in the base frame."""
    for c in range(X.shape[0]):
        out[c] = X[c]
    for c in range(3):
        out[c] += step[c]
    if n == 6:
        _rotate_quat(out[3:7], step[3], step[4], step[5], tmp)


@njit(**JIT_INLINE)
def _fk_views(work, m, n, p):
    """The scratch of :func:`fk_work` cut into its views: two m-vectors, two (m, n), two (n, n), two n-vectors,
    a pose, a rotation matrix and 8 floats."""
    off = 0
    v0 = work[off : off + m]
    off += m
    v1 = work[off : off + m]
    off += m
    G0 = work[off : off + m * n].reshape((m, n))
    off += m * n
    G1 = work[off : off + m * n].reshape((m, n))
    off += m * n
    A0 = work[off : off + n * n].reshape((n, n))
    off += n * n
    A1 = work[off : off + n * n].reshape((n, n))
    off += n * n
    g = work[off : off + n]
    off += n
    step = work[off : off + n]
    off += n
    Xt = work[off : off + p]
    off += p
    R = work[off : off + 9].reshape((3, 3))
    off += 9
    return v0, v1, G0, G1, A0, A1, g, step, Xt, R, work[off : off + 8]


@njit(**JIT_INLINE)
def _normal_equations(G, r, sign, g, A, m, n):
    """g = sign G^T r and A = G^T G (n x n) for the first m rows of G."""
    for a in range(n):
        s = 0.0
        for i in range(m):
            s += G[i, a] * r[i]
        g[a] = sign * s
        for b in range(n):
            s = 0.0
            for i in range(m):
                s += G[i, a] * G[i, b]
            A[a, b] = s


@njit(**JIT)
def fk_solve(geom, lengths, X, tol, max_iter, work):
    """Levenberg-Marquardt forward kinematics, in place on the pose X (warm start = its value).

    ``work`` is scratch of at least 2 m n + 2 n^2 + 2 m + 2 n + 24 floats (:func:`fk_work`).
    Returns (status, iterations, rms length residual in m). Stops when the pose error left
    after the last step is below ``tol`` (m and rad): the step itself is below tol, or below
    sqrt(0.1 tol L_min) where Gauss-Newton's quadratic convergence leaves step^2 / L_min.
    """
    m = geom.shape[0]
    n = 3 if geom.shape[1] == 4 else 6
    res, res_t, G, Gt, A, Af, g, step, Xt, R, tmp = _fk_views(work, m, n, X.shape[0])
    cost = _fk_residual(geom, lengths, X, R, res, G)
    mu = 1e-6  # nearly Gauss-Newton from a good start; raised only when a step fails
    status = FK_MAX_ITER
    it = 0
    scale = 0.0
    for i in range(m):
        scale += lengths[i] * lengths[i]
    floor = tol * tol * tol * tol * scale
    shortest = np.inf
    for i in range(m):
        shortest = min(shortest, lengths[i])
    while it < max_iter:
        it += 1
        _normal_equations(G, res, -1.0, g, A, m, n)
        accepted = False
        while not accepted:
            for a in range(n):
                for b in range(n):
                    Af[a, b] = A[a, b]
                Af[a, a] += mu * (A[a, a] + 1e-12)
            if not _cholesky_solve(Af, g, n, step):
                status = FK_SINGULAR
                break
            _apply_step(X, step, n, Xt, tmp)
            cost_t = _fk_residual(geom, lengths, Xt, R, res_t, Gt)
            if cost_t <= cost:
                accepted = True
                for c in range(X.shape[0]):
                    X[c] = Xt[c]
                for i in range(m):
                    res[i] = res_t[i]
                    for a in range(n):
                        G[i, a] = Gt[i, a]
                cost = cost_t
                mu = max(mu / 10.0, 1e-15)
            else:
                mu *= 10.0
                if mu > 1e12:
                    break
        if status == FK_SINGULAR:
            break
        size = 0.0
        for a in range(n):
            size = max(size, abs(step[a]))
        # Gauss-Newton leaves an error ~ step^2 / L after a step, so a step below sqrt(tol L) is the last
        if size < tol or size * size < 0.1 * tol * shortest or cost < floor or not accepted:
            status = FK_CONVERGED
            break
    return status, it, np.sqrt(cost / m)


def fk_work(m: int, n: int) -> np.ndarray:
    """Scratch for :func:`fk_solve` (allocated once per run, not per solve)."""
    return np.empty(2 * m * n + 2 * n * n + 2 * m + 2 * n + 24)


@njit(cache=True, error_model="numpy")
def intersection_guess(geom, lengths, X):
    """Position by linear least squares from differences of the sphere equations, at the orientation in X.

    With the orientation fixed, |p - c_i| = l_i with c_i = a_i - R b_i; subtracting the mean
    equation leaves a linear system in p. For spatial robots a second candidate takes x, y from
    that fit and z from the spheres below the anchors (a suspended robot, where z is
    ill-conditioned); the candidate whose spheres fit better is kept. In place on X.
    """
    m = geom.shape[0]
    planar = geom.shape[1] == 4
    d = 2 if planar else 3
    C = np.empty((m, 3))
    if planar:
        c = np.cos(X[2])
        s = np.sin(X[2])
        for i in range(m):
            C[i, 0] = geom[i, 0] - (c * geom[i, 2] - s * geom[i, 3])
            C[i, 1] = geom[i, 1] - (s * geom[i, 2] + c * geom[i, 3])
            C[i, 2] = 0.0
    else:
        R = np.empty((3, 3))
        quat_to_matrix(X[3:7], R)
        for i in range(m):
            for a in range(3):
                C[i, a] = geom[i, a] - (R[a, 0] * geom[i, 3] + R[a, 1] * geom[i, 4] + R[a, 2] * geom[i, 5])
    rhs = np.empty(m)
    for i in range(m):
        rhs[i] = C[i, 0] ** 2 + C[i, 1] ** 2 + C[i, 2] ** 2 - lengths[i] ** 2
    mean_c = np.zeros(3)
    mean_r = 0.0
    for i in range(m):
        for a in range(3):
            mean_c[a] += C[i, a] / m
        mean_r += rhs[i] / m
    M = np.empty((m, d))
    b = np.empty(m)
    for i in range(m):
        for a in range(d):
            M[i, a] = 2.0 * (C[i, a] - mean_c[a])
        b[i] = rhs[i] - mean_r
    N = M.T @ M
    Mb = M.T @ b
    sol = np.linalg.solve(N, Mb)
    for a in range(d):
        X[a] = sol[a]
    if planar:
        return
    # With anchors at nearly one height z is ill-conditioned, and a suspended platform's mirror
    # image above the anchors fits the spheres too: also try the plane fit with z from the spheres
    # below the anchors, and keep the candidate whose spheres fit better.
    sol2 = np.linalg.solve(np.ascontiguousarray(N[:2, :2]), Mb[:2])
    z = 0.0
    for i in range(m):
        h2 = lengths[i] ** 2 - (sol2[0] - C[i, 0]) ** 2 - (sol2[1] - C[i, 1]) ** 2
        z += (C[i, 2] - np.sqrt(max(h2, 0.0))) / m
    fit1 = 0.0
    fit2 = 0.0
    for i in range(m):
        r1 = (X[0] - C[i, 0]) ** 2 + (X[1] - C[i, 1]) ** 2 + (X[2] - C[i, 2]) ** 2 - lengths[i] ** 2
        r2 = (sol2[0] - C[i, 0]) ** 2 + (sol2[1] - C[i, 1]) ** 2 + (z - C[i, 2]) ** 2 - lengths[i] ** 2
        fit1 += r1 * r1
        fit2 += r2 * r2
    if not fit2 >= fit1:
        X[0] = sol2[0]
        X[1] = sol2[1]
        X[2] = z


@dataclass(frozen=True)
class FKResult:
    """Forward kinematics outcome: pose, rms length residual (m), iterations and a convergence flag."""

    pose: np.ndarray
    residual: float
    iterations: int
    converged: bool
    status: str


def pose_dof(geom: np.ndarray) -> tuple[int, int]:
    """(n, pose size) of a packed geometry: planar (3, 3) or spatial (6, 7)."""
    if geom.ndim != 2 or geom.shape[1] not in (4, 6):
        raise ValueError(f"geometry must have shape (m, 4) (planar) or (m, 6) (spatial), got {geom.shape}")
    return (3, 3) if geom.shape[1] == 4 else (6, 7)


def forward_kinematics(geom, lengths, guess=None, tol: float = 1e-13, max_iter: int = 100) -> FKResult:
    """Pose whose cable lengths are ``lengths`` (Levenberg-Marquardt on the squared residuals).

    Parameters
    ----------
    geom : ndarray, shape (m, 4) or (m, 6)
        Packed anchors and platform points (see the module docstring), m.
    lengths : array_like, shape (m,)
        Measured cable lengths (m); inconsistent lengths give the least-squares pose.
    guess : array_like, shape (3,) or (7,), optional
        A previous pose (warm start). Without it the intersection method gives the start, at
        phi = 0 / the identity orientation.
    tol : float
        Step size (m, rad) at which the iteration stops.

    Returns
    -------
    FKResult
        ``pose`` (3,) or (7,), ``residual`` the rms of L(pose) - lengths (m), ``iterations``,
        ``converged``. Non-convergence is reported in the result, not raised: callers decide
        (the loop records it as an event).
    """
    geom = np.ascontiguousarray(geom, dtype=float)
    n, size = pose_dof(geom)
    target = np.ascontiguousarray(lengths, dtype=float)
    if target.shape != (geom.shape[0],):
        raise ValueError(f"lengths must have shape ({geom.shape[0]},), got {target.shape}")
    if not np.all(target > 0.0):
        raise KinematicsError("forward kinematics: cable lengths must be positive")
    if guess is None:
        X = np.zeros(size)
        if size == 7:
            X[3] = 1.0
        intersection_guess(geom, target, X)
    else:
        X = np.array(guess, dtype=float)
        if X.shape != (size,):
            raise ValueError(f"guess must have shape ({size},), got {X.shape}")
    status, iterations, residual = fk_solve(geom, target, X, tol, max_iter, fk_work(geom.shape[0], n))
    return FKResult(X, float(residual), int(iterations), status == FK_CONVERGED, FK_STATUS[status])


@njit(**JIT)
def differential_fk_step(geom, lengths_prev, lengths, X, work):
    """One step of differential forward kinematics, in place on X: X <- X (+) J^+(X) (l_k - l_(k-1)).

    The twist X' = J^+ L' integrated over one sample by forward Euler with the length increment of
    the encoders (J^+ = (J^T J)^-1 J^T, least squares for m > n), J = dL/dX at the previous pose X
    (rotation increments in the base frame, as :func:`fk_solve`). ``work``: scratch from
    :func:`fk_work`. Returns False (X unchanged) when J^T J is singular. Its error is local:
    O(|dl|^2 / L) per step, so it drifts, and a periodic :func:`fk_solve` corrects it
    (docs/sensing.md, "Differential forward kinematics").
    """
    m = geom.shape[0]
    n = 3 if geom.shape[1] == 4 else 6
    ones, res, G, _, A, _, g, step, Xt, R, tmp = _fk_views(work, m, n, X.shape[0])
    for i in range(m):
        ones[i] = 1.0
    # at unit lengths the residual's Jacobian rows are d_i = p + R b_i - a_i and r_i = (|d_i|^2 - 1) / 2
    _fk_residual(geom, ones, X, R, res, G)
    for i in range(m):
        inv = 1.0 / np.sqrt(1.0 + 2.0 * res[i])
        for a in range(n):
            G[i, a] *= inv  # row i of J: d_i^T / L_i (the unit vector, and its moment for rotations)
    for i in range(m):
        res[i] = lengths[i] - lengths_prev[i]
    _normal_equations(G, res, 1.0, g, A, m, n)
    if not _cholesky_solve(A, g, n, step):
        return False
    _apply_step(X, step, n, Xt, tmp)
    for c in range(X.shape[0]):
        X[c] = Xt[c]
    return True


def differential_fk(J: np.ndarray, Ldot) -> np.ndarray:
    """Twist X' = J^+ L' from cable speeds (least squares for m > n); J is (m, n) with L' = J X'."""
    return np.linalg.lstsq(np.asarray(J, float), np.asarray(Ldot, float), rcond=None)[0]


# ----------------------------------------------------------------------------- homing
def estimate_initial_lengths(
    geom, relative_lengths, poses_guess, lengths_guess, tol: float = 1e-12, max_iter: int = 50
) -> tuple[np.ndarray, np.ndarray, float]:
    """Unknown initial lengths of relative encoders, estimated jointly with the poses (homing).

    Parameters
    ----------
    geom : ndarray, shape (m, 4) or (m, 6)
        Packed geometry (see the module docstring).
    relative_lengths : array_like, shape (K, m)
        Cable length changes since power-on, l_ik - l0_i (m), at K poses.
    poses_guess : array_like, shape (K, 3) or (K, 7)
        Rough poses (e.g. the commanded ones).
    lengths_guess : array_like, shape (m,)
        Rough initial lengths l0 (e.g. from the nominal home pose).

    Returns
    -------
    (l0, poses, rms) : the estimated initial lengths (m,), the poses (K, size) and the rms
    length residual (m). Needs m K >= n K + m measurements (e.g. K >= 4 poses for m = 8,
    n = 6) at poses that excite every cable; raises KinematicsError when the problem is
    singular (too few or degenerate poses) or does not converge.
    """
    geom = np.ascontiguousarray(geom, dtype=float)
    n, size = pose_dof(geom)
    rel = np.asarray(relative_lengths, dtype=float)
    poses = np.array(poses_guess, dtype=float)
    l0 = np.array(lengths_guess, dtype=float)
    K, m = rel.shape
    if poses.shape != (K, size) or l0.shape != (m,) or m != geom.shape[0]:
        raise ValueError("relative_lengths (K, m), poses_guess (K, size) and lengths_guess (m,) do not match")
    if m * K < n * K + m:
        raise KinematicsError(f"homing needs m K >= n K + m measurements: {K} poses of {m} cables are too few")
    R = np.empty((3, 3))
    res = np.empty(m)
    G = np.empty((m, n))
    tmp = np.empty(8)
    rms = np.inf
    for _ in range(max_iter):
        # residual L_i(X_k) - l0_i - rel_ik and its Jacobian in (pose increments, l0)
        F = np.zeros(K * m)
        D = np.zeros((K * m, K * n + m))
        for k in range(K):
            target = l0 + rel[k]
            if np.any(target <= 0.0):
                raise KinematicsError("homing: an estimated cable length is not positive")
            _fk_residual(geom, target, poses[k], R, res, G)
            # (|d|^2 - l^2) / (2 l) is L - l to second order; use the exact L - l and dL/dX = (l / L) G
            Lk = np.sqrt(target**2 + 2.0 * target * res)
            F[k * m : (k + 1) * m] = Lk - target
            D[k * m : (k + 1) * m, k * n : (k + 1) * n] = (target / Lk)[:, None] * G
            D[k * m : (k + 1) * m, K * n :] = -np.eye(m)
        step, _, rank, _ = np.linalg.lstsq(D, -F, rcond=None)
        if rank < D.shape[1]:
            raise KinematicsError(
                f"homing: the poses do not determine the initial lengths (rank {rank} < {D.shape[1]}); "
                "use more poses, spread over the workspace"
            )
        for k in range(K):
            _apply_step(poses[k].copy(), step[k * n : (k + 1) * n], n, poses[k], tmp)
        l0 = l0 + step[K * n :]
        rms = float(np.sqrt(np.mean(F**2)))
        if np.max(np.abs(step)) < tol:
            return l0, poses, rms
    raise KinematicsError(f"homing did not converge in {max_iter} iterations (rms residual {rms:.3g} m)")


# ----------------------------------------------------------------------------- encoders
@dataclass(frozen=True)
class Encoder:
    """A drum encoder: counts per drum revolution, absolute or relative, optional groove pitch.

    The cable length follows the drum angle q as L - L_ref = r_eff (q - q_ref) (the sign of
    docs/conventions.md: a positive drum angle pays out cable), r_eff = sqrt(r^2 + (p / 2 pi)^2)
    for a helical groove of pitch p (m per turn) on a drum of radius r.
    """

    counts_per_rev: int = 2**17
    absolute: bool = False
    pitch: float = 0.0

    def __post_init__(self) -> None:
        if isinstance(self.counts_per_rev, bool) or not isinstance(self.counts_per_rev, int):
            raise ConfigError("", "sensing.counts_per_rev", "must be an integer")
        if self.counts_per_rev < 1:
            raise ConfigError("", "sensing.counts_per_rev", f"must be at least 1, got {self.counts_per_rev}")
        if not np.isfinite(self.pitch) or self.pitch < 0.0:
            raise ConfigError("", "sensing.pitch", f"must be a finite non-negative length (m), got {self.pitch}")

    def length_per_radian(self, drum_radius: float) -> float:
        """dL/dq (m/rad) including the groove pitch."""
        return float(np.hypot(drum_radius, self.pitch / (2.0 * np.pi)))

    def resolution(self, drum_radius: float) -> float:
        """Cable length per count (m)."""
        return 2.0 * np.pi * self.length_per_radian(drum_radius) / self.counts_per_rev


@njit(**JIT)
def encoder_counts(q, counts_per_rev, offset, counts):
    """Integer counts floor(q cpr / 2 pi + offset) per drum (offset 0 for an absolute encoder)."""
    k = counts_per_rev / (2.0 * np.pi)
    for i in range(q.shape[0]):
        counts[i] = np.floor(q[i] * k + offset[i])


@njit(**JIT)
def lengths_from_counts(counts, counts_ref, lengths_ref, per_count, lengths):
    """L_i = L_ref,i + per_count (c_i - c_ref,i): the length the controller believes (m).

    The half-count shift puts the estimate at the centre of the quantisation interval.
    """
    for i in range(counts.shape[0]):
        lengths[i] = lengths_ref[i] + per_count * (counts[i] - counts_ref[i] + 0.5)


@njit(**JIT)
def velocity_filter(X, X_prev, Xdot_prev, dt, beta, out, tmp):
    """Xdot_hat = (1 - beta) Xdot_hat_prev + beta (X - X_prev) / dt (first-order low-pass on the difference).

    beta = 1 - exp(-2 pi f_c dt) for a cut-off f_c; spatial poses (size 7) differ by the
    base-frame rotation vector of q q_prev^* (``quat_log``). ``tmp``: 8 floats of scratch.
    """
    for a in range(3):
        out[a] = (1.0 - beta) * Xdot_prev[a] + beta * (X[a] - X_prev[a]) / dt
    if X.shape[0] == 3:
        return
    tmp[0] = X_prev[3]
    for c in range(1, 4):
        tmp[c] = -X_prev[3 + c]
    quat_multiply(X[3:7], tmp[0:4], tmp[4:8])
    quat_log(tmp[4:8], tmp[0:3])
    for a in range(3):
        out[3 + a] = (1.0 - beta) * Xdot_prev[3 + a] + beta * tmp[a] / dt


# ----------------------------------------------------------------------------- drives
@dataclass(frozen=True)
class Drive:
    """A current-loop drive: first-order lag of bandwidth f_c, torque and torque-rate limits (drum side).

    ``bandwidth = inf`` and infinite limits give the ideal drive of the paper (torque = command).
    Friction at the motor is the robot's ``motor_damping`` / ``motor_coulomb`` (eq. 5), not a
    drive parameter, so it is modelled once.
    """

    bandwidth: float = float("inf")  # Hz
    torque_limit: float = float("inf")  # N m at the drum
    rate_limit: float = float("inf")  # N m / s at the drum

    def __post_init__(self) -> None:
        for key in ("bandwidth", "torque_limit", "rate_limit"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0.0:
                raise ConfigError("", f"drives.{key}", f"must be a positive number (inf for none), got {value!r}")

    @property
    def pole(self) -> float:
        """The lag's pole 2 pi f_c (rad/s)."""
        return 2.0 * np.pi * self.bandwidth

    def packed(self) -> np.ndarray:
        return np.array([self.pole, self.torque_limit, self.rate_limit])


DRIVE_SATURATED, DRIVE_RATE_LIMITED = 1, 2


@njit(**JIT_INLINE)
def drive_target(command, torque_limit):
    """The command the current loop tracks, limited to the drive's torque; flag 1 when limited."""
    if command > torque_limit:
        return torque_limit, DRIVE_SATURATED
    if command < -torque_limit:
        return -torque_limit, DRIVE_SATURATED
    return command, 0


@njit(**JIT_INLINE)
def drive_torque_at(tau0, target, s, pole, rate_limit):
    """Drive torque s >= 0 seconds after a sub-step start where it was tau0, tracking ``target``.

    The exact solution of tau' = clamp(pole (target - tau), -rate_limit, rate_limit): a ramp at
    the rate limit while the lag would be faster (flag 2), then the lag's exponential. For an
    ideal drive (pole = rate_limit = inf) the torque is the target at once.
    """
    e0 = target - tau0
    if e0 == 0.0:
        return target, 0
    sign = 1.0 if e0 > 0.0 else -1.0
    knee = 0.0 if pole == np.inf else rate_limit / pole  # |error| below which the lag is slower than the limit
    if abs(e0) <= knee or rate_limit == np.inf:
        if pole == np.inf:
            return target, 0
        return target - e0 * np.exp(-pole * s), 0
    t_ramp = (abs(e0) - knee) / rate_limit
    if s <= t_ramp:
        return tau0 + sign * rate_limit * s, DRIVE_RATE_LIMITED
    if pole == np.inf:
        return target, DRIVE_RATE_LIMITED
    return target - sign * knee * np.exp(-pole * (s - t_ramp)), DRIVE_RATE_LIMITED
