"""Metrics of a run: pure functions of a Result (references, sec. 6).

e = X_d - X is the true tracking error (not the measured one), rho = |(e_x, e_y)| the
position error, h = 1/control_rate. The sums (ISE, IAE, ITAE, effort, chattering, extreme
tensions) are accumulated by the compiled loop over *every* control sample, so they do not
depend on ``record_every``; settling time and the high-frequency share use the recorded
series.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numba import njit

import cdprlab.jit  # noqa: F401  (the package's cache stamp, before any @njit of this module)


@dataclass(frozen=True)
class Metric:
    """One metric: its unit (SI; "" for a count or a share), what it measures, and whether lower is better."""

    unit: str
    description: str
    lower_is_better: bool = True


#: the one registry of metrics: name -> Metric (reports, studies and batch read it)
REGISTRY: dict[str, Metric] = {
    "rmse": Metric("m", "RMS of the position error |(e_x, e_y)| (m)"),
    "rmse_x": Metric("m", "RMS of e_x (m)"),
    "rmse_y": Metric("m", "RMS of e_y (m)"),
    "rmse_phi": Metric("rad", "RMS of e_phi (rad)"),
    "rmse_tracking": Metric(
        "m",
        "RMS of the position error after the transient (t >= 2 s, or the second half of a shorter run; m), over "
        "the recorded samples",
    ),
    "max_error": Metric("m", "largest position error (m); includes the initial offset"),
    "max_error_x": Metric("m", "largest |e_x| over the recorded samples (m)"),
    "max_error_y": Metric("m", "largest |e_y| over the recorded samples (m)"),
    "max_error_phi": Metric("rad", "largest |e_phi| over the recorded samples (rad)"),
    "max_error_tracking": Metric(
        "m", "largest position error after the transient (t >= 2 s, or the second half of a shorter run)"
    ),
    "iae": Metric("m s", "sum |rho| h (m s)"),
    "ise": Metric("m^2 s", "sum rho^2 h (m^2 s)"),
    "itae": Metric("m s^2", "sum t |rho| h (m s^2)"),
    "settling_time": Metric("s", "first t after which rho stays below the threshold (s)"),
    "effort": Metric("N^2 m^2 s", "control effort sum |u|^2 h (N^2 m^2 s)"),
    "chattering": Metric("N m", "total variation of u, sum |u_k+1 - u_k|_1 (N m)"),
    "hf_share": Metric(
        "",
        "share of the power of u - mean(u) above the cut-off (NaN if the cut-off is not below the recorded "
        "series' Nyquist frequency)",
    ),
    "tension_min": Metric(
        "N",
        "lowest cable tension of eq. (13) (N); below t_min the cable is slack and the rigid-cable model no longer "
        "holds (a negative value is what the rigid model computes; such samples count as slack)",
        lower_is_better=False,
    ),
    "tension_max": Metric("N", "highest cable tension (N)"),
    "slack_share": Metric("", "share of control samples with a cable below t_min"),
    "infeasible_steps": Metric("", "control steps whose allocation had no admissible internal force"),
    "saturated_steps": Metric("", "control steps with a drive at its torque limit"),
    "estimation_rmse": Metric(
        "m",
        "RMS over every control sample of the position estimation error |p_measured - p_true| (the pose the "
        "controller received, with its delay, against the true pose at the same t_k; true-state sensing: the noise)",
    ),
    "estimation_max": Metric("m", "largest position estimation error |p_measured - p_true| (m)"),
    "estimation_rmse_rotation": Metric(
        "rad", "RMS of the orientation estimation error (planar: phi; spatial: rotation angle)"
    ),
    "fk_failed_steps": Metric("", "control samples whose forward kinematics did not converge"),
    # spatial runs only (NaN for a planar run, as the planar-only rmse_phi, settling_time, ... for a spatial one)
    "rmse_z": Metric("m", "RMS of e_z (m; spatial runs)"),
    "rmse_rx": Metric("rad", "RMS of the x component of the rotation error log(R_d R^T) (rad; spatial runs)"),
    "rmse_ry": Metric("rad", "RMS of the y component of the rotation error log(R_d R^T) (rad; spatial runs)"),
    "rmse_rz": Metric("rad", "RMS of the z component of the rotation error log(R_d R^T) (rad; spatial runs)"),
    "rmse_rotation": Metric("rad", "RMS of the rotation error angle |log(R_d R^T)| (rad; spatial runs)"),
    "max_error_rotation": Metric("rad", "largest rotation error angle |log(R_d R^T)| over the recorded samples"),
}
#: name -> description (the registry's text, for tables and messages)
METRICS = {name: metric.description for name, metric in REGISTRY.items()}
#: metrics only one robot kind defines (the other kind's runs give NaN for them)
SPATIAL_ONLY = ("rmse_z", "rmse_rx", "rmse_ry", "rmse_rz", "rmse_rotation", "max_error_rotation")
PLANAR_ONLY = ("rmse_phi", "max_error_x", "max_error_y", "max_error_phi", "settling_time")


def metrics_for(robot) -> list[str]:
    """The registered metrics a run of ``robot`` defines (planar or spatial), in registry order."""
    skip = PLANAR_ONLY if getattr(robot, "kind", "planar") == "spatial" else SPATIAL_ONLY
    return [name for name in METRICS if name not in skip]


def accumulator_names(channels: Iterable[str]) -> list[str]:
    """Names of the loop's metric sums (cdprlab.core.kernels.A_*), for pose-error channels ``channels``."""
    fixed = ["ise", "iae", "itae", "effort", "total_variation", "max_error", "tension_min", "tension_max"]
    return fixed + [f"sum_e{c}2" for c in channels] + ["samples"]


