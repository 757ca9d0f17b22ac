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

import cdprlab.jit  # noqa: F401  (the package's cache stamp, before any @njit of this module)
from cdprlab.kinematics import cable_geometry, jacobian_rate_kernel

# layout of the packed dynamic parameters
MASS, INERTIA, GX, GY, RADIUS, ACT_INERTIA, ACT_DAMPING, ACT_COULOMB = range(8)
VISC_X, VISC_Y, VISC_PHI, COUL_X, COUL_Y, COUL_PHI, COULOMB_SCALE = range(8, 15)
T_MIN, T_MAX, TORQUE_LIMIT = range(15, 18)
NDYN = 18


@njit(cache=True, error_model="numpy", inline="always")
def _coulomb(coefficient, v, vs):
    """Smoothed Coulomb friction coefficient * tanh(v / vs); exactly 0 without evaluating tanh
    when the coefficient is 0 (the default robots), which saves most of the plant's tanh calls."""
    if coefficient == 0.0:
        return 0.0
    return coefficient * np.tanh(v / vs)


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy", inline="always")
def platform_bias(Xdot, dyn, wext, h):
    """h of eq. (2): gravity, platform friction and T_d = -wext (C = 0)."""
    m = dyn[MASS]
    vs = dyn[COULOMB_SCALE]
    h[0] = -m * dyn[GX] + dyn[VISC_X] * Xdot[0] + _coulomb(dyn[COUL_X], Xdot[0], vs) - wext[0]
    h[1] = -m * dyn[GY] + dyn[VISC_Y] * Xdot[1] + _coulomb(dyn[COUL_Y], Xdot[1], vs) - wext[1]
    h[2] = dyn[VISC_PHI] * Xdot[2] + _coulomb(dyn[COUL_PHI], Xdot[2], vs) - wext[2]


@njit(cache=True, error_model="numpy", inline="always")
def actuator_bias(Xdot, J, Jdot, dyn, qbias):
    """Per cable: I_m r^-1 Jdot Xdot + D r^-1 J Xdot + F_c sgn(qdot) (drum torques)."""
    r = dyn[RADIUS]
    Im = dyn[ACT_INERTIA]
    D = dyn[ACT_DAMPING]
    Fc = dyn[ACT_COULOMB]
    vs = dyn[COULOMB_SCALE]
    inv_r = 1.0 / r
    k = Im / r
    for i in range(J.shape[0]):
        Ld = J[i, 0] * Xdot[0] + J[i, 1] * Xdot[1] + J[i, 2] * Xdot[2]
        Jdx = Jdot[i, 0] * Xdot[0] + Jdot[i, 1] * Xdot[1] + Jdot[i, 2] * Xdot[2]
        qdot = Ld * inv_r
        qbias[i] = k * Jdx + D * qdot + _coulomb(Fc, qdot, vs)


@njit(cache=True, error_model="numpy")
def equivalent_model(Xdot, J, Jdot, dyn, wext, Meq, heq, h, qbias):
    """M_eq and h_eq of eqs. (15)-(16) for given J and dJ/dt."""
    equivalent_mass(J, dyn, Meq)
    equivalent_bias(Xdot, J, Jdot, dyn, wext, heq, h, qbias)


@njit(cache=True, error_model="numpy")
def equivalent_mass(J, dyn, Meq):
    """M_eq = r M + J^T I_m r^-1 J of eq. (15) (one pass over the cables; symmetric)."""
    k = dyn[ACT_INERTIA] / dyn[RADIUS]
    s00 = s01 = s02 = s11 = s12 = s22 = 0.0
    for i in range(J.shape[0]):
        j0 = J[i, 0]
        j1 = J[i, 1]
        j2 = J[i, 2]
        s00 += j0 * j0
        s01 += j0 * j1
        s02 += j0 * j2
        s11 += j1 * j1
        s12 += j1 * j2
        s22 += j2 * j2
    r = dyn[RADIUS]
    Meq[0, 0] = k * s00 + r * dyn[MASS]
    Meq[1, 1] = k * s11 + r * dyn[MASS]
    Meq[2, 2] = k * s22 + r * dyn[INERTIA]
    Meq[0, 1] = Meq[1, 0] = k * s01
    Meq[0, 2] = Meq[2, 0] = k * s02
    Meq[1, 2] = Meq[2, 1] = k * s12


