"""Figures of the cables report (``cdprlab reproduce cables``): tension spectra against the cable-platform
natural frequencies, and the Monte Carlo over the steel's Young's modulus.

The tracking errors reuse :func:`cdprlab.report.spatial_figures.plot_controller_comparison` and the
tension time series :func:`cdprlab.report.spatial_figures.plot_tensions_bounded`; this module adds
what those do not draw. Every function takes computed data and returns a Figure.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402


def tension_spectrum(t: np.ndarray, tension: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum of the tensions about their linear trend, largest over the cables.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Uniform sample times, s.
    tension : ndarray, shape (N, m)
        Cable tensions, N.

    Returns
    -------
    f : ndarray, shape (N // 2 + 1,)
        Frequencies, Hz.
    amplitude : ndarray, shape (N // 2 + 1,)
        max over the cables of the amplitude of a sinusoid at f (N): 2 |FFT| / sum(window) with a Hann
        window, so a sine of amplitude A shows as A at its frequency.
    """
    t = np.asarray(t, float)
    x = np.asarray(tension, float)
    n = t.size
    if n < 4:
        return np.zeros(1), np.zeros(1)
    dt = float(t[1] - t[0])
    k = np.arange(n, dtype=float)
    trend = np.polynomial.polynomial.polyfit(k, x, 1)  # (2, m): remove the slow move of the path
    x = x - (trend[0][None, :] + k[:, None] * trend[1][None, :])
    window = np.hanning(n)
    spec = np.abs(np.fft.rfft(x * window[:, None], axis=0)) * 2.0 / window.sum()
    return np.fft.rfftfreq(n, dt), spec.max(axis=1)


