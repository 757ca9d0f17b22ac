"""The cable plants of cdprlab.cable_plant against things they do not compute themselves.

Energy (platform kinetic + gravity + strain energy from the library's own geometry) with the drums
locked, integrated by scipy's DOP853: conserved with c = 0, and with c > 0 it falls by the integral
of sum c L'^2 (L' = J(X) Xdot from the robot's public Jacobian, accumulated by the ODE solver as an
extra state). The EA -> large limit against the ideal-cable loop; w -> 0 of the catenary against
the elastic cable; slack events against the recorded tensions.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cdprlab import cable_plant as cp
from cdprlab.errors import ConfigError
from cdprlab.experiment import load_experiment
from cdprlab.models.spatial import platform_terms
from cdprlab.robot import load_robot


class _Sim:
    dt = 1e-3
    substeps = 1
    plant_rate = 0.0
    control_rate = 1000.0


def _energy(robot, L0, EA, y):
    geom, dyn = robot.packed()
    X = y[:7] / np.r_[1.0, 1.0, 1.0, np.full(4, np.linalg.norm(y[3:7]))]
    Mp, R = platform_terms(dyn, X)
    v = y[7:13]
    g = np.asarray(robot.gravity)
    pot = -robot.mass * g @ (X[:3] + R @ np.asarray(robot.center_of_mass))
    e = np.maximum(robot.cable_lengths(X) - L0, 0.0)
    return 0.5 * v @ Mp @ v + pot + np.sum(EA / (2 * L0) * e**2)


def _locked_run(damping: float, v0, T=0.5):
    robot = load_robot("ipanema3")
    settings = cp.CableSettings("elastic", EA=2e5, damping=damping)
    X0 = np.asarray(robot.home, float)
    built = cp.build_cable_plant(robot, settings, X0, _Sim(), lock_drums=True)
    L0 = built.info["L0_ref"]
    m = robot.cables
    y0 = built.info["initial_state"].copy()
    y0[7:13] = v0

    def f(t, z):
        y = z[:-1]
        dy, _ = cp.plant_derivative(built, y, np.zeros(m))
        Ld = robot.jacobian(y[:7] / np.r_[1, 1, 1, np.full(4, np.linalg.norm(y[3:7]))]) @ y[7:13]
        return np.r_[dy, damping * Ld @ Ld]

    sol = solve_ivp(f, (0.0, T), np.r_[y0, 0.0], method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True)
    assert sol.success
    yT = sol.y[:-1, -1]
    E0, ET = _energy(robot, L0, 2e5, y0), _energy(robot, L0, 2e5, yT)
    _, tau = cp.plant_derivative(built, yT, np.zeros(m))
    return E0, ET, sol.y[-1, -1], sol, built


def test_energy_conserved_with_locked_drums_and_no_damping():
    v0 = np.array([0.05, -0.03, 0.04, 0.02, -0.01, 0.03])
    E0, ET, _, sol, built = _locked_run(0.0, v0)
    kin = 0.5 * v0 @ platform_terms(load_robot("ipanema3").packed()[1], built.info["initial_state"][:7])[0] @ v0
    # the strain, gravity and kinetic energy trade places (kin is ~0.05 J) and the sum stays
    assert abs(ET - E0) < 1e-7 * kin + 1e-9
    # the platform did move: the test is not of a system at rest
    assert np.abs(sol.y[7:13, -1] - v0).max() > 1e-3


def test_damping_dissipates_the_integral_of_c_Ldot_squared():
    v0 = 0.2 * np.array([0.05, -0.03, 0.04, 0.02, -0.01, 0.03])  # small: the dashpots never push a cable slack
    c = 100.0
    E0, ET, dissipated, sol, built = _locked_run(c, v0)
    assert dissipated > 1e-3 * abs(E0 - ET)  # the dissipation is not negligible
    # no cable went slack (then the dashpot is engaged all the time and dE/dt = -c sum L'^2 exactly)
    m = 8
    for y in sol.y[:-1, :: max(1, sol.y.shape[1] // 50)].T:
        _, tau = cp.plant_derivative(built, y, np.zeros(m))
        assert tau.min() > 0
    assert ET - E0 == pytest.approx(-dissipated, rel=1e-6)


def _run(over: dict, name="ipanema3-helix"):
    from cdprlab.simulation import simulate

    return simulate(load_experiment(name, over))


def test_elastic_with_large_EA_reproduces_the_ideal_plant():
    base = {"simulation.duration": 1.0, "simulation.plant_substeps": 16}
    ideal = _run(base)
    devs = {}
    for EA in (1e9, 1e10):
        r = _run({**base, "cables.model": "elastic", "cables.EA": EA})
        assert r.completed and len(r.t) == len(ideal.t)
        devs[EA] = np.abs(r.X[:, :3] - ideal.X[:, :3]).max()
    # EA = 1e10 N: within 1e-7 m of the ideal-cable plant over 1 s of the helix, and closer than at 1e9
    assert devs[1e10] < 1e-7
    assert devs[1e10] < devs[1e9]


def test_a_step_rk4_cannot_integrate_is_refused_with_the_substeps_that_work():
    with pytest.raises(ConfigError) as err:
        from cdprlab.simulation import build_run

        build_run(load_experiment("ipanema3-helix", {"cables.model": "elastic", "cables.EA": 1e10}))
    assert err.value.key == "simulation.plant_substeps"
    need = int(str(err.value).split("plant_substeps = ")[1].split()[0])
    # the number offered works, one fewer does not
    from cdprlab.simulation import build_run

    build_run(
        load_experiment(
            "ipanema3-helix", {"cables.model": "elastic", "cables.EA": 1e10, "simulation.plant_substeps": need}
        )
    )
    with pytest.raises(ConfigError):
        build_run(
            load_experiment(
                "ipanema3-helix", {"cables.model": "elastic", "cables.EA": 1e10, "simulation.plant_substeps": need - 1}
            )
        )


@pytest.mark.parametrize(
    ("table", "key"),
    [
        ({"model": "stretchy"}, "cables.model"),
        ({"model": "elastic"}, "cables.EA"),
        ({"model": "elastic", "EA": -1.0}, "cables.EA"),
        ({"model": "elastic", "EA": 1e5, "colour": "red"}, "cables.colour"),
        ({"model": "catenary", "EA": 1e5}, "cables.mass_per_length"),
        ({"model": "hefty"}, "cables.mass_per_length"),
        ({"model": "elastic", "E": 1e9, "diameter": -0.004}, "cables.diameter"),
    ],
)
def test_bad_cables_tables_name_the_key(table, key):
    with pytest.raises(ConfigError) as err:
        load_experiment("ipanema3-helix", {f"cables.{k}": v for k, v in table.items()})
    assert err.value.key == key


def test_material_from_E_and_diameter_and_the_resolved_table_rereads():
    exp = load_experiment("ipanema3-helix", {"cables.model": "elastic", "cables.E": 12e9, "cables.diameter": 0.006})
    assert exp.cables.EA == pytest.approx(12e9 * np.pi * 0.003**2, rel=1e-12)
    # an override of the cables alone (what a study does) keeps the rest and re-validates
    stiffer = exp.with_overrides({"cables.EA": 2 * exp.cables.EA})
    assert stiffer.cables.EA == 2 * exp.cables.EA and stiffer.cables.model == "elastic"
    with pytest.raises(ConfigError) as err:
        exp.with_overrides({"cables.EA": -1.0})
    assert err.value.key == "cables.EA"
    # the existing presets have no cable model: their resolved mapping is unchanged
    assert "cables" not in load_experiment("ipanema3-helix").to_mapping()


def _built(model: str, **kw):
    robot = load_robot("ipanema3")
    settings = cp.CableSettings(model, **kw)
    return robot, cp.build_cable_plant(robot, settings, np.asarray(robot.home, float), _Sim())


def test_catenary_with_vanishing_weight_reproduces_the_elastic_plant():
    rng = np.random.default_rng(3)
    robot, el = _built("elastic", EA=2e5)
    for rho in (1e-6, 1e-9):
        _, cat = _built("catenary", EA=2e5, mass_per_length=rho)
        # the same unstrained lengths at the start (to the sag's O(w) change of the length)
        assert np.allclose(cat.info["L0_ref"], el.info["L0_ref"], rtol=0, atol=1e-4 * rho / 1e-6 + 1e-12)
    for _ in range(5):
        y = el.info["initial_state"].copy()
        y[:3] += rng.uniform(-2e-4, 2e-4, 3)  # within the cables' pretension stretch (~0.5 mm)
        y[7:13] = rng.uniform(-0.1, 0.1, 6)
        y[13:21] = rng.uniform(-2e-5, 2e-5, 8)
        y[21:29] = rng.uniform(-0.1, 0.1, 8)
        # the catenary plant's drums start from its own lengths: give both the elastic lengths
        cat.data[2][2] = el.info["L0_ref"]
        u = rng.uniform(-5, 0, 8)
        dy_e, tau_e = cp.plant_derivative(el, y, u)
        dy_c, tau_c = cp.plant_derivative(cat, y, u)
        assert tau_e.min() > 0
        # w = rho g ~ 1e-8 N/m: the end forces differ by O(w L) ~ 1e-7 N
        assert np.abs(tau_c - tau_e).max() < 1e-6
        assert np.abs(dy_c - dy_e).max() < 1e-6 * np.abs(dy_e).max()


def test_hefty_plant_is_the_ideal_plant_with_half_the_cable_weight_at_the_platform():
    from cdprlab.models.spatial import plant_derivative

    robot, he = _built("hefty", mass_per_length=0.5)
    geom, dyn = robot.packed()
    y = he.info["initial_state"].copy()
    y[7:13] = [0.1, -0.05, 0.02, 0.1, 0.0, -0.1]
    u = np.full(8, -2.0)
    dy_h, tau_h = cp.plant_derivative(he, y, u)
    # the same cable weights as an external wrench on the ideal plant (computed here from the geometry)
    B = robot.platform_points(y[:7])
    L = robot.cable_lengths(y[:7])
    f = -0.5 * 0.5 * 9.81 * L[:, None] * np.array([0.0, 0.0, 1.0])
    w = np.r_[f.sum(0), np.cross(B - y[:3], f).sum(0)]
    dy_i, tau_i = plant_derivative(geom, dyn, y, u, w)
    assert np.allclose(dy_h, dy_i, rtol=1e-12, atol=1e-12)
    assert np.allclose(tau_h, tau_i, rtol=1e-12, atol=1e-9)


def test_slack_events_cover_exactly_the_zero_tension_steps():
    from cdprlab.simulation import simulate

    # elastic Dyneema under the nominal FO-SMC gains: cables go slack within the first 0.1 s
    exp = load_experiment(
        "ipanema3-helix",
        {"simulation.duration": 0.3, "cables.model": "elastic", "cables.preset": "dyneema-6mm"},
    )
    r = simulate(exp)
    slack = [e for e in r.events if e["kind"] == "cable-slack"]
    assert slack, "the run was expected to slacken a cable"
    dt = exp.simulation.dt
    covered = np.zeros(r.tension.shape, dtype=bool)
    for e in slack:
        assert e["value"] > 0
        k0 = int(round(e["t"] / dt))
        k1 = int(round((e["t"] + e["value"]) / dt))
        covered[k0:k1, e["cable"] - 1] = True
    # one plant step per control period here: the intervals are exactly the recorded zero tensions
    assert np.array_equal(covered, r.tension == 0.0)
    # and every such interval also shows in the loop's slack events (tension below t_min)
    assert any(e["kind"] == "slack" for e in r.events)


def test_catenary_plant_conserves_energy_with_locked_drums():
    from test_cables_models import cable_energy  # strain + weight energy of one hanging cable (quadrature)

    robot = load_robot("cogiro")
    rho = 0.064
    built = cp.build_cable_plant(
        robot, cp.CableSettings("catenary", EA=2e5, mass_per_length=rho), np.asarray(robot.home, float), _Sim(),
        lock_drums=True,
    )  # fmt: skip
    L0 = built.info["L0_ref"]
    a = np.asarray(robot.anchors, float)
    w = rho * 9.81
    y0 = built.info["initial_state"].copy()
    y0[7:13] = [0.03, -0.02, 0.02, 0.01, -0.01, 0.02]

    def energy(y):
        X = y[:7] / np.r_[1.0, 1.0, 1.0, np.full(4, np.linalg.norm(y[3:7]))]
        Mp, R = platform_terms(robot.packed()[1], X)
        pot = -robot.mass * np.asarray(robot.gravity) @ (X[:3] + R @ np.asarray(robot.center_of_mass))
        B = robot.platform_points(X)
        cables = sum(cable_energy(a[i], B[i], L0[i], 2e5, w) for i in range(robot.cables))
        return 0.5 * y[7:13] @ Mp @ y[7:13] + pot + cables

    sol = solve_ivp(
        lambda t, y: cp.plant_derivative(built, y, np.zeros(8))[0], (0.0, 0.3), y0, method="DOP853",
        rtol=1e-11, atol=1e-12,
    )  # fmt: skip
    assert sol.success
    kin = 0.5 * y0[7:13] @ platform_terms(robot.packed()[1], y0[:7])[0] @ y0[7:13]
    assert abs(energy(sol.y[:, -1]) - energy(y0)) < 1e-6 * kin
    assert np.abs(sol.y[7:13, -1] - y0[7:13]).max() > 1e-3  # it moved
