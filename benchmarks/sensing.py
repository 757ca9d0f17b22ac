"""Benchmark of cdprlab.sensing: forward kinematics per solve, warm-started along a path and cold, and
differential FK (X += J^+ dl with a least-squares correction every N samples) per sample beside it.

The path: IPAnema 3 (cdpyr's measured geometry) on a helix of radius 0.5 m, 0.2 m rise per turn,
period 5 s, with a 0.1 rad roll oscillation, sampled at 1 kHz (the warm start is the previous
sample's pose, as in the loop); planar: the paper robot on its 0.2 m circle. Lengths are exact
or quantised to one count of a 2^17 counts-per-turn encoder on a 5 cm drum.

Run: ``python -m benchmarks.sensing`` (every row) or ``python -m benchmarks`` (the SUITE rows: FK cost,
differential FK cost, stepping API cost).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numba import njit

from cdprlab.robot import load_robot
from cdprlab.sensing import differential_fk_step, fk_solve, fk_work, intersection_guess

IPANEMA3 = load_robot("ipanema3").geometry
STEP = 2 * np.pi * 0.05 / 2**17


def _helix(samples: int) -> np.ndarray:
    t = np.arange(samples) * 1e-3
    w = 2 * np.pi / 5.0
    roll = 0.1 * np.sin(w * t)
    X = np.zeros((samples, 7))
    X[:, 0] = 0.5 * np.cos(w * t)
    X[:, 1] = 0.5 * np.sin(w * t)
    X[:, 2] = 1.0 + 0.2 * t / 5.0
    X[:, 3] = np.cos(roll / 2)
    X[:, 4] = np.sin(roll / 2)
    return X


def _circle(samples: int) -> np.ndarray:
    t = np.arange(samples) * 1e-3
    w = 2 * np.pi / 5.0
    return np.column_stack([0.2 * np.cos(w * t), 0.2 * np.sin(w * t), 0.05 * np.sin(w * t)])


def _lengths(geom: np.ndarray, X: np.ndarray) -> np.ndarray:
    if geom.shape[1] == 4:
        c, s = np.cos(X[2]), np.sin(X[2])
        return np.linalg.norm(geom[:, :2] - X[:2] - geom[:, 2:] @ np.array([[c, -s], [s, c]]).T, axis=1)
    w, x, y, z = X[3:]
    R = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip
    return np.linalg.norm(geom[:, :3] - X[:3] - geom[:, 3:] @ R.T, axis=1)


# not cached: numba does not invalidate a cached caller when a kernel it calls changes
@njit
def _track(geom, L, X0, cold, every, work, poses, iters):
    """Solve every row of L warm-started from the previous solution (or cold); with every > 0, differential
    FK from the previous estimate and the least-squares solve only every ``every`` rows; returns max rms residual."""
    X = X0.copy()
    worst = 0.0
    for k in range(L.shape[0]):
        if cold:
            for c in range(X.shape[0]):
                X[c] = X0[c]
            intersection_guess(geom, L[k], X)
        solve = True
        if every > 0 and k > 0:
            moved = differential_fk_step(geom, L[k - 1], L[k], X, work)
            solve = k % every == 0 or not moved
        it = 0
        if solve:
            status, it, res = fk_solve(geom, L[k], X, 1e-12, 100, work)
            worst = max(worst, res)
        iters[k] = it
        for c in range(X.shape[0]):
            poses[k, c] = X[c]
    return worst


def _case(
    geom: np.ndarray, path: np.ndarray, quantised: bool, cold: bool, repeats: int, every: int = 0
) -> dict[str, Any]:
    L = np.array([_lengths(geom, X) for X in path])
    if quantised:
        L = STEP * (np.floor(L / STEP) + 0.5)
    n = 3 if geom.shape[1] == 4 else 6
    work = fk_work(geom.shape[0], n)
    poses = np.empty_like(path)
    iters = np.empty(path.shape[0])
    X0 = path[0].copy()
    if cold and geom.shape[1] == 6:
        X0[3:] = (1.0, 0.0, 0.0, 0.0)
    _track(geom, L[:2], X0, cold, every, work, poses[:2], iters[:2])  # compile / load
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        _track(geom, L, X0, cold, every, work, poses, iters)
        times.append((time.perf_counter() - t) / path.shape[0])
    err = np.max(np.abs(poses[:, :3] - path[:, :3]))
    return {
        "us_per_solve": 1e6 * float(np.median(times)),
        "us_min": 1e6 * float(np.min(times)),
        "iterations_mean": float(iters.mean()),
        "iterations_max": int(iters.max()),
        "max_position_error_m": float(err),
    }


def run(quick: bool = False) -> list[dict[str, Any]]:
    samples = 2000 if quick else 10000
    repeats = 3 if quick else 7
    rows = []
    cases = [
        ("ipanema3 (8 cables, 6 DOF)", IPANEMA3, _helix(samples)),
        ("paper (4 cables, 3 DOF)", load_robot("paper").geometry, _circle(samples)),
    ]
    for name, geom, path in cases:
        for quantised in (False, True):
            for cold in (False, True):
                row = {"robot": name, "lengths": "2^17 counts" if quantised else "exact", "fk": "full"}
                row["start"] = "cold (intersection)" if cold else "warm (previous pose)"
                row.update(_case(geom, path, quantised, cold, repeats))
                rows.append(row)
        for every in DIFFERENTIAL_EVERY:
            row = {"robot": name, "lengths": "2^17 counts", "fk": f"differential, least squares every {every}"}
            row["start"] = "warm (previous pose)"
            row.update(_case(geom, path, True, False, repeats, every))
            rows.append(row)
    return rows


DIFFERENTIAL_EVERY = (1, 10, 100)


def fk_cost(quick: bool = False) -> list[dict[str, Any]]:
    """The suite rows of :func:`run`: time per sample (warm, cold, differential) and the mean iterations."""
    out = []
    for r in run(quick):
        start = "cold" if r["start"].startswith("cold") else "warm"
        fk = (
            "full FK"
            if r["fk"] == "full"
            else r["fk"].replace("differential, least squares every ", "differential, LS every ")
        )
        label = f"{r['robot'].split(' ')[0]}, {r['lengths']} lengths, {fk}, {start}"
        spatial_warm = r["robot"].startswith("ipanema3") and r["fk"] == "full" and r["start"].startswith("warm")
        out.append(
            {
                "group": "forward kinematics",
                "name": f"{label} ({r['iterations_mean']:.2f} LM iter., error <= {r['max_position_error_m']:.2g} m)",
                "value": r["us_per_solve"],
                "unit": "us/sample",
                "target": "< 10" if spatial_warm else "",
                "meets": (r["us_per_solve"] < 10.0) if spatial_warm else None,
            }
        )
    return out


def _step_time(preset: str, calls: int, repeats: int) -> tuple[float, Any]:
    """Median seconds per ``ctl.step(t)`` of ``preset`` from Python, and the last controller."""
    import cdprlab
    from cdprlab.experiment import load_experiment, start_pose

    exp = load_experiment(preset)
    ctl = cdprlab.controller_for(exp)
    pose = np.asarray(start_pose(exp), float)
    ctl.measurement[: pose.size] = pose
    ctl.step(0.0)  # compile / load
    dt = exp.simulation.dt
    times = []
    for _ in range(repeats):
        fresh = cdprlab.controller_for(exp)  # a new controller: the FO memory starts empty each repeat
        fresh.measurement[:] = ctl.measurement
        step = fresh.step
        start = time.perf_counter()
        for k in range(calls):
            step(k * dt)
        times.append((time.perf_counter() - start) / calls)
    return float(np.median(times)), ctl


def stepping_cost(quick: bool = False) -> list[dict[str, Any]]:
    """Cost of one ``ctl.step(t)`` call from Python (paper-case2 and ipanema3-helix, FO-SMC, preallocated
    measurement; the allocated tensions are computed in the same call).

    The plant is not simulated: the measurement is the start pose at rest, so every call runs the
    whole control period (reference, nominal model, FO-SMC with its Caputo memory, allocation, tensions).
    """
    calls = 2000 if quick else 10000
    repeats = 3 if quick else 7
    rows = []
    for preset, what in (("paper-case2", "FO-SMC, 4 cables"), ("ipanema3-helix", "FO-SMC, 8 cables, QP allocation")):
        seconds, ctl = _step_time(preset, calls, repeats)
        value = 1e6 * seconds
        rows.append(
            {
                "group": "stepping API",
                "name": f"ctl.step(t) from Python, {preset} ({what}), {calls} calls",
                "value": value,
                "unit": "us/call",
                "target": "< 20",
                "meets": value < 20.0,
            }
        )
        if preset == "paper-case2":
            paper = ctl
    # the same call into a compiled function that does nothing: what unboxing the arguments costs
    from numba import typeof

    noop = _noop.compile((typeof(0.0), typeof(paper.measurement), typeof(paper._state)))
    meas, state, dt = paper.measurement, paper._state, paper.dt
    empty = []
    for _ in range(repeats):
        start = time.perf_counter()
        for k in range(calls):
            noop(k * dt, meas, state)
        empty.append((time.perf_counter() - start) / calls)
    overhead = 1e6 * float(np.median(empty))
    rows.append(
        {
            "group": "stepping API",
            "name": "paper-case2: the call of an empty compiled function with the same arguments",
            "value": overhead,
            "unit": "us/call",
            "target": "",
            "meets": None,
        }
    )
    return rows


@njit
def _noop(t, meas, state):
    return 0, 0.0


def _rotation_error(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Base-frame rotation vector of q_X q_Y^* (small angles: 2 sign(w) v)."""
    w1, v1, w2, v2 = X[3], X[4:], Y[3], -Y[4:]
    w = w1 * w2 - v1 @ v2
    v = w1 * v2 + w2 * v1 + np.cross(v1, v2)
    return 2.0 * np.sign(w) * v


