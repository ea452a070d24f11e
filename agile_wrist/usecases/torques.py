"""`agile-wrist torques`: the motor torques of the config's prescribed motion (eq. 17)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..config import Config
from ..model import Model, Trajectory, near_singular_warning, rms
from ..motion import sample_motion, trajectory_csv
from .base import CommandResult


@dataclass(frozen=True, kw_only=True)
class TorquesResult(CommandResult):
    trajectory: Trajectory
    elapsed_s: float  # the model's evaluation only
    leg_names: tuple[str, ...]
    torque_limits: tuple[float, float, float] | None
    speed_limits: tuple[float, float, float] | None

    def metrics(self) -> dict[str, float | None]:
        traj = self.trajectory
        peak = np.abs(traj.tau).max(axis=0)
        tau_rms = rms(traj.t, traj.tau)
        out: dict[str, float | None] = {f"peak_torque_{x}": peak[i] for i, x in enumerate("ABC")}
        out.update({f"rms_torque_{x}": tau_rms[i] for i, x in enumerate("ABC")})
        out["peak_torque_max"] = peak.max()
        out["min_margin"] = traj.singularity_margin.min()
        return out

    def tables(self):
        return {"torques.csv": trajectory_csv(self.trajectory)}


def run(config: Config, *, model: Model | None = None) -> TorquesResult:
    """Evaluate the config's `motion`; raises MotionError (time and leg) where a pose is
    unreachable or singular."""
    motion = sample_motion(config.motion)
    model = model or Model(config.robot)
    start = time.perf_counter()
    traj = model.evaluate(
        motion.t,
        motion.alpha,
        motion.dalpha,
        motion.ddalpha,
        min_conditioning=config.motion.min_conditioning,
    )
    return TorquesResult(
        source=str(config.source),
        trajectory=traj,
        elapsed_s=time.perf_counter() - start,
        leg_names=tuple(model.leg_names),
        torque_limits=config.limits.torque,
        speed_limits=config.limits.speed,
        warning=near_singular_warning(traj.t, traj.conditioning) or "",
    )
