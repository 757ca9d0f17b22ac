"""Closed-loop benchmarks: cost per control step, real-time factor, compile and load time,
run-length scaling, batch throughput, the plant alone.

Every number is measured here, now, on this machine: medians of repeats, configurations
timed side by side (round robin) so that a change of machine load hits them all. The
loop's own time is ``Result.wall_time`` (the compiled loop alone, machine code loaded
before the clock starts); ``simulate()`` adds the Python set-up around it.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from benchmarks.rows import Row, row
from cdprlab.experiment import load_experiment
from cdprlab.simulation import simulate

NO_CHECK = {"simulation.check_workspace": False}


def _median(xs: list[float]) -> float:
    return float(statistics.median(xs))


def _side_by_side(configs: dict[str, Any], repeats: int) -> dict[str, dict[str, float]]:
    """Run each experiment once to warm up, then ``repeats`` rounds of all of them in turn."""
    loop: dict[str, list[float]] = {k: [] for k in configs}
    total: dict[str, list[float]] = {k: [] for k in configs}
    for exp in configs.values():
        simulate(exp)
    for _ in range(repeats):
        for key, exp in configs.items():
            start = time.perf_counter()
            result = simulate(exp)
            total[key].append(time.perf_counter() - start)
            loop[key].append(result.wall_time)
            if not result.completed:
                raise RuntimeError(f"benchmark run {key} did not complete: {result.message}")
    out = {}
    for key, exp in configs.items():
        sim = exp.simulation
        steps = sim.n_steps
        out[key] = {
            "loop_s": _median(loop[key]),
            "simulate_s": _median(total[key]),
            "steps": steps,
            "substeps": sim.substeps,
            "duration": sim.duration,
            "spread": (max(loop[key]) - min(loop[key])) / _median(loop[key]),
        }
    return out


def control_step_costs(quick: bool) -> list[Row]:
    """paper-case2, 10 s at 1 kHz, 1 and 10 plant sub-steps, fast-l1 and l1; paper-hold; paper-case1."""
    configs = {
        "paper-case2, fast-l1, 1 sub-step": load_experiment("paper-case2", NO_CHECK),
        "paper-case2, fast-l1, 10 sub-steps": load_experiment(
            "paper-case2", {**NO_CHECK, "simulation.plant_substeps": 10}
        ),
        "paper-case2, l1, 1 sub-step": load_experiment(
            "paper-case2", {**NO_CHECK, "controller.fractional_method": "l1"}
        ),
        "paper-case2, l1, 10 sub-steps": load_experiment(
            "paper-case2", {**NO_CHECK, "controller.fractional_method": "l1", "simulation.plant_substeps": 10}
        ),
        "paper-case1 (alpha = 1), 1 sub-step": load_experiment("paper-case1", NO_CHECK),
        "paper-hold (open loop), 1 sub-step": load_experiment("paper-hold", NO_CHECK),
        "paper-hold (open loop), 10 sub-steps": load_experiment(
            "paper-hold", {**NO_CHECK, "simulation.plant_substeps": 10}
        ),
    }
    m = _side_by_side(configs, 3 if quick else 9)
    targets = {
        "paper-case2, fast-l1, 1 sub-step": 1000.0,
        "paper-case2, fast-l1, 10 sub-steps": 200.0,
    }
    rows: list[Row] = []
    for key, r in m.items():
        per_step = r["loop_s"] / r["steps"]
        rtf = r["duration"] / r["loop_s"]
        goal = targets.get(key)
        rows.append(row("control step", key, per_step * 1e6, "us/step", spread=round(r["spread"], 3)))
        rows.append(
            row(
                "real-time factor",
                key,
                rtf,
                "x real time",
                f">= {goal:g}" if goal else "",
                (rtf >= goal) if goal else None,
                loop_ms=round(r["loop_s"] * 1e3, 3),
                simulate_ms=round(r["simulate_s"] * 1e3, 3),
            )
        )
    # the plant alone: the extra 9 RK4 steps per control period of the 10 sub-step runs
    for base, ten in (
        ("paper-hold (open loop), 1 sub-step", "paper-hold (open loop), 10 sub-steps"),
        ("paper-case2, fast-l1, 1 sub-step", "paper-case2, fast-l1, 10 sub-steps"),
    ):
        a, b = m[base], m[ten]
        rk4 = (b["loop_s"] - a["loop_s"]) / (9 * a["steps"])
        rows.append(row("plant", f"one RK4 step (4 plant evaluations), {base.split(',')[0]}", rk4 * 1e9, "ns"))
    c2, c1 = m["paper-case2, fast-l1, 1 sub-step"], m["paper-case1 (alpha = 1), 1 sub-step"]
    rows.append(
        row(
            "control step",
            "fast-l1 Caputo terms in the loop (case2 - case1)",
            (c2["loop_s"] - c1["loop_s"]) / c2["steps"] * 1e9,
            "ns/step",
        )
    )
    key = "paper-case2, fast-l1, 1 sub-step"
    rows.append(
        row(
            "python",
            "simulate() set-up around the loop (workspace check off)",
            (m[key]["simulate_s"] - m[key]["loop_s"]) * 1e3,
            "ms",
        )
    )
    return rows


def workspace_check_cost(quick: bool) -> list[Row]:
    """The wrench-feasibility check simulate() runs before the loop (on by default)."""
    from cdprlab.path_check import check_path

    exp = load_experiment("paper-case2")
    check_path(exp)
    times = []
    for _ in range(2 if quick else 5):
        start = time.perf_counter()
        check_path(exp)
        times.append(time.perf_counter() - start)
    return [row("python", "workspace check of paper-case2 (10 s path, 100 Hz)", _median(times) * 1e3, "ms")]


def run_length(quick: bool) -> list[Row]:
    """Cost per control step of a 600 s run against a 10 s run (same settings); the same pair
    recording every 10th sample, which shows how much of the difference is the recording."""
    long_s = 120.0 if quick else 600.0
    dec = {"simulation.record_every": 10}
    configs = {
        "10 s": load_experiment("paper-case2", {**NO_CHECK, "simulation.duration": 10.0}),
        f"{long_s:g} s": load_experiment("paper-case2", {**NO_CHECK, "simulation.duration": long_s}),
        "10 s, every 10th": load_experiment("paper-case2", {**NO_CHECK, **dec, "simulation.duration": 10.0}),
        f"{long_s:g} s, every 10th": load_experiment("paper-case2", {**NO_CHECK, **dec, "simulation.duration": long_s}),
    }
    m = _side_by_side(configs, 1 if quick else 5)
    per = {k: v["loop_s"] / v["steps"] for k, v in m.items()}
    ratio = per[f"{long_s:g} s"] / per["10 s"]
    ratio_dec = per[f"{long_s:g} s, every 10th"] / per["10 s, every 10th"]
    return [
        row("run length", "paper-case2, 10 s run", per["10 s"] * 1e6, "us/step"),
        row("run length", f"paper-case2, {long_s:g} s run", per[f"{long_s:g} s"] * 1e6, "us/step"),
        row("run length", f"{long_s:g} s / 10 s cost per step", ratio, "ratio", "<= 1.1", ratio <= 1.1),
        row(
            "run length",
            f"{long_s:g} s / 10 s cost per step, recording every 10th sample",
            ratio_dec,
            "ratio",
        ),
    ]


_PROBE = r"""
import json, time
t0 = time.perf_counter()
from cdprlab.experiment import load_experiment
from cdprlab.simulation import simulate
t1 = time.perf_counter()
exp = load_experiment("paper-case2")
r = simulate(exp)
t2 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "load_or_compile_s": r.info["load_time"], "loop_s": r.wall_time,
                  "to_loop_start_s": t2 - t0 - r.wall_time}))
