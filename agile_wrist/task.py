"""The `task` and `solver` config sections of `agile-wrist optimize` (SPEC.md section 6).

task:   objective, path, start, goal, via, duration, camera_axis, rest, tilt_cone_deg
solver: nodes, max_iter, tol, check_factor, refinements, verbose
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from .errors import ConfigError
from .rotations import euler_from_matrix, euler_to_matrix, pointing_matrix
from .schema import Section


class Objective(Enum):
    MIN_TIME = "min_time"
    MIN_TORQUE = "min_torque"
    MIN_ENERGY = "min_energy"


class PathKind(Enum):
    FREE = "free"
    GEODESIC = "geodesic"


@dataclass(frozen=True)
class Target:
    """An orientation target: a full orientation (`alpha`, Euler angles of eq. (4)) or a camera
    pointing direction (`direction`, base frame, unit) with the roll about it free
    (`roll` None) or given [rad]; a pointing target with a roll has `alpha` set too."""

    alpha: np.ndarray | None = None
    direction: np.ndarray | None = None
    roll: float | None = None

    @property
    def is_full(self) -> bool:
        return self.alpha is not None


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


@dataclass(frozen=True)
class SolverConfig:
    nodes: int = 60
    max_iter: int = 1000
    tol: float = 1e-8
    check_factor: int = 8
    refinements: int = 4
    verbose: bool = False
    backoff: float = 2e-3
    compile: str = "auto"  # auto | true | false: NLP derivatives compiled to C


def _unit(sec: Section, key: str, default=None) -> np.ndarray:
    vec = sec.vector(key, 3, default, unit="")
    norm = float(np.linalg.norm(vec))
    if norm < 1e-12:
        raise sec.error(key, "a non-zero direction [x, y, z]", vec.tolist())
    return vec / norm


def _read_target(sec: Section, camera_axis: np.ndarray) -> Target:
    kinds = [k for k in ("euler", "euler_deg", "matrix", "point") if sec.has(k)]
    if len(kinds) != 1:
        raise ConfigError(
            sec.path,
            "exactly one of euler_deg, euler, matrix, point",
            sorted(sec.data),
            sec.line,
            source=sec.source,
            message="give exactly one of euler_deg / euler (Euler angles of "
            "eq. (4)), matrix (base -> platform) or point (camera "
            f"direction); got {', '.join(kinds) or 'none'}",
        )
    kind = kinds[0]
    if kind in ("euler", "euler_deg"):
        alpha = sec.angle("euler", n=3)
        sec.finish()
        return Target(alpha=alpha)
    if kind == "matrix":
        a = sec.matrix3("matrix")
        if np.abs(a @ a.T - np.eye(3)).max() > 1e-9 or np.linalg.det(a) < 0:
            raise sec.error(
                "matrix",
                "a rotation matrix (orthonormal, det +1), base -> platform coordinates",
                a.tolist(),
            )
        sec.finish()
        alpha = euler_from_matrix(a)
        if np.abs(euler_to_matrix(alpha) - a).max() > 1e-9:
            raise sec.error("matrix", "a rotation matrix", a.tolist())
        return Target(alpha=alpha)
    direction = _unit(sec, "point")
    roll = sec.angle("roll", None)
    sec.finish()
    alpha = None
    if roll is not None:
        try:
            alpha = euler_from_matrix(pointing_matrix(camera_axis, direction, roll))
        except ValueError:
            raise sec.error(
                "point",
                "a direction not opposite the camera axis when roll is "
                "given (the roll origin is then undefined)",
                direction.tolist(),
            ) from None
    return Target(alpha=alpha, direction=direction, roll=roll)


def read_task(sec: Section) -> TaskConfig:
    objective = Objective(sec.string("objective", choices=[o.value for o in Objective]))
    path = PathKind(sec.string("path", "free", choices=[p.value for p in PathKind]))
    camera_axis = _unit(sec, "camera_axis", np.array([0.0, 0.0, 1.0]))
    start_sec = sec.section("start")
    start = Target(alpha=np.zeros(3)) if start_sec is None else _read_target(start_sec, camera_axis)
    goal = _read_target(sec.section("goal", required=True), camera_axis)
    via = []
    if sec.has("via"):
        raw = sec.raw("via")
        if not isinstance(raw, list):
            raise sec.error("via", "a list of targets", raw)
        for i, item in enumerate(raw):
            via.append(
                _read_target(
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
    cone_axis = _unit(sec, "cone_axis", camera_axis)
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


def read_solver(sec: Section | None) -> SolverConfig:
    if sec is None:
        return SolverConfig()
    nodes = sec.integer("nodes", 60, minimum=4)
    max_iter = sec.integer("max_iter", 1000, minimum=1)
    tol = sec.number("tol", 1e-8, minimum=0.0, strict_min=True)
    check_factor = sec.integer("check_factor", 8, minimum=1)
    refinements = sec.integer("refinements", 4, minimum=0)
    backoff = sec.number("backoff", 2e-3, minimum=0.0, maximum=0.1)
    compile_ = sec.raw("compile", "auto")
    if compile_ not in ("auto", True, False):
        raise sec.error("compile", "auto, true or false", compile_)
    verbose = sec.raw("verbose", False)
    if not isinstance(verbose, bool):
        raise sec.error("verbose", "true or false", verbose)
    sec.finish()
    return SolverConfig(
        nodes, max_iter, tol, check_factor, refinements, verbose, backoff, str(compile_).lower()
    )
