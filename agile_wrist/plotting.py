"""Figures of a trajectory (the only module that imports matplotlib)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .model import LEG_NAMES, Trajectory  # noqa: E402
from .publish import atomic_file  # noqa: E402
from .tools.workspace import MapQuantity, PointKind, WorkspaceMap  # noqa: E402

_COLOURS = {"A": "tab:blue", "B": "tab:orange", "C": "tab:green"}


def _save(fig, path: Path, dpi: int = 120) -> None:
    """Save through a temporary file and a rename (no half-written image)."""
    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=dpi)
    plt.close(fig)


# A limit far above the data would flatten the curve onto the axis: each history is scaled to
# its data, the limit drawn where it falls within DRAW_REACH x the peak, else stated in the panel.
DRAW_REACH = 1.5


def limit_note(peak: float, limit: float, unit: str) -> str:
    """What a panel says of a limit off its scale, e.g. 'limit 0.09 N m, 8 % used'."""
    return f"limit {limit:.3g} {unit}, {100 * peak / limit:.2g} % used"


def history_figure(t, ys, limits, unit: str, symbol: str, title: str, extra=None, also=None):
    """One row per motor: the history scaled to its data (left) and its usage, |value| / limit
    in % (right). `ys` (n, 3); `limits` three numbers (None or nan: no limit) or None;
    `extra(ax, i)` draws more on motor i's left panel (command lines, shading) and `also`
    (n, 3), if given, is what it draws, so that the scale holds it too."""
    fig, axes = plt.subplots(
        3, 2, sharex=True, figsize=(10, 7), constrained_layout=True, width_ratios=(3, 1.3)
    )
    for i, leg in enumerate(LEG_NAMES):
        ax, ax_use = axes[i]
        y = np.asarray(ys)[:, i]
        if extra is not None:
            extra(ax, i)
        ax.plot(t, y, color=_COLOURS[leg], lw=1.3)
        ax.axhline(0, color="0.6", lw=0.6)
        peak = float(np.max(np.abs(y))) if y.size else 0.0  # the usage is of y
        reach = peak  # the scale holds y and `also`
        if also is not None and y.size:
            reach = max(peak, float(np.max(np.abs(np.asarray(also)[:, i]))))
        limit = None if limits is None or limits[i] is None else float(limits[i])
        has_limit = limit is not None and np.isfinite(limit) and limit > 0
        top = reach
        if has_limit and limit <= DRAW_REACH * reach:
            ax.axhspan(-limit, limit, color="tab:green", alpha=0.07, lw=0)
            for sign in (1, -1):
                ax.axhline(sign * limit, color="tab:red", ls="--", lw=1)
            top = max(top, limit)
        elif has_limit:  # above the panel, where it hides no part of the curve
            ax.set_title(limit_note(peak, limit, unit), loc="right", fontsize=8, color="0.25")
        half = 1.12 * top if top > 0 else 1.0
        ax.set_ylim(-half, half)
        ax.set_ylabel(f"{symbol} {leg} [{unit}]")
        ax.grid(alpha=0.3)
        if has_limit:
            use = 100 * np.abs(y) / limit
            ax_use.plot(t, use, color=_COLOURS[leg], lw=1.1)
            ax_use.axhline(100, color="tab:red", ls="--", lw=1)
            ax_use.set_ylim(0, max(110.0, 1.05 * float(use.max()) if use.size else 0.0))
            ax_use.set_ylabel("% of limit")
        else:
            ax_use.text(0.5, 0.5, "no limit given", ha="center", va="center", color="0.4")
            ax_use.set_yticks([])
        ax_use.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("t [s]")
    axes[0, 1].set_title("usage: |value| / limit", fontsize=9)
    fig.suptitle(title)
    return fig


def plot_torques(traj: Trajectory, path: Path, title: str = "", limits=None) -> None:
    """The paper's Figs. 3-5 in one figure: m10_A, m10_B, m10_C against time, with usage."""
    fig = history_figure(traj.t, traj.tau, limits, "N m", "$m_{10}$", title or "Motor torques")
    _save(fig, path)


