"""Swivel pulleys on the robot: the [pulleys] table and the kinematics, against finite differences of the
total length (free + wrapped), the point-anchor model (radius -> 0) and the gradient of the cable potential."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cdprlab import config
from cdprlab.errors import ConfigError
from cdprlab.models.spatial import quat_exp, quat_multiply
from cdprlab.robot import Pulleys, load_robot, spatial_robot_from_mapping

RNG = np.random.default_rng(11)


def _robot(random_axes: bool = False, radius: float = 0.1):
    robot = load_robot("ipanema3-pulleys")
    if random_axes:  # tilted swivel axes: every term of the geometry is exercised
        ax = np.array([0.0, 0.0, 1.0]) + RNG.uniform(-0.4, 0.4, (8, 3))
        ax /= np.linalg.norm(ax, axis=1, keepdims=True)
        robot = robot.replace(pulleys=Pulleys((radius,) * 8, tuple(map(tuple, ax))))
    elif radius != 0.1:
        robot = robot.replace(pulleys=Pulleys((radius,) * 8, robot.pulleys.axis))
    return robot


def _pose():
    q = np.r_[1.0, RNG.uniform(-0.15, 0.15, 3)]
    return np.r_[RNG.uniform(-0.5, 0.5, 2), RNG.uniform(-0.3, 0.5), q / np.linalg.norm(q)]


def _move(X, V, h):
    """The pose after the constant twist V (base-frame omega) for h seconds (exact exponential map)."""
    dq, q = np.empty(4), np.empty(4)
    quat_exp(np.asarray(V[3:], float) * h, dq)
    quat_multiply(dq, X[3:7], q)
    return np.r_[X[:3] + V[:3] * h, q]


@pytest.mark.parametrize("random_axes", [False, True])
def test_J_is_the_derivative_of_the_total_length(random_axes):
    robot = _robot(random_axes)
    h = 1e-6
    for _ in range(10):
        X, V = _pose(), RNG.normal(size=6)
        fd = (robot.cable_lengths(_move(X, V, h)) - robot.cable_lengths(_move(X, V, -h))) / (2 * h)
        J = robot.jacobian(X)
        assert np.abs(J @ V - fd).max() < 1e-8 * max(1.0, np.abs(fd).max())
        # the rows are [u; (R b) x u] with u from the platform point to the EXIT point (not to the anchor)
        k = robot.pulley_kinematics(X)
        B = robot.platform_points(X)
        u = (k.exit_points - B) / np.linalg.norm(k.exit_points - B, axis=1, keepdims=True)
        assert np.allclose(-J[:, :3], u, atol=1e-14)
        assert np.allclose(-J[:, 3:], np.cross(B - X[:3], u), atol=1e-13)
        assert np.allclose(robot.structure_matrix(X), -J.T)
        # the wrapped length is part of the derivative: the free length alone does not match it
        fd_free = (
            robot.pulley_kinematics(_move(X, V, h)).free_lengths - robot.pulley_kinematics(_move(X, V, -h)).free_lengths
        ) / (2 * h)
        assert np.abs(J @ V - fd_free).max() > 1e-4 * np.abs(fd).max()


@pytest.mark.parametrize("random_axes", [False, True])
def test_jacobian_rate_is_the_derivative_of_J_along_the_motion(random_axes):
    from cdprlab.models.spatial import jacobian_rate

    robot = _robot(random_axes)
    h = 1e-6
    for _ in range(6):
        X, V = _pose(), RNG.normal(size=6)
        fd = (robot.jacobian(_move(X, V, h)) @ V - robot.jacobian(_move(X, V, -h)) @ V) / (2 * h)
        Jd = robot.jacobian_rate(X, V)
        assert np.abs(Jd @ V - fd).max() < 1e-7 * np.abs(fd).max()
        # the point-anchor rate on the free length misses the swivel term by far more than that
        geom = robot.geometry.copy()
        geom[:, :3] = robot.exit_points(X)
        assert np.abs(jacobian_rate(geom, X, V) @ V - fd).max() > 1e-4 * np.abs(fd).max()


def test_radius_to_zero_is_the_point_anchor_model():
    point = load_robot("ipanema3")
    for r, tol in ((0.0, 1e-14), (1e-9, 1e-8)):
        robot = _robot(True, radius=r)
        for _ in range(5):
            X, V = _pose(), RNG.normal(size=6)
            assert np.allclose(robot.cable_lengths(X), point.cable_lengths(X), rtol=0, atol=tol + 1e-14)
            assert np.allclose(robot.jacobian(X), point.jacobian(X), rtol=0, atol=tol + 1e-14)
            assert np.allclose(robot.jacobian_rate(X, V), point.jacobian_rate(X, V), rtol=0, atol=10 * tol + 1e-13)
            assert np.allclose(robot.exit_points(X), point.anchors, rtol=0, atol=10 * tol)
    assert load_robot("ipanema3-pulleys").point_anchor().cable_lengths(point.home) == pytest.approx(
        point.cable_lengths(point.home), abs=1e-15
    )


def test_static_wrench_is_minus_the_gradient_of_the_elastic_potential():
    robot = _robot(True)
    EA = 2e5
    X0 = _pose()
    L0 = robot.cable_lengths(X0) - 2e-3  # every cable stretched 2 mm at X0

    def potential(X):
        return np.sum(EA / (2 * L0) * (robot.cable_lengths(X) - L0) ** 2)

    tau = EA / L0 * (robot.cable_lengths(X0) - L0)
    w = robot.structure_matrix(X0) @ tau
    h = 1e-6
    for k in range(6):  # the generalised force along each twist direction
        V = np.eye(6)[k]
        dU = (potential(_move(X0, V, h)) - potential(_move(X0, V, -h))) / (2 * h)
        assert w[k] == pytest.approx(-dU, rel=1e-6, abs=1e-6 * np.abs(w).max())


def test_the_preset_pulleys_and_their_geometry_at_home():
    robot = load_robot("ipanema3-pulleys")
    k = robot.pulley_kinematics(robot.home)
    # each cable leaves its roller within one radius of its swivel-axis point, towards the platform
    d = np.linalg.norm(k.exit_points - np.asarray(robot.anchors), axis=1)
    assert np.all(d > 0) and np.all(d <= 2 * 0.1 + 1e-12)
    assert np.allclose(k.lengths, k.free_lengths + 0.1 * k.wrap_angles)
    # swivel angle: the azimuth of the platform point seen from the axis (base x reference, axis z)
    B = robot.platform_points(robot.home)
    a = np.asarray(robot.anchors)
    assert np.allclose(robot.swivel_angles(robot.home), np.arctan2(B[:, 1] - a[:, 1], B[:, 0] - a[:, 0]))


def test_the_resolved_pulleys_table_rereads_to_the_same_robot():
    robot = _robot(True)
    data = config.to_mapping(robot)
    assert spatial_robot_from_mapping(data, "x") == robot


def _table(**pulleys):
    data = config.to_mapping(load_robot("ipanema3"))
    data["pulleys"] = pulleys
    return data


@pytest.mark.parametrize(
    ("pulleys", "key", "words"),
    [
        ({"radius": 0.0}, "pulleys.radius", "> 0"),
        ({"radius": -0.1}, "pulleys.radius", "> 0"),
        ({"radius": [0.1] * 7}, "pulleys.radius", "one radius per cable"),
        ({"radius": "big"}, "pulleys.radius", "finite number"),
        ({}, "pulleys.radius", "missing"),
        ({"radius": 0.1, "axis": [0.0, 0.0, 0.0]}, "pulleys.axis", "must not be zero"),
        ({"radius": 0.1, "axis": [0.0, 0.0, 2.0]}, "pulleys.axis", "unit vector"),
        ({"radius": 0.1, "axis": [[0.0, 0.0, 1.0]] * 3}, "pulleys.axis", "one axis per cable"),
        ({"radius": 0.1, "diameter": 0.2}, "pulleys.diameter", "unknown key"),
        ({"radius": 9.0}, "pulleys.radius", "inside its roller circle"),
    ],
)
def test_bad_pulleys_tables_name_the_file_and_key(pulleys, key, words):
    with pytest.raises(ConfigError) as err:
        spatial_robot_from_mapping(_table(**pulleys), "robot.toml")
    assert err.value.key == key and err.value.source == "robot.toml"
    assert words in err.value.problem


def test_a_platform_point_on_a_swivel_axis_is_refused(tmp_path):
    data = _table(radius=0.1)
    B = load_robot("ipanema3").platform_points(load_robot("ipanema3").home)
    ax = [[0.0, 0.0, 1.0]] * 8
    d = np.asarray(data["anchors"][2]) - B[2]
    ax[2] = list(d / np.linalg.norm(d))
    data["pulleys"] = {"radius": 0.1, "axis": ax}
    with pytest.raises(ConfigError) as err:
        spatial_robot_from_mapping(data, "robot.toml")
    assert err.value.key == "pulleys.axis" and "cable 2" in err.value.problem


def test_the_cli_reports_a_bad_pulleys_table_with_exit_status_2(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    path = tmp_path / "bad.toml"
    path.write_text(config.dumps_toml(_table(radius=-1.0)))
    cli = Path(sys.executable).parent / "cdprlab"
    args = [str(cli), "run", "ipanema3-helix", "--set", f"robot.base={path}", "--out", str(tmp_path / "out")]
    out = subprocess.run(args, capture_output=True, text=True, check=False)
    assert out.returncode == 2, out.stderr
    assert "pulleys.radius" in out.stderr and str(path) in out.stderr and "Traceback" not in out.stderr


def test_a_planar_robot_has_no_pulleys_field():
    assert "pulleys" not in {f.name for f in dataclasses.fields(load_robot("paper"))}
