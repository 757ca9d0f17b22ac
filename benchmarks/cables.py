"""Benchmark of cdprlab.cables, and the computed tables of docs/cables.md.

Benchmark: the compiled ``catenary_forces_kernel`` per solve on the CoGiRo steel cable, for the 8
cables of CoGiRo (field.md section 2) at 27 platform positions and three platform-end tensions
(100, 1000, 3000 N; the unstrained lengths from ``catenary_unstrained_length``): cold (from the
straight elastic chord) and warm-started from the solution one control step earlier (the platform
point 1 mm away: 1 m/s at 1 kHz), with the Newton iterations per solve. Times are CPU time of the
process (time.process_time), medians of repeats: on a shared machine wall time counts the waits.

Closed loop: ``ipanema3-elastic`` (elastic Dyneema) and ``cogiro-sag`` (catenary steel) per control step
(``Result.wall_time`` over the steps, the compiled loop alone), side by side with their ideal-cable twins
``ipanema3-helix`` and ``cogiro-pick``; the catenary plant's target is <= 5 x the ideal one.

Tables (``--tables``): the hefty cable's force discrepancy against the catenary, and the catenary's
sag, over spans, chord elevations and tensions, printed as the Markdown that docs/cables.md shows.

Run: ``python -m benchmarks.cables [--quick] [--tables]``; ``python -m benchmarks`` includes the benchmark.
"""

from __future__ import annotations

import argparse
import math
import time
from typing import Any

import numpy as np
from numba import njit

from cdprlab import cables as C

G = 9.81
CABLE = C.COGIRO_STEEL
# CoGiRo anchors and platform points (field.md section 2, from LIRMM's CoGiRo_description.pdf via CASPR)
ANCHORS = np.array(
    [
        [-7.1775, -5.4361, 5.3911],
        [-7.4594, -5.1504, 5.3999],
        [-7.3911, 5.1940, 5.3976],
        [-7.1026, 5.4753, 5.4094],
        [7.2398, 5.3759, 5.4093],
        [7.5208, 5.0851, 5.4200],
        [7.4461, -5.2539, 5.3874],
        [7.1608, -5.5342, 5.3973],
    ]
)
POINTS = np.array(
    [
        [0.5032, -0.4928, 0.0],
        [-0.5097, 0.3508, 0.9976],
        [-0.5032, -0.2700, 0.0],
        [0.4960, 0.3561, 0.9996],
        [-0.5032, 0.4928, 0.0],
        [0.4998, -0.3404, 0.9991],
        [0.5021, 0.2750, -0.0007],
        [-0.5045, -0.3463, 0.9976],
    ]
)


def cogiro_spans(tensions: tuple[float, ...] = (100.0, 1000.0, 3000.0), step: float = 1e-3) -> dict[str, np.ndarray]:
    """(x, z) of every CoGiRo cable at 27 positions, L0 for each tension, and (x, z) after a small move."""
    rng = np.random.default_rng(1)
    xs, zs, xs2, zs2 = [], [], [], []
    for px in (-2.0, 0.0, 2.0):
        for py in (-1.5, 0.0, 1.5):
            for pz in (0.5, 1.5, 2.5):
                B = POINTS + [px, py, pz]
                move = rng.normal(size=3)
                B2 = B + step * move / np.linalg.norm(move)
                for Bs, xo, zo in ((B, xs, zs), (B2, xs2, zs2)):
                    d = ANCHORS - Bs
                    xo.extend(np.hypot(d[:, 0], d[:, 1]))
                    zo.extend(d[:, 2])
    x, z, x2, z2 = (np.array(v) for v in (xs, zs, xs2, zs2))
    w = CABLE.weight_per_length(G)
    L0 = [np.atleast_1d(C.catenary_unstrained_length(x, z, T, CABLE.EA, w)[0]) for T in tensions]
    n = len(tensions)
    return {
        "x": np.tile(x, n),
        "z": np.tile(z, n),
        "x_next": np.tile(x2, n),
        "z_next": np.tile(z2, n),
        "L0": np.concatenate(L0),
    }


@njit(cache=True)
def _solve_all(x, z, L0, EA, w, H0, V0, reps, H, V, iters):
    failures = 0
    for _ in range(reps):
        for i in range(x.size):
            H[i], V[i], iters[i], st = C.catenary_forces_kernel(
                x[i], z[i], L0[i], EA, w, H0[i], V0[i], C.NEWTON_TOL, C.NEWTON_MAX_ITER, C.SLACK_TENSION
            )
            if st != C.CONVERGED and st != C.SLACK:
                failures += 1
    return failures