def plot_speeds(traj: Trajectory, path: Path, title: str = "", limits=None) -> None:
    """Motor speeds w10 of the three legs against time, with usage of the limit if given."""
    fig = history_figure(
        traj.t, traj.motor_speed, limits, "rad/s", "$\\omega_{10}$", title or "Motor speeds"
    )
    _save(fig, path)


def plot_joints(traj: Trajectory, path: Path, title: str = "") -> None:
    """Platform Euler angles and the nine joint angles (degrees) against time."""
    fig, axes = plt.subplots(4, 1, sharex=True, figsize=(7, 9), constrained_layout=True)
    for k in range(3):
        axes[0].plot(traj.t, np.degrees(traj.alpha[:, k]), label=f"$\\alpha_{k + 1}$")
    axes[0].set_ylabel("platform [deg]")
    axes[0].legend(ncol=3)
    names = ("10", "21", "32")
    for k, ax in enumerate(axes[1:]):
        for i, leg in enumerate(LEG_NAMES):
            ax.plot(traj.t, np.degrees(traj.phi[:, 3 * i + k]), color=_COLOURS[leg], label=leg)
        ax.set_ylabel(f"$\\varphi_{{{names[k]}}}$ [deg]")
        ax.legend(ncol=3)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title or "Platform orientation and joint angles")
    _save(fig, path)