@njit(cache=True, error_model="numpy")
def equivalent_bias(Xdot, J, Jdot, dyn, wext, heq, h, qbias):
    """h_eq = r h + J^T (I_m r^-1 Jdot Xdot + D r^-1 J Xdot + F_c sgn(qdot)) of eq. (16)."""
    r = dyn[RADIUS]
    platform_bias(Xdot, dyn, wext, h)
    actuator_bias(Xdot, J, Jdot, dyn, qbias)
    a0 = a1 = a2 = 0.0
    for i in range(J.shape[0]):
        q = qbias[i]
        a0 += J[i, 0] * q
        a1 += J[i, 1] * q
        a2 += J[i, 2] * q
    heq[0] = r * h[0] + a0
    heq[1] = r * h[1] + a1
    heq[2] = r * h[2] + a2


@njit(cache=True, error_model="numpy")
def forward_dynamics(Xdot, u, J, Jdot, dyn, wext, Xddot, Meq, heq, h, qbias, rhs):
    """Xddot = M_eq^-1 (J^T u - h_eq): eq. (20). Returns det(M_eq)."""
    equivalent_model(Xdot, J, Jdot, dyn, wext, Meq, heq, h, qbias)
    f0 = f1 = f2 = 0.0
    for i in range(J.shape[0]):
        f0 += J[i, 0] * u[i]
        f1 += J[i, 1] * u[i]
        f2 += J[i, 2] * u[i]
    rhs[0] = f0 - heq[0]
    rhs[1] = f1 - heq[1]
    rhs[2] = f2 - heq[2]
    return solve3(Meq, rhs, Xddot)


@njit(cache=True, error_model="numpy")
def cable_tensions(Xdot, Xddot, u, J, Jdot, dyn, tension):
    """Eq. (13): tau = (I_m qddot + D qdot + F_c sgn(qdot) - u) / r, with qdot = J Xdot / r and
    qddot = (J Xddot + Jdot Xdot) / r, for every cable (the one implementation: the plant's
    recorded tensions and the allocation's predicted ones).

    Xdot, Xddot (3,) twist and acceleration; u (m,) drum torques (N m); J, Jdot (m, 3); dyn the packed
    parameters (:data:`NDYN`); tension (m,) out, N.
    """
    r = dyn[RADIUS]
    Im = dyn[ACT_INERTIA]
    D = dyn[ACT_DAMPING]
    Fc = dyn[ACT_COULOMB]
    vs = dyn[COULOMB_SCALE]
    # divisions by r (not products with 1 / r): the allocation's arithmetic, which the FO-SMC's sign
    # switching amplifies; the plant's tensions are only recorded, so theirs may move by an ulp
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
        tension[i] = (Im * Ldd / r + D * qdot + _coulomb(Fc, qdot, vs) - u[i]) / r


@njit(cache=True, error_model="numpy")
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


