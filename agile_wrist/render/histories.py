"""Histories of a trajectory, a simulation and a tracking run: torques, speeds, joint
angles, limit usage, the camera's motion."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.ticker import MaxNLocator

from ..model import LEG_NAMES, Trajectory, angle_difference
from .common import COLOURS, DRAW_REACH, limit_note, plt, save


def binned(t, y, bins: int):
    """(t, min, mean, max) of y over `bins` equal stretches of t: a noisy history (the
    encoder's quantisation in a PD command) as its trend and its band."""
    edges = np.linspace(t[0], t[-1], bins + 1)
    index = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, bins - 1)
    count = np.bincount(index, minlength=bins)
    keep = count > 0
    total = np.bincount(index, weights=y, minlength=bins)
    lo = np.full(bins, np.inf)
    hi = np.full(bins, -np.inf)
    np.minimum.at(lo, index, y)
    np.maximum.at(hi, index, y)
    mid = 0.5 * (edges[:-1] + edges[1:])
    return mid[keep], lo[keep], total[keep] / count[keep], hi[keep]


def draw_banded(ax, t, y, colour, bins, **line) -> None:
    """y as a line, or, with more than 4 samples per one of `bins` stretches, as its mean
    line in its min-max band."""
    if bins is None or len(t) <= 4 * bins:
        ax.plot(t, y, color=colour, **line)
        return
    tc, lo, mean, hi = binned(np.asarray(t), np.asarray(y), bins)
    ax.fill_between(tc, lo, hi, color=colour, alpha=0.25, lw=0)
    ax.plot(tc, mean, color=colour, **line)


BINS = 600  # a history longer than 4 x this many samples is drawn as mean and band


def history_figure(t, ys, limits, unit: str, symbol: str, title: str, extra=None, also=None):
    """One row per motor: the history scaled to its data (left) and its usage, |value| / limit
    in % (right). `ys` (n, 3); `limits` three numbers (None or nan: no limit) or None;
    `extra(ax, i)` draws more on motor i's left panel (command lines, shading) and `also`
    (n, 3), if given, is what it draws, so that the scale holds it too. A history of more than
    4 BINS samples is drawn as its mean over BINS stretches in its min-max band (draw_banded:
    a simulated command's encoder noise would otherwise paint a solid band); the peak and the
    usage are those of every sample."""
    # fixed margins: the constrained layout measured 0.2 s of the 0.5 s this figure costs
    # a column each shares its time axis: the narrow usage panels take fewer time ticks
    fig, axes = plt.subplots(3, 2, sharex="col", figsize=(10, 7), width_ratios=(3, 1.3))
    fig.subplots_adjust(left=0.085, right=0.985, bottom=0.075, top=0.91, hspace=0.12, wspace=0.2)
    for i, leg in enumerate(LEG_NAMES):
        ax, ax_use = axes[i]
        y = np.asarray(ys)[:, i]
        if extra is not None:
            extra(ax, i)
        draw_banded(ax, t, y, COLOURS[leg], BINS, lw=1.3)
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
            ax_use.plot(t, use, color=COLOURS[leg], lw=1.1)
            ax_use.axhline(100, color="tab:red", ls="--", lw=1)
            ax_use.set_ylim(0, max(110.0, 1.05 * float(use.max()) if use.size else 0.0))
            ax_use.set_ylabel("% of limit")
        else:
            ax_use.text(
                0.5,
                0.5,
                "no limit given",
                ha="center",
                va="center",
                color="0.4",
                transform=ax_use.transAxes,
            )
            ax_use.set_yticks([])
        ax_use.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("t [s]")
    axes[-1, 1].xaxis.set_major_locator(MaxNLocator(4))
    axes[0, 1].set_title("usage: |value| / limit", fontsize=9)
    fig.suptitle(title)
    return fig


def plot_torques(traj: Trajectory, path: Path, title: str = "", limits=None) -> None:
    """The paper's Figs. 3-5 in one figure: m10_A, m10_B, m10_C against time, with usage."""
    fig = history_figure(traj.t, traj.tau, limits, "N m", "$m_{10}$", title or "Motor torques")
    save(fig, path)


def plot_speeds(traj: Trajectory, path: Path, title: str = "", limits=None) -> None:
    """Motor speeds w10 of the three legs against time, with usage of the limit if given."""
    fig = history_figure(
        traj.t, traj.motor_speed, limits, "rad/s", "$\\omega_{10}$", title or "Motor speeds"
    )
    save(fig, path)


