"""Benchmark of cdprlab.fractional: time per channel-step and error of every method.

Signal: x = sin(t) on 3 channels at dt = 1e-3 (a 1 kHz controller), N samples.
Error: max |D - exact| with exact = t^(1-alpha) E_{2,2-alpha}(-t^2), evaluated on up to 2000
evenly spaced samples; ``max_err_vs_l1`` for fast-l1 where l1 was run. l1 / gl (full memory,
O(N^2)) are skipped above N = 10^5 (10^4 with quick=True). pycaputo's offline L1 (optional
import) is the outside reference (1 channel, O(N^2) Python loop; up to N = 10^4).

Run: ``python -m benchmarks.fractional`` or ``python benchmarks/fractional.py [--quick]``.
"""

from __future__ import annotations

import sys
import time
from typing import Any

import numpy as np

from cdprlab.fractional import METHODS, Caputo, caputo_run, mittag_leffler

ALPHA = 0.5
DT = 1e-3
CHANNELS = 3


def _time_run(op: Caputo, xs: np.ndarray, repeats: int) -> tuple[float, np.ndarray]:
    outs = np.zeros_like(xs)
    op.reset()
    op.ensure_capacity(xs.shape[0])
    caputo_run(op.code, op.params, op.state, xs[:4], outs[:4])  # compile / warm up
    times = []
    for _ in range(repeats):
        op.reset()
        t0 = time.perf_counter()
        caputo_run(op.code, op.params, op.state, xs, outs)
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), outs


def _pycaputo_l1(x: np.ndarray, n: int, repeats: int) -> tuple[float, np.ndarray] | None:
    try:
        from pycaputo.differentiation import caputo as pc_caputo
        from pycaputo.differentiation import diff
        from pycaputo.grid import make_uniform_points
    except ImportError:
        return None
    p = make_uniform_points(n, a=0.0, b=(n - 1) * DT)
    m = pc_caputo.L1(ALPHA)
    times = []
    out = np.zeros(n)
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = np.asarray(diff(m, x, p))
        times.append(time.perf_counter() - t0)
    out = out.copy()
    out[0] = 0.0  # pycaputo returns NaN at the first point
    return float(np.median(times)), out


def _note(op: Caputo) -> str:
    """The method with its options, its order and its cost, from the registry's metadata."""
    return f"{op.spec!r}; order {op.spec.order_text}; {op.spec.cost} per step; size {op.size}"


def run(quick: bool = False) -> list[dict[str, Any]]:
    """Rows: method, N, ns_per_step_per_channel, max_error (vs analytic), notes."""
    sizes = [10**3, 10**4, 10**5] if quick else [10**3, 10**4, 10**5, 10**6]
    full_max = 10**4 if quick else 10**5
    pyc_max = 10**4
    rows: list[dict[str, Any]] = []
    for n in sizes:
        t = np.arange(n) * DT
        xs = np.ascontiguousarray(np.repeat(np.sin(t)[:, None], CHANNELS, axis=1))
        idx = np.unique(np.linspace(0, n - 1, min(n, 2000)).astype(int))
        exact = t[idx] ** (1 - ALPHA) * mittag_leffler(-(t[idx] ** 2), 2.0, 2.0 - ALPHA)
        repeats = 5 if n <= 10**5 else 3
        l1_out = None
        fast_out = None
        for method, cls in METHODS.items():
            row: dict[str, Any] = {"method": method, "N": n, "alpha": ALPHA, "dt": DT}
            if cls.growable and n > full_max:
                row.update(ns_per_step_per_channel=None, max_error=None)
                row["notes"] = f"skipped: O(N^2) full memory above N={full_max}"
                rows.append(row)
                continue
            op = Caputo(ALPHA, DT, channels=CHANNELS, method=method)
            reps = repeats if not cls.growable or n <= 10**4 else 1
            sec, outs = _time_run(op, xs, reps)
            row["ns_per_step_per_channel"] = sec / (n * CHANNELS) * 1e9
            row["max_error"] = float(np.max(np.abs(outs[idx, 0] - exact)))
            row["size"] = op.size
            row["notes"] = _note(op)
            if method == "l1":
                l1_out = outs[:, 0]
            if method == "fast-l1":
                fast_out = outs[:, 0]
            rows.append(row)
        if l1_out is not None and fast_out is not None:
            for row in rows:
                if row["N"] == n and row["method"] == "fast-l1":
                    row["max_err_vs_l1"] = float(np.max(np.abs(fast_out - l1_out)))
        row = {"method": "pycaputo-L1", "N": n, "alpha": ALPHA, "dt": DT}
        res = _pycaputo_l1(xs[:, 0].copy(), n, 1) if n <= pyc_max else None
        if res is None:
            row.update(ns_per_step_per_channel=None, max_error=None)
            row["notes"] = "pycaputo not installed" if n <= pyc_max else f"skipped above N={pyc_max}"
        else:
            sec, out = res
            row["ns_per_step_per_channel"] = sec / n * 1e9
            row["max_error"] = float(np.max(np.abs(out[idx] - exact)))
            fast_ns = next(r["ns_per_step_per_channel"] for r in rows if r["N"] == n and r["method"] == "fast-l1")
            row["speedup_fast_l1"] = row["ns_per_step_per_channel"] / fast_ns
            if fast_out is not None:
                row["max_err_vs_fast_l1"] = float(np.max(np.abs(out - fast_out)))
            row["notes"] = "offline L1 (outside reference), 1 channel"
        rows.append(row)
    return rows


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    rows = run(quick="--quick" in argv)
    cols = ["method", "N", "ns_per_step_per_channel", "max_error", "notes"]
    print(f"{'method':12s} {'N':>8s} {'ns/ch-step':>11s} {'max_error':>10s}  notes")
    for r in rows:
        extra = ""
        if "max_err_vs_l1" in r:
            extra += f"; |fast-l1 - l1| = {r['max_err_vs_l1']:.2e}"
        if "speedup_fast_l1" in r:
            extra += f"; fast-l1 is {r['speedup_fast_l1']:.0f}x faster"
        print(f"{r[cols[0]]:12s} {r['N']:>8d} {_fmt(r[cols[2]]):>11s} {_fmt(r[cols[3]]):>10s}  {r['notes']}{extra}")


if __name__ == "__main__":
    main()
