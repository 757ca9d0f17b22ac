"""simulate_many against one-at-a-time simulate(), seeds against SeedSequence, executors against each other."""

from __future__ import annotations

import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from cdprlab.batch import simulate_many, spawn_seeds
from cdprlab.errors import ConfigError
from cdprlab.experiment import load_experiment
from cdprlab.simulation import simulate

SHORT = {"simulation.duration": 1.0}
ALPHAS = [{"controller.alpha": a} for a in (1.0, 0.6, 0.9, 0.8)]


def base():
    return load_experiment("paper-case2", {**SHORT, "disturbance.type": "random", "disturbance.random_std": [2, 2, 0]})


def test_seeds_are_spawned_children_of_the_base_seed():
    seeds = spawn_seeds(12345, 5)
    expected = [int(c.generate_state(1, dtype=np.uint32)[0]) for c in np.random.SeedSequence(12345).spawn(5)]
    assert seeds == expected
    assert len(set(seeds)) == 5


def test_rows_in_input_order_match_single_runs():
    exp = base()
    rows = simulate_many(exp, ALPHAS, seed=99, chunk_size=3)
    seeds = spawn_seeds(99, len(ALPHAS))
    for i, (ov, row) in enumerate(zip(ALPHAS, rows, strict=True)):
        assert row["index"] == i and row["seed"] == seeds[i]
        # an independent run of the same experiment with the spawned seed
        direct = simulate(load_experiment("paper-case2", {**SHORT, "disturbance.type": "random",
                                                         "disturbance.random_std": [2, 2, 0], **ov,
                                                         "simulation.seed": seeds[i]})).metrics()  # fmt: skip
        assert row["status"] == "completed"
        for k, v in direct.items():
            assert row[k] == pytest.approx(v, rel=1e-12, abs=1e-15), k


def test_random_disturbance_follows_the_seed():
    # the seed reaches the run: two runs of one experiment with different spawned seeds differ
    rows = simulate_many(base(), [{}, {}], seed=1, metrics=["rmse"])
    assert rows[0]["seed"] != rows[1]["seed"]
    assert rows[0]["rmse"] != rows[1]["rmse"]


def test_process_pool_gives_the_serial_rows():
    exp = base()
    serial = simulate_many(exp, ALPHAS, seed=5, chunk_size=1)
    with ProcessPoolExecutor(2) as pool:
        parallel = simulate_many(exp, ALPHAS, executor=pool, seed=5, chunk_size=1)
    for a, b in zip(serial, parallel, strict=True):
        a.pop("wall_time"), b.pop("wall_time")
        assert a == b


def test_results_on_request():
    exp = base()
    results = simulate_many(exp, ALPHAS[:2], returns="results", seed=3)
    rows = simulate_many(exp, ALPHAS[:2], seed=3)
    for res, row in zip(results, rows, strict=True):
        assert res.experiment.controller.alpha in (1.0, 0.6)
        assert res.metrics()["itae"] == row["itae"]


def test_failures_are_rows_not_exceptions():
    exp = load_experiment("paper-case2", SHORT)
    rows = simulate_many(
        exp,
        [{"controller.alpha": 0.0}, {"trajectory.radius": 5.0}, {}],
        metrics=["rmse"],
    )
    assert rows[0]["status"] == "error" and "controller.alpha" in rows[0]["message"]
    assert rows[1]["status"] == "error" and ("WorkspaceError" in rows[1]["message"] or "frame" in rows[1]["message"])
    assert math.isnan(rows[0]["rmse"]) and math.isnan(rows[1]["rmse"])
    assert rows[2]["status"] == "completed" and rows[2]["rmse"] > 0


def test_several_experiments_and_bad_arguments():
    e1 = load_experiment("paper-case1", SHORT)
    e2 = load_experiment("paper-case2", SHORT)
    rows = simulate_many([e1, e2], seed=0, metrics=["itae"])
    assert rows[0]["itae"] != rows[1]["itae"]
    with pytest.raises(ConfigError):
        simulate_many([e1, e2], [{}, {}, {}])
    with pytest.raises(ConfigError):
        simulate_many(e1, metrics=["nope"])
