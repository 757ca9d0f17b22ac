"""Spatial dynamics against conservation laws, Euler's equations, closed-form rotations, an independent
Newton-Euler about the centre of mass, and the planar model of cdprlab.dynamics."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from cdprlab.dynamics import cable_tensions as planar_tensions
from cdprlab.dynamics import plant_derivative as planar_plant_derivative
from cdprlab.models import spatial as sp
from cdprlab.robot import load_robot


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def free_body(inertia, com=(0.0, 0.0, 0.0), mass=30.0):
    """IPAnema 3's cables on a body with no drum inertia, no damping and no gravity: u = 0 gives tau = 0."""
    geom = load_robot("ipanema3").geometry
    dyn = sp.pack_dynamics(mass, inertia, com, (0.0, 0.0, 0.0), 0.05, 0.0, 0.0)
    return geom, dyn


def state(X, Xdot):
    return np.concatenate([X, Xdot])


def random_pose(robot, rng, move=0.2, turn=0.3):
    """The home pose moved by up to ``move`` m per axis and turned by a rotation vector of ``turn`` rad per axis
    (standard deviation)."""
    X = np.array(robot.home)
    X[:3] += rng.uniform(-move, move, 3)
    X[3:] = sp.quaternion_exp(rng.normal(size=3) * turn)
    return X


def random_plant_input(robot, rng, m):
    """(y, u, wext): a random pose (random_pose) and twist, drum torques of -1 to -40 N m, an external wrench."""
    y = state(random_pose(robot, rng), rng.normal(size=6))
    return y, -rng.uniform(1.0, 40.0, m), rng.normal(size=6)


def test_energy_is_conserved_with_free_drums_and_no_damping():
    """u = 0, D = 0, drums with inertia, gravity on, CoM off the origin, full inertia tensor: the energy
    1/2 Xdot^T M_p Xdot + 1/2 I_m |qdot|^2 - m g . p_G drifts < 1e-6 of the peak kinetic energy over 1 s."""
    robot = load_robot("cogiro").replace(motor_damping=0.0)
    geom, dyn = robot.packed()
    rng = np.random.default_rng(1)
    X0 = np.array(robot.home)
    y0 = state(X0, rng.normal(size=6) * np.array([0.3, 0.3, 0.3, 0.4, 0.4, 0.4]))
    t, Y, _ = sp.simulate_open_loop((geom, dyn), y0, np.zeros(robot.cables), dt=1e-3, steps=1000)
    assert len(t) == 1001
    E = np.array([sp.mechanical_energy(geom, dyn, y) for y in Y])
    g = dyn[sp.GRAVITY : sp.GRAVITY + 3]
    com = dyn[sp.COM : sp.COM + 3]
    potential = np.array([-dyn[sp.MASS] * g @ (y[:3] + sp.quaternion_to_matrix(y[3:7]) @ com) for y in Y])
    peak = np.max(E - potential)
    assert peak > 1.0  # a real motion, not a body at rest
    assert np.max(np.abs(E - E[0])) < 1e-6 * peak
    # the motion is not trivial: the platform moved and turned
    assert np.linalg.norm(Y[-1, :3] - Y[0, :3]) > 0.05


def test_quaternion_integration_matches_the_analytic_rotation_at_constant_omega():
    """Isotropic free body: omega stays constant and q(t) = exp(omega t / 2) (x) q0 (base-frame omega)."""
    geom, dyn = free_body(np.eye(3) * 2.0)
    rng = np.random.default_rng(2)
    q0 = sp.quaternion_exp(rng.normal(size=3))
    omega = np.array([0.7, -1.3, 2.1])
    y0 = state(np.concatenate([[0.0, 0.0, 0.0], q0]), np.concatenate([[0.0, 0.0, 0.0], omega]))
    t, Y, T = sp.simulate_open_loop((geom, dyn), y0, np.zeros(8), dt=1e-3, steps=2000)
    assert np.max(np.abs(T)) == 0.0  # no drum inertia and u = 0: slack-free zero tensions
    for k in (500, 1000, 2000):
        exact = sp.quaternion_multiply(sp.quaternion_exp(omega * t[k]), q0)
        err = sp.quaternion_log(sp.quaternion_multiply(Y[k, 3:7], exact * np.array([1, -1, -1, -1])))
        assert np.linalg.norm(err) < 1e-10
        assert abs(np.linalg.norm(Y[k, 3:7]) - 1.0) < 1e-15
        np.testing.assert_allclose(Y[k, 10:13], omega, atol=1e-12)