"""


def _probe(cache_dir: str) -> dict[str, float]:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir, "CDPRLAB_CACHE_DIR": cache_dir}
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, check=True)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["process_s"] = time.perf_counter() - start
    return out


def compile_and_load(quick: bool) -> list[Row]:
    """Cold: a fresh process with an empty numba cache. Warm: a fresh process, cache filled."""
    rows: list[Row] = []
    with tempfile.TemporaryDirectory(prefix="cdprlab-numba-cache-") as cache:
        if quick:
            _probe(cache)  # fill the cache, not reported in --quick
        else:
            cold = _probe(cache)
            rows.append(
                row("compile", "cold: compile the loop and its kernels (empty cache)", cold["load_or_compile_s"], "s")
            )
            rows.append(row("compile", "cold: fresh process until the loop starts", cold["to_loop_start_s"], "s"))
        warm = [_probe(cache) for _ in range(2 if quick else 3)]
    load = _median([w["load_or_compile_s"] for w in warm])
    start = _median([w["to_loop_start_s"] for w in warm])
    imp = _median([w["import_s"] for w in warm])
    rows.append(row("compile", "warm: load the loop from the cache", load, "s"))
    rows.append(row("compile", "warm: import cdprlab (fresh process)", imp, "s"))
    rows.append(
        row(
            "compile",
            "warm: fresh process until the loop starts (import, load, workspace check)",
            start,
            "s",
            "< 1",
            start < 1.0,
        )
    )
    rows.append(
        row(
            "compile",
            "warm: whole process (python -c ... simulate paper-case2)",
            _median([w["process_s"] for w in warm]),
            "s",
        )
    )
    return rows


def cli_run(quick: bool) -> list[Row]:
    """The second ``cdprlab run paper-case2`` in a fresh process (cache warm), writing its folder."""
    from benchmarks.launch_pair import PROBE

    exe = Path(sys.executable).with_name("cdprlab")
    if not exe.exists():
        return [row("compile", "cdprlab run (CLI not installed next to python)", float("nan"), "s")]
    times = []
    to_loop = []
    with tempfile.TemporaryDirectory(prefix="cdprlab-bench-run-") as tmp:
        for i in range(1 + (1 if quick else 3)):
            start = time.perf_counter()
            subprocess.run([str(exe), "run", "paper-case2", "--out", f"{tmp}/r{i}"], capture_output=True, check=True)
            if i > 0:
                times.append(time.perf_counter() - start)
        # the same command with the compiled loop wrapped so that it prints the wall-clock time
        # at which it starts: process launch -> loop start (the "starts its loop" target)
        for i in range(1 if quick else 3):
            launched = time.time()
            done = subprocess.run(
                [sys.executable, "-c", PROBE, "run", "paper-case2", "--out", f"{tmp}/p{i}"],
                capture_output=True,
                text=True,
                check=True,
            )
            stamp = next(line for line in done.stderr.splitlines() if line.startswith("LOOP_START "))
            to_loop.append(float(stamp.split()[1]) - launched)
    return [
        row("compile", "cdprlab run paper-case2 --out DIR, whole process (second run)", _median(times), "s"),
        row(
            "compile",
            "cdprlab run paper-case2: process launch until the loop starts (second run)",
            _median(to_loop),
            "s",
            "< 1",
            _median(to_loop) < 1.0,
        ),
    ]


def batch(quick: bool) -> list[Row]:
    """Runs per second of simulate_many (paper-case2, 10 s, 1 sub-step) in this process and on
    1 and 2 processes: both pools open and warm, then rounds of the three side by side (rates:
    medians over the rounds; the 2/1 ratio: median of the ratios within a round); then the
    10,000 runs on the 2 processes."""
    try:
        from cdprlab.batch import simulate_many
    except ImportError:
        simulate_many = None
    n = 40 if quick else 120
    rounds = 1 if quick else 5
    exp = load_experiment("paper-case2")

    def timed(fn: Callable[[], Any]) -> float:
        start = time.perf_counter()
        fn()
        return time.perf_counter() - start

    def runs(count: int, pool: Any) -> Callable[[], Any]:
        if simulate_many is None:  # an older cdprlab: map simulate over the pool
            return lambda: list((pool or SerialPool()).map(simulate, [exp] * count))
        return lambda: simulate_many(exp, [{}] * count, executor=pool)

    rows: list[Row] = []
    dt_10k = float("nan")
    with ProcessPoolExecutor(1) as one, ProcessPoolExecutor(2) as two:
        pools = {0: None, 1: one, 2: two}
        for workers, pool in pools.items():
            runs(2 * max(workers, 1), pool)()  # warm: import, cache load, workspace check
        times: dict[int, list[float]] = {w: [] for w in pools}
        for _ in range(rounds):
            for workers, pool in pools.items():
                times[workers].append(timed(runs(n, pool)))
        if not quick:  # the target itself, measured: 10,000 runs (seeds spawned, metrics returned)
            dt_10k = timed(runs(10000, two))
    rates = {w: n / _median(ts) for w, ts in times.items()}
    for workers, rate in rates.items():
        where = "in this process (default executor)" if workers == 0 else f"ProcessPoolExecutor({workers})"
        rows.append(row("batch", f"simulate_many, {where}", rate, "runs/s", runs=n, rounds=rounds))
    # the ratio within each round (the two pools measured one after the other), then the median:
    # the speed of this shared machine's cores drifts by tens of percent over seconds
    per_round = [t1 / t2 for t1, t2 in zip(times[1], times[2], strict=True)]
    speedup = _median(per_round)
    rows.append(
        row("batch", "2 processes / 1 process", speedup, "ratio", ">= 1.8", speedup >= 1.8, per_round=per_round)
    )
    if quick:
        label, seconds = "10,000 runs on 2 processes (extrapolated from the rate above)", 10000 / rates[2]
    else:
        label, seconds = "10,000 runs on 2 processes (measured)", dt_10k
    rows.append(row("batch", label, seconds, "s", "< 60", seconds < 60))
    return rows


class SerialPool:
    """map() in this process (the in-process rate of an older cdprlab without simulate_many)."""

    def map(self, fn: Callable[[Any], Any], items: list[Any]) -> list[Any]:
        return [fn(x) for x in items]


def caputo_kernel(quick: bool) -> list[Row]:
    """The Caputo kernel alone, 3 channels, as the controller uses it (fast-l1 against l1)."""
    import numpy as np

    from cdprlab.fractional import Caputo
    from cdprlab.fractional.operators import caputo_run

    n = 10_000
    xs = np.ascontiguousarray(np.sin(np.arange(n)[:, None] * 1e-3 * np.array([1.0, 1.3, 0.7])))
    rows = []
    for method, horizon in (("fast-l1", None), ("fast-l1", n + 2), ("l1", n + 2)):
        op = Caputo(0.8, 1e-3, channels=3, method=method, horizon=horizon)
        outs = np.empty_like(xs)
        caputo_run(op.code, op.params, op.fresh_state(), xs, outs)
        times = []
        for _ in range(3 if quick else 7):
            state = op.fresh_state()
            start = time.perf_counter()
            caputo_run(op.code, op.params, state, xs, outs)
            times.append(time.perf_counter() - start)
        extra = {"exponentials": op.size} if method == "fast-l1" else {"history": n}
        rows.append(
            row(
                "caputo",
                f"{method}, alpha = 0.8, 10^4 steps, "
                + ("horizon 10^8 steps (the controller's)" if horizon is None else "horizon 10^4 steps"),
                _median(times) / (3 * n) * 1e9,
                "ns/channel-step",
                **extra,
            )
        )
    return rows


def versus_baseline(quick: bool) -> list[Row]:
    """paper-case2 side by side with the baseline commit and limit.c (benchmarks/versus_baseline.py)."""
    from benchmarks.versus_baseline import versus_baseline as run

    return run(quick)


SUITE: list[Callable[[bool], list[Row]]] = [
    versus_baseline,
    control_step_costs,
    run_length,
    caputo_kernel,
    workspace_check_cost,
    compile_and_load,
    cli_run,
    batch,
]