def plot_joints(traj: Trajectory, path: Path, title: str = "") -> None:
    """Platform Euler angles and the nine joint angles (degrees) against time."""
    fig, axes = plt.subplots(4, 1, sharex=True, figsize=(7, 9))
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.06, top=0.94, hspace=0.1)
    for k in range(3):
        axes[0].plot(traj.t, np.degrees(traj.alpha[:, k]), label=f"$\\alpha_{k + 1}$")
    axes[0].set_ylabel("platform [deg]")
    axes[0].legend(ncol=3)
    names = ("10", "21", "32")
    for k, ax in enumerate(axes[1:]):
        for i, leg in enumerate(LEG_NAMES):
            ax.plot(traj.t, np.degrees(traj.phi[:, 3 * i + k]), color=COLOURS[leg], label=leg)
        ax.set_ylabel(f"$\\varphi_{{{names[k]}}}$ [deg]")
        ax.legend(ncol=3)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title or "Platform orientation and joint angles")
    save(fig, path)


def _usage_groups(usage) -> dict[str, list]:
    """The limit series by kind: the motors' torques, speeds and envelopes, and the pose
    limits (singularity margin, tilt cone)."""
    names = {"torque": "torque", "speed": "speed", "envelope": "torque-speed envelope"}
    names |= {f"shaft_{k}": f"shaft {v}" for k, v in names.items()}
    names["shaft_rms"] = "shaft RMS torque"
    groups: dict[str, list] = {}
    for series in usage:
        kind, _, leg = series.key.rpartition("_")
        name = names.get(kind) if leg in LEG_NAMES else None
        groups.setdefault(name or "pose limits", []).append(series)
    return groups