def platform_acceleration(robot, X, Xdot, tensions, wrench=None) -> np.ndarray:
    """The platform's acceleration for given cable tensions, without the drums: eq. (1)-(2).

    Parameters
    ----------
    robot : cdprlab.robot.Robot
        The robot (mass, inertia, gravity, platform friction are used).
    X, Xdot : array_like, shape (3,)
        Pose [x, y, phi] (m, m, rad) and twist [vx, vy, omega] (m/s, m/s, rad/s).
    tensions : array_like, shape (m,)
        Cable tensions (N), positive when pulling.
    wrench : array_like, shape (3,), optional
        External wrench on the platform [f_x, f_y, m_z] (N, N, N m); default zero.

    Returns
    -------
    numpy.ndarray, shape (3,)
        X'' = M^-1 (A^T tau - h) (m/s^2, m/s^2, rad/s^2) with A^T = -J^T the structure matrix and
        h = -m g + friction - wrench (eq. 2, C = 0).
    """
    X = np.asarray(X, float)
    Xdot = np.ascontiguousarray(Xdot, dtype=float)
    tau = np.asarray(tensions, float)
    if tau.shape != (robot.cables,):
        raise ValueError(f"tensions must have shape ({robot.cables},), got {tau.shape}")
    w = np.zeros(3) if wrench is None else np.ascontiguousarray(wrench, dtype=float)
    _, dyn = robot.packed()
    h = np.empty(3)
    _platform_bias(Xdot, dyn, w, h)
    return (robot.structure_matrix(X) @ tau - h) / np.array([dyn[MASS], dyn[MASS], dyn[INERTIA]])


@njit(cache=True, error_model="numpy")
def _platform_bias(Xdot, dyn, wext, h):
    platform_bias(Xdot, dyn, wext, h)


@njit(cache=True, error_model="numpy", inline="always")
def _cable_frame(ax, ay, bx, by, x, yp, c, s):
    """Cable (anchor a, attachment b) at pose (x, yp, phi), c = cos phi, s = sin phi:
    (u_x, u_y, (R b)_x, (R b)_y, 1 / L), the expressions of
    :func:`cdprlab.kinematics.cable_geometry` in the same order.

    Scalars only: an array argument to an inlined helper brings back numba's reference
    counting (NRT_incref / NRT_decref, atomic) in the caller.
    """
    rbx = c * bx - s * by
    rby = s * bx + c * by
    lx = ax - x - rbx
    ly = ay - yp - rby
    L = np.sqrt(lx * lx + ly * ly)
    inv_L = 1.0 / L if L > 0.0 else 0.0
    return lx * inv_L, ly * inv_L, rbx, rby, inv_L


@njit(cache=True, error_model="numpy", inline="always")
def _cable_rate(ux, uy, rbx, rby, inv_L, vx, vy, w, inv_r, k, D):
    """Row of J, row of dJ/dt, qdot and the drive bias without Coulomb friction, k Jdot Xdot + D qdot.

    The expressions of :func:`cdprlab.kinematics.cable_geometry` (J),
    :func:`cdprlab.kinematics.jacobian_rate_kernel` and :func:`actuator_bias`, in the same order.
    """
    j0 = -ux
    j1 = -uy
    j2 = -(rbx * uy - rby * ux)
    drbx = -w * rby
    drby = w * rbx
    dlx = -(vx + drbx)
    dly = -(vy + drby)
    proj = ux * dlx + uy * dly
    dux = (dlx - ux * proj) * inv_L
    duy = (dly - uy * proj) * inv_L
    d0 = -dux
    d1 = -duy
    d2 = -(drbx * uy + rbx * duy - drby * ux - rby * dux)
    Ld = j0 * vx + j1 * vy + j2 * w
    Jdx = d0 * vx + d1 * vy + d2 * w
    qdot = Ld * inv_r
    return j0, j1, j2, d0, d1, d2, qdot, k * Jdx + D * qdot