@njit(cache=True)
def _wrenches(anchors, points, origins, up, L0, EA, w, H0, V0, reps, H, V, fp, scratch, wrench):
    """All poses' 8-cable wrenches, each warm-started from its own (H0, V0) row."""
    failures = 0
    for _ in range(reps):
        for j in range(points.shape[0]):
            H[j, :] = H0[j, :]
            V[j, :] = V0[j, :]
            got = C.catenary_wrench_kernel(
                anchors, points[j], origins[j], up, L0[j], EA, w, H[j], V[j],
                C.NEWTON_TOL, C.NEWTON_MAX_ITER, C.SLACK_TENSION, fp, scratch, wrench,
            )  # fmt: skip
            if got < 0:
                failures += 1
    return failures


def wrench_cost(quick: bool, tension: float = 1000.0, step: float = 5e-4) -> float:
    """CPU seconds per 8-cable catenary wrench, warm-started from the pose one RK4 half-step earlier."""
    rng = np.random.default_rng(2)
    w = CABLE.weight_per_length(G)
    pts, org, L0s, H0s, V0s = [], [], [], [], []
    for px in (-2.0, 0.0, 2.0):
        for py in (-1.5, 0.0, 1.5):
            for pz in (0.5, 1.5, 2.5):
                p = np.array([px, py, pz])
                L0, fp = C.sag_compensated_lengths(ANCHORS, POINTS + p, np.full(8, tension), CABLE.EA, w)
                move = rng.normal(size=3)
                p2 = p + step * move / np.linalg.norm(move)
                d = ANCHORS - (POINTS + p)
                xh = d[:, :2] / np.hypot(d[:, 0], d[:, 1])[:, None]
                H0s.append(np.sum(fp[:, :2] * xh, axis=1))
                V0s.append(fp[:, 2])
                pts.append(POINTS + p2)
                org.append(p2)
                L0s.append(L0)
    points, origins, L0a, H0, V0 = (np.ascontiguousarray(np.array(v)) for v in (pts, org, L0s, H0s, V0s))
    n = points.shape[0]
    EA = np.full(8, CABLE.EA)
    wa = np.full(8, w)
    up = np.array([0.0, 0.0, 1.0])
    H = np.empty((n, 8))
    V = np.empty((n, 8))
    buf = (np.empty((8, 3)), np.empty(3), np.empty(6))
    reps = 20 if quick else 200
    assert _wrenches(ANCHORS, points, origins, up, L0a, EA, wa, H0, V0, 1, H, V, *buf) == 0
    times = []
    for _ in range(3 if quick else 7):
        t0 = time.process_time()
        _wrenches(ANCHORS, points, origins, up, L0a, EA, wa, H0, V0, reps, H, V, *buf)
        times.append(time.process_time() - t0)
    return float(np.median(times)) / (reps * n)


def _time(args: tuple[Any, ...], reps: int, repeats: int) -> float:
    _solve_all(*args[:7], 1, *args[8:])  # compile / warm up
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fails = _solve_all(*args)
        times.append(time.process_time() - t0)
        assert fails == 0, "catenary solves failed in the benchmark"
    return float(np.median(times)) / (reps * args[0].size)


def run(quick: bool) -> list[dict[str, Any]]:
    """Benchmark rows in the format of benchmarks/__main__.py."""
    d = cogiro_spans()
    n = d["x"].size
    w = CABLE.weight_per_length(G)
    H = np.empty(n)
    V = np.empty(n)
    it = np.empty(n, dtype=np.int64)
    cold_H0 = np.full(n, -1.0)
    zeros = np.zeros(n)
    reps = 20 if quick else 200
    repeats = 3 if quick else 7
    cold = _time((d["x"], d["z"], d["L0"], CABLE.EA, w, cold_H0, zeros, reps, H, V, it), reps, repeats)
    it_cold = it.copy()
    H_prev = H.copy()
    V_prev = V.copy()
    warm = _time((d["x_next"], d["z_next"], d["L0"], CABLE.EA, w, H_prev, V_prev, reps, H, V, it), reps, repeats)
    it_warm = it.copy()
    group = "cables"
    what = f"{n} CoGiRo cable solves (8 cables x 27 positions x 100/1000/3000 N)"
    return [
        _row(group, "catenary_forces kernel, cold (elastic chord with sag guess)", cold * 1e9, "ns/solve", what),
        _row(group, "catenary_forces kernel, warm (previous step, 1 mm away)", warm * 1e9, "ns/solve", what),
        _row(
            group,
            "catenary wrench of CoGiRo's 8 cables, warm (previous RK4 half-step, 0.5 mm)",
            wrench_cost(quick) * 1e6,
            "us/wrench",
            "catenary_wrench_kernel at 27 positions, 1000 N",
        ),
        _row(group, "Newton iterations per solve, cold: mean", float(it_cold.mean()), "iterations", what),
        _row(group, "Newton iterations per solve, cold: max", float(it_cold.max()), "iterations", what),
        _row(group, "Newton iterations per solve, warm: mean", float(it_warm.mean()), "iterations", what),
        _row(group, "Newton iterations per solve, warm: max", float(it_warm.max()), "iterations", what),
        *loop_rows(quick),
        *pulley_rows(quick),
    ]


