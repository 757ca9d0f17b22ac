"""The spatial closed loop (``ipanema3-helix``) per control step, side by side with ../shared/perf/limit_spatial.c.

Rows: cdprlab's loop time per control step (the loop alone, ``Result.wall_time``) with 1 and 10 plant
sub-steps, median and minimum over the repeats, and the same for limit_spatial.c (a plain C99 loop of
IPAnema 3 with the same kind of model, controller and r = 2 allocation), compiled at run time with
``gcc -std=c99 -O2 -march=native`` in a temporary folder (never in the repository) and run in the same
benchmark, in rounds that alternate cdprlab's runs and one run of the C program (2 rounds with ``--quick``, 3
without), so that both meet the machine's changes of speed alike; the ratio cdprlab / C per control step, of the
medians, of the minima over all rounds (the minima say more on a loaded machine), and the worst of the rounds'
own ratios of minima. The C program times its own 10 s runs (median and min over 20). Skipped, with a row saying
so, when gcc or the C file is missing.
Run: ``python -m benchmarks.spatial_loop [--quick]`` (also part of ``python -m benchmarks``).
"""

from __future__ import annotations

import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from benchmarks.spatial_roles import run as role_rows
from cdprlab.experiment import load_experiment
from cdprlab.simulation import simulate

Row = dict[str, Any]
# ../shared/perf beside the checkout (a worktree one level deeper finds it one level up)
_BESIDE = [p / "shared/perf/limit_spatial.c" for p in Path(__file__).resolve().parents[2:4]]
LIMIT = Path(os.environ.get("CDPRLAB_LIMIT_SPATIAL", next((p for p in _BESIDE if p.is_file()), _BESIDE[0])))
TARGET = 1.5
# "10 s run, 10 plant sub-step(s): ..." then "... -> 5244.4 ns/control step (min 4259.1) ..."
_RUN = re.compile(r"10 s run,\s+(\d+) plant sub-step")
_STEP = re.compile(r"-> ([0-9.]+) ns/control step \(min ([0-9.]+)\)")


def row(name: str, value: float, unit: str, target: str = "", ok: bool | None = None, **extra: Any) -> Row:
    return {"group": "spatial loop", "name": name, "value": value, "unit": unit, "target": target, "meets": ok, **extra}


def cdprlab_samples(repeats: int) -> dict[int, list[float]]:
    """{substeps: loop time per control step (us) of each of ``repeats`` runs} of ipanema3-helix."""
    out = {}
    for sub in (1, 10):
        exp = load_experiment("ipanema3-helix", {"simulation.plant_substeps": sub})
        simulate(exp)  # load or compile
        per_step = []
        for _ in range(repeats):
            res = simulate(exp)
            if not res.completed:
                raise RuntimeError(f"ipanema3-helix ({sub} sub-steps) did not complete: {res.message}")
            per_step.append(res.wall_time / exp.simulation.n_steps * 1e6)
        out[sub] = per_step
    return out


def cdprlab_costs(repeats: int) -> dict[int, tuple[float, float]]:
    """{substeps: (median, min) loop time per control step (us)} of ipanema3-helix."""
    return {sub: (statistics.median(v), min(v)) for sub, v in cdprlab_samples(repeats).items()}


def _limit_timings(text: str) -> dict[int, tuple[float, float]]:
    out: dict[int, tuple[float, float]] = {}
    current = None
    for line in text.splitlines():
        if m := _RUN.search(line):
            current = int(m.group(1))
        elif (m := _STEP.search(line)) and current is not None:
            out[current] = (float(m.group(1)) / 1e3, float(m.group(2)) / 1e3)
            current = None
    return out


def side_by_side(repeats: int, rounds: int, source: Path = LIMIT) -> tuple[dict, list, str]:
    """``rounds`` rounds of (cdprlab's runs, then one run of limit_spatial.c), so that both meet the machine's
    speed phases alike: ({substeps: all cdprlab samples (us)}, [{substeps: (median, min) of C} per round], why C
    was not run ("" when it was)). limit_spatial.c is compiled with ``gcc -std=c99 -O2 -march=native`` in a
    temporary folder."""
    ours: dict[int, list[float]] = {1: [], 10: []}
    rounds_c: list[dict[int, tuple[float, float]]] = []
    gcc = shutil.which("gcc")
    note = ""
    if gcc is None or not source.is_file():
        note = f"limit_spatial.c not run: {'gcc not found' if gcc is None else f'{source} not found'}"
    with tempfile.TemporaryDirectory(prefix="cdprlab-limit-") as tmp:
        exe = Path(tmp) / "limit_spatial"
        if not note:
            c_file = Path(tmp) / "limit_spatial.c"
            shutil.copy(source, c_file)
            subprocess.run([gcc, "-std=c99", "-O2", "-march=native", "-o", str(exe), str(c_file), "-lm"], check=True)
        for _ in range(rounds):
            for sub, v in cdprlab_samples(repeats).items():
                ours[sub].extend(v)
            if not note:
                text = subprocess.run([str(exe)], check=True, capture_output=True, text=True, timeout=1800).stdout
                rounds_c.append(_limit_timings(text))
    if not note and not all(rounds_c):
        note = "limit_spatial.c printed no timings"
    return ours, rounds_c, note


def run(quick: bool) -> list[Row]:
    """cdprlab's spatial loop against limit_spatial.c, alternating in the same run."""
    repeats, rounds = (5, 2) if quick else (10, 3)
    ours, rounds_c, note = side_by_side(repeats, rounds)
    rows = []
    for sub in (1, 10):
        med, low = statistics.median(ours[sub]), min(ours[sub])
        rows.append(row(f"ipanema3-helix, {sub} plant sub-step(s), median per control step", med, "us"))
        rows.append(row(f"ipanema3-helix, {sub} plant sub-step(s), min per control step", low, "us"))
        rows.append(row(f"ipanema3-helix, {sub} plant sub-step(s), real time / loop time (median)", 1e3 / med, "x"))
        if note:
            continue
        cmed = statistics.median(r[sub][0] for r in rounds_c)
        clow = min(r[sub][1] for r in rounds_c)
        rows.append(row(f"limit_spatial.c, {sub} sub-step(s), median per control step (median of rounds)", cmed, "us"))
        rows.append(row(f"limit_spatial.c, {sub} sub-step(s), min per control step", clow, "us"))
        target = f"<= {TARGET}x"
        ratio, ratio_min = med / cmed, low / clow
        rows.append(row(f"ratio cdprlab / C, {sub} sub-step(s), medians", ratio, "x", target, ratio <= TARGET))
        rows.append(row(f"ratio cdprlab / C, {sub} sub-step(s), minima", ratio_min, "x", target, ratio_min <= TARGET))
        per_round = [min(ours[sub][k * repeats : (k + 1) * repeats]) / r[sub][1] for k, r in enumerate(rounds_c)]
        rows.append(
            row(f"ratio cdprlab / C, {sub} sub-step(s), minima, the worst of {rounds} rounds", max(per_round), "x",
                target, max(per_round) <= TARGET, rounds=per_round)
        )  # fmt: skip
    if note:
        rows.append(row(note, float("nan"), ""))
    return rows


SUITE = [run, role_rows]  # the per-role costs beside (benchmarks.spatial_roles)


def main(argv: list[str] | None = None) -> int:
    quick = "--quick" in (sys.argv[1:] if argv is None else argv)
    for r in run(quick):
        print(f"{r['name']}: {r['value']:.4g} {r['unit']} {r['target']} {'' if r['meets'] is None else r['meets']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
