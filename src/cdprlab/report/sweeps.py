"""Sweeps of the reproduction: the gains (K, Lambda) for both controllers, and the order alpha.

Each sweep returns a data object (metrics on the grid); figures.py plots it. The swept
runs differ from the main runs only in the swept keys and in ``simulation.check_workspace
= false``: the path check depends on the robot, the path and the duration alone, which
the sweep does not change, and the main runs have already made it. The runs go through the
studies' engine (:func:`cdprlab.batch.run_chunks` on :func:`cdprlab.studies.engine.open_executor`:
this process, or a Dask LocalCluster of ``workers`` processes), not a pool of their own.
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cdprlab.control import FractionalSMC
from cdprlab.control.base import parse_gain
from cdprlab.errors import ConfigError
from cdprlab.report.runs import RunSummary, build_experiment

SWEEP_METRICS = (
    "rmse",
    "max_error",
    "chattering",
    "effort",
    "settling_time",
    "tension_min",
    "slack_share",
    "infeasible_steps",
    "saturated_steps",
)
NO_PATH_CHECK = {"simulation.check_workspace": False}


def run_sweep(
    jobs: Sequence[tuple[str, str, dict[str, Any], dict[str, Any]]],
    workers: int = 1,
    advance: Callable[[], None] | None = None,
) -> list[RunSummary]:
    """Run (label, preset, overrides, params) jobs as a study's chunks, one run each; results in job order.

    ``workers`` <= 1 runs them in this process, more on a Dask LocalCluster (the studies'
    executor); each run's metrics are those of every sweep (:data:`SWEEP_METRICS`).
    """
    from cdprlab.batch import RunSpec, run_chunks
    from cdprlab.studies.engine import open_executor

    chunks: list[tuple[int, Any, list[RunSpec]]] = [
        (i, (preset, {}), [RunSpec(i, overrides)]) for i, (_, preset, overrides, _) in enumerate(jobs)
    ]

    def landed(_key: Any, _rows: list) -> None:
        if advance is not None:
            advance()

    with open_executor(workers if workers > 1 and len(jobs) > 1 else 0) as (executor, _what):
        rows = run_chunks(chunks, executor, metric_names=SWEEP_METRICS, on_chunk=landed)
    out = []
    for i, (label, _, _, params) in enumerate(jobs):
        row = rows[i][0]
        metrics = {m: float(row[m]) for m in SWEEP_METRICS}
        out.append(RunSummary(label, dict(params), row["status"], row["message"], metrics, {}, float(row["wall_time"])))
    return out


def gain_label(value: Any) -> str:
    """diag(10, 10, 10) -> "10 I"; diag(4, 4, 3) -> "diag(4, 4, 3)"; a full matrix as nested lists."""
    mat = parse_gain(value, "", "gain")
    if np.allclose(mat, np.diag(np.diag(mat))):
        d = np.diag(mat)
        if np.allclose(d, d[0]):
            return f"{d[0]:g} I"
        return "diag(" + ", ".join(f"{v:g}" for v in d) + ")"
    return str(np.round(mat, 4).tolist())


def fosmc(exp) -> FractionalSMC:
    """The experiment's controller, which the sweeps need to be the paper's fractional SMC."""
    ctrl = exp.controller
    if not isinstance(ctrl, FractionalSMC):
        raise ConfigError(exp.source, "controller.type", f"the sweeps vary fosmc gains; got {ctrl.type!r}")
    return ctrl


def _scaled(value: Any, factor: float) -> list:
    return (parse_gain(value, "", "gain") * factor).tolist()


@dataclass
class GainSweep:
    """Metrics on a grid of Lambda = f_L Lambda0 (rows) and K = f_K K0 (columns), one layer per controller."""

    presets: tuple[str, ...]
    alphas: tuple[float, ...]
    lambda_factors: tuple[float, ...]
    k_factors: tuple[float, ...]
    lambda0_label: str
    k0_label: str
    runs: list[RunSummary]  # in order (controller, lambda, k)
    eq43_bound: float  # Delta_max estimate of eq. (43) for the base experiment (nan if unknown)
    k0_min_eig: float

    @property
    def shape(self) -> tuple[int, int, int]:
        return (len(self.alphas), len(self.lambda_factors), len(self.k_factors))

    def metric(self, name: str) -> np.ndarray:
        """(controllers, lambdas, ks); nan where the run did not complete."""
        vals = [r.metrics[name] if r.status == "completed" else np.nan for r in self.runs]
        return np.asarray(vals, float).reshape(self.shape)

    @property
    def flags(self) -> np.ndarray:
        """True where a cable went slack or an allocation was infeasible (the rigid model is then invalid)."""
        vals = [r.metrics["slack_share"] > 0 or r.metrics["infeasible_steps"] > 0 for r in self.runs]
        return np.asarray(vals, bool).reshape(self.shape)

    def write_csv(self, path: Path) -> Path:
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["preset", "alpha", "lambda_factor", "k_factor", "Lambda", "K", "status", *SWEEP_METRICS])
            for r in self.runs:
                p = r.params
                w.writerow(
                    [p["preset"], p["alpha"], p["lambda_factor"], p["k_factor"], p["Lambda"], p["K"], r.status]
                    + [r.metrics[m] for m in SWEEP_METRICS]
                )
        return path


def gain_sweep(
    presets: Sequence[str],
    overrides: dict[str, Any],
    lambda_factors: Sequence[float],
    k_factors: Sequence[float],
    workers: int = 1,
    advance: Callable[[], None] | None = None,
) -> GainSweep:
    """Run every (controller preset, Lambda factor, K factor) with the user's overrides."""
    from cdprlab.checks import uncertainty_bound

    bases = [build_experiment(p, overrides) for p in presets]
    jobs = []
    for preset, base in zip(presets, bases, strict=True):
        lam0, k0 = fosmc(base).Lambda, fosmc(base).K
        for fl in lambda_factors:
            for fk in k_factors:
                lam, k = _scaled(lam0, fl), _scaled(k0, fk)
                ov = {**overrides, **NO_PATH_CHECK, "controller.Lambda": lam, "controller.K": k}
                params = {
                    "preset": preset,
                    "alpha": fosmc(base).alpha,
                    "lambda_factor": fl,
                    "k_factor": fk,
                    "Lambda": gain_label(lam),
                    "K": gain_label(k),
                }
                jobs.append((f"{preset} L{fl:g} K{fk:g}", preset, ov, params))
    runs = run_sweep(jobs, workers, advance)
    base = bases[0]
    bound = uncertainty_bound(base)
    return GainSweep(
        presets=tuple(presets),
        alphas=tuple(float(fosmc(b).alpha) for b in bases),
        lambda_factors=tuple(float(f) for f in lambda_factors),
        k_factors=tuple(float(f) for f in k_factors),
        lambda0_label=gain_label(fosmc(base).Lambda),
        k0_label=gain_label(fosmc(base).K),
        runs=runs,
        eq43_bound=float(np.linalg.norm(list(bound.values()))),
        k0_min_eig=float(np.linalg.eigvalsh(parse_gain(fosmc(base).K, "", "K")).min()),
    )


