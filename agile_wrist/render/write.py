"""Everything a result writes into its output folder: its CSV tables, its JSON, its figures
(`write(result, folder)`); a single-file result (an animation, an MJCF) onto its path
(`write_file(result)`)."""

from __future__ import annotations

from functools import singledispatch
from pathlib import Path

from ..errors import ConfigError
from ..publish import atomic_file, atomic_write_text, make_parent
from ..reports import report_html
from ..usecases import (
    AnimateResult,
    CodegenResult,
    CommandResult,
    ExportResult,
    IdentifyResult,
    OptimizeResult,
    ReportResult,
    SimulateResult,
    SweepRunResult,
    TorquesResult,
    TrackingResult,
    WorkspaceResult,
    json_text,
)
from .histories import (
    plot_joints,
    plot_motion,
    plot_simulation,
    plot_speeds,
    plot_torques,
    plot_track,
    plot_usage,
)
from .identification import plot_identification
from .maps import plot_sweep, plot_workspace
from .report_figures import render_png, report_figures, write_pdf
from .wrist3d import animate, draw_pose


def write(result: CommandResult, folder: Path, *, plots: bool = True, pdf: bool = False) -> None:
    """The result's JSON and tables, then (with `plots`) its figures, into `folder`."""
    folder = Path(folder)
    data = result.to_json()
    if result.json_name is not None and data is not None:
        atomic_write_text(folder / result.json_name, json_text(data))
    for name, text in result.tables().items():
        atomic_write_text(folder / name, text)
    extra(result, folder, plots=plots, pdf=pdf)


def _name(result: CommandResult) -> str:
    return Path(result.source).name


@singledispatch
def extra(result: CommandResult, folder: Path, *, plots: bool, pdf: bool) -> None:
    """What a kind of result writes beyond its JSON and tables (its figures, its pages)."""


@extra.register
def _(result: TorquesResult, folder: Path, *, plots: bool, pdf: bool) -> None:
    if plots:
        traj, title = result.trajectory, _name(result)
        plot_torques(traj, folder / "torques.png", f"Motor torques - {title}", result.torque_limits)
        plot_speeds(traj, folder / "speeds.png", f"Motor speeds - {title}", result.speed_limits)
        plot_joints(traj, folder / "joints.png", f"Joint angles - {title}")


@extra.register
def _(result: OptimizeResult, folder: Path, *, plots: bool, pdf: bool) -> None:
    traj, title = result.solution.trajectory, _name(result)
    if traj is None or not plots:
        return
    plot_torques(traj, folder / "torques.png", f"Motor torques - {title}", result.torque_limits)
    plot_speeds(traj, folder / "speeds.png", f"Motor speeds - {title}", result.speed_limits)
    plot_motion(
        traj, result.camera_path, folder / "motion.png", f"Motion - {title}", result.tilt_cone
    )
    plot_usage(traj, result.solution.usage, folder / "limits.png", f"Limits - {title}")


@extra.register
def _(result: ReportResult, folder: Path, *, plots: bool, pdf: bool) -> None:
    figures = []
    if result.data.reason is None and plots:
        figs = report_figures(result.data)
        if pdf:
            write_pdf(figs, folder / "report.pdf")
        figures = render_png(figs)
    atomic_write_text(folder / "report.html", report_html(result.data, figures, result.title))


@extra.register
def _(result: SimulateResult, folder: Path, *, plots: bool, pdf: bool) -> None:
    if plots:
        plot_simulation(result.simulation, folder, _name(result), result.max_pointing_error)


@extra.register
def _(result: TrackingResult, folder: Path, *, plots: bool, pdf: bool) -> None:
    if plots:
        plot_track(result.tracking, folder, _name(result), result.torque_limits)


@extra.register
def _(result: WorkspaceResult, folder: Path, *, plots: bool, pdf: bool) -> None:
    if plots:
        for quantity in result.map.quantities:
            path = folder / f"{quantity.value}.png"
            plot_workspace(result.map, quantity, path, _name(result), result.level(quantity))


@extra.register
def _(result: IdentifyResult, folder: Path, *, plots: bool, pdf: bool) -> None:
    atomic_write_text(folder / "identified.yaml", result.config_text)
    if plots:
        plot_identification(result.identification, folder, _name(result))


@extra.register
def _(result: CodegenResult, folder: Path, *, plots: bool, pdf: bool) -> None:
    for name, text in result.files.items():
        atomic_write_text(folder / name, text)


def sweep_plots(result: SweepRunResult, *, plots: bool = True) -> list[Path]:
    """The sweep's plots beside its journal (the sweep wrote sweep.db and sweep.csv itself)."""
    from ..sweeps import plot_file_name

    written = [result.out / "sweep.db", result.out / "sweep.csv"]
    rows = result.sweep.rows
    if not rows or not plots:
        return written
    for i, plot in enumerate(result.sweep.spec.plots):
        written.append(result.out / plot_file_name(i, plot))
        plot_sweep(rows, plot, result.sweep.fronts.get(i), written[-1])
    return written


def write_file(result: AnimateResult | ExportResult, *, progress=None, option="--out") -> Path:
    """A single-file result onto its path, through a temporary file and a rename; errors
    name `option`, the flag the path was given with."""
    out = result.out
    make_parent(out, option)
    if isinstance(result, ExportResult):
        with atomic_file(out) as tmp:
            tmp.write_text(result.text, encoding="utf-8")
    elif result.still:
        draw_pose(result.frames, result.radius, out, result.size, result.title)
    else:
        try:
            animate(
                result.frames,
                result.radius,
                out,
                result.fps,
                result.size,
                result.title,
                progress=progress,
            )
        except RuntimeError as exc:  # a format this machine cannot write (MP4 without ffmpeg)
            raise ConfigError(
                option, "a format this machine can write", str(out), message=str(exc)
            ) from None
    return out