def plot_usage(traj: Trajectory, usage, path: Path, title: str = "") -> None:
    """Every limit's usage (value / limit, 1 = at the limit) against time, one panel per kind
    of limit (at most three curves each: a minimum-time motion holds its torques at the
    limit, and eight curves at 1.0 in one panel hide each other)."""
    groups = _usage_groups(usage)
    rows = max(len(groups), 1)
    fig, axes = plt.subplots(
        rows,
        1,
        sharex=True,
        figsize=(9.5, 1.9 + 1.7 * rows),
        constrained_layout=True,
        squeeze=False,
    )
    for ax, (kind, series_list) in zip(axes[:, 0], groups.items(), strict=False):
        for k, series in enumerate(series_list):
            leg = series.key.rpartition("_")[2]
            colour = COLOURS.get(leg, plt.cm.tab10(k + 4))
            label = f"motor {leg}" if leg in LEG_NAMES else series.label
            ax.plot(traj.t, series.usage, label=label, lw=1.2, color=colour)
        ax.axhline(1.0, color="tab:red", ls="--", lw=1)
        top = max([1.05] + [1.05 * float(s.usage.max()) for s in series_list if s.usage.size])
        ax.set_ylim(0, top)
        ax.set_ylabel(f"{kind}\n[x limit]", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle(
        (title or "Limits along the motion") + " (usage: 1 = at the limit)",
        fontsize=11,
    )
    save(fig, path)


def _cone_boundary(half_angle: float, axis, n: int = 181):
    """(azimuth, tilt [deg]) of the tilt cone's boundary about `axis`, seen from base z."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    phi = np.linspace(0, 2 * np.pi, n)
    d = np.cos(half_angle) * axis[None, :] + np.sin(half_angle) * (
        np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
    )
    return np.arctan2(d[:, 1], d[:, 0]), np.degrees(np.arccos(np.clip(d[:, 2], -1, 1)))


def plot_motion(traj: Trajectory, camera, path: Path, title: str = "", cone=None) -> None:
    """Platform Euler angles against time, and the camera axis path (tilt/azimuth, polar),
    with the task's tilt cone (half angle [rad], axis) where it has one."""
    fig = plt.figure(figsize=(10.5, 4.2), constrained_layout=True)
    ax = fig.add_subplot(1, 2, 1)
    for k in range(3):
        ax.plot(traj.t, np.degrees(traj.alpha[:, k]), label=f"$\\alpha_{k + 1}$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("Euler angle [deg]")
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    polar = fig.add_subplot(1, 2, 2, projection="polar")
    reach = 0.0
    if camera is not None:
        tilt = np.degrees(np.arccos(np.clip(camera[:, 2], -1, 1)))
        azimuth = np.arctan2(camera[:, 1], camera[:, 0])
        reach = float(tilt.max())
        polar.plot(azimuth, tilt, color="tab:purple", label="camera axis")
        polar.plot(azimuth[0], tilt[0], "o", color="tab:green", label="start")
        polar.plot(azimuth[-1], tilt[-1], "s", color="tab:red", label="goal")
    if cone is not None:
        az, tilt_c = _cone_boundary(*cone)
        reach = max(reach, float(tilt_c.max()))
        polar.plot(
            az, tilt_c, "--", color="0.35", lw=1.1, label=f"tilt cone {np.degrees(cone[0]):g} deg"
        )
    polar.set_rmax(1.1 * reach if reach > 0 else 1.0)
    polar.set_rlabel_position(157.5)
    polar.set_title("camera axis: tilt from base z [deg] over azimuth", fontsize=9)
    if camera is not None or cone is not None:
        polar.legend(loc="upper left", bbox_to_anchor=(1.08, 1.0), fontsize=7)
    fig.suptitle(title or "Motion")
    save(fig, path)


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
    save(fig, folder / "tracking_error.png")

    def command(ax, i):
        _shade_true(ax, t, result.saturated[:, i], label="saturated")
        draw_banded(ax, t, result.tau_cmd[:, i], "0.5", BINS, ls="--", lw=1)

    heading = (
        "Motor torques on the link (grey dashed: command; bands: the spread within "
        f"{1e3 * (t[-1] - t[0]) / BINS:.2g} ms)"
        if t.size > 4 * BINS
        else "Motor torques on the link (grey dashed: command)"
    )
    fig = history_figure(
        t,
        result.tau,
        [float(x) for x in result.torque_limit],
        "N m",
        "motor",
        f"{heading} - {title}" if title else heading,
        extra=command,
        also=result.tau_cmd,
    )
    save(fig, folder / "torques.png")

    fig, axes = plt.subplots(
        3, 2, sharex=True, figsize=(10, 7), constrained_layout=True, width_ratios=(1.4, 1)
    )
    # the angles are principal values: unwrapped for the picture, the error wrapped
    phi, phi_ref = np.unwrap(result.phi10, axis=0), np.unwrap(result.phi10_ref, axis=0)
    error = angle_difference(result.phi10, result.phi10_ref)
    for i, leg in enumerate(LEG_NAMES):
        ax, err = axes[i]
        ax.plot(t, np.degrees(phi_ref[:, i]), color="0.5", ls="--", lw=1.2, label="reference")
        ax.plot(t, np.degrees(phi[:, i]), color=COLOURS[leg], lw=1.2, label="plant")
        ax.set_ylabel(f"$\\varphi_{{10}}^{leg}$ [deg]")
        ax.grid(alpha=0.3)
        err.plot(t, 1e3 * np.degrees(error[:, i]), color=COLOURS[leg])
        err.axhline(0, color="0.6", lw=0.6)
        err.set_ylabel("plant - reference [mdeg]", fontsize=9)
        err.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8, loc="best")
    axes[0, 1].set_title("error", fontsize=9)
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("t [s]")
    fig.suptitle(f"Motor angles - {title}" if title else "Motor angles")
    save(fig, folder / "motor_angles.png")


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
    save(fig, folder / "tracking_error.png")

    fig = plt.figure(figsize=(5.5, 5.2), constrained_layout=True)
    polar = fig.add_subplot(1, 1, 1, projection="polar")
    for vec, style, label in ((result.target, "--", "target"), (result.camera, "-", "camera")):
        tilt = np.degrees(np.arccos(np.clip(vec[:, 2], -1, 1)))
        polar.plot(np.arctan2(vec[:, 1], vec[:, 0]), tilt, style, lw=1.2, label=label)
    polar.legend(loc="lower left", fontsize=8)
    polar.set_title("camera axis and target: tilt from base z [deg] / azimuth", fontsize=9)
    save(fig, folder / "sphere.png")

    fig, ax = plt.subplots(figsize=(8, 3.4), constrained_layout=True)
    ax.plot(result.replan_t[1:], 1e3 * result.replan_solve_time[1:], ".", ms=3, color="tab:blue")
    ax.axhline(1e3 * result.interval, color="tab:red", ls="--", lw=1, label="deadline")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("re-plan time [ms]")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Re-planning time (the start-up solve left out)")
    save(fig, folder / "solve_times.png")

    fig = history_figure(
        t,
        result.tau,
        torque_limits,
        "N m",
        "motor",
        f"Motor torques on the links - {title}" if title else "Motor torques on the links",
    )
    save(fig, folder / "torques.png")