#: (real-cable preset, its ideal-cable twin): the closed loop per control step, side by side
LOOP_PAIRS = (("ipanema3-elastic", "ipanema3-helix"), ("cogiro-sag", "cogiro-pick"))
#: the cost target of issue 13: the catenary plant at most 5 x the ideal one per control step
CATENARY_TARGET = 5.0


def loop_costs(preset: str, repeats: int, duration: float | None = None) -> float:
    """Median loop time per control step (us; ``Result.wall_time``, the compiled loop alone) of a preset."""
    import statistics

    from cdprlab.experiment import load_experiment
    from cdprlab.simulation import simulate

    exp = load_experiment(preset, {} if duration is None else {"simulation.duration": duration})
    per_step = []
    for _ in range(repeats):
        res = simulate(exp)
        per_step.append(res.wall_time / max(res.counters["steps"], 1) * 1e6)
    return statistics.median(per_step)


def loop_rows(quick: bool) -> list[dict[str, Any]]:
    """Per control step: each real-cable preset and its ideal-cable twin, and their ratio (target for the
    catenary plant: <= 5 x the ideal one)."""
    repeats = 3 if quick else 7
    duration = 2.0 if quick else None
    rows = []
    for real, ideal in LOOP_PAIRS:
        t_real = loop_costs(real, repeats, duration)
        t_ideal = loop_costs(ideal, repeats, duration)
        note = f"median of {repeats} runs, loop alone"
        rows.append(_row("cables", f"{real} per control step", t_real, "us", note))
        rows.append(_row("cables", f"{ideal} (ideal cables) per control step", t_ideal, "us", note))
        ratio = _row("cables", f"{real} / {ideal} per control step", t_real / t_ideal, "x", "")
        if real == "cogiro-sag":
            ratio.update(target=f"<= {CATENARY_TARGET:g}", meets=bool(t_real / t_ideal <= CATENARY_TARGET))
        rows.append(ratio)
    # joint-space drum control on the catenary plant (cdprlab.control.joint): the IK with sag (8 catenary IKs,
    # the feed-forward allocation at X_d) per control step, beside the same loop with the rigid IK
    for preset in JOINT_PRESETS:
        t = loop_costs(preset, repeats, duration)
        rows.append(_row("cables", f"{preset} per control step", t, "us", f"median of {repeats} runs, loop alone"))
    return rows


def pulley_rows(quick: bool) -> list[dict[str, Any]]:
    """Per control step: the elastic plant through swivel pulleys (ipanema3-pulleys) against the same plant
    with point anchors (ipanema3-elastic), and their ratio."""
    repeats = 3 if quick else 7
    duration = 2.0 if quick else None
    t_p = loop_costs("ipanema3-pulleys", repeats, duration)
    t_e = loop_costs("ipanema3-elastic", repeats, duration)
    note = f"median of {repeats} runs, loop alone"
    return [
        _row("cables", "ipanema3-pulleys (elastic, swivel pulleys) per control step", t_p, "us", note),
        _row("cables", "ipanema3-pulleys / ipanema3-elastic (point anchors) per control step", t_p / t_e, "x", ""),
    ]


#: joint-space control on cogiro-sag's plant: with the IK with sag, and with the rigid IK
JOINT_PRESETS = ("cogiro-sag-compensated", "cogiro-sag-joint")


def _row(group: str, name: str, value: float, unit: str, note: str) -> dict[str, Any]:
    return {"group": group, "name": name, "value": value, "unit": unit, "target": "", "meets": None, "note": note}


