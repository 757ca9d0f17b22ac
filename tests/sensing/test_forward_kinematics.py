"""Forward kinematics and homing against poses we choose: round trips, first-order error prediction."""

from __future__ import annotations

import numpy as np
import pytest

from cdprlab.errors import KinematicsError
from cdprlab.robot import load_robot
from cdprlab.sensing import estimate_initial_lengths, forward_kinematics

SPATIAL = load_robot("ipanema3").geometry
COGIRO = load_robot("cogiro").geometry
PLANAR = load_robot("paper").geometry
PLANAR8 = load_robot("planar-8").geometry


def quat(axis_angle: np.ndarray) -> np.ndarray:
    a = np.linalg.norm(axis_angle)
    if a == 0.0:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.concatenate([[np.cos(a / 2)], np.sin(a / 2) * axis_angle / a])


def rotation(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


def lengths(geom: np.ndarray, X: np.ndarray) -> np.ndarray:
    """|a_i - p - R b_i| written here from scratch (not the library's kernels)."""
    if geom.shape[1] == 4:
        c, s = np.cos(X[2]), np.sin(X[2])
        R = np.array([[c, -s], [s, c]])
        return np.linalg.norm(geom[:, :2] - X[:2] - geom[:, 2:] @ R.T, axis=1)
    return np.linalg.norm(geom[:, :3] - X[:3] - geom[:, 3:] @ rotation(X[3:]).T, axis=1)


def pose_error(X: np.ndarray, Y: np.ndarray) -> tuple[float, float]:
    """(position error m, rotation error rad) between two poses."""
    if X.shape == (3,):
        return float(np.linalg.norm(X[:2] - Y[:2])), abs(float(X[2] - Y[2]))
    # angle of q_X q_Y^* from its vector part (arccos of the scalar part loses half the digits near 0)
    w1, v1 = X[3], X[4:]
    w2, v2 = Y[3], -Y[4:]
    w = w1 * w2 - v1 @ v2
    v = w1 * v2 + w2 * v1 + np.cross(v1, v2)
    return float(np.linalg.norm(X[:3] - Y[:3])), float(2 * np.arctan2(np.linalg.norm(v), abs(w)))


def random_planar(rng, count, reach=0.5):
    return np.column_stack([rng.uniform(-reach, reach, (count, 2)), rng.uniform(-0.3, 0.3, count)])


def random_spatial(rng, count, angle=0.35, low=(-3, -2.5, 0.4), high=(3, 2.5, 2.0)):
    p = rng.uniform(low, high, (count, 3))
    q = np.array([quat(v) for v in rng.uniform(-1, 1, (count, 3)) * angle / np.sqrt(3)])
    return np.hstack([p, q])


def workspace_poses(robot: str, poses: np.ndarray, count: int) -> np.ndarray:
    """The first ``count`` of ``poses`` inside the robot's static workspace (it holds itself against gravity
    with tensions inside its bounds; cdprlab.workspace, a separate formulation)."""
    from cdprlab.workspace.grid import Analysis, margins

    inside = margins(load_robot(robot), Analysis("static"), poses)["inside"]
    assert inside.sum() >= count, (robot, int(inside.sum()))
    return poses[inside][:count]


@pytest.mark.parametrize(("robot", "geom"), [("paper", PLANAR), ("planar-8", PLANAR8)], ids=["paper", "planar-8"])
def test_planar_round_trip_cold_and_warm(robot, geom):
    rng = np.random.default_rng(1)
    worst = [0.0, 0.0]
    for X in workspace_poses(robot, random_planar(rng, 4000), 3000):
        L = lengths(geom, X)
        cold = forward_kinematics(geom, L)
        warm = forward_kinematics(geom, L, guess=X + rng.normal(0, 0.01, 3))
        assert cold.converged and warm.converged, (cold.status, warm.status)
        for fk in (cold, warm):
            dp, dr = pose_error(fk.pose, X)
            worst = [max(worst[0], dp), max(worst[1], dr)]
    assert worst[0] < 1e-10 and worst[1] < 1e-10, worst


@pytest.mark.parametrize(
    ("robot", "geom", "low", "high"),
    [("ipanema3", SPATIAL, (-3, -2.5, 0.4), (3, 2.5, 2.0)), ("cogiro", COGIRO, (-5, -3.5, 0.5), (5, 3.5, 3.0))],
    ids=["ipanema3", "cogiro"],
)
def test_spatial_round_trip_cold_and_warm(robot, geom, low, high):
    rng = np.random.default_rng(2)
    worst = np.zeros(4)
    for X in workspace_poses(robot, random_spatial(rng, 3500, low=low, high=high), 3000):
        L = lengths(geom, X)
        cold = forward_kinematics(geom, L)
        guess = X.copy()
        guess[:3] += rng.normal(0, 0.01, 3)
        dq = quat(rng.normal(0, 0.01, 3))
        w, x, y, z = dq
        Q = np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])
        guess[3:] = Q @ X[3:]
        warm = forward_kinematics(geom, L, guess=guess)
        assert cold.converged and warm.converged
        worst = np.maximum(worst, [*pose_error(cold.pose, X), *pose_error(warm.pose, X)])
        assert warm.iterations <= 6
    assert np.all(worst < 1e-10), worst


