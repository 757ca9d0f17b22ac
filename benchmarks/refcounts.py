"""``python -m benchmarks.refcounts [PRESET ...]``: numba reference counts per control step.

Counts the calls of numba's ``NRT_incref`` and ``NRT_decref`` (each an atomic operation)
in the compiled loop with gdb breakpoints, for runs of 200 and 400 control steps of each
preset, and prints the difference per step (so the counts of the set-up and of the Python
calls cancel). docs/performance-log.md says why they matter. Needs gdb (Debian package
``gdb``) and permission to attach to a child process; slow (a breakpoint hit costs ~20 us).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_TARGET = """
import os, sys, time
from numba.core.runtime import nrt
from cdprlab.experiment import load_experiment
from cdprlab.simulation import simulate
exp = load_experiment(sys.argv[1], {"simulation.duration": float(sys.argv[2])})
simulate(exp)  # load every kernel first
lib = nrt.rtsys._library
print(os.getpid(), hex(lib.get_pointer_to_function("NRT_incref")), hex(lib.get_pointer_to_function("NRT_decref")),
      flush=True)
go = sys.argv[3]
while not os.path.exists(go):
    time.sleep(0.02)
simulate(exp)
"""


def count(preset: str, duration: float) -> tuple[int, int]:
    """(increfs, decrefs) of one simulate() of ``preset`` lasting ``duration`` seconds."""
    with tempfile.TemporaryDirectory() as tmp:
        go = Path(tmp) / "go"
        proc = subprocess.Popen(
            [sys.executable, "-c", _TARGET, preset, str(duration), str(go)], stdout=subprocess.PIPE, text=True
        )
        assert proc.stdout is not None
        pid, inc, dec = proc.stdout.readline().split()
        script = Path(tmp) / "gdb.cmd"
        script.write_text(
            "set pagination off\n"
            f"break *{inc}\nbreak *{dec}\nignore 1 1000000000\nignore 2 1000000000\n"
            f"shell touch {go}\ncontinue\ninfo breakpoints\n"
        )
        out = subprocess.run(
            ["gdb", "-q", "-batch", "-p", pid, "-x", str(script)], capture_output=True, text=True, timeout=1200
        ).stdout
        proc.wait(timeout=60)
    # `info breakpoints` names each breakpoint on a line of its own and adds "already hit N times" only for N > 0
    hits: dict[int, int] = {}
    current = None
    for line in out.splitlines():
        head = line.split()
        if head and head[0] in ("1", "2") and "breakpoint" in line:
            current = int(head[0])
            hits[current] = 0
        elif current is not None and "already hit" in line:
            hits[current] = int(head[3])
    if set(hits) != {1, 2}:
        raise RuntimeError(f"gdb did not list both breakpoints:\n{out}")
    return hits[1], hits[2]


def main(argv: list[str]) -> int:
    if shutil.which("gdb") is None:
        print("benchmarks.refcounts needs gdb (apt-get install gdb)", file=sys.stderr)
        return 2
    presets = argv or ["paper-case2", "paper-case1", "lemniscate-fosmc", "planar8-fosmc"]
    print(f"{'preset':20s} {'increfs/step':>13s} {'decrefs/step':>13s}")
    for preset in presets:
        start = time.perf_counter()
        (i1, d1), (i2, d2) = count(preset, 0.2), count(preset, 0.4)
        print(f"{preset:20s} {(i2 - i1) / 200:13.2f} {(d2 - d1) / 200:13.2f}   ({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
