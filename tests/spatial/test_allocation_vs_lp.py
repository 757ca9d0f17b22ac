"""Allocation (cdprlab.allocation) against scipy's HiGHS LP and the KKT conditions, formulated here.

Per r = m - n: 2000 random structure matrices of spatial robots (random anchors on a 4 x 3 x 3 m frame, random
platform points, random poses), per-cable random bounds, half the wrenches feasible by construction
(w = A^T tau0 with tau0 inside the bounds), half random at the scale of the feasible ones (about half of
those infeasible). Feasibility must agree with HiGHS in >= 99.9 % of the cases; a disagreement is accepted
only when it is marginal: the LP's largest uniform margin t* (max t s.t. A^T tau = w, lo + t <= tau <= hi - t)
is within 1e-6 N of 0. Feasible answers must satisfy A^T tau = w, the bounds, and the KKT conditions of
min ||tau||^2 (checked with scipy's null space and NNLS).
"""

import numpy as np
import pytest
from scipy.linalg import null_space
from scipy.optimize import linprog, nnls

from cdprlab.allocation import distribute
from cdprlab.models import spatial as sp

CASES = 2000


def random_problem(rng, n, m):
    if n == 6:
        anchors = rng.uniform([-2.0, -1.5, 0.0], [2.0, 1.5, 3.0], (m, 3))
        attach = rng.uniform(-0.3, 0.3, (m, 3))
        geom = sp.pack_geometry(anchors, attach)
        p = rng.uniform([-0.5, -0.5, 1.0], [0.5, 0.5, 2.0])
        X = np.concatenate([p, sp.quaternion_exp(rng.normal(size=3) * 0.3)])
        AT = -sp.cable_state(geom, X)[3].T
    else:  # planar, n = 3
        a = rng.uniform(-1.5, 1.5, (m, 2))
        b = rng.uniform(-0.2, 0.2, (m, 2))
        u = a - b
        u /= np.linalg.norm(u, axis=1)[:, None]
        AT = np.vstack([u.T, b[:, 0] * u[:, 1] - b[:, 1] * u[:, 0]])
    lo = rng.uniform(0.0, 20.0, m)
    hi = lo + rng.uniform(50.0, 500.0, m)
    return AT, lo, hi


def lp_feasible(AT, w, lo, hi):
    res = linprog(np.zeros(AT.shape[1]), A_eq=AT, b_eq=w, bounds=list(zip(lo, hi, strict=True)), method="highs")
    assert res.status in (0, 2), res.message
    return res.status == 0


def lp_margin(AT, w, lo, hi):
    """max t with A^T tau = w and lo + t <= tau <= hi - t (t free): > 0 strictly feasible, < 0 infeasible."""
    n, m = AT.shape
    c = np.zeros(m + 1)
    c[-1] = -1.0
    A_ub = np.vstack([np.hstack([-np.eye(m), np.ones((m, 1))]), np.hstack([np.eye(m), np.ones((m, 1))])])
    b_ub = np.concatenate([-lo, hi])
    A_eq = np.hstack([AT, np.zeros((n, 1))])
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=w, bounds=[(None, None)] * (m + 1), method="highs")
    assert res.status == 0, res.message
    return -res.fun


def kkt_residual(AT, tau, lo, hi, eps):
    """Smallest || N^T tau - N^T (nu_lo - nu_hi) || over nu >= 0 supported on the active bounds."""
    N = null_space(AT)
    if N.shape[1] == 0:
        return 0.0
    cols = [N[i] for i in range(len(tau)) if tau[i] <= lo[i] + eps] + [
        -N[i] for i in range(len(tau)) if tau[i] >= hi[i] - eps
    ]
    target = N.T @ tau
    if not cols:
        return float(np.linalg.norm(target))
    _, res = nnls(np.array(cols).T, target)
    return float(res)


