import numpy as np
import pytest

from cdprlab import KinematicsError, load_robot
from oracle import cable_vectors, jacobian, rot

ROBOT = load_robot("paper")
RNG = np.random.default_rng(12345)


def random_poses(n):
    return np.column_stack([RNG.uniform(-0.4, 0.4, n), RNG.uniform(-0.4, 0.4, n), RNG.uniform(-0.3, 0.3, n)])


@pytest.mark.parametrize("X", random_poses(20))
def test_jacobian_is_the_derivative_of_the_cable_lengths(X):
    h = 1e-6
    fd = np.empty((4, 3))
    for k in range(3):
        dX = np.zeros(3)
        dX[k] = h
        fd[:, k] = (ROBOT.cable_lengths(X + dX) - ROBOT.cable_lengths(X - dX)) / (2 * h)
    np.testing.assert_allclose(ROBOT.jacobian(X), fd, atol=1e-8)


@pytest.mark.parametrize("X", random_poses(10))
def test_jacobian_rate_is_the_time_derivative_of_J_along_a_motion(X):
    V = RNG.normal(size=3) * np.array([0.5, 0.5, 1.0])
    h = 1e-6
    fd = (ROBOT.jacobian(X + V * h) - ROBOT.jacobian(X - V * h)) / (2 * h)
    np.testing.assert_allclose(ROBOT.jacobian_rate(X, V), fd, atol=1e-7)


@pytest.mark.parametrize("X", random_poses(10))
def test_compiled_kernel_matches_numpy_oracle(X):
    _, L, _, _ = cable_vectors(ROBOT.anchors, ROBOT.attachments, X)
    np.testing.assert_allclose(ROBOT.cable_lengths(X), L, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ROBOT.jacobian(X), jacobian(ROBOT.anchors, ROBOT.attachments, X), rtol=0, atol=1e-12)


@pytest.mark.parametrize("X", random_poses(5))
def test_cable_wrench_is_minus_J_transpose_tau(X):
    """Sum of the cable forces tau_i u_i and their moments (R b_i) x tau_i u_i, computed directly."""
    tau = RNG.uniform(1, 50, 4)
    _, _, u, rb = cable_vectors(ROBOT.anchors, ROBOT.attachments, X)
    force = (tau[:, None] * u).sum(axis=0)
    moment = np.sum(tau * (rb[:, 0] * u[:, 1] - rb[:, 1] * u[:, 0]))
    np.testing.assert_allclose(-ROBOT.jacobian(X).T @ tau, [*force, moment], atol=1e-12)


def test_moment_uses_rotated_attachment_points():
    X = np.array([0.1, -0.05, 0.7])
    _, _, u, _ = cable_vectors(ROBOT.anchors, ROBOT.attachments, X)
    rb = np.asarray(ROBOT.attachments) @ rot(X[2]).T
    np.testing.assert_allclose(ROBOT.jacobian(X)[:, 2], -(rb[:, 0] * u[:, 1] - rb[:, 1] * u[:, 0]), atol=1e-14)


@pytest.mark.parametrize("X", random_poses(8))
def test_forward_kinematics_inverts_the_cable_lengths(X):
    L = ROBOT.cable_lengths(X)
    np.testing.assert_allclose(ROBOT.forward_kinematics(L), X, atol=1e-10)


def test_forward_kinematics_fails_clearly_on_inconsistent_lengths():
    L = ROBOT.cable_lengths(np.zeros(3)) + np.array([0.2, 0.0, 0.0, 0.0])
    with pytest.raises(KinematicsError, match="inconsistent"):
        ROBOT.forward_kinematics(L)
