"""The motion the plant is asked to follow, at any instant: the config's `motion` or a
trajectory file (an `optimize` result), held at its last pose once it ends."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import Config, MotionLaw
from ..motion import MotionTable, SampledMotion, cosine_law, read_motion_csv, table_at


@dataclass(frozen=True)
class Reference:
    """A platform motion from t = 0 to `duration`, held at its last pose after."""

    duration: float
    source: dict
    _cosine: tuple | None = None  # (amplitude, period, offset)
    _table: MotionTable | None = None

    def at(self, times, side: str = "left") -> SampledMotion:
        """alpha, dalpha, ddalpha (N, 3) at `times` (N,) [s]. Where the motion ends with a
        jump (the cosine law ends with an acceleration, the hold has none) `side` picks the
        limit from the left (the motion) or the right (the hold)."""
        times = np.asarray(times, float)
        inside = np.clip(times, 0.0, self.duration)
        if self._cosine is not None:
            out = cosine_law(inside, *self._cosine)
        else:
            out = table_at(self._table, inside + self._table.t[0])
        # instants a few ulps from the end (k * step in floating point) are the end itself
        slack = 1e-9 * max(1.0, self.duration)
        if side == "right":
            ended = times >= self.duration - slack
        else:
            ended = times > self.duration + slack
        after = ended[:, None]
        return SampledMotion(
            times,
            out.alpha,
            np.where(after, 0.0, out.dalpha),
            np.where(after, 0.0, out.ddalpha),
        )


def reference_from(config: Config, trajectory: str | Path | None = None) -> Reference:
    """The trajectory file where one is given (cubic Hermite between its rows where it has
    rates, exact for `optimize` output; else a not-a-knot spline), else the config's motion."""
    if trajectory is not None:
        table = read_motion_csv(Path(trajectory))
        source = {"config": str(config.source), "trajectory": str(trajectory)}
        return Reference(float(table.t[-1] - table.t[0]), source, _table=table)
    motion = config.motion
    source = {"config": str(config.source), "motion": motion.law.value}
    if motion.law is MotionLaw.COSINE:
        return Reference(
            motion.duration, source, _cosine=(motion.amplitude, motion.period, motion.offset)
        )
    table = read_motion_csv(motion.file)
    return Reference(float(table.t[-1] - table.t[0]), source, _table=table)
