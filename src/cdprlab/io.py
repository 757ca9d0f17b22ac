"""Writing results: output folders appear complete or not at all, carry cdprlab's marker,
and have one writer at a time.

Every command that writes a folder goes through :func:`output_folder` (the claim: path checks,
the marker rule, the lock, leftovers of a killed run) and, for a folder written whole,
:func:`atomic_folder` (a temporary sibling renamed into place, marker inside). A new writer
(a command added later) adopts both in two lines::

    with output_folder(out, "workspace", force=force):   # held for the whole command
        ...compute...
        with atomic_folder(out) as tmp:                  # marker written into tmp
            write files into tmp
"""

from __future__ import annotations

import contextlib
import csv
import datetime
import errno
import fcntl
import json
import os
import shlex
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from cdprlab.errors import OutputError
from cdprlab.version import __version__

MARKER = ".cdprlab-output"
LOCK_SUFFIX = ".cdprlab-lock"
# the command line recorded in markers and locks (the CLI sets it; library callers get python's argv)
COMMAND: str | None = None
# folders whose lock this process holds (resolved path -> (fd, depth)): claims nest
_HELD: dict[str, list[int]] = {}


def command_line() -> str:
    """The command recorded in markers and lock files."""
    return COMMAND if COMMAND is not None else shlex.join(sys.argv)


def os_error(folder: Path | str, what: str, exc: OSError) -> OutputError:
    """One line for an operating-system error while writing ``folder`` (no space, no permission...)."""
    reason = exc.strerror or type(exc).__name__
    if exc.errno == errno.ENOSPC:
        reason = "no space left on the device"
    return OutputError(f"{folder}: {what}: {reason}")


def read_marker(folder: Path) -> dict[str, Any] | None:
    """The marker of a cdprlab output folder (a dict), or None if ``folder`` has none."""
    path = Path(folder) / MARKER
    try:
        info = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError):
        return {}  # a marker that cannot be read still says the folder is cdprlab's
    return info if isinstance(info, dict) else {}


