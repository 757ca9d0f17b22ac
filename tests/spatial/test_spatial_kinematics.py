"""Spatial kinematics against finite differences and closed-form rotations (things this code did not write)."""

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from cdprlab.models import spatial as sp
from cdprlab.robot import load_robot

PRESETS = ["ipanema3", "cogiro", "ipanema1", "ipanema2", "caroca"]


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def random_pose(rng, robot, spread=0.15, angle=0.4):
    X = np.array(robot.home, float)
    X[:3] += rng.uniform(-spread, spread, 3)
    rot = Rotation.from_rotvec(rng.normal(size=3) * angle / np.sqrt(3))
    q = rot.as_quat()  # scipy: (x, y, z, w)
    X[3:] = [q[3], q[0], q[1], q[2]]
    return X


def perturbed(X, d):
    """The pose moved by the twist increment d = (dp, dtheta): p + dp, R -> exp([dtheta]x) R (base frame)."""
    R = sp.quaternion_to_matrix(X[3:])
    out = X.copy()
    out[:3] += d[:3]
    out[3:] = sp.matrix_to_quaternion(expm(skew(d[3:])) @ R)
    return out


@pytest.mark.parametrize("name", PRESETS)
def test_jacobian_matches_central_differences_of_lengths(name):
    """Column j of J is dL/d(x_j) for translations and base-frame small rotations exp([d e_j]x) R.

    Central differences with h = 1e-6 have truncation error ~h^2 |L'''| ~ 1e-12 and rounding ~1e-10 m/h:
    tolerance 1e-8 (a wrong sign or frame gives O(0.1))."""
    robot = load_robot(name)
    rng = np.random.default_rng(11)
    h = 1e-6
    for _ in range(20):
        X = random_pose(rng, robot)
        J = robot.jacobian(X)
        for j in range(6):
            d = np.zeros(6)
            d[j] = h
            fd = (robot.cable_lengths(perturbed(X, d)) - robot.cable_lengths(perturbed(X, -d))) / (2 * h)
            np.testing.assert_allclose(J[:, j], fd, atol=1e-8)


@pytest.mark.parametrize("name", PRESETS)
def test_jacobian_rate_matches_differences_of_J_along_the_motion(name):
    """dJ/dt = (J(X(t+h)) - J(X(t-h))) / 2h along p(t) = p + v t, R(t) = exp([omega t]x) R (constant twist)."""
    robot = load_robot(name)
    rng = np.random.default_rng(5)
    h = 1e-6
    for _ in range(20):
        X = random_pose(rng, robot)
        Xdot = rng.normal(size=6) * np.array([0.5, 0.5, 0.5, 1.0, 1.0, 1.0])
        fd = (robot.jacobian(perturbed(X, h * Xdot)) - robot.jacobian(perturbed(X, -h * Xdot))) / (2 * h)
        np.testing.assert_allclose(robot.jacobian_rate(X, Xdot), fd, atol=1e-7)


def test_lengths_and_structure_matrix_from_the_definitions():
    """L_i = |a_i - p - R b_i| and column i of A^T = [u_i; (R b_i) x u_i], written here with scipy's rotation."""
    robot = load_robot("ipanema3")
    rng = np.random.default_rng(2)
    a = np.asarray(robot.anchors)
    b = np.asarray(robot.attachments)
    for _ in range(10):
        X = random_pose(rng, robot)
        R = Rotation.from_quat([X[4], X[5], X[6], X[3]]).as_matrix()
        rb = b @ R.T
        ell = a - X[:3] - rb
        L = np.linalg.norm(ell, axis=1)
        u = ell / L[:, None]
        np.testing.assert_allclose(robot.cable_lengths(X), L, rtol=1e-14)
        AT = np.vstack([u.T, np.cross(rb, u).T])
        np.testing.assert_allclose(robot.structure_matrix(X), AT, atol=1e-14)


