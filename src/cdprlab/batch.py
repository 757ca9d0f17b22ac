"""Many runs at once: :func:`simulate_many` and the chunk worker the studies share.

A run is a base experiment plus dotted overrides plus a seed. Runs go out in *chunks*
(lists of runs) to any :class:`concurrent.futures.Executor` (a process pool, Dask's
``Client.get_executor()``, or the in-process :class:`SerialExecutor` by default); each
chunk comes back as a list of small metric rows (dicts) or, when asked, of full
:class:`~cdprlab.simulation.Result` objects. Results are returned in input order, and
each run's ``simulation.seed`` comes from ``numpy.random.SeedSequence(seed).spawn(n)``,
so nothing depends on which worker ran what or when.

A run that fails in a way a user can cause (a :class:`~cdprlab.errors.CdprlabError`:
a path outside the workspace, a bad value) or that does not complete (divergence,
stop on slack) is a row with its ``status`` and ``message``, not an exception that
ends the batch. Bugs still raise.

Worker processes import cdprlab once and load numba's on-disk cache on their first run;
the wrench-feasibility check of the desired path (which depends only on the nominal
robot, the path and the duration) is done once per process for each distinct
(robot, path, duration) and its answer re-used for the runs that share it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import Executor, Future, as_completed
from pathlib import Path
from typing import Any

import numpy as np

from cdprlab.errors import CdprlabError, ConfigError

# A base experiment: an Experiment, or (preset name or file, overrides) to be loaded in the worker.
Base = Any

_WORKSPACE_CACHE: dict[Any, str | None] = {}
_BASE_CACHE: dict[str, Any] = {}
_LOCK = threading.Lock()


class SerialExecutor(Executor):
    """An Executor that runs each call at submit time, in this process and thread."""

    def submit(self, fn, /, *args, **kwargs):  # type: ignore[override]
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: B036 - handed to the caller through the future
            future.set_exception(exc)
        return future


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run of a chunk: its position, its overrides of the base, its seed (None: keep the base's)."""

    index: int
    overrides: Mapping[str, Any]
    seed: int | None = None


def spawn_seeds(seed: int, n: int) -> list[int]:
    """n independent run seeds from ``SeedSequence(seed).spawn(n)`` (as ints < 2**32)."""
    return [child_seed(c) for c in np.random.SeedSequence(seed).spawn(n)]


def child_seed(seq: np.random.SeedSequence) -> int:
    """An int seed for ``simulation.seed`` drawn from a SeedSequence."""
    return int(seq.generate_state(1, dtype=np.uint32)[0])


def load_base(base: Base):
    """The Experiment of a base: an Experiment as is, or ``(name_or_path, overrides)`` loaded (cached)."""
    from cdprlab.experiment import Experiment, load_experiment

    if isinstance(base, Experiment):
        return base
    name, overrides = base
    key = json.dumps([str(name), overrides], sort_keys=True, default=str)
    with _LOCK:
        if key not in _BASE_CACHE:
            _BASE_CACHE[key] = load_experiment(name, dict(overrides))
        return _BASE_CACHE[key]


def derive(base: Base, overrides: Mapping[str, Any] | None, seed: int | None = None):
    """The experiment of one run: the base with ``overrides`` and ``simulation.seed`` applied."""
    from cdprlab.experiment import Experiment, load_experiment

    ov = dict(overrides or {})
    if seed is not None:
        ov["simulation.seed"] = int(seed)
    if isinstance(base, Experiment):
        return base.with_overrides(ov) if ov else base
    name, fixed = base
    if not ov:
        return load_base(base)
    return load_experiment(name, {**dict(fixed), **ov})


def _workspace_key(exp) -> Any:
    """What the workspace check depends on: nominal robot, path, duration (and source, for the message)."""
    from cdprlab import config

    key = (exp.robot, exp.trajectory, exp.simulation.duration, exp.source)
    try:
        hash(key)  # frozen dataclasses of plain values: a cheap exact key
        return key
    except TypeError:
        pass
    return json.dumps(
        [config.to_mapping(exp.robot), config.to_mapping(exp.trajectory), exp.simulation.duration, exp.source],
        sort_keys=True,
        default=str,
    )


def simulate_checked(exp):
    """simulate(exp) after the workspace check of its path (cdprlab.simulation.preflight), memoised per process."""
    from cdprlab.errors import WorkspaceError
    from cdprlab.simulation import preflight, simulate

    if exp.simulation.check_workspace:
        key = _workspace_key(exp)
        with _LOCK:
            known = key in _WORKSPACE_CACHE
            problem = _WORKSPACE_CACHE.get(key)
        if not known:
            try:
                preflight(exp)  # the planar or the spatial path check, as simulate(check=True)
                problem = None
            except WorkspaceError as exc:
                problem = str(exc)
            with _LOCK:
                _WORKSPACE_CACHE[key] = problem
        if problem is not None:
            raise WorkspaceError(problem)
    return simulate(exp)


def failure_row(metric_names: Sequence[str], status: str, message: str) -> dict[str, Any]:
    row: dict[str, Any] = {"status": status, "message": message}
    row.update({k: math.nan for k in metric_names})
    return row


def run_one(base: Base, spec: RunSpec, returns: str = "metrics", metric_names: Sequence[str] | None = None):
    """One run as a metric row (dict) or a Result; a CdprlabError becomes a row with status "error"."""
    from cdprlab.metrics import METRICS, metrics_for

    names = list(metric_names) if metric_names is not None else None
    start = time.perf_counter()
    try:
        exp = derive(base, spec.overrides, spec.seed)
        names = metrics_for(exp.robot) if names is None else names  # default: what this robot kind defines
        result = simulate_checked(exp)
    except CdprlabError as exc:
        if returns == "results":
            raise
        row = failure_row(list(METRICS) if names is None else names, "error", f"{type(exc).__name__}: {exc}")
        row["wall_time"] = time.perf_counter() - start
        return row
    if returns == "results":
        return result
    metrics = result.metrics(names)
    row = {"status": result.status, "message": result.message}
    row.update({k: float(metrics[k]) for k in names})
    row["wall_time"] = time.perf_counter() - start
    return row


