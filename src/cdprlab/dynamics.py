"""Platform and actuator dynamics of the paper's Section II, as compiled kernels.

Equations (paper numbering):

* platform (1)-(3):  M Xddot + h = -J^T tau,  h = C Xdot + G + N(Xdot) + T_d,
  M = diag(m, m, I_z), C = 0 (centre of mass at the platform origin),
  G = -m g (g the gravity vector, so G = [0, m 9.8, 0] for g = [0, -9.8]),
  N = viscous + Coulomb friction on the platform, T_d = -w_d for an external wrench w_d
  acting on the platform;
* actuators (5):     I_m qddot + D qdot + F_c sgn(qdot) - r tau = u   (drum side);
* cables (6)-(10):   L - L0 = r q,  qdot = J Xdot / r,  qddot = (J Xddot + Jdot Xdot) / r;
* tensions (13):     tau = (I_m qddot + D qdot + F_c sgn(qdot) - u) / r;
* equivalent model (14)-(16):  M_eq Xddot + h_eq = J^T u,
  M_eq = r M + J^T I_m r^-1 J,  h_eq = r h + J^T (I_m r^-1 Jdot Xdot + D r^-1 J Xdot + F_c sgn(qdot)).

Coulomb friction uses sgn(v) ~ tanh(v / v_s) with a small velocity scale v_s (docs/assumptions.md)
so that the fixed-step integrator sees a Lipschitz right-hand side.

All kernels take the packed parameter vector ``dyn`` (layout below, built by
:func:`cdprlab.robot.Robot.packed`) and caller-provided output arrays.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cdprlab.kinematics import cable_geometry, jacobian_rate_kernel

# layout of the packed dynamic parameters
MASS, INERTIA, GX, GY, RADIUS, ACT_INERTIA, ACT_DAMPING, ACT_COULOMB = range(8)
VISC_X, VISC_Y, VISC_PHI, COUL_X, COUL_Y, COUL_PHI, COULOMB_SCALE = range(8, 15)
T_MIN, T_MAX, TORQUE_LIMIT = range(15, 18)
NDYN = 18


@njit(cache=True)
def solve3(A, b, out):
    """Solve the 3x3 system A x = b by cofactors; returns det(A)."""
    c00 = A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]
    c01 = A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]
    c02 = A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]
    det = A[0, 0] * c00 + A[0, 1] * c01 + A[0, 2] * c02
    inv = 1.0 / det
    c10 = A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2]
    c11 = A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]
    c12 = A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1]
    c20 = A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1]
    c21 = A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2]
    c22 = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    b0, b1, b2 = b[0], b[1], b[2]
    out[0] = (c00 * b0 + c10 * b1 + c20 * b2) * inv
    out[1] = (c01 * b0 + c11 * b1 + c21 * b2) * inv
    out[2] = (c02 * b0 + c12 * b1 + c22 * b2) * inv
    return det


@njit(cache=True)
def platform_bias(Xdot, dyn, wext, h):
    """h of eq. (2): gravity, platform friction and T_d = -wext (C = 0)."""
    m = dyn[MASS]
    vs = dyn[COULOMB_SCALE]
    h[0] = -m * dyn[GX] + dyn[VISC_X] * Xdot[0] + dyn[COUL_X] * np.tanh(Xdot[0] / vs) - wext[0]
    h[1] = -m * dyn[GY] + dyn[VISC_Y] * Xdot[1] + dyn[COUL_Y] * np.tanh(Xdot[1] / vs) - wext[1]
    h[2] = dyn[VISC_PHI] * Xdot[2] + dyn[COUL_PHI] * np.tanh(Xdot[2] / vs) - wext[2]


@njit(cache=True)
def actuator_bias(Xdot, J, Jdot, dyn, qbias):
    """Per cable: I_m r^-1 Jdot Xdot + D r^-1 J Xdot + F_c sgn(qdot) (drum torques)."""
    r = dyn[RADIUS]
    Im = dyn[ACT_INERTIA]
    D = dyn[ACT_DAMPING]
    Fc = dyn[ACT_COULOMB]
    vs = dyn[COULOMB_SCALE]
    for i in range(J.shape[0]):
        Ld = J[i, 0] * Xdot[0] + J[i, 1] * Xdot[1] + J[i, 2] * Xdot[2]
        Jdx = Jdot[i, 0] * Xdot[0] + Jdot[i, 1] * Xdot[1] + Jdot[i, 2] * Xdot[2]
        qdot = Ld / r
        qbias[i] = Im * Jdx / r + D * qdot + Fc * np.tanh(qdot / vs)


@njit(cache=True)
def equivalent_model(Xdot, J, Jdot, dyn, wext, Meq, heq, h, qbias):
    """M_eq and h_eq of eqs. (15)-(16) for given J and dJ/dt."""
    r = dyn[RADIUS]
    Im = dyn[ACT_INERTIA]
    platform_bias(Xdot, dyn, wext, h)
    actuator_bias(Xdot, J, Jdot, dyn, qbias)
    for a in range(3):
        for b in range(3):
            acc = 0.0
            for i in range(J.shape[0]):
                acc += J[i, a] * J[i, b]
            Meq[a, b] = Im / r * acc
        acc = 0.0
        for i in range(J.shape[0]):
            acc += J[i, a] * qbias[i]
        heq[a] = r * h[a] + acc
    Meq[0, 0] += r * dyn[MASS]
    Meq[1, 1] += r * dyn[MASS]
    Meq[2, 2] += r * dyn[INERTIA]


@njit(cache=True)
def forward_dynamics(Xdot, u, J, Jdot, dyn, wext, Xddot, Meq, heq, h, qbias, rhs):
    """Xddot = M_eq^-1 (J^T u - h_eq): eq. (20). Returns det(M_eq)."""
    equivalent_model(Xdot, J, Jdot, dyn, wext, Meq, heq, h, qbias)
    for a in range(3):
        acc = 0.0
        for i in range(J.shape[0]):
            acc += J[i, a] * u[i]
        rhs[a] = acc - heq[a]
    return solve3(Meq, rhs, Xddot)


@njit(cache=True)
def cable_tensions(Xdot, Xddot, u, J, Jdot, dyn, tension):
    """Eq. (13): tau = (I_m qddot + D qdot + F_c sgn(qdot) - u) / r."""
    r = dyn[RADIUS]
    Im = dyn[ACT_INERTIA]
    D = dyn[ACT_DAMPING]
    Fc = dyn[ACT_COULOMB]
    vs = dyn[COULOMB_SCALE]
    for i in range(J.shape[0]):
        Ld = J[i, 0] * Xdot[0] + J[i, 1] * Xdot[1] + J[i, 2] * Xdot[2]
        Ldd = (
            J[i, 0] * Xddot[0]
            + J[i, 1] * Xddot[1]
            + J[i, 2] * Xddot[2]
            + Jdot[i, 0] * Xdot[0]
            + Jdot[i, 1] * Xdot[1]
            + Jdot[i, 2] * Xdot[2]
        )
        qdot = Ld / r
        qddot = Ldd / r
        tension[i] = (Im * qddot + D * qdot + Fc * np.tanh(qdot / vs) - u[i]) / r


class PlantWork:
    """Scratch arrays for the plant kernels, allocated once per run."""

    def __init__(self, m: int) -> None:
        self.lengths = np.empty(m)
        self.units = np.empty((m, 2))
        self.arms = np.empty((m, 2))
        self.J = np.empty((m, 3))
        self.Jdot = np.empty((m, 3))
        self.Meq = np.empty((3, 3))
        self.heq = np.empty(3)
        self.h = np.empty(3)
        self.qbias = np.empty(m)
        self.rhs = np.empty(3)


@njit(cache=True)
def plant_derivative(y, u, wext, geom, dyn, dy, lengths, units, arms, J, Jdot, Meq, heq, h, qbias, rhs):
    """d/dt [X, Xdot] of the true plant with the full J(X). Returns det(M_eq)."""
    X = y[0:3]
    Xdot = y[3:6]
    cable_geometry(X, geom, lengths, units, arms, J)
    jacobian_rate_kernel(Xdot, lengths, units, arms, Jdot)
    Xddot = dy[3:6]
    det = forward_dynamics(Xdot, u, J, Jdot, dyn, wext, Xddot, Meq, heq, h, qbias, rhs)
    dy[0] = Xdot[0]
    dy[1] = Xdot[1]
    dy[2] = Xdot[2]
    return det


@njit(cache=True)
def plant_tensions(y, u, wext, geom, dyn, tension, dy, lengths, units, arms, J, Jdot, Meq, heq, h, qbias, rhs):
    """Cable tensions (eq. 13) at state y under input u; also fills dy. Returns the shortest cable."""
    plant_derivative(y, u, wext, geom, dyn, dy, lengths, units, arms, J, Jdot, Meq, heq, h, qbias, rhs)
    cable_tensions(y[3:6], dy[3:6], u, J, Jdot, dyn, tension)
    shortest = np.inf
    for i in range(lengths.shape[0]):
        if lengths[i] < shortest:
            shortest = lengths[i]
    return shortest
