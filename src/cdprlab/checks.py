"""The paper's conditions, checked for an experiment: (43) switching gain and (48) Matignon."""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from cdprlab.control import FractionalSMC, parse_gain
from cdprlab.control.base import model_jacobian
from cdprlab.dynamics import forward_dynamics, plant_rhs


def _controller_jacobians(exp):
    """(X, Xdot) -> (J, dJ/dt) of the controller's nominal model: the paper's constant J at the
    nominal pose with dJ/dt = 0, or the full J(X) (``controller.jacobian``)."""
    nominal = exp.robot
    constant, J0 = model_jacobian(exp.controller, nominal)
    if not constant:
        return lambda X, Xd: (nominal.jacobian(X), nominal.jacobian_rate(X, Xd))
    Jd0 = np.zeros_like(J0)
    return lambda X, Xd: (J0, Jd0)


def uncertainty_bound(exp) -> dict[str, float]:
    """A bound of the lumped uncertainty Delta of eq. (31) estimated from the experiment's settings.

    Delta = Xdd_true - (f_hat + b_hat v) is evaluated along the desired path (the motion the
    loop tracks) with the control that the nominal model would use for it: the model
    mismatch (true against nominal M_eq, h_eq, J) plus the disturbance's largest wrench,
    mapped through the true M_eq. Returned per axis as max |Delta_i| over the path.
    """
    from cdprlab.disturbance import sample as sample_disturbance
    from cdprlab.dynamics import equivalent_model
    from cdprlab.trajectory import sample as sample_path

    sim = exp.simulation
    times = np.arange(0.0, sim.duration + 1e-9, 0.01)
    ref = sample_path(exp.trajectory, times)
    wd = sample_disturbance(exp.disturbance, times, sim.seed)
    nominal, true = exp.robot, exp.true_robot
    _, dyn_n = nominal.packed()
    _, dyn_t = true.packed()
    model_jacobians = _controller_jacobians(exp)
    worst = np.zeros(3)
    m = nominal.cables
    Meq, heq, h, qb, rhs, acc = (
        np.empty((3, 3)),
        np.empty(3),
        np.empty(3),
        np.empty(m),
        np.empty(3),
        np.empty(3),
    )
    for row, w in zip(ref, wd, strict=True):
        X, Xd, Xdd = row[:3], row[3:6], row[6:9]
        Jn, Jdn = model_jacobians(X, Xd)
        equivalent_model(Xd, Jn, Jdn, dyn_n, np.zeros(3), Meq, heq, h, qb)
        v = Meq @ Xdd + heq
        u = Jn @ np.linalg.solve(Jn.T @ Jn, v)  # (J^T)^+ v; the internal force does not change J^T u
        Jt = true.jacobian(X)
        Jdt = true.jacobian_rate(X, Xd)
        forward_dynamics(Xd, u, Jt, Jdt, dyn_t, w, acc, Meq, heq, h, qb, rhs)
        worst = np.maximum(worst, np.abs(acc - Xdd))
    return {"x": float(worst[0]), "y": float(worst[1]), "phi": float(worst[2])}


def observed_uncertainty(result) -> dict[str, float]:
    """The lumped uncertainty Delta of eq. (31) as it was in a run, max |Delta_i| per axis.

    At every recorded sample: the true plant's acceleration (true robot, J(X), dJ/dt, the
    recorded disturbance) for the torques actually applied, minus the acceleration the
    controller's nominal model (its J, nominal parameters, no disturbance) predicts for the
    same torques, i.e. f_hat + b_hat v. Unlike :func:`uncertainty_bound` this includes
    everything the run met: the internal force lambda n (which the nominal constant J cannot
    see but the true J(X) does), the model error times the switching term, the start
    transient, saturation. With ``record_every > 1`` only the recorded samples count.
    """
    exp = result.experiment
    nominal, true = exp.robot, exp.true_robot
    geom_t, dyn_t = true.packed()
    geom_n, dyn_n = nominal.packed()
    constant, J0 = model_jacobian(exp.controller, nominal)
    worst = np.zeros(3)
    _observed_delta(
        result.X, result.Xdot, result.u, result.disturbance, geom_t, dyn_t, geom_n, dyn_n, constant, J0, worst
    )
    return {"x": float(worst[0]), "y": float(worst[1]), "phi": float(worst[2])}


