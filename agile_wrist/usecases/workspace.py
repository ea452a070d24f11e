"""`agile-wrist workspace`: conditioning, singularities, holding torque and acceleration from
rest over a cone of camera-axis tilts, azimuths and rolls."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import DEFAULT_CAMERA_AXIS, Config
from ..errors import ConfigError
from ..model import Model
from ..tools import MapQuantity, PointKind, WorkspaceMap, workspace_csv, workspace_map
from .base import CommandResult, Progress

MAX_MAP_POINTS = 200_000
DEFAULT_TILT_MAX_DEG = 60.0
DEFAULT_TILT_STEPS = 13
DEFAULT_AZIMUTH_STEPS = 36
DEFAULT_ROLL_DEG = (-30.0, 0.0, 30.0)


@dataclass(frozen=True, kw_only=True)
class WorkspaceResult(CommandResult):
    map: WorkspaceMap
    tilt_max_deg: float
    roll_deg: tuple[float, ...]
    min_conditioning: float | None = None  # the config's singularity margin
    torque_limit: tuple[float, ...] | None = None  # limits.torque [N m], per motor

    def level(self, quantity: MapQuantity) -> tuple[float, str] | None:
        """The config's own bound on a mapped quantity, with its legend: the singularity margin
        for the conditioning and serial maps, the smallest torque limit for the holding
        torque; None where the config gives none."""
        if quantity in (MapQuantity.CONDITIONING, MapQuantity.SERIAL) and self.min_conditioning:
            margin = self.min_conditioning
            return margin, f"singularity margin (limits.min_conditioning {margin:g})"
        if quantity is MapQuantity.STATIC_TORQUE and self.torque_limit is not None:
            limit = min(self.torque_limit)
            return limit, f"torque limit {limit:.3g} N m"
        return None

    def below_margin(self) -> np.ndarray:
        """Reachable orientations whose singularity margin (the smaller of the inverse
        condition number and the serial measure) is below limits.min_conditioning."""
        ws = self.map
        if not self.min_conditioning:
            return np.zeros(ws.reachable.shape, bool)
        margin = np.minimum(ws.conditioning, ws.serial)
        return ws.reachable & (margin < self.min_conditioning)

    def metrics(self) -> dict[str, float | None]:
        ws = self.map
        cond = ws.conditioning[ws.reachable]
        kinds = ws.kind()
        singular = (kinds == PointKind.SERIAL.value) | (kinds == PointKind.PARALLEL.value)
        return {
            "conditioning_min": cond.min() if cond.size else 0.0,
            "conditioning_mean": cond.mean() if cond.size else 0.0,
            "conditioning_median": float(np.median(cond)) if cond.size else 0.0,
            "singular_share": singular.mean(),
            "reachable_share": ws.reachable.mean(),
            "below_margin_share": self.below_margin().mean(),
        }

    def tables(self):
        return {"workspace.csv": workspace_csv(self.map)}


def run(
    config: Config,
    *,
    tilt_max_deg: float = DEFAULT_TILT_MAX_DEG,
    tilt_steps: int = DEFAULT_TILT_STEPS,
    azimuth_steps: int = DEFAULT_AZIMUTH_STEPS,
    roll_deg: tuple[float, ...] = DEFAULT_ROLL_DEG,
    model: Model | None = None,
    progress: Progress | None = None,
) -> WorkspaceResult:
    """The map; at most MAX_MAP_POINTS orientations (checked before any work)."""
    points = tilt_steps * azimuth_steps * len(roll_deg)
    if points > MAX_MAP_POINTS:
        raise ConfigError(
            "--tilt-steps",
            f"at most {MAX_MAP_POINTS:,} orientations (tilt x azimuth x roll steps)",
            points,
            message=f"{points:,} orientations would take about {points * 40e-6:.3g} s and "
            f"{points * 3e-3 / 1e3:.3g} GB; at most {MAX_MAP_POINTS:,} (fewer --tilt-steps, "
            "--azimuth-steps or --roll-deg)",
        )
    camera = config.task.camera_axis if config.task is not None else DEFAULT_CAMERA_AXIS
    tell = None if progress is None else (lambda done, total: progress(done, total, ""))
    ws = workspace_map(
        model or Model(config.robot),
        tilt_max=np.radians(tilt_max_deg),
        tilt_steps=tilt_steps,
        azimuth_steps=azimuth_steps,
        rolls=np.radians(roll_deg),
        camera_axis=camera,
        torque_limits=config.limits.torque,
        progress=tell,
    )
    return WorkspaceResult(
        source=str(config.source),
        map=ws,
        tilt_max_deg=tilt_max_deg,
        roll_deg=tuple(roll_deg),
        min_conditioning=config.limits.min_conditioning,
        torque_limit=None
        if config.limits.torque is None
        else tuple(float(x) for x in config.limits.torque),
    )