def hf_share(u: np.ndarray, dt: float, cutoff: float) -> float:
    """Power of u - mean(u) above ``cutoff`` Hz over its total power (summed over drives).

    The periodogram is taken on the series zero-padded to the next length with only small
    prime factors (``scipy.fft.next_fast_len``): the same spectrum sampled a little more
    densely, and an FFT several times faster than at a length like 10,001 = 73 x 137.
    """
    from scipy.fft import next_fast_len

    if u.shape[0] < 4 or cutoff >= 0.5 / dt:  # too short, or no frequency above the cut-off is resolved
        return float("nan")
    size = next_fast_len(u.shape[0], real=True)
    coef = np.fft.rfft(_centred_rows(u, size), axis=1)
    total, above = _power_above(coef, 1.0 / (size * dt), cutoff)
    if total == 0:
        return 0.0
    return float(above / total)


@njit(cache=True, error_model="numpy")
def _centred_rows(u, size):
    """(m, size) array: row c is u[:, c] - mean(u[:, c]), then zeros."""
    n, m = u.shape
    x = np.zeros((m, size))
    for c in range(m):
        mean = 0.0
        for i in range(n):
            mean += u[i, c]
        mean /= n
        for i in range(n):
            x[c, i] = u[i, c] - mean
    return x


@njit(cache=True, error_model="numpy")
def _power_above(coef, df, cutoff):
    """(total power, power at frequencies k df > cutoff) of rfft coefficients (one row per drive)."""
    total = 0.0
    above = 0.0
    for c in range(coef.shape[0]):
        for k in range(coef.shape[1]):
            z = coef[c, k]
            p = z.real * z.real + z.imag * z.imag
            total += p
            if k * df > cutoff:
                above += p
    return total, above


@njit(cache=True, error_model="numpy")
def _series_errors(t, X, Xd, late_from, threshold, out):
    """One pass over the recorded samples (e = Xd - X, rho = hypot(e_x, e_y)).

    out = [max |e_x|, max |e_y|, max |e_phi|, max rho (t >= late_from), sum rho^2 (same),
    count (same), last index with rho >= threshold (-1: none)].
    """
    for k in range(7):
        out[k] = 0.0
    out[6] = -1.0
    for i in range(t.shape[0]):
        ex = Xd[i, 0] - X[i, 0]
        ey = Xd[i, 1] - X[i, 1]
        ep = Xd[i, 2] - X[i, 2]
        out[0] = max(out[0], abs(ex))
        out[1] = max(out[1], abs(ey))
        out[2] = max(out[2], abs(ep))
        rho = math.hypot(ex, ey)
        if t[i] >= late_from:
            out[3] = max(out[3], rho)
            out[4] += rho * rho
            out[5] += 1.0
        if rho >= threshold:
            out[6] = i


