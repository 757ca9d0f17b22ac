"""Figures of a run and of the sweeps (matplotlib, Agg backend).

Plotting consumes results and never re-runs physics: each ``plot_*`` function takes a
:class:`~cdprlab.simulation.Result` (or a sweep's data) and an optional ``ax``/``fig``, and
returns the axes or figure it drew on.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

CABLE_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:gray")
AXIS_COLORS = {"x": "tab:blue", "y": "tab:orange", "phi": "tab:green"}
# time series at 1 kHz with chattering: rasterise the dense lines in vector files
DENSE: dict[str, Any] = {"rasterized": True, "linewidth": 0.6}


def frame_indices(t: np.ndarray, fps: float, duration: float | None = None, speed: float = 1.0) -> np.ndarray:
    """Sample indices of the frames: one frame per 1/fps s of video, ``speed`` s of simulation per s of video."""
    end = float(t[-1]) if duration is None else min(float(t[-1]), float(t[0]) + duration)
    times = np.arange(float(t[0]), end + 1e-9, speed / fps)
    return np.unique(np.clip(np.searchsorted(t, times - 1e-12), 0, t.size - 1))


def _axes(ax: Axes | None, figsize=(5.0, 4.0)) -> Axes:
    if ax is None:
        _, ax = plt.subplots(figsize=figsize, layout="constrained")
    return ax


def alpha_of(result) -> float | None:
    return getattr(result.experiment.controller, "alpha", None)


def case_title(result, label: str = "") -> str:
    alpha = alpha_of(result)
    parts = [label] if label else []
    if alpha is not None:
        parts.append(f"α = {alpha:g}")
    dist = result.experiment.disturbance.type
    parts.append("no disturbance" if dist == "none" else f"disturbance: {dist}")
    return ", ".join(parts)


def plot_path(result, ax: Axes | None = None, inset: bool = True) -> Axes:
    """(a) Desired and actual path of the platform's reference point in the x-y plane."""
    ax = _axes(ax)
    ax.plot(result.Xd[:, 0], result.Xd[:, 1], "k--", lw=1.2, label="desired $X_d$")
    ax.plot(result.X[:, 0], result.X[:, 1], color="tab:red", lw=1.0, label="actual $X$")
    ax.plot(result.X[0, 0], result.X[0, 1], "o", color="tab:red", ms=4, label="start")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="center", fontsize=8, bbox_to_anchor=(0.5, 0.3))
    ax.set_title("(a) path in the x-y plane", fontsize=10)
    if inset and result.t.size > 2:
        # the errors are millimetres on a 0.2 m circle: zoom on the start (reaching phase)
        x0, y0 = result.Xd[0, 0], result.Xd[0, 1]
        span = max(2.0 * float(np.max(np.abs(result.X[0, :2] - result.Xd[0, :2]))), 5e-3)
        sub = ax.inset_axes((0.33, 0.5, 0.34, 0.34))
        sub.plot(result.Xd[:, 0], result.Xd[:, 1], "k--", lw=1.0)
        sub.plot(result.X[:, 0], result.X[:, 1], color="tab:red", lw=0.8)
        sub.plot(result.X[0, 0], result.X[0, 1], "o", color="tab:red", ms=3)
        sub.set_xlim(x0 - span, x0 + span)
        sub.set_ylim(y0 - span, y0 + span)
        sub.set_aspect("equal")
        sub.tick_params(labelsize=6)
        sub.set_title(f"zoom on the start, ±{span * 1e3:.0f} mm", fontsize=7)
        ax.indicate_inset_zoom(sub, edgecolor="0.3")
    return ax


