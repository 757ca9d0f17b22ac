"""Figures, animation and HTML report of runs; ``reproduce`` builds the paper's reproduction.

Plotting consumes a :class:`~cdprlab.simulation.Result` (computation returns data, plotting
draws it): ``plot_paper_figure(result)``, ``plot_path(result, ax)``, ``animate(result, path)``.
"""

from cdprlab.report.animation import animate
from cdprlab.report.figures import (
    plot_alpha_sweep,
    plot_errors,
    plot_gain_sweep,
    plot_paper_figure,
    plot_path,
    plot_tensions,
    plot_torques,
    save_figure,
)

__all__ = [
    "animate",
    "plot_alpha_sweep",
    "plot_errors",
    "plot_gain_sweep",
    "plot_paper_figure",
    "plot_path",
    "plot_tensions",
    "plot_torques",
    "save_figure",
]