def test_torque_free_asymmetric_body_follows_eulers_equations():
    """I = diag(1, 2, 3), spin near the intermediate axis: the body-frame rate flips sign (instability),
    the energy and |L| are conserved, and omega_body(t) matches scipy's integration of Euler's equations
    I w' + w x I w = 0 (written here, independently)."""
    inertia = np.diag([1.0, 2.0, 3.0])
    geom, dyn = free_body(inertia)
    w_body0 = np.array([1e-3, 2.0, 1e-3])
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    y0 = state(np.concatenate([[0.0, 0.0, 0.0], q0]), np.concatenate([[0.0, 0.0, 0.0], w_body0]))
    dt, steps = 1e-3, 12000
    t, Y, _ = sp.simulate_open_loop((geom, dyn), y0, np.zeros(8), dt=dt, steps=steps)
    w_body = np.array([sp.quaternion_to_matrix(y[3:7]).T @ y[10:13] for y in Y])
    L_world = np.array([sp.quaternion_to_matrix(y[3:7]) @ inertia @ wb for y, wb in zip(Y, w_body, strict=True)])
    energy = 0.5 * np.einsum("ij,jk,ik->i", w_body, inertia, w_body)
    assert np.min(w_body[:, 1]) < -1.9 and np.max(w_body[:, 1]) > 1.9  # the intermediate axis flips
    assert np.max(np.abs(energy - energy[0])) < 1e-9 * energy[0]
    Lnorm = np.linalg.norm(L_world, axis=1)
    assert np.max(np.abs(Lnorm - Lnorm[0])) < 1e-9 * Lnorm[0]
    assert np.max(np.abs(L_world - L_world[0])) < 1e-9 * Lnorm[0]  # the world vector, not only its norm
    Id = np.diag(inertia)

    def euler(_t, w):
        return (-np.cross(w, Id * w)) / Id

    ref = solve_ivp(euler, (0.0, t[-1]), w_body0, t_eval=t[::1000], rtol=1e-12, atol=1e-14, method="DOP853")
    # the instability amplifies differences ~e^{lambda t}; 1e-6 rad/s over 12 s is far below any sign or frame error
    np.testing.assert_allclose(w_body[::1000], ref.y.T, atol=1e-6)


def test_free_body_with_offset_com_conserves_momentum_about_the_com():
    """CoM off the origin and a full inertia tensor: m v_G and I_G,w omega stay constant (no force, no torque)."""
    IG = np.array([[2.0, 0.3, -0.2], [0.3, 3.0, 0.1], [-0.2, 0.1, 2.5]])
    com = np.array([0.1, -0.2, 0.3])
    geom, dyn = free_body(IG, com, mass=12.0)
    y0 = state(np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]), np.array([0.1, -0.2, 0.05, 0.8, -1.1, 1.7]))
    _, Y, _ = sp.simulate_open_loop((geom, dyn), y0, np.zeros(8), dt=1e-3, steps=2000)
    P, L = [], []
    for y in Y:
        R = sp.quaternion_to_matrix(y[3:7])
        rc = R @ com
        w = y[10:13]
        P.append(12.0 * (y[7:10] + np.cross(w, rc)))
        L.append(R @ IG @ R.T @ w)
    np.testing.assert_allclose(np.array(P) - P[0], 0.0, atol=1e-9)
    np.testing.assert_allclose(np.array(L) - L[0], 0.0, atol=1e-9)


