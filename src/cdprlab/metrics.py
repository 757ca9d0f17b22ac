"""Metrics of a run: pure functions of a Result (references, sec. 6).

e = X_d - X is the true tracking error (not the measured one), rho = |(e_x, e_y)| the
position error, h = 1/control_rate. The sums (ISE, IAE, ITAE, effort, chattering, extreme
tensions) are accumulated by the compiled loop over *every* control sample, so they do not
depend on ``record_every``; settling time and the high-frequency share use the recorded
series.
"""

from __future__ import annotations

import numpy as np

METRICS = {
    "rmse": "RMS of the position error |(e_x, e_y)| (m)",
    "rmse_x": "RMS of e_x (m)",
    "rmse_y": "RMS of e_y (m)",
    "rmse_phi": "RMS of e_phi (rad)",
    "rmse_tracking": (
        "RMS of the position error after the transient (t >= 2 s, or the second half of a shorter run; m), over "
        "the recorded samples"
    ),
    "max_error": "largest position error (m); includes the initial offset",
    "max_error_x": "largest |e_x| over the recorded samples (m)",
    "max_error_y": "largest |e_y| over the recorded samples (m)",
    "max_error_phi": "largest |e_phi| over the recorded samples (rad)",
    "max_error_tracking": "largest position error after the transient (t >= 2 s, or the second half of a shorter run)",
    "iae": "sum |rho| h (m s)",
    "ise": "sum rho^2 h (m^2 s)",
    "itae": "sum t |rho| h (m s^2)",
    "settling_time": "first t after which rho stays below the threshold (s)",
    "effort": "control effort sum |u|^2 h (N^2 m^2 s)",
    "chattering": "total variation of u, sum |u_k+1 - u_k|_1 (N m)",
    "hf_share": (
        "share of the power of u - mean(u) above the cut-off (NaN if the cut-off is not below the recorded "
        "series' Nyquist frequency)"
    ),
    "tension_min": (
        "lowest cable tension of eq. (13) (N); below t_min the cable is slack and the rigid-cable model no longer "
        "holds (a negative value is what the rigid model computes; such samples count as slack)"
    ),
    "tension_max": "highest cable tension (N)",
    "slack_share": "share of control samples with a cable below t_min",
    "infeasible_steps": "control steps whose allocation had no admissible internal force",
    "saturated_steps": "control steps with a drive at its torque limit",
}


def settling_time(t: np.ndarray, rho: np.ndarray, threshold: float) -> float:
    """First time after which rho stays below threshold; inf if it never settles."""
    above = np.nonzero(rho >= threshold)[0]
    if above.size == 0:
        return float(t[0]) if t.size else float("nan")
    last = above[-1]
    if last + 1 >= t.size:
        return float("inf")
    return float(t[last + 1])


def hf_share(u: np.ndarray, dt: float, cutoff: float) -> float:
    """Power of u - mean(u) above ``cutoff`` Hz over its total power (summed over drives)."""
    if u.shape[0] < 4 or cutoff >= 0.5 / dt:  # too short, or no frequency above the cut-off is resolved
        return float("nan")
    x = u - u.mean(axis=0)
    coef = np.fft.rfft(x, axis=0)
    spec = coef.real**2 + coef.imag**2
    freq = np.fft.rfftfreq(u.shape[0], dt)
    total = spec.sum()
    if total == 0:
        return 0.0
    return float(spec[freq > cutoff].sum() / total)


def compute_metrics(
    result, settle_threshold: float = 1e-3, hf_cutoff: float = 15.0, transient: float = 2.0
) -> dict[str, float]:
    """All metrics of METRICS for one Result (``transient``: seconds excluded from max_error_tracking)."""
    acc = result.accumulators
    cnt = result.counters
    n = max(acc["samples"], 1.0)
    duration = n / result.experiment.simulation.control_rate
    rho = np.hypot(*(result.Xd[:, :2] - result.X[:, :2]).T) if result.t.size else np.zeros(0)
    dt_rec = result.experiment.simulation.dt * result.experiment.simulation.record_every
    late = result.t >= min(transient, 0.5 * duration)
    abs_err = np.abs(result.Xd - result.X).max(axis=0, initial=0.0) if result.t.size else np.full(3, np.nan)
    return {
        "rmse": float(np.sqrt(acc["ise"] / duration)),
        "rmse_x": float(np.sqrt(acc["sum_ex2"] / n)),
        "rmse_y": float(np.sqrt(acc["sum_ey2"] / n)),
        "rmse_phi": float(np.sqrt(acc["sum_ephi2"] / n)),
        "max_error": acc["max_error"],
        "max_error_x": float(abs_err[0]),
        "max_error_y": float(abs_err[1]),
        "max_error_phi": float(abs_err[2]),
        "max_error_tracking": float(rho[late].max(initial=0.0)),
        "rmse_tracking": float(np.sqrt(np.mean(rho[late] ** 2))) if late.any() else float("nan"),
        "iae": acc["iae"],
        "ise": acc["ise"],
        "itae": acc["itae"],
        "settling_time": settling_time(result.t, rho, settle_threshold),
        "effort": acc["effort"],
        "chattering": acc["total_variation"],
        "hf_share": hf_share(result.u, dt_rec, hf_cutoff),
        "tension_min": acc["tension_min"],
        "tension_max": acc["tension_max"],
        "slack_share": cnt["slack_samples"] / n,
        "infeasible_steps": float(cnt["infeasible_steps"]),
        "saturated_steps": float(cnt["saturated_steps"]),
    }
