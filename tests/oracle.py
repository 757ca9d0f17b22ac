"""Plain NumPy twins of the compiled kernels, written from the paper's equations, for tests only."""

from __future__ import annotations

import numpy as np


def rot(phi: float) -> np.ndarray:
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


def cable_vectors(anchors, attachments, X):
    """l_i = a_i - p - R b_i, lengths and unit vectors, and R b_i."""
    rb = np.asarray(attachments) @ rot(X[2]).T
    ell = np.asarray(anchors) - X[:2] - rb
    L = np.linalg.norm(ell, axis=1)
    return ell, L, ell / L[:, None], rb


def jacobian(anchors, attachments, X):
    _, _, u, rb = cable_vectors(anchors, attachments, X)
    moment = rb[:, 0] * u[:, 1] - rb[:, 1] * u[:, 0]
    return -np.column_stack([u, moment])


def mass_matrix(robot):
    return np.diag([robot.mass, robot.mass, robot.inertia])


def coupled_solve(robot, X, Xdot, u, wext=np.zeros(3)):
    """Solve eqs. (1), (5), (10) together as one linear system for (Xddot, tau).

    M Xdd + J^T tau = -h,   I_m/r (J Xdd + Jdot Xdot) + D/r J Xdot - r tau = u
    (no Coulomb friction), an independent route to eqs. (13)-(20).
    """
    J = jacobian(robot.anchors, robot.attachments, X)
    Jd = robot.jacobian_rate(X, Xdot)
    m = J.shape[0]
    r, Im, D = robot.drum_radius, robot.actuator_inertia, robot.actuator_damping
    G = -robot.mass * np.array([robot.gravity[0], robot.gravity[1], 0.0])
    h = G + np.asarray(robot.platform_viscous) * Xdot - wext
    A = np.zeros((3 + m, 3 + m))
    b = np.zeros(3 + m)
    A[:3, :3] = mass_matrix(robot)
    A[:3, 3:] = J.T
    b[:3] = -h
    A[3:, :3] = Im / r * J
    A[3:, 3:] = -r * np.eye(m)
    b[3:] = u - Im / r * (Jd @ Xdot) - D / r * (J @ Xdot)
    sol = np.linalg.solve(A, b)
    return sol[:3], sol[3:]
