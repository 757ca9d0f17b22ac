"""A plain NumPy reference of the closed loop, independent of the compiled kernels.

It implements, from the paper's equations and the timing contract of cdprlab.simulation,
the same closed loop as ``cdprlab.simulation.closed_loop``, but shares no compiled code
with it (only the Experiment's input values are read):

* kinematics (eqs. 6-11) in vector form: l_i = a_i - p - R b_i, u_i = l_i / |l_i|,
  J_i = -[u_i^T, (R b_i x u_i)_z], dJ/dt from du_i/dt = (I - u_i u_i^T) dl_i/dt / L_i;
* the true plant as the *coupled* linear system of the platform (1)-(2) and the drives (12):

      M Xdd + J^T tau = -h,      I_m r^-1 J Xdd - r tau = u - I_m r^-1 Jdot Xdot - D r^-1 J Xdot - F_c sgn(qdot)

  solved for (Xdd, tau) together by ``numpy.linalg.solve`` (7 x 7), instead of the equivalent
  model (14)-(16) the library uses: same physics, different algebra;
* the controller's nominal model (15)-(16) with a constant J at the nominal pose (dJ/dt = 0)
  or the full J(X);
* the FO-SMC of eqs. (28)-(35) with Caputo derivatives as a plain full-memory L1 sum
  ``dt^-a / Gamma(2-a) sum_k b_k (x_(n-k) - x_(n-k-1))``, ``b_k = (k+1)^(1-a) - k^(1-a)``
  (order 1: backward difference; order 0: the identity);
* the positive-tension allocation (21)-(24) with ``numpy.linalg.pinv`` and an SVD null vector,
  the internal-force interval found by vectorised bounds, the min-tension point in it;
* RK4 with ``plant_substeps`` steps per control period, zero-order hold of the applied u,
  the disturbance evaluated at the RK4 stage times.

* for more than 4 cables, the least-norm tensions by a semismooth Newton method on the dual
  (the library uses Goldfarb and Idnani's active-set QP on null-space coordinates).

Only what the reference tests use is implemented (point, circle and lemniscate paths;
sinusoid and step disturbances; fosmc with sign or sat switching, hold, computed-torque and
pid controllers; min-tension allocation; no measurement noise); anything else raises
NotImplementedError rather than guess.
"""

from __future__ import annotations

import math

import numpy as np


