"""Executors for studies: in-process, an embedded Dask LocalCluster, or an existing Dask cluster.

Everything in the library takes any ``concurrent.futures.Executor``; this module only
builds one for the CLI. Dask's ``Client.get_executor()`` is such an executor.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import signal
import threading
from collections.abc import Iterator
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cdprlab.batch import SerialExecutor
from cdprlab.errors import CdprlabError, ConfigError


@dataclass(frozen=True)
class TLSFiles:
    """TLS credentials for an existing Dask cluster: the CA certificate, and this client's
    certificate and private key (PEM files; the key may be inside ``cert``)."""

    ca_file: Path
    cert: Path
    key: Path | None = None

    @classmethod
    def from_options(cls, ca_file: Path | None, cert: Path | None, key: Path | None) -> TLSFiles | None:
        """None when no option is given; every given file must be readable."""
        if ca_file is None and cert is None and key is None:
            return None
        if ca_file is None or cert is None:
            raise ConfigError("--tls-ca-file", "", "TLS needs --tls-ca-file and --tls-cert (and --tls-key if the "
                              "key is not inside the certificate file)")  # fmt: skip
        from cdprlab.config import read_text

        for option, path in (("--tls-ca-file", ca_file), ("--tls-cert", cert), ("--tls-key", key)):
            if path is not None:
                text = read_text(Path(path), option, "", max_bytes=2**20)
                if "-----BEGIN " not in text:
                    raise ConfigError(option, "", f"{path}: not a PEM file")
        return cls(Path(ca_file), Path(cert), Path(key) if key is not None else None)

    def security(self) -> Any:
        from distributed.security import Security

        return Security(
            tls_ca_file=str(self.ca_file),
            tls_client_cert=str(self.cert),
            tls_client_key=str(self.key) if self.key is not None else None,
            require_encryption=True,
        )


@contextlib.contextmanager
def open_executor(
    workers: int = 2,
    scheduler: str | None = None,
    scheduler_file: str | Path | None = None,
    dashboard: bool = False,
    timeout: float = 10.0,
    tls: TLSFiles | None = None,
) -> Iterator[tuple[Executor, str]]:
    """Yield (executor, description).

    ``scheduler`` / ``scheduler_file``: connect to an existing Dask cluster, with the TLS
    credentials ``tls`` (CA, client certificate and key files) if given, else with Dask's own
    configuration (``distributed.comm.tls.*``). Otherwise ``workers`` = 0 runs in this process
    and ``workers`` >= 1 starts a Dask LocalCluster of that many single-threaded worker
    processes bound to 127.0.0.1 (no dashboard unless ``dashboard``), closed on exit. The
    embedded cluster speaks TLS only, with temporary credentials made for it
    (``Security.temporary()``): a process without them cannot connect, so no other local user
    or program can submit code to it.
    """
    if scheduler and scheduler_file:
        raise ConfigError("--scheduler", "", "give --scheduler or --scheduler-file, not both")
    if isinstance(timeout, bool) or not isinstance(timeout, int | float) or not 0 < timeout <= 3600:
        raise ConfigError("--timeout", "", f"must be a number of seconds in (0, 3600], got {timeout!r}")
    if scheduler is not None and not scheduler.strip():
        raise ConfigError("--scheduler", "", "is empty; give an address like tls://127.0.0.1:8786")
    if scheduler or scheduler_file:
        from distributed import Client

        security = tls.security() if tls is not None else None
        if scheduler_file is not None:
            scheduler = read_scheduler_file(Path(scheduler_file))
        target = scheduler or str(scheduler_file)
        # Connect in a daemon thread with an overall deadline: a service that is not a Dask
        # scheduler can accept the connection and never answer (Client's timeout does not cover
        # that), or answer with bytes the protocol cannot parse (any exception type).
        box: dict[str, Any] = {}

        def connect() -> None:
            try:
                if security is not None:
                    box["client"] = Client(scheduler, timeout=timeout, security=security)
                else:
                    box["client"] = Client(scheduler, timeout=timeout)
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
        except BaseException:
            from cdprlab.studies.dask_quiet import quiet_dask

            quiet_dask()
            raise
        finally:
            client.close()
        return
    most = 4 * (os.cpu_count() or 1)
    if not 0 <= workers <= most:
        cores = os.cpu_count() or 1
        raise ConfigError("--workers", "", f"must be in [0, {most}] (4 x the {cores} cores), got {workers}")
    if workers == 0:
        yield SerialExecutor(), "this process (serial)"
        return
    if tls is not None:
        raise ConfigError("--tls-ca-file", "", "TLS files are for --scheduler / --scheduler-file; the embedded cluster "
                          "makes its own temporary credentials")  # fmt: skip
    from distributed import Client, LocalCluster
    from distributed.security import Security

    from cdprlab.studies.dask_quiet import QuietWhenClosing, quiet_dask

    security = Security.temporary()  # a self-signed CA and key made for this cluster, held in memory
    # the worker processes inherit an ignored SIGINT: Ctrl-C in the terminal reaches the whole process
    # group, and only this process should act on it (cancel, close the cluster, exit 130)
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        cluster = _local_cluster(LocalCluster, workers, security, dashboard)
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    client = Client(cluster, security=security)
    try:
        client.register_plugin(QuietWhenClosing())
        where = f"Dask LocalCluster, {workers} worker processes"
        if dashboard:
            where += f", dashboard {client.dashboard_link}"
        yield client.get_executor(), where
    except BaseException:
        quiet_dask()
        raise
    finally:
        client.close()
        cluster.close()


def read_scheduler_file(path: Path) -> str:
    """The scheduler address in a Dask scheduler file (JSON with ``"address"``); ConfigError otherwise."""
    from cdprlab.config import read_text

    text = read_text(path, max_bytes=2**20)
    try:
        info = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(str(path), "", f"not a Dask scheduler file: not JSON (line {exc.lineno})") from None
    address = info.get("address") if isinstance(info, dict) else None
    if not isinstance(address, str) or "://" not in address:
        raise ConfigError(str(path), "address", "not a Dask scheduler file: needs an address like tls://host:port")
    return address


def _local_cluster(cls: Any, workers: int, security: Any, dashboard: bool) -> Any:
    """The embedded LocalCluster: TLS only, bound to 127.0.0.1, one thread per worker process."""
    # dashboard_address=None alone still serves the dashboard on :8787 in distributed 2026.x;
    # without --dashboard the scheduler gets no dashboard and its HTTP routes a free local port
    return cls(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        protocol="tls://",
        security=security,
        silence_logs=logging.ERROR,  # a worker's warning as its task is cancelled by Ctrl-C is not news
        dashboard_address="127.0.0.1:8787" if dashboard else "127.0.0.1:0",
        scheduler_kwargs={} if dashboard else {"dashboard": False},
    )
