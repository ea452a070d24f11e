"""The report's entry point: which motion to check, evaluated with the model and checked
against the motors. A motion the model cannot evaluate gives a not-feasible report, not an
exception."""

from __future__ import annotations

from pathlib import Path

from ..config import MAX_SAMPLES, SAMPLE_COST, Config
from ..errors import ConfigError, MotionError
from ..model import Model
from ..motion import SampledMotion, read_motion_csv, refine_table, sample_motion
from .data import ReportData, build_report, placeholder_report

DEFAULT_REFINE = 4


def _check_size(instants: int) -> None:
    if instants > MAX_SAMPLES:
        raise ConfigError(
            "--refine",
            f"at most {MAX_SAMPLES:,} instants checked",
            instants,
            message=f"{instants:,} instants to check: {SAMPLE_COST}; at most {MAX_SAMPLES:,} "
            "(a smaller --refine)",
        )


def report_motion(
    config: Config, trajectory: str | Path | None = None, refine: int = DEFAULT_REFINE
) -> tuple[SampledMotion, dict]:
    """The motion to check and a description of where it came from: a trajectory file
    (cubic Hermite between its rows, `refine` instants per row interval) or else the config's
    `motion` section (`refine` times its samples)."""
    if trajectory is not None:
        table = read_motion_csv(Path(trajectory))
        _check_size((table.t.size - 1) * refine + 1)
        source = {
            "config": str(config.source),
            "trajectory": str(trajectory),
            "rows": int(table.t.size),
            "refine": refine,
        }
        return refine_table(table, refine), source
    if config.motion.samples is not None:
        _check_size((config.motion.samples - 1) * refine + 1)
    motion = sample_motion(config.motion, refine=refine)
    source = {"config": str(config.source), "motion": config.motion.law.value, "refine": refine}
    return motion, source


def report(
    model: Model,
    config: Config,
    trajectory: str | Path | None = None,
    refine: int = DEFAULT_REFINE,
) -> ReportData:
    """Can the config's motors drive this motion (a trajectory file, or the config's
    `motion`)? Peaks, RMS, envelope, margins, where and when each limit breaks."""
    motion, source = report_motion(config, trajectory, refine)
    try:
        traj = model.evaluate(
            motion.t, motion.alpha, motion.dalpha, motion.ddalpha, min_conditioning=0.0
        )
    except MotionError as exc:
        return placeholder_report(source, config.limits, str(exc))
    return build_report(traj, config.limits, config.motors, source)