@njit(cache=True, error_model="numpy")
def plant_rhs(y, u, wext, geom, dyn, dy, J, Jdot, Meq, rhs):
    """The same d/dt [X, Xdot] as :func:`plant_derivative`, fused into one pass (the loop's plant evaluation).

    Every expression and every sum over the cables is the modular kernels' in the same order, so
    the result is bit for bit :func:`plant_derivative`'s (a test checks it); docs/performance.md
    says why it is laid out this way (4 cables written out side by side).

    Fills ``J`` and ``Jdot`` (for :func:`cable_tensions`), ``Meq`` and ``rhs = J^T u - h_eq``;
    returns det(M_eq).
    """
    x = y[0]
    yp = y[1]
    phi = y[2]
    vx = y[3]
    vy = y[4]
    w = y[5]
    r = dyn[RADIUS]
    Im = dyn[ACT_INERTIA]
    D = dyn[ACT_DAMPING]
    Fc = dyn[ACT_COULOMB]
    vs = dyn[COULOMB_SCALE]
    inv_r = 1.0 / r
    k = Im / r
    c = np.cos(phi)
    s = np.sin(phi)
    m = geom.shape[0]
    if m == 4:
        ux0, uy0, rbx0, rby0, il0 = _cable_frame(geom[0, 0], geom[0, 1], geom[0, 2], geom[0, 3], x, yp, c, s)
        ux1, uy1, rbx1, rby1, il1 = _cable_frame(geom[1, 0], geom[1, 1], geom[1, 2], geom[1, 3], x, yp, c, s)
        ux2, uy2, rbx2, rby2, il2 = _cable_frame(geom[2, 0], geom[2, 1], geom[2, 2], geom[2, 3], x, yp, c, s)
        ux3, uy3, rbx3, rby3, il3 = _cable_frame(geom[3, 0], geom[3, 1], geom[3, 2], geom[3, 3], x, yp, c, s)
        a0, a1, a2, e0, e1, e2, qd0, q0 = _cable_rate(ux0, uy0, rbx0, rby0, il0, vx, vy, w, inv_r, k, D)
        b0, b1, b2, g0, g1, g2, qd1, q1 = _cable_rate(ux1, uy1, rbx1, rby1, il1, vx, vy, w, inv_r, k, D)
        c0, c1, c2, h0, h1, h2, qd2, q2 = _cable_rate(ux2, uy2, rbx2, rby2, il2, vx, vy, w, inv_r, k, D)
        d0, d1, d2, i0, i1, i2, qd3, q3 = _cable_rate(ux3, uy3, rbx3, rby3, il3, vx, vy, w, inv_r, k, D)
        if Fc != 0.0:
            q0 = q0 + Fc * np.tanh(qd0 / vs)
            q1 = q1 + Fc * np.tanh(qd1 / vs)
            q2 = q2 + Fc * np.tanh(qd2 / vs)
            q3 = q3 + Fc * np.tanh(qd3 / vs)
        J[0, 0] = a0
        J[0, 1] = a1
        J[0, 2] = a2
        J[1, 0] = b0
        J[1, 1] = b1
        J[1, 2] = b2
        J[2, 0] = c0
        J[2, 1] = c1
        J[2, 2] = c2
        J[3, 0] = d0
        J[3, 1] = d1
        J[3, 2] = d2
        Jdot[0, 0] = e0
        Jdot[0, 1] = e1
        Jdot[0, 2] = e2
        Jdot[1, 0] = g0
        Jdot[1, 1] = g1
        Jdot[1, 2] = g2
        Jdot[2, 0] = h0
        Jdot[2, 1] = h1
        Jdot[2, 2] = h2
        Jdot[3, 0] = i0
        Jdot[3, 1] = i1
        Jdot[3, 2] = i2
        # the sums start from 0.0 in the modular kernels: 0.0 + t = t (up to the sign of a zero)
        s00 = a0 * a0 + b0 * b0 + c0 * c0 + d0 * d0
        s01 = a0 * a1 + b0 * b1 + c0 * c1 + d0 * d1
        s02 = a0 * a2 + b0 * b2 + c0 * c2 + d0 * d2
        s11 = a1 * a1 + b1 * b1 + c1 * c1 + d1 * d1
        s12 = a1 * a2 + b1 * b2 + c1 * c2 + d1 * d2
        s22 = a2 * a2 + b2 * b2 + c2 * c2 + d2 * d2
        p0 = a0 * q0 + b0 * q1 + c0 * q2 + d0 * q3  # J^T qbias
        p1 = a1 * q0 + b1 * q1 + c1 * q2 + d1 * q3
        p2 = a2 * q0 + b2 * q1 + c2 * q2 + d2 * q3
        u0 = u[0]
        u1 = u[1]
        u2 = u[2]
        u3 = u[3]
        f0 = a0 * u0 + b0 * u1 + c0 * u2 + d0 * u3  # J^T u
        f1 = a1 * u0 + b1 * u1 + c1 * u2 + d1 * u3
        f2 = a2 * u0 + b2 * u1 + c2 * u2 + d2 * u3
    else:
        s00 = s01 = s02 = s11 = s12 = s22 = 0.0  # J^T J
        p0 = p1 = p2 = 0.0  # J^T qbias
        f0 = f1 = f2 = 0.0  # J^T u
        for i in range(m):
            ux, uy, rbx, rby, inv_L = _cable_frame(geom[i, 0], geom[i, 1], geom[i, 2], geom[i, 3], x, yp, c, s)
            j0, j1, j2, d0, d1, d2, qdot, q = _cable_rate(ux, uy, rbx, rby, inv_L, vx, vy, w, inv_r, k, D)
            q = q + _coulomb(Fc, qdot, vs)
            J[i, 0] = j0
            J[i, 1] = j1
            J[i, 2] = j2
            Jdot[i, 0] = d0
            Jdot[i, 1] = d1
            Jdot[i, 2] = d2
            s00 += j0 * j0
            s01 += j0 * j1
            s02 += j0 * j2
            s11 += j1 * j1
            s12 += j1 * j2
            s22 += j2 * j2
            p0 += j0 * q
            p1 += j1 * q
            p2 += j2 * q
            ui = u[i]
            f0 += j0 * ui
            f1 += j1 * ui
            f2 += j2 * ui
    # A use of each array after the branches lets numba's reference-count pruning remove the counts.
    keep = J.shape[0] + Jdot.shape[0] + u.shape[0] + geom.shape[0]  # noqa: F841
    # eq. (15) (equivalent_mass)
    m00 = k * s00 + r * dyn[MASS]
    m11 = k * s11 + r * dyn[MASS]
    m22 = k * s22 + r * dyn[INERTIA]
    m01 = k * s01
    m02 = k * s02
    m12 = k * s12
    Meq[0, 0] = m00
    Meq[1, 1] = m11
    Meq[2, 2] = m22
    Meq[0, 1] = Meq[1, 0] = m01
    Meq[0, 2] = Meq[2, 0] = m02
    Meq[1, 2] = Meq[2, 1] = m12
    # eq. (2) (platform_bias), eq. (16) and the right-hand side of eq. (20)
    mass = dyn[MASS]
    hx = -mass * dyn[GX] + dyn[VISC_X] * vx + _coulomb(dyn[COUL_X], vx, vs) - wext[0]
    hy = -mass * dyn[GY] + dyn[VISC_Y] * vy + _coulomb(dyn[COUL_Y], vy, vs) - wext[1]
    hphi = dyn[VISC_PHI] * w + _coulomb(dyn[COUL_PHI], w, vs) - wext[2]
    r0 = f0 - (r * hx + p0)
    r1 = f1 - (r * hy + p1)
    r2 = f2 - (r * hphi + p2)
    rhs[0] = r0
    rhs[1] = r1
    rhs[2] = r2
    # eq. (20): solve3 on the symmetric M_eq (the same cofactors, products in the same order)
    c00 = m11 * m22 - m12 * m12
    c01 = m12 * m02 - m01 * m22
    c02 = m01 * m12 - m11 * m02
    det = m00 * c00 + m01 * c01 + m02 * c02
    inv = 1.0 / det
    c11 = m00 * m22 - m02 * m02
    c12 = m01 * m02 - m00 * m12
    c22 = m00 * m11 - m01 * m01
    dy[0] = vx
    dy[1] = vy
    dy[2] = w
    dy[3] = (c00 * r0 + c01 * r1 + c02 * r2) * inv
    dy[4] = (c01 * r0 + c11 * r1 + c12 * r2) * inv
    dy[5] = (c02 * r0 + c12 * r1 + c22 * r2) * inv
    return det
