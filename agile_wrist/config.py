"""Config files: validated, frozen, SI-unit objects (SPEC.md section 6).

raw YAML (yamlio) -> Section readers (schema) -> RobotConfig / MotionConfig / LimitsConfig
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import numpy as np

from . import geometry
from .errors import ConfigError
from .geometry import LEG_NAMES  # re-exported: config.LEG_NAMES is the usual import
from .inertia import Body, circular_arc, inertia_problem, triangular_plate
from .motors import MotorSet, read_motors
from .schema import Section
from .task import SolverConfig, TaskConfig, read_solver, read_task
from .yamlio import load_yaml

# Paper values (SPEC.md sections 1, 3 and 6): the defaults of every robot key.
PAPER_RADIUS = 0.074
PAPER_THETA = math.asin(1.0 / math.sqrt(3.0))
PAPER_DELTA = math.pi / 6
PAPER_BETA = math.pi / 2
PAPER_GAMMA = math.pi / 2
PAPER_AZIMUTHS = (0.0, 2 * math.pi / 3, -2 * math.pi / 3)
PAPER_LINK_MASS = 0.14
PAPER_PLATFORM_MASS = 0.7
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)


@dataclass(frozen=True)
class LegConfig:
    """One leg: azimuth alpha_X [rad], working mode (elbow sign of phi21 + delta, +1 or -1)
    and the inertial data of its proximal (body 1) and distal (body 2) links, in link frames."""

    name: str
    azimuth: float
    elbow: int
    proximal: Body
    distal: Body


@dataclass(frozen=True)
class RobotConfig:
    """The wrist: geometry [m, rad], gravity [m/s^2, base frame], bodies (SPEC.md section 3)."""

    radius: float
    theta: float
    delta: float
    beta: float
    gamma: float
    gravity: np.ndarray
    legs: tuple[LegConfig, LegConfig, LegConfig]
    platform: Body
    payload: Body | None = None


class MotionLaw(Enum):
    COSINE = "cosine"
    TABLE = "table"


@dataclass(frozen=True)
class MotionConfig:
    """A prescribed platform motion.

    cosine, eq. (3): alpha_l(t) = offset_l + amplitude_l (1 - cos(2 pi t / period)),
    sampled at `samples` instants from 0 to `duration`, both included.
    table: `t, alpha1..3` (+ optional `dalpha1..3`, `ddalpha1..3`) from a CSV file; without the
    derivative columns they come from a not-a-knot cubic spline; `samples` resamples uniformly.
    """

    law: MotionLaw
    amplitude: np.ndarray = field(default_factory=lambda: np.zeros(3))
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    period: float = 3.0
    duration: float = 3.0
    samples: int | None = 301
    file: Path | None = None
    min_conditioning: float = 1e-3


DEFAULT_MIN_CONDITIONING = 0.02


@dataclass(frozen=True)
class LimitsConfig:
    """Per-motor limits, None where not given: |m10| <= torque [N m], |w10| <= speed [rad/s],
    the linear envelope |m10| <= stall_torque (1 - |w10| / no_load_speed); and the singularity
    margin: the wrist Jacobian's inverse condition number stays >= min_conditioning."""

    torque: np.ndarray | None = None
    speed: np.ndarray | None = None
    stall_torque: np.ndarray | None = None
    no_load_speed: np.ndarray | None = None
    min_conditioning: float = DEFAULT_MIN_CONDITIONING


@dataclass(frozen=True)
class Config:
    robot: RobotConfig
    motion: MotionConfig | None
    limits: LimitsConfig
    source: Path | None = None
    task: TaskConfig | None = None
    solver: SolverConfig = field(default_factory=SolverConfig)
    motors: MotorSet = field(default_factory=MotorSet)


