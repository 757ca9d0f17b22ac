"""Benchmark of the spatial model (cdprlab.models.spatial) and the allocation kernels (cdprlab.allocation).

Rows: one plant right-hand side evaluation and one RK4 step of IPAnema 3 (8 cables, 13 states, drums),
and one allocation call for r = 2 (the feasible-polygon method, QR included) against the QP method on the
same problems. Each is a compiled loop of many calls (no Python between calls), median of repeats.
Run: ``python -m benchmarks.spatial [--quick]`` (also part of ``python -m benchmarks``).
"""

from __future__ import annotations

import statistics
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

from cdprlab.allocation import AllocationWork, allocate_qp, allocate_r2
from cdprlab.models import spatial as sp
from cdprlab.robot import load_robot

Row = dict[str, Any]


def row(name: str, value: float, unit: str, **extra: Any) -> Row:
    return {"group": "spatial", "name": name, "value": value, "unit": unit, "target": "", "meets": None, **extra}


@njit(cache=True)
def _repeat_rhs(n, y, u, w, geom, dyn, dy, J, rates):
    acc = 0.0
    for k in range(n):
        y[7] = 1e-9 * k  # a different state each call
        acc += sp.plant_rhs(y, u, w, geom, dyn, dy, J, rates)
    return acc


@njit(cache=True)
def _repeat_modular(n, y, u, w, geom, dyn, dy, R, lengths, units, arms, J, Jdot, Mp, bias, Meq, heq, qbias, rhs, Lw):
    acc = 0.0
    for k in range(n):
        y[7] = 1e-9 * k
        acc += sp.plant_derivative_kernel(y, u, w, geom, dyn, dy, R, lengths, units, arms, J, Jdot, Mp, bias, Meq, heq,
                                          qbias, rhs, Lw)  # fmt: skip
    return acc


@njit(cache=True)
def _repeat_rk4(n, y, u, w, h, geom, dyn, k1, k2, k3, k4, yt, J, rates):
    acc = 0.0
    for _ in range(n):
        acc += sp.rk4_step(y, u, w, h, geom, dyn, k1, k2, k3, k4, yt, J, rates)
    return acc


@njit(cache=True)
def _repeat_r2(ATs, Ws, lo, hi, tol, tau, H, V, beta, Q, Rm, zc, tau_p, P0, P1, warm, F):
    feasible = 0
    for k in range(ATs.shape[0]):
        warm[0] = 0.0  # independent random cases: the cold method every time
        s, _ = allocate_r2(ATs[k], Ws[k], lo, hi, tol, tau, H, V, beta, Q, Rm, zc, tau_p, P0, P1, warm, F)
        feasible += s == 0
    return feasible


@njit(cache=True)
def _repeat_qp(ATs, Ws, lo, hi, tol, tau, H, V, beta, Q, Rm, zc, tau_p, C, bb, y0, y, Jm, Rq, dq, zq, rv, uq, act):
    feasible = 0
    for k in range(ATs.shape[0]):
        s, _ = allocate_qp(ATs[k], Ws[k], lo, hi, tol, tau, H, V, beta, Q, Rm, zc, tau_p, C, bb, y0, y, Jm, Rq, dq, zq,
                           rv, uq, act)  # fmt: skip
        feasible += s == 0
    return feasible


def _median_time(fn: Callable[[], Any], repeats: int) -> float:
    fn()  # compile / warm up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(statistics.median(times))


def plant_costs(quick: bool) -> list[Row]:
    """One plant RHS evaluation and one RK4 step of IPAnema 3 (ns)."""
    robot = load_robot("ipanema3")
    geom, dyn = robot.packed()
    u = -robot.drum_radius * robot.distribute_tensions(robot.home, -robot.gravity_wrench())
    y = np.concatenate([robot.home, [0.1, -0.05, 0.02, 0.1, 0.2, -0.1]])
    wext = np.zeros(6)
    work = sp.SpatialWork(robot.cables)
    n = 20_000 if quick else 200_000
    dy = np.empty(13)
    repeats = 3 if quick else 7
    t_rhs = _median_time(
        lambda: _repeat_rhs(n, y.copy(), u, wext, geom, dyn, dy, work.J, np.empty((robot.cables, 2))), repeats
    )
    t_mod = _median_time(lambda: _repeat_modular(n, y.copy(), u, wext, geom, dyn, dy, *work.arrays()), repeats)
    ks = [np.empty(13) for _ in range(5)]
    steps = 5_000 if quick else 50_000
    t_rk4 = _median_time(
        lambda: _repeat_rk4(steps, y.copy(), u, wext, 1e-4, geom, dyn, *ks, work.J, np.empty((robot.cables, 2))),
        repeats,
    )
    return [
        row("IPAnema 3 plant RHS (13 states, 8 cables, drums), one evaluation", t_rhs / n * 1e9, "ns/call"),
        row("IPAnema 3 plant RHS, modular kernels (the API's path)", t_mod / n * 1e9, "ns/call"),
        row("IPAnema 3 RK4 step (4 RHS + renormalisation)", t_rk4 / steps * 1e9, "ns/step"),
    ]


def allocation_costs(quick: bool) -> list[Row]:
    """Allocation per call for r = 2 (IPAnema 3 at random poses, random gravity-like wrenches), polygon vs QP."""
    robot = load_robot("ipanema3")
    rng = np.random.default_rng(0)
    count = 2_000 if quick else 20_000
    ATs = np.empty((count, 6, 8))
    Ws = np.empty((count, 6))
    for k in range(count):
        X = np.array(robot.home)
        X[:3] += rng.uniform(-1.0, 1.0, 3)
        X[3:] = sp.quaternion_exp(rng.normal(size=3) * 0.1)
        ATs[k] = robot.structure_matrix(X)
        Ws[k] = -robot.gravity_wrench(X) + rng.normal(size=6) * np.array([100, 100, 100, 20, 20, 20])
    lo, hi = robot.tension_bounds()
    tol = 1e-9 * float(hi.max())
    w = AllocationWork(6, 8)
    qr = (w.tau, w.H, w.V, w.beta, w.N, w.Rm, w.zc, w.tau_p)
    repeats = 3 if quick else 7
    t_r2 = _median_time(lambda: _repeat_r2(ATs, Ws, lo, hi, tol, *qr, w.P0, w.P1, w.warm, w.F), repeats)
    t_qp = _median_time(lambda: _repeat_qp(ATs, Ws, lo, hi, tol, *qr, *w.qp()), repeats)
    feasible = int(_repeat_r2(ATs, Ws, lo, hi, tol, *qr, w.P0, w.P1, w.warm, w.F))
    extra = {"cases": count, "feasible": feasible}
    return [
        row("allocation r = 2, feasible polygon (QR + polygon), IPAnema 3", t_r2 / count * 1e9, "ns/call", **extra),
        row("allocation r = 2, dual active-set QP (QR + QP), same cases", t_qp / count * 1e9, "ns/call", **extra),
    ]


SUITE: list[Callable[[bool], list[Row]]] = [plant_costs, allocation_costs]


def main(argv: list[str] | None = None) -> int:
    quick = "--quick" in (sys.argv[1:] if argv is None else argv)
    for bench in SUITE:
        for r in bench(quick):
            extra = {k: v for k, v in r.items() if k not in ("group", "name", "value", "unit", "target", "meets")}
            print(f"{r['name']}: {r['value']:.4g} {r['unit']} {extra or ''}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
