"""What a drawing or an animation of the wrist shows: the poses to draw (from a single pose,
a trajectory file or the config's motion) and, per frame, every leg's joint axes and the
camera axis in base coordinates. plotting.py draws them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import DEFAULT_CAMERA_AXIS, Config
from ..errors import ConfigError
from ..model import Model
from ..motion import read_motion_csv, sample_motion


@dataclass(frozen=True)
class Frame:
    """One pose to draw: per leg the joint axes (z1, z2, z3) in base coordinates, the camera
    axis in base coordinates, and the time [s]."""

    legs: list[tuple[np.ndarray, np.ndarray, np.ndarray]]
    camera: np.ndarray
    t: float


def poses(
    config: Config,
    *,
    pose: np.ndarray | None = None,
    trajectory: str | Path | None = None,
    frames: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """(times, Euler angles) to draw: the one `pose`, else `frames` instants spread evenly
    over the rows of a `trajectory` file or the config's `motion`."""
    if pose is not None:
        times, alpha = np.zeros(1), np.atleast_2d(np.asarray(pose, float))
    elif trajectory is not None:
        table = read_motion_csv(Path(trajectory))
        times, alpha = table.t, table.alpha
    elif config.motion is not None:
        motion = sample_motion(config.motion)
        times, alpha = motion.t, motion.alpha
    else:
        raise ConfigError(
            "motion",
            "--pose-deg, --trajectory or a motion section",
            None,
            message="nothing to draw: give --pose-deg, --trajectory or a `motion` section",
        )
    pick = np.unique(np.linspace(0, times.size - 1, min(frames, times.size)).round().astype(int))
    return times[pick], alpha[pick]


def frames_at(model: Model, config: Config, times: np.ndarray, alpha: np.ndarray) -> list[Frame]:
    """The drawing of every pose; raises MotionError where a pose cannot be reached."""
    zero = np.zeros_like(alpha)
    model.evaluate(times, alpha, zero, zero, min_conditioning=0.0)  # unreachable poses raise
    axes = model.joint_axes(alpha)
    camera_axis = config.task.camera_axis if config.task is not None else DEFAULT_CAMERA_AXIS
    cams = model.camera_path(alpha, camera_axis)
    return [
        Frame([tuple(axes[i, leg]) for leg in range(3)], cams[i], float(times[i]))
        for i in range(times.size)
    ]
