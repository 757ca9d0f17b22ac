"""The reproduction's sweeps run on the studies' engine: each swept run gives what a direct
simulate() of the same experiment gives (the metrics to the last bit, the flags from its counters),
in this process and on the studies' Dask cluster alike."""

import math

import pytest

from cdprlab.experiment import load_experiment
from cdprlab.report.sweeps import NO_PATH_CHECK, SWEEP_METRICS, gain_sweep
from cdprlab.simulation import simulate

OVERRIDES = {"simulation.duration": 0.3}


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


@pytest.mark.parametrize("workers", [1, 2])
def test_gain_sweep_runs_are_the_direct_runs(workers):
    sweep = gain_sweep(["paper-case2"], OVERRIDES, [1.0, 3.0], [1.0], workers=workers)
    assert len(sweep.runs) == 2
    expected_flags = []
    for run, fl in zip(sweep.runs, [1.0, 3.0], strict=True):
        assert run.params["lambda_factor"] == fl
        base = load_experiment("paper-case2", OVERRIDES).controller
        lam = [fl * v for v in base.Lambda]  # the preset's diagonal gains, scaled (the sweep passes the matrices)
        ov = {**OVERRIDES, **NO_PATH_CHECK, "controller.Lambda": lam, "controller.K": list(base.K)}
        direct = simulate(load_experiment("paper-case2", ov))
        assert run.status == direct.status
        metrics = direct.metrics()
        for m in SWEEP_METRICS:
            assert _same(run.metrics[m], float(metrics[m])), m
        expected_flags.append(direct.counters["slack_samples"] > 0 or direct.counters["infeasible_steps"] > 0)
    assert sweep.flags.ravel().tolist() == expected_flags
