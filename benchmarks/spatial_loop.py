"""The spatial closed loop (``ipanema3-helix``) per control step, side by side with ../shared/perf/limit_spatial.c.

Rows: cdprlab's loop time per control step (the loop alone, ``Result.wall_time``) with 1 and 10 plant
sub-steps, median and minimum over the repeats, and the same for limit_spatial.c (a plain C99 loop of
IPAnema 3 with the same kind of model, controller and r = 2 allocation), compiled at run time with
``gcc -std=c99 -O2 -march=native`` in a temporary folder (never in the repository) and run in the same
benchmark, right after cdprlab's runs; the ratio cdprlab / C per control step, of the medians and of
the minima (the minima say more on a loaded machine). The C program times its own 10 s runs (median
and min over 20). Skipped, with a row saying so, when gcc or the C file is missing.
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


def cdprlab_costs(repeats: int) -> dict[int, tuple[float, float]]:
    """{substeps: (median, min) loop time per control step (us)} of ipanema3-helix."""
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
        out[sub] = (statistics.median(per_step), min(per_step))
    return out


def limit_costs(source: Path = LIMIT) -> tuple[dict[int, tuple[float, float]], str]:
    """{substeps: (median, min) us per control step} printed by limit_spatial.c, or ({}, why not)."""
    gcc = shutil.which("gcc")
    if gcc is None or not source.is_file():
        return {}, f"limit_spatial.c not run: {'gcc not found' if gcc is None else f'{source} not found'}"
    with tempfile.TemporaryDirectory(prefix="cdprlab-limit-") as tmp:
        c_file = Path(tmp) / "limit_spatial.c"
        shutil.copy(source, c_file)
        exe = Path(tmp) / "limit_spatial"
        subprocess.run([gcc, "-std=c99", "-O2", "-march=native", "-o", str(exe), str(c_file), "-lm"], check=True)
        text = subprocess.run([str(exe)], check=True, capture_output=True, text=True, timeout=1800).stdout
    out: dict[int, tuple[float, float]] = {}
    current = None
    for line in text.splitlines():
        if m := _RUN.search(line):
            current = int(m.group(1))
        elif (m := _STEP.search(line)) and current is not None:
            out[current] = (float(m.group(1)) / 1e3, float(m.group(2)) / 1e3)
            current = None
    return out, "" if out else "limit_spatial.c printed no timings"


def run(quick: bool) -> list[Row]:
    """cdprlab's spatial loop against limit_spatial.c, same run."""
    ours = cdprlab_costs(5 if quick else 20)
    c, note = limit_costs()
    rows = []
    for sub in (1, 10):
        med, low = ours[sub]
        rows.append(row(f"ipanema3-helix, {sub} plant sub-step(s), median per control step", med, "us"))
        rows.append(row(f"ipanema3-helix, {sub} plant sub-step(s), min per control step", low, "us"))
        rows.append(row(f"ipanema3-helix, {sub} plant sub-step(s), real time / loop time (median)", 1e3 / med, "x"))
        if sub in c:
            cmed, clow = c[sub]
            rows.append(row(f"limit_spatial.c, {sub} sub-step(s), median per control step", cmed, "us"))
            rows.append(row(f"limit_spatial.c, {sub} sub-step(s), min per control step", clow, "us"))
            target = f"<= {TARGET}x"
            rows.append(
                row(f"ratio cdprlab / C, {sub} sub-step(s), medians", med / cmed, "x", target, med / cmed <= TARGET)
            )
            rows.append(
                row(f"ratio cdprlab / C, {sub} sub-step(s), minima", low / clow, "x", target, low / clow <= TARGET)
            )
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
