"""``csv``: a planar path from a CSV file (t, x, y, phi), spline-interpolated and tabulated."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
from numba import njit

from cdprlab import config
from cdprlab.config import field
from cdprlab.core.kernels import JIT, JIT_INLINE
from cdprlab.trajectory.base import PathBase, resolve_file, zero


@dataclass(frozen=True)
class CsvPath(PathBase):
    """A path from a CSV file with columns t, x, y, phi (header line optional).

    The samples are interpolated by a cubic spline with zero end velocities; times
    must start at 0 and increase strictly; the path holds its last pose after the end.
    """

    type: str = "csv"
    file: str = field("", doc="CSV file (relative paths are relative to the experiment file)")

    robots: ClassVar[tuple[str, ...]] = ("planar",)
    # the clamped spline is C2 inside, its acceleration jumps to 0 where the path holds its last pose; the
    # loop reads the spline tabulated every min(dt, 1 ms) and linearly interpolated
    continuity: ClassVar[int] = 1
    step: ClassVar[str] = f"{__name__}:table_step"

    def check(self, source: str, base_dir: Path | None = None) -> CsvPath:
        """The file read and checked now (not in the middle of a run); its path made absolute."""
        path = resolve_file(self.file, source, base_dir, "csv")
        load_csv_path(path, source)
        return CsvPath(file=str(path.resolve()))

    def arrays(self, duration: float, dt: float) -> tuple[np.ndarray, ...]:
        """([table step, end time], the spline's X, X', X'' every min(dt, 1 ms) (samples, 9))."""
        from scipy.interpolate import CubicSpline

        data = load_csv_path(Path(self.file), self.file)
        spline = CubicSpline(data[:, 0], data[:, 1:], bc_type="clamped")
        t_end = data[-1, 0]
        step = min(dt, 1e-3)
        n = int(np.ceil(t_end / step)) + 1
        ts = np.minimum(np.arange(n) * step, t_end)
        table = np.hstack([spline(ts), spline(ts, 1), spline(ts, 2)])
        return np.array([step, t_end]), np.ascontiguousarray(table)


def load_csv_path(path: Path, source: str) -> np.ndarray:
    """The CSV's rows (t, x, y, phi); ConfigError on bad input."""
    return config.read_time_table(path, source, "trajectory.file", ("t", "x", "y", "phi"), start_at_zero=True)


@njit(**JIT)
def table_path(params, table, t, out):
    """Linear interpolation of the spline samples; hold at rest after the end."""
    step = params[0]
    if t >= params[1]:
        last = table.shape[0] - 1
        for k in range(3):
            out[k] = table[last, k]
    else:
        x = t / step
        i = int(x)
        if i >= table.shape[0] - 1:
            i = table.shape[0] - 2
        f = x - i
        for k in range(9):
            out[k] = (1.0 - f) * table[i, k] + f * table[i + 1, k]


@njit(**JIT_INLINE)
def table_step(data, t, out):
    """Loop step of :class:`CsvPath`."""
    zero(out)
    table_path(data[0], data[1], t, out)
