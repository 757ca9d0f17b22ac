"""cdprlab.controller_for: a plain Python loop over the plant, stepping the controller, gives simulate()'s torques
(planar and spatial), and ``ctl.tensions`` are the plant's tensions when the controller's model is exact."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import cdprlab
from cdprlab.core.kernels import NCOUNT, drive
from cdprlab.experiment import load_experiment, start_pose
from cdprlab.models import model_for
from cdprlab.simulation import build_run, simulate

# the nominal model equal to the true plant: no [uncertainty], no disturbance wrench
EXACT = {
    "uncertainty.mass_scale": 1.0,
    "uncertainty.inertia_scale": 1.0,
    "uncertainty.actuator_inertia_scale": 1.0,
    "uncertainty.actuator_damping_scale": 1.0,
    "disturbance.type": "none",
}


def _resolve(path: str):
    module, _, name = path.partition(":")
    return getattr(importlib.import_module(module), name)


def python_loop(exp, ctl):
    """The plant of the experiment, advanced by RK4 in Python, under ctl.step's torques (ideal drives).

    Returns the applied torques and ``ctl.tensions`` at every control sample, (N + 1, m) each.
    """
    c = build_run(exp).components  # fresh plant, disturbance and integrator arrays
    plant, dist, integ = c["plant"].data, c["disturbance"].data, c["integrator"].data
    plant_rhs = _resolve(c["plant"].steps["plant_rhs"])
    plant_post = _resolve(c["plant"].steps["plant_post"])
    wrench = _resolve(c["disturbance"].steps["wrench"])
    stage = _resolve(c["integrator"].steps["integrate_stage"])
    update = _resolve(c["integrator"].steps["integrate_update"])
    sim = exp.simulation
    dt, N, m = sim.dt, sim.n_steps, exp.robot.cables
    assert sim.substeps == 1
    drives = c["drives"].data
    model = model_for(exp.robot)
    y = model.initial_state(np.asarray(start_pose(exp), float))
    K, ystage = integ[0], integ[1]
    w, ua = np.empty(model.dof), np.empty(m)
    events, counters = np.zeros((100, 4)), np.zeros(NCOUNT)
    torques, tensions = np.empty((N + 1, m)), np.empty((N + 1, m))
    size = ctl.measurement.shape[0]
    for k in range(N + 1):
        t = k * dt
        ctl.measurement[:] = y[:size]  # the true state, as the loop's true-state sensor without noise
        u = ctl.step(t)
        drive(drives, k, t, u, ua, events, counters)  # the loop's own drive kernel (saturation)
        torques[k] = ua
        tensions[k] = ctl.tensions
        if k == N:
            break
        wrench(dist, t, w)
        plant_rhs(y, ua, w, plant, K[0])
        for i in range(1, 4):
            ti = stage(integ, i, y, dt, t)
            wrench(dist, ti, w)
            plant_rhs(ystage, ua, w, plant, K[i])
        update(integ, y, dt)
        plant_post(y, plant)
    return torques, tensions


def test_stepping_reproduces_simulate_for_paper_case2():
    exp = load_experiment("paper-case2", {"simulation.duration": 1.0})
    result = simulate(exp)
    ctl = cdprlab.controller_for(exp)
    torques, tensions = python_loop(exp, ctl)
    assert torques.shape == result.u.shape
    scale = np.abs(result.u).max()
    assert np.max(np.abs(torques - result.u)) <= 1e-12 * scale
    # the model is 20 % light, so its tensions are not the plant's; but they are what the allocator
    # was asked for: at or above t_min + margin on every (feasible) step
    assert result.counters["infeasible_steps"] == 0
    low = exp.robot.tension_min + exp.allocation.margin
    assert tensions.min() >= low - 1e-9 * np.abs(tensions).max()
    assert np.any(np.isclose(tensions.min(axis=1), low, rtol=0.0, atol=1e-9))  # min-tension: one cable on it
    assert np.max(np.abs(tensions - result.tension)) > 1e-3 * np.abs(result.tension).max()  # model error shows


@pytest.mark.parametrize(
    ("preset", "extra", "duration"),
    [("paper-case2", {"controller.jacobian": "full"}, 1.0), ("ipanema3-helix", {}, 0.5)],
    ids=["paper-case2", "ipanema3-helix"],
)
def test_tensions_are_the_plants_with_an_exact_model(preset, extra, duration):
    """With nominal model = plant, ideal drives and the true state, eq. (13) of the model at the model's
    acceleration is the plant's eq. (13) at its own: ctl.tensions equal the tensions simulate() records."""
    exp = load_experiment(preset, {**EXACT, **extra, "simulation.duration": duration})
    result = simulate(exp)
    ctl = cdprlab.controller_for(exp)
    torques, tensions = python_loop(exp, ctl)
    assert np.max(np.abs(torques - result.u)) <= 1e-12 * np.abs(result.u).max()
    assert np.max(np.abs(tensions - result.tension)) <= 1e-12 * np.abs(result.tension).max()


def test_stepping_reproduces_simulate_for_ipanema3_helix():
    """The spatial controller (FO-SMC, 8 cables, QP allocation) on a 20 % heavier plant, stepped from Python."""
    exp = load_experiment("ipanema3-helix", {"simulation.duration": 0.5})
    result = simulate(exp)
    ctl = cdprlab.controller_for(exp)
    assert ctl.measurement.shape == (13,) and ctl.u.shape == (8,) and ctl.tensions.shape == (8,)
    torques, _ = python_loop(exp, ctl)
    assert np.max(np.abs(torques - result.u)) <= 1e-12 * np.abs(result.u).max()


def test_measurement_is_checked():
    ctl = cdprlab.controller_for(load_experiment("paper-case2", {"simulation.duration": 0.01}))
    with pytest.raises(ValueError, match="float64"):
        ctl.step(0.0, np.zeros(6, dtype=np.float32))
    with pytest.raises(ValueError, match="shape"):
        ctl.step(0.0, np.zeros(5))