def estimation_errors(measured: dict[str, np.ndarray]) -> dict[str, float]:
    """estimation_rmse, estimation_max (m) and estimation_rmse_rotation (rad) from a Result's ``measured``.

    ``measured["X"]`` and ``measured["X_true"]`` are (N, 3) planar poses or (N, 7) spatial poses
    (position, unit quaternion); the rotation error is the angle of q_measured q_true^*.
    """
    nan = float("nan")
    if not measured or measured["X"].shape[0] == 0:
        return {"estimation_rmse": nan, "estimation_max": nan, "estimation_rmse_rotation": nan}
    Xm, Xt = measured["X"], measured["X_true"]
    npos = 2 if Xm.shape[1] == 3 else 3
    rho = np.sqrt(np.sum((Xm[:, :npos] - Xt[:, :npos]) ** 2, axis=1))
    if Xm.shape[1] == 3:
        angle = Xm[:, 2] - Xt[:, 2]
    else:
        # q_m q_t^* = (w, v): angle = 2 atan2(|v|, |w|), accurate for small angles (q and -q are one rotation)
        a1, v1, a2, v2 = Xm[:, 3:4], Xm[:, 4:7], Xt[:, 3:4], Xt[:, 4:7]
        w = a1[:, 0] * a2[:, 0] + np.sum(v1 * v2, axis=1)
        v = a2 * v1 - a1 * v2 - np.cross(v1, v2)
        angle = 2.0 * np.arctan2(np.linalg.norm(v, axis=1), np.abs(w))
    return {
        "estimation_rmse": float(np.sqrt(np.mean(rho**2))),
        "estimation_max": float(rho.max()),
        "estimation_rmse_rotation": float(np.sqrt(np.mean(angle**2))),
    }


def compute_metrics(
    result,
    settle_threshold: float = 1e-3,
    hf_cutoff: float = 15.0,
    transient: float = 2.0,
    names: Iterable[str] | None = None,
) -> dict[str, float]:
    """The metrics of METRICS (or only ``names``) for one Result.

    ``transient``: seconds left out of the ``*_tracking`` metrics (at most half the run).
    """
    if result.X.shape[1] == 7:  # a spatial run: its own channels (spatial_metrics)
        return spatial_metrics(result, names, hf_cutoff, transient)
    acc = result.accumulators
    n = max(acc["samples"], 1.0)
    duration = n / result.experiment.simulation.control_rate
    dt_rec = result.experiment.simulation.dt * result.experiment.simulation.record_every
    t = result.t
    series = np.empty(7)
    _series_errors(t, result.X, result.Xd, min(transient, 0.5 * duration), settle_threshold, series)
    if t.size == 0:
        max_axis = [float("nan")] * 3
        settle = float("nan")
    else:
        max_axis = [float(v) for v in series[:3]]
        last = int(series[6])
        settle = float(t[0]) if last < 0 else (float("inf") if last + 1 >= t.size else float(t[last + 1]))
    late_count = series[5]
    wanted = set(METRICS if names is None else names)
    out = {
        "rmse": float(np.sqrt(acc["ise"] / duration)),
        "rmse_x": float(np.sqrt(acc["sum_ex2"] / n)),
        "rmse_y": float(np.sqrt(acc["sum_ey2"] / n)),
        "rmse_phi": float(np.sqrt(acc["sum_ephi2"] / n)),
        "max_error": acc["max_error"],
        "max_error_x": max_axis[0],
        "max_error_y": max_axis[1],
        "max_error_phi": max_axis[2],
        "max_error_tracking": float(series[3]),
        "rmse_tracking": float(np.sqrt(series[4] / late_count)) if late_count > 0 else float("nan"),
        "iae": acc["iae"],
        "ise": acc["ise"],
        "itae": acc["itae"],
        "settling_time": settle,
        **_command_metrics(result, wanted, dt_rec, hf_cutoff),
        **_sensing_metrics(result),
    }
    return out if names is None else _select(out, names)


