import numpy as np
import pytest

from cdprlab.experiment import load_experiment
from cdprlab.simulation import simulate
from cdprlab.trajectory import sample


def hand_written_integer_smc(exp, res):
    """Eqs. (52)-(54) written out with NumPy from the recorded states:
    s_k = (e_k - e_(k-1))/dt + Lambda e_k,  v_k = M_eq (Xdd_d + Lambda edot_k + K sgn(s_k)) + h_eq,
    with the constant Jacobian J0 and dJ/dt = 0 of the paper's controller model."""
    robot = exp.robot
    J0 = robot.jacobian(np.zeros(3))
    r, Im, D = robot.drum_radius, robot.actuator_inertia, robot.actuator_damping
    Meq = r * np.diag([robot.mass, robot.mass, robot.inertia]) + Im / r * J0.T @ J0
    G = -robot.mass * np.array([*robot.gravity, 0.0])
    Lam = np.diag(exp.controller.Lambda)
    K = np.diag(exp.controller.K)
    dt = exp.simulation.dt
    xdd_d = sample(exp.trajectory, res.t)[:, 6:9]
    e = res.Xd - res.X
    edot = res.Xd_dot - res.Xdot
    v = np.empty_like(e)
    s = np.empty_like(e)
    for k in range(len(res.t)):
        de = (e[k] - e[k - 1]) / dt if k > 0 else np.zeros(3)
        s[k] = de + Lam @ e[k]
        heq = r * G + J0.T @ (D / r * (J0 @ res.Xdot[k]))
        v[k] = Meq @ (xdd_d[k] + Lam @ edot[k] + K @ np.sign(s[k])) + heq
    return s, v, J0


@pytest.mark.parametrize("switching", ["sign", "sat"])
def test_alpha_one_is_the_integer_smc_step_for_step(switching):
    exp = load_experiment("paper-case1", {"simulation.duration": 2.0, "controller.switching": switching})
    res = simulate(exp)
    assert res.completed and res.counters["saturated_steps"] == 0
    s, v, J0 = hand_written_integer_smc(exp, res)
    np.testing.assert_allclose(res.s, s, rtol=1e-9, atol=1e-12)
    if switching == "sign":
        np.testing.assert_allclose(res.u @ J0, v, rtol=1e-9, atol=1e-9)  # J0^T u = v (eq. 24)


def test_exact_model_reaches_the_boundary_layer_then_the_error_decays():
    exp = load_experiment(
        "paper-case2",
        {
            "disturbance.type": "none",
            "uncertainty.mass_scale": 1.0,
            "uncertainty.inertia_scale": 1.0,
            "uncertainty.actuator_inertia_scale": 1.0,
            "uncertainty.actuator_damping_scale": 1.0,
            "controller.switching": "sat",
            "controller.jacobian": "full",
            "simulation.duration": 6.0,
        },
    )
    res = simulate(exp)
    phi = exp.controller.boundary_layer
    inside = np.all(np.abs(res.s) < phi, axis=1)
    first = np.argmax(inside)
    assert inside[first] and np.all(inside[first:]), "s enters the boundary layer and stays"
    rho = np.hypot(*(res.Xd[:, :2] - res.X[:, :2]).T)
    late = rho[res.t > 4.0]
    assert late.max() < 0.05 * rho[first]
    assert rho[-1] < 0.8 * late[0]  # still decaying (the fractional surface has a slow t^-alpha tail)


def test_controller_never_sees_the_true_plant():
    """Two runs that differ only in the true plant: the first control sample (same measurement)
    is identical, the motion afterwards is not."""
    a = simulate(load_experiment("paper-case2", {"simulation.duration": 0.5}))
    b = simulate(load_experiment("paper-case2", {"simulation.duration": 0.5, "uncertainty.mass_scale": 1.5}))
    np.testing.assert_array_equal(a.u[0], b.u[0])
    assert np.abs(a.X[-1] - b.X[-1]).max() > 1e-6


def test_computed_torque_steady_state_error_matches_the_analytic_offset():
    """Held at a point with a 20 % heavier plant, computed torque (no integral action) settles where
    M_eq_hat Kp e = r (m_true - m_hat) g, the gravity mismatch (full-J model, so J is exact)."""
    exp = load_experiment(
        "paper-hold",
        {"controller.type": "computed-torque", "controller.jacobian": "full", "uncertainty.mass_scale": 1.2,
         "simulation.duration": 8.0},
    )  # fmt: skip
    res = simulate(exp)
    robot = exp.robot
    X = res.X[-1]
    J = robot.jacobian(X)
    r, Im = robot.drum_radius, robot.actuator_inertia
    Meq = r * np.diag([robot.mass, robot.mass, robot.inertia]) + Im / r * J.T @ J
    dG = np.array([0.0, 0.2 * robot.mass * 9.8, 0.0])
    e_expected = np.linalg.solve(Meq * 50.0, r * dG)
    np.testing.assert_allclose(res.error[-1], e_expected, rtol=1e-6, atol=1e-9)
    assert abs(e_expected[1]) > 0.01  # a real offset, not a trivially small one


@pytest.mark.parametrize("kind", ["pid", "super-twisting"])
def test_baselines_track_the_circle(kind):
    res = simulate(load_experiment("paper-case2", {"controller.type": kind, "simulation.duration": 6.0}))
    assert res.completed
    m = res.metrics()
    assert m["rmse"] < 0.01, m
    assert res.counters["slack_samples"] == 0


