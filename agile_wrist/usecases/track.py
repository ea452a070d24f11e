"""`agile-wrist track`: a receding-horizon tracker keeps the camera on a moving target,
re-planning on the simulated plant."""

from __future__ import annotations

from dataclasses import dataclass

from ..config import Config, Objective
from ..errors import ConfigError
from ..motion import csv_text
from ..tracker import TrackResult
from ..tracker import track as follow
from .base import CommandResult, Progress


@dataclass(frozen=True, kw_only=True)
class TrackingResult(CommandResult):
    json_name = "track.json"

    tracking: TrackResult
    torque_limits: tuple[float, float, float] | None

    def metrics(self) -> dict[str, float | None]:
        j = self.tracking.to_json()
        return {
            "acquisition_time_s": j["acquisition_time_s"],
            "max_pointing_error_deg": j["max_pointing_error_deg"],
            "rms_pointing_error_deg": j["rms_pointing_error_deg"],
            "solve_time_p95_s": j["solve_time_s"]["p95"],
            "deadline_misses": j["deadline_misses"],
        }

    def to_json(self) -> dict:
        return {**self.tracking.to_json(), "config": self.source}

    def tables(self):
        return {"track.csv": csv_text(*self.tracking.table())}


def check_objective(data, source) -> None:
    """ConfigError naming task.objective where a config's task is not min_tracking (checked
    on the YAML mapping, before the task's other keys are: a min_time task would otherwise
    be told it lacks a goal)."""
    task = data.get("task") if isinstance(data, dict) else None
    objective = task.get("objective") if isinstance(task, dict) else None
    if objective is not None and objective != "min_tracking":
        line = task.line_of("objective") if hasattr(task, "line_of") else None
        raise ConfigError(
            "task.objective",
            "min_tracking (agile-wrist track follows a moving task.target)",
            objective,
            line,
            source=str(source),
        )


def run(config: Config, *, progress: Progress | None = None) -> TrackingResult:
    """Follow config.task.target (objective min_tracking) with the tracker of `tracking`."""
    if config.task.objective is not Objective.MIN_TRACKING:
        raise ConfigError(
            "task.objective",
            "min_tracking (agile-wrist track follows a moving task.target)",
            config.task.objective.value,
        )
    tell = None if progress is None else (lambda done, total: progress(done, total, ""))
    result = follow(config, progress=tell)
    status = {"tracked": "ok", "late": "late"}.get(result.status, "infeasible")
    return TrackingResult(
        source=str(config.source),
        status=status,
        message=result.message,
        failure="" if result.ok else result.message,
        tracking=result,
        torque_limits=config.limits.torque,
    )
