"""`agile-wrist report`: can these motors drive this motion? The checks of the config's
`motion` or a trajectory file against the motors, as data for the HTML page and the JSON."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..config import Config
from ..model import Model
from ..reports import DEFAULT_REFINE, ReportData
from ..reports import report as check
from .base import CommandResult


@dataclass(frozen=True, kw_only=True)
class ReportResult(CommandResult):
    json_name = "report.json"

    data: ReportData
    title: str  # the checked file's name, the HTML page's title

    def metrics(self) -> dict[str, float | None]:
        data = self.data
        if data.reason is not None:
            return {"feasible": 0.0}
        margins = {}
        for m in data.motors:
            values = [v for v in m.margins.values() if v is not None]
            margins[f"margin_{m.name}"] = min(values) if values else None
        known = [v for v in margins.values() if v is not None]
        return {
            "feasible": float(data.feasible),
            **margins,
            "margin_min": min(known) if known else None,
            "peak_torque_max": max(m.peak_torque for m in data.motors),
            "min_margin": float(data.singularity_margin.min()),
        }

    def to_json(self) -> dict:
        return self.data.to_json()


def run(
    config: Config,
    *,
    trajectory: str | Path | None = None,
    refine: int = DEFAULT_REFINE,
    model: Model | None = None,
) -> ReportResult:
    """Check the motion (a trajectory file, else the config's `motion`, `refine` instants per
    sample interval). A motion the model cannot evaluate gives a not-feasible result."""
    data = check(model or Model(config.robot), config, trajectory, refine)
    if data.reason is not None:
        status, message = "singular", data.reason
    else:
        status = "ok" if data.feasible else "infeasible"
        message = "" if data.feasible else "; ".join(data.reasons())
    return ReportResult(
        source=str(config.source),
        status=status,
        message=message,
        failure="" if data.feasible else f"not feasible: {'; '.join(data.reasons())}",
        data=data,
        title=Path(trajectory or config.source or "report").name,
    )
