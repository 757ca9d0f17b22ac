"""Spatial (6-DOF) cable robot: kinematics, Newton-Euler platform, drums, plant right-hand side.

Conventions (docs/conventions.md, section "Spatial robots"):

* pose X = (x, y, z, qw, qx, qy, qz): position p of the platform origin in the base frame and
  the unit quaternion q (scalar first) that rotates platform-frame vectors into the base frame;
* twist Xdot = (vx, vy, vz, wx, wy, wz) = (p', omega) with omega in the **base** frame, so
  R' = [omega]x R and q' = 1/2 (0, omega) (x) q;
* cable i runs from the platform point B_i = p + R b_i to the anchor a_i; L_i = |a_i - B_i|,
  u_i = (a_i - B_i) / L_i; row i of J is -[u_i^T, ((R b_i) x u_i)^T], so L' = J Xdot;
* structure matrix A^T = -J^T (6 x m): A^T tau is the cable wrench on the platform
  (force, moment about the platform origin);
* platform, Newton-Euler about the origin with the centre of mass at c (platform frame),
  r_c = R c, I_G the inertia about the CoM (platform frame), I_G,w = R I_G R^T:
  M_p X'' + b(X, Xdot) = A^T tau + w_ext, with
  M_p = [[m I, -m [r_c]x], [m [r_c]x, I_O,w]], I_O,w = I_G,w + m ([r_c]x)^T [r_c]x,
  b = [m omega x (omega x r_c) - m g ; omega x I_G,w omega + m r_c x (omega x (omega x r_c)) - r_c x m g];
  in the planar notation of :mod:`cdprlab.dynamics`, M = M_p and h = b - w_ext;
* drums, the planar eqs. (5)-(16) unchanged: L - L0 = r q, I_m q'' + D q' + F_c sgn(q') - r tau = u,
  so M_eq X'' + h_eq = J^T u with M_eq = r M_p + (I_m / r) J^T J and
  h_eq = r h + J^T (I_m r^-1 Jdot Xdot + D r^-1 J Xdot + F_c sgn(q')),
  and tau = (I_m q'' + D q' + F_c sgn(q') - u) / r (eq. 13).

The plant state is y = (p, q, v, omega), 13 numbers (the drum angles follow from L). The
compiled kernels take the packed geometry ``geom`` (m, 6) = (a_x, a_y, a_z, b_x, b_y, b_z)
(the loop's :func:`plant_rhs` takes it in rows, ``geomT`` (6, m), so its per-cable pass vectorises),
the packed parameters ``dyn`` (layout below) and caller-provided output arrays; they allocate
nothing (on the heap: :func:`plant_rhs` keeps its per-cable scratch on the stack). The drum
kernels (:func:`equivalent_mass`, :func:`actuator_bias`, :func:`cable_tensions`) and
:func:`solve_spd` are written for any number of degrees of freedom n = J.shape[1].
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.core.errors import RequireLiteralValue
from numba.extending import intrinsic

from cdprlab.block_solve import block_solve
from cdprlab.jit import NO_RUNTIME

# ----- layout of the packed dynamic parameters -----
MASS = 0
COM = 1  # 1..3: centre of mass c, platform frame (m)
INERTIA = 4  # 4..12: I_G about the CoM, platform frame, row-major (kg m^2)
GRAVITY = 13  # 13..15: gravity vector, base frame (m/s^2)
RADIUS, ACT_INERTIA, ACT_DAMPING, ACT_COULOMB, COULOMB_SCALE = 16, 17, 18, 19, 20
NDYN = 21

#: size of the plant state y = (p, q, v, omega)
NSTATE = 13
#: degrees of freedom (size of the twist)
NDOF = 6


# ----- rotation helpers (compiled, scalar) -----


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def quat_to_matrix(q, R):
    """R(q) into R (3, 3); exact rotation of q / |q| for any non-zero q (so RK4 stages stay orthogonal)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    s = 2.0 / (w * w + x * x + y * y + z * z)
    R[0, 0] = 1.0 - s * (y * y + z * z)
    R[0, 1] = s * (x * y - w * z)
    R[0, 2] = s * (x * z + w * y)
    R[1, 0] = s * (x * y + w * z)
    R[1, 1] = 1.0 - s * (x * x + z * z)
    R[1, 2] = s * (y * z - w * x)
    R[2, 0] = s * (x * z - w * y)
    R[2, 1] = s * (y * z + w * x)
    R[2, 2] = 1.0 - s * (x * x + y * y)


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def quat_multiply(a, b, out):
    """out = a (x) b (Hamilton product, scalar first)."""
    aw, ax, ay, az = a[0], a[1], a[2], a[3]
    bw, bx, by, bz = b[0], b[1], b[2], b[3]
    out[0] = aw * bw - ax * bx - ay * by - az * bz
    out[1] = aw * bx + ax * bw + ay * bz - az * by
    out[2] = aw * by - ax * bz + ay * bw + az * bx
    out[3] = aw * bz + ax * by - ay * bx + az * bw


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def quaternion_rate(y, dy):
    """dy[3:7] = q' = 1/2 (0, omega) (x) q for the state y = (p, q, v, omega) (omega in the base frame)."""
    qw, qx, qy, qz = y[3], y[4], y[5], y[6]
    wx, wy, wz = y[10], y[11], y[12]
    dy[3] = 0.5 * (-wx * qx - wy * qy - wz * qz)
    dy[4] = 0.5 * (wx * qw + wy * qz - wz * qy)
    dy[5] = 0.5 * (wy * qw + wz * qx - wx * qz)
    dy[6] = 0.5 * (wz * qw + wx * qy - wy * qx)


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def matrix_to_quat(R, q):
    """Unit quaternion of a rotation matrix (Shepperd's method: the largest of the four squares first)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr >= R[0, 0] and tr >= R[1, 1] and tr >= R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + tr)
        q[0] = 0.25 * s
        q[1] = (R[2, 1] - R[1, 2]) / s
        q[2] = (R[0, 2] - R[2, 0]) / s
        q[3] = (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] >= R[1, 1] and R[0, 0] >= R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q[0] = (R[2, 1] - R[1, 2]) / s
        q[1] = 0.25 * s
        q[2] = (R[0, 1] + R[1, 0]) / s
        q[3] = (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] >= R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q[0] = (R[0, 2] - R[2, 0]) / s
        q[1] = (R[0, 1] + R[1, 0]) / s
        q[2] = 0.25 * s
        q[3] = (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q[0] = (R[1, 0] - R[0, 1]) / s
        q[1] = (R[0, 2] + R[2, 0]) / s
        q[2] = (R[1, 2] + R[2, 1]) / s
        q[3] = 0.25 * s
    if q[0] < 0.0:  # the same rotation, scalar part >= 0 (angle in [0, pi])
        for k in range(4):
            q[k] = -q[k]


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def rotation_vector(w, x, y, z):
    """The rotation vector (axis times angle in [0, pi], rad) of the unit quaternion (w, x, y, z): (v0, v1, v2).

    theta = 2 atan2(|q_v|, |q_w|) with the sign of q_w folded in, so the vector is (2 atan(t) / t) q_v / w with
    t = |q_v| / w. Below t = 0.03 (angles under 3.4 degrees, where a controller's error lives) 2 atan(t) / t is
    its series to t^10 (the first term left out, t^12 / 13, is under 1e-19) with no square root or arctangent;
    above it, atan2. Smooth at 0 and exact up to pi.
    """
    if w < 0.0:  # q and -q are the same rotation; take the one with angle <= pi
        w, x, y, z = -w, -x, -y, -z
    ss = x * x + y * y + z * z
    if ss < 9e-4 * (w * w):
        inv_w = 1.0 / w
        t2 = ss * (inv_w * inv_w)
        k = (2.0 * inv_w) * (1.0 - t2 * (1.0 / 3.0 - t2 * (0.2 - t2 * (1.0 / 7.0 - t2 * (1.0 / 9.0 - t2 / 11.0)))))
    else:
        sn = np.sqrt(ss)
        k = 2.0 * np.arctan2(sn, w) / sn
    return k * x, k * y, k * z


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def quat_log(q, v):
    """Rotation vector (axis times angle in [0, pi], rad) of the unit quaternion q; v has shape (3,)
    (:func:`rotation_vector`)."""
    v[0], v[1], v[2] = rotation_vector(q[0], q[1], q[2], q[3])


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def quat_exp(v, q):
    """Unit quaternion exp(v / 2) of the rotation vector v (rad): the rotation by |v| about v / |v|."""
    th = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if th < 1e-6:
        c = 1.0 - th * th / 8.0
        k = 0.5 - th * th / 48.0  # sin(th / 2) / th
    else:
        c = np.cos(0.5 * th)
        k = np.sin(0.5 * th) / th
    q[0] = c
    q[1] = k * v[0]
    q[2] = k * v[1]
    q[3] = k * v[2]


# ----- kinematics -----


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def cable_geometry(X, geom, R, lengths, units, arms, J):
    """Fill R(q), lengths L (m), unit vectors u (m, 3), arms R b_i (m, 3) and J (m, 6) at pose X (7,).

    Returns the shortest cable length (<= 0 signals a degenerate pose).
    """
    quat_to_matrix(X[3:7], R)
    px, py, pz = X[0], X[1], X[2]
    shortest = np.inf
    for i in range(geom.shape[0]):
        bx, by, bz = geom[i, 3], geom[i, 4], geom[i, 5]
        rbx = R[0, 0] * bx + R[0, 1] * by + R[0, 2] * bz
        rby = R[1, 0] * bx + R[1, 1] * by + R[1, 2] * bz
        rbz = R[2, 0] * bx + R[2, 1] * by + R[2, 2] * bz
        lx = geom[i, 0] - px - rbx
        ly = geom[i, 1] - py - rby
        lz = geom[i, 2] - pz - rbz
        L = np.sqrt(lx * lx + ly * ly + lz * lz)
        lengths[i] = L
        if L < shortest:
            shortest = L
        inv_L = 1.0 / L if L > 0.0 else 0.0
        ux = lx * inv_L
        uy = ly * inv_L
        uz = lz * inv_L
        units[i, 0] = ux
        units[i, 1] = uy
        units[i, 2] = uz
        arms[i, 0] = rbx
        arms[i, 1] = rby
        arms[i, 2] = rbz
        J[i, 0] = -ux
        J[i, 1] = -uy
        J[i, 2] = -uz
        J[i, 3] = -(rby * uz - rbz * uy)
        J[i, 4] = -(rbz * ux - rbx * uz)
        J[i, 5] = -(rbx * uy - rby * ux)
    return shortest


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def jacobian_rate_kernel(Xdot, lengths, units, arms, Jdot):
    """dJ/dt (m, 6) along the twist Xdot (6,), from the outputs of :func:`cable_geometry`."""
    vx, vy, vz = Xdot[0], Xdot[1], Xdot[2]
    wx, wy, wz = Xdot[3], Xdot[4], Xdot[5]
    for i in range(lengths.shape[0]):
        rbx, rby, rbz = arms[i, 0], arms[i, 1], arms[i, 2]
        ux, uy, uz = units[i, 0], units[i, 1], units[i, 2]
        # d(R b)/dt = omega x R b (omega in the base frame)
        drx = wy * rbz - wz * rby
        dry = wz * rbx - wx * rbz
        drz = wx * rby - wy * rbx
        # l = a - p - R b, so l' = -(p' + d(R b)/dt), and u' = (l' - u (u . l')) / L
        dlx = -(vx + drx)
        dly = -(vy + dry)
        dlz = -(vz + drz)
        proj = ux * dlx + uy * dly + uz * dlz
        L = lengths[i]
        inv_L = 1.0 / L if L > 0.0 else 0.0
        dux = (dlx - ux * proj) * inv_L
        duy = (dly - uy * proj) * inv_L
        duz = (dlz - uz * proj) * inv_L
        Jdot[i, 0] = -dux
        Jdot[i, 1] = -duy
        Jdot[i, 2] = -duz
        Jdot[i, 3] = -((dry * uz - drz * uy) + (rby * duz - rbz * duy))
        Jdot[i, 4] = -((drz * ux - drx * uz) + (rbz * dux - rbx * duz))
        Jdot[i, 5] = -((drx * uy - dry * ux) + (rbx * duy - rby * dux))


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def structure_matrix_kernel(J, AT):
    """A^T = -J^T (n, m): A^T tau is the cable wrench on the platform."""
    for i in range(J.shape[0]):
        for k in range(J.shape[1]):
            AT[k, i] = -J[i, k]


# ----- rigid platform -----


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def rigid_body(R, omega, dyn, Mp, bias):
    """M_p (6, 6) and b (6,) of M_p X'' + b = A^T tau + w_ext (Newton-Euler about the platform origin).

    b holds the centripetal, gyroscopic and gravity terms (module docstring).
    """
    m = dyn[MASS]
    cx, cy, cz = dyn[COM], dyn[COM + 1], dyn[COM + 2]
    rx = R[0, 0] * cx + R[0, 1] * cy + R[0, 2] * cz
    ry = R[1, 0] * cx + R[1, 1] * cy + R[1, 2] * cz
    rz = R[2, 0] * cx + R[2, 1] * cy + R[2, 2] * cz
    # I_G,w = R I_G R^T, written into the lower-right block and then shifted to the origin
    for a in range(3):
        for b in range(3):
            acc = 0.0
            for k in range(3):
                rik = 0.0
                for l2 in range(3):
                    rik += dyn[INERTIA + 3 * k + l2] * R[b, l2]
                acc += R[a, k] * rik
            Mp[3 + a, 3 + b] = acc
    wx, wy, wz = omega[0], omega[1], omega[2]
    # gyroscopic term omega x (I_G,w omega), before the shift to the origin
    iwx = Mp[3, 3] * wx + Mp[3, 4] * wy + Mp[3, 5] * wz
    iwy = Mp[4, 3] * wx + Mp[4, 4] * wy + Mp[4, 5] * wz
    iwz = Mp[5, 3] * wx + Mp[5, 4] * wy + Mp[5, 5] * wz
    gyx = wy * iwz - wz * iwy
    gyy = wz * iwx - wx * iwz
    gyz = wx * iwy - wy * iwx
    rr = rx * rx + ry * ry + rz * rz
    Mp[3, 3] += m * (rr - rx * rx)
    Mp[4, 4] += m * (rr - ry * ry)
    Mp[5, 5] += m * (rr - rz * rz)
    Mp[3, 4] -= m * rx * ry
    Mp[4, 3] -= m * rx * ry
    Mp[3, 5] -= m * rx * rz
    Mp[5, 3] -= m * rx * rz
    Mp[4, 5] -= m * ry * rz
    Mp[5, 4] -= m * ry * rz
    for a in range(3):
        for b in range(3):
            Mp[a, b] = m if a == b else 0.0
    # m [r_c]x (lower-left) and -m [r_c]x (upper-right)
    Mp[3, 0] = 0.0
    Mp[3, 1] = -m * rz
    Mp[3, 2] = m * ry
    Mp[4, 0] = m * rz
    Mp[4, 1] = 0.0
    Mp[4, 2] = -m * rx
    Mp[5, 0] = -m * ry
    Mp[5, 1] = m * rx
    Mp[5, 2] = 0.0
    for a in range(3):
        for b in range(3):
            Mp[a, 3 + b] = -Mp[3 + a, b]
    # centripetal acceleration of the CoM, omega x (omega x r_c)
    ax = wy * rz - wz * ry
    ay = wz * rx - wx * rz
    az = wx * ry - wy * rx
    cpx = wy * az - wz * ay
    cpy = wz * ax - wx * az
    cpz = wx * ay - wy * ax
    gx, gy, gz = dyn[GRAVITY], dyn[GRAVITY + 1], dyn[GRAVITY + 2]
    bias[0] = m * (cpx - gx)
    bias[1] = m * (cpy - gy)
    bias[2] = m * (cpz - gz)
    # r_c x m (omega x (omega x r_c) - g)
    fx, fy, fz = cpx - gx, cpy - gy, cpz - gz
    bias[3] = gyx + m * (ry * fz - rz * fy)
    bias[4] = gyy + m * (rz * fx - rx * fz)
    bias[5] = gyz + m * (rx * fy - ry * fx)


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def solve_spd(A, b, x, Lw):
    """Solve A x = b for symmetric positive definite A (n, n) by Cholesky; Lw (n, n) is scratch.

    Returns the smallest pivot of the factorisation (<= 0 when A is not positive definite; x is
    then left unchanged).
    """
    n = A.shape[0]
    smallest = np.inf
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= Lw[j, k] * Lw[j, k]
        if not s > 0.0:
            return s
        if s < smallest:
            smallest = s
        d = np.sqrt(s)
        Lw[j, j] = d
        for i in range(j + 1, n):
            t = A[i, j]
            for k in range(j):
                t -= Lw[i, k] * Lw[j, k]
            Lw[i, j] = t / d
    for i in range(n):  # forward: L z = b (z in x)
        t = b[i]
        for k in range(i):
            t -= Lw[i, k] * x[k]
        x[i] = t / Lw[i, i]
    for i in range(n - 1, -1, -1):  # backward: L^T x = z
        t = x[i]
        for k in range(i + 1, n):
            t -= Lw[k, i] * x[k]
        x[i] = t / Lw[i, i]
    return smallest


# ----- drums (any n) -----


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def actuator_bias(Xdot, J, Jdot, dyn, qbias):
    """Per cable: I_m r^-1 Jdot Xdot + D r^-1 J Xdot + F_c sgn(qdot) (drum torques, N m); sgn ~ tanh(v / v_s)."""
    r = dyn[RADIUS]
    k = dyn[ACT_INERTIA] / r
    D = dyn[ACT_DAMPING]
    Fc = dyn[ACT_COULOMB]
    vs = dyn[COULOMB_SCALE]
    n = J.shape[1]
    for i in range(J.shape[0]):
        Ld = 0.0
        Jdx = 0.0
        for a in range(n):
            Ld += J[i, a] * Xdot[a]
            Jdx += Jdot[i, a] * Xdot[a]
        qdot = Ld / r
        q = k * Jdx + D * qdot
        if Fc != 0.0:
            q += Fc * np.tanh(qdot / vs)
        qbias[i] = q


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def equivalent_mass(J, Mp, dyn, Meq):
    """M_eq = r M_p + (I_m / r) J^T J (eq. 15 for any n)."""
    r = dyn[RADIUS]
    k = dyn[ACT_INERTIA] / r
    n = J.shape[1]
    for a in range(n):
        for b in range(a, n):
            s = 0.0
            for i in range(J.shape[0]):
                s += J[i, a] * J[i, b]
            v = r * Mp[a, b] + k * s
            Meq[a, b] = v
            Meq[b, a] = v


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def equivalent_bias(Xdot, J, Jdot, bias, wext, dyn, heq, qbias):
    """h_eq = r (b - w_ext) + J^T (I_m r^-1 Jdot Xdot + D r^-1 J Xdot + F_c sgn(qdot)) (eq. 16 for any n)."""
    r = dyn[RADIUS]
    actuator_bias(Xdot, J, Jdot, dyn, qbias)
    for a in range(J.shape[1]):
        s = 0.0
        for i in range(J.shape[0]):
            s += J[i, a] * qbias[i]
        heq[a] = r * (bias[a] - wext[a]) + s


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def drum_tension(Ld, Ldd, u, r, Im, D, Fc, vs):
    """Eq. (13) for one cable from its L' (m/s) and L'' (m/s^2): (I_m q'' + D q' + F_c sgn(q') - u) / r (N)."""
    qdot = Ld / r
    t = Im * Ldd / r + D * qdot - u
    if Fc != 0.0:
        t += Fc * np.tanh(qdot / vs)
    return t / r


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def cable_tensions(Xdot, Xddot, u, J, Jdot, dyn, tension):
    """Eq. (13) for any n: tau = (I_m qddot + D qdot + F_c sgn(qdot) - u) / r (N), L'' = J Xddot + Jdot Xdot."""
    r = dyn[RADIUS]
    Im = dyn[ACT_INERTIA]
    D = dyn[ACT_DAMPING]
    Fc = dyn[ACT_COULOMB]
    vs = dyn[COULOMB_SCALE]
    n = J.shape[1]
    for i in range(J.shape[0]):
        Ld = 0.0
        Ldd = 0.0
        for a in range(n):
            Ld += J[i, a] * Xdot[a]
            Ldd += J[i, a] * Xddot[a] + Jdot[i, a] * Xdot[a]
        tension[i] = drum_tension(Ld, Ldd, u[i], r, Im, D, Fc, vs)


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def cable_tensions_rates(Xddot, u, J, rates, dyn, tension):
    """Eq. (13) from J (m, n) and the cable rates :func:`equivalent_model` stores (``rates`` (m, 2): L'_i in column
    0, (dJ/dt Xdot)_i in column 1): L'' = J Xddot + (dJ/dt Xdot), tension (m,) (N).

    :func:`cable_tensions` without its products J Xdot and dJ/dt Xdot, which the nominal model has already formed.
    """
    r = dyn[RADIUS]
    Im = dyn[ACT_INERTIA]
    D = dyn[ACT_DAMPING]
    Fc = dyn[ACT_COULOMB]
    vs = dyn[COULOMB_SCALE]
    n = J.shape[1]
    for i in range(J.shape[0]):
        JX = 0.0
        for a in range(n):
            JX += J[i, a] * Xddot[a]
        tension[i] = drum_tension(rates[i, 0], JX + rates[i, 1], u[i], r, Im, D, Fc, vs)


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def cable_tensions_rows(Xddot, u, rows, dyn, tension):
    """Eq. (13) from the cable rows :func:`plant_rhs` stores (``rows`` (8, m): g = -J^T in rows 0-5, L' in row 6,
    dJ/dt Xdot in row 7): L'' = J Xddot + (dJ/dt Xdot), tension (m,) (N).

    J_i Xddot is -(g_i . Xddot), bit for bit the sum of J_i,a Xddot_a (negation is exact); one pass over the cables
    with no reduction, so it vectorises, and no tanh when F_c = 0 (:func:`drum_tension`'s arithmetic).
    """
    r = dyn[RADIUS]
    Im = dyn[ACT_INERTIA]
    D = dyn[ACT_DAMPING]
    Fc = dyn[ACT_COULOMB]
    vs = dyn[COULOMB_SCALE]
    a0, a1, a2, a3, a4, a5 = Xddot[0], Xddot[1], Xddot[2], Xddot[3], Xddot[4], Xddot[5]
    if Fc != 0.0:
        for i in range(tension.shape[0]):
            JX = -(rows[0, i] * a0 + rows[1, i] * a1 + rows[2, i] * a2 + rows[3, i] * a3 + rows[4, i] * a4
                   + rows[5, i] * a5)  # fmt: skip
            tension[i] = drum_tension(rows[6, i], JX + rows[7, i], u[i], r, Im, D, Fc, vs)
        return
    for i in range(tension.shape[0]):
        JX = -(rows[0, i] * a0 + rows[1, i] * a1 + rows[2, i] * a2 + rows[3, i] * a3 + rows[4, i] * a4
               + rows[5, i] * a5)  # fmt: skip
        tension[i] = (Im * (JX + rows[7, i]) / r + D * (rows[6, i] / r) - u[i]) / r  # drum_tension with F_c = 0


# ----- plant -----


class SpatialWork:
    """Scratch arrays of the spatial plant kernels for m cables, allocated once per run."""

    def __init__(self, m: int) -> None:
        self.R = np.empty((3, 3))
        self.lengths = np.empty(m)
        self.units = np.empty((m, 3))
        self.arms = np.empty((m, 3))
        self.J = np.empty((m, NDOF))
        self.Jdot = np.empty((m, NDOF))
        self.Mp = np.empty((NDOF, NDOF))
        self.bias = np.empty(NDOF)
        self.Meq = np.empty((NDOF, NDOF))
        self.heq = np.empty(NDOF)
        self.qbias = np.empty(m)
        self.rhs = np.empty(NDOF)
        self.Lw = np.empty((NDOF, NDOF))

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The scratch in the order :func:`plant_rhs` takes it (after ``dy``)."""
        return (
            self.R, self.lengths, self.units, self.arms, self.J, self.Jdot, self.Mp, self.bias,
            self.Meq, self.heq, self.qbias, self.rhs, self.Lw,
        )  # fmt: skip


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def plant_derivative_kernel(
    y, u, wext, geom, dyn, dy, R, lengths, units, arms, J, Jdot, Mp, bias, Meq, heq, qbias, rhs, Lw
):  # fmt: skip
    """dy/dt (13,) of the plant state y = (p, q, v, omega) under drum torques u (m,) and wrench wext (6,).

    The composition of the modular kernels (:func:`cable_geometry`, :func:`jacobian_rate_kernel`,
    :func:`rigid_body`, :func:`equivalent_mass`, :func:`equivalent_bias`, :func:`solve_spd`);
    :func:`plant_rhs` is the same computation fused for speed (a test compares them).
    wext = (force (N), torque about the platform origin (N m)), base frame. Solves
    M_eq X'' = J^T u - h_eq; the quaternion rate is 1/2 (0, omega) (x) q. Fills the scratch
    (J, Jdot, Meq, ... for :func:`cable_tensions`). Returns the smallest Cholesky pivot of M_eq
    (<= 0: M_eq not positive definite, dy is then not valid).
    """
    cable_geometry(y[0:7], geom, R, lengths, units, arms, J)
    Xdot = y[7:13]
    jacobian_rate_kernel(Xdot, lengths, units, arms, Jdot)
    rigid_body(R, y[10:13], dyn, Mp, bias)
    equivalent_mass(J, Mp, dyn, Meq)
    equivalent_bias(Xdot, J, Jdot, bias, wext, dyn, heq, qbias)
    for a in range(NDOF):
        s = 0.0
        for i in range(J.shape[0]):
            s += J[i, a] * u[i]
        rhs[a] = s - heq[a]
    pivot = solve_spd(Meq, rhs, dy[7:13], Lw)
    dy[0] = y[7]
    dy[1] = y[8]
    dy[2] = y[9]
    quaternion_rate(y, dy)
    return pivot


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def solve_spd6(A, b, x):
    """Solve A x = b for a symmetric positive definite A (6, 6) by 3x3 blocks (:func:`cdprlab.block_solve.block_solve`,
    the plant's solve); returns min(det of the upper-left block, det of its Schur complement) (<= 0: not positive
    definite, x not valid)."""
    detA, detS, x0, x1, x2, x3, x4, x5 = block_solve(
        A[0, 0], A[0, 1], A[0, 2], A[1, 1], A[1, 2], A[2, 2],
        A[0, 3], A[0, 4], A[0, 5], A[1, 3], A[1, 4], A[1, 5], A[2, 3], A[2, 4], A[2, 5],
        A[3, 3], A[3, 4], A[3, 5], A[4, 4], A[4, 5], A[5, 5],
        b[0], b[1], b[2], b[3], b[4], b[5],
    )  # fmt: skip
    x[0], x[1], x[2], x[3], x[4], x[5] = x0, x1, x2, x3, x4, x5
    return min(detA, detS)


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def _assemble_system(rot, dyn, wext, sums):
    """The 27 scalars (A, B, C, e) of M_eq = [[A, B], [B^T, C]] and e = J^T u - h_eq from ``rot`` = (R row-major,
    omega, r, I_m / r) of :func:`_cable_rows` and ``sums`` = the cable sums of :func:`_cable_sums`: s_ab =
    sum_i g_a g_b and f_a = sum_i g_a (qbias_i - u_i), g = -J_i = [u_i; (R b_i) x u_i] (:func:`plant_rhs`,
    :func:`equivalent_model`); the rigid body's terms (:func:`rigid_body`) in closed form. Tuples in, so numba
    inlines it (its inliner takes no call of 43 separate arguments).
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22, wx, wy, wz, r, k = rot
    (
        s00, s01, s02, s03, s04, s05, s11, s12, s13, s14, s15, s22, s23, s24, s25, s33, s34, s35, s44, s45, s55,
        f0, f1, f2, f3, f4, f5,
    ) = sums  # fmt: skip
    # rigid body (rigid_body): r_c = R c, I_G,w = R I_G R^T, centripetal, gyroscopic and gravity terms
    mass = dyn[MASS]
    ccx, ccy, ccz = dyn[COM], dyn[COM + 1], dyn[COM + 2]
    rx = r00 * ccx + r01 * ccy + r02 * ccz
    ry = r10 * ccx + r11 * ccy + r12 * ccz
    rz = r20 * ccx + r21 * ccy + r22 * ccz
    g00, g01, g02 = dyn[INERTIA], dyn[INERTIA + 1], dyn[INERTIA + 2]
    g10, g11, g12 = dyn[INERTIA + 3], dyn[INERTIA + 4], dyn[INERTIA + 5]
    g20, g21, g22 = dyn[INERTIA + 6], dyn[INERTIA + 7], dyn[INERTIA + 8]
    # T = I_G R^T, then I_G,w = R T
    t00 = g00 * r00 + g01 * r01 + g02 * r02
    t01 = g00 * r10 + g01 * r11 + g02 * r12
    t02 = g00 * r20 + g01 * r21 + g02 * r22
    t10 = g10 * r00 + g11 * r01 + g12 * r02
    t11 = g10 * r10 + g11 * r11 + g12 * r12
    t12 = g10 * r20 + g11 * r21 + g12 * r22
    t20 = g20 * r00 + g21 * r01 + g22 * r02
    t21 = g20 * r10 + g21 * r11 + g22 * r12
    t22 = g20 * r20 + g21 * r21 + g22 * r22
    i00 = r00 * t00 + r01 * t10 + r02 * t20
    i01 = r00 * t01 + r01 * t11 + r02 * t21
    i02 = r00 * t02 + r01 * t12 + r02 * t22
    i11 = r10 * t01 + r11 * t11 + r12 * t21
    i12 = r10 * t02 + r11 * t12 + r12 * t22
    i22 = r20 * t02 + r21 * t12 + r22 * t22
    iwx = i00 * wx + i01 * wy + i02 * wz
    iwy = i01 * wx + i11 * wy + i12 * wz
    iwz = i02 * wx + i12 * wy + i22 * wz
    ax = wy * rz - wz * ry
    ay = wz * rx - wx * rz
    az = wx * ry - wy * rx
    fx = (wy * az - wz * ay) - dyn[GRAVITY]
    fy = (wz * ax - wx * az) - dyn[GRAVITY + 1]
    fz = (wx * ay - wy * ax) - dyn[GRAVITY + 2]
    b0 = mass * fx
    b1 = mass * fy
    b2 = mass * fz
    b3 = (wy * iwz - wz * iwy) + mass * (ry * fz - rz * fy)
    b4 = (wz * iwx - wx * iwz) + mass * (rz * fx - rx * fz)
    b5 = (wx * iwy - wy * iwx) + mass * (rx * fy - ry * fx)
    # rhs = J^T u - h_eq, h_eq = r (b - w_ext) + J^T qbias
    e0 = f0 - r * (b0 - wext[0])
    e1 = f1 - r * (b1 - wext[1])
    e2 = f2 - r * (b2 - wext[2])
    e3 = f3 - r * (b3 - wext[3])
    e4 = f4 - r * (b4 - wext[4])
    e5 = f5 - r * (b5 - wext[5])
    # M_eq = r M_p + k J^T J, M_p = [[m I, -m [r_c]x], [m [r_c]x, I_G,w + m ([r_c]x)^T [r_c]x]]
    rm = r * mass
    rr = rx * rx + ry * ry + rz * rz
    a00 = rm + k * s00
    a01 = k * s01
    a02 = k * s02
    a11 = rm + k * s11
    a12 = k * s12
    a22 = rm + k * s22
    # B = upper-right block, -r m [r_c]x + k sums
    c00 = k * s03
    c01 = rm * rz + k * s04
    c02 = -rm * ry + k * s05
    c10 = -rm * rz + k * s13
    c11 = k * s14
    c12 = rm * rx + k * s15
    c20 = rm * ry + k * s23
    c21 = -rm * rx + k * s24
    c22 = k * s25
    d00 = r * (i00 + mass * (rr - rx * rx)) + k * s33
    d01 = r * (i01 - mass * rx * ry) + k * s34
    d02 = r * (i02 - mass * rx * rz) + k * s35
    d11 = r * (i11 + mass * (rr - ry * ry)) + k * s44
    d12 = r * (i12 - mass * ry * rz) + k * s45
    d22 = r * (i22 + mass * (rr - rz * rz)) + k * s55
    return (
        a00, a01, a02, a11, a12, a22,
        c00, c01, c02, c10, c11, c12, c20, c21, c22,
        d00, d01, d02, d11, d12, d22,
        e0, e1, e2, e3, e4, e5,
    )  # fmt: skip


#: cables whose per-cable scratch of :func:`plant_rhs` lives on the stack (more cables use the caller's scratch)
STACK_CABLES = 64
#: rows of the per-cable scratch of :func:`plant_rhs`: g = -J^T (6), L', dJ/dt Xdot, the drum bias
SCRATCH_ROWS = 9
#: rows of the per-cable scratch of :func:`equivalent_model`: those of plant_rhs and the dJ/dt row (6)
NOMINAL_ROWS = 15


@intrinsic
def stack_matrix(typingctx, rows, cols):
    """A C-contiguous float64 array (rows, cols) (literal ints) in the calling function's stack frame.

    LLVM knows such an array aliases no argument, so a loop that reads the arguments and writes it is
    vectorised with no run-time overlap checks, whatever the trip count; the heap scratch of a component's tuple
    may alias every other array, and for a few cables the checks cost more than the loop (LLVM then runs it
    scalar). Valid only until the calling function returns (never return it or store it).
    """
    for c in (rows, cols):
        if not isinstance(c, types.IntegerLiteral):
            raise RequireLiteralValue(c)
    nr, nc = rows.literal_value, cols.literal_value
    arrty = types.Array(types.float64, 2, "C")

    def codegen(context, builder, signature, args):
        from numba.np.arrayobj import make_array, populate_array

        ptr = cgutils.alloca_once(builder, context.get_value_type(types.float64), size=nr * nc)
        ary = make_array(arrty)(context, builder)
        intp = context.get_value_type(types.intp)
        shape = [intp(nr), intp(nc)]
        strides = [intp(8 * nc), intp(8)]
        populate_array(ary, data=ptr, shape=shape, strides=strides, itemsize=intp(8), meminfo=None)
        return ary._getvalue()

    return arrty(rows, cols), codegen


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def _cable_rows(X, V, geomT, dyn, W, jdot):
    """The per-cable pass of :func:`plant_rhs` and :func:`equivalent_model` at pose X (7,), twist V (6,), into the
    rows of W: g = -J_i^T = [u_i; (R b_i) x u_i] (0-5), L'_i (6), (dJ/dt Xdot)_i (7), the drum bias
    I_m r^-1 (dJ/dt Xdot)_i + D r^-1 L'_i + F_c sgn(q'_i) (8) and, when ``jdot`` (a constant of the caller), the
    dJ/dt row (9-14). No reduction, so it vectorises when W is on the stack. Returns (R row-major, omega, r, I_m / r).
    """
    qw, qx, qy, qz = X[3], X[4], X[5], X[6]
    s = 2.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
    r00 = 1.0 - s * (qy * qy + qz * qz)
    r01 = s * (qx * qy - qw * qz)
    r02 = s * (qx * qz + qw * qy)
    r10 = s * (qx * qy + qw * qz)
    r11 = 1.0 - s * (qx * qx + qz * qz)
    r12 = s * (qy * qz - qw * qx)
    r20 = s * (qx * qz - qw * qy)
    r21 = s * (qy * qz + qw * qx)
    r22 = 1.0 - s * (qx * qx + qy * qy)
    px, py, pz = X[0], X[1], X[2]
    vx, vy, vz = V[0], V[1], V[2]
    wx, wy, wz = V[3], V[4], V[5]
    r = dyn[RADIUS]
    inv_r = 1.0 / r
    k = dyn[ACT_INERTIA] * inv_r
    D = dyn[ACT_DAMPING]
    m = geomT.shape[1]
    # per cable: g = [u; (R b) x u], L' = u . l',
    # dJ/dt Xdot = (|l'|^2 - L'^2) / L - u . (omega x (omega x R b)), and the drum bias without Coulomb
    for i in range(m):
        bx, by, bz = geomT[3, i], geomT[4, i], geomT[5, i]
        rbx = r00 * bx + r01 * by + r02 * bz
        rby = r10 * bx + r11 * by + r12 * bz
        rbz = r20 * bx + r21 * by + r22 * bz
        lx = geomT[0, i] - px - rbx
        ly = geomT[1, i] - py - rby
        lz = geomT[2, i] - pz - rbz
        L = np.sqrt(lx * lx + ly * ly + lz * lz)
        inv_L = 1.0 / L if L > 0.0 else 0.0
        ux = lx * inv_L
        uy = ly * inv_L
        uz = lz * inv_L
        drx = wy * rbz - wz * rby
        dry = wz * rbx - wx * rbz
        drz = wx * rby - wy * rbx
        dlx = -(vx + drx)
        dly = -(vy + dry)
        dlz = -(vz + drz)
        Ld = ux * dlx + uy * dly + uz * dlz
        ox = wy * drz - wz * dry
        oy = wz * drx - wx * drz
        oz = wx * dry - wy * drx
        Jdx = (dlx * dlx + dly * dly + dlz * dlz - Ld * Ld) * inv_L - (ux * ox + uy * oy + uz * oz)
        W[0, i] = ux
        W[1, i] = uy
        W[2, i] = uz
        W[3, i] = rby * uz - rbz * uy
        W[4, i] = rbz * ux - rbx * uz
        W[5, i] = rbx * uy - rby * ux
        W[6, i] = Ld
        W[7, i] = Jdx
        W[8, i] = k * Jdx + D * (Ld * inv_r)
        if jdot:  # the dJ/dt rows (jacobian_rate_kernel's formula), for the nominal model's head
            dux = (dlx - ux * Ld) * inv_L
            duy = (dly - uy * Ld) * inv_L
            duz = (dlz - uz * Ld) * inv_L
            W[9, i] = -dux
            W[10, i] = -duy
            W[11, i] = -duz
            W[12, i] = -((dry * uz - drz * uy) + (rby * duz - rbz * duy))
            W[13, i] = -((drz * ux - drx * uz) + (rbz * dux - rbx * duz))
            W[14, i] = -((drx * uy - dry * ux) + (rbx * duy - rby * dux))
    Fc = dyn[ACT_COULOMB]
    if Fc != 0.0:  # a loop of its own: its tanh would keep the one above from vectorising
        vs = dyn[COULOMB_SCALE]
        for i in range(m):
            W[8, i] += Fc * np.tanh((W[6, i] * inv_r) / vs)
    return r00, r01, r02, r10, r11, r12, r20, r21, r22, wx, wy, wz, r, k


# the 27 sums of _cable_sums as products x[a] x[b] of the per-cable vector x = (g_0..g_5, -(u_i - qbias_i), 0),
# four sums to a vector (the last slot is padding): s_ab for a <= b in row order, then f_0..f_5
_SUM_PAIRS = [(a, b) for a in range(6) for b in range(a, 6)] + [(a, 6) for a in range(6)] + [(7, 7)]


@intrinsic
def _cable_sums(typingctx, W, u, m):
    """The sums over the m cables of g g^T (upper triangle, 21: s_ab for a <= b in row order) and -g (u_i -
    qbias_i) (6: f_a) from the rows of :func:`_cable_rows`, in 4-wide vectors across the sums (7 accumulators of
    4 sums each). Four cables at a time: their rows are loaded as vectors across the cables, the products of a
    vector's 4 sums are formed across the cables and transposed (4x4, 8 shuffles), and the 4 cables' products are
    added in cable order; the last m % 4 cables one at a time (one vector x of the cable's 8 values and shuffles of
    it). Each sum still adds its terms one at a time in cable order, and f_a -= g_a t is f_a + g_a (-t) (negation
    is exact), so the result is bit for bit that of scalar passes (tests/spatial/test_spatial_dynamics.py).
    Written as LLVM vector code: numba cannot vectorise a reduction without reordering it (fastmath), and across
    the sums there is no loop for it to vectorise. Reads W[0:6, i], W[8, i] and u[i] for i < m (bounds not
    checked).
    """
    if not (isinstance(W, types.Array) and W.ndim == 2 and W.dtype == types.float64 and W.layout == "C"):
        return None
    if not (isinstance(u, types.Array) and u.ndim == 1 and u.dtype == types.float64 and isinstance(m, types.Integer)):
        return None
    signature = types.UniTuple(types.float64, 27)(W, u, m)

    def codegen(context, builder, sig, args):
        intp = context.get_value_type(types.intp)
        i32 = ir.IntType(32)
        f64 = ir.DoubleType()
        vec = ir.VectorType(f64, 4)
        wa = context.make_array(sig.args[0])(context, builder, args[0])
        ua = context.make_array(sig.args[1])(context, builder, args[1])
        count = context.cast(builder, args[2], sig.args[2], types.intp)
        eight = ir.Constant(intp, 8)
        wrow = builder.sdiv(cgutils.unpack_tuple(builder, wa.strides, 2)[0], eight)  # elements per row of W
        ustep = builder.sdiv(cgutils.unpack_tuple(builder, ua.strides, 1)[0], eight)
        accs = [cgutils.alloca_once_value(builder, ir.Constant(vec, [0.0] * 4)) for _ in range(7)]
        neg_zero = ir.Constant(f64, -0.0)

        def w_ptr(r, i):
            return builder.gep(wa.data, [builder.add(builder.mul(wrow, ir.Constant(intp, r)), i)])

        def u_at(i):
            return builder.load(builder.gep(ua.data, [builder.mul(ustep, i)]))

        def mask(*lanes):
            return ir.Constant(ir.VectorType(i32, 4), list(lanes))

        # four cables at a time: x[r] = row r of the cables i..i+3
        blocks = builder.sdiv(count, ir.Constant(intp, 4))
        with cgutils.for_range(builder, blocks, intp=intp) as loop:
            i = builder.mul(loop.index, ir.Constant(intp, 4))
            rows = []
            for r in (0, 1, 2, 3, 4, 5, 8):
                ptr = builder.bitcast(w_ptr(r, i), vec.as_pointer())
                rows.append(builder.load(ptr, align=8))
            uv = ir.Constant(vec, ir.Undefined)
            for lane in range(4):
                ui = u_at(builder.add(i, ir.Constant(intp, lane)))
                uv = builder.insert_element(uv, ui, ir.Constant(i32, lane))
            t = builder.fsub(uv, rows[6])
            x = rows[:6] + [builder.fsub(ir.Constant(vec, [-0.0] * 4), t), None]
            for k in range(7):
                prods = [
                    builder.fmul(x[p], x[q]) if p < 7 else ir.Constant(vec, [0.0] * 4)
                    for p, q in _SUM_PAIRS[4 * k : 4 * k + 4]
                ]  # fmt: skip
                # transpose: column c = the 4 sums' products of cable i + c
                t0 = builder.shuffle_vector(prods[0], prods[1], mask(0, 4, 2, 6))
                t1 = builder.shuffle_vector(prods[0], prods[1], mask(1, 5, 3, 7))
                t2 = builder.shuffle_vector(prods[2], prods[3], mask(0, 4, 2, 6))
                t3 = builder.shuffle_vector(prods[2], prods[3], mask(1, 5, 3, 7))
                cols = (
                    builder.shuffle_vector(t0, t2, mask(0, 1, 4, 5)),
                    builder.shuffle_vector(t1, t3, mask(0, 1, 4, 5)),
                    builder.shuffle_vector(t0, t2, mask(2, 3, 6, 7)),
                    builder.shuffle_vector(t1, t3, mask(2, 3, 6, 7)),
                )
                acc = builder.load(accs[k])
                for col in cols:
                    acc = builder.fadd(acc, col)
                builder.store(acc, accs[k])
        # the last m % 4 cables, one at a time
        done = builder.mul(blocks, ir.Constant(intp, 4))
        with cgutils.for_range(builder, builder.sub(count, done), intp=intp) as loop:
            i = builder.add(done, loop.index)
            g = [builder.load(w_ptr(r, i)) for r in (0, 1, 2, 3, 4, 5, 8)]
            t = builder.fsub(u_at(i), g[6])
            x = g[:6] + [builder.fsub(neg_zero, t), ir.Constant(f64, 0.0)]
            for k in range(7):
                left = ir.Constant(vec, ir.Undefined)
                right = ir.Constant(vec, ir.Undefined)
                for lane, (p, q) in enumerate(_SUM_PAIRS[4 * k : 4 * k + 4]):
                    left = builder.insert_element(left, x[p], ir.Constant(i32, lane))
                    right = builder.insert_element(right, x[q], ir.Constant(i32, lane))
                builder.store(builder.fadd(builder.load(accs[k]), builder.fmul(left, right)), accs[k])
        sums = []
        for k in range(7):
            acc = builder.load(accs[k])
            sums.extend(builder.extract_element(acc, ir.Constant(i32, lane)) for lane in range(4))
        return context.make_tuple(builder, sig.return_type, sums[:27])

    return signature, codegen


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def _plant_rhs_rows(y, u, wext, geomT, dyn, dy, W):
    """:func:`plant_rhs` with its per-cable scratch W (>= (SCRATCH_ROWS, m)): the cables in structure-of-arrays
    form, one pass with no reduction (vectorised when W is on the stack), then the sums in cable order. W holds the
    cable rows of :func:`cable_tensions_rows` (0-7) on return."""
    rot = _cable_rows(y, y[7:13], geomT, dyn, W, False)
    m = geomT.shape[1]
    (
        a00, a01, a02, a11, a12, a22,
        c00, c01, c02, c10, c11, c12, c20, c21, c22,
        d00, d01, d02, d11, d12, d22,
        e0, e1, e2, e3, e4, e5,
    ) = _assemble_system(rot, dyn, wext, _cable_sums(W, u, m))  # fmt: skip
    detA, detS, x0, x1, x2, x3, x4, x5 = block_solve(
        a00, a01, a02, a11, a12, a22,
        c00, c01, c02, c10, c11, c12, c20, c21, c22,
        d00, d01, d02, d11, d12, d22,
        e0, e1, e2, e3, e4, e5,
    )  # fmt: skip
    dy[0] = y[7]
    dy[1] = y[8]
    dy[2] = y[9]
    quaternion_rate(y, dy)
    dy[7] = x0
    dy[8] = x1
    dy[9] = x2
    dy[10] = x3
    dy[11] = x4
    dy[12] = x5
    return min(detA, detS)


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def _equivalent_model_rows(X, Xdot, geomT, dyn, zero_u, zero_w, J, rates, Jdot, Meq, heq, W):
    """:func:`equivalent_model` with its per-cable scratch W (>= (NOMINAL_ROWS, m))."""
    rot = _cable_rows(X, Xdot, geomT, dyn, W, True)
    m = geomT.shape[1]
    for i in range(m):
        for a in range(6):
            J[i, a] = -W[a, i]
            Jdot[i, a] = W[9 + a, i]
        rates[i, 0] = W[6, i]
        rates[i, 1] = W[7, i]
    (
        a00, a01, a02, a11, a12, a22,
        c00, c01, c02, c10, c11, c12, c20, c21, c22,
        d00, d01, d02, d11, d12, d22,
        e0, e1, e2, e3, e4, e5,
    ) = _assemble_system(rot, dyn, zero_w, _cable_sums(W, zero_u, m))  # fmt: skip
    Meq[0, 0], Meq[0, 1], Meq[0, 2], Meq[1, 1], Meq[1, 2], Meq[2, 2] = a00, a01, a02, a11, a12, a22
    Meq[0, 3], Meq[0, 4], Meq[0, 5] = c00, c01, c02
    Meq[1, 3], Meq[1, 4], Meq[1, 5] = c10, c11, c12
    Meq[2, 3], Meq[2, 4], Meq[2, 5] = c20, c21, c22
    Meq[3, 3], Meq[3, 4], Meq[3, 5], Meq[4, 4], Meq[4, 5], Meq[5, 5] = d00, d01, d02, d11, d12, d22
    for a in range(6):
        for b in range(a + 1, 6):
            Meq[b, a] = Meq[a, b]
    heq[0], heq[1], heq[2], heq[3], heq[4], heq[5] = -e0, -e1, -e2, -e3, -e4, -e5


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def equivalent_model(X, Xdot, geomT, dyn, zero_u, zero_w, J, rates, Jdot, Meq, heq, scratch):
    """J, dJ/dt (m, 6), M_eq (6, 6) and h_eq (6,) (no external wrench) at pose X (7,), twist Xdot (6,), in one pass.

    The same values as :func:`cable_geometry`, :func:`jacobian_rate_kernel`, :func:`rigid_body`,
    :func:`equivalent_mass` and :func:`equivalent_bias` (up to rounding; a test compares them), from the passes of
    :func:`plant_rhs` (:func:`_cable_rows`, :func:`_cable_sums`, :func:`_assemble_system` with u = 0, w_ext = 0, so
    its right-hand side is -h_eq), the geometry in rows ``geomT`` (6, m). ``zero_u`` (m,), ``zero_w`` (6,) are
    zeros; ``rates`` (m, 2) receives (L'_i, (dJ/dt Xdot)_i); ``scratch`` (NOMINAL_ROWS, m) is used only for more
    than STACK_CABLES cables.
    """
    if geomT.shape[1] <= STACK_CABLES:
        W = stack_matrix(NOMINAL_ROWS, STACK_CABLES)
        _equivalent_model_rows(X, Xdot, geomT, dyn, zero_u, zero_w, J, rates, Jdot, Meq, heq, W)
    else:
        _equivalent_model_rows(X, Xdot, geomT, dyn, zero_u, zero_w, J, rates, Jdot, Meq, heq, scratch)


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def plant_rhs(y, u, wext, geomT, dyn, dy, rows, scratch):
    """dy/dt (13,) of the plant state y = (p, q, v, omega): :func:`plant_derivative_kernel` fused for speed.

    Same equations (module docstring), in scalars, from the geometry in structure-of-arrays form ``geomT`` (6, m)
    (:func:`pack_geometry_rows`). Fills ``rows`` (8, m) for :func:`cable_tensions_rows`: g = -J^T (rows 0-5), the
    length rates L'_i (row 6) and (dJ/dt Xdot)_i (row 7); ``scratch`` (SCRATCH_ROWS, m) is used only for more than
    STACK_CABLES cables (below that the scratch is on the stack, :func:`stack_matrix`). M_eq X'' = J^T u - h_eq is
    solved by 3x3 blocks (cofactor inverse of the translational block, then of its Schur complement: two
    divisions, no square roots). Returns min(det of the block, det of the Schur complement) (<= 0: M_eq not
    positive definite, dy not valid).
    """
    if geomT.shape[1] <= STACK_CABLES:  # one call per branch, so the compiler sees W as the stack array
        return _plant_rhs_copy(y, u, wext, geomT, dyn, dy, rows, stack_matrix(SCRATCH_ROWS, STACK_CABLES))
    return _plant_rhs_copy(y, u, wext, geomT, dyn, dy, rows, scratch)


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def _plant_rhs_copy(y, u, wext, geomT, dyn, dy, rows, W):
    det = _plant_rhs_rows(y, u, wext, geomT, dyn, dy, W)
    for c in range(8):
        for i in range(geomT.shape[1]):
            rows[c, i] = W[c, i]
    return det


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def plant_rhs_tensions(y, u, wext, geomT, dyn, dy, tension, scratch, with_tensions):
    """:func:`plant_rhs` without its copy of the cable rows and, when ``with_tensions``, the tensions of eq. (13) at
    y (m,) from the same pass (:func:`cable_tensions_rows` on the scratch): the closed loop's plant step, which
    needs the tensions at a sub-step's start only, so its other RK4 stages copy nothing. Same bits as
    :func:`plant_rhs` then :func:`cable_tensions_rows` (a test compares); ``tension`` is not touched otherwise.
    """
    if geomT.shape[1] <= STACK_CABLES:  # one call per branch, so the compiler sees W as the stack array
        W = stack_matrix(SCRATCH_ROWS, STACK_CABLES)
        return _plant_rhs_tensions_rows(y, u, wext, geomT, dyn, dy, tension, W, with_tensions)
    return _plant_rhs_tensions_rows(y, u, wext, geomT, dyn, dy, tension, scratch, with_tensions)


@njit(cache=True, error_model="numpy", inline="always", **NO_RUNTIME)
def _plant_rhs_tensions_rows(y, u, wext, geomT, dyn, dy, tension, W, with_tensions):
    det = _plant_rhs_rows(y, u, wext, geomT, dyn, dy, W)
    if with_tensions:
        cable_tensions_rows(dy[7:13], u, W, dyn, tension)
    return det


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def normalize_quaternion(y):
    """Scale y[3:7] to unit length (after each integration step)."""
    n = np.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5] + y[6] * y[6])
    for k in range(3, 7):
        y[k] /= n


