"""Checks of a spatial experiment: the path's wrench feasibility before a run, the paper's (43) and (48) for n = 6.

* :func:`check_spatial_path`: at every 10 ms of X_d, the platform inside the frame and least-2-norm
  tensions in [t_min, t_max] (cdprlab.allocation) for the rigid-body wrench M_p X_d'' + b(X_d, X_d')
  of the nominal robot (gravity and inertia, no disturbance, drums left out: they add J^T terms the
  controller supplies through the torques, not the cables).
* :func:`uncertainty_estimate` and :func:`observed_uncertainty`: for eq. (43) (lambda_min(K) > Delta_max,
  evaluated by :func:`cdprlab.checks.paper_conditions` for any n), Delta the lumped uncertainty of eq. (31)
  with 6 channels: estimated along X_d (the true plant's acceleration minus X_d'' under the torques the
  nominal model computes for X_d'', plus the disturbance), and observed in a run (the true plant's
  acceleration minus the nominal model's, full J, for the applied torques at every recorded sample).
"""

from __future__ import annotations

import numpy as np

from cdprlab.errors import WorkspaceError

CHANNELS = ("x", "y", "z", "rx", "ry", "rz")


def check_spatial_path(exp, rate: float = 100.0) -> None:
    """Raise WorkspaceError at the first sample of X_d outside the frame or without admissible tensions."""
    from cdprlab.allocation import distribute
    from cdprlab.models.spatial import quaternion_to_matrix, rigid_body
    from cdprlab.spatial_paths import sample_spatial

    robot = exp.robot
    times = np.arange(0.0, exp.simulation.duration + 0.5 / rate, 1.0 / rate)
    rows = sample_spatial(exp.trajectory, times)
    _, dyn = robot.packed()
    lo, hi = robot.tension_bounds()
    Mp, bias = np.empty((6, 6)), np.empty(6)
    for t, row in zip(times, rows, strict=True):
        X, Xd, Xdd = row[:7], row[7:13], row[13:19]
        where = f"t = {t:.3f} s, pose {np.round(X, 4).tolist()}"
        if not robot.contains(X):
            raise WorkspaceError(f"{exp.source}: trajectory: the path leaves the frame at {where}")
        R = quaternion_to_matrix(X[3:7])
        rigid_body(R, np.ascontiguousarray(Xd[3:6]), dyn, Mp, bias)
        wrench = Mp @ Xdd + bias
        _, feasible, violation = distribute(robot.structure_matrix(X), wrench, lo, hi)
        if not feasible:
            raise WorkspaceError(
                f"{exp.source}: trajectory: the path leaves the wrench-feasible workspace at {where} "
                f"(the least-norm tensions miss a bound by {violation:.4g} N)"
            )


def _derivative(robot, y, u, w) -> np.ndarray:
    from cdprlab.models.spatial import plant_derivative

    geom, dyn = robot.packed()
    return plant_derivative(geom, dyn, y, u, w)[0][7:13]


def uncertainty_estimate(exp) -> dict[str, float]:
    """max |Delta_i| along X_d (every 10 ms): true acceleration minus X_d'' under u = (J^T)^+ v, v the
    nominal model's M_eq X_d'' + h_eq (full J), with the disturbance's wrench (1/s^2 units per channel)."""
    from cdprlab.models.spatial import SpatialWork, plant_derivative_kernel
    from cdprlab.spatial_paths import SpatialWrench, sample_spatial, sample_wrench

    times = np.arange(0.0, exp.simulation.duration + 1e-9, 0.01)
    rows = sample_spatial(exp.trajectory, times)
    dist = exp.disturbance
    W = sample_wrench(dist, times) if isinstance(dist, SpatialWrench) else np.zeros((times.size, 6))
    nominal, true = exp.robot, exp.true_robot
    geom, dyn = nominal.packed()
    work = SpatialWork(nominal.cables)
    dy = np.empty(13)
    zero_u, zero_w = np.zeros(nominal.cables), np.zeros(6)
    worst = np.zeros(6)
    for row, w in zip(rows, W, strict=True):
        y = np.concatenate([row[:7], row[7:13]])
        plant_derivative_kernel(y, zero_u, zero_w, geom, dyn, dy, *work.arrays())
        v = work.Meq @ row[13:19] + work.heq
        J = work.J
        u = J @ np.linalg.solve(J.T @ J, v)
        worst = np.maximum(worst, np.abs(_derivative(true, y, u, w) - row[13:19]))
    return dict(zip(CHANNELS, map(float, worst), strict=True))


def observed_uncertainty(result) -> dict[str, float]:
    """max |Delta_i| over the recorded samples: true plant (recorded disturbance) minus the nominal
    model (no disturbance) for the applied torques, at the recorded state."""
    exp = result.experiment
    worst = np.zeros(6)
    for X, Xd, u, w in zip(result.X, result.Xdot, result.u, result.disturbance, strict=True):
        y = np.concatenate([X, Xd])
        delta = _derivative(exp.true_robot, y, u, w) - _derivative(exp.robot, y, u, np.zeros(6))
        worst = np.maximum(worst, np.abs(delta))
    return dict(zip(CHANNELS, map(float, worst), strict=True))