def _rot(phi: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


def kinematics(robot, X, Xdot):
    """(J, Jdot) of the robot at pose X moving with Xdot."""
    A = np.asarray(robot.anchors, float)
    B = np.asarray(robot.attachments, float)
    RB = B @ _rot(X[2]).T  # rows R b_i
    ell = A - X[:2] - RB
    L = np.linalg.norm(ell, axis=1)
    U = ell / L[:, None]
    J = -np.column_stack([U, RB[:, 0] * U[:, 1] - RB[:, 1] * U[:, 0]])
    dRB = Xdot[2] * np.column_stack([-RB[:, 1], RB[:, 0]])  # omega E R b
    dell = -(Xdot[:2] + dRB)
    dU = (dell - U * np.sum(U * dell, axis=1)[:, None]) / L[:, None]
    dcross = dRB[:, 0] * U[:, 1] - dRB[:, 1] * U[:, 0] + RB[:, 0] * dU[:, 1] - RB[:, 1] * dU[:, 0]
    Jdot = -np.column_stack([dU, dcross])
    return J, Jdot


def _sgn(robot, v):
    return np.tanh(np.asarray(v) / robot.coulomb_velocity)


def platform_bias(robot, Xdot, wext):
    """h of eq. (2) with C = 0, G = -m g, friction N, T_d = -wext."""
    G = -np.array([robot.mass * robot.gravity[0], robot.mass * robot.gravity[1], 0.0])
    N = np.asarray(robot.platform_viscous) * Xdot + np.asarray(robot.platform_coulomb) * _sgn(robot, Xdot)
    return G + N - wext


def plant(robot, X, Xdot, u, wext):
    """(Xdd, tau): the coupled platform and drive equations solved together."""
    J, Jd = kinematics(robot, X, Xdot)
    m = J.shape[0]
    r, Im, D, Fc = robot.drum_radius, robot.actuator_inertia, robot.actuator_damping, robot.actuator_coulomb
    qdot = J @ Xdot / r
    A = np.zeros((3 + m, 3 + m))
    A[:3, :3] = np.diag([robot.mass, robot.mass, robot.inertia])
    A[:3, 3:] = J.T
    A[3:, :3] = Im / r * J
    A[3:, 3:] = -r * np.eye(m)
    b = np.concatenate(
        [-platform_bias(robot, Xdot, wext), u - Im / r * (Jd @ Xdot) - D * qdot - Fc * _sgn(robot, qdot)]
    )
    sol = np.linalg.solve(A, b)
    return sol[:3], sol[3:]


def nominal_model(robot, J, Jd, Xdot):
    """M_eq and h_eq of eqs. (15)-(16) (no disturbance in the controller's model)."""
    r, Im, D, Fc = robot.drum_radius, robot.actuator_inertia, robot.actuator_damping, robot.actuator_coulomb
    Meq = r * np.diag([robot.mass, robot.mass, robot.inertia]) + Im / r * J.T @ J
    qdot = J @ Xdot / r
    heq = r * platform_bias(robot, Xdot, np.zeros(3)) + J.T @ (Im / r * (Jd @ Xdot) + D * qdot + Fc * _sgn(robot, qdot))
    return Meq, heq


# ----------------------------------------------------------------------------- signals


def _phase(traj, t):
    """theta, theta', theta'' of the smooth start: omega(t) = omega (10 s^3 - 15 s^4 + 6 s^5), s = t / T."""
    omega = 2.0 * math.pi / traj.period * (-1.0 if getattr(traj, "clockwise", False) else 1.0)
    T = traj.ramp
    if T > 0 and t < T:
        s = t / T
        return (
            omega * T * (2.5 * s**4 - 3.0 * s**5 + s**6),
            omega * (10 * s**3 - 15 * s**4 + 6 * s**5),
            omega * (30 * s**2 - 60 * s**3 + 30 * s**4) / T,
        )
    return omega * (0.5 * T + t - T), omega, 0.0


def reference(traj, t):
    """X_d, X_d', X_d'' (each shape (3,)) of a point, a circle or a lemniscate of Gerono."""
    if traj.type == "point":
        return np.asarray(traj.pose, float), np.zeros(3), np.zeros(3)
    th, dth, ddth = _phase(traj, t)
    if traj.type == "lemniscate":  # p(theta) = c + a [sin theta, sin(2 theta) / 2]
        a = traj.amplitude
        p = np.array([a * math.sin(th), 0.5 * a * math.sin(2 * th)])
        dp = np.array([a * math.cos(th), a * math.cos(2 * th)])  # dp / dtheta
        ddp = np.array([-a * math.sin(th), -2 * a * math.sin(2 * th)])
        pos = np.append(np.asarray(traj.center) + p, traj.phi)
        return pos, np.append(dp * dth, 0.0), np.append(ddp * dth**2 + dp * ddth, 0.0)
    if traj.type != "circle":
        raise NotImplementedError(traj.type)
    ang = traj.start_angle + th
    R = traj.radius
    c, s_ = math.cos(ang), math.sin(ang)
    pos = np.array([traj.center[0] + R * c, traj.center[1] + R * s_, traj.phi])
    vel = np.array([-R * s_ * dth, R * c * dth, 0.0])
    acc = np.array([-R * s_ * ddth - R * c * dth**2, R * c * ddth - R * s_ * dth**2, 0.0])
    return pos, vel, acc


def disturbance(dist, t):
    parts = () if dist.type == "none" else tuple(dist.type.split("+"))
    w = np.zeros(3)
    for part in parts:
        if part == "sinusoid":
            w += np.asarray(dist.amplitude) * np.sin(
                2 * np.pi * np.asarray(dist.frequency) * t + np.asarray(dist.phase)
            )
        elif part == "step":
            if t >= dist.step_time:
                w += np.asarray(dist.step_value)
        else:
            raise NotImplementedError(part)
    return w


class L1Caputo:
    """Full-memory L1 Caputo derivative of order a of a vector signal (plain NumPy)."""

    def __init__(self, a: float, dt: float) -> None:
        self.a, self.dt = a, dt
        self.hist: list[np.ndarray] = []

    def __call__(self, x) -> np.ndarray:
        self.hist.append(np.array(x, float))
        n = len(self.hist) - 1
        if self.a == 0.0:
            return self.hist[-1].copy()
        if n == 0:
            return np.zeros_like(self.hist[0])
        diffs = np.diff(np.array(self.hist), axis=0)[::-1]  # x_n - x_(n-1), x_(n-1) - x_(n-2), ...
        k = np.arange(n, dtype=float)
        b = (k + 1.0) ** (1.0 - self.a) - k ** (1.0 - self.a)
        b[0] = 1.0  # for every order; numpy's 0.0 ** 0.0 = 1 would make it 0 at a = 1
        return self.dt ** (-self.a) / math.gamma(2.0 - self.a) * (b @ diffs)


# ----------------------------------------------------------------------------- allocation


def null_vector(J):
    n = np.linalg.svd(J.T)[2][-1]
    return n if n.sum() >= 0 else -n


def min_tension_lambda(tau_p, d, lo, hi):
    """The lambda of smallest ||tau_p + lambda d|| with lo <= tau_p + lambda d <= hi."""
    with np.errstate(divide="ignore"):
        a = (lo - tau_p) / d
        b = (hi - tau_p) / d
    lower = np.where(d > 0, a, b).max()
    upper = np.where(d > 0, b, a).min()
    if lower > upper:
        raise NotImplementedError("infeasible allocation (the oracle implements only feasible steps)")
    return float(np.clip(-(tau_p @ d) / (d @ d), lower, upper))


def min_norm_tensions(A, c, lo, hi):
    """The tensions of least norm with A tau = c and lo <= tau <= hi (A = J^T, 3 x m).

    Solved in the dual: tau(mu) = clip(A^T mu, lo, hi) and A tau(mu) = c, by a semismooth
    Newton ascent on the concave dual function (Armijo backtracking), which ends at the exact
    optimum once the bounds that are active stop changing. Raises on an infeasible step.
    """
    scale = max(1.0, abs(lo), abs(hi), float(np.abs(c).max()))

    def dual(mu):
        z = A.T @ mu
        tau = np.clip(z, lo, hi)
        return float(np.sum(0.5 * tau**2 - z * tau) + mu @ c), tau, z

    mu = np.linalg.solve(A @ A.T, c)  # the unconstrained least-norm point is A^T mu
    g, tau, z = dual(mu)
    for _ in range(200):
        grad = c - A @ tau
        free = (z > lo) & (z < hi)
        H = A[:, free] @ A[:, free].T + 1e-12 * (A @ A.T)
        step = np.linalg.solve(H, grad)
        g_new, tau_new, z_new = dual(mu + step)
        if np.array_equal(free, (z_new > lo) & (z_new < hi)):  # the linear piece is solved exactly
            if np.abs(c - A @ tau_new).max() <= 1e-10 * scale:
                return tau_new
        t = 1.0
        while g_new < g + 1e-4 * t * (grad @ step) and t > 1e-12:
            t *= 0.5
            g_new, tau_new, z_new = dual(mu + t * step)
        mu, g, tau, z = mu + t * step, g_new, tau_new, z_new
    raise NotImplementedError("infeasible allocation (the oracle implements only feasible steps)")


def hold_torques(robot, X, margin):
    """u = -r tau for the least-norm tensions in [t_min + margin, t_max] that hold X at rest."""
    J, _ = kinematics(robot, X, np.zeros(3))
    gravity = np.array([robot.mass * robot.gravity[0], robot.mass * robot.gravity[1], 0.0])
    tau_p = np.linalg.pinv(J.T) @ gravity  # J^T tau = m g at rest (eq. 1)
    n = null_vector(J)
    lam = min_tension_lambda(tau_p, n, robot.tension_min + margin, robot.tension_max)
    return -robot.drum_radius * (tau_p + lam * n)


def _gain(value) -> np.ndarray:
    g = np.asarray(value, float)
    return np.eye(3) * g if g.ndim == 0 else (np.diag(g) if g.ndim == 1 else g)


# ----------------------------------------------------------------------------- the loop


def run(exp) -> dict[str, np.ndarray]:
    """Simulate ``exp`` and return the time series t, X, Xdot, Xd, u, tension, s, lam."""
    sim, ctrl = exp.simulation, exp.controller
    if sim.position_noise or sim.angle_noise or sim.velocity_noise or sim.position_quantization:
        raise NotImplementedError("measurement noise")
    nominal, true = exp.robot, exp.true_robot
    dt = 1.0 / sim.control_rate
    n = int(round(sim.duration * sim.control_rate))
    sub = int(round(sim.plant_rate / sim.control_rate)) if sim.plant_rate > 0 else sim.plant_substeps
    h = dt / sub
    X = reference(exp.trajectory, 0.0)[0] + np.asarray(sim.initial_offset, float)
    Xdot = np.zeros(3)
    m = len(nominal.anchors)
    r = nominal.drum_radius
    lo, hi = nominal.tension_min + exp.allocation.margin, nominal.tension_max
    umax = true.drum_torque_limit
    if exp.allocation.method != "min-tension":
        raise NotImplementedError(exp.allocation.method)
    kind = ctrl.type
    constant_J = getattr(ctrl, "jacobian", "constant") == "constant"
    J0, _ = kinematics(nominal, np.asarray(getattr(ctrl, "nominal_pose", (0.0, 0.0, 0.0)), float), np.zeros(3))
    if kind == "fosmc":
        if ctrl.switching == "sign":
            switch = np.sign
        elif ctrl.switching == "sat":
            width = ctrl.boundary_layer
            switch = lambda x: np.clip(np.asarray(x) / width, -1.0, 1.0)  # noqa: E731
        else:
            raise NotImplementedError(ctrl.switching)
        Lam, K = _gain(ctrl.Lambda), _gain(ctrl.K)
        d_alpha, d_rest = L1Caputo(ctrl.alpha, dt), L1Caputo(1.0 - ctrl.alpha, dt)
    elif kind == "computed-torque":
        Kp, Kd = _gain(ctrl.Kp), _gain(ctrl.Kd)
    elif kind == "pid":
        Kp, Ki, Kd = _gain(ctrl.Kp), _gain(ctrl.Ki), _gain(ctrl.Kd)
        integral = np.zeros(3)
    elif kind == "hold":
        u_hold = hold_torques(nominal, X, ctrl.margin)
    else:
        raise NotImplementedError(kind)
    out = {key: [] for key in ("t", "X", "Xdot", "Xd", "u", "tension", "s", "lam")}
    u_prev = np.zeros(m)
    lam = 0.0
    for k in range(n + 1):
        t = k * dt
        Xd, Xd_dot, Xd_dd = reference(exp.trajectory, t)
        e, edot = Xd - X, Xd_dot - Xdot
        if constant_J:
            Jn, Jdn = J0, np.zeros_like(J0)
        else:
            Jn, Jdn = kinematics(nominal, X, Xdot)
        Meq, heq = nominal_model(nominal, Jn, Jdn, Xdot)
        s = np.zeros(3)
        if kind == "fosmc":  # eqs. (29), (35)
            s = d_alpha(e) + Lam @ e
            v = Meq @ (Xd_dd + d_rest(Lam @ edot) + K @ switch(s)) + heq
        elif kind == "computed-torque":
            v = Meq @ (Xd_dd + Kp @ e + Kd @ edot) + heq
        elif kind == "pid":
            integral = integral + e * dt
            F = Kp @ e + Ki @ integral + Kd @ edot
            if ctrl.gravity:
                F = F - np.array([nominal.mass * nominal.gravity[0], nominal.mass * nominal.gravity[1], 0.0])
            v = r * F
        if kind == "hold":
            u = u_hold.copy()
        else:  # allocation, eqs. (21)-(24), with the tensions (13) the nominal model predicts
            u_p = np.linalg.pinv(Jn.T) @ v
            nvec = null_vector(Jn)
            xdd_hat = np.linalg.solve(Meq, v - heq)
            qdot = Jn @ Xdot / r
            tau_p = (
                nominal.actuator_inertia * (Jn @ xdd_hat + Jdn @ Xdot) / r
                + nominal.actuator_damping * qdot
                + nominal.actuator_coulomb * _sgn(nominal, qdot)
                - u_p
            ) / r
            if m == 4:
                lam = min_tension_lambda(tau_p, -nvec / r, lo, hi)
                u = u_p + lam * nvec
            else:  # tau = tau_p - N z / r over the null space: J^T tau = J^T tau_p
                tau = min_norm_tensions(Jn.T, Jn.T @ tau_p, lo, hi)
                u = u_p - r * (tau - tau_p)
                lam = float(np.linalg.norm(u - u_p))  # the loop records ||N z||
        if sim.computation_delay:  # the previous sample's u; u_0 during the first period
            u_apply, u_prev = (u_prev if k > 0 else u), u
        else:
            u_apply = u
        if sim.torque_saturation:
            u_apply = np.clip(u_apply, -umax, umax)
        _, tau = plant(true, X, Xdot, u_apply, disturbance(exp.disturbance, t))
        for key, value in zip(out, (t, X, Xdot, Xd, u_apply, tau, s, lam), strict=True):
            out[key].append(np.array(value, float))
        if k == n:
            break
        for j in range(sub):  # RK4 on [t_k, t_k+1) with the held u_apply
            ts = t + j * h

            def f(ti, Xi, Vi, u_held=u_apply):
                return Vi, plant(true, Xi, Vi, u_held, disturbance(exp.disturbance, ti))[0]

            k1x, k1v = f(ts, X, Xdot)
            k2x, k2v = f(ts + 0.5 * h, X + 0.5 * h * k1x, Xdot + 0.5 * h * k1v)
            k3x, k3v = f(ts + 0.5 * h, X + 0.5 * h * k2x, Xdot + 0.5 * h * k2v)
            k4x, k4v = f(ts + h, X + h * k3x, Xdot + h * k3v)
            X = X + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x)
            Xdot = Xdot + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return {key: np.array(value) for key, value in out.items()}
