"""How real cables change FO-SMC and SMC: ``python -m cdprlab.cable_comparison``.

Runs each case with ideal cables (the rigid-cable twin preset) and with the true plant's cable models of
issue 13, under the FO-SMC (alpha = 0.8) and the SMC (alpha = 1), and prints a markdown table of the
tracking error, the chattering (total variation of the applied drum torques), the tension range, the
number of ``cable-slack`` intervals, and the largest change of the platform position and of the cable
tensions against the ideal-cable run of the same controller (same time samples). Every number is
computed by the runs; docs/cables.md shows the table with the command.

Cases: ipanema3-elastic (Dyneema, elastic) against ipanema3-helix (ideal); cogiro-sag (steel, catenary)
and its hefty twin against cogiro-pick (ideal). The presets cite their sources.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from cdprlab.experiment import load_experiment

#: (label, the ideal-cable preset, the real-cable preset, the [cables] overrides of the real-cable runs)
CASES: tuple[tuple[str, str, str, dict[str, Any]], ...] = (
    ("IPAnema 3 helix, elastic Dyneema", "ipanema3-helix", "ipanema3-elastic", {}),
    ("CoGiRo pick, hefty steel", "cogiro-pick", "cogiro-sag", {"cables.model": "hefty"}),
    ("CoGiRo pick, catenary steel", "cogiro-pick", "cogiro-sag", {}),
)
CONTROLLERS = (("FO-SMC (alpha = 0.8)", 0.8), ("SMC (alpha = 1)", 1.0))
COLUMNS = (
    ("rmse", "RMS position error (mm)", 1e3),
    ("max_error", "max position error (mm)", 1e3),
    ("chattering", "chattering: total variation of u (N m)", 1.0),
    ("tension_min", "min tension (N)", 1.0),
    ("tension_max", "max tension (N)", 1.0),
    ("d_position", "max abs(p - p_ideal) (mm)", 1e3),
    ("d_tension", "max abs(tau - tau_ideal) (N)", 1.0),
)


def compare(duration: float | None = None) -> list[dict[str, Any]]:
    """One row per (case, controller, cables): the metrics of COLUMNS, the slack intervals and the status."""
    from cdprlab.simulation import simulate

    extra = {} if duration is None else {"simulation.duration": duration}
    rows = []
    for label, ideal_preset, real_preset, over in CASES:
        for ctrl, alpha in CONTROLLERS:
            runs = {}
            for cables, preset, more in (("ideal", ideal_preset, {}), ("real", real_preset, over)):
                exp = load_experiment(preset, {**extra, "controller.alpha": alpha, **more})
                runs[cables] = (exp, simulate(exp, check=True))
            ideal = runs["ideal"][1]
            for cables, (exp, result) in runs.items():
                model = exp.cables.model if exp.cables is not None else "ideal"
                metrics = result.metrics([name for name in ("rmse", "max_error", "chattering")])
                n = min(len(result.t), len(ideal.t))
                row: dict[str, Any] = {
                    "case": label if cables == "real" else f"{label}: ideal twin",
                    "controller": ctrl,
                    "cables": model,
                    **metrics,
                    "tension_min": float(result.tension.min()),
                    "tension_max": float(result.tension.max()),
                    "d_position": float(np.abs(result.X[:n, :3] - ideal.X[:n, :3]).max()),
                    "d_tension": float(np.abs(result.tension[:n] - ideal.tension[:n]).max()),
                    "slack_intervals": sum(e["kind"] == "cable-slack" for e in result.events),
                    "status": result.message,
                }
                rows.append(row)
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    """The rows as a markdown table (SI values scaled to the units in the headers)."""
    head = ["case", "controller", "cables"] + [title for _, title, _ in COLUMNS] + ["cable-slack intervals", "status"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        cells = [row["case"], row["controller"], row["cables"]]
        cells += [f"{row[name] * scale:.4g}" for name, _, scale in COLUMNS]
        cells += [str(row["slack_intervals"]), row["status"]]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--duration", type=float, default=None, help="seconds (default: the presets' own)")
    args = parser.parse_args(argv)
    print(markdown(compare(args.duration)), end="")


if __name__ == "__main__":
    main()
