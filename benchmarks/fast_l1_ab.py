"""fast-L1 step of two or more source versions of ``cdprlab/fractional/fast_l1.py``, side by side in one process.

Each version's ``fast_l1_step`` is loaded from its file (under its own module name) and driven by the same compiled
loop: both FO-SMC operators (orders 0.8 and 0.2) on ``channels`` channels, 20,000 steps per run, runs alternating
between the versions, CPU time of this thread, minimum over 25 rounds (ns per control step, both operators). The
dispatcher's own work (the first-sample and horizon branches, the call) is outside, the same for every version.
Also checks that every version gives the same outputs and states, bit for bit.

Run: ``python -m benchmarks.fast_l1_ab CHANNELS NAME=PATH [NAME=PATH ...]``, e.g. with an older tree extracted by
``git archive``: ``python -m benchmarks.fast_l1_ab 6 main=/tmp/main/src/cdprlab/fractional/fast_l1.py
new=src/cdprlab/fractional/fast_l1.py``. Not part of ``python -m benchmarks`` (it needs an older source).
"""

from __future__ import annotations

import importlib.util
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from cdprlab.fractional import Caputo, caputo_step
from cdprlab.jit import NO_RUNTIME


def _load(name: str, path: str, folder: str) -> Any:
    # a copy in a temporary folder: numba's cache of the copy stays there (a file loaded under another module name
    # would otherwise leave cache entries beside the package's own that name that module)
    copy = Path(folder) / f"{name}.py"
    shutil.copyfile(path, copy)
    spec = importlib.util.spec_from_file_location(name, copy)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # the dataclass in the file looks its module up
    spec.loader.exec_module(module)
    return module


def _driver(step: Any) -> Any:
    @njit(**NO_RUNTIME)
    def drive(p1, s1, p2, s2, xs, out):
        nch = int(p1[3])
        for i in range(xs.shape[0]):
            n = s1[0]
            step(p1, s1, xs[i], out, nch, int(n))
            s1[0] = n + 1.0
            n = s2[0]
            step(p2, s2, xs[i], out, nch, int(n))
            s2[0] = n + 1.0
        return out[0]

    return drive


def compare(channels: int, versions: dict[str, str], rounds: int = 25, steps: int = 20000) -> dict[str, Any]:
    """{name: ns per control step (both operators), "bitwise": bool} for the fast_l1.py files in ``versions``."""
    folder = tempfile.mkdtemp(prefix="fast_l1_ab_")
    drivers = {
        k: _driver(_load(f"fast_l1_ab_{i}", p, folder).fast_l1_step) for i, (k, p) in enumerate(versions.items())
    }
    op1 = Caputo(0.8, 1e-3, channels=channels, horizon=10**8)
    op2 = Caputo(0.2, 1e-3, channels=channels, horizon=10**8)
    xs = np.ascontiguousarray(np.random.default_rng(0).normal(size=(steps, channels)) * 1e-3)
    out = np.zeros(channels)
    best = dict.fromkeys(drivers, np.inf)
    final: dict[str, tuple[np.ndarray, ...]] = {}
    for _ in range(rounds):
        for name, drive in drivers.items():
            s1, s2 = op1.fresh_state(), op2.fresh_state()
            caputo_step(op1.code, op1.params, s1, xs[0], out)  # the first sample (dispatcher code)
            caputo_step(op2.code, op2.params, s2, xs[0], out)
            t0 = time.thread_time()
            drive(op1.params, s1, op2.params, s2, xs, out)
            best[name] = min(best[name], time.thread_time() - t0)
            final[name] = (out.copy(), s1, s2)
    ref = next(iter(final.values()))
    same = all(all(np.array_equal(a, b) for a, b in zip(ref, v, strict=True)) for v in final.values())
    result: dict[str, Any] = {k: v / steps * 1e9 for k, v in best.items()}
    result["bitwise"] = same
    return result


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) < 2:
        print(__doc__)
        return 2
    versions = dict(a.split("=", 1) for a in args[1:])
    res = compare(int(args[0]), versions)
    times = {k: round(v, 1) for k, v in res.items() if k != "bitwise"}
    print(f"channels={args[0]}, both operators, ns per step (min):", times)
    print("bit for bit the same:", res["bitwise"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
