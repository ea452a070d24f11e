"""`agile-wrist optimize`: the config's task solved under its limits (minimum time, torque,
energy or tracking error)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import Config, Objective
from ..model import Model
from ..motion import trajectory_csv
from ..optimal import OptimizationResult, SolveStatus
from ..optimal import optimize as solve
from .base import CommandResult, Progress

_STATUS = {SolveStatus.SOLVED: "ok", SolveStatus.INFEASIBLE: "infeasible"}


@dataclass(frozen=True, kw_only=True)
class OptimizeResult(CommandResult):
    json_name = "solution.json"

    solution: OptimizationResult
    camera_path: np.ndarray | None  # the camera axis along the trajectory, (N, 3)
    leg_names: tuple[str, ...]
    torque_limits: tuple[float, float, float] | None
    speed_limits: tuple[float, float, float] | None
    tilt_cone: tuple[float, np.ndarray] | None = None  # (half angle [rad], axis): task.tilt_cone

    def metrics(self) -> dict[str, float | None]:
        s = self.solution
        out = {
            "objective": s.objective_value,
            "duration": s.duration,
            "solve_time_s": s.solve_time_s,
            "iterations": s.iterations,
        }
        if s.trajectory is not None:
            out["peak_torque_max"] = np.abs(s.trajectory.tau).max()
            out["min_margin"] = s.trajectory.singularity_margin.min()
        return out

    def to_json(self) -> dict:
        return {**self.solution.to_json(), "config": self.source}

    def tables(self):
        s = self.solution
        if s.trajectory is None:
            return {}
        extra = {}
        if s.target is not None:
            extra = {f"target_{c}": s.target[:, i] for i, c in enumerate("xyz")}
            extra["pointing_error_deg"] = np.degrees(s.pointing_error)
        return {"trajectory.csv": trajectory_csv(s.trajectory, extra)}


def run(
    config: Config, *, model: Model | None = None, progress: Progress | None = None
) -> OptimizeResult:
    """Solve `config.task`; never raises for a task without solution (the status says)."""
    model = model or Model(config.robot)
    most = config.solver.refinements + 1
    done = [0]

    def note(message: str) -> None:
        if progress is not None:
            progress(done[0], most, message)

    def rounds(d: int, total: int) -> None:
        done[0] = d
        if progress is not None:
            progress(d, total, "")

    if progress is not None and config.task.objective is not Objective.MIN_TRACKING:
        progress(0, most, "")  # the refinement loop: at most this many solves
    if config.task.objective is Objective.EXCITATION:
        from ..identification import design_excitation

        solution = design_excitation(config, progress=note)
    else:
        solution = solve(model, config, progress=note, rounds=rounds)
    status = _STATUS.get(solution.status, "error")
    failure = f"no solution: {solution.message}" if not solution.ok else ""
    tracking = solution.tracking
    if solution.ok and tracking is not None and tracking.get("exceeded"):
        status = "infeasible"
        failure = (
            f"the pointing error exceeds tracking.max_pointing_error_deg "
            f"{tracking['max_pointing_error_bound_deg']:g} deg: {solution.message}"
        )
    traj = solution.trajectory
    camera = None if traj is None else model.camera_path(traj.alpha, config.task.camera_axis)
    return OptimizeResult(
        source=str(config.source),
        status=status,
        message=solution.message,
        failure=failure,
        solution=solution,
        camera_path=camera,
        leg_names=tuple(model.leg_names),
        torque_limits=config.limits.torque,
        speed_limits=config.limits.speed,
        tilt_cone=None
        if config.task.tilt_cone is None
        else (config.task.tilt_cone, np.asarray(config.task.cone_axis, float)),
    )
