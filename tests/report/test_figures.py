"""Figures and animation helpers, checked against direct computations."""

from __future__ import annotations

import numpy as np
import pytest

from cdprlab.report import animation as A
from cdprlab.report import figures as F


def test_moving_mean_matches_convolution_inside():
    rng = np.random.default_rng(1)
    t = np.arange(500) * 1e-3
    y = rng.normal(size=(500, 2))
    got = F.moving_mean(t, y, window=0.011)  # 11 samples
    for c in range(2):
        ref = np.convolve(y[:, c], np.ones(11) / 11, mode="valid")  # centred windows fully inside
        np.testing.assert_allclose(got[5:-5, c], ref, rtol=0, atol=1e-12)
    # at the ends the window is shorter: the first value is the mean of the first 6 samples
    np.testing.assert_allclose(got[0], y[:6].mean(axis=0), atol=1e-12)


def test_envelope_is_the_range_of_each_bin():
    rng = np.random.default_rng(2)
    t = np.arange(95) * 1e-3
    y = rng.normal(size=(95, 3))
    tt, lo, hi = F.envelope(t, y, width=0.01)
    starts = np.arange(0, 95, 10)
    for k, s in enumerate(starts):
        np.testing.assert_array_equal(lo[2 * k], y[s : s + 10].min(axis=0))
        np.testing.assert_array_equal(hi[2 * k + 1], y[s : s + 10].max(axis=0))
    assert tt[0] == t[0] and tt[-1] == t[-1] and np.all(np.diff(tt) >= 0)
    assert np.all(lo <= hi)


@pytest.mark.parametrize(
    ("fps", "duration", "speed", "frames"), [(10, 1.0, 1.0, 11), (20, 2.0, 2.0, 21), (5, None, 1.0, 11)]
)
def test_frame_indices(fps, duration, speed, frames):
    t = np.arange(2001) * 1e-3  # 2 s at 1 kHz
    idx = A.frame_indices(t, fps, duration, speed)
    assert idx.size == frames
    # frames are evenly spaced in simulated time by speed / fps
    np.testing.assert_allclose(np.diff(t[idx]), speed / fps, atol=1.5e-3)


def test_platform_outline_contains_the_attachments():
    b = np.array([[-0.15, 0.0], [-0.15, 0.0], [0.15, 0.0], [0.15, 0.0]])
    box = A.platform_outline(b, thickness=0.04)
    assert np.allclose(box.min(axis=0), [-0.15, -0.02]) and np.allclose(box.max(axis=0), [0.15, 0.02])


def test_to_world_rotates_about_the_platform_origin():
    X = np.array([0.1, -0.2, np.pi / 2])
    pts = A._to_world(X, np.array([[1.0, 0.0], [0.0, 2.0]]))
    np.testing.assert_allclose(pts, [[0.1, 0.8], [-1.9, -0.2]], atol=1e-12)


@pytest.fixture(scope="module")
def short_run():
    from cdprlab.experiment import load_experiment
    from cdprlab.simulation import simulate

    return simulate(load_experiment("paper-case2", {"simulation.duration": 1.0}))


def test_paper_figure_draws_the_run(short_run):
    fig = F.plot_paper_figure(short_run)
    axes = [ax for ax in fig.axes if ax.get_label() != "<colorbar>" and ax.get_xlabel()]
    labels = [(ax.get_xlabel(), ax.get_ylabel()) for ax in axes[:4]]
    assert labels[0] == ("x (m)", "y (m)")
    assert all(x == "time t (s)" for x, _ in labels[1:])
    assert "(N)" in labels[2][1] and "(N m)" in labels[3][1] and "mm" in labels[1][1]
    # panel (a) plots the run's own samples: the actual path is result.X
    actual = next(line for line in axes[0].lines if line.get_label() == "actual $X$")
    np.testing.assert_array_equal(actual.get_xdata(), short_run.X[:, 0])
    # panel (c) has the bounds as horizontal lines at the robot's t_min and t_max
    ys = {tuple(line.get_ydata()) for line in axes[2].lines if len(line.get_ydata()) == 2}
    robot = short_run.experiment.robot
    assert (robot.tension_min, robot.tension_min) in ys and (robot.tension_max, robot.tension_max) in ys
    F.plt.close(fig)


def test_animation_writes_the_frames(short_run, tmp_path):
    from PIL import Image

    path = A.animate(short_run, tmp_path / "a.gif", fps=10, duration=0.5)
    with Image.open(path) as im:
        assert im.n_frames == A.frame_indices(short_run.t, 10, 0.5).size == 6
    with pytest.raises(ValueError):
        A.animate(short_run, tmp_path / "a.avi", fps=10, duration=0.2)


@pytest.mark.skipif(not A.ffmpeg_available(), reason="ffmpeg not installed")
def test_animation_mp4(short_run, tmp_path):
    path = A.animate(short_run, tmp_path / "a.mp4", fps=10, duration=0.3)
    assert path.stat().st_size > 1000
