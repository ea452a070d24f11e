"""The `tracking` section: when the camera counts as on target, and the receding-horizon
tracker of `agile-wrist track`."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from .schema import Section


class Preview(Enum):
    FULL = "full"  # the tracker knows the target's future
    CONSTANT_VELOCITY = "constant_velocity"  # extrapolated from its last two samples


@dataclass(frozen=True)
class TrackingConfig:
    tolerance: float = math.radians(0.05)  # "on target" below this [rad]
    max_pointing_error: float | None = None  # [rad]: exit 1 above it after acquisition
    horizon: int = 20  # nodes of the receding horizon
    interval: float = 0.01  # [s] node spacing = re-planning period
    preview: Preview = Preview.CONSTANT_VELOCITY
    max_iterations: int = 3  # per re-plan, warm-started from the shifted last plan


def read_tracking(sec: Section | None) -> TrackingConfig:
    d = TrackingConfig()
    if sec is None:
        return d
    tolerance = sec.angle("tolerance", d.tolerance, minimum=0.0, maximum=math.pi, strict=True)
    max_err = sec.angle("max_pointing_error", None, minimum=0.0, maximum=math.pi, strict=True)
    horizon = sec.integer(
        "horizon",
        d.horizon,
        minimum=2,
        maximum=500,
        why="each re-plan is a QP of 3 x horizon variables",
    )
    interval = sec.number(
        "interval", d.interval, minimum=0.0, strict_min=True, maximum=10.0, unit=" [s]"
    )
    if interval < 1e-5:
        raise sec.error("interval", "an interval of at least 1e-5 s", interval)
    preview = Preview(sec.string("preview", d.preview.value, choices=[p.value for p in Preview]))
    iterations = sec.integer("max_iterations", d.max_iterations, minimum=1, maximum=1000)
    sec.finish()
    return TrackingConfig(tolerance, max_err, horizon, interval, preview, iterations)