def _command_metrics(result, wanted: set[str], dt_rec: float, hf_cutoff: float) -> dict[str, float]:
    """The drum-torque and tension metrics, the same for every robot kind."""
    acc, cnt = result.accumulators, result.counters
    return {
        "effort": acc["effort"],
        "chattering": acc["total_variation"],
        "hf_share": hf_share(result.u, dt_rec, hf_cutoff) if "hf_share" in wanted else float("nan"),
        "tension_min": acc["tension_min"],
        "tension_max": acc["tension_max"],
        "slack_share": cnt["slack_samples"] / max(acc["samples"], 1.0),
        "infeasible_steps": float(cnt["infeasible_steps"]),
        "saturated_steps": float(cnt["saturated_steps"]),
    }


def _sensing_metrics(result) -> dict[str, float]:
    """The estimation errors of what the controller measured, and the failed forward kinematics."""
    return {**estimation_errors(result.measured), "fk_failed_steps": float(result.counters.get("fk_failed_steps", 0))}


def spatial_metrics(
    result, names: Iterable[str] | None = None, hf_cutoff: float = 15.0, transient: float = 2.0
) -> dict[str, float]:
    """The metrics of a spatial run (pose X (N, 7)): the position error rho = |p_d - p| (m) as the planar
    rmse/max_error/ise/iae/itae, RMS per channel (x, y, z in m; rx, ry, rz, the rotation vector of
    R_d R^T, in rad), the rotation error |log(R_d R^T)| (rad), effort, chattering, tensions, counts, the
    position error after the transient (*_tracking) and the estimation errors (:func:`estimation_errors`)."""
    from cdprlab.models.spatial import quaternion_log, quaternion_multiply

    acc = result.accumulators
    n = max(acc["samples"], 1.0)
    sim = result.experiment.simulation
    duration = n / sim.control_rate
    out = {
        "rmse": float(np.sqrt(acc["ise"] / duration)),
        "max_error": acc["max_error"],
        "iae": acc["iae"],
        "ise": acc["ise"],
        "itae": acc["itae"],
    }
    for c in ("x", "y", "z", "rx", "ry", "rz"):
        out[f"rmse_{c}"] = float(np.sqrt(acc[f"sum_e{c}2"] / n))
    out["rmse_rotation"] = float(np.sqrt(sum(acc[f"sum_e{c}2"] for c in ("rx", "ry", "rz")) / n))
    conj = np.array([1.0, -1.0, -1.0, -1.0])
    rot = [
        np.linalg.norm(quaternion_log(quaternion_multiply(qd, q * conj)))
        for qd, q in zip(result.Xd[:, 3:7], result.X[:, 3:7], strict=True)
    ]
    out["max_error_rotation"] = float(max(rot, default=float("nan")))
    dt_rec = sim.dt * sim.record_every
    wanted = set(out) | {"hf_share"} if names is None else set(names)
    out |= _command_metrics(result, wanted, dt_rec, hf_cutoff)
    out |= _spatial_tracking(result, transient, duration)
    out |= _sensing_metrics(result)
    return out if names is None else _select(out, names)


def _spatial_tracking(result, transient: float, duration: float) -> dict[str, float]:
    """rmse_tracking and max_error_tracking of a spatial run: rho = |p_d - p| over the recorded samples after
    the transient (``transient`` s, at most half the run), as the planar metrics of the same names."""
    late = result.t >= min(transient, 0.5 * duration)
    if not late.any():
        return {"rmse_tracking": float("nan"), "max_error_tracking": float("nan")}
    rho = np.linalg.norm(result.Xd[late, :3] - result.X[late, :3], axis=1)
    return {"rmse_tracking": float(np.sqrt(np.mean(rho**2))), "max_error_tracking": float(rho.max())}


def _select(out: dict[str, float], names: Iterable[str]) -> dict[str, float]:
    """The requested metrics; a registered metric this robot kind does not define is NaN (not applicable)."""
    return {k: out[k] if k in out or k not in REGISTRY else float("nan") for k in names}
