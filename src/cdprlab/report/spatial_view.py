"""Interactive 3-D view of a spatial run for the HTML report (plotly; plotly.js inlined, no network).

The view shows the frame (the anchors' bounding box), the anchors, the desired and the actual path,
and, per frame of a time slider (with play / pause), the cables coloured by their tension and the
platform (the convex hull of its points) at the recorded pose. It reads a
:class:`~cdprlab.simulation.Result` and never re-runs physics.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cdprlab.report.figures import frame_indices
from cdprlab.report.spatial_figures import frame_box, platform_faces, tension_bounds


def _lines(segments) -> tuple[list[float | None], list[float | None], list[float | None]]:
    xs: list[float | None] = []
    ys: list[float | None] = []
    zs: list[float | None] = []
    for seg in segments:
        xs += [float(seg[0][0]), float(seg[1][0]), None]
        ys += [float(seg[0][1]), float(seg[1][1]), None]
        zs += [float(seg[0][2]), float(seg[1][2]), None]
    return xs, ys, zs


def _moving(result, i: int, anchors: np.ndarray, faces: np.ndarray, cmin: float, cmax: float) -> list[Any]:
    """The traces that move: cables (coloured by tension) and the platform, at sample i."""
    import plotly.graph_objects as go

    robot = result.experiment.robot
    pts = robot.platform_points(result.X[i])
    tens = result.tension[i]
    xs, ys, zs = _lines([(pts[j], anchors[j]) for j in range(anchors.shape[0])])
    color = [float(v) for v in np.repeat(tens, 3)]  # one value per vertex (and per gap)
    text = [f"cable {j + 1}: {tens[j]:.1f} N" for j in range(anchors.shape[0]) for _ in range(3)]
    cables = go.Scatter3d(
        x=xs, y=ys, z=zs, mode="lines", name="cables", text=text, hoverinfo="text", showlegend=False,
        line={"color": color, "colorscale": "Plasma", "cmin": cmin, "cmax": cmax, "width": 5, "showscale": True,
              "colorbar": {"title": {"text": "tension (N)"}, "len": 0.6}},
    )  # fmt: skip
    if faces.size:
        body: Any = go.Mesh3d(
            x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], i=faces[:, 0], j=faces[:, 1], k=faces[:, 2],
            color="lightgray", opacity=0.9, flatshading=True, name="platform", showlegend=True, hoverinfo="name",
        )  # fmt: skip
    else:
        body = go.Scatter3d(x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], mode="markers", name="platform")
    return [cables, body]


def view_figure(result, title: str = "", fps: float = 10.0, duration: float | None = None):
    """The plotly figure: static frame, anchors, paths; one animation frame per 1/fps s of the run.

    Parameters
    ----------
    result : Result
        A spatial run (X of shape (N, 7)).
    title : str
        Figure title.
    fps : float
        Frames per simulated second on the slider.
    duration : float, optional
        Simulated seconds on the slider (default the whole run).
    """
    import plotly.graph_objects as go

    robot = result.experiment.robot
    anchors = np.asarray(robot.anchors, float)
    faces = platform_faces(np.asarray(robot.attachments, float))
    lo, _hi = tension_bounds(robot)
    cmin = float(lo.min())
    cmax = max(float(np.max(result.tension, initial=0.0)), cmin + 1.0)
    floor = robot.frame_floor if np.isfinite(robot.frame_floor) else 0.0
    ground = min(floor, float(anchors[:, 2].min()), float(result.X[:, 2].min()))
    step = float(result.t[1] - result.t[0]) if result.t.size > 1 else 1.0
    thin = max(int(round(0.02 / max(step, 1e-9))), 1)  # 50 points per second for the paths
    bx, by, bz = _lines(frame_box(anchors, ground))
    static = [
        go.Scatter3d(x=bx, y=by, z=bz, mode="lines", line={"color": "gray", "width": 2},
                     name="frame (anchors' bounding box)", hoverinfo="skip"),
        go.Scatter3d(x=anchors[:, 0], y=anchors[:, 1], z=anchors[:, 2], mode="markers+text",
                     marker={"size": 4, "color": "black", "symbol": "square"}, name="anchors",
                     text=[f"a{j + 1}" for j in range(anchors.shape[0])], textposition="top center"),
        go.Scatter3d(x=result.Xd[::thin, 0], y=result.Xd[::thin, 1], z=result.Xd[::thin, 2], mode="lines",
                     line={"color": "black", "width": 3, "dash": "dash"}, name="desired path"),
        go.Scatter3d(x=result.X[::thin, 0], y=result.X[::thin, 1], z=result.X[::thin, 2], mode="lines",
                     line={"color": "red", "width": 3}, name="actual path"),
        # the legend cannot draw a line coloured by values (plotly warns): a plain entry stands for the cables
        go.Scatter3d(x=[None], y=[None], z=[None], mode="lines", line={"color": "darkorange", "width": 5},
                     name="cables (colour: tension)", hoverinfo="skip"),
    ]  # fmt: skip
    idx = frame_indices(result.t, fps, duration)
    moving = [len(static), len(static) + 1]
    frames = [
        go.Frame(data=_moving(result, int(i), anchors, faces, cmin, cmax), traces=moving, name=f"{result.t[i]:.2f}")
        for i in idx
    ]
    fig = go.Figure(data=static + _moving(result, int(idx[0]), anchors, faces, cmin, cmax), frames=frames)
    play = {"frame": {"duration": int(round(1000 / fps)), "redraw": True}, "fromcurrent": True, "mode": "immediate"}
    still = {"frame": {"duration": 0, "redraw": True}, "mode": "immediate", "transition": {"duration": 0}}
    fig.update_layout(
        title={"text": title},
        scene={"xaxis_title": "x (m)", "yaxis_title": "y (m)", "zaxis_title": "z (m)", "aspectmode": "data",
               "camera": {"eye": {"x": 1.3, "y": -1.6, "z": 0.9}}},
        margin={"l": 0, "r": 0, "t": 50, "b": 0},
        height=720,
        legend={"x": 0.0, "y": 1.0, "bgcolor": "rgba(255,255,255,0.7)"},
        updatemenus=[{"type": "buttons", "showactive": False, "x": 0.0, "y": 0.0, "xanchor": "left",
                      "yanchor": "top", "direction": "left",
                      "buttons": [{"label": "play", "method": "animate", "args": [None, play]},
                                  {"label": "pause", "method": "animate", "args": [[None], still]}]}],
        sliders=[{"active": 0, "x": 0.12, "len": 0.86, "y": 0.0, "yanchor": "top",
                  "currentvalue": {"prefix": "t = ", "suffix": " s"},
                  "steps": [{"label": f.name, "method": "animate", "args": [[f.name], still]} for f in frames]}],
    )  # fmt: skip
    return fig


def view_html(
    result, div_id: str, title: str = "", fps: float = 10.0, duration: float | None = None, with_js: bool = True
) -> str:
    """An HTML fragment (a div and its script) of :func:`view_figure`; ``with_js`` inlines plotly.js
    (once per page: the other views of the page pass False)."""
    fig = view_figure(result, title, fps, duration)
    return fig.to_html(
        full_html=False,
        include_plotlyjs=bool(with_js),
        div_id=div_id,
        config={"displaylogo": False, "responsive": True},
        auto_play=False,
    )
