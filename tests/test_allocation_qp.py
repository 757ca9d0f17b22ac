"""The compiled allocation for more than one degree of redundancy (m > 4 cables).

Oracles: scipy's linprog (HiGHS) decides feasibility and the minimax violation; the optimal
tensions are checked against a dense enumeration of active sets (the exact KKT point of the
least-distance problem), written here independently of the Goldfarb-Idnani kernel.
"""

import itertools

import numpy as np
import pytest
from scipy.optimize import linprog

from cdprlab.allocation_methods import fallback, kernel_args, objective
from cdprlab.experiment import load_experiment
from cdprlab.simulation import simulate
from cdprlab.tension import (
    allocate_redundant,
    null_basis,
    null_vector_4,
    pseudo_inverse_apply,
)

RNG = np.random.default_rng(77)
RADIUS = 0.05
MIN_TENSION, CENTERED, CLOSED_FORM = "min-tension", "centered", "closed-form"


def choose_lambda(tau_p, d, lo, hi, method, fallback_name="closest", previous=0.0):
    """The m = 4 kernel with the registry's objective and fallback as its data."""
    from cdprlab.tension import choose_lambda as kernel

    centered, target = kernel_args(objective(method), lo, hi)
    return kernel(tau_p, d, lo, hi, centered, target, fallback(fallback_name).holds, previous)


def workspace(m):
    r = m - 3
    return dict(
        C=np.empty((2 * m, r)),
        b=np.empty(2 * m),
        w=np.empty(2 * m),
        y0=np.empty(r),
        y=np.empty(r),
        ykeep=np.empty(r),
        Jm=np.empty((r, r)),
        R=np.empty((r, r)),
        d=np.empty(r),
        z=np.empty(r),
        rv=np.empty(r),
        uq=np.empty(r + 1),
        act=np.empty(r, np.int64),
        T=np.empty((r + 2, 2 * m + r + 2)),
        basis=np.empty(r + 1, np.int64),
    )


def basis_of(J):
    m = J.shape[0]
    N = np.empty((m, m - 3))
    null_basis(J, np.empty((m, 3)), np.empty((m, 3)), np.empty(3), N)
    return N


def allocate(N, tau_p, lo, hi, method, fallback_name="closest", u_prev=None):
    """Run the kernel; return (feasible, violation, u_null, tensions)."""
    m = N.shape[0]
    u_null = np.zeros(m) if u_prev is None else np.array(u_prev, float)
    centered, target = kernel_args(objective(method), lo, hi)
    holds = fallback(fallback_name).holds
    feasible, violation = allocate_redundant(N, tau_p, lo, hi, RADIUS, centered, target, holds, u_null, **workspace(m))
    return feasible, violation, u_null, tau_p - u_null / RADIUS  # tau = tau_p + D z, D = -N / r


def lp_feasible(N, tau_p, lo, hi):
    r = N.shape[1]
    res = linprog(
        np.zeros(r),
        A_ub=np.vstack([N, -N]),
        b_ub=np.concatenate([hi - tau_p, tau_p - lo]),
        bounds=[(None, None)] * r,
        method="highs",
    )
    assert res.status in (0, 2)
    return res.status == 0


def lp_least_violation(N, tau_p, lo, hi, weights=None):
    """min t subject to lo - t w <= tau_p + N y <= hi + t w (HiGHS)."""
    m, r = N.shape
    w = np.ones(m) if weights is None else weights
    A = np.vstack([np.hstack([N, -w[:, None]]), np.hstack([-N, -w[:, None]])])
    res = linprog(
        np.r_[np.zeros(r), 1.0],
        A_ub=A,
        b_ub=np.concatenate([hi - tau_p, tau_p - lo]),
        bounds=[(None, None)] * (r + 1),
        method="highs",
    )
    assert res.status == 0
    return res.fun