@dataclass
class AlphaSweep:
    """Metrics against alpha at the fixed gains of the base preset, one line per condition."""

    preset: str
    alphas: tuple[float, ...]
    conditions: tuple[tuple[str, str], ...]  # (key, label)
    runs: list[RunSummary]  # in order (condition, alpha)
    lambda_label: str
    k_label: str
    tension_min: float

    def metric(self, name: str, condition: str) -> np.ndarray:
        rows = [r for r in self.runs if r.params["condition"] == condition]
        return np.asarray([r.metrics[name] if r.status == "completed" else np.nan for r in rows], float)

    def statuses(self, condition: str) -> list[str]:
        return [r.status for r in self.runs if r.params["condition"] == condition]

    def write_csv(self, path: Path) -> Path:
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["condition", "alpha", "status", *SWEEP_METRICS])
            for r in self.runs:
                w.writerow([r.params["condition"], r.params["alpha"], r.status] + [r.metrics[m] for m in SWEEP_METRICS])
        return path


def alpha_sweep(
    preset: str,
    overrides: dict[str, Any],
    alphas: Sequence[float],
    conditions: Sequence[tuple[str, str, dict[str, Any]]],
    workers: int = 1,
    advance: Callable[[], None] | None = None,
) -> AlphaSweep:
    """Run the preset at each alpha under each condition (key, label, condition overrides)."""
    base = build_experiment(preset, overrides)
    jobs = []
    for key, _label, cond in conditions:
        for a in alphas:
            ov = {**overrides, **cond, **NO_PATH_CHECK, "controller.alpha": float(a)}
            jobs.append((f"{preset} {key} alpha={a:g}", preset, ov, {"condition": key, "alpha": float(a)}))
    runs = run_sweep(jobs, workers, advance)
    return AlphaSweep(
        preset=preset,
        alphas=tuple(float(a) for a in alphas),
        conditions=tuple((k, label) for k, label, _ in conditions),
        runs=runs,
        lambda_label=gain_label(fosmc(base).Lambda),
        k_label=gain_label(fosmc(base).K),
        tension_min=base.robot.tension_min,
    )
