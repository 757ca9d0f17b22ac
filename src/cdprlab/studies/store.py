"""The results table on disk: one Parquet file per finished chunk, written atomically.

Layout of an output folder::

    OUT/.cdprlab-output   cdprlab's output marker (cdprlab.io), written first
    OUT/study.json        fingerprint of the study (study file + resolved base experiment) and of
                          the code that computes the runs (cdprlab's sources, numpy/scipy/numba)
    OUT/study.toml        the study file as it was run
    OUT/chunks/NAME.parquet   one file per finished chunk (tmp file + os.replace)
    OUT/report/           the products, written atomically when every chunk is on disk

A chunk file exists whole or not at all, so a study killed at any moment (even SIGKILL)
and started again finds exactly the chunks that finished and runs only the others: no run
is lost and none is done twice. A different study against an existing folder is refused
unless ``fresh`` is given, and so is a folder whose chunks other code computed (a resumed table
must not mix results of two versions of the model).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from cdprlab import io
from cdprlab.errors import ConfigError
from cdprlab.version import __version__

MARKER = "study.json"


@contextlib.contextmanager
def claim(folder: str | Path, kind: str) -> Iterator[Path]:
    """Hold ``folder`` for a study of ``kind`` (:func:`cdprlab.io.output_folder`: lock, marker rule);
    a study's folder is resumed in place, so an earlier cdprlab output is not refused here
    (:meth:`ChunkStore.open` decides whether it is this study's)."""
    with io.output_folder(
        folder, kind, resume=True, owned=lambda f: (f / MARKER).is_file(), leftover=_left_by_a_kill
    ) as claimed:
        yield Path(claimed)


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """SHA-256 of the code behind a run's numbers: every .py and .toml file of the cdprlab
    package (sources and presets) and the versions of numpy, scipy and numba."""
    import numba
    import numpy
    import scipy

    root = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256(f"{numpy.__version__} {scipy.__version__} {numba.__version__}".encode())
    for path in sorted(p for p in root.rglob("*") if p.suffix in (".py", ".toml") and "__pycache__" not in p.parts):
        digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


class ChunkStore:
    """Per-chunk Parquet files under ``folder/chunks``."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        self.chunks = self.folder / "chunks"

    @classmethod
    def open(cls, folder: str | Path, study, fresh: bool = False) -> ChunkStore:
        """Open (resume) or create the store of ``study`` in ``folder``; refuse a folder of another study."""
        folder = Path(folder)
        marker = folder / MARKER
        fingerprint = study.fingerprint()
        if folder.exists() and not folder.is_dir():
            raise ConfigError(str(folder), "", "the output path exists and is not a folder")
        if marker.is_file():
            try:
                stored = json.loads(marker.read_text())
            except (OSError, ValueError):
                stored = {}
            if stored.get("fingerprint") != fingerprint:
                if not fresh:
                    raise ConfigError(
                        study.source,
                        "",
                        f"the output folder {folder} holds results of a different study "
                        f"({stored.get('name', '?')!r} from {stored.get('source', '?')}, changed since); "
                        "use --fresh to discard them, or choose another --out",
                    )
            elif stored.get("code") != code_fingerprint() and not fresh:
                raise ConfigError(
                    study.source,
                    "",
                    f"the results in {folder} were computed by other code (cdprlab "
                    f"{stored.get('cdprlab_version', '?')}, code {str(stored.get('code', 'not recorded'))[:12]}; "
                    f"this is {__version__}, code {code_fingerprint()[:12]}): a resumed table would mix "
                    "the two; use --fresh to compute them again, or choose another --out",
                )
            if fresh:
                for name in ("chunks", "report"):
                    shutil.rmtree(folder / name, ignore_errors=True)
        elif folder.exists() and any(not _left_by_a_kill(p) and p.name != io.MARKER for p in folder.iterdir()):
            # never clear a folder we did not make, --fresh or not; what a kill while a study was
            # creating its folder leaves (an empty chunks/ from before the marker was written
            # first, a marker's temporary file) is ours and empty
            raise ConfigError(
                study.source,
                "",
                f"the output folder {folder} is not empty and holds no study; choose another --out",
            )
        store = cls(folder)
        try:
            folder.mkdir(parents=True, exist_ok=True)
            store.chunks.parent.stat()
        except OSError as exc:
            raise io.os_error(folder, "cannot create the output folder", exc) from None
        if not marker.is_file() or fresh:
            try:
                io.write_marker(folder)
            except OSError as exc:
                raise io.os_error(folder, "cannot write the output marker", exc) from None
            info = {
                "fingerprint": fingerprint,
                "name": study.name,
                "kind": study.kind,
                "source": study.source,
                "cdprlab_version": __version__,
                "code": code_fingerprint(),
            }
            write_atomic(marker, json.dumps(info, indent=2) + "\n")
            try:
                text = Path(study.source).read_text()
            except OSError:
                text = ""
            write_atomic(folder / "study.toml", text)
        try:
            store.chunks.mkdir(exist_ok=True)  # after the marker: a folder with chunks/ always says whose it is
        except OSError as exc:
            raise io.os_error(folder, "cannot create chunks/", exc) from None
        for tmp in store.chunks.glob(".tmp-*"):
            tmp.unlink(missing_ok=True)
        return store

    def path(self, name: str) -> Path:
        return self.chunks / f"{name}.parquet"

    def has(self, name: str) -> bool:
        return self.path(name).is_file()

    def done(self) -> set[str]:
        return {p.name[: -len(".parquet")] for p in self.chunks.glob("*.parquet") if not p.name.startswith(".")}

    def write(self, name: str, rows: list[dict[str, Any]]) -> None:
        table = pa.Table.from_pylist(rows)
        tmp = self.chunks / f".tmp-{name}-{os.getpid()}.parquet"
        try:
            pq.write_table(table, tmp)
            with open(tmp, "rb") as fh:
                os.fsync(fh.fileno())
            os.replace(tmp, self.path(name))
        except OSError as exc:
            # a full disk mid-study: the chunks already on disk are whole, this one is not written
            tmp.unlink(missing_ok=True)
            raise io.os_error(self.folder, f"cannot write chunk {name} (the study resumes from here)", exc) from None
        except BaseException:  # Ctrl-C while writing: the next run would remove it, but leave nothing now
            tmp.unlink(missing_ok=True)
            raise

    def read(self, name: str) -> list[dict[str, Any]]:
        return pq.read_table(self.path(name)).to_pylist()

    def table(self, names: list[str] | None = None) -> pa.Table:
        names = sorted(self.done()) if names is None else names
        tables = [pq.read_table(self.path(n)) for n in names]
        if not tables:
            return pa.table({})
        return pa.concat_tables(tables, promote_options="permissive")


def _left_by_a_kill(p: Path) -> bool:
    """What a study killed while creating its folder can leave: an empty chunks/, a marker's temporary file."""
    if p.name == "chunks" and p.is_dir():
        return not any(p.iterdir())
    return p.name.startswith((".study.json.tmp-", ".study.toml.tmp-", f"{io.MARKER}.tmp-"))


def write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise io.os_error(path, "cannot write", exc) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