@njit(cache=True, error_model="numpy", **NO_RUNTIME)
def rk4_step(y, u, wext, h, geomT, dyn, k1, k2, k3, k4, ytmp, rows, scratch):
    """One classical RK4 step of length h (s) of :func:`plant_rhs`, u and wext held; y is updated in place.

    The quaternion is renormalised after the step. ``rows`` (8, m) holds the last stage's on return
    (:func:`plant_rhs`). Returns the smallest determinant check of the four stages (<= 0 signals a
    failed step).
    """
    n = y.shape[0]
    p = plant_rhs(y, u, wext, geomT, dyn, k1, rows, scratch)
    for k in range(n):
        ytmp[k] = y[k] + 0.5 * h * k1[k]
    p2 = plant_rhs(ytmp, u, wext, geomT, dyn, k2, rows, scratch)
    for k in range(n):
        ytmp[k] = y[k] + 0.5 * h * k2[k]
    p3 = plant_rhs(ytmp, u, wext, geomT, dyn, k3, rows, scratch)
    for k in range(n):
        ytmp[k] = y[k] + h * k3[k]
    p4 = plant_rhs(ytmp, u, wext, geomT, dyn, k4, rows, scratch)
    for k in range(n):
        y[k] += h / 6.0 * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k])
    normalize_quaternion(y)
    return min(p, p2, p3, p4)


