"""A real Dask LocalCluster (2 worker processes) gives the serial executor's table."""

from __future__ import annotations

import pytest
from studyutil import assert_same_rows, cli, read_rows

from cdprlab.batch import simulate_many
from cdprlab.experiment import load_experiment
from cdprlab.studies import load_study, open_executor, run_study, run_tune

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
        scheduler_kwargs={"dashboard": False},
    ) as c:
        yield c


def test_montecarlo_on_dask_equals_serial(cluster, data, tmp_path):
    study = load_study(data / "small-mc.toml")
    serial = run_study(study, tmp_path / "serial")
    with distributed.Client(cluster) as client:
        executor = client.get_executor()
        dask_out = run_study(study, tmp_path / "dask", executor)
        workers = {w["id"] for w in client.scheduler_info()["workers"].values()}
    assert len(workers) == 2
    rows = read_rows(dask_out / "report" / "metrics.parquet")
    assert len(rows) == 12 and all(r["status"] == "completed" for r in rows)
    assert_same_rows(rows, read_rows(serial / "report" / "metrics.parquet"))


def test_tune_on_dask_equals_serial(cluster, data, tmp_path):
    study = load_study(data / "small-tune.toml")
    serial = run_tune(study, tmp_path / "serial", report=False)
    with distributed.Client(cluster) as client:
        dask_out = run_tune(study, tmp_path / "dask", client.get_executor(), report=False)
    from cdprlab.studies.store import ChunkStore

    a = ChunkStore(serial).table().to_pylist()
    b = ChunkStore(dask_out).table().to_pylist()

    def strip(rows):
        return sorted(({k: v for k, v in r.items() if k != "wall_time"} for r in rows), key=lambda r: r["run"])

    assert_same_rows(strip(a), strip(b))


def test_simulate_many_on_dask(cluster):
    exp = load_experiment("paper-case2", {"simulation.duration": 1.0})
    overrides = [{"controller.alpha": a} for a in (1.0, 0.7, 0.85)]
    serial = simulate_many(exp, overrides, seed=4, chunk_size=1)
    with distributed.Client(cluster) as client:
        parallel = simulate_many(exp, overrides, client.get_executor(), seed=4, chunk_size=1)
    for a, b in zip(serial, parallel, strict=True):
        a.pop("wall_time"), b.pop("wall_time")
        assert a == b


def test_cli_uses_an_existing_scheduler(cluster, data, tmp_path):
    proc = cli("montecarlo", str(data / "small-mc.toml"), "--out", str(tmp_path / "o"), "--scheduler",
               cluster.scheduler_address)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "Dask cluster at" in proc.stdout
    assert len(read_rows(tmp_path / "o" / "report" / "metrics.parquet")) == 12


def test_open_executor_local_cluster():
    exp = load_experiment("paper-case2", {"simulation.duration": 1.0})
    with open_executor(workers=2) as (executor, where):
        assert "LocalCluster" in where
        rows = simulate_many(exp, [{}, {"controller.alpha": 1.0}], executor, metrics=["rmse"])
    assert [r["status"] for r in rows] == ["completed", "completed"]


LATE_HEARTBEAT = """
import logging
from distributed import default_client
from distributed.diagnostics.plugin import WorkerPlugin
from cdprlab.studies import open_executor

class LateHeartbeat(WorkerPlugin):
    # torn down after cdprlab's plugin: the worker's failed heartbeat in a close that races it
    name = "late-heartbeat"

    def teardown(self, worker):
        logging.getLogger("distributed.worker").error("Failed to communicate with scheduler during heartbeat.")

with open_executor(workers=1):
    default_client().register_plugin(LateHeartbeat())
"""


def test_a_closing_embedded_worker_logs_no_failed_heartbeat():
    """The race CI met after Ctrl-C: a worker's heartbeat failing while it closes printed an ERROR and a
    traceback beside the CLI's one line. The embedded cluster's workers go quiet before they close."""
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-c", LATE_HEARTBEAT], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "heartbeat" not in proc.stderr, proc.stderr
