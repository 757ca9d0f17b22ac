"""The paper's conditions, checked for an experiment: (43) switching gain and (48) Matignon."""

from __future__ import annotations

from typing import Any

import numpy as np

from cdprlab.control import FractionalSMC, parse_gain


def _controller_jacobians(exp):
    """(X, Xdot) -> (J, dJ/dt) of the controller's nominal model: the paper's constant J at the
    nominal pose with dJ/dt = 0, or the full J(X) (``controller.jacobian``)."""
    nominal = exp.robot
    if getattr(exp.controller, "jacobian", "constant") != "constant":
        return lambda X, Xd: (nominal.jacobian(X), nominal.jacobian_rate(X, Xd))
    J0 = nominal.jacobian(np.asarray(getattr(exp.controller, "nominal_pose", (0.0, 0.0, 0.0)), float))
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
    from cdprlab.dynamics import equivalent_model, forward_dynamics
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
    from cdprlab.dynamics import forward_dynamics

    exp = result.experiment
    nominal, true = exp.robot, exp.true_robot
    _, dyn_n = nominal.packed()
    _, dyn_t = true.packed()
    model_jacobians = _controller_jacobians(exp)
    m = nominal.cables
    zero_w = np.zeros(3)
    Meq, heq, h, qb, rhs = np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(m), np.empty(3)
    acc_true, acc_hat = np.empty(3), np.empty(3)
    worst = np.zeros(3)
    for X, Xd, u, w in zip(result.X, result.Xdot, result.u, result.disturbance, strict=True):
        u = np.ascontiguousarray(u)
        forward_dynamics(Xd, u, true.jacobian(X), true.jacobian_rate(X, Xd), dyn_t, w, acc_true, Meq, heq, h, qb, rhs)
        Jn, Jdn = model_jacobians(X, Xd)
        forward_dynamics(Xd, u, Jn, Jdn, dyn_n, zero_w, acc_hat, Meq, heq, h, qb, rhs)
        worst = np.maximum(worst, np.abs(acc_true - acc_hat))
    return {"x": float(worst[0]), "y": float(worst[1]), "phi": float(worst[2])}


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
    K = parse_gain(ctrl.K, "", "K")
    bound = uncertainty_bound(exp)
    delta_max = float(np.linalg.norm(list(bound.values())))
    lam_min_k = float(np.linalg.eigvalsh(K).min())
    sw: dict[str, Any] = {
        "lambda_min_K": lam_min_k,
        "delta_max_estimate": delta_max,
        "delta_per_axis": bound,
        "satisfied_estimate": lam_min_k > delta_max,
        "satisfied": lam_min_k > delta_max,
        "note": (
            "Delta estimated before the run along the desired path (model mismatch and disturbance at the "
            "desired motion; without the internal force and the switching term); Delta observed: the true "
            "plant's acceleration minus the nominal model's prediction for the applied torques, at every "
            "recorded sample of the run"
        ),
    }
    if result is not None and result.t.size:
        seen = observed_uncertainty(result)
        sw["delta_per_axis_observed"] = seen
        sw["delta_max_observed"] = float(np.linalg.norm(list(seen.values())))
        sw["satisfied"] = lam_min_k > sw["delta_max_observed"]
    conditions = {"switching_gain_43": sw, "matignon_48": ctrl.matignon()}
    if result is not None:
        result.info["paper_conditions"] = conditions
    return conditions
