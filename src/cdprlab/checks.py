"""The paper's conditions, checked for an experiment: (43) switching gain and (48) Matignon."""

from __future__ import annotations

from typing import Any

import numpy as np

from cdprlab.control import FractionalSMC, parse_gain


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
    geom_n, dyn_n = nominal.packed()
    geom_t, dyn_t = true.packed()
    constant = getattr(exp.controller, "jacobian", "constant") == "constant"
    pose = np.asarray(getattr(exp.controller, "nominal_pose", (0.0, 0.0, 0.0)))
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
        Jn = nominal.jacobian(pose if constant else X)
        Jdn = np.zeros((m, 3)) if constant else nominal.jacobian_rate(X, Xd)
        equivalent_model(Xd, Jn, Jdn, dyn_n, np.zeros(3), Meq, heq, h, qb)
        v = Meq @ Xdd + heq
        u = Jn @ np.linalg.solve(Jn.T @ Jn, v)  # (J^T)^+ v; the internal force does not change J^T u
        Jt = true.jacobian(X)
        Jdt = true.jacobian_rate(X, Xd)
        forward_dynamics(Xd, u, Jt, Jdt, dyn_t, w, acc, Meq, heq, h, qb, rhs)
        worst = np.maximum(worst, np.abs(acc - Xdd))
    return {"x": float(worst[0]), "y": float(worst[1]), "phi": float(worst[2])}


def paper_conditions(exp) -> dict[str, Any]:
    """Eq. (43) against the estimated bound and eq. (48), for the fractional SMC; {} otherwise."""
    ctrl = exp.controller
    if not isinstance(ctrl, FractionalSMC):
        return {}
    K = parse_gain(ctrl.K, "", "K")
    bound = uncertainty_bound(exp)
    delta_max = float(np.linalg.norm(list(bound.values())))
    lam_min_k = float(np.linalg.eigvalsh(K).min())
    return {
        "switching_gain_43": {
            "lambda_min_K": lam_min_k,
            "delta_max_estimate": delta_max,
            "delta_per_axis": bound,
            "satisfied": lam_min_k > delta_max,
            "note": "Delta estimated along the desired path from the model mismatch and the disturbance",
        },
        "matignon_48": ctrl.matignon(),
    }
