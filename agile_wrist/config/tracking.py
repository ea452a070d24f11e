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


class Latency(Enum):
    """When a re-plan's plan reaches the plant (a controller's compute takes time)."""

    INTERVAL = "interval"  # from the state predicted one interval ahead; takes over then
    MEASURED = "measured"  # from the state now; takes over after its measured compute time
    NONE = "none"  # at once, from the state now: a computer infinitely fast (idealised)


@dataclass(frozen=True)
class TrackingConfig:
    tolerance: float = math.radians(0.05)  # "on target" below this [rad]
    max_pointing_error: float | None = None  # [rad]: exit 1 above it after acquisition
    horizon: int = 20  # nodes of the receding horizon
    interval: float = 0.01  # [s] re-planning period
    preview: Preview = Preview.CONSTANT_VELOCITY
    max_iterations: int = 3  # per re-plan, warm-started from the shifted last plan
    latency: Latency = Latency.INTERVAL
    threads: int = 1  # BLAS / OpenMP threads of the tracking process while it runs
    node_spacing: float | None = None  # [s] between the horizon's nodes; None: the interval

    @property
    def spacing(self) -> float:
        """[s] between the horizon's nodes (the interval unless node_spacing is given)."""
        return self.interval if self.node_spacing is None else self.node_spacing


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
    spacing = None
    if sec.raw("node_spacing", None) is not None:
        spacing = sec.number("node_spacing", minimum=1e-5, maximum=10.0, unit=" [s]")
        if horizon * spacing < 2 * interval - 1e-12:
            raise sec.error(
                "node_spacing",
                f"a spacing whose horizon of {horizon} nodes covers two intervals (at least "
                f"{2 * interval / horizon:g} s: a plan must last until the next one takes over)",
                spacing,
            )
    preview = Preview(sec.string("preview", d.preview.value, choices=[p.value for p in Preview]))
    iterations = sec.integer("max_iterations", d.max_iterations, minimum=1, maximum=1000)
    latency = Latency(sec.string("latency", d.latency.value, choices=[x.value for x in Latency]))
    threads = sec.integer(
        "threads",
        d.threads,
        minimum=1,
        maximum=256,
        why="the threads the tracker's process may use (the re-plan itself runs on one)",
    )
    sec.finish()
    return TrackingConfig(
        tolerance, max_err, horizon, interval, preview, iterations, latency, threads, spacing
    )
