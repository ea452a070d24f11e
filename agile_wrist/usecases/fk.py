"""`agile-wrist fk`: every platform orientation (assembly mode) for three motor angles."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import Config
from ..model import Model
from ..tools import FkSolution, ForwardKinematics
from .base import CommandResult


@dataclass(frozen=True, kw_only=True)
class FkResult(CommandResult):
    motors: np.ndarray  # phi10 of legs A, B, C [rad]
    solutions: list[FkSolution]

    def metrics(self) -> dict[str, float | None]:
        return {"assembly_modes": float(len(self.solutions))}

    def to_json(self) -> list:
        return [s.to_json() for s in self.solutions]


def run(config: Config, *, motors, model: Model | None = None) -> FkResult:
    """Every assembly mode at `motors` [rad], the one reached from home first."""
    motors = np.asarray(motors, float)
    solutions = ForwardKinematics(model or Model(config.robot)).solve_all(motors)
    return FkResult(
        source=str(config.source),
        status="ok" if solutions else "infeasible",
        failure=""
        if solutions
        else "no assembly mode: no platform orientation closes the three legs at these motor "
        "angles (they are out of the wrist's reach together)",
        motors=motors,
        solutions=solutions,
    )
