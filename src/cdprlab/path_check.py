"""Wrench-feasibility of a desired path, checked before a run.

For the 4-cable robots (one degree of redundancy) one compiled kernel,
:func:`first_bad_sample`, walks the samples: the reference X_d(t), the frame test, J(X),
the minimum-norm tensions tau_p = (W)^+ w = -J (J^T J)^-1 w (W = -J^T), the null vector of
J^T by cofactors and the lambda interval, the same decisions as
:meth:`cdprlab.robot.Robot.distribute_tensions` with :meth:`~cdprlab.robot.Robot.contains`
(~1 ms for a 10 s path instead of ~200 ms of per-sample lstsq and SVD). Samples where
J^T J is ill-conditioned, and the sample the kernel reports, are decided again by the plain
Python path, which also words the error. For more cables the kernel decides feasibility by
the least largest bound violation over the null space (the compiled LP of
:func:`cdprlab.tension.lp_minmax`, feasible when it is <= 0), the same question the linear
program of ``distribute_tensions`` answers.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cdprlab.errors import InfeasibleTensions, WorkspaceError
from cdprlab.kinematics import cable_geometry, hull_equations
from cdprlab.tension import box_constraints, lambda_interval, lp_minmax, null_basis, null_vector_4, pseudo_inverse_apply
from cdprlab.trajectory import sample

# what first_bad_sample found at the sample it returns
OUT_OF_FRAME, INFEASIBLE, ILL_CONDITIONED = 1, 2, 3


@njit(cache=True, error_model="numpy")
def first_bad_sample(start, times, refs, geom, hull, mass, inertia, gx, gy, lo, hi):
    """(index, kind) of the first sample from ``start`` on that leaves the frame (every
    attachment strictly inside the hull ``hull`` rows (n_x, n_y, offset), n.p + offset < 0),
    has no tensions in [lo, hi] for the wrench M Xdd_d - m g, or has an ill-conditioned
    J^T J (kind ILL_CONDITIONED: let the Python path decide); (-1, 0) when there is none."""
    m = geom.shape[0]
    lengths = np.empty(m)
    units = np.empty((m, 2))
    arms = np.empty((m, 2))
    J = np.empty((m, 3))
    JtJ = np.empty((3, 3))
    v = np.empty(3)
    w = np.empty(3)
    tau_p = np.empty(m)
    n = np.empty(m)
    r = m - 3
    H = np.empty((m, 3))
    V = np.empty((m, 3))
    beta = np.empty(3)
    N = np.empty((m, r))
    C = np.empty((2 * m, r))
    b = np.empty(2 * m)
    wts = np.ones(2 * m)
    T = np.empty((r + 2, 2 * m + r + 2))
    basis = np.empty(r + 1, dtype=np.int64)
    y = np.empty(r)
    tol = 1e-9 * max(1.0, abs(lo), abs(hi))
    for k in range(start, times.shape[0]):
        ref = refs[k]
        # frame: every attachment point strictly inside the anchors' convex hull
        c = np.cos(ref[2])
        s = np.sin(ref[2])
        for i in range(m):
            px = ref[0] + (geom[i, 2] * c - geom[i, 3] * s)
            py = ref[1] + (geom[i, 2] * s + geom[i, 3] * c)
            for f in range(hull.shape[0]):
                if not px * hull[f, 0] + py * hull[f, 1] + hull[f, 2] < 0.0:
                    return k, OUT_OF_FRAME
        # W tau = wrench with W = -J^T: J^T tau = -wrench
        cable_geometry(ref[0:3], geom, lengths, units, arms, J)
        v[0] = -(mass * ref[6] - mass * gx)
        v[1] = -(mass * ref[7] - mass * gy)
        v[2] = -(inertia * ref[8])
        det = pseudo_inverse_apply(J, v, JtJ, w, tau_p)
        scale = (JtJ[0, 0] + JtJ[1, 1] + JtJ[2, 2]) / 3.0
        if not det > 1e-6 * scale * scale * scale:
            return k, ILL_CONDITIONED
        if m == 4:
            null_vector_4(J, n)
            L, U, _, _ = lambda_interval(tau_p, n, lo, hi)
            if not L <= U + 1e-12 * max(1.0, abs(L), abs(U)):  # fails closed on NaN
                return k, INFEASIBLE
        else:
            null_basis(J, H, V, beta, N)
            box_constraints(N, tau_p, lo, hi, C, b)
            for q in range(2 * m):
                wts[q] = 1.0
            t, ok = lp_minmax(C, b, wts, T, basis, y)
            if not ok or not t <= tol:  # fails closed on NaN
                return k, INFEASIBLE
    return -1, 0


def check_path(exp, rate: float = 100.0) -> None:
    """Raise WorkspaceError at the first sample of X_d where the nominal robot cannot
    produce the wrench the motion needs (gravity and inertia, no disturbance) with
    tensions in [t_min, t_max], or where the platform leaves the frame."""
    robot = exp.robot
    times = np.arange(0.0, exp.simulation.duration + 0.5 / rate, 1.0 / rate)
    refs = sample(exp.trajectory, times)  # X_d, X_d', X_d'' (samples, 9) by the path's own step
    geom = robot.geometry
    hull = hull_equations(robot.anchors)
    gx, gy = robot.gravity
    start = 0
    while True:
        k, kind = first_bad_sample(
            start, times, refs, geom, hull,
            float(robot.mass), float(robot.inertia), float(gx), float(gy),
            float(robot.tension_min), float(robot.tension_max),
        )  # fmt: skip
        if k < 0:
            return
        # the Python path decides this sample again and words the error
        _check_samples(exp, times[k : k + 1], sample(exp.trajectory, times[k : k + 1]))
        if kind != ILL_CONDITIONED:
            # the kernel's interval is empty only by a rounding-level margin: report it anyway
            row = sample(exp.trajectory, times[k : k + 1])[0]
            raise WorkspaceError(
                f"{exp.source}: trajectory: the path leaves the "
                f"{'frame' if kind == OUT_OF_FRAME else 'wrench-feasible workspace'} at t = {times[k]:.3f} s, "
                f"pose {np.round(row[:3], 4).tolist()}"
            )
        start = k + 1


def _check_samples(exp, times: np.ndarray, ref: np.ndarray) -> None:
    """The plain Python check (any number of cables): Robot.contains and distribute_tensions."""
    robot = exp.robot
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
