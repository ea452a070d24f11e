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


def usage_series(
    torque,
    speed,
    margin,
    *,
    torque_limit=None,
    speed_limit=None,
    stall_torque=None,
    no_load_speed=None,
    min_conditioning: float = 0.0,
) -> list[LimitSeries]:
    """Usage of each motor limit for torques and speeds (N, 3) and of the singularity margin
    (N,). A limit array is (3,) per motor, None or NaN where a motor is not rated; the
    envelope is |torque| / stall + |speed| / no_load <= 1."""
    out = []
    tau, w = np.abs(np.asarray(torque)), np.abs(np.asarray(speed))

    def rated(values, i):
        return values is not None and np.isfinite(values[i])

    for i, leg in enumerate(LEG_NAMES):
        if rated(torque_limit, i):
            lim = float(torque_limit[i])
            out.append(
                LimitSeries(
                    f"torque_{leg}", f"motor {leg} torque", "N m", tau[:, i], lim, tau[:, i] / lim
                )
            )
        if rated(speed_limit, i):
            lim = float(speed_limit[i])
            out.append(
                LimitSeries(
                    f"speed_{leg}", f"motor {leg} speed", "rad/s", w[:, i], lim, w[:, i] / lim
                )
            )
        if rated(stall_torque, i):
            stall, nl = float(stall_torque[i]), float(no_load_speed[i])
            usage = (tau[:, i] + stall / nl * w[:, i]) / stall
            out.append(
                LimitSeries(
                    f"envelope_{leg}", f"motor {leg} torque-speed envelope", "", usage, 1.0, usage
                )
            )
    if min_conditioning > 0:
        with np.errstate(divide="ignore"):
            usage = np.where(margin > 0, min_conditioning / margin, np.inf)
        out.append(
            LimitSeries(
                "conditioning",
                "singularity margin (inverse condition number, serial measure)",
                "",
                np.asarray(margin),
                min_conditioning,
                usage,
            )
        )
    return out


def limit_series(
    traj: Trajectory,
    limits: LimitsConfig,
    *,
    camera_base=None,
    tilt_cone: float | None = None,
    cone_axis=None,
) -> list[LimitSeries]:
    """Usage of every limit of `limits` along `traj` (joint torques m10 and motor speeds),
    and of the tilt cone, given the camera axis in base coordinates per row."""
    out = usage_series(
        traj.tau,
        traj.motor_speed,
        traj.singularity_margin,
        torque_limit=limits.torque,
        speed_limit=limits.speed,
        stall_torque=limits.stall_torque,
        no_load_speed=limits.no_load_speed,
        min_conditioning=limits.min_conditioning,
    )
    if tilt_cone is not None and camera_base is not None:
        cosang = np.clip(np.asarray(camera_base) @ np.asarray(cone_axis), -1.0, 1.0)
        angle = np.arccos(cosang)
        out.append(
            LimitSeries("tilt", "camera tilt cone", "rad", angle, tilt_cone, angle / tilt_cone)
        )
    return out
