"""What the inverse kinematics with sag buys a joint-space controller: ``python -m cdprlab.sag_comparison``.

CoGiRo on sagging steel cables (the true plant of cogiro-sag: catenary cables, a 10 % heavier payload),
point to point, under the joint-space drum PD of :mod:`cdprlab.control.joint` with the rigid IK
(``cogiro-sag-joint``) and with the IK with sag (``cogiro-sag-compensated``), at the presets' gains and
with a 10x stiffer drum loop, and with the exact payload (``uncertainty.mass_scale = 1``) to separate the
sag from the model error. Each row is computed from one run: RMS and largest position error over the run,
the error at its end (at rest at the goal), the tension range and the counts of infeasible feed-forward
allocations and failed catenary IKs. docs/cables.md ("Joint-space control") shows the table.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

import numpy as np

from cdprlab.cable_comparison import markdown_table
from cdprlab.experiment import load_experiment

#: (label, preset) of the two inverse kinematics
PRESETS = (("rigid IK (chord)", "cogiro-sag-joint"), ("IK with sag (catenary)", "cogiro-sag-compensated"))
#: (label, overrides) of the variants every preset runs
VARIANTS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("preset gains, payload +10 %", {}),
    ("preset gains, exact payload", {"uncertainty.mass_scale": 1.0, "uncertainty.inertia_scale": 1.0}),
    ("Kp = 1000, Kd = 24, payload +10 %", {"controller.Kp": 1000.0, "controller.Kd": 24.0}),
)
COLUMNS = (
    ("rmse", "RMS position error (mm)", 1e3),
    ("max_error", "max position error (mm)", 1e3),
    ("final_error", "position error at the end (mm)", 1e3),
    ("tension_min", "min tension (N)", 1.0),
    ("tension_max", "max tension (N)", 1.0),
)


def compare_sag_compensation(
    duration: float | None = None,
    overrides: dict[str, Any] | None = None,
    results: dict[tuple[str, str], Any] | None = None,
    progress: Callable[[], None] | None = None,
) -> list[dict[str, Any]]:
    """One row per (inverse kinematics, variant), computed from its run.

    ``overrides`` (dotted keys) apply to every run before the variant's own; ``results``, when given, receives
    each run's Result under (variant, ik); ``progress`` is called after each run.

    Returns
    -------
    list of dict
        ``ik``, ``variant``, ``preset``, ``overrides`` (every override of the run), ``rmse``, ``max_error``,
        ``final_error`` (m, the position error |p_d - p| at the last sample), ``tension_min``, ``tension_max`` (N),
        ``feedforward_infeasible_steps``, ``sag_ik_failures``, ``status``.
    """
    from cdprlab.simulation import simulate

    extra = dict(overrides or {}) | ({} if duration is None else {"simulation.duration": duration})
    rows = []
    for variant, over in VARIANTS:
        for ik, preset in PRESETS:
            every = {**extra, **over}
            exp = load_experiment(preset, every)
            result = simulate(exp, check=True)
            if results is not None:
                results[(variant, ik)] = result
            metrics = result.metrics(["rmse", "max_error"])
            rows.append(
                {
                    "ik": ik,
                    "variant": variant,
                    "preset": preset,
                    "overrides": every,
                    **metrics,
                    "final_error": float(np.linalg.norm(result.error[-1, :3])),
                    "tension_min": float(result.tension.min()),
                    "tension_max": float(result.tension.max()),
                    "feedforward_infeasible_steps": result.info.get("feedforward_infeasible_steps", 0),
                    "sag_ik_failures": result.info.get("sag_ik_failures", 0),
                    "status": result.message,
                }
            )
            if progress is not None:
                progress()
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    """The rows as a markdown table (SI values scaled to the units in the headers)."""
    head = ["variant", "inverse kinematics"] + [title for _, title, _ in COLUMNS]
    head += ["infeasible feed-forward steps", "failed sag IKs", "status"]
    body = [
        [row["variant"], row["ik"]]
        + [f"{row[name] * scale:.4g}" for name, _, scale in COLUMNS]
        + [str(row["feedforward_infeasible_steps"]), str(row["sag_ik_failures"]), row["status"]]
        for row in rows
    ]
    return markdown_table(head, body)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--duration", type=float, default=None, help="seconds (default: the presets' own)")
    args = parser.parse_args(argv)
    print(markdown(compare_sag_compensation(args.duration)), end="")


if __name__ == "__main__":
    main()
