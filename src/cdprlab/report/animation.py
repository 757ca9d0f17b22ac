"""Animation of a run: frame, cables coloured by tension, platform, desired and traced path."""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from cdprlab.report.figures import frame_indices  # noqa: E402


def ffmpeg_available() -> bool:
    return shutil.which("ffmpeg") is not None


def platform_outline(attachments: np.ndarray, thickness: float = 0.04) -> np.ndarray:
    """Corners of the platform in its own frame: the attachments' bounding box, at least ``thickness`` thick."""
    lo = attachments.min(axis=0)
    hi = attachments.max(axis=0)
    pad = np.maximum((thickness - (hi - lo)) / 2.0, 0.0)
    lo, hi = lo - pad, hi + pad
    return np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])


def _to_world(X: np.ndarray, points: np.ndarray) -> np.ndarray:
    c, s = np.cos(X[2]), np.sin(X[2])
    return X[:2] + points @ np.array([[c, s], [-s, c]])


def render_frames(
    result,
    fps: float = 20.0,
    duration: float | None = None,
    speed: float = 1.0,
    dpi: int = 80,
    title: str = "",
) -> Iterator[np.ndarray]:
    """The animation's frames as (height, width, 3) uint8 arrays.

    The static parts (frame, desired path, axes, colour bar) are drawn once; each frame
    restores them and draws only the cables, platform, trace and clock (blitting).
    """
    robot = result.experiment.robot
    anchors = np.asarray(robot.anchors, float)
    attach = np.asarray(robot.attachments, float)
    outline = platform_outline(attach)
    idx = frame_indices(result.t, fps, duration, speed)
    # lines need no more than ~200 points per second of motion: thin the 1 kHz samples
    step = float(result.t[1] - result.t[0]) if result.t.size > 1 else 1.0
    thin = max(int(round(0.005 / max(step, 1e-9))), 1)

    fig, ax = plt.subplots(figsize=(6.0, 5.4), dpi=dpi, layout="constrained")
    pad = 0.12
    ax.set_xlim(anchors[:, 0].min() - pad, anchors[:, 0].max() + pad)
    ax.set_ylim(anchors[:, 1].min() - pad, anchors[:, 1].max() + 2.5 * pad)  # room for the clock
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.2)
    ax.add_patch(Polygon(anchors[_hull_order(anchors)], closed=True, fill=False, ec="0.4", lw=1.5))
    ax.plot(anchors[:, 0], anchors[:, 1], "s", color="0.2", ms=7, label="anchors")
    ax.plot(result.Xd[::thin, 0], result.Xd[::thin, 1], "k--", lw=0.8, label="desired path")
    (trace,) = ax.plot([], [], color="tab:red", lw=1.2, label="traced path", animated=True)
    norm = matplotlib.colors.Normalize(robot.tension_min, robot.tension_max)
    cables = LineCollection([], cmap="plasma", norm=norm, linewidths=2.0, animated=True)
    ax.add_collection(cables)
    body = Polygon(outline, closed=True, fc="0.75", ec="k", lw=1.2, zorder=5, animated=True)
    ax.add_patch(body)
    fig.colorbar(cables, ax=ax, label="cable tension (N)", shrink=0.8)
    clock = ax.text(0.02, 0.985, "", transform=ax.transAxes, va="top", fontsize=9, animated=True)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(title, fontsize=10)
    canvas = fig.canvas
    canvas.draw()
    fig.set_layout_engine("none")
    background = canvas.copy_from_bbox(fig.bbox)  # type: ignore[attr-defined]
    try:
        for i in idx:
            X = result.X[i]
            points = _to_world(X, attach)
            cables.set_segments([[points[j], anchors[j]] for j in range(anchors.shape[0])])
            cables.set_array(result.tension[i])
            body.set_xy(_to_world(X, outline))
            trace.set_data(np.append(result.X[:i:thin, 0], X[0]), np.append(result.X[:i:thin, 1], X[1]))
            tens = ", ".join(f"{v:.1f}" for v in result.tension[i])
            clock.set_text(f"t = {result.t[i]:5.2f} s   tensions: {tens} N")
            canvas.restore_region(background)  # type: ignore[attr-defined]
            for artist in (trace, cables, body, clock):
                ax.draw_artist(artist)
            yield np.asarray(canvas.buffer_rgba())[:, :, :3].copy()  # type: ignore[attr-defined]
    finally:
        plt.close(fig)


def animate(
    result,
    path: Path | str,
    fps: float = 20.0,
    duration: float | None = None,
    speed: float = 1.0,
    dpi: int = 80,
    title: str = "",
) -> Path:
    """Write an animation of ``result`` to ``path`` (.gif with Pillow, .mp4 with ffmpeg); return the path.

    ``duration`` limits the simulated seconds shown (default: the whole run); ``speed`` is
    simulated seconds per second of video. A spatial run (pose of 7 values) is drawn in 3-D
    (:func:`cdprlab.report.spatial_figures.render_frames_3d`) and written by the same writers.
    """
    path = Path(path)
    if result.X.shape[1] == 7:
        from cdprlab.report.spatial_figures import render_frames_3d

        frames = render_frames_3d(result, fps, duration, speed, dpi, title)
    else:
        frames = render_frames(result, fps, duration, speed, dpi, title)
    if path.suffix == ".mp4":
        _write_mp4(frames, path, fps)
    elif path.suffix == ".gif":
        _write_gif(frames, path, fps)
    else:
        raise ValueError(f"unsupported animation format {path.suffix!r} (use .gif or .mp4)")
    return path


def _write_gif(frames: Iterator[np.ndarray], path: Path, fps: float) -> None:
    from PIL import Image

    images = [Image.fromarray(f).quantize(colors=128, method=Image.Quantize.FASTOCTREE) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(round(1000 / fps)), loop=0)


def _write_mp4(frames: Iterator[np.ndarray], path: Path, fps: float) -> None:
    exe = shutil.which("ffmpeg")
    if exe is None:
        raise RuntimeError("ffmpeg is not installed")
    first = next(frames)
    h, w = first.shape[:2]
    cmd = [exe, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}",
           "-r", f"{fps:g}", "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264",
           "-pix_fmt", "yuv420p", str(path)]  # fmt: skip
    with subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE) as proc:
        assert proc.stdin is not None
        proc.stdin.write(first.tobytes())
        for frame in frames:
            proc.stdin.write(frame.tobytes())
        proc.stdin.close()
        err = proc.stderr.read().decode() if proc.stderr else ""
        if proc.wait() != 0:
            raise RuntimeError(f"ffmpeg failed: {err.strip()}")


def _hull_order(points: np.ndarray) -> np.ndarray:
    centre = points.mean(axis=0)
    return np.argsort(np.arctan2(points[:, 1] - centre[1], points[:, 0] - centre[0]))
