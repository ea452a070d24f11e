"""The `task` section of `agile-wrist optimize`: what to turn where, and how.

task: objective, path, start, goal, via, duration, camera_axis, rest, tilt_cone(_deg), cone_axis

Targets are kept as written; agile_wrist.optimal.targets turns them into orientations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from .schema import Section

MAX_TARGET_FREQUENCY = 100.0  # [Hz]


class Objective(Enum):
    MIN_TIME = "min_time"
    MIN_TORQUE = "min_torque"
    MIN_ENERGY = "min_energy"
    MIN_TRACKING = "min_tracking"  # keep the camera on a moving target (task.target)
    EXCITATION = "excitation"  # a periodic motion that identification reads best


class TargetLaw(Enum):
    CONSTANT_RATE = "constant_rate"  # the direction turns about a fixed axis at a fixed rate
    SINUSOID = "sinusoid"  # about two axes normal to a centre direction, sinusoidally
    TABLE = "table"  # directions (or points) against time from a CSV file


class RollMode(Enum):
    FREE = "free"  # the roll about the camera axis is whatever the optimum makes it
    MIN_RATE = "min_rate"  # penalise the roll rate about the camera axis (weights.roll_rate)


# an excitation is played before the robot's model is known: this share of every limit and
# motor rating stays free for a robot as built that needs more torque than the config says
EXCITATION_MARGIN = 0.1


@dataclass(frozen=True)
class TargetMotion:
    """Where the camera must look against time (base frame, unit directions).

    CONSTANT_RATE: `start` turning about `axis` at `rate` [rad/s];
    SINUSOID: `center` tilted by amplitude_i sin(2 pi frequency_i t + phase_i) about two axes
    normal to it (amplitude [rad], frequency [Hz], phase [rad], two each);
    TABLE: `file` (t, x, y, z: directions or points seen from O, normalised)."""

    law: TargetLaw
    start: np.ndarray | None = None
    axis: np.ndarray | None = None
    rate: float = 0.0
    center: np.ndarray | None = None
    amplitude: np.ndarray | None = None
    frequency: np.ndarray | None = None
    phase: np.ndarray | None = None
    file: Path | None = None
    key: str = "task.target"


@dataclass(frozen=True)
class TrackingWeights:
    """The tracking objective: integral of pointing e^2 [rad^2] + torque sum (m10 / limit)^2
    + roll_rate (omega . camera)^2 [rad^2/s^2], each times its weight. Pointing 1e4 against
    torque 1e-5 tracks a reachable target to about 1e-5 deg: holding the camera against gravity
    costs torque, so the ratio sets the steady error (about 0.015 deg at 1e3)."""

    pointing: float = 1e4
    torque: float = 1e-5
    roll_rate: float = 1e-5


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
    target: TargetMotion | None = None
    roll: RollMode = RollMode.FREE
    weights: TrackingWeights = TrackingWeights()
    period: float | None = None  # excitation: the base period [s]
    harmonics: int = 5  # excitation: Fourier harmonics per Euler angle
    margin: float = 0.0  # excitation: the share of every limit and rating left free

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
    sec.allow("euler", "euler_deg", "matrix", "point", "roll", "roll_deg")
    kinds = [k for k in ("euler", "euler_deg", "matrix", "point") if sec.has(k)]
    if not kinds:  # a misspelt kind: say what is wanted, and which key is unknown
        try:
            sec.finish()
        except ConfigError as exc:
            raise ConfigError(
                exc.path,
                "exactly one of euler_deg, euler, matrix, point",
                None,
                exc.line,
                source=sec.source,
                message="give exactly one of euler_deg / euler, matrix or point; got none: "
                + str(exc).split(": ", 2)[-1],
            ) from None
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


def read_task(sec: Section, base_dir: Path | None = None) -> TaskConfig:
    objective = Objective(sec.string("objective", choices=[o.value for o in Objective]))
    path = PathKind(sec.string("path", PathKind.FREE.value, choices=[p.value for p in PathKind]))
    camera_axis = unit_vector(sec, "camera_axis", np.array(DEFAULT_CAMERA_AXIS))
    start_sec = sec.section("start")
    start = HOME if start_sec is None else read_target(start_sec, camera_axis)
    tracking = objective is Objective.MIN_TRACKING
    excitation = objective is Objective.EXCITATION
    base_dir = base_dir if base_dir is not None else Path.cwd()
    goal = HOME if (tracking or excitation) and not sec.has("goal") else None
    if goal is None:
        goal = read_target(sec.section("goal", required=True), camera_axis)
    via = _read_via(sec, camera_axis)
    duration, period, harmonics = _read_timing(sec, objective)
    target, roll, weights = None, RollMode.FREE, TrackingWeights()
    if tracking:
        target = read_target_motion(sec.section("target", required=True), base_dir)
        roll = RollMode(sec.string("roll", roll.value, choices=[r.value for r in RollMode]))
        weights = read_weights(sec.section("weights"))
    margin = (
        sec.number("margin", EXCITATION_MARGIN, minimum=0.0, maximum=0.5) if excitation else 0.0
    )
    rest = sec.raw("rest", True)
    if not isinstance(rest, bool):
        raise sec.error("rest", "true or false", rest)
    tilt_cone = sec.angle("tilt_cone", None, minimum=0.0, maximum=math.pi, strict=True)
    cone_axis = unit_vector(sec, "cone_axis", camera_axis)
    sec.finish()
    _check_combinations(sec, tracking, path, via, rest)
    return TaskConfig(
        objective,
        path,
        start,
        goal,
        tuple(via),
        duration,
        camera_axis,
        rest,
        tilt_cone,
        cone_axis,
        target,
        roll,
        weights,
        period,
        harmonics,
        margin,
    )


def _read_via(sec: Section, camera_axis) -> list[Target]:
    """task.via: a list of targets, each read as a start or goal is."""
    if not sec.has("via"):
        return []
    raw = sec.raw("via")
    if not isinstance(raw, list):
        raise sec.error("via", "a list of targets", raw)
    return [
        read_target(
            Section(
                item, f"{sec.key_path('via')}[{i}]", line=sec.line_of("via"), source=sec.source
            ),
            camera_axis,
        )
        for i, item in enumerate(raw)
    ]


def _read_timing(sec: Section, objective: Objective):
    """(duration, period, harmonics): an excitation's period is its duration; every objective
    but minimum time needs a duration."""
    if objective is Objective.EXCITATION:
        period = sec.number("period", minimum=0.0, strict_min=True, maximum=600.0, unit=" [s]")
        harmonics = sec.integer("harmonics", 5, minimum=1, maximum=20)
        return period, period, harmonics
    if sec.has("duration"):
        duration = sec.number("duration", minimum=0.0, strict_min=True, maximum=1e4, unit=" [s]")
        if duration < 1e-6:
            raise sec.error("duration", "a duration of at least 1e-6 s", duration)
        return duration, None, 5
    if objective is not Objective.MIN_TIME:
        raise sec.missing(
            "duration",
            "a duration [s]",
            f"objective {objective.value} optimises over a fixed duration",
        )
    return None, None, 5


def _check_combinations(sec: Section, tracking: bool, path: PathKind, via, rest: bool) -> None:
    """Keys valid alone that do not go together."""
    if tracking and path is PathKind.GEODESIC:
        raise sec.error(
            "path",
            "free with objective: min_tracking",
            path.value,
            message="a moving target is tracked on a free path (path: free)",
        )
    if tracking and via:
        raise sec.error(
            "via",
            "no via targets with objective: min_tracking",
            None,
            message="via targets have no place in tracking a moving target: remove task.via",
        )
    if path is PathKind.GEODESIC and not rest:
        raise sec.error(
            "rest",
            "true with path: geodesic",
            rest,
            message="a geodesic path starts and ends at rest (rest: true)",
        )


def read_weights(sec: Section | None) -> TrackingWeights:
    d = TrackingWeights()
    if sec is None:
        return d
    out = {
        key: sec.number(key, getattr(d, key), minimum=0.0)
        for key in ("pointing", "torque", "roll_rate")
    }
    sec.finish()
    if out["pointing"] <= 0:
        raise sec.error("pointing", "a number > 0 (the tracking objective)", out["pointing"])
    return TrackingWeights(**out)


def _direction(sec: Section, key: str) -> np.ndarray:
    """A direction given as {point: [x, y, z]} (a point seen from O), normalised."""
    sub = sec.section(key, required=True)
    direction = unit_vector(sub, "point")
    sub.finish()
    return direction


def read_target_motion(sec: Section, base_dir: Path) -> TargetMotion:
    law = TargetLaw(sec.string("law", choices=[x.value for x in TargetLaw]))
    key = sec.path
    if law is TargetLaw.CONSTANT_RATE:
        start = _direction(sec, "start")
        axis = unit_vector(sec, "axis", np.array([0.0, 0.0, 1.0]))
        rate = sec.angle("rate")
        sec.finish()
        return TargetMotion(law, start=start, axis=axis, rate=float(rate), key=key)
    if law is TargetLaw.SINUSOID:
        center = _direction(sec, "center")
        amplitude = sec.angle("amplitude", n=2)
        frequency = sec.vector("frequency", 2, unit=" [Hz]")
        if np.any(frequency < 0) or np.any(frequency > MAX_TARGET_FREQUENCY):
            raise sec.error(
                "frequency",
                f"2 numbers in [0, {MAX_TARGET_FREQUENCY:g}] Hz (a camera target moves slower)",
                frequency.tolist(),
            )
        phase = sec.angle("phase", np.zeros(2), n=2)
        sec.finish()
        return TargetMotion(
            law, center=center, amplitude=amplitude, frequency=frequency, phase=phase, key=key
        )
    path = sec.existing_file(
        "file", base_dir, "an existing CSV file (relative to the config's folder)"
    )
    sec.finish()
    return TargetMotion(law, file=path, key=key)
