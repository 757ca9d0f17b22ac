"""Planar cable kinematics: lengths, unit vectors, the Jacobian J(X) and dJ/dt.

Conventions (docs/conventions.md):

* pose X = [x, y, phi]; R(phi) rotates the platform frame into the world frame;
* cable i runs from the platform attachment p_i = p + R b_i to the frame anchor a_i;
  u_i is the unit vector from p_i to a_i and L_i = |a_i - p_i|;
* row i of J is -[u_i^T, ((R b_i) x u_i)_z], so that dL/dt = J dX/dt (paper, eq. 8);
* the cable wrench on the platform is -J^T tau (paper, eq. 1), rows (f_x, f_y, m_z).

The compiled kernels work on a packed geometry array ``geom`` of shape (m, 4) holding
(a_x, a_y, b_x, b_y) per cable, write into caller-provided arrays, and allocate nothing.
The functions without a leading underscore are thin NumPy-facing wrappers.
"""

from __future__ import annotations

import numpy as np
from numba import njit

import cdprlab.jit  # noqa: F401  (the package's cache stamp, before any @njit of this module)
from cdprlab.errors import KinematicsError


@njit(cache=True, error_model="numpy")
def cable_geometry(X, geom, lengths, units, moment_arms, J):
    """Fill cable lengths (m), unit vectors (m, 2), rotated attachments R b_i (m, 2) and J (m, 3).

    Returns the smallest cable length (<= 0 signals a degenerate pose).
    """
    c = np.cos(X[2])
    s = np.sin(X[2])
    shortest = np.inf
    for i in range(geom.shape[0]):
        rbx = c * geom[i, 2] - s * geom[i, 3]
        rby = s * geom[i, 2] + c * geom[i, 3]
        lx = geom[i, 0] - X[0] - rbx
        ly = geom[i, 1] - X[1] - rby
        L = np.sqrt(lx * lx + ly * ly)
        lengths[i] = L
        if L < shortest:
            shortest = L
        inv_L = 1.0 / L if L > 0.0 else 0.0
        ux = lx * inv_L
        uy = ly * inv_L
        units[i, 0] = ux
        units[i, 1] = uy
        moment_arms[i, 0] = rbx
        moment_arms[i, 1] = rby
        J[i, 0] = -ux
        J[i, 1] = -uy
        J[i, 2] = -(rbx * uy - rby * ux)
    return shortest


@njit(cache=True, error_model="numpy")
def jacobian_rate_kernel(Xdot, lengths, units, moment_arms, Jdot):
    """dJ/dt along the motion Xdot (paper, eq. 11), from the outputs of cable_geometry."""
    w = Xdot[2]
    for i in range(lengths.shape[0]):
        rbx = moment_arms[i, 0]
        rby = moment_arms[i, 1]
        ux = units[i, 0]
        uy = units[i, 1]
        # d(R b)/dt = w * E R b with E = [[0, -1], [1, 0]]
        drbx = -w * rby
        drby = w * rbx
        # l = a - p - R b, so dl/dt = -(pdot + d(R b)/dt)
        dlx = -(Xdot[0] + drbx)
        dly = -(Xdot[1] + drby)
        proj = ux * dlx + uy * dly
        L = lengths[i]
        inv_L = 1.0 / L if L > 0.0 else 0.0
        dux = (dlx - ux * proj) * inv_L
        duy = (dly - uy * proj) * inv_L
        Jdot[i, 0] = -dux
        Jdot[i, 1] = -duy
        Jdot[i, 2] = -(drbx * uy + rbx * duy - drby * ux - rby * dux)


def pack_geometry(anchors: np.ndarray, attachments: np.ndarray) -> np.ndarray:
    """The (m, 4) array (a_x, a_y, b_x, b_y) the kernels take."""
    geom = np.empty((anchors.shape[0], 4))
    geom[:, 0:2] = anchors
    geom[:, 2:4] = attachments
    return np.ascontiguousarray(geom)


def _as_pose(X, name: str = "X") -> np.ndarray:
    arr = np.asarray(X, dtype=float)
    if arr.shape != (3,):
        raise ValueError(f"{name} must have shape (3,) = [x, y, phi], got {arr.shape}")
    return arr


def cable_state(geom: np.ndarray, X) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(lengths, unit vectors, R b_i, J) at pose X."""
    X = _as_pose(X)
    m = geom.shape[0]
    lengths = np.empty(m)
    units = np.empty((m, 2))
    arms = np.empty((m, 2))
    J = np.empty((m, 3))
    cable_geometry(X, geom, lengths, units, arms, J)
    return lengths, units, arms, J


def jacobian_rate(geom: np.ndarray, X, Xdot) -> np.ndarray:
    """dJ/dt at pose X moving with velocity Xdot."""
    lengths, units, arms, _ = cable_state(geom, X)
    Jdot = np.empty((geom.shape[0], 3))
    jacobian_rate_kernel(_as_pose(Xdot, "Xdot"), lengths, units, arms, Jdot)
    return Jdot


def forward_kinematics(
    geom: np.ndarray,
    lengths,
    guess=(0.0, 0.0, 0.0),
    tol: float = 1e-12,
    max_iter: int = 50,
) -> np.ndarray:
    """Pose from cable lengths by Gauss-Newton on L(X) - lengths (least squares for m > 3).

    Raises :class:`KinematicsError` when it does not converge or the Jacobian is singular.
    """
    target = np.asarray(lengths, dtype=float)
    if target.shape != (geom.shape[0],):
        raise ValueError(f"lengths must have shape ({geom.shape[0]},), got {target.shape}")
    X = _as_pose(guess, "guess").copy()
    for _ in range(max_iter):
        L, _, _, J = cable_state(geom, X)
        residual = L - target
        if np.linalg.matrix_rank(J) < 3:
            raise KinematicsError(f"forward kinematics: singular Jacobian at pose {X.tolist()}")
        step, *_ = np.linalg.lstsq(J, residual, rcond=None)
        X -= step
        if np.max(np.abs(step)) < tol:
            L, *_ = cable_state(geom, X)
            mismatch = float(np.max(np.abs(L - target)))
            if mismatch > 1e-6 * max(1.0, float(np.max(target))):
                raise KinematicsError(
                    f"forward kinematics: lengths are inconsistent (best fit leaves {mismatch:.3g} m)"
                )
            return X
    raise KinematicsError(f"forward kinematics did not converge in {max_iter} iterations")


def hull_equations(points) -> np.ndarray:
    """Facets of the convex hull of 2-D points as rows [a, b, c]: a x + b y + c <= 0 inside.

    (a, b) is the outward unit normal, as in ``scipy.spatial.ConvexHull(points).equations``
    (a test compares the two); Andrew's monotone chain, because importing scipy.spatial for
    the hull of a robot's few anchors costs ~0.1 s at every start of the CLI.
    """
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points, float)})

    def chain(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2:
                (ax, ay), (bx, by) = out[-2], out[-1]
                if (bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax) > 0.0:  # a left turn: keep
                    break
                out.pop()
            out.append(p)
        return out

    lower, upper = chain(pts), chain(pts[::-1])
    ring = lower[:-1] + upper[:-1]  # counter-clockwise, no repeated point
    if len(ring) < 3:
        raise ValueError("the points span no area")
    rows = []
    for (px, py), (qx, qy) in zip(ring, ring[1:] + ring[:1], strict=True):
        dx, dy = qx - px, qy - py
        n = np.hypot(dx, dy)
        a, b = dy / n, -dx / n  # outward for a counter-clockwise ring
        rows.append((a, b, -(a * px + b * py)))
    return np.ascontiguousarray(rows, dtype=float)
