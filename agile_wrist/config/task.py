"""The `task` section of `agile-wrist optimize`: what to turn where, and how.

task: objective, path, start, goal, via, duration, camera_axis, rest, tilt_cone(_deg), cone_axis

Targets are kept as written; agile_wrist.optimal.targets turns them into orientations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from ..errors import ConfigError
from .schema import Section


class Objective(Enum):
    MIN_TIME = "min_time"
    MIN_TORQUE = "min_torque"
    MIN_ENERGY = "min_energy"


class PathKind(Enum):
    FREE = "free"
    GEODESIC = "geodesic"


class TargetKind(Enum):
    EULER = "euler"  # Euler angles alpha1..3 of the platform
    MATRIX = "matrix"  # the passive base -> platform matrix
    POINT = "point"  # a camera direction (base frame), roll free or given


@dataclass(frozen=True)
class Target:
    """An orientation target as the config gives it.

    EULER: `euler` [rad]; MATRIX: `matrix` (orthonormal, det +1); POINT: `direction` (unit,
    base frame) with `roll` [rad] about it, None where the roll is free. `key` and `line` say
    where the config wrote it, for messages."""

    kind: TargetKind
    euler: np.ndarray | None = None
    matrix: np.ndarray | None = None
    direction: np.ndarray | None = None
    roll: float | None = None
    key: str = ""
    line: int | None = None
    source: str | None = None

    @property
    def is_full(self) -> bool:
        """True where the target fixes the whole orientation (not a roll-free pointing)."""
        return self.kind is not TargetKind.POINT or self.roll is not None


@dataclass(frozen=True)
class TaskConfig:
    objective: Objective
    path: PathKind
    start: Target
    goal: Target
    via: tuple[Target, ...]
    duration: float | None
    camera_axis: np.ndarray
    rest: bool
    tilt_cone: float | None
    cone_axis: np.ndarray

    @property
    def targets(self) -> tuple[Target, ...]:
        """start, vias..., goal: the orientations the motion passes in order."""
        return (self.start, *self.via, self.goal)


HOME = Target(TargetKind.EULER, euler=np.zeros(3), key="task.start")
DEFAULT_CAMERA_AXIS = (0.0, 0.0, 1.0)


def unit_vector(sec: Section, key: str, default=None) -> np.ndarray:
    vec = sec.vector(key, 3, default, unit="")
    norm = float(np.linalg.norm(vec))
    if norm < 1e-12:
        raise sec.error(key, "a non-zero direction [x, y, z]", vec.tolist())
    return vec / norm


def read_target(sec: Section, camera_axis: np.ndarray) -> Target:
    kinds = [k for k in ("euler", "euler_deg", "matrix", "point") if sec.has(k)]
    if len(kinds) != 1:
        raise ConfigError(
            sec.path,
            "exactly one of euler_deg, euler, matrix, point",
            sorted(sec.data),
            sec.line,
            source=sec.source,
            message="give exactly one of euler_deg / euler (Euler angles of the platform), "
            "matrix (base -> platform) or point (camera "
            f"direction); got {', '.join(kinds) or 'none'}",
        )
    where = {"key": sec.path, "line": sec.line, "source": sec.source}
    kind = kinds[0]
    if kind in ("euler", "euler_deg"):
        alpha = sec.angle("euler", n=3)
        sec.finish()
        return Target(TargetKind.EULER, euler=alpha, **where)
    if kind == "matrix":
        a = sec.matrix3("matrix")
        if np.abs(a @ a.T - np.eye(3)).max() > 1e-9 or np.linalg.det(a) < 0:
            raise sec.error(
                "matrix",
                "a rotation matrix (orthonormal, det +1), base -> platform coordinates",
                a.tolist(),
            )
        sec.finish()
        return Target(TargetKind.MATRIX, matrix=a, **where)
    direction = unit_vector(sec, "point")
    roll = sec.angle("roll", None)
    sec.finish()
    # The roll is counted from the shortest rotation of the camera axis onto the direction,
    # which does not exist where the two are opposite.
    if roll is not None and np.linalg.norm(np.cross(camera_axis, direction)) < 1e-15:
        if camera_axis @ direction < 0:
            raise sec.error(
                "point",
                "a direction not opposite the camera axis when roll is "
                "given (the roll origin is then undefined)",
                direction.tolist(),
            )
    return Target(TargetKind.POINT, direction=direction, roll=roll, **where)


def read_task(sec: Section) -> TaskConfig:
    objective = Objective(sec.string("objective", choices=[o.value for o in Objective]))
    path = PathKind(sec.string("path", PathKind.FREE.value, choices=[p.value for p in PathKind]))
    camera_axis = unit_vector(sec, "camera_axis", np.array(DEFAULT_CAMERA_AXIS))
    start_sec = sec.section("start")
    start = HOME if start_sec is None else read_target(start_sec, camera_axis)
    goal = read_target(sec.section("goal", required=True), camera_axis)
    via = []
    if sec.has("via"):
        raw = sec.raw("via")
        if not isinstance(raw, list):
            raise sec.error("via", "a list of targets", raw)
        for i, item in enumerate(raw):
            via.append(
                read_target(
                    Section(
                        item,
                        f"{sec.key_path('via')}[{i}]",
                        line=sec.line_of("via"),
                        source=sec.source,
                    ),
                    camera_axis,
                )
            )
    duration = None
    if sec.has("duration"):
        duration = sec.number("duration", minimum=0.0, strict_min=True, unit=" [s]")
    elif objective is not Objective.MIN_TIME:
        raise ConfigError(
            sec.key_path("duration"),
            "a duration [s]",
            None,
            sec.line,
            source=sec.source,
            message=f"required key is missing: objective {objective.value} "
            "optimises over a fixed duration",
        )
    rest = sec.raw("rest", True)
    if not isinstance(rest, bool):
        raise sec.error("rest", "true or false", rest)
    tilt_cone = sec.angle("tilt_cone", None, minimum=0.0, maximum=math.pi, strict=True)
    cone_axis = unit_vector(sec, "cone_axis", camera_axis)
    sec.finish()
    if path is PathKind.GEODESIC and not rest:
        raise ConfigError(
            sec.key_path("rest"),
            "true with path: geodesic",
            rest,
            sec.line_of("rest"),
            source=sec.source,
            message="a geodesic path starts and ends at rest (rest: true)",
        )
    return TaskConfig(
        objective, path, start, goal, tuple(via), duration, camera_axis, rest, tilt_cone, cone_axis
    )