def test_paper_presets_track_with_tensions_inside_the_bounds():
    for name in ("paper-case1", "paper-case2"):
        res = simulate(load_experiment(name))
        m = res.metrics()
        assert res.completed
        assert m["rmse"] < 5e-3 and np.abs(res.error[res.t > 2, :2]).max() < 5e-3
        assert m["tension_min"] >= res.experiment.robot.tension_min
        assert m["tension_max"] <= res.experiment.robot.tension_max
        assert res.counters["infeasible_steps"] == 0


def test_slack_is_recorded_not_hidden():
    """Allocating with no margin for a plant 60 % heavier and a large disturbance: true tensions drop below t_min."""
    res = simulate(
        load_experiment(
            "paper-case2",
            {"allocation.margin": 0.0, "uncertainty.mass_scale": 1.6, "disturbance.amplitude": [15.0, 15.0, 0.5]},
        )
    )
    slack = [e for e in res.events if e["kind"] == "slack"]
    assert res.counters["slack_samples"] > 0 and slack
    assert all(e["value"] < res.experiment.robot.tension_min for e in slack)
    assert res.tension.min() < res.experiment.robot.tension_min  # the recorded series is not clipped


def test_stop_on_slack_ends_the_run_and_keeps_the_data():
    res = simulate(
        load_experiment(
            "paper-case2",
            {"allocation.margin": 0.0, "uncertainty.mass_scale": 1.6, "disturbance.amplitude": [15.0, 15.0, 0.5],
             "simulation.stop_on_slack": True},
        )
    )  # fmt: skip
    assert res.status == "stopped on slack"
    assert 0 < len(res.t) < 10001
    assert "cable" in res.message


def test_loop_accumulators_equal_metrics_from_the_full_series():
    res = simulate(load_experiment("paper-case2", {"simulation.duration": 3.0}))
    m = res.metrics()
    rho = np.hypot(*(res.Xd[:, :2] - res.X[:, :2]).T)
    dt = res.experiment.simulation.dt
    assert m["ise"] == pytest.approx(np.sum(rho**2) * dt, rel=1e-12)
    assert m["itae"] == pytest.approx(np.sum(res.t * rho) * dt, rel=1e-12)
    assert m["chattering"] == pytest.approx(np.abs(np.diff(res.u, axis=0)).sum(), rel=1e-12)
    assert m["tension_min"] == pytest.approx(res.tension.min(), rel=1e-14)
    dec = simulate(load_experiment("paper-case2", {"simulation.duration": 3.0, "simulation.record_every": 10}))
    md = dec.metrics()
    assert len(dec.t) == 301
    for key in ("rmse", "ise", "itae", "chattering", "tension_min"):
        assert md[key] == pytest.approx(m[key], rel=1e-12)


def test_per_axis_maxima_and_an_unresolvable_cutoff():
    res = simulate(load_experiment("paper-case2", {"simulation.duration": 1.0}))
    m = res.metrics()
    e = res.Xd - res.X
    for i, axis in enumerate(("x", "y", "phi")):
        assert m[f"max_error_{axis}"] == np.abs(e[:, i]).max()
    # the norm of the per-axis maxima bounds the largest position error from above
    assert m["max_error"] <= np.hypot(m["max_error_x"], m["max_error_y"]) + 1e-15
    # recording every 40th sample of 1 kHz: Nyquist 12.5 Hz < the 15 Hz cut-off -> undefined, not 0
    coarse = simulate(load_experiment("paper-case2", {"simulation.duration": 1.0, "simulation.record_every": 40}))
    assert np.isnan(coarse.metrics()["hf_share"])
    assert 0.0 < m["hf_share"] < 1.0


def test_hf_share_of_two_tones_is_their_power_ratio():
    """Analytic: a 5 Hz tone of amplitude 1 and a 100 Hz tone of 0.3 -> share 0.09 / 1.09 above 15 Hz."""
    from cdprlab.metrics import hf_share

    dt = 1e-3
    t = np.arange(10001) * dt
    u = np.column_stack([np.sin(2 * np.pi * 5 * t) + 0.3 * np.sin(2 * np.pi * 100 * t + 0.4), 2.0 + 0 * t])
    expected = 0.09 / 1.09  # the constant second drive has no power once its mean is removed
    assert hf_share(u, dt, 15.0) == pytest.approx(expected, abs=2e-3)
    assert hf_share(u, dt, 150.0) == pytest.approx(0.0, abs=2e-3)
    assert hf_share(u, dt, 2.0) == pytest.approx(1.0, abs=2e-3)


def test_series_metrics_equal_their_numpy_definitions():
    res = simulate(load_experiment("paper-case2", {"simulation.duration": 3.0}))
    m = res.metrics()
    rho = np.hypot(*(res.Xd[:, :2] - res.X[:, :2]).T)
    late = res.t >= min(2.0, 0.5 * res.t.size * 1e-3)  # after 2 s, or the second half of the 3001 samples
    assert m["max_error_tracking"] == rho[late].max()
    assert m["rmse_tracking"] == pytest.approx(np.sqrt(np.mean(rho[late] ** 2)), rel=1e-13)
    above = np.nonzero(rho >= 1e-3)[0]
    assert m["settling_time"] == res.t[above[-1] + 1]
    assert res.metrics(["rmse", "hf_share"]) == {"rmse": m["rmse"], "hf_share": m["hf_share"]}
