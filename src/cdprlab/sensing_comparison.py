"""How FO-SMC and SMC change on encoders and real drives: ``python -m cdprlab.sensing_comparison``.

Runs the paper's two cases (paper-case1: SMC, paper-case2: FO-SMC) twice each: on the true state
with ideal drives (the presets as they are) and with the ``[sensing]`` and ``[drives]`` sections of
the ``paper-case2-encoders`` preset (relative 2^17-count encoders, FK, one-sample delay, 200 Hz
current loops; docs/assumptions.md). Prints a markdown table of the tracking error, the chattering
(total variation of the applied drum torques) and the estimation error, every number computed by the run.
:func:`compare` takes any list of cases and any encoder preset (the spatial report runs it on
ipanema3-helix and ipanema3-helix-encoders).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

import numpy as np

from cdprlab import config
from cdprlab.experiment import load_experiment, resolve_experiment

CASES = (("paper-case1", "SMC"), ("paper-case2", "FO-SMC"))
ENCODER_PRESET = "paper-case2-encoders"
TRUE_STATE = "true state, ideal drives"
COLUMNS = (
    ("rmse_tracking", "RMS tracking error after 2 s (mm)", 1e3),
    ("max_error_tracking", "max tracking error after 2 s (mm)", 1e3),
    ("chattering", "chattering: total variation of u (N m)", 1.0),
    ("hf_share", "share of u's power above 15 Hz", 1.0),
    ("estimation_rmse", "RMS estimation error (um)", 1e6),
)


def encoder_overrides(preset: str = ENCODER_PRESET) -> dict[str, Any]:
    """The dotted overrides that put a run on ``preset``'s [sensing] and [drives] sections."""
    data = config.read_toml(resolve_experiment(preset))
    return {f"{section}.{key}": value for section in ("sensing", "drives") for key, value in data[section].items()}


def sensing_label(over: dict[str, Any]) -> str:
    """A short name of the measured condition from its overrides, e.g. "encoders (2^17 counts/turn), FK,
    1-sample delay, 200 Hz drives"."""
    cpr = int(over.get("sensing.counts_per_rev", 131072))
    counts = f"2^{cpr.bit_length() - 1}" if cpr & (cpr - 1) == 0 else f"{cpr}"
    fk = "differential FK" if over.get("sensing.fk") == "differential" else "FK"
    bw = float(over.get("drives.bandwidth", float("inf")))
    drives = "ideal drives" if not np.isfinite(bw) else f"{bw:g} Hz drives"
    delay = ", 1-sample delay" if over.get("sensing.measurement_delay") else ""
    return f"encoders ({counts} counts/turn), {fk}{delay}, {drives}"


def delay_share(result: Any) -> float:
    """RMS of |p_true(t_k) - p_true(t_(k-1))| (m): the position error a one-sample measurement delay alone
    gives; 0 without the delay."""
    if not result.experiment.sensing.measurement_delay or "X_true" not in result.measured:
        return 0.0
    Xt = result.measured["X_true"]
    npos = 2 if Xt.shape[1] == 3 else 3
    step = np.diff(Xt[:, :npos], axis=0)
    return float(np.sqrt(np.mean(np.sum(step**2, axis=1)))) if step.size else float("nan")


def compare(
    duration: float | None = None,
    cases: Sequence[tuple[str, str]] = CASES,
    preset: str = ENCODER_PRESET,
    overrides: dict[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """One row per (case, sensing): the metrics of COLUMNS, the counters' events and the run status.

    Parameters
    ----------
    duration : float, optional
        Seconds of every run (default: each preset's own).
    cases : sequence of (preset, label)
        The controllers to compare, e.g. (("paper-case1", "SMC"), ("paper-case2", "FO-SMC")).
    preset : str
        The experiment whose [sensing] and [drives] sections make the measured condition.
    overrides : dict, optional
        Dotted keys applied to every run (the reproduction's ``--set``); on the measured runs they
        apply after the encoder preset's sections.

    Returns
    -------
    list of dict
        Keys: controller, preset, label, sensing, measured (bool), the COLUMNS metrics (SI),
        estimation_max (m), delay_rmse (m, :func:`delay_share`), status, fk_failed_steps, saturated_steps,
        rate_limited_steps.
    """
    from cdprlab.simulation import simulate

    rows = []
    extra = {} if duration is None else {"simulation.duration": duration}
    user = dict(overrides or {})
    enc = encoder_overrides(preset)
    for case, label in cases:
        for sensing, over in ((TRUE_STATE, {}), (sensing_label(enc), enc)):
            result = simulate(load_experiment(case, {**extra, **over, **user}), check=True)
            metrics = result.metrics([name for name, _, _ in COLUMNS] + ["estimation_max"])
            rows.append(
                {
                    "controller": f"{label} ({case})",
                    "preset": case,
                    "label": label,
                    "sensing": sensing,
                    "measured": bool(over),
                    **metrics,
                    "delay_rmse": delay_share(result),
                    "status": result.status,
                    "fk_failed_steps": result.counters["fk_failed_steps"],
                    "saturated_steps": result.counters["saturated_steps"],
                    "rate_limited_steps": result.counters.get("rate_limited_steps", 0),
                }
            )
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    """The rows as a markdown table (SI values scaled to the units in the headers)."""
    head = ["controller", "sensing"] + [title for _, title, _ in COLUMNS] + ["status"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        cells = [row["controller"], row["sensing"]]
        cells += [f"{row[name] * scale:.4g}" for name, _, scale in COLUMNS]
        cells.append(row["status"])
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None, help="seconds (default: the presets' 10 s)")
    args = parser.parse_args(argv)
    print(markdown(compare(args.duration)), end="")


if __name__ == "__main__":
    main()
