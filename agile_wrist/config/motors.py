"""Motor data: the `motors` config section and a motor library.

Every field of an entry is on the motor side (gear ratio N: the motor turns N times per turn
of the proximal link), and every rating (peak_torque, rated_torque, max_speed, stall_torque,
no_load_speed) is at the motor shaft. The law that turns them into torques is the model
room's `MotorLaw`. Without an entry for a motor, its torque is the joint torque m10 and its
ratings are the `limits` section's.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .robot import LEG_NAMES
from .schema import Section
from .yamlio import load_yaml

MOTOR_FIELDS = {
    "model": None,
    "gear_ratio": ("gear ratio N (motor turns per link turn)", 1.0),
    "rotor_inertia": ("rotor inertia [kg m^2]", 0.0),
    "viscous_friction": ("viscous friction b [N m s/rad], motor side", 0.0),
    "coulomb_friction": ("Coulomb friction [N m], motor side", 0.0),
    "peak_torque": ("peak torque [N m] at the motor shaft", None),
    "rated_torque": ("continuous (RMS) torque rating [N m]", None),
    "max_speed": ("maximum speed [rad/s] of the motor shaft", None),
    "stall_torque": ("stall torque [N m] of the linear torque-speed envelope", None),
    "no_load_speed": ("no-load speed [rad/s] of the linear torque-speed envelope", None),
    "torque_constant": (
        "torque constant [N m/A]: a logged current times it is the motor torque",
        None,
    ),
}


@dataclass(frozen=True)
class Motor:
    """One motor (all at the motor shaft; None where not rated)."""

    name: str | None = None
    gear_ratio: float = 1.0
    rotor_inertia: float = 0.0
    viscous_friction: float = 0.0
    coulomb_friction: float = 0.0
    peak_torque: float | None = None
    rated_torque: float | None = None
    max_speed: float | None = None
    stall_torque: float | None = None
    no_load_speed: float | None = None
    torque_constant: float | None = None  # [N m/A]

    @property
    def adds_dynamics(self) -> bool:
        return (
            self.gear_ratio != 1.0
            or self.rotor_inertia > 0
            or self.viscous_friction > 0
            or self.coulomb_friction > 0
        )


@dataclass(frozen=True)
class MotorSet:
    """Per-motor data; `entries[i]` None where the config has no motor data for that motor."""

    entries: tuple[Motor | None, Motor | None, Motor | None] = (None, None, None)

    @property
    def any(self) -> bool:
        return any(e is not None for e in self.entries)


def _entry(sec: Section, library: dict[str, dict]) -> tuple[dict, dict]:
    """(the fields of the entry's `model` in the library (with its name), the entry's own
    inline fields)."""
    model: dict[str, object] = {}
    sec.allow(*MOTOR_FIELDS)
    if sec.has("model"):
        name = sec.string("model")
        if name not in library:
            known = ", ".join(sorted(library)) or "none (no motors.library file given)"
            raise sec.error("model", f"a motor of the library ({known})", name)
        model = {**library[name], "name": name}
    inline: dict[str, object] = {}
    for key, spec in MOTOR_FIELDS.items():
        if spec is None or not sec.has(key):
            continue
        zero_ok = key in ("rotor_inertia", "viscous_friction", "coulomb_friction")
        inline[key] = sec.number(key, minimum=0.0, strict_min=not zero_ok, unit=f" ({spec[0]})")
    sec.finish()
    return model, inline


def _fields(sec: Section, library: dict[str, dict]) -> dict:
    """The fields an entry gives on its own: those of its `model`, then its inline ones."""
    model, inline = _entry(sec, library)
    return {**model, **inline}


def _motor(fields: dict, sec: Section) -> Motor:
    sec.require_pair(
        "stall_torque",
        "stall_torque" in fields,
        "no_load_speed",
        "no_load_speed" in fields,
        "the torque-speed envelope needs both stall_torque and no_load_speed",
    )
    return Motor(**fields)


def _read_library(path: Path) -> dict[str, dict]:
    data = load_yaml(path)
    top = Section(data, "", source=str(path))
    library = {}
    for name in list(data):
        sec = top.section(str(name))
        library[str(name)] = _fields(sec, {})
        _motor(library[str(name)], sec)  # validates the envelope pair
    top.finish()
    return library


def read_motors(sec: Section | None, base_dir: Path) -> MotorSet:
    """`motors: {library: FILE, default: {...}, A: {...}, B: {...}, C: {...}}`: each entry has
    inline fields and/or `model: NAME` from the library. A leg's motor is, each later layer
    over the earlier: its own `model` (else the default's), the default's inline fields, its
    own inline fields. A leg that names a model inherits nothing of the default's model."""
    if sec is None:
        return MotorSet()
    library: dict[str, dict] = {}
    if sec.has("library"):
        path = sec.existing_file(
            "library", base_dir, "an existing YAML file of motors (relative to the config's folder)"
        )
        library = _read_library(path)
    default_sec = sec.section("default")
    default_model, default_inline = (
        _entry(default_sec, library) if default_sec is not None else ({}, {})
    )
    entries = []
    for leg in LEG_NAMES:
        leg_sec = sec.section(leg)
        if leg_sec is None:
            fields = {**default_model, **default_inline}
            entries.append(None if default_sec is None else _motor(fields, default_sec))
            continue
        # a leg that names a model starts from that model, not from the default's
        leg_model, leg_inline = _entry(leg_sec, library)
        base = leg_model if leg_sec.has("model") else default_model
        entries.append(_motor({**base, **default_inline, **leg_inline}, leg_sec))
    sec.finish()
    return MotorSet(tuple(entries))


@dataclass(frozen=True)
class MotorRatings:
    """What the report checks for each motor (None where not rated)."""

    peak_torque: np.ndarray  # (3,) or nan
    rated_torque: np.ndarray
    max_speed: np.ndarray
    stall_torque: np.ndarray
    no_load_speed: np.ndarray


def ratings(motors: MotorSet, limits) -> MotorRatings:
    """Per motor: the motor entry's ratings, else the limits section's."""

    def pick(field, fallback):
        out = np.full(3, np.nan)
        for i, m in enumerate(motors.entries):
            value = getattr(m, field) if m is not None else None
            if value is None and fallback is not None:
                value = fallback[i]
            out[i] = np.nan if value is None else float(value)
        return out

    return MotorRatings(
        pick("peak_torque", limits.torque),
        pick("rated_torque", None),
        pick("max_speed", limits.speed),
        pick("stall_torque", limits.stall_torque),
        pick("no_load_speed", limits.no_load_speed),
    )