def plot_errors(result, ax: Axes | None = None) -> Axes:
    """(b) Tracking errors e = X_d - X of x, y (mm) and phi (mrad) against time."""
    ax = _axes(ax)
    e = result.error
    ax.plot(result.t, e[:, 0] * 1e3, color=AXIS_COLORS["x"], label="$e_x$ (mm)", **DENSE)
    ax.plot(result.t, e[:, 1] * 1e3, color=AXIS_COLORS["y"], label="$e_y$ (mm)", **DENSE)
    ax.plot(result.t, e[:, 2] * 1e3, color=AXIS_COLORS["phi"], label=r"$e_\varphi$ (mrad)", **DENSE)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("tracking error (mm, mrad)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title("(b) tracking errors", fontsize=10)
    _zoom_steady(ax, result.t, e * 1e3)
    return ax


def _zoom_steady(ax: Axes, t: np.ndarray, y: np.ndarray, after: float = 1.0) -> None:
    """Scale the y axis to the signal after the first ``after`` seconds, keeping the start visible as clipped."""
    if t.size < 3 or t[-1] <= after:
        return
    late = np.abs(y[t >= after])
    hi = float(np.max(late)) if late.size else 0.0
    full = float(np.max(np.abs(y)))
    if hi > 0 and full > 4 * hi:
        ax.set_ylim(-1.3 * hi, 1.3 * hi)
        ax.text(
            0.01,
            0.02,
            f"y axis zoomed to t ≥ {after:g} s; |error| reaches {full:.3g} (mm, mrad) at the start",
            transform=ax.transAxes,
            fontsize=7,
            color="0.3",
        )


MEAN_WINDOW = 0.05  # s: the moving mean drawn over the raw (chattering) samples
BAND_BIN = 0.01  # s: the band shows the range of the raw samples in bins of this length


def moving_mean(t: np.ndarray, y: np.ndarray, window: float = MEAN_WINDOW) -> np.ndarray:
    """Centred moving mean of each column of y over ``window`` seconds (shorter at the ends)."""
    if t.size < 2:
        return y.copy()
    n = max(int(round(window / float(t[1] - t[0]))), 1)
    csum = np.vstack([np.zeros((1, y.shape[1])), np.cumsum(y, axis=0)])
    half = n // 2
    lo = np.clip(np.arange(t.size) - half, 0, t.size)
    hi = np.clip(np.arange(t.size) - half + n, 0, t.size)
    return (csum[hi] - csum[lo]) / (hi - lo)[:, None]


def envelope(t: np.ndarray, y: np.ndarray, width: float = BAND_BIN) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t_bins, min, max) of each column of y over consecutive bins of ``width`` seconds."""
    if t.size < 2:
        return t, y, y
    n = max(int(round(width / float(t[1] - t[0]))), 1)
    edges = np.arange(0, t.size, n)
    lo = np.minimum.reduceat(y, edges, axis=0)
    hi = np.maximum.reduceat(y, edges, axis=0)
    tb = np.append(t[edges], t[-1])
    # a step per bin: repeat each bin's range over [start, end]
    tt = np.repeat(tb, 2)[1:-1]
    return tt, np.repeat(lo, 2, axis=0), np.repeat(hi, 2, axis=0)


def _dense_with_mean(ax: Axes, t: np.ndarray, y: np.ndarray, name: str) -> None:
    """The range of the raw samples (a faint band: they chatter at the control rate) and their moving mean."""
    mean = moving_mean(t, y)
    tt, lo, hi = envelope(t, y)
    for i in range(y.shape[1]):
        color = CABLE_COLORS[i % 8]
        ax.fill_between(tt, lo[:, i], hi[:, i], color=color, alpha=0.22, linewidth=0, rasterized=True)
        ax.plot(t, mean[:, i], color=color, linewidth=1.3, label=name.format(i + 1))
    ax.fill_between([], [], [], color="0.5", alpha=0.3, label=f"band: range in {BAND_BIN * 1e3:.0f} ms bins")
    ax.plot([], [], color="0.3", lw=1.3, label=f"line: {MEAN_WINDOW * 1e3:.0f} ms mean")


def plot_tensions(result, ax: Axes | None = None) -> Axes:
    """(c) Cable tensions (eq. 13 of the true plant) with the bounds t_min, t_max."""
    ax = _axes(ax)
    robot = result.experiment.robot
    _dense_with_mean(ax, result.t, result.tension, "τ{}")
    ax.axhline(robot.tension_min, color="k", ls="--", lw=1.0, label=f"$t_{{min}}$ = {robot.tension_min:g} N")
    ax.axhline(robot.tension_max, color="k", ls=":", lw=1.0, label=f"$t_{{max}}$ = {robot.tension_max:g} N")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("cable tension τ (N)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=3, loc="upper center", bbox_to_anchor=(0.5, 1.0))
    lo = min(float(result.tension.min(initial=0.0)), 0.0)
    ax.set_ylim(lo - 2.0, robot.tension_max * 1.25)
    ax.set_title("(c) cable tensions", fontsize=10)
    return ax


def plot_torques(result, ax: Axes | None = None) -> Axes:
    """(d) The four actuator torques u of eq. (5), at the drum (N m; the motor sees u / N)."""
    ax = _axes(ax)
    robot = result.experiment.robot
    _dense_with_mean(ax, result.t, result.u, "$u_{}$")
    limit = robot.drum_torque_limit
    if np.isfinite(limit) and limit < 3 * float(np.max(np.abs(result.u), initial=0.0)):
        ax.axhline(-limit, color="k", ls=":", lw=1.0, label=f"±{limit:g} N m limit")
        ax.axhline(limit, color="k", ls=":", lw=1.0)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(f"drum torque u (N m) = {robot.gear_ratio:g} × motor torque")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=3, loc="lower center")
    ax.set_title("(d) actuator torques (u < 0 winds in)", fontsize=10)
    return ax


def plot_paper_figure(result, fig: Figure | None = None, title: str = "") -> Figure:
    """Four panels in the layout of the paper's Figs. 1-2: path, errors, tensions, torques."""
    if fig is None:
        fig = plt.figure(figsize=(11.0, 8.5), layout="constrained")
    axes = fig.subplots(2, 2)
    plot_path(result, axes[0, 0])
    plot_errors(result, axes[0, 1])
    plot_tensions(result, axes[1, 0])
    plot_torques(result, axes[1, 1])
    fig.suptitle(title or case_title(result), fontsize=12)
    return fig