@pytest.mark.parametrize(("n", "r"), [(6, 0), (6, 1), (6, 2), (6, 4), (3, 2)])
def test_allocation_agrees_with_highs(n, r):
    m = n + r
    rng = np.random.default_rng(100 + 10 * n + r)
    agree = 0
    marginal = 0
    infeasible = 0
    for k in range(CASES):
        AT, lo, hi = random_problem(rng, n, m)
        tau0 = rng.uniform(lo, hi)
        w = AT @ tau0
        if k % 2:
            w = w + rng.normal(size=n) * np.abs(w).mean() * 0.5
        tau, feasible, violation = distribute(AT, w, lo, hi)
        np.testing.assert_allclose(AT @ tau, w, atol=1e-8 * max(1.0, np.abs(w).max()))  # never clipped
        ref = lp_feasible(AT, w, lo, hi)
        infeasible += not ref
        if feasible == ref:
            agree += 1
        else:
            t_star = lp_margin(AT, w, lo, hi)
            assert abs(t_star) < 1e-6, f"case {k}: allocation says {feasible}, HiGHS {ref}, margin {t_star}"
            marginal += 1
        if feasible:
            assert violation <= 1e-6
            assert np.all(tau >= lo - 1e-6) and np.all(tau <= hi + 1e-6)
            scale = max(1.0, float(np.abs(tau).max()))
            assert kkt_residual(AT, tau, lo, hi, 1e-7 * scale) < 1e-6 * scale, f"case {k}: not the least-norm point"
        else:
            assert violation > 0.0
    assert agree >= 0.999 * CASES, (agree, marginal)
    assert CASES / 4 < infeasible < 3 * CASES / 4  # both kinds well represented


@pytest.mark.parametrize("r", [1, 2, 4])
def test_explicit_qp_method_matches_the_closed_forms(r):
    """The QP (r > 2 method) and the r = 1 interval / r = 2 polygon give the same tensions on the same problems."""
    rng = np.random.default_rng(7 + r)
    for _ in range(300):
        AT, lo, hi = random_problem(rng, 6, 6 + r)
        w = AT @ rng.uniform(lo, hi)
        auto = distribute(AT, w, lo, hi)
        qp = distribute(AT, w, lo, hi, method="qp")
        assert auto[1] == qp[1]
        np.testing.assert_allclose(auto[0], qp[0], atol=1e-7 * np.abs(qp[0]).max())


def test_wrong_method_and_singular_matrix_are_errors():
    AT = np.ones((6, 8))
    with pytest.raises(ValueError, match="rank-deficient"):
        distribute(AT, np.zeros(6), 0.0, 1.0)
    with pytest.raises(ValueError, match="does not apply"):
        distribute(np.eye(6), np.zeros(6), 0.0, 1.0, method="r2")


def test_warm_started_r2_gives_the_cold_optimum_along_a_path():
    """allocate_r2 warm-started from the last active set (as in the loop) against the cold method on the same
    problems: a slowly moving pose and wrench (1000 steps, the active set mostly kept, sometimes changing), the
    feasible answers equal to 1e-9 relative, the same feasibility, and the warm guess taken on most steps
    (else this test would only test the cold path)."""
    from cdprlab.allocation import AllocationWork, allocate_r2
    from cdprlab.robot import load_robot

    robot = load_robot("ipanema3")
    lo, hi = robot.tension_bounds()
    tol = 1e-9 * float(hi.max())
    warm, cold = AllocationWork(6, 8), AllocationWork(6, 8)
    accepted = vertex = differs = feasible = changes = 0
    for k in range(1000):
        t = 1e-3 * k
        p = np.array([0.5 * np.cos(2 * t), 0.5 * np.sin(2 * t), 0.2 * t])
        X = np.concatenate([p, sp.quaternion_exp(np.array([0.1 * np.sin(t), 0.05, 0.0]))])
        AT = np.ascontiguousarray(robot.structure_matrix(X))
        dw = np.array([60 * np.sin(3 * t), 60 * np.cos(3 * t), 0.0, 5.0 * np.sin(t), 0.0, 2.0])
        w = -robot.gravity_wrench(X) + dw
        guess = warm.warm.copy()
        s1, v1 = allocate_r2(AT, w, lo, hi, tol, warm.tau, *warm.qr(), warm.P0, warm.P1, warm.warm, warm.F)
        # the violation it returns is the tensions' own (the warm vertex returns 0 without recomputing it)
        assert v1 == max(float(np.max(lo - warm.tau)), float(np.max(warm.tau - hi)))
        cold.warm[:] = 0.0
        s2, _ = allocate_r2(AT, w, lo, hi, tol, cold.tau, *cold.qr(), cold.P0, cold.P1, cold.warm, cold.F)
        assert s1 == s2
        changes += not np.array_equal(guess[:3], warm.warm[:3])  # a new active set (cold solve after a rejected guess)
        if s1 == 0:
            feasible += 1
            scale = max(1.0, float(np.abs(cold.tau).max()))
            differs += not np.abs(warm.tau - cold.tau).max() <= 1e-9 * scale
            accepted += warm.warm[3] > 0  # the warm guess answered (2: QR-free vertex, 1: after the QR)
            vertex += warm.warm[3] == 2
            assert cold.warm[3] == 0
            # the least-norm solution the warm vertex gives without the QR, against the cold QR's
            assert np.abs(warm.tau_p - cold.tau_p).max() <= 1e-9 * scale
            # the KKT conditions of the answer, checked independently (scipy null space + NNLS)
            assert kkt_residual(AT, warm.tau, lo, hi, 1e-7) <= 1e-7 * scale
    assert differs == 0
    assert feasible > 900
    assert accepted > 0.8 * feasible, (accepted, feasible)
    assert vertex > 0.8 * feasible, (vertex, feasible)
    assert changes >= 2  # the path crosses a change of active set


