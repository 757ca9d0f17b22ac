"""Executors for studies: in-process, an embedded Dask LocalCluster, or an existing Dask cluster.

Everything in the library takes any ``concurrent.futures.Executor``; this module only
builds one for the CLI. Dask's ``Client.get_executor()`` is such an executor.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

from cdprlab.batch import SerialExecutor
from cdprlab.errors import CdprlabError, ConfigError


@contextlib.contextmanager
def open_executor(
    workers: int = 2,
    scheduler: str | None = None,
    scheduler_file: str | Path | None = None,
    dashboard: bool = False,
    timeout: float = 10.0,
) -> Iterator[tuple[Executor, str]]:
    """Yield (executor, description).

    ``scheduler`` / ``scheduler_file``: connect to an existing Dask cluster. Otherwise
    ``workers`` = 0 runs in this process and ``workers`` >= 1 starts a Dask LocalCluster of
    that many single-threaded worker processes bound to 127.0.0.1 (no dashboard unless
    ``dashboard``), closed on exit.
    """
    if scheduler and scheduler_file:
        raise ConfigError("--scheduler", "", "give --scheduler or --scheduler-file, not both")
    if scheduler or scheduler_file:
        from distributed import Client

        if scheduler_file is not None and not Path(scheduler_file).is_file():
            raise ConfigError(str(scheduler_file), "", "scheduler file not found")
        target = scheduler or str(scheduler_file)
        # Connect in a daemon thread with an overall deadline: a service that is not a Dask
        # scheduler can accept the connection and never answer (Client's timeout does not cover
        # that), or answer with bytes the protocol cannot parse (any exception type).
        box: dict[str, Any] = {}

        def connect() -> None:
            try:
                if scheduler:
                    box["client"] = Client(scheduler, timeout=timeout)
                else:
                    box["client"] = Client(scheduler_file=str(scheduler_file), timeout=timeout)
            except BaseException as exc:  # noqa: BLE001 - reported below as one line
                box["error"] = exc

        thread = threading.Thread(target=connect, name="dask-connect", daemon=True)
        thread.start()
        deadline = float(timeout) + 10.0
        thread.join(deadline)
        if thread.is_alive():
            raise CdprlabError(
                f"cannot reach the Dask scheduler at {target}: no answer within {deadline:g} s "
                "(is it a Dask scheduler?)"
            )
        if "error" in box:
            exc = box["error"]
            raise CdprlabError(
                f"cannot reach the Dask scheduler at {target}: {type(exc).__name__}: {exc}".rstrip(": ")
            ) from None
        client = box["client"]
        try:
            n = len(client.scheduler_info().get("workers", {}))
            yield client.get_executor(), f"Dask cluster at {client.scheduler.address} ({n} workers)"
        finally:
            client.close()
        return
    if workers < 0:
        raise ConfigError("--workers", "", f"must be >= 0, got {workers}")
    if workers == 0:
        yield SerialExecutor(), "this process (serial)"
        return
    from distributed import Client, LocalCluster

    # dashboard_address=None alone still serves the dashboard on :8787 in distributed 2026.x;
    # without --dashboard the scheduler gets no dashboard and its HTTP routes a free local port
    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address="127.0.0.1:8787" if dashboard else "127.0.0.1:0",
        scheduler_kwargs={} if dashboard else {"dashboard": False},
    )
    client = Client(cluster)
    try:
        where = f"Dask LocalCluster, {workers} worker processes"
        if dashboard:
            where += f", dashboard {client.dashboard_link}"
        yield client.get_executor(), where
    finally:
        client.close()
        cluster.close()