# --------------------------------------------------------------------------------------------
def _read_body(sec: Section, *, default_body, need_all: bool = False) -> Body:
    """mass [+ com + inertia]; where com/inertia are left out, `default_body(mass)` (SPEC 3)."""
    mass = sec.number("mass", minimum=0.0, unit=" [kg]")
    has_com, has_inertia = sec.has("com"), sec.has("inertia")
    if need_all and not (has_com and has_inertia):
        missing = "com" if not has_com else "inertia"
        raise ConfigError(
            sec.key_path(missing),
            "mass, com and inertia together",
            None,
            sec.line,
            source=sec.source,
            message=f"required key is missing: a payload needs mass, com and "
            f"inertia (no {missing} given)",
        )
    sec.require_pair(
        "com",
        has_com,
        "inertia",
        has_inertia,
        "give both, or neither for the default arc/plate model",
    )
    if has_com:
        com = sec.vector("com", 3, unit=" [m]")
        inertia = sec.matrix3("inertia")
        problem = inertia_problem(inertia)
        if problem:
            raise sec.error(
                "inertia", problem + " [kg m^2] about the centre of mass", inertia.tolist()
            )
        body = Body(mass, com, 0.5 * (inertia + inertia.T))
    else:
        body = default_body(mass)
    sec.finish()
    return body


def _read_robot(sec: Section) -> RobotConfig:
    radius = sec.number("radius", PAPER_RADIUS, minimum=0.0, strict_min=True, unit=" [m]")
    theta = sec.angle("theta", PAPER_THETA, minimum=-math.pi / 2, maximum=math.pi / 2, strict=True)
    delta = sec.angle("delta", PAPER_DELTA, minimum=-math.pi, maximum=math.pi)
    beta = sec.angle("beta", PAPER_BETA, minimum=0.0, maximum=math.pi, strict=True)
    gamma = sec.angle("gamma", PAPER_GAMMA, minimum=0.0, maximum=math.pi, strict=True)
    azimuths = sec.angle("leg_azimuths", np.array(PAPER_AZIMUTHS), n=3)
    gravity = sec.vector("gravity", 3, np.array(DEFAULT_GRAVITY), unit=" [m/s^2]")

    # Default bodies (SPEC.md section 3): arcs in their link frames, plate in the platform frame.
    z_1 = np.array([0.0, 0.0, 1.0])
    z2_in_1 = np.array([-math.sin(beta), 0.0, math.cos(beta)])
    z3_in_2 = np.array([math.sin(gamma), 0.0, math.cos(gamma)])

    def proximal_arc(m):
        return circular_arc(m, radius, z_1, z2_in_1)

    def distal_arc(m):
        return circular_arc(m, radius, z_1, z3_in_2)

    def plate(m):
        corners = []
        for az in azimuths:
            c1, c2, c3 = geometry.leg_constants(theta, delta, beta, gamma, float(az))
            a30_home = np.asarray(c3 @ c2 @ c1, float)
            corners.append(radius * a30_home[2, :])  # r z3 at home, base = platform frame
        return triangular_plate(m, np.array(corners))

    def body(key, default_mass, maker, need_all=False):
        s = sec.section(key, required=need_all)
        if s is None:
            return maker(default_mass)
        return _read_body(s, default_body=maker, need_all=need_all)

    proximal = body("proximal", PAPER_LINK_MASS, proximal_arc)
    distal = body("distal", PAPER_LINK_MASS, distal_arc)
    platform = body("platform", PAPER_PLATFORM_MASS, plate)
    payload = None
    if sec.has("payload"):
        payload = _read_body(sec.section("payload"), default_body=None, need_all=True)

    default_elbow = int(np.sign(delta))
    legs_sec = sec.section("legs")
    legs = []
    for i, name in enumerate(LEG_NAMES):
        leg_prox, leg_dist, elbow = proximal, distal, default_elbow
        leg_sec = legs_sec.section(name) if legs_sec is not None else None
        if leg_sec is not None:
            if leg_sec.has("proximal"):
                leg_prox = _read_body(leg_sec.section("proximal"), default_body=proximal_arc)
            if leg_sec.has("distal"):
                leg_dist = _read_body(leg_sec.section("distal"), default_body=distal_arc)
            if leg_sec.has("elbow"):
                elbow = leg_sec.raw("elbow")
                if elbow not in (1, -1) or isinstance(elbow, bool):
                    raise leg_sec.error(
                        "elbow",
                        "1 or -1 (sign of the elbow angle phi21 + delta of the working mode)",
                        elbow,
                    )
            leg_sec.finish()
        if elbow == 0:
            where = legs_sec.key_path(name) if legs_sec is not None else sec.key_path("legs")
            raise ConfigError(
                where + ".elbow",
                "1 or -1",
                None,
                sec.line_of("delta"),
                source=sec.source,
                message="delta = 0 (Agile Eye layout): the home pose is a serial "
                "singularity, so name each leg's working mode with "
                f"robot.legs.{name}.elbow: 1 or -1",
            )
        legs.append(LegConfig(name, float(azimuths[i]), int(elbow), leg_prox, leg_dist))
    if legs_sec is not None:
        legs_sec.finish()
    sec.finish()
    return RobotConfig(radius, theta, delta, beta, gamma, gravity, tuple(legs), platform, payload)