@njit(cache=True, error_model="numpy")
def _open_loop(y0, U, W, dt, geomT, dyn, Y, T):
    """Y[k] = state at t = k dt (steps + 1, 13); T[k] = tensions at the start of step k (steps, m).

    Returns the number of steps done (fewer than requested when M_eq stops being positive definite).
    """
    m = geomT.shape[1]
    steps = U.shape[0]
    rows = np.empty((8, m))
    scratch = np.empty((SCRATCH_ROWS, m))
    d0 = np.empty(NSTATE)
    k1 = np.empty(NSTATE)
    k2 = np.empty(NSTATE)
    k3 = np.empty(NSTATE)
    k4 = np.empty(NSTATE)
    ytmp = np.empty(NSTATE)
    y = y0.copy()
    normalize_quaternion(y)
    Y[0, :] = y
    for s in range(steps):
        u = U[s]
        w = W[s]
        # tensions of eq. (13) at the step start (the first RK4 stage's state)
        plant_rhs(y, u, w, geomT, dyn, d0, rows, scratch)
        cable_tensions_rows(d0[7:13], u, rows, dyn, T[s])
        pivot = rk4_step(y, u, w, dt, geomT, dyn, k1, k2, k3, k4, ytmp, rows, scratch)
        if not pivot > 0.0:
            return s
        Y[s + 1, :] = y
    return steps