def exact_least_distance(N, tau_p, lo, hi, target):
    """The admissible tau nearest ``target`` by enumerating active sets (KKT conditions), or None."""
    m, r = N.shape
    y0 = N.T @ (target - tau_p)
    for q in range(r + 1):
        for rows in itertools.combinations(range(m), q):
            for sides in itertools.product((0, 1), repeat=q):
                y = y0
                lam = np.zeros(0)
                if q:
                    A = N[list(rows)]
                    if np.linalg.matrix_rank(A) < q:
                        continue
                    bound = np.where(np.array(sides) == 0, lo, hi) - tau_p[list(rows)]
                    lam = np.linalg.solve(A @ A.T, bound - A @ y0)
                    y = y0 + A.T @ lam
                tau = tau_p + N @ y
                if tau.min() < lo - 1e-9 or tau.max() > hi + 1e-9:
                    continue
                if all((g >= -1e-9) if s == 0 else (g <= 1e-9) for g, s in zip(lam, sides, strict=True)):
                    return tau
    return None


def random_case(r):
    m = r + 3
    J = RNG.normal(size=(m, 3))
    lo, hi = 1.0, RNG.uniform(5.0, 40.0)
    tau_p = RNG.normal(size=m) * 15.0 + 10.0
    return J, lo, hi, tau_p


def test_null_basis_is_orthonormal_and_annihilated_by_J_transpose():
    for m in range(4, 13):
        for _ in range(20):
            J = RNG.normal(size=(m, 3))
            N = basis_of(J)
            np.testing.assert_allclose(J.T @ N, 0.0, atol=1e-12)
            np.testing.assert_allclose(N.T @ N, np.eye(m - 3), atol=1e-12)


@pytest.mark.parametrize("r", [1, 2, 3, 4, 5])
def test_qp_agrees_with_lp_feasibility_and_the_exact_optimum(r):
    decided = {True: 0, False: 0}
    worst = 0.0
    for _ in range(100):
        J, lo, hi, tau_p = random_case(r)
        N = basis_of(J)
        expected = lp_feasible(N, tau_p, lo, hi)
        decided[expected] += 1
        for method, target in ((MIN_TENSION, 0.0), (CLOSED_FORM, 0.5 * (lo + hi))):
            feasible, violation, u_null, tau = allocate(N, tau_p, lo, hi, method)
            assert feasible == expected
            # eq. (24): the internal torques add nothing to J^T u
            np.testing.assert_allclose(J.T @ u_null, 0.0, atol=1e-10)
            if feasible:
                exact = exact_least_distance(N, tau_p, lo, hi, target)
                assert exact is not None
                worst = max(worst, float(np.abs(tau - exact).max()))
                assert violation <= 1e-9
                assert tau.min() >= lo - 1e-9 and tau.max() <= hi + 1e-9
    assert worst < 1e-8
    assert decided[True] > 10 and decided[False] > 10  # both outcomes exercised


def test_one_degree_of_redundancy_matches_the_closed_form_interval():
    """r = 1: the general solver and choose_lambda (the m = 4 path of the loop) give the same tensions."""
    compared = 0
    for _ in range(300):
        J, lo, hi, tau_p = random_case(1)
        n = np.empty(4)
        null_vector_4(J, n)
        N = n[:, None].copy()
        d = -n / RADIUS
        for method in (MIN_TENSION, CENTERED, CLOSED_FORM):
            lam, ok = choose_lambda(tau_p, d, lo, hi, method)
            feasible, _, u_null, tau = allocate(N, tau_p, lo, hi, method)
            assert feasible == ok
            if ok:
                np.testing.assert_allclose(tau, tau_p + lam * d, atol=1e-8)
                np.testing.assert_allclose(u_null, lam * n, atol=1e-9)
                compared += 1
    assert compared > 100