def jacobian(geom: np.ndarray, X: np.ndarray) -> np.ndarray:
    """J with L' = J X' by central differences of ``lengths`` (base-frame rotation increments)."""
    n = 3 if geom.shape[1] == 4 else 6
    J = np.empty((geom.shape[0], n))
    h = 1e-6
    for j in range(n):
        if n == 3 or j < 3:
            d = np.zeros(X.shape)
            d[j] = h
            J[:, j] = (lengths(geom, X + d) - lengths(geom, X - d)) / (2 * h)
        else:
            e = np.zeros(3)
            e[j - 3] = h
            plus, minus = X.copy(), X.copy()
            for sgn, Y in ((1, plus), (-1, minus)):
                w, x, y, z = quat(sgn * e)
                Q = np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])
                Y[3:] = Q @ X[3:]
            J[:, j] = (lengths(geom, plus) - lengths(geom, minus)) / (2 * h)
    return J


@pytest.mark.parametrize("geom", [PLANAR, PLANAR8, SPATIAL, COGIRO], ids=["paper", "planar-8", "ipanema3", "cogiro"])
def test_quantised_lengths_give_the_first_order_pose_error(geom):
    """With lengths rounded to a grid of step q, the FK error is J^+ (l_q - L) to first order."""
    rng = np.random.default_rng(3)
    step = 2 * np.pi * 0.05 / 2**17  # one count of a 17-bit encoder on a 5 cm drum
    if geom.shape[1] == 4:
        poses = random_planar(rng, 300)
    elif geom is COGIRO:
        poses = random_spatial(rng, 300, low=(-5, -3.5, 0.5), high=(5, 3.5, 3.0))
    else:
        poses = random_spatial(rng, 300)
    measured, predicted = [], []
    for X in poses:
        L = lengths(geom, X)
        Lq = step * (np.floor(L / step) + 0.5)
        fk = forward_kinematics(geom, Lq, guess=X)
        assert fk.converged
        J = jacobian(geom, X)
        pred = np.linalg.pinv(J) @ (Lq - L)
        if geom.shape[1] == 4:
            got = fk.pose - X
        else:
            w, x, y, z = X[3:]
            qinv = np.array([w, -x, -y, -z])
            a, b, c, d = fk.pose[3:]
            # base-frame rotation vector of q_fk q^*, small angle: 2 * vector part
            rel = np.array([
                a * qinv[0] - b * qinv[1] - c * qinv[2] - d * qinv[3],
                a * qinv[1] + b * qinv[0] + c * qinv[3] - d * qinv[2],
                a * qinv[2] - b * qinv[3] + c * qinv[0] + d * qinv[1],
                a * qinv[3] + b * qinv[2] - c * qinv[1] + d * qinv[0],
            ])  # fmt: skip
            got = np.concatenate([fk.pose[:3] - X[:3], 2 * np.sign(rel[0]) * rel[1:]])
        measured.append(got)
        predicted.append(pred)
    measured, predicted = np.array(measured), np.array(predicted)
    # per sample, the second-order remainder is many orders below the error itself
    assert np.max(np.abs(measured - predicted)) < 1e-3 * np.max(np.abs(predicted))
    # and the size matches the uniform-quantisation statistics q^2 / 12 through J^+
    rms_pos = np.sqrt(np.mean(np.sum(measured[:, : 2 if geom.shape[1] == 4 else 3] ** 2, axis=1)))
    assert step / 100 < rms_pos < step * 10


def test_inconsistent_lengths_report_a_residual_not_a_pose_at_zero():
    X = np.array([0.1, -0.2, 0.05])
    L = lengths(PLANAR8, X)
    L[0] += 0.01
    fk = forward_kinematics(PLANAR8, L, guess=X)
    assert fk.converged
    assert 1e-4 < fk.residual < 0.01


@pytest.mark.parametrize("geom", [PLANAR, SPATIAL], ids=["paper", "ipanema3"])
def test_homing_recovers_initial_lengths_below_one_count(geom):
    rng = np.random.default_rng(4)
    step = 2 * np.pi * 0.05 / 2**17
    if geom.shape[1] == 4:
        K = 12
        home = np.zeros(3)
        poses = random_planar(rng, K, reach=0.4)
    else:
        # 40 poses spread over the frame: with 12 central ones the joint fit leaves a standard
        # deviation of ~1 count on l0 (computed from the Fisher information), with these ~0.3
        K = 40
        home = np.array([0.0, 0.0, 1.2, 1.0, 0.0, 0.0, 0.0])
        poses = random_spatial(rng, K, angle=0.8, low=(-5, -3.5, 0.0), high=(5, 3.5, 2.5))
    l0 = lengths(geom, home)
    offset = rng.uniform(0, 1, geom.shape[0])  # the unknown fraction of a count at power-on
    counts0 = np.floor(l0 / step + offset)
    rel = np.array([(np.floor(lengths(geom, X) / step + offset) - counts0) * step for X in poses])
    guess_poses = poses.copy()
    guess_poses[:, :2] += rng.normal(0, 0.02, (K, 2))
    est, got_poses, rms = estimate_initial_lengths(geom, rel, guess_poses, l0 + rng.normal(0, 0.02, l0.shape))
    # the power-on fraction of a count is unobservable: l0 is known to half a count plus noise
    assert np.max(np.abs(est - l0)) < step, (np.max(np.abs(est - l0)), step)
    assert rms < step


def test_homing_with_too_few_poses_is_refused():
    with pytest.raises(KinematicsError, match="too few"):
        estimate_initial_lengths(PLANAR, np.zeros((3, 4)), np.zeros((3, 3)), np.ones(4))
