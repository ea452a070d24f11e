"""`agile-wrist simulate`: the closed loop on the plant as built, following the config's
`motion` or a trajectory file."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..config import Config
from ..motion import csv_text
from ..simulation import SimulationResult, SimulationStatus
from ..simulation import simulate as drive
from .base import CommandResult, Progress

_STATUS = {
    SimulationStatus.TRACKED: "ok",
    SimulationStatus.EXCEEDED: "infeasible",
    SimulationStatus.SINGULAR: "singular",
}


@dataclass(frozen=True, kw_only=True)
class SimulateResult(CommandResult):
    json_name = "simulation.json"

    simulation: SimulationResult
    max_pointing_error: float | None  # simulate.max_pointing_error [rad], drawn on the plot

    def metrics(self) -> dict[str, float | None]:
        j = self.simulation.to_json()
        return {
            "max_pointing_error_deg": j["max_pointing_error_deg"],
            "rms_pointing_error_deg": j["rms_pointing_error_deg"],
            "final_orientation_error_deg": j["final_orientation_error_deg"],
            "realtime_factor": j["realtime_factor"],
        }

    def to_json(self) -> dict:
        return {**self.simulation.to_json(), "config": self.source}

    def tables(self):
        return {"simulation.csv": csv_text(*self.simulation.table())}


def run(
    config: Config, *, trajectory: str | Path | None = None, progress: Progress | None = None
) -> SimulateResult:
    """Drive the plant along the reference; never raises for a plant that fails to follow."""
    tell = None if progress is None else (lambda done, total: progress(done, total, ""))
    sim = drive(config, trajectory, progress=tell)
    return SimulateResult(
        source=str(config.source),
        status=_STATUS[sim.status],
        message=sim.message,
        failure="" if sim.ok else f"{sim.status.value}: {sim.message}",
        simulation=sim,
        max_pointing_error=config.simulate.max_pointing_error,
    )