# ----- NumPy-level API -----


def pack_geometry(anchors, attachments) -> np.ndarray:
    """The (m, 6) array (a_x, a_y, a_z, b_x, b_y, b_z) the kernels take, from (m, 3) anchors and attachments (m)."""
    a = np.asarray(anchors, dtype=float)
    b = np.asarray(attachments, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3 or b.shape != a.shape:
        raise ValueError(f"anchors and attachments must both have shape (m, 3), got {a.shape} and {b.shape}")
    return np.ascontiguousarray(np.hstack([a, b]))


def pack_geometry_rows(geom) -> np.ndarray:
    """The geometry (6, m) in structure-of-arrays form (rows a_x, a_y, a_z, b_x, b_y, b_z) that :func:`plant_rhs`
    takes, from the packed (m, 6) array of :func:`pack_geometry`."""
    g = np.asarray(geom, dtype=float)
    if g.ndim != 2 or g.shape[1] != 6:
        raise ValueError(f"geom must have shape (m, 6), got {g.shape}")
    return np.ascontiguousarray(g.T)


def pack_dynamics(
    mass: float,
    inertia,
    center_of_mass=(0.0, 0.0, 0.0),
    gravity=(0.0, 0.0, -9.81),
    drum_radius: float = 0.05,
    actuator_inertia: float = 0.0,
    actuator_damping: float = 0.0,
    actuator_coulomb: float = 0.0,
    coulomb_velocity: float = 1e-3,
) -> np.ndarray:
    """The packed parameter vector ``dyn`` (NDYN,) of the kernels (drum-side drive values; SI units).

    ``inertia`` is I_G (3, 3) about the centre of mass in the platform frame (kg m^2).
    """
    dyn = np.zeros(NDYN)
    dyn[MASS] = mass
    dyn[COM : COM + 3] = center_of_mass
    dyn[INERTIA : INERTIA + 9] = np.asarray(inertia, dtype=float).reshape(9)
    dyn[GRAVITY : GRAVITY + 3] = gravity
    dyn[RADIUS] = drum_radius
    dyn[ACT_INERTIA] = actuator_inertia
    dyn[ACT_DAMPING] = actuator_damping
    dyn[ACT_COULOMB] = actuator_coulomb
    dyn[COULOMB_SCALE] = coulomb_velocity
    return dyn


def as_pose(X, name: str = "X") -> np.ndarray:
    """X as a float array of shape (7,) = (x, y, z, qw, qx, qy, qz), quaternion normalised; ValueError otherwise."""
    arr = np.array(X, dtype=float)
    if arr.shape != (7,):
        raise ValueError(f"{name} must have shape (7,) = (x, y, z, qw, qx, qy, qz), got {arr.shape}")
    n = np.linalg.norm(arr[3:7])
    if not n > 0.0:
        raise ValueError(f"{name}: the quaternion (qw, qx, qy, qz) is zero")
    arr[3:7] /= n
    return arr


def as_twist(Xdot, name: str = "Xdot") -> np.ndarray:
    """Xdot as a float array of shape (6,) = (vx, vy, vz, wx, wy, wz); ValueError otherwise."""
    arr = np.asarray(Xdot, dtype=float)
    if arr.shape != (NDOF,):
        raise ValueError(f"{name} must have shape (6,) = (vx, vy, vz, wx, wy, wz), got {arr.shape}")
    return arr


def cable_state(geom: np.ndarray, X) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(lengths (m,), unit vectors u (m, 3), arms R b_i (m, 3), J (m, 6)) at pose X (7,)."""
    X = as_pose(X)
    m = geom.shape[0]
    R = np.empty((3, 3))
    lengths, units, arms, J = np.empty(m), np.empty((m, 3)), np.empty((m, 3)), np.empty((m, NDOF))
    cable_geometry(X, geom, R, lengths, units, arms, J)
    return lengths, units, arms, J


def jacobian_rate(geom: np.ndarray, X, Xdot) -> np.ndarray:
    """dJ/dt (m, 6) at pose X (7,) moving with twist Xdot (6,), omega in the base frame."""
    lengths, units, arms, _ = cable_state(geom, X)
    Jdot = np.empty((geom.shape[0], NDOF))
    jacobian_rate_kernel(as_twist(Xdot), lengths, units, arms, Jdot)
    return Jdot


def platform_terms(dyn: np.ndarray, X) -> tuple[np.ndarray, np.ndarray]:
    """(M_p (6, 6), R (3, 3)) at pose X: the platform's mass matrix about its origin, base frame."""
    X = as_pose(X)
    R = np.empty((3, 3))
    quat_to_matrix(X[3:7], R)
    Mp, bias = np.empty((NDOF, NDOF)), np.empty(NDOF)
    rigid_body(R, np.zeros(3), dyn, Mp, bias)
    return Mp, R


def platform_acceleration(geom: np.ndarray, dyn: np.ndarray, X, Xdot, tensions, wrench=None) -> np.ndarray:
    """X'' = (p'' (m/s^2), omega' (rad/s^2)) of the platform alone under cable tensions (m,) (N).

    Solves M_p X'' = A^T tau + w_ext - b; ``wrench`` is the external wrench (force (N), torque
    about the platform origin (N m)), base frame, default zero. The drums play no part.
    """
    X = as_pose(X)
    Xdot = as_twist(Xdot)
    tau = np.asarray(tensions, dtype=float)
    if tau.shape != (geom.shape[0],):
        raise ValueError(f"tensions must have shape ({geom.shape[0]},), got {tau.shape}")
    w = np.zeros(NDOF) if wrench is None else np.asarray(wrench, dtype=float)
    if w.shape != (NDOF,):
        raise ValueError(f"wrench must have shape (6,) = (fx, fy, fz, mx, my, mz), got {w.shape}")
    _, _, _, J = cable_state(geom, X)
    R = np.empty((3, 3))
    quat_to_matrix(X[3:7], R)
    Mp, bias = np.empty((NDOF, NDOF)), np.empty(NDOF)
    rigid_body(R, np.ascontiguousarray(Xdot[3:6]), dyn, Mp, bias)
    return np.linalg.solve(Mp, -J.T @ tau + w - bias)


def gravity_wrench(dyn: np.ndarray, X) -> np.ndarray:
    """Wrench of gravity on the platform about its origin, base frame: (m g, r_c x m g) (N, N m), shape (6,)."""
    X = as_pose(X)
    R = np.empty((3, 3))
    quat_to_matrix(X[3:7], R)
    g = dyn[GRAVITY : GRAVITY + 3]
    f = dyn[MASS] * g
    rc = R @ dyn[COM : COM + 3]
    return np.concatenate([f, np.cross(rc, f)])


def plant_derivative(geom: np.ndarray, dyn: np.ndarray, y, u, wrench=None) -> tuple[np.ndarray, np.ndarray]:
    """(dy/dt (13,), tensions (m,) (N)) of the plant state y = (p, q, v, omega) under drum torques u (m,) (N m)."""
    y = np.array(y, dtype=float)
    if y.shape != (NSTATE,):
        raise ValueError(f"y must have shape (13,) = (p, q, v, omega), got {y.shape}")
    m = geom.shape[0]
    u = np.ascontiguousarray(u, dtype=float)
    if u.shape != (m,):
        raise ValueError(f"u must have shape ({m},), got {u.shape}")
    w = np.zeros(NDOF) if wrench is None else np.ascontiguousarray(wrench, dtype=float)
    work = SpatialWork(m)
    dy = np.empty(NSTATE)
    pivot = plant_derivative_kernel(y, u, w, geom, dyn, dy, *work.arrays())
    if not pivot > 0.0:
        raise ValueError("the equivalent mass matrix M_eq is not positive definite at this state")
    tau = np.empty(m)
    cable_tensions(y[7:13], dy[7:13], u, work.J, work.Jdot, dyn, tau)
    return dy, tau


def mechanical_energy(geom: np.ndarray, dyn: np.ndarray, y) -> float:
    """Kinetic energy of platform and drums plus the platform's potential energy in gravity (J).

    1/2 Xdot^T M_p Xdot + 1/2 I_m sum(qdot_i^2) - m g . (p + R c), with qdot = J Xdot / r.
    """
    y = np.asarray(y, dtype=float)
    Mp, R = platform_terms(dyn, y[0:7])
    _, _, _, J = cable_state(geom, y[0:7])
    xd = y[7:13]
    qdot = J @ xd / dyn[RADIUS]
    kinetic = 0.5 * xd @ Mp @ xd + 0.5 * dyn[ACT_INERTIA] * float(qdot @ qdot)
    g = dyn[GRAVITY : GRAVITY + 3]
    potential = -dyn[MASS] * float(g @ (y[0:3] + R @ dyn[COM : COM + 3]))
    return float(kinetic + potential)


def simulate_open_loop(
    robot: Any,
    y0,
    u: Callable[[float], Any] | Any,
    wrench: Callable[[float], Any] | Any = None,
    dt: float = 1e-3,
    steps: int = 1000,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate the plant with RK4 under given drum torques (an open-loop run, for tests and users).

    Parameters
    ----------
    robot : SpatialRobot or tuple (geom, dyn)
        The robot (its ``packed()`` arrays are used) or the packed arrays themselves.
    y0 : array (13,)
        Initial state (p (m), q (unit quaternion, renormalised), v (m/s), omega (rad/s, base frame)).
    u : array (m,) or callable t -> array (m,)
        Drum torques (N m), held over each step (zero-order hold, as the drives of the closed loop).
    wrench : array (6,) or callable t -> array (6,), optional
        External wrench (force (N), torque about the platform origin (N m)), base frame, held likewise.
    dt : float
        Step (s).
    steps : int
        Number of steps.

    Returns
    -------
    t : array (steps + 1,)
        Times t_k = k dt (s).
    Y : array (steps + 1, 13)
        States at t_k.
    tensions : array (steps, m)
        Tensions of eq. (13) at the start of each step (N), never clipped: a negative value is a slack
        cable the rigid-cable model does not stop.

    The arrays are shorter when M_eq stops being positive definite (the run stops there).
    """
    geom, dyn = robot if isinstance(robot, tuple) else robot.packed()
    m = geom.shape[0]
    t = np.arange(steps + 1) * dt
    U = np.empty((steps, m))
    W = np.zeros((steps, NDOF))
    for k in range(steps):
        U[k] = u(t[k]) if callable(u) else u
        if wrench is not None:
            W[k] = wrench(t[k]) if callable(wrench) else wrench
    y = np.array(y0, dtype=float)
    if y.shape != (NSTATE,):
        raise ValueError(f"y0 must have shape (13,) = (p, q, v, omega), got {y.shape}")
    Y = np.zeros((steps + 1, NSTATE))
    T = np.zeros((steps, m))
    done = _open_loop(y, U, W, float(dt), pack_geometry_rows(geom), dyn, Y, T)
    return t[: done + 1], Y[: done + 1], T[:done]


# ----- rotation helpers, NumPy level -----


def quaternion_to_matrix(q) -> np.ndarray:
    """Rotation matrix (3, 3) of the quaternion q = (qw, qx, qy, qz) (normalised first)."""
    R = np.empty((3, 3))
    quat_to_matrix(np.asarray(q, dtype=float), R)
    return R


def matrix_to_quaternion(R) -> np.ndarray:
    """Unit quaternion (4,) (qw >= 0) of a rotation matrix (3, 3)."""
    q = np.empty(4)
    matrix_to_quat(np.ascontiguousarray(R, dtype=float), q)
    return q


def rotation_log(R) -> np.ndarray:
    """SO(3) log map: the rotation vector (3,) (rad, angle in [0, pi]) of the rotation matrix R (3, 3)."""
    v = np.empty(3)
    quat_log(matrix_to_quaternion(R), v)
    return v


def quaternion_log(q) -> np.ndarray:
    """Rotation vector (3,) (rad) of the quaternion q (4,) (normalised first)."""
    q = np.asarray(q, dtype=float)
    v = np.empty(3)
    quat_log(q / np.linalg.norm(q), v)
    return v


def quaternion_exp(v) -> np.ndarray:
    """Unit quaternion (4,) of the rotation vector v (3,) (rad)."""
    q = np.empty(4)
    quat_exp(np.asarray(v, dtype=float), q)
    return q


def quaternion_multiply(a, b) -> np.ndarray:
    """Hamilton product a (x) b of two quaternions (4,) (scalar first)."""
    out = np.empty(4)
    quat_multiply(np.asarray(a, dtype=float), np.asarray(b, dtype=float), out)
    return out


def slerp(q0, q1, s: float) -> np.ndarray:
    """Spherical linear interpolation between unit quaternions q0 and q1 at s in [0, 1], along the shorter arc.

    Equals exp(s log(q1 (x) q0*)) (x) q0: constant angular velocity about a fixed base-frame axis.
    """
    a = np.asarray(q0, dtype=float)
    b = np.asarray(q1, dtype=float)
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    conj = a * np.array([1.0, -1.0, -1.0, -1.0])
    rel = quaternion_multiply(b, conj)
    out = quaternion_multiply(quaternion_exp(s * quaternion_log(rel)), a)
    return out / np.linalg.norm(out)