def run_chunk(base: Base, specs: Sequence[RunSpec], returns: str = "metrics", metric_names=None) -> list:
    """Run a chunk of runs in this process (the function the executors call)."""
    return [run_one(base, spec, returns, metric_names) for spec in specs]


def chunked(items: Sequence, size: int) -> list[list]:
    size = max(int(size), 1)
    return [list(items[i : i + size]) for i in range(0, len(items), size)]


def run_chunks(
    jobs: Iterable[tuple[Any, Base, Sequence[RunSpec]]],
    executor: Executor | None = None,
    *,
    returns: str = "metrics",
    metric_names: Sequence[str] | None = None,
    on_chunk: Callable[[Any, list], None] | None = None,
) -> dict[Any, list]:
    """Submit chunks ``(key, base, specs)``; call ``on_chunk(key, rows)`` as each one finishes.

    Returns {key: rows}. With the serial executor, chunks run (and ``on_chunk`` is called)
    one after the other, so a caller that saves each chunk loses at most the one running.
    """
    executor = executor or SerialExecutor()
    out: dict[Any, list] = {}
    if isinstance(executor, SerialExecutor):
        for key, base, specs in jobs:
            rows = run_chunk(base, specs, returns, metric_names)
            out[key] = rows
            if on_chunk is not None:
                on_chunk(key, rows)
        return out
    futures: dict[Future, Any] = {}
    for key, base, specs in jobs:
        futures[executor.submit(run_chunk, base, list(specs), returns, metric_names)] = key
    try:
        for fut in as_completed(futures):
            rows = fut.result()
            key = futures[fut]
            out[key] = rows
            if on_chunk is not None:
                on_chunk(key, rows)
    finally:
        for fut in futures:
            fut.cancel()
    return out


def simulate_many(
    experiments,
    overrides: Sequence[Mapping[str, Any]] | Mapping[str, Any] | None = None,
    executor: Executor | None = None,
    *,
    seed: int | None = None,
    returns: str = "metrics",
    metrics: Sequence[str] | None = None,
    chunk_size: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list:
    """Run many experiments; results in input order.

    ``experiments`` is one Experiment (or preset name / TOML file) or a list of them.
    ``overrides`` is one dict (applied to every run) or a list of dicts, one per run; with a
    single experiment and a list of overrides, each override set is one run. ``executor``
    is any ``concurrent.futures.Executor`` (default: this process). Each run's
    ``simulation.seed`` is a child of ``SeedSequence(seed)`` (``seed`` defaults to the first
    experiment's ``simulation.seed``), so the results do not depend on scheduling.
    ``returns`` is "metrics" (a dict per run: status, message, the metrics named in
    ``metrics`` (default: those its robot kind defines, cdprlab.metrics.metrics_for), wall_time) or "results" (a
    Result per run; a CdprlabError then raises). ``progress(done, total)`` is called after
    each chunk.
    """
    from cdprlab.experiment import Experiment, load_experiment
    from cdprlab.metrics import METRICS, metrics_for

    if returns not in ("metrics", "results"):
        raise ConfigError("simulate_many", "returns", f'must be "metrics" or "results", got {returns!r}')
    given = [experiments] if isinstance(experiments, Experiment | str | Path) else list(experiments)
    exps: list[Experiment] = [e if isinstance(e, Experiment) else load_experiment(e) for e in given]
    # default: the metrics the first experiment's robot kind defines (planar or spatial)
    names = list(metrics) if metrics is not None else metrics_for(exps[0].robot) if exps else list(METRICS)
    unknown = [m for m in names if m not in METRICS]
    if unknown:
        raise ConfigError("simulate_many", "metrics", f"unknown metric {unknown[0]!r} (known: {', '.join(METRICS)})")
    if isinstance(overrides, Mapping) or overrides is None:
        per_run = [dict(overrides or {})] * len(exps)
    else:
        per_run = [dict(o) for o in overrides]
        if len(exps) == 1:
            exps = exps * len(per_run)
        elif len(per_run) != len(exps):
            raise ConfigError(
                "simulate_many",
                "overrides",
                f"{len(per_run)} override sets for {len(exps)} experiments (give one set, one per experiment, "
                "or one experiment)",
            )
    n = len(exps)
    if n == 0:
        return []
    base_seed = exps[0].simulation.seed if seed is None else seed
    seeds = spawn_seeds(int(base_seed), n)
    specs = [RunSpec(i, per_run[i], seeds[i]) for i in range(n)]
    size = chunk_size or max(1, math.ceil(n / 16))
    # chunks share one base experiment so each is pickled once per chunk
    jobs = []
    for group in chunked(list(range(n)), size):
        by_base: dict[int, list[int]] = {}
        for i in group:
            by_base.setdefault(id(exps[i]), []).append(i)
        for idx in by_base.values():
            jobs.append((tuple(idx), exps[idx[0]], [specs[i] for i in idx]))
    done = 0
    results: list = [None] * n

    def collect(key, rows):
        nonlocal done
        for i, row in zip(key, rows, strict=True):
            results[i] = row
        done += len(rows)
        if progress is not None:
            progress(done, n)

    run_chunks(jobs, executor, returns=returns, metric_names=names, on_chunk=collect)
    for i, row in enumerate(results):
        if isinstance(row, dict):
            row["index"] = i
            row["seed"] = seeds[i]
    return results
