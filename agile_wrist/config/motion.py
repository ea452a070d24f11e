"""The `motion` section: a prescribed platform motion (the paper's cosine law or a table)."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import numpy as np

from .schema import Section

MAX_TIME = 1e6  # [s]
MAX_SAMPLES = 2_000_000  # instants of a prescribed motion
SAMPLE_COST = "each instant takes about 2 kB and 10 us (2 million: 4 GB, 20 s)"


class MotionLaw(Enum):
    COSINE = "cosine"
    TABLE = "table"


@dataclass(frozen=True)
class MotionConfig:
    """A prescribed platform motion.

    cosine, eq. (3): alpha_l(t) = offset_l + amplitude_l (1 - cos(2 pi t / period)),
    sampled at `samples` instants from 0 to `duration` (default: the period), both included.
    table: `t, alpha1..3` (+ optional `dalpha1..3`, `ddalpha1..3`) from a CSV file; without the
    derivative columns they come from a not-a-knot cubic spline; `samples` resamples uniformly
    (default: the file's own rows).
    min_conditioning: the singularity bound below which `torques` refuses a pose.
    """

    law: MotionLaw = MotionLaw.COSINE
    amplitude: np.ndarray = field(default_factory=lambda: np.zeros(3))
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    period: float = 3.0
    duration: float = 3.0
    samples: int | None = 301
    file: Path | None = None
    min_conditioning: float = 1e-3


def _time(sec: Section, key: str, default) -> float:
    """A time > 0 [s], between 1 us and MAX_TIME."""
    value = sec.number(key, default, minimum=0.0, strict_min=True, maximum=MAX_TIME, unit=" [s]")
    if value < 1e-6:
        raise sec.error(key, "a time of at least 1e-6 s", value)
    return value


def read_motion(sec: Section, base_dir: Path) -> MotionConfig:
    d = MotionConfig()
    law = MotionLaw(sec.string("law", d.law.value, choices=[m.value for m in MotionLaw]))
    min_cond = sec.number("min_conditioning", d.min_conditioning, minimum=0.0, maximum=1.0)
    if law is MotionLaw.COSINE:
        amplitude = sec.angle("amplitude", n=3, minimum=-2 * np.pi, maximum=2 * np.pi)
        offset = sec.angle("offset", d.offset, n=3, minimum=-2 * np.pi, maximum=2 * np.pi)
        period = _time(sec, "period", d.period)
        duration = _time(sec, "duration", period)
        samples = sec.integer("samples", d.samples, minimum=2, maximum=MAX_SAMPLES, why=SAMPLE_COST)
        sec.finish()
        return MotionConfig(
            law,
            amplitude=amplitude,
            offset=offset,
            period=period,
            duration=duration,
            samples=samples,
            min_conditioning=min_cond,
        )
    path = sec.existing_file(
        "file", base_dir, "an existing CSV file (relative to the config's folder)"
    )
    samples = (
        sec.integer("samples", minimum=2, maximum=MAX_SAMPLES, why=SAMPLE_COST)
        if sec.has("samples")
        else None
    )
    sec.finish()
    return MotionConfig(law, file=path, samples=samples, min_conditioning=min_cond)
