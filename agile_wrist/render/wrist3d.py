"""The wrist in 3-D: one pose as a PNG, a motion as a GIF or MP4."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..model import LEG_NAMES
from ..publish import atomic_file
from .common import COLOURS, plt, save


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
        col = COLOURS[leg]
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
    _legend(ax)
    return ax


def _legend(ax) -> None:
    """What the colours are, drawn once (the poses change, the key does not)."""
    handles = [plt.Line2D([], [], color=COLOURS[leg], lw=3) for leg in LEG_NAMES]
    labels = [f"leg {leg}" for leg in LEG_NAMES]
    handles += [
        plt.Line2D([], [], color="0.35", lw=3),
        plt.Line2D([], [], color="k", lw=2),
        plt.Line2D([], [], color="tab:purple", lw=2),
        plt.Line2D([], [], color="r", lw=1),
    ]
    labels += ["motor axes", "platform", "camera axis", "base x, y, z (r, g, b)"]
    ax.legend(handles, labels, loc="upper left", fontsize=7, framealpha=0.8)


def figure_pixels(size: tuple[int, int], dpi: int = 100):
    return plt.figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)


def draw_pose(frames, radius: float, path: Path, size=(640, 480), title: str = "") -> None:
    """A PNG of the first pose of `frames` (tools.drawing.Frame)."""
    fig = figure_pixels(size)
    ax = _setup_3d(fig, radius)
    draw_wrist(ax, frames[0].legs, radius, frames[0].camera)
    ax.set_title(title)
    save(fig, path, dpi=100)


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
