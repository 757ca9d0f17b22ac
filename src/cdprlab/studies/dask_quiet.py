"""Dask's log records after Ctrl-C or an error, silenced; imported only where ``distributed`` already is."""

from __future__ import annotations

import logging

from distributed.diagnostics.plugin import WorkerPlugin


def quiet_dask() -> None:
    """After Ctrl-C or an error the CLI prints one line: the cancelled futures' log records of
    Dask and tornado while the cluster shuts down would bury it."""
    prefixes = ("distributed", "tornado", "asyncio")
    names = [n for n in logging.root.manager.loggerDict if n.startswith(prefixes)]
    for name in (*prefixes, *names):  # children too: Dask's logging config gives some their own level
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)


class QuietWhenClosing(WorkerPlugin):
    """A worker that closes while its heartbeat is in flight logs the failed heartbeat at ERROR with a
    traceback (its connections close under it); after Ctrl-C that would bury the CLI's one line.
    Plugins are torn down before the worker's connections close, so the worker goes quiet first."""

    name = "cdprlab-quiet-when-closing"

    def teardown(self, worker) -> None:
        quiet_dask()
