"""The identified robot as a config: the input config's mapping with the estimated bodies
and motors written in, accepted by every command as it is."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from ..config import LEG_NAMES, Config
from ..model import BODIES, body_from_vector
from .pipeline import Identification

N_BODY = 9


def body_mapping(body) -> dict:
    """A Body as a config's body entry: {mass, com, inertia} in plain numbers."""
    return {
        "mass": float(body.mass),
        "com": [float(x) for x in body.com],
        "inertia": [[float(x) for x in row] for row in body.inertia],
    }


def identified_bodies(result: Identification) -> dict:
    """Per body name, the estimated Body (the masses as the estimate kept them)."""
    return {
        name: body_from_vector(result.estimate[N_BODY * i : N_BODY * (i + 1)], result.masses[i])
        for i, name in enumerate(BODIES)
    }


def identified_motors(config: Config, result: Identification) -> dict:
    """Per leg, the motor entry: its resolved fields with the estimated rotor inertia and
    friction (armature / N^2, damping / N^2, Coulomb / N)."""
    out = {}
    motors = result.estimate[N_BODY * len(BODIES) :].reshape(3, 3)
    for i, leg in enumerate(LEG_NAMES):
        entry = config.motors.entries[i]
        fields = (
            {}
            if entry is None
            else {k: v for k, v in vars(entry).items() if v is not None and k != "name"}
        )
        n = float(fields.get("gear_ratio", 1.0))
        armature, damping, coulomb = motors[i]
        fields.update(
            gear_ratio=n,
            rotor_inertia=float(armature / n**2),
            viscous_friction=float(damping / n**2),
            coulomb_friction=float(coulomb / n),
        )
        out[leg] = {k: float(v) for k, v in fields.items()}
    return out


def identified_config(data: dict, config: Config, result: Identification) -> dict:
    """The config mapping `data` with robot.legs.X.proximal/distal and robot.platform (the
    platform with its payload, one body) written from the estimate, robot.payload folded in,
    the motors as resolved entries (no library needed), files made absolute, and
    simulate.plant dropped (it was merged over the config's robot and motors, which are now
    the identified ones)."""
    out = copy.deepcopy(_plain(data))
    bodies = identified_bodies(result)
    robot = out.setdefault("robot", {})
    legs = robot.setdefault("legs", {})
    for leg in LEG_NAMES:
        entry = legs.setdefault(leg, {})
        for part in ("proximal", "distal"):
            entry[part] = body_mapping(bodies[f"{part}_{leg}"])
    robot["platform"] = body_mapping(bodies["platform"])
    robot.pop("payload", None)
    for key in ("proximal", "distal"):
        robot.pop(key, None)  # every leg has its own now
    out["motors"] = identified_motors(config, result)
    base = Path(config.source).parent if config.source is not None else Path.cwd()
    for section in ("motion", "task"):
        sec = out.get(section)
        node = sec.get("target") if section == "task" and isinstance(sec, dict) else sec
        if isinstance(node, dict) and isinstance(node.get("file"), str):
            node["file"] = str((base / node["file"]).resolve())
    if isinstance(out.get("simulate"), dict):
        out["simulate"].pop("plant", None)
    return out


def _plain(value):
    """LineDicts and tuples as plain dicts and lists (what yaml.safe_dump writes)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value
