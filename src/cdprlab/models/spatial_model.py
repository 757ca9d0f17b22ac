"""The spatial 6-DOF model in the closed loop: pose X = (x, y, z, qw, qx, qy, qz), twist (v, omega).

The plant, nominal-model and allocator components of a :class:`~cdprlab.robot.SpatialRobot`
(docs/extending.md). The physics are the kernels of :mod:`cdprlab.models.spatial` (fused
``plant_rhs``, ``cable_tensions``, ``rigid_body``, ``equivalent_mass``/``equivalent_bias``);
this module only wraps them in the loop's signatures. The allocator calls the least-2-norm
kernels of :mod:`cdprlab.allocation` (r = 0, 1, 2, > 2).

Pose error (n = 6 channels): e = [p_d - p ; log(q_d (x) q*)], the rotation vector of R_d R^T
(base frame, angle in [0, pi]). Its rate is taken as e' = [p_d' - p' ; omega_d - omega]: the
exact rate of the rotation vector is J_l(e)^-1 (omega_d - omega), with J_l^-1 = I - [e]x / 2 +
O(|e|^2), so the approximation is first order in the rotation error (exact at e = 0, the sliding
surface's target).

Reference row (19 values): [p_d (3), q_d (4), p_d' (3), omega_d (3), p_d'' (3), omega_d' (3)],
angular rates in the base frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from cdprlab.allocation import (
    FEASIBLE,
    SINGULAR,
    AllocationWork,
    allocate_qp,
    allocate_r0,
    allocate_r1,
    allocate_r2,
    default_tolerance,
)
from cdprlab.core.component import M_DYN, M_HEQ, M_J, M_JDOT, M_MEQ, Built
from cdprlab.core.kernels import C_INFEASIBLE, INFEASIBLE, JIT, STOPPED_INFEASIBLE, event
from cdprlab.models.spatial import (
    NDOF,
    NOMINAL_ROWS,
    NSTATE,
    SCRATCH_ROWS,
    cable_geometry,
    cable_tensions_rates,
    cable_tensions_rows,
    equivalent_bias,
    equivalent_mass,
    equivalent_model,
    gravity_wrench,
    normalize_quaternion,
    pack_geometry_rows,
    plant_rhs_tensions,
    quat_to_matrix,
    rigid_body,
    rotation_vector,
    solve_spd6,
)

#: the nominal model's cable rates (m, 2): (L'_i, (dJ/dt Xdot)_i), written by both nominal steps
M_RATES = 18

# ----- plant -----


@njit(**JIT)
def plant_rhs(y, u, w, plant, dy):
    """d/dt (p, q, v, omega) of the platform with its drums (fused kernel); returns min block det of M_eq."""
    return plant_rhs_tensions(y, u, w, plant[4], plant[1], dy, dy, plant[3], False)  # dy: no tensions written


@njit(**JIT)
def plant_start(y, u, w, plant, dy, tau):
    """plant_rhs and the tensions of eq. (13) at y, from the same pass (the loop's sub-step start)."""
    return plant_rhs_tensions(y, u, w, plant[4], plant[1], dy, tau, plant[3], True)


@njit(**JIT)
def plant_tensions(y, dy, u, plant, tau):
    """Eq. (13) at state y with derivative dy, from the cable rows (-J^T, L', dJ/dt Xdot) in plant[2], which
    :func:`cdprlab.models.spatial.plant_rhs` fills (the plants of cdprlab.cable_plant with ideal or hefty cables)."""
    dyn, rows, accel = plant[1], plant[2], plant[5]
    for a in range(6):
        accel[a] = dy[7 + a]
    cable_tensions_rows(accel, u, rows, dyn, tau)


@njit(**JIT)
def plant_check(y, det, plant):
    """0, or why the run diverged: non-finite state (1), origin outside the frame's box (2), M_eq (3)."""
    return state_check(y, det, plant[6])


@njit(**JIT)
def state_check(y, det, box):
    """0, or why a spatial state diverged: non-finite (1), origin outside box = (x0, x1, y0, y1, z0, z1) (2),
    a mass matrix whose factorisation's pivot product det is not positive (3)."""
    for c in range(y.shape[0]):
        if not np.isfinite(y[c]):
            return 1
    for a in range(3):
        if y[a] <= box[2 * a] or y[a] >= box[2 * a + 1]:
            return 2
    if not det > 0.0:
        return 3
    return 0


@njit(**JIT)
def renormalize(y, plant):
    """Back onto the unit sphere after every integration step (RK4 leaves |q| = 1 + O(h^5))."""
    normalize_quaternion(y)


@njit(cache=True, error_model="numpy", inline="always")
def _rotation_error(qd0, qd1, qd2, qd3, q0, q1, q2, q3, e):
    """e[3:6] = rotation vector of q_d (x) q* (= log of R_d R^T), angle in [0, pi]."""
    w = qd0 * q0 + qd1 * q1 + qd2 * q2 + qd3 * q3
    x = -qd0 * q1 + qd1 * q0 - qd2 * q3 + qd3 * q2
    y = -qd0 * q2 + qd1 * q3 + qd2 * q0 - qd3 * q1
    z = -qd0 * q3 - qd1 * q2 + qd2 * q1 + qd3 * q0
    e[3], e[4], e[5] = rotation_vector(w, x, y, z)


@njit(**JIT)
def pose_error(ref, X, Xdot, e, edot, xdd_d):
    """e = [p_d - p; log(R_d R^T)], e' = [p_d' - p'; omega_d - omega] (module docstring), X_d''."""
    for a in range(3):
        e[a] = ref[a] - X[a]
    _rotation_error(ref[3], ref[4], ref[5], ref[6], X[3], X[4], X[5], X[6], e)
    for a in range(6):
        edot[a] = ref[7 + a] - Xdot[a]
        xdd_d[a] = ref[13 + a]


@njit(**JIT)
def state_error(ref, y, err):
    """The true pose error from the plant state (the metrics' error), same channels as pose_error."""
    for a in range(3):
        err[a] = ref[a] - y[a]
    _rotation_error(ref[3], ref[4], ref[5], ref[6], y[3], y[4], y[5], y[6], err)


# ----- nominal model -----


@njit(**JIT)
def nominal_full(X, Xdot, model):
    """J(X), dJ/dt, M_eq and h_eq of the nominal robot at the measured state (no external wrench), in one fused
    pass (cdprlab.models.spatial.equivalent_model)."""
    Meq, heq, J, Jdot, dyn = model[M_MEQ], model[M_HEQ], model[M_J], model[M_JDOT], model[M_DYN]
    equivalent_model(X, Xdot, model[20], dyn, model[19], model[15], J, model[18], Jdot, Meq, heq, model[21])


@njit(**JIT)
def nominal_constant(X, Xdot, model):
    """The paper's simplification in 6-D: J and M_eq fixed at the nominal pose, dJ/dt = 0; h_eq at the
    measured orientation and twist (gravity moment, gyroscopic term, drum friction)."""
    heq, J, Jdot, dyn = model[M_HEQ], model[M_J], model[M_JDOT], model[M_DYN]
    R, Mp, bias, qbias, zero, omega, quat = model[8], model[12], model[13], model[14], model[15], model[16], model[17]
    for a in range(4):
        quat[a] = X[3 + a]
    quat_to_matrix(quat, R)
    for a in range(3):
        omega[a] = Xdot[3 + a]
    rigid_body(R, omega, dyn, Mp, bias)
    equivalent_bias(Xdot, J, Jdot, bias, zero, dyn, heq, qbias)
    rates = model[M_RATES]  # (L', dJ/dt Xdot) per cable, as nominal_full's: (J Xdot, 0) with dJ/dt = 0
    for i in range(J.shape[0]):
        Ld = 0.0
        for a in range(J.shape[1]):
            Ld += J[i, a] * Xdot[a]
        rates[i, 0] = Ld
        rates[i, 1] = 0.0


# ----- allocator: J^T u = v with the predicted tensions inside their bounds -----
#
# With the nominal model's acceleration xdd = M_eq^-1 (v - h_eq), eq. (13) gives the tensions
# tau = tau0 - u / r, tau0 the tensions at u = 0. So J^T u = v is A^T tau = v / r - J^T tau0
# (A^T = -J^T): a wrench allocation, solved by cdprlab.allocation; then u = r (tau0 - tau).


@njit(**JIT)
def _wrench(data, model, Xdot, v):
    """The wrench problem of v: tau0 into data[5] and, into data[4], the negated wrench -(v / r - J^T tau0).

    tau0 is eq. (13) at u = 0 from the nominal model's cable rates (model[M_RATES]: L' and dJ/dt Xdot, which both
    nominal steps store), so no J Xdot or dJ/dt Xdot product is formed again here (Xdot is not read).

    The kernels then take J^T (the transposed view of the C-contiguous J, which the QR reads row by row) as
    their AT: J^T tau = -(v / r - J^T tau0) is A^T tau = v / r - J^T tau0 with both sides negated (A^T = -J^T),
    the same constraints, so the same tensions (negation is exact), with no copy of A.
    """
    wv, tau0, xdd, rhs, zero = data[4], data[5], data[6], data[7], data[9]
    Meq, heq, J, rates, dyn = model[M_MEQ], model[M_HEQ], model[M_J], model[M_RATES], model[M_DYN]
    for a in range(NDOF):
        rhs[a] = v[a] - heq[a]
    solve_spd6(Meq, rhs, xdd)  # the plant's 3x3 block solve: no square roots
    cable_tensions_rates(xdd, zero, J, rates, dyn, tau0)
    radius = data[0][3]
    # the six sums side by side over the rows of J, each in cable order
    s0 = s1 = s2 = s3 = s4 = s5 = 0.0
    for i in range(J.shape[0]):
        t = tau0[i]
        s0 += J[i, 0] * t
        s1 += J[i, 1] * t
        s2 += J[i, 2] * t
        s3 += J[i, 3] * t
        s4 += J[i, 4] * t
        s5 += J[i, 5] * t
    wv[0] = s0 - v[0] / radius
    wv[1] = s1 - v[1] / radius
    wv[2] = s2 - v[2] / radius
    wv[3] = s3 - v[3] / radius
    wv[4] = s4 - v[4] / radius
    wv[5] = s5 - v[5] / radius


@njit(**JIT)
def _torques(data, status, violation, u, t, events, counters):
    """u = r (tau0 - tau); an infeasible step is counted and recorded (tau is then the least-norm
    exact solution, not clipped); returns (run status, ||tau - tau_p|| (N))."""
    opts, tau, tau0, tau_p = data[0], data[10], data[5], data[17]
    radius = opts[3]
    m = tau.shape[0]
    lam = 0.0
    if status == SINGULAR:  # no valid tensions: the drives keep the last torques
        lam = np.nan
    else:
        for i in range(m):
            u[i] = radius * (tau0[i] - tau[i])
            d = tau[i] - tau_p[i]
            lam += d * d
        lam = np.sqrt(lam)
    if status == FEASIBLE:
        return 0, lam
    counters[C_INFEASIBLE] += 1
    event(events, counters, t, INFEASIBLE, -1, violation)
    return (STOPPED_INFEASIBLE if opts[1] > 0.0 else 0), lam


@njit(**JIT)
def allocate_spatial_r0(data, model, Xdot, v, u, t, events, counters):
    """r = 0: the unique tensions (cdprlab.allocation.allocate_r0)."""
    _wrench(data, model, Xdot, v)
    lo, hi, tol = data[1], data[2], data[0][0]
    H, V, beta, N, Rm, zc, tau_p = data[11:18]
    status, viol = allocate_r0(model[M_J].T, data[4], lo, hi, tol, data[10], H, V, beta, N, Rm, zc, tau_p)
    return _torques(data, status, viol, u, t, events, counters)


@njit(**JIT)
def allocate_spatial_r1(data, model, Xdot, v, u, t, events, counters):
    """r = 1: closed form (cdprlab.allocation.allocate_r1)."""
    _wrench(data, model, Xdot, v)
    lo, hi, tol = data[1], data[2], data[0][0]
    H, V, beta, N, Rm, zc, tau_p = data[11:18]
    status, viol = allocate_r1(model[M_J].T, data[4], lo, hi, tol, data[10], H, V, beta, N, Rm, zc, tau_p)
    return _torques(data, status, viol, u, t, events, counters)


@njit(**JIT)
def allocate_spatial_r2(data, model, Xdot, v, u, t, events, counters):
    """r = 2: the feasible polygon, warm-started from the last step's active set (cdprlab.allocation.allocate_r2)."""
    _wrench(data, model, Xdot, v)
    lo, hi, tol = data[1], data[2], data[0][0]
    H, V, beta, N, Rm, zc, tau_p, P0, P1 = data[11:20]
    status, viol = allocate_r2(
        model[M_J].T, data[4], lo, hi, tol, data[10], H, V, beta, N, Rm, zc, tau_p, P0, P1, data[31], data[32]
    )
    return _torques(data, status, viol, u, t, events, counters)


@njit(**JIT)
def allocate_spatial_qp(data, model, Xdot, v, u, t, events, counters):
    """r > 2: the dual active-set QP (cdprlab.allocation.allocate_qp)."""
    _wrench(data, model, Xdot, v)
    lo, hi, tol = data[1], data[2], data[0][0]
    H, V, beta, N, Rm, zc, tau_p = data[11:18]
    C, bb, y0, y, Jm, Rq, dq, zq, rv, uq, act = data[20:31]
    status, viol = allocate_qp(
        model[M_J].T, data[4], lo, hi, tol, data[10], H, V, beta, N, Rm, zc, tau_p,
        C, bb, y0, y, Jm, Rq, dq, zq, rv, uq, act,
    )  # fmt: skip
    return _torques(data, status, viol, u, t, events, counters)


STRATEGIES = {0: "allocate_spatial_r0", 1: "allocate_spatial_r1", 2: "allocate_spatial_r2"}


@dataclass(frozen=True)
class SpatialAllocator:
    """Least-2-norm tensions inside [lo, hi] (per cable, N) with J^T u = v; the kernel by r = m - n.

    ``stop``: end the run at the first infeasible step (else go on with the least-norm exact
    tensions, which leave their bounds; every such step is an event).
    """

    lo: Any
    hi: Any
    stop: bool = False

    def build(self, nominal: Built, allocates: bool) -> Built:
        """Arrays for the nominal model's J (m x n) and drum radius."""
        if not allocates:
            from cdprlab.tension import Allocator

            return Allocator().build(nominal, False)
        model = nominal.data
        m, n = model[M_J].shape
        if n != NDOF:  # the kernels below (wrench, warm vertex) are written for the six-dof platform
            raise ValueError(f"SpatialAllocator needs the spatial model's J (m, {NDOF}), got (m, {n})")
        lo = np.ascontiguousarray(np.broadcast_to(np.asarray(self.lo, float), (m,)))
        hi = np.ascontiguousarray(np.broadcast_to(np.asarray(self.hi, float), (m,)))
        radius = float(model[M_DYN][16])  # cdprlab.models.spatial.RADIUS
        opts = np.array([default_tolerance(lo, hi), 1.0 if self.stop else 0.0, float(m - n), radius])
        work = AllocationWork(n, m)
        # data[3] (m, n) and data[8] (n, n) are no longer read (the kernels take J^T itself, and M_eq is solved
        # by 3x3 blocks, see _wrench); kept so the indices stay
        data: tuple[Any, ...] = (opts, lo, hi, np.empty((m, n)), np.empty(n), np.empty(m), np.empty(n))
        data = data + (np.empty(n), np.empty((n, n)), np.zeros(m), work.tau, *work.qr(), work.P0, work.P1)
        data = data + work.qp() + (work.warm, work.F)
        step = STRATEGIES.get(m - n, "allocate_spatial_qp")
        return Built({"allocate": f"{__name__}:{step}"}, data, {"strategy": f"{step}, r = {m - n}"})


def rigid_plant_head(geom: np.ndarray, dyn: np.ndarray, box: np.ndarray) -> tuple[Any, ...]:
    """The rigid-cable plant tuple (read by plant_rhs, plant_start, plant_check): geom (m, 6), dyn, the cable
    rows (8, m) of :func:`cdprlab.models.spatial.plant_rhs` (for plant_tensions), its scratch for many cables,
    geom in rows (6, m), the acceleration (6) and the frame's box (6)."""
    m = geom.shape[0]
    rows, scratch = np.empty((8, m)), np.empty((SCRATCH_ROWS, m))
    return (geom, dyn, rows, scratch, pack_geometry_rows(geom), np.empty(6), box)


# ----- the model object -----


@dataclass(frozen=True)
class SpatialModel:
    """Spatial cable robot, 6 degrees of freedom (docs/conventions.md, spatial section)."""

    name: str = "spatial"
    dof: int = NDOF
    pose_size: int = 7
    state_size: int = NSTATE
    positions: int = 3  # rho = |(e_x, e_y, e_z)|
    channels: tuple[str, ...] = ("x", "y", "z", "rx", "ry", "rz")
    # measurement noise per pose entry: the quaternion gets angle_noise per component (renormalised
    # by the kernels that read it)
    pose_kinds: tuple[str, ...] = ("position",) * 3 + ("angle",) * 4

    @property
    def reference_size(self) -> int:
        """X_d (7), X_d' (6), X_d'' (6) in one row."""
        return self.pose_size + 2 * self.dof

    def initial_state(self, X0) -> np.ndarray:
        """The plant state at rest at pose X0 (7,), quaternion normalised."""
        X = np.asarray(X0, float).copy()
        X[3:7] /= np.linalg.norm(X[3:7])
        return np.concatenate([X, np.zeros(self.dof)])

    def plant(self, robot) -> Built:
        """The true plant: rigid platform (Newton-Euler, CoM offset, full inertia) with one drum per cable."""
        geom, dyn = robot.packed()
        m = robot.cables
        a = np.asarray(robot.anchors, float)
        top = a[:, 2].max()
        floor = robot.frame_floor
        box = np.array([a[:, 0].min(), a[:, 0].max(), a[:, 1].min(), a[:, 1].max(), floor, top])
        data = rigid_plant_head(geom, dyn, box)
        steps = {
            "plant_rhs": f"{__name__}:plant_rhs",
            "plant_start": f"{__name__}:plant_start",
            "plant_check": f"{__name__}:plant_check",
            "plant_post": f"{__name__}:renormalize",
            "pose_error": f"{__name__}:pose_error",
            "state_error": f"{__name__}:state_error",
        }
        return Built(steps, data, {"state_size": self.state_size, "cables": m})

    def nominal_pose(self, robot, pose) -> np.ndarray:
        """The pose of a constant model: ``pose`` when it is 7 numbers, else the robot's home pose."""
        p = np.asarray(pose, float)
        return p if p.shape == (7,) else np.asarray(robot.home, float)

    def nominal(self, robot, constant: bool, pose) -> Built:
        """The controller's model of ``robot``: J, M_eq constant at ``pose`` (dJ/dt = 0) or at the measured state."""
        geom, dyn = robot.packed()
        m = robot.cables
        X = self.nominal_pose(robot, pose)
        X = X / np.concatenate([np.ones(3), np.full(4, np.linalg.norm(X[3:7]))])
        Meq, heq, J, Jdot = np.empty((6, 6)), np.empty(6), np.empty((m, 6)), np.zeros((m, 6))
        R, lengths, units, arms = np.empty((3, 3)), np.empty(m), np.empty((m, 3)), np.empty((m, 3))
        Mp, bias = np.empty((6, 6)), np.empty(6)
        if constant:
            cable_geometry(X, geom, R, lengths, units, arms, J)
            rigid_body(R, np.zeros(3), dyn, Mp, bias)
            equivalent_mass(J, Mp, dyn, Meq)
        gravity = gravity_wrench(dyn, X)
        info = np.array([robot.drum_radius, 1.0 if constant else 0.0, float(self.positions)])
        data: tuple[Any, ...] = (Meq, heq, J, Jdot, gravity, info, dyn)
        data = data + (geom, R, lengths, units, arms, Mp, bias, np.empty(m), np.zeros(6), np.empty(3), np.empty(4))
        data = data + (np.empty((m, 2)), np.zeros(m))  # equivalent_model's rates and zero drum torques
        data = data + (pack_geometry_rows(geom), np.empty((NOMINAL_ROWS, m)))  # its geometry in rows, scratch
        step = "nominal_constant" if constant else "nominal_full"
        return Built({"nominal": f"{__name__}:{step}"}, data, {"constant": constant})

    def allocator(self, robot, margin: float, stop: bool) -> SpatialAllocator:
        """The allocator for ``robot``'s bounds, allocating for t_min + margin <= tau <= t_max."""
        lo, hi = robot.tension_bounds()
        return SpatialAllocator(lo + margin, hi, stop)


SPATIAL = SpatialModel()
