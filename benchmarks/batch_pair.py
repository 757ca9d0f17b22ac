"""400 runs of paper-case2 on 2 worker processes, min of 3: the same script for two trees, run alternately.

``python -m benchmarks.batch_pair main`` for this tree; for 92505f9:
``git archive 92505f9 | tar -x -C /tmp/b925 && PYTHONPATH=/tmp/b925/src python benchmarks/batch_pair.py 92505f9``.
``python -m benchmarks.batch_pair --floor`` prints what the 10,000 runs would take on 2 processes at the per-step time
of ``../shared/perf/limit.c`` (plain C, compiled and run now, 1 sub-step): the floor of the 10,000-run target.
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


def c_floor() -> None:
    from benchmarks.versus_baseline import _limit_c

    exp = load_experiment("paper-case2")
    steps = exp.simulation.n_steps
    ns = _limit_c().get(1)
    if ns is None:
        sys.exit("limit.c could not be built (gcc or ../shared/perf/limit.c missing)")
    seconds = 10000 * steps * ns * 1e-9 / 2
    print(f"limit.c: {ns:.0f} ns per control step -> 10,000 runs of {steps} steps on 2 processes: {seconds:.1f} s")


if __name__ == "__main__":
    if sys.argv[1:] == ["--floor"]:
        c_floor()
    else:
        main(sys.argv[1] if len(sys.argv) > 1 else "this tree")