def _robot_problems(name, cases, seed):
    """Random poses of a preset robot around its home (20 % of the frame's span, 0.1 rad), with wrenches near
    gravity's, from tensions just above the lower bounds, or (every third) made to have two active lower bounds at
    the optimum: tau in the range of A (so orthogonal to the null space) except on two cables, which are raised to
    their bounds from below, so the multipliers are >= 0 (KKT by construction; the loop's regime)."""
    from cdprlab.robot import load_robot

    robot = load_robot(name)
    lo, hi = robot.tension_bounds()
    home = np.asarray(robot.home, float)
    anchors = np.asarray(robot.anchors, float)
    span = anchors.max(axis=0) - anchors.min(axis=0)
    rng = np.random.default_rng(seed)
    for k in range(cases):
        X = home.copy()
        X[:3] += rng.uniform(-0.2, 0.2, 3) * span
        X[3:] = sp.quaternion_multiply(sp.quaternion_exp(rng.normal(size=3) * 0.1), home[3:])
        AT = np.ascontiguousarray(robot.structure_matrix(X))
        if k % 3 == 2:
            t = lo + rng.uniform(0.05, 0.3, lo.size) * (hi - lo)
            i0, i1 = rng.choice(lo.size, 2, replace=False)
            t[[i0, i1]] = lo[[i0, i1]] - rng.uniform(0.05, 0.3, 2) * (hi - lo)[[i0, i1]]
            tau = AT.T @ np.linalg.lstsq(AT.T, t, rcond=None)[0]  # projected onto the range of A
            rest = np.ones(lo.size, bool)
            rest[[i0, i1]] = False
            if tau[i0] < lo[i0] and tau[i1] < lo[i1] and np.all(tau[rest] > lo[rest]) and np.all(tau[rest] < hi[rest]):
                tau[[i0, i1]] = lo[[i0, i1]]
                yield AT, AT @ tau, lo, hi
                continue
        if k % 2:
            w = AT @ (lo + rng.uniform(0.0, 0.02, lo.size) * (hi - lo))
        else:
            g = -robot.gravity_wrench(X)
            w = g + rng.normal(size=6) * np.abs(g).max() * np.array([0.3, 0.3, 0.3, 0.05, 0.05, 0.05])
        yield AT, w, lo, hi


