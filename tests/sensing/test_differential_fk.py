"""Differential forward kinematics (X += J^+ dl, a least-squares correction every N samples): with N = 1 it is
the full FK; without corrections its drift is the first-order (Euler) error, predicted here from the true poses
with a Jacobian by finite differences and the pseudo-inverse of numpy, and it halves with the step."""

from __future__ import annotations

import numpy as np
import pytest
from test_forward_kinematics import jacobian, lengths, pose_error

from cdprlab.errors import ConfigError
from cdprlab.experiment import load_experiment
from cdprlab.robot import load_robot
from cdprlab.sensing import differential_fk_step, fk_work
from cdprlab.simulation import simulate


def pose_difference(Xa: np.ndarray, Xb: np.ndarray) -> np.ndarray:
    """Xa - Xb: positions, and the base-frame rotation vector of q_a q_b^* (small angles) or the phi difference."""
    if Xa.shape == (3,):
        return Xa - Xb
    w1, v1, w2, v2 = Xa[3], Xa[4:], Xb[3], -Xb[4:]
    w = w1 * w2 - v1 @ v2
    v = w1 * v2 + w2 * v1 + np.cross(v1, v2)
    return np.concatenate([Xa[:3] - Xb[:3], 2.0 * np.sign(w) * v])


def euler_drift(geom: np.ndarray, poses: np.ndarray) -> tuple[np.ndarray, float]:
    """The first-order drift of X_k = X_(k-1) + J^+(X_(k-1)) (L_k - L_(k-1)) along the true poses.

    Over one step the exact increment is the integral of J^+ L' = J^+_(k-1) dl + (1/2) dJ^+ dl + O(h^3), so
    Euler falls behind by (1/2) (J^+_k - J^+_(k-1)) dl_k per step; returns the running sum of that (K, n)
    and its triangle-inequality bound (1/2) sum ||dJ^+|| ||dl||.
    """
    pinv = [np.linalg.pinv(jacobian(geom, X)) for X in poses]
    L = np.array([lengths(geom, X) for X in poses])
    steps = [-0.5 * (pinv[k] - pinv[k - 1]) @ (L[k] - L[k - 1]) for k in range(1, len(poses))]
    bound = sum(
        0.5 * np.linalg.norm(pinv[k] - pinv[k - 1], 2) * np.linalg.norm(L[k] - L[k - 1]) for k in range(1, len(poses))
    )
    return np.vstack([np.zeros(pinv[0].shape[0]), np.cumsum(steps, axis=0)]), float(bound)


def helix(t: np.ndarray) -> np.ndarray:
    w = 2 * np.pi / 5.0
    roll = 0.1 * np.sin(w * t)
    X = np.zeros((t.size, 7))
    X[:, 0], X[:, 1], X[:, 2] = 0.5 * np.cos(w * t), 0.5 * np.sin(w * t), 1.0 + 0.04 * t
    X[:, 3], X[:, 4] = np.cos(roll / 2), np.sin(roll / 2)
    return X


def circle(t: np.ndarray) -> np.ndarray:
    w = 2 * np.pi / 5.0
    return np.column_stack([0.2 * np.cos(w * t), 0.2 * np.sin(w * t), 0.05 * np.sin(w * t)])


