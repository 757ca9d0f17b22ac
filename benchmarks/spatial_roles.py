"""Per-role cost of the spatial closed loop (``ipanema3-helix``): where a control step's time goes.

Each role's compiled step (the same functions the generated loop imports) is called on the states
of a recorded run of the preset, in a compiled driver loop, and timed from Python (this thread's CPU
time, minimum over the repeats, ns per call). Rows: reference + pose_error, nominal, control, allocate
(and its two parts: the wrench problem, and the warm vertex with the torques), one plant derivative (plant_rhs),
the tensions plant_start adds to it, and the whole loop per control step with 1 and with 10 plant sub-steps (CPU
time of the loop call, fresh arrays per run). The role times are measured on the recorded trajectory replayed (the
allocation meets the same active sets as in the run); they add up to less than the loop (the loop's own bookkeeping:
metrics, recorder, tension monitor, RK4 stages).
CPU time rather than the wall clock because the machine is shared: a descheduled thread does not count.
Run: ``python -m benchmarks.spatial_roles [--quick]`` (also part of ``python -m benchmarks``, beside
benchmarks.spatial_loop). To compare with an older tree, run this file with that tree's ``src`` first on
``PYTHONPATH`` (it only imports the steps the experiment builds), alternating the two.
"""

from __future__ import annotations

import importlib
import sys
import time
from typing import Any

import numpy as np
from numba import njit

from cdprlab.experiment import load_experiment
from cdprlab.simulation import build_run, simulate

Row = dict[str, Any]


def row(name: str, value: float, unit: str) -> Row:
    return {"group": "spatial roles", "name": name, "value": value, "unit": unit, "target": "", "meets": None}


def _step(path: str) -> Any:
    module, _, func = path.partition(":")
    return getattr(importlib.import_module(module), func)


@njit(cache=False)
def _front(reference, pose_error, ref, T, X, Xd, rf, E, Ed, Xdd):
    """reference + pose_error for every recorded sample (E, Ed, Xdd filled for the later drivers)."""
    for k in range(T.shape[0]):
        reference(ref, T[k], rf)
        pose_error(rf, X[k], Xd[k], E[k], Ed[k], Xdd[k])


@njit(cache=False)
def _nominal(nominal, X, Xd, model):
    for k in range(X.shape[0]):
        nominal(X[k], Xd[k], model)


@njit(cache=False)
def _control(control, ctrl, model, dt, E, Ed, Xdd, V, s):
    for k in range(E.shape[0]):
        control(ctrl, model, dt, E[k], Ed[k], Xdd[k], V[k], s)


@njit(cache=False)
def _allocate(nominal, allocate, X, Xd, model, alloc, V, u, T, events, counters, with_alloc):
    for k in range(X.shape[0]):
        nominal(X[k], Xd[k], model)
        if with_alloc:
            allocate(alloc, model, Xd[k], V[k], u, T[k], events, counters)


@njit(cache=False)
def _wrench_part(nominal, wrench, X, Xd, model, alloc, V):
    """nominal + the allocation's wrench problem alone (predicted tensions tau0 and the wrench of v)."""
    for k in range(X.shape[0]):
        nominal(X[k], Xd[k], model)
        wrench(alloc, model, Xd[k], V[k])


@njit(cache=False)
def _plant(plant_rhs, plant_start, Y, U, w, plant, dy, tau, with_tensions):
    for k in range(Y.shape[0]):
        if with_tensions:
            plant_start(Y[k], U[k], w, plant, dy, tau)
        else:
            plant_rhs(Y[k], U[k], w, plant, dy)


def _best(f, repeats: int) -> float:
    f()  # compile / warm
    best = np.inf
    for _ in range(repeats):
        t0 = time.thread_time()  # CPU time of this thread: less sensitive to the other jobs on a shared machine
        f()
        best = min(best, time.thread_time() - t0)
    return best


def recorded_run(preset: str = "ipanema3-helix") -> tuple[Any, Any, dict[str, Any], dict[str, str]]:
    """(experiment, its recorded Result, the built components by role group, every role's step "module:function")."""
    exp = load_experiment(preset)
    res = simulate(exp)
    c = build_run(exp).components
    steps: dict[str, str] = {}
    for built in c.values():
        steps.update(built.steps)
    return exp, res, c, steps


