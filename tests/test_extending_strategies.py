"""The newcomer's path for a trajectory and an allocation objective (docs/extending.md).

Each is one new file (tests/lissajous.py, tests/near_lower.py) plus one registry line in a fixture
here. The Lissajous figure is checked against finite differences of itself and, with a = b = 1 and
delta = pi/2, against the library's circle (an independent formula: same path, other trigonometry);
the objective against scipy's SLSQP solving the same least-distance problem independently.
"""

import numpy as np
import pytest
from scipy.optimize import minimize

from cdprlab import allocation_methods, trajectory
from cdprlab.allocation_methods import OBJECTIVES, kernel_args
from cdprlab.errors import ConfigError
from cdprlab.experiment import load_experiment
from cdprlab.simulation import simulate
from cdprlab.tension import allocate_redundant, null_basis
from cdprlab.trajectory import TRAJECTORIES, Circle, sample
from lissajous import Lissajous
from near_lower import NearLower


@pytest.fixture
def registered():
    TRAJECTORIES["lissajous"] = Lissajous  # the registry line
    OBJECTIVES["near-lower"] = NearLower  # the registry line
    yield
    del TRAJECTORIES["lissajous"], OBJECTIVES["near-lower"]


def test_lissajous_derivatives_match_finite_differences():
    path = Lissajous()
    t = np.linspace(0.01, 14.0, 900)
    h = 1e-5
    ref, fwd, bwd = sample(path, t), sample(path, t + h), sample(path, t - h)
    # central differences: error ~ h^2 X''' / 6 ~ 1e-10 m/s here; 1e-7 leaves rounding (~1e-11 / h) room
    np.testing.assert_allclose(ref[:, 3:6], (fwd[:, 0:3] - bwd[:, 0:3]) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(ref[:, 6:9], (fwd[:, 3:6] - bwd[:, 3:6]) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(sample(path, [0.0])[0, 3:9], 0.0, atol=0.0)  # it starts from rest


def test_lissajous_with_equal_ratios_is_the_circle():
    liss = Lissajous(amplitude=(0.2, 0.2), ratio=(1.0, 1.0), delta=0.5 * np.pi, period=5.0, center=(0.05, -0.02))
    circle = Circle(radius=0.2, period=5.0, center=(0.05, -0.02))
    t = np.linspace(0.0, 7.0, 701)
    np.testing.assert_allclose(sample(liss, t), sample(circle, t), rtol=0.0, atol=1e-12)  # rounding only


def test_lissajous_is_registered_with_its_metadata_and_runs_in_the_loop(registered):
    meta = trajectory.describe(Lissajous)
    assert meta["robots"] == ("planar",) and meta["smoothness"] == "C3" and meta["step"] == "lissajous:lissajous_step"
    exp = load_experiment("paper-case2", {"trajectory.type": "lissajous", "simulation.duration": 1.5})
    result = simulate(exp)
    assert result.status == "completed"
    np.testing.assert_allclose(result.Xd, sample(exp.trajectory, result.t)[:, :3], rtol=0.0, atol=1e-15)
    assert np.hypot(*result.error[-1, :2]) < 5e-3  # it tracks the figure (start offset 1.4 cm)


def test_unregistered_names_are_refused_with_the_registry_listed():
    with pytest.raises(ConfigError, match="lemniscate.*circle-3d") as err:
        load_experiment("paper-case2", {"trajectory.type": "lissajous"})
    assert err.value.key == "trajectory.type"
    with pytest.raises(ConfigError, match=", ".join(OBJECTIVES)):
        load_experiment("paper-case2", {"allocation.method": "near-lower"})


def _least_distance(N, tau_p, lo, hi, target):
    """min ||tau_p + N y - target||^2 subject to lo <= tau_p + N y <= hi (SLSQP, written independently)."""
    cons = [
        {"type": "ineq", "fun": lambda y: tau_p + N @ y - lo, "jac": lambda y: N},
        {"type": "ineq", "fun": lambda y: hi - tau_p - N @ y, "jac": lambda y: -N},
    ]
    res = minimize(
        lambda y: 0.5 * np.sum((tau_p + N @ y - target) ** 2),
        np.zeros(N.shape[1]),
        jac=lambda y: N.T @ (tau_p + N @ y - target),
        constraints=cons,
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 500},
    )
    return res.success, tau_p + N @ res.x


def test_near_lower_objective_solves_its_least_distance_problem(registered):
    rng = np.random.default_rng(5)
    m, radius, lo, hi = 8, 0.05, 5.0, 80.0
    centered, target = kernel_args(allocation_methods.objective("near-lower"), lo, hi)
    assert (centered, target) == (False, lo)
    checked = 0
    for _ in range(40):
        J = rng.normal(size=(m, 3))
        N = np.empty((m, m - 3))
        null_basis(J, np.empty((m, 3)), np.empty((m, 3)), np.empty(3), N)
        tau_p = 30.0 + 15.0 * rng.normal(size=m)
        r = m - 3
        work = dict(
            C=np.empty((2 * m, r)), b=np.empty(2 * m), w=np.empty(2 * m), y0=np.empty(r), y=np.empty(r),
            ykeep=np.empty(r), Jm=np.empty((r, r)), R=np.empty((r, r)), d=np.empty(r), z=np.empty(r),
            rv=np.empty(r), uq=np.empty(r + 1), act=np.empty(r, np.int64), T=np.empty((r + 2, 2 * m + r + 2)),
            basis=np.empty(r + 1, np.int64),
        )  # fmt: skip
        u_null = np.zeros(m)
        feasible, _ = allocate_redundant(N, tau_p, lo, hi, radius, centered, target, False, u_null, **work)
        ok, expected = _least_distance(N, tau_p, lo, hi, target)
        if not (feasible and ok):
            continue
        tau = tau_p - u_null / radius
        np.testing.assert_allclose(tau, expected, atol=1e-6)  # SLSQP's own tolerance, not the kernel's
        # and it is not min-tension's answer (the objectives differ)
        u0 = np.zeros(m)
        allocate_redundant(N, tau_p, lo, hi, radius, False, 0.0, False, u0, **work)
        assert np.abs((tau_p - u0 / radius) - tau).max() > 1e-3
        checked += 1
    assert checked > 10


def test_near_lower_runs_in_the_loop(registered):
    result = simulate(load_experiment("planar8-fosmc", {"allocation.method": "near-lower", "simulation.duration": 0.5}))
    assert result.status == "completed"
