"""paper-case2 per control step: this code against the baseline commit and the plain C limit, in one run.

The baseline (commit 92505f9, before the component core) is extracted with ``git archive`` into
``~/.cache/cdprlab/bench-92505f9`` (kept, so its numba cache survives between runs) and run in a
subprocess with PYTHONPATH at its ``src``; this code runs in a subprocess too. Each subprocess
warms up (compile or cache load), then times the loop alone (``Result.wall_time``) over
repeats; rounds alternate baseline and new so a change of machine load hits both, and the
minimum over all repeats is reported (the least disturbed measurement of each). The C program
``../shared/perf/limit.c`` is compiled with ``gcc -std=c99 -O2 -march=native`` and run once in
the same benchmark (its own minimum over 20 repeats).
"""

from __future__ import annotations

import json
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

BASELINE = "92505f9"
ROOT = Path(__file__).resolve().parent.parent
LIMIT_C = ROOT.parent / "shared" / "perf" / "limit.c"
if not LIMIT_C.is_file():
    LIMIT_C = Path("/work/shared/perf/limit.c")

_CHILD = r"""
import json, sys
from cdprlab.experiment import load_experiment
from cdprlab.simulation import simulate
repeats = int(sys.argv[1])
out = {}
for subs in (1, 10):
    exp = load_experiment("paper-case2", {"simulation.check_workspace": False, "simulation.plant_substeps": subs})
    simulate(exp)
    out[subs] = [simulate(exp).wall_time / exp.simulation.n_steps for _ in range(repeats)]
print(json.dumps(out))
"""


_COLD = r"""
import json, sys, time
t0 = time.perf_counter()
from cdprlab.experiment import load_experiment, preset_names
from cdprlab.simulation import simulate
compile_s = 0.0
names = sys.argv[1:] or preset_names()
for name in names:
    r = simulate(load_experiment(name, {"simulation.duration": 0.01, "simulation.check_workspace": False}))
    compile_s += r.info["load_time"]
print(json.dumps({"compile_s": compile_s, "process_s": time.perf_counter() - t0}))
"""


def cold_compile(src: Path, presets: tuple[str, ...] = ()) -> dict[str, float]:
    """Compile the loops of ``presets`` (default: every preset of ``src``) in a fresh process with empty
    numba and cdprlab caches."""
    with tempfile.TemporaryDirectory(prefix="cdprlab-cold-") as cache:
        env = {**os.environ, "PYTHONPATH": str(src), "NUMBA_CACHE_DIR": cache, "CDPRLAB_CACHE_DIR": cache}
        cmd = [sys.executable, "-c", _COLD, *presets]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    # the process's CPU time (user + system), less inflated than the wall time on a shared machine
    out["cpu_s"] = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return out


def _baseline_src() -> Path | None:
    folder = Path.home() / ".cache" / "cdprlab" / f"bench-{BASELINE}"
    if not (folder / "src" / "cdprlab").is_dir():
        folder.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", BASELINE, "src"], capture_output=True)
        if archive.returncode != 0:
            return None
        subprocess.run(["tar", "-x", "-C", str(folder)], input=archive.stdout, check=True)
    return folder / "src"


def _child(src: Path, repeats: int) -> dict[int, list[float]]:
    env = {**os.environ, "PYTHONPATH": str(src)}
    proc = subprocess.run(
        [sys.executable, "-c", _CHILD, str(repeats)], env=env, capture_output=True, text=True, check=True
    )
    data = json.loads(proc.stdout.strip().splitlines()[-1])
    return {int(k): v for k, v in data.items()}


def _limit_c() -> dict[int, float]:
    """Minimum ns per control step of limit.c for 1 and 10 sub-steps ({} without gcc or the file)."""
    if shutil.which("gcc") is None or not LIMIT_C.is_file():
        return {}
    with tempfile.TemporaryDirectory(prefix="cdprlab-limit-") as tmp:
        exe = Path(tmp) / "limit"
        subprocess.run(["gcc", "-std=c99", "-O2", "-march=native", "-o", str(exe), str(LIMIT_C), "-lm"], check=True)
        text = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    out: dict[int, float] = {}
    for subs, block in re.findall(r"10 s run, +(\d+) plant sub-step\(s\).*?\n(.*?wall per 10 s run.*?)\n", text, re.S):
        found = re.search(r"min ([0-9.]+)", block)
        if found:
            out[int(subs)] = float(found.group(1)) * 1e-3 / 10000 * 1e9
    return out