@pytest.mark.parametrize("name", ["cogiro", "ipanema2", "ipanema3"])
def test_platform_acceleration_equals_newton_euler_about_the_com(name):
    """X'' of the public API against Newton-Euler written about the CoM here:
    m a_G = sum f + m g + f_e, I_G,w w' + w x I_G,w w = sum (R b_i - r_c) x f_i + (t_e - r_c x f_e),
    p'' = a_G - w' x r_c - w x (w x r_c)."""
    robot = load_robot(name)
    rng = np.random.default_rng(3)
    IG = np.asarray(robot.inertia)
    c = np.asarray(robot.center_of_mass)
    g = np.asarray(robot.gravity)
    for _ in range(20):
        X = random_pose(robot, rng, 0.1, 0.2)
        Xdot = rng.normal(size=6)
        tau = rng.uniform(0.0, 500.0, robot.cables)
        wext = rng.normal(size=6) * 10
        R = sp.quaternion_to_matrix(X[3:])
        rc = R @ c
        u = robot.unit_vectors(X)
        rb = np.asarray(robot.attachments) @ R.T
        w = Xdot[3:]
        IGw = R @ IG @ R.T
        F = (tau[:, None] * u).sum(axis=0) + robot.mass * g + wext[:3]
        aG = F / robot.mass
        torque_G = np.cross(rb - rc, tau[:, None] * u).sum(axis=0) + wext[3:] - np.cross(rc, wext[:3])
        wdot = np.linalg.solve(IGw, torque_G - np.cross(w, IGw @ w))
        pdd = aG - np.cross(wdot, rc) - np.cross(w, np.cross(w, rc))
        got = robot.platform_acceleration(X, Xdot, tau, wext)
        np.testing.assert_allclose(got, np.concatenate([pdd, wdot]), rtol=1e-11, atol=1e-11)


@pytest.mark.parametrize("name", ["cogiro", "ipanema3"])
def test_plant_tensions_drive_the_platform_to_the_plant_acceleration(name):
    """Eliminating the drums is exact: the platform alone under the plant's tensions of eq. (13) has the
    plant's X'', and the drum equation I_m q'' + D q' - r tau = u holds with q'' from J X'' + Jdot Xdot."""
    robot = load_robot(name).replace(motor_damping=0.02)
    geom, dyn = robot.packed()
    rng = np.random.default_rng(4)
    for _ in range(20):
        X = random_pose(robot, rng, 0.1, 0.2)
        Xdot = rng.normal(size=6) * 0.5
        u = -rng.uniform(1.0, 30.0, robot.cables)
        wext = rng.normal(size=6)
        dy, tau = sp.plant_derivative(geom, dyn, state(X, Xdot), u, wext)
        np.testing.assert_allclose(robot.platform_acceleration(X, Xdot, tau, wext), dy[7:13], rtol=1e-9, atol=1e-10)
        J = robot.jacobian(X)
        Jd = robot.jacobian_rate(X, Xdot)
        r = robot.drum_radius
        qd = J @ Xdot / r
        qdd = (J @ dy[7:13] + Jd @ Xdot) / r
        np.testing.assert_allclose(
            robot.actuator_inertia * qdd + robot.actuator_damping * qd - r * tau, u, rtol=1e-10, atol=1e-9
        )


