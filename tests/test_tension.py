import numpy as np
import pytest
from scipy.optimize import linprog

from cdprlab import InfeasibleTensions, Robot, load_robot
from cdprlab.tension import choose_lambda, lambda_interval, null_vector_4, pseudo_inverse_apply

ROBOT = load_robot("paper")
RNG = np.random.default_rng(2024)


def lp_feasible(W, w, lo, hi):
    res = linprog(np.zeros(W.shape[1]), A_eq=W, b_eq=w, bounds=[(lo, hi)] * W.shape[1], method="highs")
    return res.status == 0


def test_distribute_tensions_agrees_with_a_linear_program():
    agree = feasible = 0
    for _ in range(300):
        X = np.array([RNG.uniform(-0.6, 0.6), RNG.uniform(-0.6, 0.6), RNG.uniform(-0.4, 0.4)])
        w = RNG.normal(size=3) * np.array([40.0, 40.0, 4.0])
        W = ROBOT.structure_matrix(X)
        expected = lp_feasible(W, w, ROBOT.tension_min, ROBOT.tension_max)
        try:
            tau = ROBOT.distribute_tensions(X, w)
        except InfeasibleTensions:
            got = False
        else:
            got = True
            np.testing.assert_allclose(W @ tau, w, atol=1e-9)
            assert tau.min() >= ROBOT.tension_min - 1e-9 and tau.max() <= ROBOT.tension_max + 1e-9
        agree += got == expected
        feasible += expected
    assert agree == 300
    assert 30 < feasible < 270  # both outcomes were exercised


def test_min_tension_is_the_least_norm_admissible_solution():
    """Against a dense scan of the one-dimensional null space."""
    X = np.array([0.1, -0.1, 0.05])
    w = np.array([5.0, 29.4, 0.3])
    tau = ROBOT.distribute_tensions(X, w)
    W = ROBOT.structure_matrix(X)
    n = np.linalg.svd(W)[2][-1]
    best = np.inf
    for lam in np.linspace(-200, 200, 400001):
        cand = tau + lam * n
        if cand.min() >= ROBOT.tension_min and cand.max() <= ROBOT.tension_max:
            best = min(best, np.linalg.norm(cand))
    assert np.linalg.norm(tau) <= best + 1e-9


def test_distribution_with_more_redundancy_uses_the_lp():
    """An 8-cable planar robot: two degrees of redundancy."""
    anchors = [(-1, -1), (-1, 1), (1, -1), (1, 1), (-1.1, 0), (1.1, 0), (0, 1.1), (0, -1.1)]
    attach = [(-0.1, -0.1), (-0.1, 0.1), (0.1, -0.1), (0.1, 0.1), (-0.1, 0), (0.1, 0), (0, 0.1), (0, -0.1)]
    robot = Robot(anchors=tuple(anchors), attachments=tuple(attach), mass=2.0, inertia=0.1)
    for _ in range(50):
        X = np.array([RNG.uniform(-0.5, 0.5), RNG.uniform(-0.5, 0.5), RNG.uniform(-0.3, 0.3)])
        w = RNG.normal(size=3) * np.array([60.0, 60.0, 5.0])
        W = robot.structure_matrix(X)
        expected = lp_feasible(W, w, robot.tension_min, robot.tension_max)
        if expected:
            tau = robot.distribute_tensions(X, w)
            np.testing.assert_allclose(W @ tau, w, atol=1e-7)
        else:
            with pytest.raises(InfeasibleTensions):
                robot.distribute_tensions(X, w)


def test_allocation_kernel_keeps_J_transpose_u_equal_v():
    """Eq. (24): J^T u = v for every internal force, since J^T n = 0."""
    for _ in range(20):
        X = RNG.uniform(-0.3, 0.3, 3)
        J = ROBOT.jacobian(X)
        v = RNG.normal(size=3)
        u_p = np.empty(4)
        pseudo_inverse_apply(J, v, np.empty((3, 3)), np.empty(3), u_p)
        n = np.empty(4)
        null_vector_4(J, n)
        np.testing.assert_allclose(J.T @ n, 0.0, atol=1e-13)
        np.testing.assert_allclose(J.T @ (u_p + 3.7 * n), v, atol=1e-12)
        np.testing.assert_allclose(u_p, np.linalg.pinv(J.T) @ v, atol=1e-12)