SPANS = (10.0, 12.5, 15.0, 20.0, 30.0)
ELEVATIONS_DEG = (0.0, 15.0, 30.0, 45.0, 60.0, 75.0)
TENSIONS = (20.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0)


def hefty_table() -> str:
    """Markdown: the hefty cable's largest force discrepancy over the chord elevations, per span and tension."""
    err = C.hefty_discrepancy(np.array(SPANS), np.radians(ELEVATIONS_DEG), np.array(TENSIONS), CABLE, G)
    worst = err.max(axis=1)  # (span, tension)
    head = "| platform-end tension | " + " | ".join(f"{s:g} m" for s in SPANS) + " |"
    lines = [head, "|---:|" + "---:|" * len(SPANS)]
    for j, T in enumerate(TENSIONS):
        cells = []
        for i in range(len(SPANS)):
            v = 100 * worst[i, j]
            cells.append(f"**{v:.3g} %**" if v > 0.1 else f"{v:.2g} %")
        lines.append(f"| {T:g} N | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def sag_table(elevation_deg: float = 20.0) -> str:
    """Markdown: the catenary's sag (normal to the chord, cm) per span and platform-end tension."""
    w = CABLE.weight_per_length(G)
    th = math.radians(elevation_deg)
    head = "| platform-end tension | " + " | ".join(f"{s:g} m" for s in SPANS) + " |"
    lines = [head, "|---:|" + "---:|" * len(SPANS)]
    for T in TENSIONS:
        cells = []
        for s in SPANS:
            x, z = s * math.cos(th), s * math.sin(th)
            L0, H, V = C.catenary_unstrained_length(x, z, T, CABLE.EA, w)
            sag = C.catenary_sag(H, V, L0, CABLE.EA, w, normal=True)
            cells.append(f"{100 * sag:.3g}")
        lines.append(f"| {T:g} N | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def cogiro_frequencies(position: tuple[float, float, float] = (0.0, 0.0, 1.5)) -> str:
    """Markdown: CoGiRo's platform-cable natural frequencies at a pose (R = I) and the RK4 step they allow.

    Axial stiffness only (k_i = EA / L_i, straight cables); mass matrix about the platform origin with
    the CoM offset and inertia of field.md section 2.
    """
    m = 91.058
    com = np.array([-0.034, -0.013, 0.264])
    I_G = np.array([[36.598, -0.453, 3.012], [-0.453, 35.982, -1.539], [3.012, -1.539, 25.439]])
    cx = np.array([[0, -com[2], com[1]], [com[2], 0, -com[0]], [-com[1], com[0], 0]])
    M = np.block([[m * np.eye(3), -m * cx], [m * cx, I_G + m * cx.T @ cx]])
    Bw = POINTS + np.asarray(position)
    d = ANCHORS - Bw
    L = np.linalg.norm(d, axis=1)
    u = d / L[:, None]
    W = np.vstack([u.T, np.cross(POINTS, u).T])
    lines = ["| cable | E | highest frequency | RK4 step limit (margin 0.8) |", "|---|---:|---:|---:|"]
    for E in (17e9, 120e9):
        data = C.CableData.from_modulus(E, 8.2051e-6, mass_per_length=0.064)
        om = C.natural_frequencies(C.platform_stiffness(W, data.stiffness(L)), M)
        lines.append(
            f"| CoGiRo steel | {E / 1e9:g} GPa | {om[-1]:.4g} rad/s ({om[-1] / (2 * math.pi):.3g} Hz) "
            f"| {1e3 * C.rk4_max_step(float(om[-1])):.3g} ms |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.cables", description=__doc__)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--tables", action="store_true", help="print the tables of docs/cables.md instead")
    args = parser.parse_args(argv)
    if args.tables:
        print(f"Hefty vs catenary, {CABLE.name} (EA = {CABLE.EA:.4g} N, {CABLE.mass_per_length} kg/m, g = {G}),")
        print(f"worst over chord elevations {', '.join(f'{e:g}' for e in ELEVATIONS_DEG)} deg:\n")
        print(hefty_table())
        print("\nSag normal to the chord (cm), chord elevation 20 deg:\n")
        print(sag_table())
        print("\nCoGiRo platform on straight elastic cables at (0, 0, 1.5) m, R = I:\n")
        print(cogiro_frequencies())
        return 0
    for r in run(args.quick):
        print(f"{r['name']}: {r['value']:.4g} {r['unit']} ({r['note']})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
