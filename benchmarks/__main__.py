"""``python -m benchmarks [--quick] [--out FILE]``: run the suite, print a table, write JSON.

The JSON (default benchmarks/results/latest.json) holds the machine, the command, every row
and the fractional benchmark's rows; a Markdown copy of the table goes next to it (.md).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

from benchmarks.closed_loop import SUITE
from benchmarks.machine import machine_info
from benchmarks.rows import fmt as _fmt
from benchmarks.rows import markdown, text_table
from benchmarks.sensing import SUITE as SENSING_SUITE
from benchmarks.spatial import SUITE as SPATIAL_SUITE
from benchmarks.spatial_loop import SUITE as SPATIAL_LOOP_SUITE

HERE = Path(__file__).resolve().parent


def fractional_rows(quick: bool) -> tuple[list[dict[str, Any]], str]:
    try:
        from benchmarks import fractional  # written with the fractional operators (its own issue)
    except ImportError:
        return [], "benchmarks/fractional.py not found: fractional benchmark skipped"
    return list(fractional.run(quick)), ""


def fotf_rows(quick: bool) -> list[dict[str, Any]]:
    from benchmarks import fotf  # frequency-domain FO analysis against naive loops (docs/fotf.md)

    return list(fotf.run(quick))


def cable_rows(quick: bool) -> list[dict[str, Any]]:
    from benchmarks import cables  # catenary kernel per solve (docs/cables.md)

    return list(cables.run(quick))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer repeats, shorter long run, no cold compile")
    parser.add_argument("--out", type=Path, default=HERE / "results" / "latest.json", help="JSON file to write")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    info = machine_info()
    print(f"machine: {info['cpu']}, {info['cores']} cores, numpy {info['numpy']}, numba {info['numba']}")
    rows: list[dict[str, Any]] = []
    for bench in [*SUITE, *SPATIAL_SUITE, *SPATIAL_LOOP_SUITE, *SENSING_SUITE]:
        t = time.perf_counter()
        got = bench(args.quick)
        rows.extend(got)
        print(f"  {bench.__name__}: {time.perf_counter() - t:.1f} s", file=sys.stderr)
    t = time.perf_counter()
    rows.extend(cable_rows(args.quick))
    print(f"  cable_rows: {time.perf_counter() - t:.1f} s", file=sys.stderr)
    from benchmarks import workspace as workspace_bench  # workspace analysis (benchmarks/workspace.py)

    rows.extend(workspace_bench.run(args.quick))
    frac, note = fractional_rows(args.quick)
    print()
    print(text_table(rows))
    if frac:
        print("\nfractional operators (benchmarks/fractional.py):")
        keys = list(dict.fromkeys(k for r in frac for k in r))
        print("  " + " | ".join(keys))
        for r in frac:
            print("  " + " | ".join(_fmt(r.get(k, "")) for k in keys))
    elif note:
        print("\n" + note)
    fo = fotf_rows(args.quick)
    print("\nFO transfer functions (benchmarks/fotf.py):")
    for r in fo:
        print("  " + " | ".join(f"{k} {_fmt(v)}" for k, v in r.items()))
    command = "python -m benchmarks" + (" --quick" if args.quick else "")
    try:
        info["load_average_at_end"] = [round(x, 2) for x in os.getloadavg()]
    except OSError:
        pass
    doc = {
        "command": command,
        "quick": args.quick,
        "machine": info,
        "seconds": round(time.perf_counter() - started, 1),
        "rows": rows,
        "fractional": frac,
        "fotf": fo,
        "notes": [note] if note else [],
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(doc, indent=2, default=float) + "\n")
    tmp.replace(args.out)
    md = (
        f"Measured with `{command}` on {info['cpu']} ({info['cores']} cores), "
        f"numpy {info['numpy']}, numba {info['numba']}.\n\n" + markdown(rows) + "\n"
    )
    args.out.with_suffix(".md").write_text(md)
    print(f"\nwritten: {args.out} and {args.out.with_suffix('.md')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