@njit(cache=True, error_model="numpy")
def _observed_delta(X, Xdot, U, W, geom_t, dyn_t, geom_n, dyn_n, constant_J, J0, worst):
    """worst[i] = max over the samples of |true acceleration - nominal prediction|_i (see above).

    The true plant is plant_rhs (J(X), dJ/dt, the sample's disturbance); the prediction is the
    nominal model with the constant J0 (dJ/dt = 0) or, for the full-J controller, plant_rhs of
    the nominal robot without disturbance (the same eqs. (14)-(20)).
    """
    m = U.shape[1]
    y = np.empty(6)
    dy = np.empty(6)
    J = np.empty((m, 3))
    Jd = np.empty((m, 3))
    Jd0 = np.zeros((m, 3))
    Meq = np.empty((3, 3))
    heq = np.empty(3)
    h = np.empty(3)
    qb = np.empty(m)
    rhs = np.empty(3)
    acc_hat = np.empty(3)
    zero_w = np.zeros(3)
    u = np.empty(m)
    w = np.empty(3)
    v = np.empty(3)
    for k in range(X.shape[0]):
        for a in range(3):
            y[a] = X[k, a]
            y[3 + a] = Xdot[k, a]
            w[a] = W[k, a]
            v[a] = Xdot[k, a]
        for i in range(m):
            u[i] = U[k, i]
        plant_rhs(y, u, w, geom_t, dyn_t, dy, J, Jd, Meq, rhs)
        true0, true1, true2 = dy[3], dy[4], dy[5]
        if constant_J:
            forward_dynamics(v, u, J0, Jd0, dyn_n, zero_w, acc_hat, Meq, heq, h, qb, rhs)
        else:
            plant_rhs(y, u, zero_w, geom_n, dyn_n, dy, J, Jd, Meq, rhs)
            for a in range(3):
                acc_hat[a] = dy[3 + a]
        worst[0] = max(worst[0], abs(true0 - acc_hat[0]))
        worst[1] = max(worst[1], abs(true1 - acc_hat[1]))
        worst[2] = max(worst[2], abs(true2 - acc_hat[2]))


def paper_conditions(exp, result=None) -> dict[str, Any]:
    """Eq. (43) and eq. (48) for the fractional SMC ({} for other controllers).

    Eq. (43) is checked against Delta_max = |max |Delta_i|| two ways: estimated before the run
    along the desired path (:func:`uncertainty_bound`) and, when ``result`` is given, as
    observed in the run (:func:`observed_uncertainty`); ``satisfied`` is the observed verdict
    when there is one. With a result the answer is kept in ``result.info`` (writing a run and
    printing its summary both ask for it).
    """
    if result is not None and "paper_conditions" in result.info:
        return result.info["paper_conditions"]
    ctrl = exp.controller
    if not isinstance(ctrl, FractionalSMC):
        return {}
    if getattr(exp.robot, "kind", "planar") == "spatial":  # n = 6: the estimates of cdprlab.spatial_checks
        from cdprlab import spatial_checks

        n, estimate, observed, note = 6, spatial_checks.uncertainty_estimate, spatial_checks.observed_uncertainty, (
            "n = 6 (x, y, z in m/s^2; rx, ry, rz in rad/s^2); Delta estimated along the desired path with the "
            "nominal full-J model's torques; observed: true minus nominal acceleration for the applied torques"
        )  # fmt: skip
    else:
        n, estimate, observed, note = 3, uncertainty_bound, observed_uncertainty, (
            "Delta estimated before the run along the desired path (model mismatch and disturbance at the "
            "desired motion; without the internal force and the switching term); Delta observed: the true "
            "plant's acceleration minus the nominal model's prediction for the applied torques, at every "
            "recorded sample of the run"
        )  # fmt: skip
    K = parse_gain(ctrl.K, exp.source, "controller.K", n=n)
    bound = estimate(exp)
    delta_max = float(np.linalg.norm(list(bound.values())))
    lam_min_k = float(np.linalg.eigvalsh(K).min())
    sw: dict[str, Any] = {
        "lambda_min_K": lam_min_k,
        "delta_max_estimate": delta_max,
        "delta_per_axis": bound,
        "satisfied_estimate": lam_min_k > delta_max,
        "satisfied": lam_min_k > delta_max,
        "note": note,
    }
    if result is not None and result.t.size:
        seen = observed(result)
        sw["delta_per_axis_observed"] = seen
        sw["delta_max_observed"] = float(np.linalg.norm(list(seen.values())))
        sw["satisfied"] = lam_min_k > sw["delta_max_observed"]
    conditions = {"switching_gain_43": sw, "matignon_48": ctrl.matignon(n)}
    if result is not None:
        result.info["paper_conditions"] = conditions
    return conditions