def test_planar_robot_embedded_in_the_spatial_model_gives_the_planar_dynamics():
    """The paper's robot with z = 0 for every point, gravity in the plane and Coulomb drive friction: z and the
    two tilts stay unforced (their accelerations are 0) and x'', y'', phi'' and the tensions equal
    cdprlab.dynamics (the planar eqs. 13-20) for random states."""
    planar = load_robot("paper", {"motor_coulomb": 0.002, "platform_viscous": [0.0, 0.0, 0.0]})
    pgeom, pdyn = planar.packed()
    anchors = np.column_stack([np.asarray(planar.anchors), np.zeros(4)])
    attach = np.column_stack([np.asarray(planar.attachments), np.zeros(4)])
    geom = sp.pack_geometry(anchors, attach)
    dyn = sp.pack_dynamics(
        planar.mass, np.diag([0.05, 0.07, planar.inertia]), (0.0, 0.0, 0.0), (*planar.gravity, 0.0),
        planar.drum_radius, planar.actuator_inertia, planar.actuator_damping, planar.actuator_coulomb,
        planar.coulomb_velocity,
    )  # fmt: skip
    rng = np.random.default_rng(5)
    m = 4
    scratch = [np.empty(m), np.empty((m, 2)), np.empty((m, 2)), np.empty((m, 3)), np.empty((m, 3))]
    small = [np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(m), np.empty(3)]
    for _ in range(50):
        Xp = np.array([rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)])
        Vp = rng.normal(size=3) * 0.4
        u = -rng.uniform(0.1, 3.0, m)
        wp = rng.normal(size=3)
        yp = np.concatenate([Xp, Vp])
        dyp = np.empty(6)
        lengths, units, arms, J, Jd = scratch
        Meq, heq, h, qb, rhs = small
        planar_plant_derivative(yp, u, wp, pgeom, pdyn, dyp, lengths, units, arms, J, Jd, Meq, heq, h, qb, rhs)
        tau_p = np.empty(m)
        planar_tensions(Vp, dyp[3:6], u, J, Jd, pdyn, tau_p)
        X = np.array([Xp[0], Xp[1], 0.0, np.cos(Xp[2] / 2), 0.0, 0.0, np.sin(Xp[2] / 2)])
        Xdot = np.array([Vp[0], Vp[1], 0.0, 0.0, 0.0, Vp[2]])
        wext = np.array([wp[0], wp[1], 0.0, 0.0, 0.0, wp[2]])
        dy, tau = sp.plant_derivative(geom, dyn, state(X, Xdot), u, wext)
        acc = dy[7:13]
        np.testing.assert_allclose(acc[[0, 1, 5]], dyp[3:6], rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(acc[[2, 3, 4]], 0.0, atol=1e-12)
        np.testing.assert_allclose(tau, tau_p, rtol=1e-11, atol=1e-10)


def test_rk4_converges_with_order_four():
    """Error against a fine-step reference on a smooth free-drum motion halves ~16x per halving of dt."""
    robot = load_robot("ipanema3")
    geom, dyn = robot.packed()
    y0 = state(np.array(robot.home), np.array([0.2, -0.1, 0.15, 0.5, -0.4, 0.6]))
    u = -robot.drum_radius * robot.distribute_tensions(robot.home, -robot.gravity_wrench())
    T = 0.5
    ref = sp.simulate_open_loop(robot, y0, u, dt=T / 4096, steps=4096)[1][-1]  # the robot, not its arrays
    errs = []
    for n in (32, 64, 128):
        errs.append(np.max(np.abs(sp.simulate_open_loop((geom, dyn), y0, u, dt=T / n, steps=n)[1][-1] - ref)))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 3.7) and np.all(orders < 4.4), (errs, orders)


def test_scipy_rotation_agrees_with_the_quaternion_rate_convention():
    """q' = 1/2 (0, omega) (x) q means R' = [omega]x R with omega in the base frame."""
    rng = np.random.default_rng(6)
    q = Rotation.random(random_state=rng).as_quat()
    q = np.array([q[3], q[0], q[1], q[2]])
    w = rng.normal(size=3)
    geom, dyn = free_body(np.eye(3))
    dy, _ = sp.plant_derivative(geom, dyn, state(np.concatenate([[0, 0, 0], q]), np.concatenate([[0, 0, 0], w])),
                                np.zeros(8))  # fmt: skip
    h = 1e-7
    Rdot = (sp.quaternion_to_matrix(q + h * dy[3:7]) - sp.quaternion_to_matrix(q - h * dy[3:7])) / (2 * h)
    np.testing.assert_allclose(Rdot, skew(w) @ sp.quaternion_to_matrix(q), atol=1e-7)