def _read_motion(sec: Section, base_dir: Path) -> MotionConfig:
    law = MotionLaw(sec.string("law", "cosine", choices=[m.value for m in MotionLaw]))
    min_cond = sec.number("min_conditioning", 1e-3, minimum=0.0, maximum=1.0)
    if law is MotionLaw.COSINE:
        amplitude = sec.angle("amplitude", n=3)
        offset = sec.angle("offset", np.zeros(3), n=3)
        period = sec.number("period", 3.0, minimum=0.0, strict_min=True, unit=" [s]")
        duration = sec.number("duration", period, minimum=0.0, strict_min=True, unit=" [s]")
        samples = sec.integer("samples", 301, minimum=2)
        sec.finish()
        return MotionConfig(
            law,
            amplitude=amplitude,
            offset=offset,
            period=period,
            duration=duration,
            samples=samples,
            min_conditioning=min_cond,
        )
    file_name = sec.string("file")
    path = Path(file_name)
    if not path.is_absolute():
        path = base_dir / path
    if not path.is_file():
        raise sec.error("file", "an existing CSV file (relative to the config's folder)", file_name)
    samples = sec.integer("samples", None, minimum=2) if sec.has("samples") else None
    sec.finish()
    return MotionConfig(law, file=path, samples=samples, min_conditioning=min_cond)


def _read_limits(sec: Section | None) -> LimitsConfig:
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
            if np.any(vec <= 0):
                raise sec.error(key, f"3 positive numbers{unit}", vec.tolist())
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


def parse_config(
    data: dict,
    *,
    source: Path | None = None,
    require_motion: bool = False,
    require_task: bool = False,
) -> Config:
    """Validate a config mapping (as loaded from YAML) into a frozen Config."""
    src = str(source) if source is not None else None
    top = Section(data, "", source=src)
    robot_sec = top.section("robot", required=True)
    robot = _read_robot(robot_sec)
    base_dir = source.parent if source is not None else Path.cwd()
    motion_sec = top.section("motion", required=require_motion)
    motion = _read_motion(motion_sec, base_dir) if motion_sec is not None else None
    limits = _read_limits(top.section("limits"))
    task_sec = top.section("task", required=require_task)
    task = read_task(task_sec) if task_sec is not None else None
    solver = read_solver(top.section("solver"))
    motors = read_motors(top.section("motors"), base_dir)
    top.finish()
    return Config(robot, motion, limits, source, task, solver, motors)


def load_config(
    path: str | Path, *, require_motion: bool = False, require_task: bool = False
) -> Config:
    """Read and validate a YAML config file; ConfigError names the key path and line."""
    path = Path(path)
    return parse_config(
        load_yaml(path), source=path, require_motion=require_motion, require_task=require_task
    )