@pytest.mark.parametrize("r", [2, 3, 5])
def test_centered_is_a_chebyshev_centre(r):
    """The largest ball (in null-space coordinates) inside the admissible set is centred on the result."""
    checked = 0
    for _ in range(60):
        J, lo, hi, tau_p = random_case(r)
        N = basis_of(J)
        if not lp_feasible(N, tau_p, lo, hi):
            continue
        feasible, _, _, tau = allocate(N, tau_p, lo, hi, CENTERED)
        assert feasible
        norms = np.linalg.norm(N, axis=1)
        radius = -lp_least_violation(N, tau_p, lo, hi, norms)
        keep = norms > 1e-12
        got = np.min(np.minimum(tau - lo, hi - tau)[keep] / norms[keep])
        assert got == pytest.approx(radius, abs=1e-7)
        checked += 1
    assert checked > 5


@pytest.mark.parametrize("r", [1, 2, 4, 5])
def test_closest_fallback_minimises_the_largest_violation(r):
    checked = 0
    for _ in range(100):
        J, lo, hi, tau_p = random_case(r)
        N = basis_of(J)
        if lp_feasible(N, tau_p, lo, hi):
            continue
        for method in (MIN_TENSION, CLOSED_FORM, CENTERED):
            feasible, violation, u_null, tau = allocate(N, tau_p, lo, hi, method, "closest")
            assert not feasible
            best = lp_least_violation(N, tau_p, lo, hi)
            assert best > 0.0
            got = max((lo - tau).max(), (tau - hi).max())
            assert got == pytest.approx(violation, abs=1e-12)
            assert violation == pytest.approx(best, abs=1e-8)
            np.testing.assert_allclose(J.T @ u_null, 0.0, atol=1e-10)
        if r == 1:  # never worse than the m = 4 path's closest (which equalises the two binding cables)
            n = N[:, 0]
            lam, _ = choose_lambda(tau_p, -n / RADIUS, lo, hi, MIN_TENSION)
            tau4 = tau_p - lam * n / RADIUS
            assert violation <= max((lo - tau4).max(), (tau4 - hi).max()) + 1e-9
        checked += 1
    assert checked > 10


def test_hold_fallback_keeps_the_previous_internal_torques():
    checked = 0
    for _ in range(100):
        J, lo, hi, tau_p = random_case(4)
        N = basis_of(J)
        if lp_feasible(N, tau_p, lo, hi):
            continue
        previous = N @ RNG.normal(size=4)  # internal torques in the current null space
        feasible, violation, u_null, tau = allocate(N, tau_p, lo, hi, MIN_TENSION, "hold", previous)
        assert not feasible
        np.testing.assert_allclose(u_null, previous, atol=1e-12)
        assert violation == pytest.approx(max((lo - tau).max(), (tau - hi).max()), abs=1e-12)
        # torques from another null space are projected onto the current one
        other = RNG.normal(size=7)
        _, _, u_null, _ = allocate(N, tau_p, lo, hi, MIN_TENSION, "hold", other)
        np.testing.assert_allclose(u_null, N @ (N.T @ other), atol=1e-12)
        checked += 1
    assert checked > 10


def test_full_allocation_keeps_J_transpose_u_equal_v():
    """u = (J^T)^+ v + N z: J^T u = v with the 8-cable robot's Jacobian."""
    exp = load_experiment("planar8-fosmc")
    robot = exp.robot
    for _ in range(50):
        X = np.array([RNG.uniform(-0.3, 0.3), RNG.uniform(-0.3, 0.3), RNG.uniform(-0.2, 0.2)])
        J = robot.jacobian(X)
        v = RNG.normal(size=3) * np.array([2.0, 2.0, 0.2])
        u_p = np.empty(8)
        pseudo_inverse_apply(J, v, np.empty((3, 3)), np.empty(3), u_p)
        tau_p = 10.0 + 5.0 * RNG.normal(size=8)
        _, _, u_null, _ = allocate(basis_of(J), tau_p, robot.tension_min, robot.tension_max, MIN_TENSION)
        np.testing.assert_allclose(J.T @ (u_p + u_null), v, atol=1e-10)


# ----- closed loop with the 8-cable preset -----