@pytest.mark.parametrize("name", ["cogiro", "ipanema3", "ipanema2", "caroca"])
def test_fused_plant_rhs_equals_the_modular_kernels(name):
    """plant_rhs (the loop's, fused, block solve) = plant_derivative_kernel (modular, Cholesky) to 1e-12 relative:
    different arithmetic for the same equations, so equal only up to rounding of a well-conditioned 6x6 solve."""
    robot = load_robot(name).replace(motor_damping=0.01, motor_coulomb=0.05)
    geom, dyn = robot.packed()
    m = robot.cables
    rng = np.random.default_rng(8)
    work = sp.SpatialWork(m)
    geomT = sp.pack_geometry_rows(geom)
    rows = np.empty((8, m))
    # the stack scratch (m <= STACK_CABLES) and the caller's scratch (more cables) must give the same bits
    scratch = np.empty((sp.SCRATCH_ROWS, m))
    for _ in range(50):
        X = random_pose(robot, rng)
        X[3:] *= rng.uniform(0.9, 1.1)  # not exactly unit (RK4 stages)
        y = state(X, rng.normal(size=6))
        u = -rng.uniform(1.0, 40.0, m)
        wext = rng.normal(size=6) * 5
        a = np.empty(13)
        b = np.empty(13)
        assert sp.plant_rhs(y, u, wext, geomT, dyn, a, rows, scratch) > 0
        assert sp.plant_derivative_kernel(y, u, wext, geom, dyn, b, *work.arrays()) > 0
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())
        J = -rows[:6].T
        np.testing.assert_allclose(J, work.J, rtol=0, atol=1e-15)
        # the fused kernel's closed-form L' and dJ/dt Xdot against the modular J Xdot and dJ/dt rows times Xdot
        np.testing.assert_allclose(rows[6], work.J @ y[7:13], rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(rows[7], work.Jdot @ y[7:13], rtol=1e-12, atol=1e-12)
        # eq. (13) from the rows = eq. (13) from the modular J and dJ/dt (cable_tensions)
        t_rows, t_mod = np.empty(m), np.empty(m)
        sp.cable_tensions_rows(np.ascontiguousarray(a[7:13]), u, rows, dyn, t_rows)
        sp.cable_tensions(y[7:13], np.ascontiguousarray(a[7:13]), u, work.J, work.Jdot, dyn, t_mod)
        np.testing.assert_allclose(t_rows, t_mod, rtol=1e-12, atol=1e-9)


def test_plant_rhs_with_the_callers_scratch_gives_the_same_bits_as_with_the_stack_scratch():
    """More than STACK_CABLES cables take the caller's (heap) scratch: same arithmetic, so the same bits as the stack
    path (called here directly on an 8-cable robot), with and without Coulomb friction."""
    for coulomb in (0.0, 0.05):
        robot = load_robot("ipanema3").replace(motor_damping=0.01, motor_coulomb=coulomb)
        geom, dyn = robot.packed()
        m = robot.cables
        geomT = sp.pack_geometry_rows(geom)
        rng = np.random.default_rng(11)
        for _ in range(20):
            y, u, wext = random_plant_input(robot, rng, m)
            a, b, ra, rb = np.empty(13), np.empty(13), np.empty((8, m)), np.empty((8, m))
            da = sp.plant_rhs(y, u, wext, geomT, dyn, a, ra, np.full((sp.SCRATCH_ROWS, m), np.nan))
            db = sp._plant_rhs_copy(y, u, wext, geomT, dyn, b, rb, np.full((sp.SCRATCH_ROWS, m), np.nan))
            assert da == db
            np.testing.assert_array_equal(a, b)
            np.testing.assert_array_equal(ra, rb)


@pytest.mark.parametrize("cables", [8, 70])
def test_plant_rhs_tensions_gives_the_bits_of_plant_rhs_then_cable_tensions_rows(cables):
    """The loop's plant step (plant_rhs_tensions: no copy of the cable rows, the tensions from the same pass) = the
    kernel API (plant_rhs fills the rows, cable_tensions_rows reads them), bit for bit, on the stack scratch
    (ipanema3's 8 cables) and on the caller's (70 cables, more than STACK_CABLES); without the tensions it leaves
    its tension argument alone."""
    robot = load_robot("ipanema3").replace(motor_damping=0.01, motor_coulomb=0.05)
    geom, dyn = robot.packed()
    rng = np.random.default_rng(21)
    if cables > geom.shape[0]:  # anchors around the frame, platform points on a 0.3 m sphere
        a = rng.normal(size=(cables, 3))
        b = rng.normal(size=(cables, 3))
        geom = np.hstack([5.0 * a / np.linalg.norm(a, axis=1)[:, None], 0.3 * b / np.linalg.norm(b, axis=1)[:, None]])
    assert (cables > sp.STACK_CABLES) == (cables == 70)
    geomT = sp.pack_geometry_rows(geom)
    m = geom.shape[0]
    for _ in range(20):
        y, u, wext = random_plant_input(robot, rng, m)
        a, b, rows = np.empty(13), np.empty(13), np.empty((8, m))
        t_api, t_loop = np.empty(m), np.full(m, np.nan)
        da = sp.plant_rhs(y, u, wext, geomT, dyn, a, rows, np.full((sp.SCRATCH_ROWS, m), np.nan))
        sp.cable_tensions_rows(np.ascontiguousarray(a[7:13]), u, rows, dyn, t_api)
        untouched = np.full(m, 7.0)
        db = sp.plant_rhs_tensions(y, u, wext, geomT, dyn, b, untouched, np.full((sp.SCRATCH_ROWS, m), np.nan), False)
        assert da == db
        np.testing.assert_array_equal(a, b)
        assert np.all(untouched == 7.0)
        dc = sp.plant_rhs_tensions(y, u, wext, geomT, dyn, b, t_loop, np.full((sp.SCRATCH_ROWS, m), np.nan), True)
        assert dc == da
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(t_api, t_loop)


@pytest.mark.parametrize("name", ["cogiro", "ipanema3"])
def test_fused_nominal_equals_the_modular_kernels(name):
    """equivalent_model (the nominal model's one pass) = cable_geometry, jacobian_rate_kernel, rigid_body,
    equivalent_mass and equivalent_bias (modular) to rounding: J, dJ/dt, M_eq, h_eq and the rates (L', dJ/dt Xdot)."""
    robot = load_robot(name).replace(motor_damping=0.01, motor_coulomb=0.05)
    geom, dyn = robot.packed()
    m = robot.cables
    rng = np.random.default_rng(9)
    work = sp.SpatialWork(m)
    J, Jd, rates = np.empty((m, 6)), np.empty((m, 6)), np.empty((m, 2))
    Meq, heq = np.empty((6, 6)), np.empty(6)
    geomT, scratch = sp.pack_geometry_rows(geom), np.empty((sp.NOMINAL_ROWS, m))
    for _ in range(50):
        X = random_pose(robot, rng)
        Xd = rng.normal(size=6)
        sp.equivalent_model(X, Xd, geomT, dyn, np.zeros(m), np.zeros(6), J, rates, Jd, Meq, heq, scratch)
        sp.cable_geometry(X, geom, work.R, work.lengths, work.units, work.arms, work.J)
        sp.jacobian_rate_kernel(Xd, work.lengths, work.units, work.arms, work.Jdot)
        sp.rigid_body(work.R, np.ascontiguousarray(Xd[3:]), dyn, work.Mp, work.bias)
        sp.equivalent_mass(work.J, work.Mp, dyn, work.Meq)
        sp.equivalent_bias(Xd, work.J, work.Jdot, work.bias, np.zeros(6), dyn, work.heq, work.qbias)
        np.testing.assert_allclose(J, work.J, rtol=0, atol=1e-15)
        np.testing.assert_allclose(Jd, work.Jdot, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(Meq, work.Meq, rtol=1e-13, atol=1e-13 * np.abs(work.Meq).max())
        np.testing.assert_allclose(heq, work.heq, rtol=1e-12, atol=1e-12 * np.abs(work.heq).max())
        np.testing.assert_allclose(rates[:, 0], work.J @ Xd, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(rates[:, 1], work.Jdot @ Xd, rtol=1e-12, atol=1e-12)


def _scalar_cable_sums(W: np.ndarray, u: np.ndarray, m: int) -> list[float]:
    """The 27 cable sums of the plant (s_ab = sum g_a g_b for a <= b, f_a = -sum g_a (u_i - W[8, i])), each added
    one term at a time in cable order, in plain Python floats."""
    s = [0.0] * 27
    for i in range(m):
        g = [float(W[a, i]) for a in range(6)]
        t = float(u[i]) - float(W[8, i])
        k = 0
        for a in range(6):
            for b in range(a, 6):
                s[k] += g[a] * g[b]
                k += 1
        for a in range(6):
            s[21 + a] -= g[a] * t
    return s


@pytest.mark.parametrize("m", [0, 1, 3, 6, 8, 12, 70])
def test_vector_cable_sums_are_the_scalar_sums_bit_for_bit(m):
    """The plant's 27 cable sums in LLVM vectors across the sums (sp._cable_sums) against the scalar sums in cable
    order, on random rows (a wide stack-like W and an exactly sized one) and a strided u: the same bits."""
    from numba import njit

    @njit
    def vector_sums(W, u, m):
        return sp._cable_sums(W, u, m)

    rng = np.random.default_rng(m)
    for cols in (max(m, 1), 64 + m):
        W = rng.normal(size=(sp.SCRATCH_ROWS, cols)) * rng.choice([1e-3, 1.0, 1e3], size=(sp.SCRATCH_ROWS, cols))
        u = rng.normal(size=2 * cols)[::2]  # a non-contiguous view
        got = np.array(vector_sums(W, u, m))
        want = np.array(_scalar_cable_sums(W, u, m))
        assert np.array_equal(got, want), (cols, np.flatnonzero(got != want))
        assert not any(np.signbit(got) != np.signbit(want))
