"""Desired paths X_d(t) with their first and second derivatives.

Every path is evaluated by one compiled kernel, :func:`reference`, from a type code, a
parameter vector and (for sampled paths) a table. Paths that move start from rest: the
angular speed along the circle and the lemniscate ramps up over ``ramp`` seconds with a
quintic smoothstep (speed and acceleration continuous, the position C^3), because a
velocity jump at t = 0 feeds the Caputo memory of the fractional controller a slowly
decaying bias (references, sec. 5).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from cdprlab import config
from cdprlab.config import field
from cdprlab.core.component import Built
from cdprlab.core.kernels import JIT, JIT_INLINE
from cdprlab.errors import ConfigError

POINT, CIRCLE, LEMNISCATE, QUINTIC, TABLE = range(5)


@dataclass(frozen=True)
class Point:
    """Stay at one pose."""

    type: str = "point"
    pose: tuple[float, float, float] = field((0.0, 0.0, 0.0), doc="pose [x, y, phi] (m, m, rad)")


@dataclass(frozen=True)
class Circle:
    """A circle at constant speed after a smooth start from rest (the paper's path)."""

    type: str = "circle"
    center: tuple[float, float] = field((0.0, 0.0), doc="centre (m)")
    radius: float = field(0.2, check="positive", doc="radius (m)")
    period: float = field(5.0, check="positive", doc="time per revolution at full speed (s)")
    ramp: float = field(1.0, check="nonnegative", doc="speed ramp-up time from rest (s); 0 = jump")
    start_angle: float = field(0.0, doc="polar angle of the first point (rad)")
    clockwise: bool = field(False, doc="direction of travel")
    phi: float = field(0.0, doc="platform orientation phi_d (rad), constant")


@dataclass(frozen=True)
class Lemniscate:
    """Lemniscate of Gerono x = a sin(theta), y = a/2 sin(2 theta), smooth start from rest."""

    type: str = "lemniscate"
    center: tuple[float, float] = field((0.0, 0.0), doc="centre (m)")
    amplitude: float = field(0.2, check="positive", doc="half width a (m)")
    period: float = field(8.0, check="positive", doc="time per figure eight at full speed (s)")
    ramp: float = field(1.0, check="nonnegative", doc="speed ramp-up time from rest (s)")
    phi: float = field(0.0, doc="platform orientation phi_d (rad), constant")


@dataclass(frozen=True)
class Quintic:
    """Rest-to-rest point-to-point motion with a quintic time scaling."""

    type: str = "quintic"
    start: tuple[float, float, float] = field((0.0, 0.0, 0.0), doc="start pose (m, m, rad)")
    goal: tuple[float, float, float] = field((0.2, 0.1, 0.0), doc="goal pose (m, m, rad)")
    start_time: float = field(0.5, check="nonnegative", doc="time the motion starts (s)")
    duration: float = field(2.0, check="positive", doc="duration of the motion (s)")


@dataclass(frozen=True)
class CsvPath:
    """A path from a CSV file with columns t, x, y, phi (header line optional).

    The samples are interpolated by a cubic spline with zero end velocities; times
    must start at 0 and increase strictly; the path holds its last pose after the end.
    """

    type: str = "csv"
    file: str = field("", doc="CSV file (relative paths are relative to the experiment file)")


TRAJECTORIES = {
    "point": Point,
    "circle": Circle,
    "lemniscate": Lemniscate,
    "quintic": Quintic,
    "csv": CsvPath,
}
Trajectory = Point | Circle | Lemniscate | Quintic | CsvPath


def trajectory_from_mapping(data: dict, source: str, base_dir: Path | None = None) -> Trajectory:
    kind = data.get("type", "circle")
    if kind not in TRAJECTORIES:
        raise ConfigError(source, "trajectory.type", f"unknown type {kind!r} (known: {', '.join(TRAJECTORIES)})")
    traj: Trajectory = config.build(TRAJECTORIES[kind], {**data, "type": kind}, source, "trajectory")
    if isinstance(traj, CsvPath):
        if not traj.file:
            raise ConfigError(source, "trajectory.file", "a csv path needs a file")
        path = Path(traj.file)
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
        load_csv_path(path, source)  # validate now, not in the middle of a run
        traj = CsvPath(file=str(path.resolve()))
    return traj


def load_csv_path(path: Path, source: str) -> np.ndarray:
    return config.read_time_table(path, source, "trajectory.file", ("t", "x", "y", "phi"), start_at_zero=True)


def compile_trajectory(traj: Trajectory, duration: float, dt: float) -> tuple[int, np.ndarray, np.ndarray]:
    """(code, params, table) for :func:`reference`."""
    empty = np.zeros((1, 9))
    if isinstance(traj, Point):
        return POINT, np.array(traj.pose, float), empty
    if isinstance(traj, Circle):
        direction = -1.0 if traj.clockwise else 1.0
        p = [
            *traj.center,
            traj.radius,
            2 * np.pi / traj.period * direction,
            traj.ramp,
            traj.start_angle,
            traj.phi,
        ]
        return CIRCLE, np.array(p, float), empty
    if isinstance(traj, Lemniscate):
        p = [*traj.center, traj.amplitude, 2 * np.pi / traj.period, traj.ramp, 0.0, traj.phi]
        return LEMNISCATE, np.array(p, float), empty
    if isinstance(traj, Quintic):
        p = [*traj.start, *traj.goal, traj.start_time, traj.duration]
        return QUINTIC, np.array(p, float), empty
    if isinstance(traj, CsvPath):
        from scipy.interpolate import CubicSpline

        data = load_csv_path(Path(traj.file), traj.file)
        spline = CubicSpline(data[:, 0], data[:, 1:], bc_type="clamped")
        t_end = data[-1, 0]
        step = min(dt, 1e-3)
        n = int(np.ceil(t_end / step)) + 1
        ts = np.minimum(np.arange(n) * step, t_end)
        table = np.hstack([spline(ts), spline(ts, 1), spline(ts, 2)])
        return TABLE, np.array([step, t_end]), np.ascontiguousarray(table)
    raise TypeError(traj)  # pragma: no cover


@njit(cache=True, error_model="numpy", inline="always")
def _phase(t, omega, ramp):
    """theta, theta', theta'' of the smooth start: omega(t) ramps from 0 by a quintic smoothstep."""
    if ramp <= 0.0:
        return omega * t, omega, 0.0
    if t < ramp:
        s = t / ramp
        s2 = s * s
        S = s2 * s2 * (2.5 - 3.0 * s + s2)
        v = s2 * s * (10.0 - 15.0 * s + 6.0 * s2)
        a = s2 * (30.0 - 60.0 * s + 30.0 * s2) / ramp
        return omega * ramp * S, omega * v, omega * a
    return omega * (0.5 * ramp + (t - ramp)), omega, 0.0


@njit(**JIT)
def _point(params, table, t, out):
    out[0] = params[0]
    out[1] = params[1]
    out[2] = params[2]


@njit(**JIT)
def _circle(params, table, t, out):
    th, w, a = _phase(t, params[3], params[4])
    ang = params[5] + th
    c = np.cos(ang)
    s = np.sin(ang)
    R = params[2]
    out[0] = params[0] + R * c
    out[1] = params[1] + R * s
    out[2] = params[6]
    out[3] = -R * s * w
    out[4] = R * c * w
    out[6] = -R * s * a - R * c * w * w
    out[7] = R * c * a - R * s * w * w


@njit(**JIT)
def _lemniscate(params, table, t, out):
    th, w, a = _phase(t, params[3], params[4])
    A = params[2]
    s1 = np.sin(th)
    c1 = np.cos(th)
    s2 = np.sin(2.0 * th)
    c2 = np.cos(2.0 * th)
    out[0] = params[0] + A * s1
    out[1] = params[1] + 0.5 * A * s2
    out[2] = params[6]
    out[3] = A * c1 * w
    out[4] = A * c2 * w
    out[6] = A * (c1 * a - s1 * w * w)
    out[7] = A * (c2 * a - 2.0 * s2 * w * w)


@njit(**JIT)
def _quintic(params, table, t, out):
    T = params[7]
    tau = (t - params[6]) / T
    if tau < 0.0:
        tau = 0.0
    if tau > 1.0:
        tau = 1.0
    inside = 1.0 if 0.0 < tau < 1.0 else 0.0
    tau2 = tau * tau
    s = tau2 * tau * (10.0 - 15.0 * tau + 6.0 * tau2)
    ds = tau2 * (30.0 - 60.0 * tau + 30.0 * tau2) / T * inside
    dds = tau * (60.0 - 180.0 * tau + 120.0 * tau2) / (T * T) * inside
    for k in range(3):
        delta = params[3 + k] - params[k]
        out[k] = params[k] + delta * s
        out[3 + k] = delta * ds
        out[6 + k] = delta * dds


@njit(**JIT)
def _table(params, table, t, out):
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


@njit(cache=True, error_model="numpy", inline="always")
def _zero(out):
    for k in range(out.shape[0]):
        out[k] = 0.0


@njit(**JIT_INLINE)
def point_step(data, t, out):
    """Loop step of :class:`Point`: out = [X_d, X_d', X_d''] at t."""
    _zero(out)
    _point(data[0], data[1], t, out)


@njit(**JIT_INLINE)
def circle_step(data, t, out):
    """Loop step of :class:`Circle`."""
    _zero(out)
    _circle(data[0], data[1], t, out)


@njit(**JIT_INLINE)
def lemniscate_step(data, t, out):
    """Loop step of :class:`Lemniscate`."""
    _zero(out)
    _lemniscate(data[0], data[1], t, out)


@njit(**JIT_INLINE)
def quintic_step(data, t, out):
    """Loop step of :class:`Quintic`."""
    _zero(out)
    _quintic(data[0], data[1], t, out)


@njit(**JIT_INLINE)
def table_step(data, t, out):
    """Loop step of :class:`CsvPath`."""
    _zero(out)
    _table(data[0], data[1], t, out)


STEPS = {POINT: "point_step", CIRCLE: "circle_step", LEMNISCATE: "lemniscate_step", QUINTIC: "quintic_step"}
STEPS[TABLE] = "table_step"


def reference_component(traj: Trajectory, duration: float, dt: float) -> Built:
    """The path as a loop component (role ``"reference"``)."""
    code, params, table = compile_trajectory(traj, duration, dt)
    return Built({"reference": f"{__name__}:{STEPS[code]}"}, (params, table))


@njit(cache=True, error_model="numpy")
def reference(code, params, table, t, out):
    """Fill out[0:3] = X_d(t), out[3:6] = X_d'(t), out[6:9] = X_d''(t) (any path, by its code;
    the closed loop calls the path's own step instead)."""
    for k in range(9):
        out[k] = 0.0
    if code == POINT:
        _point(params, table, t, out)
    elif code == CIRCLE:
        _circle(params, table, t, out)
    elif code == LEMNISCATE:
        _lemniscate(params, table, t, out)
    elif code == QUINTIC:
        _quintic(params, table, t, out)
    else:
        _table(params, table, t, out)
    # One exit and a last use of each array after the branches: numba's reference-count
    # pruning then removes the per-call increfs and decrefs.
    keep = params.shape[0] + table.shape[0] + out.shape[0]  # noqa: F841


def sample(traj: Trajectory, times, dt: float = 1e-3) -> np.ndarray:
    """X_d, X_d', X_d'' at the given times, shape (len(times), 9)."""
    ts = np.asarray(times, float)
    code, params, table = compile_trajectory(traj, float(ts.max(initial=0.0)), dt)
    out = np.empty((ts.size, 9))
    for k, t in enumerate(ts):
        reference(code, params, table, t, out[k])
    return out