def measure(quick: bool) -> dict[str, Any]:
    rounds, repeats = (2, 3) if quick else (4, 5)
    base_src = _baseline_src()
    new: dict[int, list[float]] = {1: [], 10: []}
    old: dict[int, list[float]] = {1: [], 10: []}
    for _ in range(rounds):
        if base_src is not None:
            for k, v in _child(base_src, repeats).items():
                old[k].extend(v)
        for k, v in _child(ROOT / "src", repeats).items():
            new[k].extend(v)
    out: dict[str, Any] = {"new": new, "baseline": old if base_src is not None else None, "limit_c": _limit_c()}
    if not quick:
        out["cold_new"] = cold_compile(ROOT / "src")
        if base_src is not None:
            out.update(cold_versus(base_src))
    return out


def baseline_presets(base_src: Path) -> tuple[str, ...]:
    """The presets the baseline commit has (the cold compile ratio compares the same loops on both sides)."""
    return tuple(sorted(p.stem for p in (base_src / "cdprlab" / "data" / "experiments").glob("*.toml")))


def cold_versus(base_src: Path, rounds: int = 1) -> dict[str, Any]:
    """Cold compiles of the baseline's presets, alternating baseline and this code (the machine's load
    varies), with the load average before each."""
    names = baseline_presets(base_src)
    runs: list[dict[str, Any]] = []
    for _ in range(rounds):
        for side, src in (("baseline", base_src), ("new", ROOT / "src")):
            load = os.getloadavg()[0]
            runs.append({"side": side, "load_1min": round(load, 2), **cold_compile(src, names)})
    return {
        "cold_presets": list(names),
        "cold_runs": runs,
        "cold_baseline": {"compile_s": min(r["compile_s"] for r in runs if r["side"] == "baseline")},
        "cold_new_same_presets": {"compile_s": min(r["compile_s"] for r in runs if r["side"] == "new")},
        "cold_cpu_baseline": min(r["cpu_s"] for r in runs if r["side"] == "baseline"),
        "cold_cpu_new": min(r["cpu_s"] for r in runs if r["side"] == "new"),
    }


def versus_baseline(quick: bool) -> list[dict[str, Any]]:
    """Rows for benchmarks/__main__.py: ns per step, ratio to the baseline (target <= 1.10) and to C."""
    from benchmarks.rows import row

    got = measure(quick)
    rows = []
    for subs in (1, 10):
        new = min(got["new"][subs]) * 1e9
        rows.append(row("versus baseline", f"paper-case2, {subs} sub-step(s), this code (min)", new, "ns/step"))
        if got["baseline"]:
            old = min(got["baseline"][subs]) * 1e9
            rows.append(row("versus baseline", f"paper-case2, {subs} sub-step(s), {BASELINE} (min)", old, "ns/step"))
            ratio = new / old
            rows.append(
                row("versus baseline", f"paper-case2, {subs} sub-step(s): new / {BASELINE}", ratio, "x", "<= 1.10")
            )
            rows[-1]["meets"] = ratio <= 1.10
        c = got["limit_c"].get(subs)
        if c:
            rows.append(row("versus baseline", f"paper-case2, {subs} sub-step(s), limit.c (min)", c, "ns/step"))
            rows.append(row("versus baseline", f"paper-case2, {subs} sub-step(s): new / limit.c", new / c, "x"))
    if "cold_new" in got:
        rows.append(row("compile", "cold compile of every preset's loop, this code", got["cold_new"]["compile_s"], "s"))
        if got.get("cold_baseline"):
            new_s = got["cold_new_same_presets"]["compile_s"]
            old_s = got["cold_baseline"]["compile_s"]
            what = f"cold compile of the {len(got['cold_presets'])} presets {BASELINE} has"
            rows.append(row("compile", f"{what}, this code", new_s, "s"))
            rows.append(row("compile", f"{what}, {BASELINE}", old_s, "s"))
            rows.append(row("compile", "cold compile: new / baseline", new_s / old_s, "x", "<= 2", new_s / old_s <= 2))
            cpu = got["cold_cpu_new"] / got["cold_cpu_baseline"]
            rows.append(row("compile", "cold compile, CPU time: new / baseline", cpu, "x", "<= 2", cpu <= 2))
    return rows


if __name__ == "__main__":
    if "--cold" in sys.argv:  # only the cold compiles of the baseline's presets, alternating old and new
        base = _baseline_src()
        if base is None:
            raise SystemExit(f"cannot extract {BASELINE}")
        n_rounds = int(sys.argv[sys.argv.index("--cold") + 1]) if sys.argv[-1] != "--cold" else 1
        print(json.dumps(cold_versus(base, n_rounds), indent=1))
    else:
        print(json.dumps(measure("--quick" in sys.argv), indent=1))
