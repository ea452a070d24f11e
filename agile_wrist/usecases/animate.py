"""`agile-wrist animate`: the poses to draw (one pose, a trajectory file or the config's
motion) and, per frame, every leg's joint axes; the rendering room draws them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import Config
from ..errors import ConfigError
from ..model import Model
from ..publish import check_file
from ..tools import Frame, frames_at, poses
from .base import CommandResult

MAX_FRAMES = 5_000
SUFFIXES = (".gif", ".mp4", ".png")


@dataclass(frozen=True, kw_only=True)
class AnimateResult(CommandResult):
    frames: list[Frame]
    radius: float  # the drawing's scale [m]
    out: Path  # .png: one still; .gif / .mp4: an animation
    fps: int
    size: tuple[int, int]  # pixels
    title: str

    @property
    def still(self) -> bool:
        return self.out.suffix.lower() == ".png"

    def metrics(self) -> dict[str, float | None]:
        return {"frames": float(len(self.frames))}


def check_out(out: str | Path, frames: int) -> Path:
    """The output file and the frame count, checked before any work."""
    path = check_file(str(out), "--out", SUFFIXES, "a .gif, .mp4 or .png file")
    if frames > MAX_FRAMES:
        raise ConfigError("--frames", f"at most {MAX_FRAMES:,} frames", frames)
    return path


def run(
    config: Config,
    *,
    out: str | Path,
    pose_deg=None,
    trajectory: str | Path | None = None,
    frames: int = 60,
    fps: int = 20,
    size: tuple[int, int] = (640, 480),
    model: Model | None = None,
) -> AnimateResult:
    """The frames of `pose_deg` (Euler angles [deg]), else of `trajectory` or the config's
    motion, spread evenly; raises MotionError where a pose cannot be reached."""
    path = check_out(out, frames)
    still = path.suffix.lower() == ".png"
    times, alpha = poses(
        config,
        pose=None if pose_deg is None else np.radians(pose_deg),
        trajectory=trajectory,
        frames=1 if still else frames,
    )
    drawn = frames_at(model or Model(config.robot), config, times, alpha)
    return AnimateResult(
        source=str(config.source),
        frames=drawn,
        radius=config.robot.radius,
        out=path,
        fps=fps,
        size=tuple(size),
        title=Path(config.source or "wrist").name,
    )
