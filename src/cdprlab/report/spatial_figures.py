"""Figures and animation frames of spatial (6-DOF) runs (matplotlib, Agg backend).

As :mod:`cdprlab.report.figures`, every function consumes a :class:`~cdprlab.simulation.Result` whose pose
``X`` is (N, 7) = (x, y, z, qw, qx, qy, qz) and never re-runs physics. The pose error is the loop's:
e = [p_d - p ; log(q_d (x) q*)] (the rotation vector of R_d R^T, base frame; docs/conventions.md).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from cdprlab.report.figures import DENSE, _dense_with_mean, _zoom_steady, frame_indices, plot_torques  # noqa: E402

AXIS_COLORS = ("tab:blue", "tab:orange", "tab:green")
CONJ = np.array([1.0, -1.0, -1.0, -1.0])


def pose_errors(result) -> np.ndarray:
    """The 6-channel pose error of every recorded sample, shape (N, 6).

    Columns: p_d - p (m, base frame) and the rotation vector log(q_d (x) q*) of R_d R^T (rad, base
    frame), as the loop's ``pose_error`` step computes it (:func:`cdprlab.models.spatial.quaternion_log`).
    """
    from cdprlab.models.spatial import quaternion_log, quaternion_multiply

    X, Xd = np.asarray(result.X, float), np.asarray(result.Xd, float)
    out = np.empty((X.shape[0], 6))
    out[:, :3] = Xd[:, :3] - X[:, :3]
    for k in range(X.shape[0]):
        out[k, 3:] = quaternion_log(quaternion_multiply(Xd[k, 3:7], X[k, 3:7] * CONJ))
    return out


def tension_bounds(robot) -> tuple[np.ndarray, np.ndarray]:
    """(t_min, t_max) per cable (N), shape (m,) each, for planar and spatial robots."""
    m = robot.cables
    lo = np.broadcast_to(np.asarray(robot.tension_min, float), (m,))
    hi = np.broadcast_to(np.asarray(robot.tension_max, float), (m,))
    return lo.copy(), hi.copy()


def _equal_3d(ax, points: np.ndarray, pad: float = 0.05) -> None:
    lo, hi = points.min(axis=0), points.max(axis=0)
    span = np.maximum(hi - lo, 1e-6)
    lo, hi = lo - pad * span, hi + pad * span
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo))


def plot_path_3d(result, ax: Axes | None = None) -> Axes:
    """(a) Desired and actual path of the platform origin in 3-D (m)."""
    if ax is None:
        ax = plt.figure(figsize=(5.0, 4.5), layout="constrained").add_subplot(projection="3d")
    Xd, X = result.Xd, result.X
    ax.plot(Xd[:, 0], Xd[:, 1], Xd[:, 2], "k--", lw=1.2, label="desired $p_d$")
    ax.plot(X[:, 0], X[:, 1], X[:, 2], color="tab:red", lw=1.0, label="actual $p$")
    ax.plot([X[0, 0]], [X[0, 1]], [X[0, 2]], "o", color="tab:red", ms=4, label="start")
    _equal_3d(ax, np.vstack([Xd[:, :3], X[:, :3]]))
    ax.set_xlabel("x (m)", fontsize=8)
    ax.set_ylabel("y (m)", fontsize=8)
    ax.set_zlabel("z (m)", fontsize=8, labelpad=8)  # type: ignore[union-attr]
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=7, loc="upper left")
    err = float(np.max(np.linalg.norm(Xd[:, :3] - X[:, :3], axis=1), initial=0.0))
    ax.set_title(f"(a) path of the platform origin\n(largest |p_d - p| = {err * 1e3:.3g} mm)", fontsize=10)
    return ax


def plot_position_errors(result, ax: Axes | None = None, errors: np.ndarray | None = None) -> Axes:
    """(b) Position errors p_d - p per axis (mm) against time."""
    ax = ax if ax is not None else plt.subplots(figsize=(5.0, 4.0), layout="constrained")[1]
    e = pose_errors(result) if errors is None else errors
    for j, name in enumerate("xyz"):
        ax.plot(result.t, e[:, j] * 1e3, color=AXIS_COLORS[j], label=f"$e_{name}$", **DENSE)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("position error (mm)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title("(b) position errors per axis", fontsize=10)
    _zoom_steady(ax, result.t, e[:, :3] * 1e3)
    return ax


def plot_rotation_errors(result, ax: Axes | None = None, errors: np.ndarray | None = None) -> Axes:
    """(c) Rotation error: the rotation vector of R_d R^T per base axis (mrad) against time."""
    ax = ax if ax is not None else plt.subplots(figsize=(5.0, 4.0), layout="constrained")[1]
    e = pose_errors(result) if errors is None else errors
    for j, name in enumerate("xyz"):
        ax.plot(result.t, e[:, 3 + j] * 1e3, color=AXIS_COLORS[j], label=f"$r_{name}$", **DENSE)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("rotation error (mrad)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title("(c) rotation error: log(R_d R^T) per axis", fontsize=10)
    _zoom_steady(ax, result.t, e[:, 3:] * 1e3)
    return ax


def plot_tensions_bounded(result, ax: Axes | None = None) -> Axes:
    """(d) Cable tensions (eq. 13 of the true plant) with t_min and t_max; an axis far above the tensions is
    cut at 1.3 x the largest tension and the bound it hides is named in the legend."""
    ax = ax if ax is not None else plt.subplots(figsize=(5.0, 4.0), layout="constrained")[1]
    lo, hi = tension_bounds(result.experiment.robot)
    _dense_with_mean(ax, result.t, result.tension, "τ{}")
    top = float(np.max(result.tension, initial=0.0))
    ax.axhline(float(lo.max()), color="k", ls="--", lw=1.0, label=f"$t_{{min}}$ = {lo.max():g} N")
    shown = float(hi.min()) <= 1.3 * top
    if shown:
        ax.axhline(float(hi.min()), color="k", ls=":", lw=1.0, label=f"$t_{{max}}$ = {hi.min():g} N")
    else:
        ax.plot([], [], " ", label=f"$t_{{max}}$ = {hi.min():g} N (above the axis)")
    bottom = min(float(np.min(result.tension, initial=0.0)), float(lo.min()))
    ax.set_ylim(min(bottom, 0.0) - 0.02 * top, (float(hi.min()) * 1.05) if shown else 1.3 * top)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("cable tension τ (N)")
    ax.grid(True, alpha=0.3)
    # below the axes: with 8 cables a legend inside covers the tensions and the top tick labels
    ax.legend(fontsize=6, ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.16))
    ax.set_title("(d) cable tensions", fontsize=10)
    return ax


def plot_tension_margin(result, ax: Axes | None = None) -> Axes:
    """(f) The lowest distance of any cable to its lower bound against time, min_i(τ_i - t_min,i) (N; below 0
    a cable is slack); the closest approach to t_max and the run's counters in the title."""
    ax = ax if ax is not None else plt.subplots(figsize=(5.0, 4.0), layout="constrained")[1]
    lo, hi = tension_bounds(result.experiment.robot)
    below = np.min(result.tension - lo, axis=1)
    above = float(np.min(hi - result.tension, initial=np.inf))
    ax.plot(result.t, below, color="tab:purple", label="min_i (τ_i - t_min)", **DENSE)
    ax.axhline(0.0, color="k", lw=0.8, label="slack below this line")
    ax.set_ylim(min(float(below.min(initial=0.0)), 0.0) * 1.1 - 0.5, float(below.max(initial=1.0)) * 1.1 + 0.5)
    c = result.counters
    ax.set_title(
        f"(f) margin to t_min (closest to t_max: {above:.4g} N)\nslack samples {c['slack_samples']}, "
        f"infeasible allocations {c['infeasible_steps']}, saturated steps {c['saturated_steps']}",
        fontsize=9,
    )
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("lowest τ_i - t_min (N)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    return ax


def plot_spatial_figure(result, fig: Figure | None = None, title: str = "") -> Figure:
    """Six panels: 3-D path, position and rotation errors, tensions with bounds, drum torques, bound margins."""
    if fig is None:
        fig = plt.figure(figsize=(15.0, 8.8), layout="constrained")
    e = pose_errors(result)
    plot_path_3d(result, fig.add_subplot(2, 3, 1, projection="3d"))
    plot_position_errors(result, fig.add_subplot(2, 3, 2), e)
    plot_rotation_errors(result, fig.add_subplot(2, 3, 3), e)
    plot_tensions_bounded(result, fig.add_subplot(2, 3, 4))
    ax = plot_torques(result, fig.add_subplot(2, 3, 5))
    ax.set_title("(e) drum torques (u < 0 winds in)", fontsize=10)
    ax.legend(fontsize=6, ncol=4, loc="center")
    plot_tension_margin(result, fig.add_subplot(2, 3, 6))
    fig.suptitle(title, fontsize=12)
    return fig


def plot_controller_comparison(cases: Mapping[str, Mapping[str, Any]], fig: Figure | None = None) -> Figure:
    """|p_d - p| (mm) and the rotation angle |log(R_d R^T)| (mrad) against time; one row per case, one line
    per controller. ``cases``: case label -> {controller label: Result}."""
    rows = len(cases)
    if fig is None:
        fig = plt.figure(figsize=(12.0, 3.0 * rows + 0.6), layout="constrained")
    axes = np.atleast_2d(fig.subplots(rows, 2, squeeze=False))
    styles = ("-", "--", "-.", ":")
    for r, (case, runs) in enumerate(cases.items()):
        for k, (label, result) in enumerate(runs.items()):
            e = pose_errors(result)
            axes[r, 0].plot(result.t, np.linalg.norm(e[:, :3], axis=1) * 1e3, ls=styles[k % 4], lw=0.9, label=label)
            axes[r, 1].plot(result.t, np.linalg.norm(e[:, 3:], axis=1) * 1e3, ls=styles[k % 4], lw=0.9, label=label)
        axes[r, 0].set_ylabel("|p_d - p| (mm)")
        axes[r, 1].set_ylabel("|log(R_d R^T)| (mrad)")
        for ax in axes[r]:
            ax.set_title(case, fontsize=10)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("time t (s)")
    fig.suptitle("position and rotation error of each controller", fontsize=11)
    return fig


def plot_sensing_comparison(runs: Mapping[str, Any], fig: Figure | None = None) -> Figure:
    """|p_d - p| (mm) and the applied drum torques' 50 ms moving mean and range for runs on the true
    state and on encoders; ``runs``: label -> Result."""
    from cdprlab.report.figures import moving_mean

    if fig is None:
        fig = plt.figure(figsize=(12.0, 3.6), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    styles = ("-", "--", "-.", ":")
    for k, (label, result) in enumerate(runs.items()):
        rho = np.linalg.norm(result.Xd[:, :3] - result.X[:, :3], axis=1)
        ax1.plot(result.t, rho * 1e3, ls=styles[k % 4], lw=0.9, label=label)
        du = np.abs(np.diff(result.u, axis=0)).sum(axis=1)  # the chattering metric's summand, per sample
        ax2.semilogy(result.t[1:], np.maximum(moving_mean(result.t[1:], du[:, None])[:, 0], 1e-6),
                     ls=styles[k % 4], lw=0.9, label=label)  # fmt: skip
    ax1.set_ylabel("|p_d - p| (mm)")
    ax1.set_title("position error", fontsize=10)
    ax2.set_ylabel("Σ_i |u_i(k+1) - u_i(k)| (N m), 50 ms mean")
    ax2.set_title("torque change per sample (the chattering index's summand)", fontsize=10)
    for ax in (ax1, ax2):
        ax.set_xlabel("time t (s)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    return fig


# ----------------------------------------------------------------- animation frames


def frame_box(anchors: np.ndarray, ground: float | None = None) -> list[np.ndarray]:
    """The 12 edges (2, 3) of the anchors' axis-aligned bounding box, down to z = ``ground`` if lower:
    the drawn frame of the robot (a stand-in: the anchors are the only frame data of a robot file)."""
    lo, hi = anchors.min(axis=0), anchors.max(axis=0)
    if ground is not None:
        lo = lo.copy()
        lo[2] = min(lo[2], ground)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    edges = []
    for i in range(8):
        for j in range(i + 1, 8):
            if np.count_nonzero(corners[i] != corners[j]) == 1:
                edges.append(corners[[i, j]])
    return edges


def platform_faces(attachments: np.ndarray) -> np.ndarray:
    """Triangles (k, 3) of the convex hull of the platform points (platform frame); empty when they are coplanar."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        return np.asarray(ConvexHull(attachments).simplices, dtype=int)
    except (QhullError, ValueError):
        return np.zeros((0, 3), dtype=int)


def render_frames_3d(
    result,
    fps: float = 10.0,
    duration: float | None = None,
    speed: float = 1.0,
    dpi: int = 80,
    title: str = "",
) -> Iterator[np.ndarray]:
    """Frames (height, width, 3) uint8 of a spatial run: frame, anchors, cables coloured by tension,
    platform (hull of its points), desired path (dashed) and traced path; for ``animate``'s writers."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    robot = result.experiment.robot
    anchors = np.asarray(robot.anchors, float)
    attach = np.asarray(robot.attachments, float)
    faces = platform_faces(attach)
    idx = frame_indices(result.t, fps, duration, speed)
    step = float(result.t[1] - result.t[0]) if result.t.size > 1 else 1.0
    thin = max(int(round(0.01 / max(step, 1e-9))), 1)
    lo, hi = tension_bounds(robot)
    cmax = max(float(np.max(result.tension, initial=0.0)), float(lo.max()) + 1.0)
    norm = matplotlib.colors.Normalize(float(lo.min()), cmax)
    cmap = matplotlib.colormaps["plasma"]

    fig = plt.figure(figsize=(6.4, 5.6), dpi=dpi)
    ax: Any = fig.add_subplot(projection="3d")
    fig.subplots_adjust(left=0.0, right=0.86, bottom=0.04, top=0.93)
    floor = robot.frame_floor if np.isfinite(robot.frame_floor) else 0.0
    ground = min(floor, float(anchors[:, 2].min()), float(result.X[:, 2].min()))
    box = frame_box(anchors, ground)
    ax.add_collection3d(Line3DCollection(box, colors="0.55", linewidths=0.8, label="frame (anchors' bounding box)"))
    ax.scatter(anchors[:, 0], anchors[:, 1], anchors[:, 2], marker="s", color="0.2", s=14, label="anchors")
    ax.plot(result.Xd[::thin, 0], result.Xd[::thin, 1], result.Xd[::thin, 2], "k--", lw=0.8, label="desired path")
    (trace,) = ax.plot([], [], [], color="tab:red", lw=1.2, label="traced path")
    _equal_3d(ax, np.vstack([anchors, *box]), pad=0.0)
    ax.set_axis_off()  # the frame box gives the scale; the axis panes would hide the cables
    ax.view_init(elev=20.0, azim=-58.0)
    span = np.ptp(np.vstack(box), axis=0)
    sm = matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=ax, label="cable tension (N)", shrink=0.6, pad=0.0)
    ax.legend(loc="upper left", fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.text(0.02, 0.06, f"frame {span[0]:.2f} x {span[1]:.2f} x {span[2]:.2f} m", fontsize=7, color="0.3")
    start = robot.platform_points(result.X[idx[0]])
    cables = Line3DCollection([np.array([start[j], anchors[j]]) for j in range(anchors.shape[0])], linewidths=1.8)
    ax.add_collection3d(cables, autolim=False)
    body = Poly3DCollection([start[f] for f in faces] or [start[:3]], facecolor="0.7", edgecolor="k", linewidths=0.4)
    ax.add_collection3d(body, autolim=False)
    clock = fig.text(0.02, 0.02, "", fontsize=8)
    try:
        for i in idx:
            pts = robot.platform_points(result.X[i])
            cables.set_segments([np.array([pts[j], anchors[j]]) for j in range(anchors.shape[0])])
            cables.set_color(cmap(norm(result.tension[i])))
            body.set_verts([pts[f] for f in faces])
            path = result.X[: i + 1 : thin, :3]
            trace.set_data_3d(path[:, 0], path[:, 1], path[:, 2])
            clock.set_text(
                f"t = {result.t[i]:5.2f} s   tensions {result.tension[i].min():.1f} - {result.tension[i].max():.1f} N"
            )
            fig.canvas.draw()
            yield np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy()  # type: ignore[attr-defined]
    finally:
        plt.close(fig)
