"""How real cables change FO-SMC and SMC: ``python -m cdprlab.cable_comparison``.

Runs each case with ideal cables (the rigid-cable twin preset) and with the true plant's cable models of
issue 13, under the FO-SMC (the presets' alpha = 0.8) and the SMC (alpha = 1), and prints a markdown table
of the tracking error, the chattering (total variation of the applied drum torques), the tension range,
the number of ``cable-slack`` intervals, and the largest change of the platform position and of the cable
tensions against the ideal-cable run of the same controller (same time samples). Every number is
computed by the runs; ``cdprlab reproduce cables`` (cdprlab.report.cables) runs the same cases into a
report; docs/cables.md shows the table with the command.

Cases: ipanema3-elastic (Dyneema, elastic) against ipanema3-helix (ideal); cogiro-sag (steel, catenary)
and its hefty twin against cogiro-pick (ideal). The presets cite their sources.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdprlab.experiment import Experiment, load_experiment

#: the runs: key -> (preset, overrides of that run); the same key is the run's folder name without the controller
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "ipanema3-helix": ("ipanema3-helix", {}),
    "ipanema3-elastic": ("ipanema3-elastic", {}),
    "cogiro-pick": ("cogiro-pick", {}),
    "cogiro-hefty": ("cogiro-sag", {"cables.model": "hefty"}),
    "cogiro-sag": ("cogiro-sag", {}),
}


@dataclass(frozen=True)
class CableCase:
    """One comparison: the same experiment with ideal cables (``ideal``) and with real ones (``real``),
    both keys of :data:`VARIANTS`; ``effect`` names what the real cables add ("elasticity", "sag")."""

    key: str
    label: str
    ideal: str
    real: str
    effect: str


CASES: tuple[CableCase, ...] = (
    CableCase("elastic", "IPAnema 3 helix, elastic Dyneema", "ipanema3-helix", "ipanema3-elastic", "elasticity"),
    CableCase("hefty", "CoGiRo pick, hefty steel", "cogiro-pick", "cogiro-hefty", "the cable weight (hefty model)"),
    CableCase("catenary", "CoGiRo pick, catenary steel", "cogiro-pick", "cogiro-sag", "sag (elastic catenary)"),
)


#: (key, name, overrides): the presets' FO-SMC and its alpha = 1 twin, last wins over the user's overrides
CONTROLLERS: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("fosmc", "FO-SMC", {}),
    ("smc", "SMC", {"controller.alpha": 1.0}),
)
COLUMNS = (
    ("rmse", "RMS position error (mm)", 1e3),
    ("max_error", "max position error (mm)", 1e3),
    ("chattering", "chattering: total variation of u (N m)", 1.0),
    ("tension_min", "min tension (N)", 1.0),
    ("tension_max", "max tension (N)", 1.0),
    ("d_position", "max abs(p - p_ideal) (mm)", 1e3),
    ("d_tension", "max abs(tau - tau_ideal) (N)", 1.0),
)


def experiment(variant: str, controller: str, overrides: dict[str, Any] | None = None) -> Experiment:
    """The experiment of one run: the variant's preset, its own overrides, the user's, the controller's."""
    preset, own = VARIANTS[variant] if variant in VARIANTS else (variant, {})
    ctrl = dict(next(c for k, _n, c in CONTROLLERS if k == controller))
    return load_experiment(preset, {**own, **(overrides or {}), **ctrl})


def run_command(variant: str, controller: str, overrides: dict[str, Any] | None = None) -> str:
    """The ``cdprlab run`` command line of one run (its preset with every override as --set)."""
    preset, own = VARIANTS[variant] if variant in VARIANTS else (variant, {})
    ctrl = dict(next(c for k, _n, c in CONTROLLERS if k == controller))
    return preset_command(preset, {**own, **(overrides or {}), **ctrl})


def preset_command(preset: str, overrides: dict[str, Any]) -> str:
    """``cdprlab run PRESET --set KEY=VALUE ...``, quoted for a POSIX shell."""
    import json
    import shlex

    parts = ["cdprlab", "run", preset]
    for k, v in overrides.items():
        parts += ["--set", f"{k}={json.dumps(v) if not isinstance(v, str) else v}"]
    return shlex.join(parts)


def against_ideal(result: Any, ideal: Any) -> dict[str, float]:
    """Largest |p - p_ideal| (m) and |tau - tau_ideal| (N), and the RMS tension change (N) over the shared
    samples of a real-cable run and its ideal-cable twin."""
    n = min(len(result.t), len(ideal.t))
    dtau = result.tension[:n] - ideal.tension[:n]
    return {
        "d_position": float(np.abs(result.X[:n, :3] - ideal.X[:n, :3]).max()),
        "d_tension": float(np.abs(dtau).max()),
        "rms_d_tension": float(np.sqrt(np.mean(dtau**2))),
    }


def compare(duration: float | None = None) -> list[dict[str, Any]]:
    """One row per (case, controller, cables): the metrics of COLUMNS, the slack intervals and the status."""
    from cdprlab.simulation import simulate

    extra = {} if duration is None else {"simulation.duration": duration}
    done: dict[tuple[str, str], tuple[Experiment, Any]] = {}
    rows = []
    for case in CASES:
        for ckey, cname, _c in CONTROLLERS:
            for variant in (case.ideal, case.real):
                if (variant, ckey) not in done:
                    exp = experiment(variant, ckey, extra)
                    done[(variant, ckey)] = (exp, simulate(exp, check=True))
            ideal = done[(case.ideal, ckey)][1]
            for variant in (case.ideal, case.real):
                exp, result = done[(variant, ckey)]
                model = exp.cables.model if exp.cables is not None else "ideal"
                metrics = result.metrics(["rmse", "max_error", "chattering"])
                row: dict[str, Any] = {
                    "case": case.label if variant == case.real else f"{case.label}: ideal twin",
                    "controller": f"{cname} (alpha = {exp.controller.alpha:g})",  # type: ignore[attr-defined]
                    "cables": model,
                    **metrics,
                    "tension_min": float(result.tension.min()),
                    "tension_max": float(result.tension.max()),
                    **against_ideal(result, ideal),
                    "slack_intervals": sum(e["kind"] == "cable-slack" for e in result.events),
                    "status": result.message,
                }
                rows.append(row)
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    """The rows as a markdown table (SI values scaled to the units in the headers)."""
    head = ["case", "controller", "cables"] + [title for _, title, _ in COLUMNS] + ["cable-slack intervals", "status"]
    body = [
        [row["case"], row["controller"], row["cables"]]
        + [f"{row[name] * scale:.4g}" for name, _, scale in COLUMNS]
        + [str(row["slack_intervals"]), row["status"]]
        for row in rows
    ]
    return markdown_table(head, body)


def markdown_table(head: list[str], body: list[list[str]]) -> str:
    """A markdown table of the header and the rows of cells (strings)."""
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(cells) + " |" for cells in body]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--duration", type=float, default=None, help="seconds (default: the presets' own)")
    args = parser.parse_args(argv)
    print(markdown(compare(args.duration)), end="")


if __name__ == "__main__":
    main()
