"""The `limits` section: motor torque and speed limits, the torque-speed envelope and the
singularity margin. Their equations, and how the optimiser and the report use them, are in
agile_wrist.optimal.limits."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .schema import Section

DEFAULT_MIN_CONDITIONING = 0.02


@dataclass(frozen=True)
class LimitsConfig:
    """Per-motor limits, None where not given: |m10| <= torque [N m], |w10| <= speed [rad/s],
    the linear envelope |m10| <= stall_torque (1 - |w10| / no_load_speed); and the singularity
    margin min_conditioning (on the smaller of the wrist Jacobian's inverse condition number
    and each leg's serial measure)."""

    torque: np.ndarray | None = None
    speed: np.ndarray | None = None
    stall_torque: np.ndarray | None = None
    no_load_speed: np.ndarray | None = None
    min_conditioning: float = DEFAULT_MIN_CONDITIONING


def read_limits(sec: Section | None) -> LimitsConfig:
    if sec is None:
        return LimitsConfig()
    out = {}
    for key, unit in (
        ("torque", " [N m]"),
        ("speed", " [rad/s]"),
        ("stall_torque", " [N m]"),
        ("no_load_speed", " [rad/s]"),
    ):
        if sec.has(key):
            vec = sec.vector(key, 3, unit=unit)
            if np.any(vec <= 0) or np.any(vec > 1e6):
                raise sec.error(key, f"3 positive numbers of at most 1e6{unit}", vec.tolist())
            out[key] = vec
    sec.require_pair(
        "stall_torque",
        "stall_torque" in out,
        "no_load_speed",
        "no_load_speed" in out,
        "the torque-speed envelope needs both stall_torque and no_load_speed",
    )
    out["min_conditioning"] = sec.number(
        "min_conditioning", DEFAULT_MIN_CONDITIONING, minimum=0.0, maximum=1.0, strict_max=True
    )
    sec.finish()
    return LimitsConfig(**out)
