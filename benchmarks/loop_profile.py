"""Where a preset's compiled loop spends its time, function by function, from ``perf`` samples.

The loop runs for a few seconds under ``perf record`` (a software clock, 4 kHz; no hardware counters needed). A
child process compiles everything afresh (an empty numba cache of its own, so that numba keeps the LLVM modules),
then writes ``/tmp/perf-PID.map`` with the address of every function of every compiled library, which is how perf
names code that a JIT wrote. The table gives each compiled function's share of the loop's samples and that share
of the measured time per control step. Functions inlined into their caller (numba's ``inline="always"``, LLVM's
own inlining) count as their caller: the loop function's row is its inlined steps, the stage arithmetic and the
calls' argument passing.

Run: ``python -m benchmarks.loop_profile [--preset NAME] [--substeps N] [--seconds S]``. Needs Linux ``perf``;
takes the compile time of the preset's loop plus S seconds. Not part of ``python -m benchmarks`` (a diagnosis).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter


def _child(preset: str, substeps: int, seconds: float) -> None:
    import gc

    from numba.core.registry import CPUDispatcher

    from cdprlab.experiment import load_experiment
    from cdprlab.simulation import build_run, simulate

    exp = load_experiment(preset, {"simulation.plant_substeps": substeps})
    simulate(exp)
    run = build_run(exp)
    symbols = set()
    for obj in gc.get_objects():
        if isinstance(obj, CPUDispatcher):
            for cres in obj.overloads.values():
                module = getattr(cres.library, "_final_module", None)
                for fn in module.functions if module is not None else ():
                    if not fn.is_declaration:
                        address = cres.library.get_pointer_to_function(fn.name)
                        if address:
                            symbols.add((address, fn.name))
    ordered = sorted(symbols)
    with open(f"/tmp/perf-{os.getpid()}.map", "w") as out:
        for (address, name), (following, _) in zip(ordered, ordered[1:] + [(ordered[-1][0] + 4096, "")], strict=True):
            out.write(f"{address:x} {min(following - address, 1 << 20):x} {name}\n")
    runs, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        run.loop(*run.args)
        runs += 1
    elapsed = time.perf_counter() - start
    print(f"PER_STEP_NS {elapsed / (runs * exp.simulation.n_steps) * 1e9:.1f} RUNS {runs}")


def _short(symbol: str) -> str:
    """cdprlab.models.spatial.plant_rhs_tensions from numba's mangled name."""
    match = re.match(r"_ZN(.*?)B\d+v\d+", symbol)
    if not match:
        return symbol[:60]
    body, parts = match.group(1), []
    while body:
        length = re.match(r"\d+", body)
        if not length:
            break
        n = int(length.group(0))
        body = body[len(length.group(0)) :]
        parts.append(body[:n])
        body = body[n:]
    return ".".join(parts) or symbol[:60]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.loop_profile", description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="ipanema3-helix")
    parser.add_argument("--substeps", type=int, default=1)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        _child(args.preset, args.substeps, args.seconds)
        return 0
    if shutil.which("perf") is None:
        print("loop_profile: needs Linux perf on the PATH", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "numba"))
        data = os.path.join(tmp, "perf.data")
        child = [sys.executable, "-m", "benchmarks.loop_profile", "--child", "--preset", args.preset]
        child += ["--substeps", str(args.substeps), "--seconds", str(args.seconds)]
        done = subprocess.run(
            ["perf", "record", "-q", "-F", "4000", "-o", data, "--", *child],
            env=env, capture_output=True, text=True, check=False,
        )  # fmt: skip
        match = re.search(r"PER_STEP_NS ([\d.]+) RUNS (\d+)", done.stdout)
        if done.returncode != 0 or not match:
            print(done.stdout + done.stderr, file=sys.stderr)
            return 1
        per_step = float(match.group(1))
        samples = ["perf", "script", "-i", data, "-F", "ip,sym"]
        script = subprocess.run(samples, capture_output=True, text=True, check=True)
    counts = Counter(line.split()[1] for line in script.stdout.splitlines() if len(line.split()) == 2)
    loop_symbols = {s: c for s, c in counts.items() if s.startswith("_ZN") and "cpython" not in s}
    total = sum(loop_symbols.values())
    merged: Counter[str] = Counter()
    for symbol, c in loop_symbols.items():
        merged[_short(symbol)] += c
    print(f"{args.preset}, {args.substeps} plant sub-step(s): {per_step:.0f} ns per control step (wall, "
          f"{match.group(2)} runs), {total} samples in compiled code")  # fmt: skip
    print(f"{'share':>6} {'ns/step':>8}  function (its specialisations merged)")
    for name, c in merged.most_common(25):
        print(f"{100 * c / total:5.1f}% {per_step * c / total:8.0f}  {name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
