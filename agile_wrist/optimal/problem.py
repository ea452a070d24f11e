"""The problem statement the reorientation transcriptions solve: the model, the task and the
limits they keep, the solver's settings, and the geodesic through the targets.

The driver (solve.py) builds one with the limits tightened by the back-off; the
transcriptions (free_path, geodesic) and the guesses (guess.py) read it and never change it.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..config import LimitsConfig, Objective, SolverConfig, TaskConfig
from ..model import Model
from ..motion import GeodesicPath
from .targets import Waypoint


@dataclass(frozen=True)
class Problem:
    """One reorientation as the solvers see it.

    `waypoints` are the resolved targets (start, vias..., goal) and `path` the geodesic
    through them. `functions` is the model's node Function (Model.node_function), compiled
    or not as the driver decided; None builds the VM one where a transcription needs it."""

    model: Model
    task: TaskConfig
    limits: LimitsConfig
    solver: SolverConfig
    waypoints: tuple[Waypoint, ...]
    path: GeodesicPath
    functions: ca.Function | None = None

    @classmethod
    def of(cls, model, task, limits, solver, waypoints, functions=None) -> Problem:
        """The problem through `waypoints`, its geodesic built from their orientations."""
        path = GeodesicPath([wp.orientation for wp in waypoints])
        return cls(model, task, limits, solver, tuple(waypoints), path, functions)

    @property
    def objective(self) -> Objective:
        return self.task.objective

    @property
    def duration(self) -> float | None:
        return self.task.duration

    def node_function(self) -> ca.Function:
        """The model at the check points of a transcription."""
        if self.functions is not None:
            return self.functions
        return self.model.node_function(self.task.camera_axis)