def plot_error_comparison(results: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Position error |(e_x, e_y)| of several runs against time, log scale."""
    ax = _axes(ax, figsize=(9.0, 4.0))
    styles = ("-", "--", "-.", ":")
    for k, (label, result) in enumerate(results.items()):
        rho = np.hypot(result.error[:, 0], result.error[:, 1])
        ax.semilogy(result.t, np.maximum(rho, 1e-9) * 1e3, ls=styles[k % 4], lw=0.8, label=label, rasterized=True)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("position error |(e_x, e_y)| (mm)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("position error of the four runs", fontsize=10)
    return ax


def _ticks(values: Sequence[float]) -> list[str]:
    return [f"{v:g}" for v in values]


def plot_gain_sweep(
    sweep, fig: Figure | None = None, metrics: Sequence[str] = ("rmse", "chattering"), title: str = ""
) -> Figure:
    """Heat maps of the gain sweep: one row per metric, one column per controller, and the ratio."""
    n_ctrl = len(sweep.alphas)
    cols = n_ctrl + (1 if n_ctrl == 2 else 0)
    if fig is None:
        fig = plt.figure(figsize=(4.2 * cols, 3.6 * len(metrics)), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(metrics), cols, squeeze=False))
    scale = {"rmse": (1e3, "RMSE (mm)"), "chattering": (1e-3, "chattering index (10³ N m)")}
    for r, metric in enumerate(metrics):
        factor, name = scale.get(metric, (1.0, metric))
        data = sweep.metric(metric) * factor
        finite = data[np.isfinite(data)]
        vmin = float(finite.min()) if finite.size else 0.0
        vmax = float(finite.max()) if finite.size else 1.0
        use_log = metric == "rmse" and vmin > 0 and vmax / vmin > 20
        norm = matplotlib.colors.LogNorm(vmin, vmax) if use_log else matplotlib.colors.Normalize(vmin, vmax)
        for c in range(n_ctrl):
            ax = axes[r, c]
            im = ax.imshow(data[c], origin="lower", cmap="viridis", norm=norm, aspect="auto")
            _annotate(ax, data[c], sweep.flags[c])
            _gain_axes(ax, sweep)
            ax.set_title(f"{name}, α = {sweep.alphas[c]:g}", fontsize=10)
        fig.colorbar(im, ax=list(axes[r, :n_ctrl]), label=name, shrink=0.9)
        if cols > n_ctrl:
            ax = axes[r, -1]
            ratio = data[1] / data[0]
            spread = float(np.nanmax(np.abs(ratio - 1.0))) if np.isfinite(ratio).any() else 0.0
            spread = max(spread, 0.01)
            im2 = ax.imshow(
                ratio,
                origin="lower",
                cmap="RdBu_r",
                norm=matplotlib.colors.Normalize(1.0 - spread, 1.0 + spread),
                aspect="auto",
            )
            _annotate(ax, ratio, np.zeros_like(ratio, dtype=bool), fmt="{:.2f}")
            _gain_axes(ax, sweep)
            ax.set_title(
                f"ratio α = {sweep.alphas[1]:g} / α = {sweep.alphas[0]:g}\n(< 1: fractional lower)", fontsize=9
            )
            fig.colorbar(im2, ax=ax, label="ratio", shrink=0.9)
    fig.suptitle(title or "gain sweep (* = a slack cable or an infeasible allocation)", fontsize=11)
    return fig


def _annotate(ax: Axes, data: np.ndarray, flags: np.ndarray, fmt: str = "{:.3g}") -> None:
    for i in range(data.shape[0]):
        for j in range(data.shape[1]):
            v = data[i, j]
            text = "div." if not np.isfinite(v) else fmt.format(v)
            if flags[i, j]:
                text += "*"
            ax.text(j, i, text, ha="center", va="center", fontsize=7, color="w", path_effects=_outline())


def _outline() -> list:
    from matplotlib import patheffects

    return [patheffects.withStroke(linewidth=1.5, foreground="k")]


def _gain_axes(ax: Axes, sweep) -> None:
    ax.set_xticks(range(len(sweep.k_factors)), _ticks(sweep.k_factors))
    ax.set_yticks(range(len(sweep.lambda_factors)), _ticks(sweep.lambda_factors))
    ax.set_xlabel(f"K / K0,  K0 = {sweep.k0_label}")
    ax.set_ylabel(f"Λ / Λ0,  Λ0 = {sweep.lambda0_label}")


def plot_alpha_sweep(sweep, fig: Figure | None = None) -> Figure:
    """RMSE, chattering and lowest tension against alpha at fixed gains, one line per condition."""
    if fig is None:
        fig = plt.figure(figsize=(12.0, 3.8), layout="constrained")
    axes = fig.subplots(1, 3)
    spec = (
        ("rmse", 1e3, "RMSE (mm)"),
        ("chattering", 1.0, "chattering index (N m)"),
        ("tension_min", 1.0, "lowest cable tension (N)"),
    )
    for ax, (metric, factor, name) in zip(axes, spec, strict=True):
        for k, (cond, label) in enumerate(sweep.conditions):
            y = sweep.metric(metric, cond) * factor
            ax.plot(sweep.alphas, y, marker="o", ms=4, ls="-" if k == 0 else "--", label=label)
        ax.set_xlabel("fractional order α")
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    axes[2].axhline(sweep.tension_min, color="k", ls=":", lw=1.0)
    fig.suptitle(f"order sweep at fixed gains (Λ = {sweep.lambda_label}, K = {sweep.k_label})", fontsize=11)
    return fig


def save_figure(fig: Figure, stem: Path, formats: Sequence[str] = ("png", "pdf"), dpi: int = 130) -> list[Path]:
    """Save ``fig`` as stem.png (for reading) and stem.pdf (for papers); close it."""
    out = []
    for fmt in formats:
        path = Path(stem).with_suffix(f".{fmt}")
        fig.savefig(path, dpi=dpi if fmt == "png" else 150)
        out.append(path)
    plt.close(fig)
    return out