def test_eight_cable_preset_tracks_with_tensions_inside_the_bounds():
    exp = load_experiment("planar8-fosmc")
    assert exp.robot.cables == 8
    result = simulate(exp)
    assert result.status == "completed"
    m = result.metrics()
    assert m["infeasible_steps"] == 0 and result.counters["infeasible_steps"] == 0
    assert result.counters["slack_substeps"] == 0 and result.counters["over_tension_substeps"] == 0
    assert result.tension.shape[1] == 8
    assert result.tension.min() >= exp.robot.tension_min and result.tension.max() <= exp.robot.tension_max
    # tracking: after the start transient the error is a small fraction of the 0.2 m radius
    late = result.t > 2.0
    err = np.linalg.norm(result.error[late, :2], axis=1)
    assert err.max() < 0.01
    assert m["rmse"] < 0.005
    # the allocation worked: the minimum-tension QP pulls the lowest nominal tension to t_min + margin
    assert result.internal_force.max() > 0.0


@pytest.mark.parametrize("method", ["centered", "closed-form"])
def test_eight_cable_methods_and_constant_jacobian(method):
    exp = load_experiment(
        "planar8-fosmc", {"allocation.method": method, "controller.jacobian": "constant", "simulation.duration": 4.0}
    )
    result = simulate(exp)
    assert result.status == "completed"
    assert result.counters["infeasible_steps"] == 0
    assert result.tension.min() >= exp.robot.tension_min and result.tension.max() <= exp.robot.tension_max
    mid = 0.5 * (exp.robot.tension_min + exp.allocation.margin + exp.robot.tension_max)
    base = simulate(load_experiment("planar8-fosmc", {"simulation.duration": 4.0}))
    # both aim at the middle of the bounds: tensions nearer it than with min-tension
    assert np.abs(result.tension - mid).mean() < np.abs(base.tension - mid).mean()


def test_eight_cable_too_tight_t_max_records_infeasible_steps():
    exp = load_experiment(
        "planar8-fosmc",
        {
            "robot.tension_max": 17.0,
            "simulation.check_workspace": False,
            "simulation.max_events": 100000,
            "simulation.duration": 4.0,
        },
    )
    result = simulate(exp)
    count = result.counters["infeasible_steps"]
    assert count > 0
    infeasible = [e for e in result.events if e["kind"] == "infeasible-allocation"]
    assert len(infeasible) == count
    assert result.metrics()["infeasible_steps"] == count
    # the event value is the predicted largest bound violation of the closest allocation (> 0)
    assert min(e["value"] for e in infeasible) > 0.0
    assert result.counters["events_dropped"] == 0

    stopped = simulate(exp.with_overrides({"allocation.fallback": "stop"}))
    assert stopped.status == "stopped: infeasible allocation"
    assert stopped.events[-1]["kind"] == "stopped"
    assert stopped.t[-1] == pytest.approx(infeasible[0]["t"])


def test_stop_on_slack_at_a_later_plant_substep():
    """A step disturbance lands between control samples: the run stops at that sub-step."""
    exp = load_experiment(
        "paper-hold",
        {
            "robot.base": "planar-8",
            "disturbance.type": "step",
            "disturbance.step_time": 0.0504,  # sub-steps at 0.050, 0.05025, 0.0505, 0.05075
            "disturbance.step_value": [300.0, 0.0, 0.0],
            "simulation.plant_substeps": 4,
            "simulation.stop_on_slack": True,
            "simulation.duration": 0.2,
            "simulation.check_workspace": False,
        },
    )
    result = simulate(exp)
    assert result.status == "stopped on slack"
    slack = [e for e in result.events if e["kind"] == "slack"]
    assert slack and slack[0]["t"] == pytest.approx(0.0505, abs=1e-12)
    assert result.events[-1]["kind"] == "stopped"
    assert result.events[-1]["t"] == pytest.approx(0.0505, abs=1e-12)
    assert result.t[-1] == pytest.approx(0.050)
    assert result.counters["steps"] == 50
    # without the stop the run goes on
    assert simulate(exp.with_overrides({"simulation.stop_on_slack": False})).counters["steps"] > 50