@pytest.mark.parametrize("name", ["ipanema3", "cogiro"])
def test_warm_vertex_normal_equations_agree_with_pivoting_numpy_and_highs(name):
    """The n = 6 warm vertex (:func:`cdprlab.allocation._warm_vertex6`) solves the free cables' 6 x 6 system by the
    pivot-free normal equations (G = B B^T in 3x3 blocks, cond(G) = cond(B)^2), tried here on every pair of lower
    bounds of random poses: refused only for a badly conditioned B (then allocate_r2 still returns the cold
    optimum); otherwise the same accept / reject decision as the general path's pivoting elimination, and every
    accepted vertex equal to the pivoting one (1e-11 of the largest tension; measured ~1e-14), to numpy's LU solve of
    B tau_f = w - A_a b (1e-11), to the cold QR + polygon optimum (1e-9), feasible for HiGHS and a KKT point
    (scipy null space + NNLS)."""
    from cdprlab.allocation import AllocationWork, _warm_vertex, _warm_vertex6, allocate_r2

    tried = refused = accepted = 0
    F = np.empty((6, 9))
    t6, p6, tp, pp = np.empty(8), np.empty(8), np.empty(8), np.empty(8)
    again = AllocationWork(6, 8)
    for AT, w, lo, hi in _robot_problems(name, 150, 11):
        tol = 1e-9 * float(hi.max())
        cold = AllocationWork(6, 8)
        status, _ = allocate_r2(AT, w, lo, hi, tol, cold.tau, *cold.qr(), cold.P0, cold.P1, cold.warm, cold.F)
        scale = float(np.abs(cold.tau).max())
        for i0 in range(8):
            for i1 in range(i0 + 1, 8):
                tried += 1
                warm = np.array([2.0, 2 * i0, 2 * i1, 0.0])
                got = _warm_vertex6(AT, w, lo, hi, 2 * i0, 2 * i1, t6, p6)
                okp = _warm_vertex(AT, w, lo, hi, warm, F, tp, pp, True)
                if got == -1:
                    refused += 1
                    assert np.linalg.cond(np.delete(AT, [i0, i1], axis=1)) > 100.0
                    again.warm[:] = warm
                    s2, _ = allocate_r2(AT, w, lo, hi, tol, again.tau, *again.qr(), again.P0, again.P1, again.warm,
                                        again.F)  # fmt: skip
                    assert s2 == status and again.warm[3] != 2.0
                    if status == 0:
                        assert np.abs(again.tau - cold.tau).max() <= 1e-9 * scale
                    continue
                assert (got == 1) == okp, (i0, i1)
                if got == 0:
                    continue
                accepted += 1
                assert status == 0 and lp_feasible(AT, w, lo, hi)
                assert np.abs(t6 - tp).max() <= 1e-11 * scale and np.abs(p6 - pp).max() <= 1e-11 * scale
                free = np.delete(np.arange(8), [i0, i1])
                ref = np.linalg.solve(AT[:, free], w - AT[:, i0] * lo[i0] - AT[:, i1] * lo[i1])
                assert np.abs(t6[free] - ref).max() <= 1e-11 * scale
                assert np.abs(t6 - cold.tau).max() <= 1e-9 * scale  # the unique optimum
                assert np.abs(p6 - cold.tau_p).max() <= 1e-9 * scale  # the least-norm solution
                np.testing.assert_allclose(AT @ t6, w, atol=1e-9 * scale)
                assert np.all(t6 >= lo) and np.all(t6 <= hi)
                assert kkt_residual(AT, t6, lo, hi, 1e-7 * scale) <= 1e-7 * scale
    assert tried == 150 * 28 and refused < 0.15 * tried
    assert accepted >= 25, accepted


def test_warm_vertex_refuses_a_badly_conditioned_gram_matrix():
    """Free cables whose columns are nearly dependent (cond(B) ~ 1e6, so cond(G) ~ 1e12): the pivot-free vertex
    refuses (-1: the QR answers) while the pivoting elimination, which only refuses a (nearly) singular B, solves it;
    a well conditioned B is solved, its tensions numpy's solve and the cold optimum."""
    from cdprlab.allocation import _free_eliminate, _warm_vertex6

    rng = np.random.default_rng(5)
    AT = rng.normal(size=(6, 8))
    AT[:, 5] = AT[:, 4] + 1e-6 * rng.normal(size=6)  # two free cables almost parallel
    F, tau, tau_p = np.empty((6, 9)), np.empty(8), np.empty(8)
    w = rng.normal(size=6)
    lo, hi = np.full(8, -1e3), np.full(8, 1e3)
    assert np.linalg.cond(AT[:, :6]) > 1e5
    assert _warm_vertex6(AT, w, lo, hi, 12, 14, tau, tau_p) == -1
    assert _free_eliminate(AT, w, 6, 7, F)
    AT[:, :6] = np.eye(6) + 0.1 * rng.normal(size=(6, 6))  # well conditioned
    lo[6:] = 50.0  # far above the least-norm tensions (O(1)): both lower bounds active at the optimum
    assert _warm_vertex6(AT, w, lo, hi, 12, 14, tau, tau_p) == 1
    ref = np.linalg.solve(AT[:, :6], w - AT[:, 6:] @ lo[6:])
    np.testing.assert_allclose(tau[:6], ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    assert np.allclose(tau, distribute(AT, w, lo, hi)[0], rtol=1e-9)  # the cold QR + polygon optimum