def plot_usage(traj: Trajectory, usage, path: Path, title: str = "") -> None:
    """Every limit's usage (value / limit, 1 = at the limit) against time."""
    fig, ax = plt.subplots(figsize=(9.5, 3.8), constrained_layout=True)
    colours = plt.cm.tab20(np.linspace(0, 1, 20))
    for i, series in enumerate(usage):
        ax.plot(traj.t, series.usage, label=series.label, lw=1.2, color=colours[(2 * i) % 19])
    ax.axhline(1.0, color="tab:red", ls="--", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("usage of the limit")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title(title or "Limits along the motion (1 = at the limit)")
    _save(fig, path)


def plot_motion(traj: Trajectory, camera, path: Path, title: str = "") -> None:
    """Platform Euler angles against time, and the camera axis path (tilt/azimuth, polar)."""
    fig = plt.figure(figsize=(10, 4), constrained_layout=True)
    ax = fig.add_subplot(1, 2, 1)
    for k in range(3):
        ax.plot(traj.t, np.degrees(traj.alpha[:, k]), label=f"$\\alpha_{k + 1}$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("Euler angle [deg]")
    ax.grid(alpha=0.3)
    ax.legend()
    polar = fig.add_subplot(1, 2, 2, projection="polar")
    if camera is not None:
        tilt = np.degrees(np.arccos(np.clip(camera[:, 2], -1, 1)))
        azimuth = np.arctan2(camera[:, 1], camera[:, 0])
        polar.plot(azimuth, tilt, color="tab:purple")
        polar.plot(azimuth[0], tilt[0], "o", color="tab:green", label="start")
        polar.plot(azimuth[-1], tilt[-1], "s", color="tab:red", label="goal")
        polar.legend(loc="lower left", fontsize=7)
    polar.set_title("camera axis: tilt from base z [deg] / azimuth", fontsize=9)
    fig.suptitle(title or "Motion")
    _save(fig, path)


# -- report figures -----------------------------------------------------------------------------
def _png(fig) -> bytes:
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def _shade_violations(ax, violations):
    for v in violations:
        ax.axvspan(v.t_start, v.t_end, color="tab:red", alpha=0.15, lw=0)


def report_figures(data) -> list[tuple[str, object]]:
    """The report's figures (matplotlib Figures, not yet rendered), with their titles."""
    t = data.t
    figs = []
    for what, attr, limit_attr, unit in (
        ("torque", "torque", "torque_limit", "N m"),
        ("speed", "speed", "speed_limit", "rad/s"),
    ):

        def shade(ax, i, what=what):
            m = data.motors[i]
            _shade_violations(
                ax, [v for v in m.violations if (what == "torque") == (v.limit != "speed")]
            )

        fig = history_figure(
            t,
            np.column_stack([getattr(m, attr) for m in data.motors]),
            [getattr(m, limit_attr) for m in data.motors],
            unit,
            "motor",
            f"Motor {what} (green band: within the limit; red: where a limit breaks)",
            extra=shade,
        )
        figs.append((f"Motor {what} histories", fig))

    fig, axes = plt.subplots(1, 3, figsize=(11, 3.8), constrained_layout=True)
    for ax, m in zip(axes, data.motors, strict=True):
        ax.plot(
            np.abs(m.speed),
            np.abs(m.torque),
            ".",
            ms=2.5,
            color=_COLOURS[m.name],
            label="operating points",
        )
        if m.stall_torque is not None:
            ax.plot(
                [0, m.no_load_speed],
                [m.stall_torque, 0],
                color="k",
                lw=1.2,
                label="torque-speed envelope",
            )
        if m.torque_limit is not None:
            ax.axhline(m.torque_limit, color="tab:red", ls="--", lw=1, label="peak torque")
        if m.speed_limit is not None:
            ax.axvline(m.speed_limit, color="tab:purple", ls="--", lw=1, label="max speed")
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
        ax.set_xlabel("|speed| [rad/s]")
        ax.set_ylabel("|torque| [N m]")
        ax.set_title(f"motor {m.name}")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    figs.append(("Torque-speed plane", fig))

    fig, ax = plt.subplots(figsize=(9.5, 3.8), constrained_layout=True)
    colours = plt.cm.tab20(np.linspace(0, 1, 20))
    for i, series in enumerate(data.usage):
        ax.plot(
            t, 100 * (1 - series.usage), label=series.label, lw=1.2, color=colours[(2 * i) % 19]
        )
    ax.axhline(0.0, color="tab:red", ls="--", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("margin to the limit [%]")
    ax.grid(alpha=0.3)
    if data.usage:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title("Margin timeline (below 0: a limit is broken)")
    figs.append(("Margin timeline", fig))
    return figs


def render_png(figs) -> list[tuple[str, bytes]]:
    return [(name, _png(fig)) for name, fig in figs]


def write_pdf(figs, path: Path) -> None:
    """All figures into one PDF (through a temporary file and a rename)."""
    from matplotlib.backends.backend_pdf import PdfPages

    with atomic_file(path) as tmp, PdfPages(tmp) as pdf:
        for _, fig in figs:
            pdf.savefig(fig)


# -- workspace maps -----------------------------------------------------------------------------
def plot_workspace(ws: WorkspaceMap, quantity: MapQuantity, path: Path, name: str = "") -> None:
    """A polar map (radius: tilt of the camera axis [deg], angle: its azimuth) per roll."""
    values = ws.values(quantity)
    label = quantity.label
    title = f"{quantity.title} - {name}" if name else quantity.title
    n = ws.roll.size
    fig, axes = plt.subplots(
        1,
        n,
        subplot_kw={"projection": "polar"},
        figsize=(4.2 * n, 4.4),
        constrained_layout=True,
        squeeze=False,
    )
    az = np.append(ws.azimuth, ws.azimuth[0] + 2 * np.pi)
    tilt = np.degrees(ws.tilt)
    vmax = float(np.nanmax(values)) if np.isfinite(np.nanmax(values)) else 1.0
    mesh = None
    for i, ax in enumerate(axes[0]):
        grid = np.where(ws.reachable[i], values[i], np.nan)
        grid = np.concatenate([grid, grid[:, :1]], axis=1)
        mesh = ax.pcolormesh(az, tilt, grid, shading="gouraud", cmap="viridis", vmin=0, vmax=vmax)
        kind = ws.kind()[i]
        for point, marker in (
            (PointKind.SERIAL, "x"),
            (PointKind.PARALLEL, "+"),
            (PointKind.UNREACHABLE, "."),
        ):
            jj, kk = np.nonzero(kind == point.value)
            if jj.size:
                ax.plot(
                    ws.azimuth[kk],
                    tilt[jj],
                    marker,
                    color="tab:red",
                    ms=4,
                    ls="",
                    label=point.value,
                )
        ax.set_title(f"roll {np.degrees(ws.roll[i]):+.0f} deg", fontsize=10)
        ax.set_rlabel_position(135)
    handles, labels = axes[0][0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="lower left", fontsize=8)
    fig.colorbar(mesh, ax=axes[0].tolist(), shrink=0.8, label=label)
    fig.suptitle(title)
    _save(fig, path)


# -- drawing and animation ----------------------------------------------------------------------
def _arc(u, v, r, n=24):
    """Points of the shorter great-circle arc from r u to r v."""
    u, v = u / np.linalg.norm(u), v / np.linalg.norm(v)
    angle = np.arccos(np.clip(u @ v, -1, 1))
    if angle < 1e-9:
        return np.array([r * u, r * v])
    w = v - (u @ v) * u
    w /= np.linalg.norm(w)
    s = np.linspace(0, angle, n)
    return r * (np.cos(s)[:, None] * u + np.sin(s)[:, None] * w)


def draw_wrist(ax, axes_by_leg, radius: float, camera=None):
    """Draw one pose: motor axes, proximal and distal arcs, platform triangle, camera axis.
    `axes_by_leg`: for legs A, B, C the joint axes (z1, z2, z3) in base coordinates."""
    artists = []
    corners = []
    for (z1, z2, z3), leg in zip(axes_by_leg, LEG_NAMES, strict=True):
        col = _COLOURS[leg]
        motor = np.array([np.zeros(3), 1.35 * radius * z1])
        artists += ax.plot(*motor.T, color="0.35", lw=3)
        artists += ax.plot(*_arc(z1, z2, radius).T, color=col, lw=3)
        artists += ax.plot(*_arc(z2, z3, radius).T, color=col, lw=2, ls="-", alpha=0.8)
        corners.append(radius * z3)
    tri = np.array(corners + corners[:1])
    artists += ax.plot(*tri.T, color="k", lw=2)
    if camera is not None:
        cam = np.array([np.zeros(3), 1.6 * radius * np.asarray(camera)])
        artists += ax.plot(*cam.T, color="tab:purple", lw=2)
    return artists


def _setup_3d(fig, radius):
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    lim = 1.6 * radius
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(-lim, lim)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    for v, c in ((np.eye(3)[0], "r"), (np.eye(3)[1], "g"), (np.eye(3)[2], "b")):
        ax.plot(*np.array([np.zeros(3), 0.5 * radius * v]).T, color=c, lw=1)
    return ax


def figure_pixels(size: tuple[int, int], dpi: int = 100):
    return plt.figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)


def draw_pose(frames, radius: float, path: Path, size=(640, 480), title: str = "") -> None:
    """A PNG of the first pose of `frames` (tools.drawing.Frame)."""
    fig = figure_pixels(size)
    ax = _setup_3d(fig, radius)
    draw_wrist(ax, frames[0].legs, radius, frames[0].camera)
    ax.set_title(title)
    _save(fig, path, dpi=100)


def animate(
    frames,
    radius: float,
    path: Path,
    fps: int = 20,
    size=(640, 480),
    title: str = "",
    progress=None,
) -> None:
    """A GIF (Pillow) or MP4 (ffmpeg) of the poses in `frames` (tools.drawing.Frame);
    `progress(done, total)` is told the frames written."""
    from matplotlib import animation

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".mp4" and not animation.writers.is_available("ffmpeg"):
        raise RuntimeError("MP4 needs ffmpeg on the PATH; write a .gif instead")
    fig = figure_pixels(size)
    ax = _setup_3d(fig, radius)
    drawn: list = []
    label = ax.set_title(title)

    def update(i):
        for artist in drawn:
            artist.remove()
        drawn.clear()
        frame = frames[i]
        drawn.extend(draw_wrist(ax, frame.legs, radius, frame.camera))
        label.set_text(f"{title}  t = {frame.t:.3f} s")
        return drawn

    anim = animation.FuncAnimation(fig, update, frames=len(frames), blit=False)
    writer = (
        animation.PillowWriter(fps=fps) if suffix == ".gif" else animation.FFMpegWriter(fps=fps)
    )
    with atomic_file(path) as tmp:
        anim.save(
            tmp,
            writer=writer,
            dpi=100,
            progress_callback=None if progress is None else lambda i, n: progress(i + 1, n),
        )
    plt.close(fig)


# -- closed-loop simulation ---------------------------------------------------------------------
def _shade_true(ax, t, flags, color="tab:red", alpha=0.15, label=None):
    """Shade the stretches of time where `flags` holds."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], flags.astype(np.int8), [0]])))
    for i, (a, b) in enumerate(zip(edges[0::2], edges[1::2], strict=True)):
        ax.axvspan(
            t[a],
            t[min(b, t.size - 1)],
            color=color,
            alpha=alpha,
            lw=0,
            label=label if i == 0 else None,
        )


def plot_simulation(result, folder: Path, title: str = "", bound: float | None = None) -> None:
    """tracking_error.png, torques.png (limits shaded, saturation marked) and
    motor_angles.png (plant against reference) of a SimulationResult."""
    folder = Path(folder)
    t = result.t

    fig, ax = plt.subplots(figsize=(8, 3.8), constrained_layout=True)
    ax.plot(t, np.degrees(result.pointing_error), color="tab:purple", label="camera pointing")
    ax.plot(t, np.degrees(result.orientation_error), color="0.4", lw=1, label="orientation")
    if bound is not None:
        ax.axhline(np.degrees(bound), color="tab:red", ls="--", lw=1, label="allowed pointing")
    if result.info.get("reference_duration_s") is not None:
        ax.axvline(
            result.info["reference_duration_s"], color="0.6", ls=":", lw=1, label="reference ends"
        )
    ax.set_xlabel("t [s]")
    ax.set_ylabel("error [deg]")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{title}: tracking error ({result.status.value})" if title else "Tracking error")
    _save(fig, folder / "tracking_error.png")

    def command(ax, i):
        _shade_true(ax, t, result.saturated[:, i], label="saturated")
        ax.plot(t, result.tau_cmd[:, i], color="0.5", ls="--", lw=1, label="command")

    fig = history_figure(
        t,
        result.tau,
        [float(x) for x in result.torque_limit],
        "N m",
        "motor",
        f"Motor torques on the link (dashed grey: command) - {title}"
        if title
        else "Motor torques on the link (dashed grey: command)",
        extra=command,
        also=result.tau_cmd,
    )
    fig.axes[0].legend(fontsize=7, ncol=2, loc="lower left")
    _save(fig, folder / "torques.png")

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 7), constrained_layout=True)
    for i, (ax, leg) in enumerate(zip(axes, LEG_NAMES, strict=True)):
        ax.plot(
            t, np.degrees(result.phi10_ref[:, i]), color="0.5", ls="--", lw=1.2, label="reference"
        )
        ax.plot(t, np.degrees(result.phi10[:, i]), color=_COLOURS[leg], lw=1.2, label="plant")
        ax.set_ylabel(f"$\\varphi_{{10}}^{leg}$ [deg]")
        ax.grid(alpha=0.3)
        err = ax.twinx()
        err.plot(
            t,
            1e3 * np.degrees(result.phi10[:, i] - result.phi10_ref[:, i]),
            color="tab:red",
            lw=0.8,
            alpha=0.7,
        )
        err.set_ylabel("plant - reference [mdeg]", color="tab:red", fontsize=8)
    axes[0].legend(fontsize=8, loc="upper left")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"Motor angles - {title}" if title else "Motor angles")
    _save(fig, folder / "motor_angles.png")


# -- tracking -----------------------------------------------------------------------------------
def plot_track(result, folder: Path, title: str = "", torque_limits=None) -> None:
    """tracking_error.png (log scale, acquisition marked), sphere.png (the camera axis against
    the target: tilt from base z and azimuth), solve_times.png (against the deadline) and
    torques.png (on the links, with usage of `torque_limits`)."""
    folder = Path(folder)
    t = result.t
    fig, ax = plt.subplots(figsize=(8, 3.8), constrained_layout=True)
    err = np.maximum(np.degrees(result.pointing_error), 1e-12)
    ax.semilogy(t, err, color="tab:purple", lw=1.2, label="pointing error")
    tol = result.metrics["tolerance_deg"]
    ax.axhline(tol, color="tab:green", ls="--", lw=1, label=f"tolerance {tol:g} deg")
    if result.metrics["acquisition_time_s"] is not None:
        ax.axvline(result.metrics["acquisition_time_s"], color="0.5", ls=":", label="acquired")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("error [deg]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(f"Tracking error - {title}" if title else "Tracking error")
    _save(fig, folder / "tracking_error.png")

    fig = plt.figure(figsize=(5.5, 5.2), constrained_layout=True)
    polar = fig.add_subplot(1, 1, 1, projection="polar")
    for vec, style, label in ((result.target, "--", "target"), (result.camera, "-", "camera")):
        tilt = np.degrees(np.arccos(np.clip(vec[:, 2], -1, 1)))
        polar.plot(np.arctan2(vec[:, 1], vec[:, 0]), tilt, style, lw=1.2, label=label)
    polar.legend(loc="lower left", fontsize=8)
    polar.set_title("camera axis and target: tilt from base z [deg] / azimuth", fontsize=9)
    _save(fig, folder / "sphere.png")

    fig, ax = plt.subplots(figsize=(8, 3.4), constrained_layout=True)
    ax.plot(result.replan_t[1:], 1e3 * result.replan_solve_time[1:], ".", ms=3, color="tab:blue")
    ax.axhline(1e3 * result.interval, color="tab:red", ls="--", lw=1, label="deadline")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("re-plan time [ms]")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Re-planning time (the start-up solve left out)")
    _save(fig, folder / "solve_times.png")

    fig = history_figure(
        t,
        result.tau,
        torque_limits,
        "N m",
        "motor",
        f"Motor torques on the links - {title}" if title else "Motor torques on the links",
    )
    _save(fig, folder / "torques.png")


# -- sweeps ---------------------------------------------------------------------------------------
def plot_sweep(rows, plot, front, path: Path) -> None:
    """A heatmap of plot.value over the grid of plot.x and plot.y (the mean over the cases of
    each cell, ok cases only), or a scatter of plot.y over plot.x with its Pareto front."""
    ok = [r for r in rows if r["status"] == "ok"]
    fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
    if plot.value is not None:
        xs = sorted({r[plot.x] for r in rows})
        ys = sorted({r[plot.y] for r in rows})
        grid = np.full((len(ys), len(xs)), np.nan)
        for j, y in enumerate(ys):
            for i, x in enumerate(xs):
                vals = [
                    r[plot.value]
                    for r in ok
                    if r[plot.x] == x and r[plot.y] == y and r.get(plot.value) is not None
                ]
                if vals:
                    grid[j, i] = float(np.mean(vals))
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
        for j in range(len(ys)):
            for i in range(len(xs)):
                text = "-" if np.isnan(grid[j, i]) else f"{grid[j, i]:.4g}"
                ax.text(i, j, text, ha="center", va="center", fontsize=8, color="w")
        ax.set_xticks(range(len(xs)), [f"{x:g}" if isinstance(x, float) else str(x) for x in xs])
        ax.set_yticks(range(len(ys)), [f"{y:g}" if isinstance(y, float) else str(y) for y in ys])
        fig.colorbar(image, ax=ax, label=plot.value)
        ax.set_title(f"{plot.value} over {plot.x} and {plot.y} (-: no ok case)")
    else:
        points = [
            (r[plot.x], r[plot.y])
            for r in ok
            if r.get(plot.x) is not None and r.get(plot.y) is not None
        ]
        if points:
            px, py = np.array(points, dtype=float).T
            ax.plot(px, py, "o", ms=4, color="tab:blue", alpha=0.6, label="cases")
        if front:
            fx = [r[plot.x] for r in front]
            fy = [r[plot.y] for r in front]
            ax.plot(fx, fy, "s-", ms=6, color="tab:red", lw=1.2, label="Pareto front")
            for r in front:
                ax.annotate(
                    str(r["case_id"]),
                    (r[plot.x], r[plot.y]),
                    fontsize=7,
                    xytext=(3, 3),
                    textcoords="offset points",
                )
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"{plot.y} over {plot.x} (both minimised on the front)")
    ax.set_xlabel(plot.x)
    ax.set_ylabel(plot.y)
    _save(fig, path)