def plot_spectra(runs: Mapping[str, Any], omega: Sequence[float] | None, title: str, ax: Axes | None = None) -> Axes:
    """Tension amplitude spectra of ``runs`` (label -> Result) on a log scale, with the natural frequencies
    ``omega`` (rad/s, drawn at omega / 2 pi Hz) as vertical lines."""
    ax = ax if ax is not None else plt.subplots(figsize=(6.0, 3.6), layout="constrained")[1]
    styles = ("-", "--", "-.", ":")
    top = 0.0
    for k, (label, result) in enumerate(runs.items()):
        f, a = tension_spectrum(result.t, result.tension)
        ax.semilogy(f[1:], np.maximum(a[1:], 1e-9), ls=styles[k % 4], lw=0.8, label=label)
        top = max(top, float(f[-1]))
    if omega is not None and len(omega):
        hz = np.asarray(omega, float) / (2.0 * np.pi)
        hz = hz[hz > 1e-6 * hz.max()]  # not the zero modes (no cable strained)
        for j, h in enumerate(hz):
            ax.axvline(h, color="0.4", lw=0.6, ls=":", label="cable-platform modes" if j == 0 else None)
        top = min(top, max(4.0 * float(hz.max()), 1.0))
    ax.set_xlim(0.0, top if top > 0 else 1.0)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("tension amplitude (N)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def plot_tension_figure(runs: Mapping[str, Any], omega: Sequence[float] | None, title: str) -> Figure:
    """Tensions with their bounds, one panel per run (label -> Result), and their spectra in the last panel."""
    from cdprlab.report.spatial_figures import plot_tensions_bounded

    n = len(runs)
    fig = plt.figure(figsize=(4.2 * (n + 1), 3.8), layout="constrained")
    axes = fig.subplots(1, n + 1)
    for ax, (label, result) in zip(axes[:n], runs.items(), strict=True):
        plot_tensions_bounded(result, ax)
        ax.set_title(label, fontsize=10)
    plot_spectra(runs, omega, "spectrum (max over the cables)", axes[n])
    fig.suptitle(title, fontsize=11)
    return fig


def plot_montecarlo(rows: Sequence[Mapping[str, Any]], controllers: Sequence[str], title: str) -> Figure:
    """RMS position error and chattering index against E (GPa), one colour per controller, a thin grey line
    joining the two controllers' runs of the same sample (paired). ``rows`` hold ``E`` (Pa), ``sample``,
    ``controller``, ``status``, ``rmse`` (m) and ``chattering`` (N m)."""
    fig = plt.figure(figsize=(12.0, 4.0), layout="constrained")
    axes = fig.subplots(1, 2)
    done = [r for r in rows if r["status"] == "completed"]
    for ax, metric, scale, ylabel in (
        (axes[0], "rmse", 1e3, "RMS position error (mm)"),
        (axes[1], "chattering", 1.0, "chattering: total variation of u (N m)"),
    ):
        by_sample: dict[Any, list[tuple[float, float]]] = {}
        for r in done:
            by_sample.setdefault(r["sample"], []).append((float(r["E"]) / 1e9, float(r[metric]) * scale))
        for pts in by_sample.values():
            if len(pts) > 1:
                xs, ys = zip(*pts, strict=True)
                ax.plot(xs, ys, color="0.75", lw=0.6, zorder=1)
        for k, name in enumerate(controllers):
            pts = [(float(r["E"]) / 1e9, float(r[metric]) * scale) for r in done if r["controller"] == name]
            if pts:
                xs, ys = zip(*pts, strict=True)
                ax.scatter(xs, ys, s=16, marker="os"[k % 2], label=name, zorder=2)
        ax.set_xlabel("Young's modulus E (GPa)")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    failed = len(rows) - len(done)
    fig.suptitle(title + (f" ({failed} runs not completed, not drawn)" if failed else ""), fontsize=11)
    return fig


def cable_sags(result: Any, samples: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """The sag of each catenary cable along a run, normal to its chord, from the recorded pose and tensions.

    The plant records the anchor-end tension T_b of each cable; seen from its anchor, the cable is the
    catenary whose end tension there is T_b and which reaches the platform point, so
    :func:`cdprlab.cables.catenary_unstrained_length` (anchor and platform point swapped) gives its L0 and
    end force and :func:`cdprlab.cables.catenary_sag` its sag. The recorded tension includes the chord
    dashpot's share c (L' - L0'), so the sag is that of the static cable at that tension.

    Parameters
    ----------
    result : cdprlab.simulation.Result
        A run whose true plant has ``[cables] model = "catenary"``.
    samples : int
        How many evenly spaced samples of the run to evaluate.

    Returns
    -------
    t : ndarray, shape (k,)
        Sample times, s.
    sag : ndarray, shape (k, m)
        Largest distance between each cable and its chord, m.
    """
    from cdprlab.cables import catenary_sag, catenary_unstrained_length

    exp = result.experiment
    cab = exp.cables
    robot = exp.robot
    g = np.asarray(robot.gravity, float)
    up = -g / np.linalg.norm(g)
    w = cab.mass_per_length * float(np.linalg.norm(g))
    idx = np.unique(np.linspace(0, len(result.t) - 1, min(samples, len(result.t))).round().astype(int))
    anchors = np.asarray(robot.anchors, float)
    sag = np.empty((idx.size, anchors.shape[0]))
    for row, i in enumerate(idx):
        d = robot.platform_points(result.X[i]) - anchors  # from each anchor to its platform point
        z = d @ up
        x = np.linalg.norm(d - z[:, None] * up[None, :], axis=1)
        L0, H, V = catenary_unstrained_length(x, z, result.tension[i], cab.EA, w)
        sag[row] = catenary_sag(H, V, L0, cab.EA, w, normal=True)
    return result.t[idx], sag


def plot_sags(runs: Mapping[str, Any], title: str, computed: Mapping[str, Any] | None = None) -> Figure:
    """The largest and the mean cable sag (mm) along each run (label -> Result with catenary cables);
    ``computed`` (the same order) holds each run's :func:`cable_sags` if already computed."""
    fig = plt.figure(figsize=(7.0, 3.6), layout="constrained")
    ax = fig.subplots()
    styles = ("-", "--", "-.", ":")
    done = list(computed.values()) if computed is not None else [None] * len(runs)
    for k, ((label, result), pre) in enumerate(zip(runs.items(), done, strict=True)):
        t, sag = pre if pre is not None else cable_sags(result)
        line = ax.plot(t, sag.max(axis=1) * 1e3, ls=styles[k % 4], lw=1.0, label=f"{label}: largest")[0]
        ax.plot(t, sag.mean(axis=1) * 1e3, ls=styles[k % 4], lw=0.7, color=line.get_color(), alpha=0.6,
                label=f"{label}: mean of the cables")  # fmt: skip
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("sag normal to the chord (mm)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig
