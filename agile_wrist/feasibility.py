"""Numeric re-check of limits along a sampled trajectory (no CasADi needed to read it).

Each limit becomes a usage series: value / limit for upper bounds (torque, speed, the
torque-speed envelope, tilt), limit / value for the singularity margin; a usage above 1 is a
violation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import LEG_NAMES, LimitsConfig
from .results import Trajectory


@dataclass(frozen=True)
class LimitSeries:
    key: str  # e.g. "torque_A", "speed_B", "envelope_C", "conditioning", "tilt"
    label: str  # e.g. "motor A torque"
    unit: str
    value: np.ndarray  # the checked quantity per row
    limit: float
    usage: np.ndarray  # <= 1 where the limit holds

    @property
    def max_usage(self) -> float:
        return float(np.max(self.usage))

    def violations(self, tolerance: float = 0.0) -> list[tuple[int, int]]:
        """Row index ranges [i0, i1] (inclusive) where usage > 1 + tolerance."""
        bad = self.usage > 1.0 + tolerance
        if not bad.any():
            return []
        edges = np.flatnonzero(np.diff(np.concatenate([[0], bad.view(np.int8), [0]])))
        return [(int(a), int(b) - 1) for a, b in zip(edges[0::2], edges[1::2], strict=True)]


def limit_series(
    traj: Trajectory,
    limits: LimitsConfig,
    *,
    camera_base=None,
    tilt_cone: float | None = None,
    cone_axis=None,
) -> list[LimitSeries]:
    """Usage of every limit of `limits` (and of the tilt cone, given the camera axis in base
    coordinates per row) along `traj`."""
    out = []
    tau, w = np.abs(traj.tau), np.abs(traj.motor_speed)
    for i, leg in enumerate(LEG_NAMES):
        if limits.torque is not None:
            lim = float(limits.torque[i])
            out.append(
                LimitSeries(
                    f"torque_{leg}", f"motor {leg} torque", "N m", tau[:, i], lim, tau[:, i] / lim
                )
            )
        if limits.speed is not None:
            lim = float(limits.speed[i])
            out.append(
                LimitSeries(
                    f"speed_{leg}", f"motor {leg} speed", "rad/s", w[:, i], lim, w[:, i] / lim
                )
            )
        if limits.stall_torque is not None:
            stall, nl = float(limits.stall_torque[i]), float(limits.no_load_speed[i])
            usage = (tau[:, i] + stall / nl * w[:, i]) / stall
            out.append(
                LimitSeries(
                    f"envelope_{leg}", f"motor {leg} torque-speed envelope", "", usage, 1.0, usage
                )
            )
    c = limits.min_conditioning
    if c > 0:
        with np.errstate(divide="ignore"):
            margin = traj.singularity_margin
            usage = np.where(margin > 0, c / margin, np.inf)
        out.append(
            LimitSeries(
                "conditioning",
                "singularity margin (inverse condition number, serial measure)",
                "",
                traj.singularity_margin,
                c,
                usage,
            )
        )
    if tilt_cone is not None and camera_base is not None:
        cosang = np.clip(np.asarray(camera_base) @ np.asarray(cone_axis), -1.0, 1.0)
        angle = np.arccos(cosang)
        out.append(
            LimitSeries("tilt", "camera tilt cone", "rad", angle, tilt_cone, angle / tilt_cone)
        )
    return out