def role_costs(repeats: int = 5) -> dict[str, float]:
    """{role: ns per call (min over repeats)} on the recorded states of ipanema3-helix (1 sub-step)."""
    exp, res, c, steps = recorded_run()
    T = np.ascontiguousarray(res.t)
    X = np.ascontiguousarray(res.X)
    Xd = np.ascontiguousarray(res.Xdot)
    N, n = Xd.shape
    m = res.u.shape[1]
    E, Ed, Xdd, V = np.empty((N, n)), np.empty((N, n)), np.empty((N, n)), np.empty((N, max(n, m)))
    rf = np.empty(X.shape[1] + 2 * n)
    model, ctrl, alloc = c["nominal"].data, c["controller"].data, c["allocator"].data
    s = np.zeros(n)
    events, counters = np.zeros((10 * N, 4)), np.zeros(64)
    ref_data = c["reference"].data
    ref, pose_error = _step(steps["reference"]), _step(steps["pose_error"])
    nominal, control, allocate = _step(steps["nominal"]), _step(steps["control"]), _step(steps["allocate"])
    out: dict[str, float] = {}
    out["reference + pose_error"] = _best(lambda: _front(ref, pose_error, ref_data, T, X, Xd, rf, E, Ed, Xdd), repeats)
    out["nominal (J, dJ/dt, M_eq, h_eq)"] = _best(lambda: _nominal(nominal, X, Xd, model), repeats)
    # control on the recorded errors: V holds each sample's v for the allocation driver
    out["control (FO-SMC, 6 channels)"] = _best(
        lambda: _control(control, ctrl, model, exp.simulation.dt, E, Ed, Xdd, V, s), repeats
    )
    u = np.zeros(m)
    both = _best(lambda: _allocate(nominal, allocate, X, Xd, model, alloc, V, u, T, events, counters, True), repeats)
    counters[:] = 0.0
    out["allocate (r = 2)"] = max(both - out["nominal (J, dJ/dt, M_eq, h_eq)"], 0.0)
    # the allocate role in two parts: its wrench problem (M_eq solve, tau0, J^T tau0) and the rest (the warm
    # vertex (the pivot-free 6 x 6 normal equations in 3x3 blocks) and its KKT test in 99.9 % of the steps, the torques)
    wrench = getattr(importlib.import_module(steps["allocate"].partition(":")[0]), "_wrench", None)
    if wrench is not None:
        part = _best(lambda: _wrench_part(nominal, wrench, X, Xd, model, alloc, V), repeats)
        nominal_ns = out["nominal (J, dJ/dt, M_eq, h_eq)"]
        out["allocate: wrench problem (M_eq solve, tau0, J^T tau0)"] = max(part - nominal_ns, 0.0)
        out["allocate: the rest (warm vertex, torques)"] = max(both - part, 0.0)
    Y = np.ascontiguousarray(np.hstack([X, Xd]))
    U = np.ascontiguousarray(res.u)
    w = np.zeros(n)
    pdata = c["plant"].data
    dy, tau = np.empty(Y.shape[1]), np.empty(m)
    prhs, pstart = _step(steps["plant_rhs"]), _step(steps["plant_start"])
    out["plant_rhs (one derivative)"] = _best(lambda: _plant(prhs, pstart, Y, U, w, pdata, dy, tau, False), repeats)
    both = _best(lambda: _plant(prhs, pstart, Y, U, w, pdata, dy, tau, True), repeats)
    out["plant_start's tensions (beyond plant_rhs)"] = max(both - out["plant_rhs (one derivative)"], 0.0)
    per = {k: v / N * 1e9 for k, v in out.items()}
    per.update(loop_cpu(repeats))
    return per


def loop_cpu(repeats: int) -> dict[str, float]:
    """{name: ns} the whole loop per control step with 1 and 10 plant sub-steps, CPU time, min over repeats."""
    out = {}
    for sub in (1, 10):
        exp = load_experiment("ipanema3-helix", {"simulation.plant_substeps": sub})
        simulate(exp)  # load or compile
        best = np.inf
        for _ in range(repeats):
            run = build_run(exp)  # fresh state and arrays for every run
            t0 = time.thread_time()
            run.loop(*run.args)
            best = min(best, time.thread_time() - t0)
        out[f"whole loop per control step, {sub} plant sub-step(s), CPU time"] = best / exp.simulation.n_steps * 1e9
    return out


def run(quick: bool) -> list[Row]:
    """Per-role ns per call of the spatial loop's components."""
    return [row(name, value, "ns") for name, value in role_costs(3 if quick else 10).items()]


SUITE = [run]


def main(argv: list[str] | None = None) -> int:
    quick = "--quick" in (sys.argv[1:] if argv is None else argv)
    for r in run(quick):
        print(f"{r['name']}: {r['value']:.4g} {r['unit']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
