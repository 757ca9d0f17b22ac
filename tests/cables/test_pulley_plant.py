"""The true plant through swivel pulleys against things it does not compute itself: energy with locked
drums (scipy's DOP853, the strain energy from the robot's public total lengths), the EA -> large limit of
the elastic cable against the rigid plant with pulleys, the catenary's w -> 0 limit against the elastic
cable, and radius -> 0 against the point-anchor plants."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cdprlab import cable_plant as cp
from cdprlab.experiment import load_experiment
from cdprlab.models.spatial import ACT_DAMPING, ACT_INERTIA, plant_derivative, platform_terms
from cdprlab.robot import Pulleys, load_robot

RNG = np.random.default_rng(5)


class _Sim:
    dt = 1e-3
    substeps = 1
    plant_rate = 0.0
    control_rate = 1000.0


def _tilted(radius=0.1):
    """ipanema3 with pulleys whose axes are tilted (every term of the geometry is exercised)."""
    robot = load_robot("ipanema3-pulleys")
    ax = np.array([0.0, 0.0, 1.0]) + RNG.uniform(-0.3, 0.3, (8, 3))
    ax /= np.linalg.norm(ax, axis=1, keepdims=True)
    return robot.replace(pulleys=Pulleys((radius,) * 8, tuple(map(tuple, ax))))


def test_energy_conserved_with_pulleys_locked_drums_and_no_damping():
    robot = _tilted()
    EA = 2e5
    X0 = np.asarray(robot.home, float)
    built = cp.build_cable_plant(robot, cp.CableSettings("elastic", EA=EA), X0, _Sim(), lock_drums=True)
    L0 = built.info["L0_ref"]
    v0 = np.array([0.05, -0.03, 0.04, 0.02, -0.01, 0.03])
    y0 = built.info["initial_state"].copy()
    y0[7:13] = v0
    dyn = robot.packed()[1]

    def energy(y):
        X = y[:7] / np.r_[1.0, 1.0, 1.0, np.full(4, np.linalg.norm(y[3:7]))]
        Mp, R = platform_terms(dyn, X)
        pot = -robot.mass * np.asarray(robot.gravity) @ (X[:3] + R @ np.asarray(robot.center_of_mass))
        e = np.maximum(robot.cable_lengths(X) - L0, 0.0)  # the total length r beta + L_free
        return 0.5 * y[7:13] @ Mp @ y[7:13] + pot + np.sum(EA / (2 * L0) * e**2)

    sol = solve_ivp(
        lambda t, y: cp.plant_derivative(built, y, np.zeros(8))[0], (0.0, 0.5), y0, method="DOP853",
        rtol=1e-11, atol=1e-12,
    )  # fmt: skip
    assert sol.success
    kin = 0.5 * v0 @ platform_terms(dyn, X0)[0] @ v0
    assert abs(energy(sol.y[:, -1]) - energy(y0)) < 1e-7 * kin
    assert np.abs(sol.y[7:13, -1] - v0).max() > 1e-3  # it moved
    # and the point-anchor strain energy is NOT conserved by this plant (the test can tell them apart)
    point = robot.point_anchor()

    def energy_point(y):
        X = y[:7] / np.r_[1.0, 1.0, 1.0, np.full(4, np.linalg.norm(y[3:7]))]
        e = point.cable_lengths(X) - (robot.cable_lengths(X) - np.maximum(robot.cable_lengths(X) - L0, 0.0))
        return (
            energy(y)
            - np.sum(EA / (2 * L0) * np.maximum(robot.cable_lengths(X) - L0, 0.0) ** 2)
            + np.sum(EA / (2 * L0) * np.maximum(e, 0.0) ** 2)
        )

    assert abs(energy_point(sol.y[:, -1]) - energy_point(y0)) > 1e-4 * kin


def _run(over, name="ipanema3-pulleys"):
    from cdprlab.simulation import simulate

    return simulate(load_experiment(name, over))


def test_elastic_with_large_EA_through_pulleys_approaches_the_rigid_plant_with_pulleys():
    base = {"simulation.duration": 1.0, "simulation.plant_substeps": 16}
    rigid = _run({**base, "cables.model": "ideal"})
    assert rigid.completed and rigid.info["cable_model"] == "ideal"
    devs = {}
    for EA in (1e9, 1e10):
        r = _run({**base, "cables.model": "elastic", "cables.EA": EA, "cables.damping": 0.0})
        assert r.completed and len(r.t) == len(rigid.t)
        devs[EA] = np.abs(r.X[:, :3] - rigid.X[:, :3]).max()
    assert devs[1e10] < 1e-7
    assert devs[1e10] < devs[1e9]
    # the pulleys do change the rigid run (so the limit is not the point-anchor plant's)
    point = _run({**base, "robot.base": "ipanema3", "cables.model": "elastic", "cables.EA": 1e10, "cables.damping": 0})
    assert np.abs(point.X[:, :3] - rigid.X[:, :3]).max() > 100 * devs[1e10]


def test_hefty_through_pulleys_is_the_rigid_plant_with_half_the_free_span_weight():
    robot = _tilted()
    X0 = np.asarray(robot.home, float)
    he = cp.build_cable_plant(robot, cp.CableSettings("hefty", mass_per_length=0.5), X0, _Sim())
    ri = cp.build_cable_plant(robot, cp.IDEAL, X0, _Sim())
    y = np.r_[X0, 0.1, -0.05, 0.02, 0.1, 0.0, -0.1]
    u = np.full(8, -2.0)
    k = robot.pulley_kinematics(X0)
    B = robot.platform_points(X0)
    f = -0.5 * 0.5 * 9.81 * k.free_lengths[:, None] * np.array([0.0, 0.0, 1.0])
    w = np.r_[f.sum(0), np.cross(B - X0[:3], f).sum(0)]
    dy_h, tau_h = cp.plant_derivative(he, y, u)
    dy_r, tau_r = cp.plant_derivative(ri, y, u, w)
    assert np.allclose(dy_h, dy_r, rtol=1e-12, atol=1e-12)
    assert np.allclose(tau_h, tau_r, rtol=1e-12, atol=1e-9)


def test_rigid_plant_through_pulleys_satisfies_the_drum_equation_along_the_total_length():
    # eq. 13 with L'' from finite differences of the robot's total lengths along the computed motion
    robot = _tilted()
    X0 = np.asarray(robot.home, float)
    ri = cp.build_cable_plant(robot, cp.IDEAL, X0, _Sim())
    y = np.r_[X0, 0.1, -0.05, 0.02, 0.1, 0.05, -0.1]
    u = np.full(8, -30.0) + RNG.uniform(-5, 5, 8)
    dy, tau = cp.plant_derivative(ri, y, u)
    dyn = robot.packed()[1]

    h = 1e-5
    sol = solve_ivp(
        lambda t, z: cp.plant_derivative(ri, z, u)[0], (0.0, h), y, method="DOP853", rtol=1e-13, atol=1e-14,
        dense_output=True,
    )  # fmt: skip
    back = solve_ivp(
        lambda t, z: cp.plant_derivative(ri, z, u)[0], (0.0, -h), y, method="DOP853", rtol=1e-13, atol=1e-14,
        dense_output=True,
    )  # fmt: skip
    assert sol.success and back.success
    Lm = robot.cable_lengths(back.sol(-h)[:7])
    L0 = robot.cable_lengths(y[:7])
    Lp = robot.cable_lengths(sol.sol(h)[:7])
    Ldd = (Lp - 2 * L0 + Lm) / h**2
    Ld = robot.jacobian(y[:7]) @ y[7:13]
    r, Im, D = robot.drum_radius, dyn[ACT_INERTIA], dyn[ACT_DAMPING]
    tau_fd = (Im * Ldd / r + D * Ld / r - u) / r
    assert np.allclose(tau, tau_fd, rtol=1e-4, atol=1e-3)


@pytest.mark.parametrize("model", ["elastic", "catenary"])
def test_radius_to_zero_reproduces_the_point_anchor_cable_plant(model):
    point = load_robot("ipanema3")
    robot = _tilted(radius=0.0)
    X0 = np.asarray(point.home, float)
    kw = {"EA": 2e5, "damping": 20.0} if model == "elastic" else {"EA": 2e5, "mass_per_length": 0.03}
    a = cp.build_cable_plant(point, cp.CableSettings(model, **kw), X0, _Sim())
    b = cp.build_cable_plant(robot, cp.CableSettings(model, **kw), X0, _Sim())
    assert np.allclose(a.info["L0_ref"], b.info["L0_ref"], rtol=1e-14, atol=0)
    for _ in range(3):
        y = a.info["initial_state"].copy()
        y[:3] += RNG.uniform(-2e-4, 2e-4, 3)
        y[7:13] = RNG.uniform(-0.1, 0.1, 6)
        y[13:21] = RNG.uniform(-2e-5, 2e-5, 8)
        y[21:29] = RNG.uniform(-0.1, 0.1, 8)
        u = RNG.uniform(-5, 0, 8)
        dy_a, tau_a = cp.plant_derivative(a, y, u)
        dy_b, tau_b = cp.plant_derivative(b, y, u)
        assert np.allclose(dy_b, dy_a, rtol=1e-12, atol=1e-12 * np.abs(dy_a).max())
        assert np.allclose(tau_b, tau_a, rtol=1e-11, atol=1e-9)


def test_radius_to_zero_rigid_plant_is_the_ideal_spatial_plant():
    point = load_robot("ipanema3")
    robot = _tilted(radius=0.0)
    X0 = np.asarray(point.home, float)
    ri = cp.build_cable_plant(robot, cp.IDEAL, X0, _Sim())
    geom, dyn = point.packed()
    for _ in range(3):
        y = np.r_[X0, RNG.uniform(-0.1, 0.1, 6)]
        u = RNG.uniform(-20, 0, 8)
        dy_r, tau_r = cp.plant_derivative(ri, y, u)
        dy_i, tau_i = plant_derivative(geom, dyn, y, u, np.zeros(6))
        assert np.allclose(dy_r, dy_i, rtol=1e-12, atol=1e-12)
        assert np.allclose(tau_r, tau_i, rtol=1e-12, atol=1e-9)


def test_catenary_through_pulleys_with_vanishing_weight_is_the_elastic_cable_through_pulleys():
    # the elastic cable strains its wrapped arc with the same tension; the catenary's fixed point must agree
    robot = _tilted()
    X0 = np.asarray(robot.home, float)
    el = cp.build_cable_plant(robot, cp.CableSettings("elastic", EA=2e5), X0, _Sim())
    cat = cp.build_cable_plant(robot, cp.CableSettings("catenary", EA=2e5, mass_per_length=1e-9), X0, _Sim())
    assert np.allclose(cat.info["L0_ref"], el.info["L0_ref"], rtol=0, atol=1e-9)
    cat.data[2][2] = el.info["L0_ref"]
    for _ in range(3):
        y = el.info["initial_state"].copy()
        y[:3] += RNG.uniform(-2e-4, 2e-4, 3)
        y[7:13] = RNG.uniform(-0.1, 0.1, 6)
        y[13:21] = RNG.uniform(-2e-5, 2e-5, 8)
        u = RNG.uniform(-5, 0, 8)
        dy_e, tau_e = cp.plant_derivative(el, y, u)
        dy_c, tau_c = cp.plant_derivative(cat, y, u)
        assert tau_e.min() > 0
        assert np.abs(tau_c - tau_e).max() < 1e-6
        assert np.abs(dy_c - dy_e).max() < 1e-6 * np.abs(dy_e).max()


def test_the_controller_keeps_point_anchors_and_encoders_are_refused():
    from cdprlab.errors import ConfigError
    from cdprlab.simulation import build_run

    exact = {"simulation.duration": 2.0, "uncertainty.mass_scale": 1.0, "uncertainty.inertia_scale": 1.0}
    # without model error the point-anchor controller tracks the point-anchor plant almost exactly ...
    point = _run(exact, "ipanema3-helix")
    # ... and the same controller on the plant with pulleys does not: its model ignores them
    pulleys = _run({**exact, "robot.base": "ipanema3-pulleys"}, "ipanema3-helix")
    assert point.completed and pulleys.completed
    assert point.metrics(["rmse"])["rmse"] < 1e-6
    assert pulleys.metrics(["rmse"])["rmse"] > 5e-5
    with pytest.raises(ConfigError) as err:
        build_run(load_experiment("ipanema3-helix-encoders", {"robot.base": "ipanema3-pulleys"}))
    assert err.value.key == "sensing.type" and "pulleys" in err.value.problem
