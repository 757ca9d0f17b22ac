"""The second ``cdprlab run paper-case2``: process launch until its compiled loop starts, for two trees, alternating.

``python -m benchmarks.launch_pair`` runs this tree and 92505f9 (extracted with ``git archive`` into
``~/.cache/cdprlab/bench-92505f9``, as :mod:`benchmarks.versus_baseline` does; ``--other SRC`` takes another
tree's ``src`` folder instead) in fresh processes, one after the other, ``--rounds`` times (default 7), after
one warm run each (caches filled); it prints the minimum and the median of each and their ratio. The probe
wraps the loop of either tree (``compiled_loop`` of the component core, ``closed_loop`` of 92505f9) so that it
prints the wall-clock time when the loop is called. Beside them it times the floor any numba program pays: a
fresh ``python`` that imports numpy and numba and makes one call of a cached ``@njit`` function (a module written
in the temporary folder, its cache filled in the warm round).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks.versus_baseline import BASELINE, _baseline_src

ROOT = Path(__file__).resolve().parents[1]
FLOOR_NAME = "floor (import numpy and numba, one cached njit call)"

PROBE = """
import sys, time
import cdprlab.simulation as S

class _Probe:
    def __init__(self, dispatcher):
        self._d = dispatcher
    def __getattr__(self, name):
        return getattr(self._d, name)
    def __call__(self, *args):
        print("LOOP_START", time.time(), file=sys.stderr, flush=True)
        return self._d(*args)

if hasattr(S, "compiled_loop"):
    _made = S.compiled_loop
    S.compiled_loop = lambda steps: _Probe(_made(steps))
else:
    S.closed_loop = _Probe(S.closed_loop)
from cdprlab.cli import main
sys.argv = ["cdprlab", *sys.argv[1:]]
main()
"""


def launch(src: Path, out: Path) -> float:
    """Seconds from launching a fresh ``python`` until the loop of ``cdprlab run paper-case2`` starts."""
    env = dict(os.environ, PYTHONPATH=str(src))
    launched = time.time()
    done = subprocess.run(
        [sys.executable, "-c", PROBE, "run", "paper-case2", "--out", str(out)],
        capture_output=True,
        text=True,
        env=env,
    )
    if done.returncode != 0:
        sys.exit(f"cdprlab run paper-case2 with {src} failed ({done.returncode}):\n{done.stderr}")
    stamp = next(line for line in done.stderr.splitlines() if line.startswith("LOOP_START "))
    return float(stamp.split()[1]) - launched


FLOOR_MODULE = """
import numpy as np
from numba import njit


@njit(cache=True)
def total(x):
    s = 0.0
    for v in x:
        s += v
    return s
"""

FLOOR = """
import sys, time
import numpy as np
import floor_module
floor_module.total(np.ones(3))
print("LOOP_START", time.time(), file=sys.stderr, flush=True)
"""


def floor(folder: Path) -> float:
    """Seconds from launching a fresh ``python`` until one cached ``@njit`` call has returned (import numpy, numba)."""
    env = dict(os.environ, PYTHONPATH=str(folder))
    launched = time.time()
    done = subprocess.run([sys.executable, "-c", FLOOR], capture_output=True, text=True, env=env, check=True)
    stamp = next(line for line in done.stderr.splitlines() if line.startswith("LOOP_START "))
    return float(stamp.split()[1]) - launched


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--other", type=Path, help=f"the other tree's src folder (default: {BASELINE}'s)")
    args = parser.parse_args()
    old_src = args.other or _baseline_src()
    if old_src is None:
        sys.exit(f"cannot extract {BASELINE} with git archive (not a git checkout?)")
    other = str(args.other) if args.other else BASELINE
    trees = {"this tree": ROOT / "src", other: old_src}
    times: dict[str, list[float]] = {name: [] for name in [*trees, FLOOR_NAME]}
    with tempfile.TemporaryDirectory(prefix="cdprlab-launch-") as tmp:
        (Path(tmp) / "floor_module.py").write_text(FLOOR_MODULE)
        for i in range(args.rounds + 1):
            for j, (name, src) in enumerate(trees.items()):
                seconds = launch(src, Path(tmp) / f"tree{j}-run{i}")
                if i > 0:  # the first round fills the caches
                    times[name].append(seconds)
            seconds = floor(Path(tmp))
            if i > 0:
                times[FLOOR_NAME].append(seconds)
    for name, ts in times.items():
        print(f"{name}: launch -> loop min {min(ts):.3f} s, median {statistics.median(ts):.3f} s ({len(ts)} runs)")
    new, old = times["this tree"], times[other]
    print(
        f"ratio this tree / {other}: minima {min(new) / min(old):.2f}, medians "
        f"{statistics.median(new) / statistics.median(old):.2f}; this tree / floor: minima "
        f"{min(new) / min(times[FLOOR_NAME]):.2f}; load average {os.getloadavg()[0]:.2f}"
    )


if __name__ == "__main__":
    main()
