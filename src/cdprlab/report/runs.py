"""The runs of the paper's reproduction: experiments built from presets and overrides.

Order of precedence, last wins: the preset (``paper-case1`` / ``paper-case2``), the user's
overrides (``--set``, applied to every run), the run's own condition (``disturbance.type =
"none"`` for the undisturbed runs) and, for sweeps, the swept value.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cdprlab.experiment import Experiment, load_experiment

# (key, preset, label) of the paper's two cases (Section IV, Figs. 1-2)
CASES: tuple[tuple[str, str, str], ...] = (
    ("case1", "paper-case1", "Case I"),
    ("case2", "paper-case2", "Case II"),
)
# (key, label, overrides) of the two conditions
CONDITIONS: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("disturbed", "with disturbance", {}),
    ("undisturbed", "without disturbance", {"disturbance.type": "none"}),
)


def build_experiment(preset: str | Path, overrides: dict[str, Any] | None = None) -> Experiment:
    """The experiment of one run: ``load_experiment(preset, overrides)``."""
    return load_experiment(preset, dict(overrides or {}))


def flat_settings(exp: Experiment) -> dict[str, Any]:
    """The resolved experiment as dotted keys, e.g. {"controller.alpha": 0.8, ...}."""
    out: dict[str, Any] = {}
    for section, value in exp.to_mapping().items():
        if isinstance(value, dict):
            for key, item in value.items():
                out[f"{section}.{key}"] = item
        else:
            out[section] = value
    return out


@dataclass
class RunSummary:
    """What a sweep keeps of a run: small and picklable."""

    label: str
    params: dict[str, Any]
    status: str
    message: str
    metrics: dict[str, float]
    counters: dict[str, int]
    wall_time: float
    extra: dict[str, Any] = field(default_factory=dict)