def fk_accuracy(quick: bool = False) -> list[dict[str, Any]]:
    """FK of quantised lengths against the first-order prediction J^+ (l_q - L), on random static-workspace poses.

    Lengths rounded to the centre of one count of a 2^17 counts-per-turn encoder on a 5 cm drum (2.4 um). Per
    robot: the RMS position error of the FK pose (measured), the RMS of J^+ (l_q - L) (predicted, J the robot's
    analytic Jacobian) and the statistical value step / sqrt(12) ||J^+_pos||_F (rms over poses, uniform
    independent rounding errors), and the largest |measured - predicted| relative to the largest prediction.
    """
    from cdprlab.sensing import forward_kinematics
    from cdprlab.workspace.grid import Analysis, margins

    count = 300 if quick else 1000
    rng = np.random.default_rng(7)
    boxes = {
        "paper": ((-0.5, -0.5, -0.3), (0.5, 0.5, 0.3)),
        "planar-8": ((-0.5, -0.5, -0.3), (0.5, 0.5, 0.3)),
        "ipanema3": ((-3, -2.5, 0.4), (3, 2.5, 2.0)),
        "cogiro": ((-5, -3.5, 0.5), (5, 3.5, 3.0)),
    }
    rows = []
    for name, (low, high) in boxes.items():
        robot = load_robot(name)
        geom = robot.geometry
        if geom.shape[1] == 4:
            poses = rng.uniform(low, high, (2 * count, 3))
        else:
            p = rng.uniform(low, high, (2 * count, 3))
            v = rng.uniform(-1, 1, (2 * count, 3)) * 0.35 / np.sqrt(3)
            a = np.linalg.norm(v, axis=1, keepdims=True)
            poses = np.hstack([p, np.cos(a / 2), np.sin(a / 2) * v / a])
        poses = poses[margins(robot, Analysis("static"), poses)["inside"]][:count]
        npos = 2 if geom.shape[1] == 4 else 3
        measured, predicted, statistical = [], [], []
        for X in poses:
            L = _lengths(geom, X)
            Lq = STEP * (np.floor(L / STEP) + 0.5)
            fk = forward_kinematics(geom, Lq, guess=X)
            got = fk.pose - X if npos == 2 else np.concatenate([fk.pose[:3] - X[:3], _rotation_error(fk.pose, X)])
            P = np.linalg.pinv(robot.jacobian(X))
            measured.append(got)
            predicted.append(P @ (Lq - L))
            statistical.append(STEP**2 / 12.0 * np.sum(P[:npos] ** 2))
        e, q = np.array(measured), np.array(predicted)
        rms_e = float(np.sqrt(np.mean(np.sum(e[:, :npos] ** 2, axis=1))))
        rms_q = float(np.sqrt(np.mean(np.sum(q[:, :npos] ** 2, axis=1))))
        rms_s = float(np.sqrt(np.mean(statistical)))
        gap = float(np.max(np.abs(e - q)) / np.max(np.abs(q)))
        rows.append(
            {
                "group": "FK accuracy, 2^17-count lengths",
                "name": f"{name}: RMS position error over {len(poses)} workspace poses (first-order J^+ (l_q - L): "
                f"{rms_q * 1e6:.4g} um; statistical step/sqrt(12) ||J^+||_F: {rms_s * 1e6:.3g} um)",
                "value": rms_e * 1e6,
                "unit": "um",
                "target": "",
                "meets": None,
            }
        )
        rows.append(
            {
                "group": "FK accuracy, 2^17-count lengths",
                "name": f"{name}: max |measured - first-order prediction| / max |prediction| (pose error)",
                "value": gap,
                "unit": "",
                "target": "< 1e-3",
                "meets": gap < 1e-3,
            }
        )
    return rows


SUITE = [fk_cost, fk_accuracy, stepping_cost]


def main(argv: list[str] | None = None) -> int:
    """Print the suite rows as the benchmark table (``--quick``: fewer samples and repeats)."""
    import argparse

    from benchmarks.rows import text_table

    parser = argparse.ArgumentParser(prog="python -m benchmarks.sensing", description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer samples and repeats")
    args = parser.parse_args(argv)
    rows = [row for bench in SUITE for row in bench(args.quick)]
    print(text_table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