def test_quaternion_matrix_round_trip_and_scipy():
    rng = np.random.default_rng(3)
    for _ in range(200):
        rot = Rotation.random(random_state=rng)
        x, y, z, w = rot.as_quat()
        q = np.array([w, x, y, z])
        np.testing.assert_allclose(sp.quaternion_to_matrix(q), rot.as_matrix(), atol=1e-14)
        q2 = sp.matrix_to_quaternion(rot.as_matrix())
        assert abs(abs(q2 @ q) - 1.0) < 1e-13  # same rotation (q or -q)
        # the product is composition: R(a (x) b) = R(a) R(b)
        other = Rotation.random(random_state=rng)
        xo, yo, zo, wo = other.as_quat()
        qo = np.array([wo, xo, yo, zo])
        np.testing.assert_allclose(
            sp.quaternion_to_matrix(sp.quaternion_multiply(q, qo)), rot.as_matrix() @ other.as_matrix(), atol=1e-14
        )


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-8, 1e-5, 0.3, 2.0, np.pi - 1e-6, np.pi - 1e-9, np.pi])
def test_log_map_against_scipy_near_zero_and_pi(angle):
    """rotation_log(R) is the rotation vector (angle in [0, pi]); exp(log R) = R at 0, at pi and in between."""
    rng = np.random.default_rng(int(angle * 1e3) % 1000)
    for _ in range(20):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = Rotation.from_rotvec(angle * axis).as_matrix()
        v = sp.rotation_log(R)
        assert np.linalg.norm(v) <= np.pi + 1e-12
        np.testing.assert_allclose(expm(skew(v)), R, atol=1e-12)
        if angle < np.pi - 1e-3:  # away from pi the vector is unique
            np.testing.assert_allclose(v, angle * axis, atol=1e-12)
        # the quaternion path agrees with scipy's rotation vector
        np.testing.assert_allclose(expm(skew(sp.quaternion_log(sp.quaternion_exp(v)))), R, atol=1e-12)


def test_slerp_is_constant_angular_velocity_between_the_ends():
    rng = np.random.default_rng(4)
    for _ in range(20):
        q0 = sp.matrix_to_quaternion(Rotation.random(random_state=rng).as_matrix())
        q1 = sp.matrix_to_quaternion(Rotation.random(random_state=rng).as_matrix())
        assert abs(abs(sp.slerp(q0, q1, 0.0) @ q0) - 1) < 1e-12
        assert abs(abs(sp.slerp(q0, q1, 1.0) @ q1) - 1) < 1e-12
        R0 = sp.quaternion_to_matrix(q0)
        R1 = sp.quaternion_to_matrix(q1)
        total = sp.rotation_log(R1 @ R0.T)
        for s in (0.25, 0.5, 0.8):
            Rs = sp.quaternion_to_matrix(sp.slerp(q0, q1, s))
            np.testing.assert_allclose(sp.rotation_log(Rs @ R0.T), s * total, atol=1e-10)


def test_rotation_vector_against_mpmath_on_both_sides_of_its_series():
    """The rotation vector of a unit quaternion, 2 atan2(|q_v|, w) q_v / |q_v|, against 50-digit mpmath: the series
    branch (t = |q_v| / w < 0.03) and atan2 above it agree to a few ulps, also right at the switch and at 0."""
    import mpmath

    mpmath.mp.dps = 50
    rng = np.random.default_rng(12)
    t_switch = 0.03
    angles = [0.0, 1e-300, 1e-12, 1e-6, 1e-3, 0.01, 0.05, 2 * np.arctan(t_switch) * (1 - 1e-15)]
    angles += [2 * np.arctan(t_switch) * (1 + 1e-15), 0.1, 1.0, 3.0]
    worst = 0.0
    for angle in angles:
        for _ in range(20):
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            q = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])
            q *= rng.choice([-1.0, 1.0])  # q and -q: the same rotation
            got = sp.quaternion_log(q)
            w, x, y, z = (mpmath.mpf(float(c)) for c in q)
            if w < 0:
                w, x, y, z = -w, -x, -y, -z
            s = mpmath.sqrt(x * x + y * y + z * z)
            k = 2 * mpmath.atan2(s, w) / s if s > 0 else 2 / w
            want = np.array([float(k * x), float(k * y), float(k * z)])
            err = np.max(np.abs(got - want)) / max(np.max(np.abs(want)), 1e-300)
            worst = max(worst, err)
    assert worst < 2e-15, worst
