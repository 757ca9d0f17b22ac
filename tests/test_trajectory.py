import numpy as np
import pytest

from cdprlab.trajectory import Circle, CsvPath, Lemniscate, Quintic, sample

PATHS = [
    Circle(radius=0.2, period=5.0, ramp=1.0),
    Circle(radius=0.1, period=3.0, ramp=0.5, clockwise=True, start_angle=1.0, center=(0.1, -0.1)),
    Lemniscate(amplitude=0.2, period=6.0, ramp=1.0),
    Quintic(start=(0, 0, 0), goal=(0.2, -0.1, 0.3), start_time=0.3, duration=1.5),
]


@pytest.mark.parametrize("path", PATHS, ids=lambda p: p.type)
def test_derivatives_match_finite_differences(path):
    t = np.linspace(0.01, 6.0, 700)
    h = 1e-5
    ref = sample(path, t)
    fwd, bwd = sample(path, t + h), sample(path, t - h)
    np.testing.assert_allclose(ref[:, 3:6], (fwd[:, 0:3] - bwd[:, 0:3]) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(ref[:, 6:9], (fwd[:, 3:6] - bwd[:, 3:6]) / (2 * h), atol=1e-6)


@pytest.mark.parametrize("path", PATHS, ids=lambda p: p.type)
def test_paths_start_from_rest_and_accelerate_continuously(path):
    ref = sample(path, [0.0, 1e-6])
    np.testing.assert_allclose(ref[:, 3:6], 0.0, atol=1e-9)
    t = np.linspace(0, 6, 60001)
    acc = sample(path, t)[:, 6:9]
    assert np.abs(np.diff(acc, axis=0)).max() < 0.01  # no jumps in acceleration


def test_circle_has_the_radius_and_period():
    c = Circle(radius=0.2, period=5.0, ramp=1.0)
    t = np.linspace(1.0, 6.0, 501)
    ref = sample(c, t)
    np.testing.assert_allclose(np.hypot(ref[:, 0], ref[:, 1]), 0.2, atol=1e-14)
    np.testing.assert_allclose(np.hypot(ref[:, 3], ref[:, 4]), 2 * np.pi * 0.2 / 5.0, rtol=1e-12)
    np.testing.assert_allclose(sample(c, [0.0])[0, :2], [0.2, 0.0])


def test_csv_path_is_interpolated_and_holds_at_the_end(tmp_path):
    t = np.linspace(0, 2, 41)
    rows = np.column_stack([t, 0.1 * np.sin(np.pi * t / 2) ** 2, 0.05 * t**2 * (2 - t) ** 2, 0 * t])
    f = tmp_path / "p.csv"
    np.savetxt(f, rows, delimiter=",", header="t,x,y,phi", comments="")
    ref = sample(CsvPath(file=str(f)), [0.5, 1.0, 3.0])
    np.testing.assert_allclose(ref[:2, 0], 0.1 * np.sin(np.pi * np.array([0.5, 1.0]) / 2) ** 2, atol=2e-5)
    np.testing.assert_allclose(ref[2, :3], rows[-1, 1:], atol=1e-12)
    np.testing.assert_allclose(ref[2, 3:], 0.0)


def _moving_defaults():
    from cdprlab.trajectory import TRAJECTORIES

    return [cls() for cls in TRAJECTORIES.values() if "file" not in cls.__dataclass_fields__]


@pytest.mark.parametrize("path", _moving_defaults(), ids=lambda p: p.type)
def test_stated_smoothness_holds(path):
    """X_d'' has no jump when the path claims C2, and the jerk none when it claims C3 (a quintic fails the latter)."""
    from cdprlab.trajectory import describe

    h = 1e-4
    t = np.arange(0.0, 8.0, h)
    rows = sample(path, t)
    acc = rows[:, 6:9] if path.row_size == 9 else rows[:, 13:19]
    k = path.continuity
    assert describe(type(path))["smoothness"] == f"C{k}"
    assert k >= 2
    assert np.abs(np.diff(acc, axis=0)).max() < 1e-2  # jerk * h, jerk of a few m/s^3 at most
    jerk = np.diff(acc, axis=0) / h
    jump = np.abs(np.diff(jerk, axis=0)).max()  # snap * h where the jerk is continuous
    if k >= 3:
        assert jump < 0.05
    else:  # C2 exactly: the jerk jumps (the claim is not higher than the truth)
        assert jump > 0.5


def test_a_path_for_the_other_robot_kind_is_refused_with_the_right_ones_listed():
    from cdprlab.errors import ConfigError
    from cdprlab.experiment import load_experiment
    from cdprlab.trajectory import names

    with pytest.raises(ConfigError, match=", ".join(names("planar"))) as err:
        load_experiment("paper-case2", {"trajectory.type": "helix"})
    assert err.value.key == "trajectory.type"
    with pytest.raises(ConfigError, match=", ".join(names("spatial"))):
        load_experiment("ipanema3-helix", {"trajectory.type": "circle"})
