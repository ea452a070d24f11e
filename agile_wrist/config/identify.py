"""The `identify` section of `agile-wrist identify`: which bodies and motor terms the logs
estimate, the filter's cut-off, and the weight of the prior (the config's own values) on the
directions the logs leave free."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .robot import LEG_NAMES
from .schema import Section

BODY_NAMES = tuple(f"{part}_{leg}" for leg in LEG_NAMES for part in ("proximal", "distal")) + (
    "platform",
)
MOTOR_TERMS = ("armature", "damping", "coulomb")
DEFAULT_CUTOFF_HZ = 20.0  # the low-pass of a log with measurement noise
AUTO = "auto"  # cutoff_hz: DEFAULT_CUTOFF_HZ where a log has noise, no filter where it has none
DEFAULT_PRIOR_WEIGHT = 1e-10


@dataclass(frozen=True)
class IdentifySettings:
    """bodies: the bodies estimated (the platform with its payload is one body); motor_terms:
    the motor terms estimated, for every motor; cutoff_hz: the zero-phase low-pass (None: no
    filter; "auto": 20 Hz for a log whose angles carry noise, none for one without, judged
    per log by identification.signals.needs_filter); prior_weight: the pull towards the
    config's values on the directions the logs leave free, relative to the data."""

    bodies: tuple[str, ...] = BODY_NAMES
    motor_terms: tuple[str, ...] = MOTOR_TERMS
    cutoff_hz: float | str | None = AUTO
    prior_weight: float = DEFAULT_PRIOR_WEIGHT

    def mask(self) -> np.ndarray:
        """Per parameter of the regressor's order (9 per body, then 3 per motor), whether it
        is estimated."""
        body = np.repeat([name in self.bodies for name in BODY_NAMES], 9)
        motor = np.tile([term in self.motor_terms for term in MOTOR_TERMS], 3)
        return np.concatenate([body, motor])


def _names(sec: Section, key: str, allowed: tuple[str, ...], default):
    if not sec.has(key):
        return default
    value = sec.raw(key)
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise sec.error(key, f"a list of names among {', '.join(allowed)}", value)
    for v in value:
        if v not in allowed:
            raise sec.error(key, f"names among {', '.join(allowed)}", v)
    return tuple(dict.fromkeys(value))


def read_identify(sec: Section | None) -> IdentifySettings | None:
    if sec is None:
        return None
    d = IdentifySettings()
    bodies = _names(sec, "bodies", BODY_NAMES, d.bodies)
    terms = _names(sec, "motor_terms", MOTOR_TERMS, d.motor_terms)
    cutoff: float | str | None = d.cutoff_hz
    if sec.has("cutoff_hz"):
        raw = sec.raw("cutoff_hz")
        if raw in ("none", None):
            cutoff = None
        elif raw == AUTO:
            cutoff = AUTO
        else:
            cutoff = sec.number(
                "cutoff_hz",
                minimum=0.0,
                strict_min=True,
                maximum=1e6,
                unit=" [Hz] (or none, or auto)",
            )
    weight = sec.number("prior_weight", d.prior_weight, minimum=0.0, maximum=1e6)
    sec.finish()
    return IdentifySettings(bodies, terms, cutoff, weight)
