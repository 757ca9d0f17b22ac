"""``csv-pose``: a spatial path from a CSV file (t, x, y, z, qw, qx, qy, qz), spline-interpolated and tabulated."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
from numba import njit

from cdprlab import config
from cdprlab.config import field
from cdprlab.core.kernels import JIT
from cdprlab.errors import ConfigError
from cdprlab.trajectory.base import PathBase, resolve_file

CSV_COLUMNS = ("t", "x", "y", "z", "qw", "qx", "qy", "qz")
ROW = 19  # values in a spatial reference row


@dataclass(frozen=True)
class CsvPose(PathBase):
    """A path from a CSV file with columns t, x, y, z, qw, qx, qy, qz (header line optional).

    Position and the rotation vector r = log(q (x) q_0*) relative to the first sample are interpolated by
    cubic splines with zero end velocities (so the path starts and ends at rest); q = exp(r) (x) q_0,
    omega = J_l(r) r' (base frame), omega' by central differences of that exact omega (h = 1e-5 s).
    Tabulated every min(dt, 1 ms), linearly interpolated in the loop (the quaternion renormalised).
    Every orientation must lie within pi - 1e-3 rad of the first; times start at 0 and increase; the
    path holds its last pose after the end.
    """

    type: str = "csv-pose"
    file: str = field("", doc="CSV with columns t, x, y, z, qw, qx, qy, qz")

    robots: ClassVar[tuple[str, ...]] = ("spatial",)
    continuity: ClassVar[int] = 1  # as the planar csv path: the acceleration jumps to 0 where the path ends
    step: ClassVar[str] = f"{__name__}:csv_pose_step"

    def check(self, source: str, base_dir: Path | None = None) -> CsvPose:
        """The file read and checked now (not in the middle of a run); its path made absolute."""
        path = resolve_file(self.file, source, base_dir, "csv-pose")
        load_pose_csv(path, source)  # validate now, not in the middle of a run
        return CsvPose(file=str(path.resolve()))

    def arrays(self, duration: float, dt: float) -> tuple[np.ndarray, ...]:
        """([table step, end time], the reference rows every min(dt, 1 ms) (samples, 19))."""
        return _pose_table(self, dt)


def load_pose_csv(path: Path, source: str) -> np.ndarray:
    """The CSV's rows (t, x, y, z, q) with unit, sign-continuous quaternions; ConfigError on bad input."""
    from cdprlab.models.spatial import quaternion_log, quaternion_multiply

    data = config.read_time_table(path, source, "trajectory.file", CSV_COLUMNS, start_at_zero=True)
    norms = np.linalg.norm(data[:, 4:8], axis=1)
    if not np.all(norms > 0.0):
        row = int(np.argmin(norms))
        raise ConfigError(source, "trajectory.file", f"{path}: row {row + 1} has a zero quaternion")
    data[:, 4:8] /= norms[:, None]
    for k in range(1, data.shape[0]):  # q and -q are one rotation: keep neighbours on one side
        if data[k, 4:8] @ data[k - 1, 4:8] < 0.0:
            data[k, 4:8] *= -1.0
    conj = data[0, 4:8] * np.array([1.0, -1.0, -1.0, -1.0])
    for k in range(data.shape[0]):
        angle = np.linalg.norm(quaternion_log(quaternion_multiply(data[k, 4:8], conj)))
        if angle > np.pi - 1e-3:
            raise ConfigError(
                source, "trajectory.file", f"{path}: row {k + 1} turns {angle:.4f} rad from the first (at most pi)"
            )
    return data


def _skew(r: np.ndarray) -> np.ndarray:
    K = np.zeros((*r.shape[:-1], 3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -r[..., 2], r[..., 1], -r[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = r[..., 2], -r[..., 1], r[..., 0]
    return K


def _omega(r: np.ndarray, dr: np.ndarray) -> np.ndarray:
    """omega = J_l(r) r' (rows), J_l = I + (1 - cos th)/th^2 [r]x + (th - sin th)/th^3 [r]x^2."""
    th = np.linalg.norm(r, axis=-1)
    small = th < 1e-4
    ts = np.where(small, 1.0, th)
    a = np.where(small, 0.5 - th**2 / 24.0, (1.0 - np.cos(ts)) / ts**2)
    b = np.where(small, 1.0 / 6.0 - th**2 / 120.0, (ts - np.sin(ts)) / ts**3)
    K = _skew(r)
    Kd = np.einsum("nij,nj->ni", K, dr)
    return dr + a[:, None] * Kd + b[:, None] * np.einsum("nij,nj->ni", K, Kd)


def _pose_table(traj: CsvPose, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """([step, t_end], table (samples, 19)) of a CSV pose path."""
    from scipy.interpolate import CubicSpline

    from cdprlab.models.spatial import quaternion_exp, quaternion_log, quaternion_multiply

    data = load_pose_csv(Path(traj.file), traj.file)
    q0 = data[0, 4:8]
    conj = q0 * np.array([1.0, -1.0, -1.0, -1.0])
    rot = np.array([quaternion_log(quaternion_multiply(q, conj)) for q in data[:, 4:8]])
    spline = CubicSpline(data[:, 0], np.hstack([data[:, 1:4], rot]), bc_type="clamped")
    t_end = float(data[-1, 0])
    step = min(dt, 1e-3)
    ts = np.minimum(np.arange(int(np.ceil(t_end / step)) + 1) * step, t_end)
    h = 1e-5

    def omega(t: np.ndarray) -> np.ndarray:
        return _omega(spline(t)[:, 3:], spline(t, 1)[:, 3:])

    table = np.zeros((ts.size, ROW))
    table[:, 0:3] = spline(ts)[:, :3]
    table[:, 7:10] = spline(ts, 1)[:, :3]
    table[:, 13:16] = spline(ts, 2)[:, :3]
    table[:, 3:7] = [quaternion_multiply(quaternion_exp(r), q0) for r in spline(ts)[:, 3:]]
    table[:, 10:13] = omega(ts)
    table[:, 16:19] = (omega(np.minimum(ts + h, t_end)) - omega(np.maximum(ts - h, 0.0))) / (
        np.minimum(ts + h, t_end) - np.maximum(ts - h, 0.0)
    )[:, None]
    return np.array([step, t_end]), np.ascontiguousarray(table)


@njit(**JIT)
def csv_pose_step(data, t, out):
    """out = reference row (19) of :class:`CsvPose`: the table linearly interpolated (quaternion renormalised);
    after the end the last pose at rest."""
    params, table = data
    step, t_end = params[0], params[1]
    last = table.shape[0] - 1
    if t >= t_end:
        for k in range(ROW):
            out[k] = table[last, k] if k < 7 else 0.0
        return
    x = t / step
    i = int(x)
    if i >= last:
        i = last - 1
    f = x - i
    for k in range(ROW):
        out[k] = (1.0 - f) * table[i, k] + f * table[i + 1, k]
    n = np.sqrt(out[3] * out[3] + out[4] * out[4] + out[5] * out[5] + out[6] * out[6])
    for k in range(3, 7):
        out[k] /= n
