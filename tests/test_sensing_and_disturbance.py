import numpy as np
import pytest

from cdprlab.disturbance import Disturbance
from cdprlab.disturbance import sample as sample_disturbance
from cdprlab.experiment import load_experiment
from cdprlab.simulation import simulate


def test_sinusoid_and_step_disturbance_of_the_paper_preset():
    exp = load_experiment("paper-case2")
    t = np.array([0.25, 4.0, 5.0, 7.3])
    w = sample_disturbance(exp.disturbance, t)
    expected = np.column_stack([3 * np.sin(np.pi * t) + 5.0 * (t >= 5), 3 * np.cos(np.pi * t), 0.1 * np.sin(np.pi * t)])
    np.testing.assert_allclose(w, expected, atol=1e-12)


def test_band_limited_random_disturbance_has_its_std_band_and_seed():
    d = Disturbance(type="random", random_std=(2.0, 1.0, 0.1), random_bandwidth=5.0)
    t = np.arange(0, 60, 1e-3)
    w = sample_disturbance(d, t, seed=3)
    np.testing.assert_allclose(w.std(axis=0), [2.0, 1.0, 0.1], rtol=0.05)
    spec = np.abs(np.fft.rfft(w[:, 0] - w[:, 0].mean())) ** 2
    f = np.fft.rfftfreq(t.size, 1e-3)
    assert spec[f > 10.0].sum() / spec.sum() < 0.01
    np.testing.assert_array_equal(w, sample_disturbance(d, t, seed=3))
    assert not np.allclose(w, sample_disturbance(d, t, seed=4))


def test_csv_disturbance_is_interpolated(tmp_path):
    f = tmp_path / "d.csv"
    f.write_text("t,fx,fy,mz\n0,0,0,0\n1,2,-2,0.1\n2,2,-2,0.1\n")
    exp = load_experiment("paper-hold", {"disturbance.type": "csv", "disturbance.file": str(f)})
    w = sample_disturbance(exp.disturbance, [0.5, 1.5, 3.0])
    np.testing.assert_allclose(w, [[1.0, -1.0, 0.05], [2.0, -2.0, 0.1], [0.0, 0.0, 0.0]], atol=1e-12)


def test_computation_delay_applies_the_previous_sample():
    base = {"simulation.duration": 1.0}
    now = simulate(load_experiment("paper-case2", base))
    late = simulate(load_experiment("paper-case2", {**base, "simulation.computation_delay": True}))
    np.testing.assert_array_equal(late.u[0], now.u[0])  # the first period holds u_0 (no torque-free start)
    np.testing.assert_array_equal(late.u[1], now.u[0])  # u computed at t_0 (same start state) applied at t_1
    assert late.counters["slack_samples"] == 0 and late.accumulators["tension_min"] > 0
    assert late.completed and late.metrics()["rmse"] > now.metrics()["rmse"] * 0.5


def test_measurement_noise_is_seeded():
    opts = {"simulation.duration": 1.0, "simulation.position_noise": 1e-4, "simulation.velocity_noise": 1e-3}
    a = simulate(load_experiment("paper-case2", opts))
    b = simulate(load_experiment("paper-case2", opts))
    c = simulate(load_experiment("paper-case2", {**opts, "simulation.seed": 1}))
    np.testing.assert_array_equal(a.u, b.u)
    assert not np.array_equal(a.u, c.u)
    clean = simulate(load_experiment("paper-case2", {"simulation.duration": 1.0}))
    assert a.metrics()["chattering"] != pytest.approx(clean.metrics()["chattering"])


def test_quantized_measurement_is_on_the_grid():
    """With a 1 mm pose resolution and the alpha = 1 surface, s_k - Lambda e_k is a difference of quantized poses."""
    q = 1e-3
    opts = {"simulation.duration": 0.5, "simulation.position_quantization": q, "trajectory.type": "point"}
    exp = load_experiment("paper-case1", {**opts, "simulation.initial_offset": [0.0123, 0.0, 0.0]})
    res = simulate(exp)
    # measured x at t_0 is round(0.0123 / q) q = 0.012, so e_x(0) = -0.012 and s_x(0) = Lambda e_x(0)
    assert res.s[0, 0] == pytest.approx(-10.0 * 0.012, abs=1e-12)


def test_disturbance_registry_states_its_types_and_refuses_the_wrong_robot_kind():
    import dataclasses

    from cdprlab.disturbance import DISTURBANCES, components, describe
    from cdprlab.errors import ConfigError

    keys = {f.name for f in dataclasses.fields(Disturbance)} - {"type"}
    assert keys == {k for cls in components().values() for k in describe(cls)["keys"]}  # the section is generated
    assert describe(DISTURBANCES["wrench"])["robots"] == ("spatial",)
    with pytest.raises(ConfigError, match="wrench") as err:
        load_experiment("ipanema3-helix", {"disturbance.type": "sinusoid"})
    assert err.value.key == "disturbance.type"
    with pytest.raises(ConfigError, match=", ".join(components())):
        load_experiment("paper-case2", {"disturbance.type": "sinusoid+gust"})
