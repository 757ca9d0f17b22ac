"""The paper's conditions: eq. (43) with the uncertainty estimated and observed, eq. (48)."""

from __future__ import annotations

import numpy as np

from cdprlab.checks import observed_uncertainty, paper_conditions
from cdprlab.experiment import load_experiment
from cdprlab.simulation import simulate

EXACT = {
    "uncertainty.mass_scale": 1.0,
    "uncertainty.inertia_scale": 1.0,
    "uncertainty.actuator_inertia_scale": 1.0,
    "uncertainty.actuator_damping_scale": 1.0,
    "simulation.duration": 2.0,
}


def test_observed_uncertainty_is_zero_for_the_exact_model():
    """Same robot, the controller's J = the plant's J(X), no disturbance: nothing is uncertain."""
    r = simulate(load_experiment("paper-case2", {**EXACT, "controller.jacobian": "full", "disturbance.type": "none"}))
    assert max(observed_uncertainty(r).values()) < 1e-9
    # the constant J of the paper is itself an uncertainty (the internal force is seen by J(X) only)
    r0 = simulate(load_experiment("paper-case2", {**EXACT, "disturbance.type": "none"}))
    assert max(observed_uncertainty(r0).values()) > 1e-3


def test_observed_uncertainty_of_a_pure_disturbance_is_its_acceleration():
    """Exact model and full J, a constant wrench only: Delta = M_eq^-1 w_d (eq. 20), M_eq from the robot."""
    w = np.array([2.0, -1.0, 0.05])
    exp = load_experiment(
        "paper-case2",
        {
            **EXACT,
            "controller.jacobian": "full",
            "disturbance.type": "step",
            "disturbance.step_time": 0.0,
            "disturbance.step_value": list(w),
        },
    )
    r = simulate(exp)
    got = observed_uncertainty(r)
    # at rest-like speeds M_eq = r M + (I_m / r) J^T J (eq. 15, no velocity terms); check the bound
    # |Delta_i| <= |M_eq^-1 w|_i over the poses visited, within the spread of M_eq along the path
    robot = exp.robot
    accs = []
    for X in r.X[:: max(1, len(r.X) // 50)]:
        J = robot.jacobian(X)
        Meq = robot.drum_radius * np.diag([robot.mass, robot.mass, robot.inertia]) + (
            robot.actuator_inertia / robot.drum_radius
        ) * (J.T @ J)
        accs.append(np.abs(np.linalg.solve(Meq, robot.drum_radius * w)))
    hi = np.max(accs, axis=0)
    lo = np.min(accs, axis=0)
    for i, axis in enumerate(("x", "y", "phi")):
        assert lo[i] * 0.99 <= got[axis] <= hi[i] * 1.01, (axis, got[axis], lo[i], hi[i])


def test_eq43_reports_both_estimates_and_uses_the_observed_one():
    r = simulate(load_experiment("paper-case2", {"simulation.duration": 2.0}))
    sw = paper_conditions(r.experiment, r)["switching_gain_43"]
    assert sw["satisfied"] == (sw["lambda_min_K"] > sw["delta_max_observed"])
    assert sw["satisfied_estimate"] == (sw["lambda_min_K"] > sw["delta_max_estimate"])
    before = paper_conditions(r.experiment)["switching_gain_43"]
    assert "delta_max_observed" not in before and before["satisfied"] == before["satisfied_estimate"]
    # more model error -> more observed uncertainty
    heavier = simulate(load_experiment("paper-case2", {"simulation.duration": 2.0, "uncertainty.mass_scale": 1.5}))
    assert (
        paper_conditions(heavier.experiment, heavier)["switching_gain_43"]["delta_max_observed"]
        > sw["delta_max_observed"]
    )
