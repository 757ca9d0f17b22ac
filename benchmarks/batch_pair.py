"""400 runs of paper-case2 on 2 worker processes, min of 3: the same script for two trees, run alternately.

``python -m benchmarks.batch_pair main`` for this tree; for 92505f9:
``git archive 92505f9 | tar -x -C /tmp/b925 && PYTHONPATH=/tmp/b925/src python benchmarks/batch_pair.py 92505f9``.
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ProcessPoolExecutor

from cdprlab.batch import simulate_many
from cdprlab.experiment import load_experiment

RUNS = 400


def main(label: str) -> None:
    exp = load_experiment("paper-case2")
    with ProcessPoolExecutor(2) as two:
        simulate_many(exp, [{}] * 4, executor=two)  # warm: imports, cache loads
        times = []
        for _ in range(3):
            start = time.perf_counter()
            simulate_many(exp, [{}] * RUNS, executor=two)
            times.append(time.perf_counter() - start)
    best = min(times)
    print(f"{label}: {RUNS} runs on 2 processes, min of 3: {best:.2f} s -> 10,000 runs {best * 10000 / RUNS:.1f} s")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "this tree")
