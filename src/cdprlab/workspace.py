"""Wrench-feasibility of a desired path, checked before a run."""

from __future__ import annotations

import numpy as np

from cdprlab.errors import InfeasibleTensions, WorkspaceError
from cdprlab.trajectory import sample


def check_path(exp, rate: float = 100.0) -> None:
    """Raise WorkspaceError at the first sample of X_d where the nominal robot cannot
    produce the wrench the motion needs (gravity and inertia, no disturbance) with
    tensions in [t_min, t_max], or where the platform leaves the frame."""
    robot = exp.robot
    times = np.arange(0.0, exp.simulation.duration + 0.5 / rate, 1.0 / rate)
    ref = sample(exp.trajectory, times)
    M = np.array([robot.mass, robot.mass, robot.inertia])
    g = robot.gravity_wrench()
    for t, row in zip(times, ref, strict=True):
        X = row[:3]
        if not robot.contains(X):
            raise WorkspaceError(
                f"{exp.source}: trajectory: the path leaves the frame at t = {t:.3f} s, pose {np.round(X, 4).tolist()}"
            )
        wrench = M * row[6:9] - g
        try:
            robot.distribute_tensions(X, wrench)
        except InfeasibleTensions as exc:
            raise WorkspaceError(
                f"{exp.source}: trajectory: the path leaves the wrench-feasible workspace at t = {t:.3f} s, "
                f"pose {np.round(X, 4).tolist()}: {exc}"
            ) from None
