"""Rendering: what a person sees and what a command writes of its result. The figures
(matplotlib is imported only in this room), the text summaries, and the writer that puts a
result's JSON, CSV tables and figures into its output folder. Imports every room below it
(`usecases` and the rooms under it, `publish`); nothing imports it but the command line.
"""

from .common import DRAW_REACH, limit_note
from .histories import (
    history_figure,
    plot_joints,
    plot_motion,
    plot_simulation,
    plot_speeds,
    plot_torques,
    plot_track,
    plot_usage,
)
from .maps import plot_sweep, plot_workspace
from .report_figures import render_png, report_figures, write_pdf
from .summaries import summary, sweep_summary, workspace_summary
from .wrist3d import animate, draw_pose, draw_wrist
from .write import sweep_plots, write, write_file

__all__ = [
    "DRAW_REACH",
    "animate",
    "draw_pose",
    "draw_wrist",
    "history_figure",
    "limit_note",
    "plot_joints",
    "plot_motion",
    "plot_simulation",
    "plot_speeds",
    "plot_sweep",
    "plot_torques",
    "plot_track",
    "plot_usage",
    "plot_workspace",
    "render_png",
    "report_figures",
    "summary",
    "sweep_plots",
    "sweep_summary",
    "workspace_summary",
    "write",
    "write_file",
    "write_pdf",
]