def integrate(geom: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Differential FK from the first pose over exact lengths, no correction: the estimate minus the truth (K, n)."""
    n = 3 if geom.shape[1] == 4 else 6
    work = fk_work(geom.shape[0], n)
    X = poses[0].copy()
    L = np.array([lengths(geom, Y) for Y in poses])
    out = [np.zeros(n)]
    for k in range(1, len(poses)):
        assert differential_fk_step(geom, L[k - 1], L[k], X, work)
        out.append(pose_difference(X, poses[k]))
    return np.array(out)


@pytest.mark.parametrize(
    ("robot", "path"), [("ipanema3", helix), ("paper", circle)], ids=["ipanema3-helix", "paper-circle"]
)
def test_drift_is_the_first_order_euler_error_and_halves_with_the_step(robot, path):
    geom = load_robot(robot).geometry
    drift = {}
    for dt in (2e-3, 1e-3):
        poses = path(np.arange(0.0, 2.0 + dt / 2, dt))
        measured = integrate(geom, poses)
        predicted, bound = euler_drift(geom, poses)
        size = np.abs(predicted).max()
        assert size > 0.0
        assert np.abs(measured - predicted).max() < 0.1 * size  # measured 4 %: the error's own feedback through J^+
        assert np.linalg.norm(measured, axis=1).max() <= bound
        drift[dt] = np.abs(measured).max()
    assert 1.9 < drift[2e-3] / drift[1e-3] < 2.1  # first order in the sample period


# exact encoders (2^52 counts per turn), so the FK's own error is the only one
FINE = {
    "simulation.duration": 1.0,
    "sensing.type": "encoders",
    "sensing.counts_per_rev": 2**52,
    "sensing.absolute": True,
}


def test_in_the_loop_correction_every_sample_is_the_full_fk():
    full = simulate(load_experiment("ipanema3-helix", FINE))
    diff = simulate(load_experiment("ipanema3-helix", {**FINE, "sensing.fk": "differential"}))
    assert full.counters["fk_failed_steps"] == diff.counters["fk_failed_steps"] == 0
    worst = max(max(pose_error(a, b)) for a, b in zip(full.measured["X"], diff.measured["X"], strict=True))
    assert worst < 1e-10
    # warm-started from the differential prediction, one least-squares iteration per sample is enough
    assert diff.measured["fk_iterations"].mean() < full.measured["fk_iterations"].mean()


def test_in_the_loop_drift_without_correction_is_the_first_order_prediction():
    r = simulate(
        load_experiment("ipanema3-helix", {**FINE, "sensing.fk": "differential", "sensing.fk_correction_every": 10**9})
    )
    Xm, Xt = r.measured["X"], r.measured["X_true"]
    measured = np.array([pose_difference(a, b) for a, b in zip(Xm, Xt, strict=True)])
    predicted, bound = euler_drift(r.experiment.robot.geometry, Xt)
    assert np.abs(predicted).max() > 1e-6  # a drift worth measuring (11 um in z after 1 s)
    assert np.abs(measured - predicted).max() < 0.02 * np.abs(predicted).max()  # measured 0.5 %
    assert np.linalg.norm(measured, axis=1).max() <= bound
    # only the first sample is a least-squares solve
    iters, res = r.measured["fk_iterations"], r.measured["fk_residual"]
    assert iters[0] >= 1 and np.all(iters[1:] == 0) and np.all(np.isnan(res[1:]))


def test_corrections_come_every_n_samples():
    over = {**FINE, "simulation.duration": 0.1, "sensing.fk": "differential", "sensing.fk_correction_every": 10}
    r = simulate(load_experiment("paper-case2", over))
    solved = np.flatnonzero(r.measured["fk_iterations"] > 0)
    np.testing.assert_array_equal(solved, np.arange(0, 101, 10))
    assert np.all(np.isfinite(r.measured["fk_residual"][solved]))


@pytest.mark.parametrize(
    ("over", "text"),
    [
        ({"sensing.fk": "newton"}, "sensing.fk.*unknown 'newton'"),
        ({"sensing.fk": "differential", "sensing.fk_correction_every": 0}, "fk_correction_every.*integer >= 1"),
        ({"sensing.fk": "differential", "sensing.fk_correction_every": True}, "fk_correction_every"),
        ({"sensing.fk_correction_every": 10}, 'applies to fk = "differential" only'),
    ],
)
def test_bad_fk_keys_name_the_key(over, text):
    with pytest.raises(ConfigError, match=text):
        load_experiment("paper-case2", {"sensing.type": "encoders", **over})