def write_marker(folder: Path, command: str | None = None) -> None:
    """Write the marker (tool, version, command, time) into ``folder``, atomically."""
    info = {
        "tool": "cdprlab",
        "version": __version__,
        "command": command or command_line(),
        "time": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    tmp = Path(folder) / f"{MARKER}.tmp-{os.getpid()}"
    try:
        tmp.write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")
        os.replace(tmp, Path(folder) / MARKER)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _check_path(folder: Path) -> Path:
    """Refuse output paths that can never be an output folder; return the absolute path."""
    text = str(folder)
    if not text.strip():
        raise OutputError("--out: the output folder is an empty path")
    if "\0" in text:
        raise OutputError("--out: the output folder contains a NUL character")
    absolute = Path(os.path.abspath(folder))
    cwd = Path(os.getcwd())
    if absolute == cwd or absolute in cwd.parents:
        raise OutputError(f"{folder}: the output folder is (or contains) the working directory; name a new folder")
    if absolute.parent == absolute:
        raise OutputError(f"{folder}: the output folder is a file system root")
    for top in ("/proc", "/sys", "/dev"):
        if absolute == Path(top) or Path(top) in absolute.parents:
            raise OutputError(f"{folder}: the output folder is under {top}, which holds no files")
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{folder}: the output folder is an existing file")
    return absolute


def _is_empty(folder: Path, leftover: Callable[[Path], bool] | None) -> bool:
    for p in folder.iterdir():
        if p.name.startswith(f"{MARKER}.tmp-") or (leftover is not None and leftover(p)):
            continue
        return False
    return True


def _holder(lock: Path) -> str:
    try:
        info = json.loads(lock.read_text(encoding="utf-8"))
        return f"pid {int(info['pid'])}, `{info['command']}`, since {info['started']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "a process that has not said who it is yet"


def _acquire(folder: Path, absolute: Path) -> int:
    """Take the lock of ``folder`` (a file beside it) without waiting; return its descriptor."""
    lock = absolute.parent / f".{absolute.name}{LOCK_SUFFIX}"
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise os_error(folder, "cannot create the lock file beside the output folder", exc) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise OutputError(
                f"{folder}: another cdprlab is writing this folder ({_holder(lock)}); "
                "wait for it to finish or choose another --out"
            ) from None
        except OSError as exc:
            os.close(fd)
            raise os_error(folder, "cannot lock the output folder", exc) from None
        # the previous holder unlinks the file when it lets go: a lock on an unlinked file is no lock
        try:
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    info = {
        "pid": os.getpid(),
        "command": command_line(),
        "started": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    try:
        os.ftruncate(fd, 0)
        os.write(fd, (json.dumps(info) + "\n").encode())
    except OSError as exc:
        _release(fd, lock)
        raise os_error(folder, "cannot write the lock file", exc) from None
    return fd


def _release(fd: int, lock: Path) -> None:
    with contextlib.suppress(OSError):
        lock.unlink()  # while still holding it, so a waiting writer re-checks the inode
    os.close(fd)


def remove_leftovers(absolute: Path) -> None:
    """Remove what a killed writer of ``absolute`` left: ``.NAME.tmp-*`` / ``.NAME.old-*`` beside it,
    and the same inside it (a study's ``.report.tmp-*``). Call only while holding the folder's lock."""
    patterns = [(absolute.parent, f".{absolute.name}.tmp-"), (absolute.parent, f".{absolute.name}.old-")]
    for where, prefix in patterns:
        with contextlib.suppress(OSError):
            for p in where.glob(f"{prefix}*"):
                _remove(p)
    if absolute.is_dir() and read_marker(absolute) is not None:
        with contextlib.suppress(OSError):
            for p in absolute.iterdir():
                if p.name.startswith(".") and (".tmp-" in p.name or ".old-" in p.name):
                    _remove(p)


def _remove(p: Path) -> None:
    if p.is_dir() and not p.is_symlink():
        shutil.rmtree(p, ignore_errors=True)
    else:
        with contextlib.suppress(OSError):
            p.unlink()


@contextlib.contextmanager
def output_folder(
    folder: str | Path,
    command: str,
    *,
    force: bool = False,
    resume: bool = False,
    owned: Callable[[Path], bool] | None = None,
    leftover: Callable[[Path], bool] | None = None,
) -> Iterator[Path]:
    """Claim ``folder`` as the output of ``command`` for the duration of the ``with`` block.

    Checks the path (not empty, not the working directory, not under /proc, not a file), then
    applies the marker rule: a folder that does not exist or is empty is fine; a non-empty folder
    without cdprlab's marker (:data:`MARKER`; ``owned`` may accept older markers) is refused,
    always; one with the marker is refused unless ``force`` (replace it) or ``resume`` (a study
    continuing in place). Then takes an exclusive ``fcntl.flock`` on ``.NAME.cdprlab-lock``
    beside the folder (a second writer is refused with the holder's pid, command and start
    time) and removes the temporary folders a killed writer left. Claims of one folder nest
    within a process. Parent folders created here are removed again if the block fails while
    they are still empty.

    Raises
    ------
    OutputError
        one line naming the folder and the problem.
    """
    if not str(folder).strip():
        raise OutputError("--out: the output folder is an empty path")
    folder = Path(folder)
    absolute = _check_path(folder)
    key = str(absolute)
    if key in _HELD:
        _HELD[key][1] += 1
        try:
            yield folder
        finally:
            _HELD[key][1] -= 1
        return
    created: list[Path] = []
    parent = absolute.parent
    missing = []
    while not parent.exists():
        missing.append(parent)
        parent = parent.parent
    try:
        for p in reversed(missing):
            p.mkdir()
            created.append(p)
    except OSError as exc:
        _rmdirs(created)
        raise os_error(folder, "cannot create the output folder", exc) from None
    if not parent.is_dir() and not missing:
        raise OutputError(f"{folder}: cannot create the output folder: {parent} is not a folder")
    try:
        fd = _acquire(folder, absolute)
    except BaseException:
        _rmdirs(created)
        raise
    lock = absolute.parent / f".{absolute.name}{LOCK_SUFFIX}"
    _HELD[key] = [fd, 1]
    ok = False
    try:
        _check_owner(folder, absolute, command, force, resume, owned, leftover)
        remove_leftovers(absolute)
        yield folder
        ok = True
    finally:
        del _HELD[key]
        _release(fd, lock)
        if not ok:
            _rmdirs(created)


def _check_owner(folder, absolute: Path, command, force, resume, owned, leftover) -> None:
    if not absolute.exists():
        return
    if not absolute.is_dir():
        raise OutputError(f"{folder}: the output folder is an existing file")
    try:
        empty = _is_empty(absolute, leftover)
    except OSError as exc:
        raise os_error(folder, "cannot read the output folder", exc) from None
    if empty:
        return
    marker = read_marker(absolute)
    if marker is None and not (owned is not None and owned(absolute)):
        raise OutputError(
            f"{folder}: the folder is not empty and was not written by cdprlab (no {MARKER} marker); "
            "cdprlab never replaces it: choose another --out"
        )
    if resume or force:
        return
    what = f" by `{marker['command']}`" if marker and isinstance(marker.get("command"), str) else ""
    raise OutputError(
        f"{folder}: holds an earlier cdprlab output{what}; use --force to replace it, or choose another --out"
    )


def _rmdirs(created: list[Path]) -> None:
    for p in reversed(created):
        with contextlib.suppress(OSError):
            p.rmdir()


@contextlib.contextmanager
def atomic_folder(folder: Path, command: str | None = None) -> Iterator[Path]:
    """Yield a temporary sibling folder; on success it replaces ``folder`` in one rename.

    The folder is claimed with :func:`output_folder` (lock; an existing folder without cdprlab's
    marker is refused; an earlier cdprlab output is replaced, the CLI asks for ``--force``
    before getting here) and the marker is written into it. On any error, Ctrl-C included,
    the temporary folder is removed and ``folder`` is left as it was.
    """
    folder = Path(folder)
    with output_folder(folder, command or "write", force=True):
        try:
            tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.tmp-", dir=folder.parent))
        except OSError as exc:
            raise os_error(folder, "cannot create the output folder", exc) from None
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes 0700; give the folder the usual permissions
        try:
            write_marker(tmp)
            yield tmp
            old = None
            if folder.exists():
                old = folder.parent / f".{folder.name}.old-{os.getpid()}"
                os.replace(folder, old)
            try:
                os.replace(tmp, folder)
            except OSError:
                if old is not None:
                    os.replace(old, folder)  # put the previous output back
                raise
        except OSError as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            raise os_error(folder, "cannot write the output folder", exc) from None
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


def timeseries_table(result) -> tuple[list[str], np.ndarray]:
    m = result.u.shape[1]
    if result.X.shape[1] == 7:  # spatial: pose (x, y, z, qw, qx, qy, qz), twist (v, omega), 6 channels
        pose = ["x", "y", "z", "qw", "qx", "qy", "qz"]
        twist = ["vx", "vy", "vz", "wx", "wy", "wz"]
        chan = ["x", "y", "z", "rx", "ry", "rz"]
        wrench = ["fx", "fy", "fz", "mx", "my", "mz"]
        cols = ["t", *pose, *twist, *(f"{c}_d" for c in pose), *(f"{c}_d" for c in twist)]
        cols += [f"u{i + 1}" for i in range(m)] + [f"tension{i + 1}" for i in range(m)]
        cols += [f"s_{c}" for c in chan] + [f"wd_{c}" for c in wrench] + ["internal_force"]
        data = np.column_stack(
            [result.t, result.X, result.Xdot, result.Xd, result.Xd_dot, result.u, result.tension, result.s,
             result.disturbance, result.internal_force]
        )  # fmt: skip
        return cols, data
    cols = [
        "t",
        "x",
        "y",
        "phi",
        "xdot",
        "ydot",
        "phidot",
        "x_d",
        "y_d",
        "phi_d",
        "xdot_d",
        "ydot_d",
        "phidot_d",
    ]
    cols += [f"u{i + 1}" for i in range(m)] + [f"tension{i + 1}" for i in range(m)]
    cols += ["s_x", "s_y", "s_phi", "wd_x", "wd_y", "wd_phi", "internal_force"]
    data = np.column_stack(
        [result.t, result.X, result.Xdot, result.Xd, result.Xd_dot, result.u, result.tension, result.s,
         result.disturbance, result.internal_force]
    )  # fmt: skip
    return cols, data


def summary(result) -> dict[str, Any]:
    return {
        "experiment": result.experiment.name,
        "status": result.status,
        "message": result.message,
        "cdprlab_version": __version__,
        "wall_time_s": result.wall_time,
        "counters": result.counters,
        "metrics": result.metrics(),
        "conditions": result.info.get("paper_conditions", {}),  # computed by the caller (CLI, report)
    }


#: time-series formats of a run folder: timeseries.csv always, timeseries.parquet / timeseries.mat on request
TIMESERIES_FORMATS = ("csv", "parquet", "mat")


def check_formats(formats, source: str = "--format") -> tuple[str, ...]:
    """The requested time-series formats, validated (ConfigError naming the bad one); csv always included."""
    from cdprlab.errors import ConfigError

    out = ["csv"]
    for name in formats or ():
        fmt = str(name).strip().lower().lstrip(".")
        if fmt not in TIMESERIES_FORMATS:
            raise ConfigError(
                source, str(name), f"unknown time-series format; choose from {', '.join(TIMESERIES_FORMATS)}"
            )
        if fmt not in out:
            out.append(fmt)
    return tuple(out)


def write_timeseries(cols: list[str], data: np.ndarray, folder: Path, formats=("csv",)) -> list[Path]:
    """Write the (samples, channels) table ``data`` with column names ``cols`` as timeseries.<format>.

    csv: a header line and 10 significant digits; parquet: one float64 column per channel (pyarrow);
    mat: MATLAB 5 file (``scipy.io.savemat``) with one (samples, 1) variable per column, the whole table as
    ``data`` (samples, channels) and the names as the cell array ``columns``, in full float64 precision.
    """
    written = []
    for fmt in check_formats(formats):
        path = folder / f"timeseries.{fmt}"
        if fmt == "csv":
            np.savetxt(path, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
        elif fmt == "parquet":
            import pyarrow as pa
            import pyarrow.parquet as pq

            pq.write_table(pa.table({c: data[:, j] for j, c in enumerate(cols)}), path)
        else:
            from scipy.io import savemat

            columns = np.empty((len(cols),), dtype=object)
            columns[:] = cols
            variables: dict[str, Any] = {c: data[:, j : j + 1] for j, c in enumerate(cols)}
            savemat(path, {**variables, "data": data, "columns": columns}, do_compression=True, oned_as="column")
        written.append(path)
    return written


def write_result(result, folder: Path, formats=("csv",)) -> Path:
    """timeseries.csv (and timeseries.parquet / .mat for ``formats``, :func:`write_timeseries`), events.csv,
    metrics.csv, summary.json and the resolved experiment.toml."""
    formats = check_formats(formats)
    with atomic_folder(folder) as tmp:
        cols, data = timeseries_table(result)
        write_timeseries(cols, data, tmp, formats)
        if "fk_iterations" in result.measured:  # [sensing] type = "encoders": what the controller received
            meas = result.measured
            p, n = meas["X"].shape[1], meas["Xdot"].shape[1]
            head = ["t"] + [f"X{a}_measured" for a in range(p)] + [f"X{a}_true" for a in range(p)]
            head += [f"Xdot{a}_measured" for a in range(n)] + ["fk_iterations", "fk_residual"]
            k = np.arange(meas["X"].shape[0]) * result.experiment.simulation.dt
            table = np.column_stack(
                [k, meas["X"], meas["X_true"], meas["Xdot"], meas["fk_iterations"], meas["fk_residual"]]
            )
            np.savetxt(tmp / "measured.csv", table, delimiter=",", header=",".join(head), comments="", fmt="%.12g")
        with open(tmp / "events.csv", "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(["t", "kind", "cable", "value", "reason"])
            for ev in result.events:
                writer.writerow(
                    [
                        ev["t"],
                        ev["kind"],
                        ev.get("cable", ""),
                        ev.get("value", ""),
                        ev.get("reason", ""),
                    ]
                )
        info = summary(result)
        with open(tmp / "metrics.csv", "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(["metric", "value"])
            for k, v in info["metrics"].items():
                writer.writerow([k, v])
        (tmp / "summary.json").write_text(json.dumps(info, indent=2, default=float) + "\n")
        (tmp / "experiment.toml").write_text(
            f"# resolved experiment written by cdprlab {__version__}; `cdprlab run` re-runs it\n"
            + result.experiment.to_toml()
        )
    return folder
