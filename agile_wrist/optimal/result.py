"""The outcome of an optimisation: a status, a message a person can act on, the motion and
its re-checked limit usage, and the solver's statistics (`solution.json`). One type for every
objective; built once, at the end of a driver, and never changed after."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from ..config import Objective, PathKind
from ..model import LimitSeries, Trajectory


class SolveStatus(Enum):
    SOLVED = "solved"
    INFEASIBLE = "infeasible"  # the task cannot be done: the message says which limit
    FAILED = "failed"  # the solver gave up: the message says how


@dataclass(frozen=True, kw_only=True)
class OptimizationResult:
    status: SolveStatus
    message: str
    objective: Objective
    path: PathKind
    objective_value: float | None = None
    duration: float | None = None
    trajectory: Trajectory | None = None
    plan: object | None = None
    solve_time_s: float = 0.0
    build_time_s: float = 0.0
    iterations: int = 0
    refinements: int = 0
    nodes: int = 0
    ipopt_status: str = ""
    usage: tuple[LimitSeries, ...] = ()
    camera: np.ndarray | None = None
    notes: tuple[str, ...] = ()
    tracking: dict | None = None  # min_tracking: acquisition, errors, binding limits
    target: np.ndarray | None = None  # min_tracking: target directions on the dense grid
    pointing_error: np.ndarray | None = None  # min_tracking: [rad] on the dense grid

    @classmethod
    def of_task(cls, config, status: SolveStatus, message: str, **fields) -> OptimizationResult:
        """The result of config.task's objective and path, at config.solver.nodes."""
        task = config.task
        return cls(
            status=status,
            message=message,
            objective=task.objective,
            path=task.path,
            nodes=config.solver.nodes,
            **fields,
        )

    @property
    def ok(self) -> bool:
        return self.status is SolveStatus.SOLVED

    def binding(self, level: float = 0.99) -> list[dict]:
        """Limits reached (usage >= level) along the result, with the share of time there."""
        out = []
        if self.trajectory is None:
            return out
        t = self.trajectory.t
        for series in self.usage:
            if series.max_usage >= level:
                at = (series.usage >= level).astype(float)
                share = float(np.trapezoid(at, t) / (t[-1] - t[0])) if t[-1] > t[0] else 1.0
                out.append(
                    {
                        "limit": series.key,
                        "label": series.label,
                        "max_usage": series.max_usage,
                        "time_share_at_limit": share,
                    }
                )
        return out

    def to_json(self) -> dict:
        def num(x):
            return None if x is None or not math.isfinite(x) else float(x)

        return {
            "status": self.status.value,
            "message": self.message,
            "objective": num(self.objective_value),
            "objective_kind": self.objective.value,
            "objective_units": {
                "min_time": "s",
                "min_torque": "N^2 m^2 s",
                "min_energy": "J (positive mechanical work + regularisation)",
                "min_tracking": "pointing and torque integral / (w_torque duration)",
                "excitation": "condition number of the base regressor (unit columns)",
            }[self.objective.value],
            "path": self.path.value,
            "duration": num(self.duration),
            "solve_time_s": self.solve_time_s,
            "build_time_s": self.build_time_s,
            "iterations": self.iterations,
            "refinements": self.refinements,
            "nodes": self.nodes,
            "solver_status": self.ipopt_status,
            "binding_constraints": self.binding(),
            "limits": {
                s.key: {
                    "label": s.label,
                    "limit": s.limit,
                    "max_usage": s.max_usage,
                    "max_value": float(np.min(s.value))
                    if s.is_lower_bound
                    else float(np.max(s.value)),
                }
                for s in self.usage
            },
            "notes": list(self.notes),
            **({"tracking": self.tracking} if self.tracking is not None else {}),
        }