def test_lambda_interval_and_choices():
    tau_p = np.array([10.0, 20.0, 30.0, 40.0])
    d = -np.ones(4) * 0.5
    L, U, _, _ = lambda_interval(tau_p, d, 5.0, 60.0)
    # 5 <= tau_p - 0.5 lam <= 60  ->  lam in [-40, 10]
    assert (L, U) == pytest.approx((-40.0, 10.0))
    lam, ok = choose_lambda(tau_p, d, 5.0, 60.0, False, 0.0, False, 0.0)
    assert ok and lam == pytest.approx(10.0)  # min-tension: the smallest cable at its bound
    lam, ok = choose_lambda(tau_p, d, 5.0, 60.0, True, 32.5, False, 0.0)
    assert ok and lam == pytest.approx(-15.0)  # centered
    # infeasible: the spread of tau_p exceeds the band; hold keeps the previous value
    wide = np.array([0.0, 100.0, 20.0, 20.0])
    lam, ok = choose_lambda(wide, d, 5.0, 60.0, False, 0.0, True, 1.25)
    assert not ok and lam == 1.25
    lam, ok = choose_lambda(wide, d, 5.0, 60.0, False, 0.0, False, 0.0)
    tau = wide + lam * d
    assert not ok and (5.0 - tau.min()) == pytest.approx(tau.max() - 60.0)  # closest: equal violations


def _closure_margin_lp(W):
    """max s with W tau = 0, sum tau = 1, tau_i >= s (scipy's HiGHS)."""
    k, m = W.shape
    A_eq = np.vstack([np.hstack([W, np.zeros((k, 1))]), np.append(np.ones(m), 0.0)])
    res = linprog(
        np.append(np.zeros(m), -1.0),
        A_ub=np.hstack([-np.eye(m), np.ones((m, 1))]),
        b_ub=np.zeros(m),
        A_eq=A_eq,
        b_eq=np.append(np.zeros(k), 1.0),
        bounds=[(0, None)] * m + [(None, None)],
    )
    return -res.fun if res.status == 0 else -np.inf


def test_wrench_closure_of_four_cables_agrees_with_a_linear_program():
    from cdprlab.tension import wrench_closure

    rng = np.random.default_rng(11)
    answers = []
    for _ in range(300):
        W = rng.normal(size=(3, 4))
        lp = _closure_margin_lp(W)
        if abs(lp - 1e-9) < 1e-7:  # too close to the threshold to compare
            continue
        answers.append(wrench_closure(W))
        assert answers[-1] == (lp > 1e-9)
    assert 0 < sum(answers) < len(answers)  # both outcomes were tested
    # the presets are fully constrained at home; all cables pulling one way are not
    for name in ("paper", "planar-8"):
        robot = load_robot(name)
        assert wrench_closure(robot.structure_matrix(np.zeros(3)))
    assert not wrench_closure(np.array([[1.0, 1.0, 1.0, 1.0], [0.1, -0.1, 0.2, -0.2], [0.0, 0.1, -0.1, 0.0]]))


def test_hull_equations_equal_scipys_convex_hull():
    from scipy.spatial import ConvexHull

    from cdprlab.kinematics import hull_equations

    rng = np.random.default_rng(5)
    sets = [rng.normal(size=(n, 2)) for n in (3, 4, 8, 30)]
    # a repeated point and a point inside an edge (collinear)
    sets.append(np.array([[-1.0, -1.0], [-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [0.0, -1.0]]))
    for pts in sets:
        ours = hull_equations(pts)
        ref = ConvexHull(pts).equations
        assert ours.shape == ref.shape
        for row in ref:  # the same facets, in any order
            assert np.abs(ours - row).max(axis=1).min() < 1e-12
