"""The `robot` section: geometry, gravity and the bodies as the config gives them.

Bodies are kept as written (mass, and com + inertia or neither). Where com and inertia are
left out, the model derives them from the geometry (agile_wrist.model.inertia): a thin arc
for each link, a thin triangular plate for the platform.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from .schema import Section

LEG_NAMES = ("A", "B", "C")  # the keys of robot.legs and of motors; the model's leg order

# The paper's values: the default of every robot key.
PAPER_RADIUS = 0.074
PAPER_THETA = math.asin(1.0 / math.sqrt(3.0))
PAPER_DELTA = math.pi / 6
PAPER_BETA = math.pi / 2
PAPER_GAMMA = math.pi / 2
PAPER_AZIMUTHS = (0.0, 2 * math.pi / 3, -2 * math.pi / 3)
PAPER_LINK_MASS = 0.14
PAPER_PLATFORM_MASS = 0.7
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
# Generous physical ranges: a 10 m wrist is odd but legal, a 1e200 m one an input error.
MAX_RADIUS = 10.0  # [m]
MAX_MASS = 1e4  # [kg]
MAX_INERTIA = 1e6  # [kg m^2]
MAX_GRAVITY = 1e3  # [m/s^2]


@dataclass(frozen=True)
class BodyData:
    """A body as the config gives it: `mass` [kg]; `com` [m] and `inertia` [kg m^2] (the
    tensor about the centre of mass, in the body's own frame), or both None for the default
    geometric model."""

    mass: float
    com: np.ndarray | None = None
    inertia: np.ndarray | None = None

    @property
    def is_default(self) -> bool:
        return self.com is None


@dataclass(frozen=True)
class LegConfig:
    """One leg: azimuth alpha_X [rad], working mode (elbow sign of phi21 + delta, +1 or -1)
    and the data of its proximal (body 1) and distal (body 2) links, in link frames."""

    name: str
    azimuth: float
    elbow: int
    proximal: BodyData
    distal: BodyData


@dataclass(frozen=True)
class RobotConfig:
    """The wrist: geometry [m, rad], gravity [m/s^2, base frame], bodies."""

    radius: float
    theta: float
    delta: float
    beta: float
    gamma: float
    gravity: np.ndarray
    legs: tuple[LegConfig, LegConfig, LegConfig]
    platform: BodyData
    payload: BodyData | None = None


def inertia_problem(j: np.ndarray) -> str | None:
    """Why `j` is not a physical inertia tensor (symmetric, positive semi-definite, principal
    moments obeying the triangle inequality), or None where it is one."""
    scale = max(float(np.abs(j).max()), 1e-300)
    if np.abs(j - j.T).max() > 1e-9 * scale:
        return "a symmetric matrix"
    eig = np.linalg.eigvalsh(0.5 * (j + j.T))
    tol = 1e-9 * scale
    if eig[0] < -tol:
        return f"a positive semi-definite matrix (its smallest eigenvalue is {eig[0]:.3g})"
    if eig[0] + eig[1] < eig[2] - tol:
        return (
            "principal moments obeying the triangle inequality I1 + I2 >= I3 "
            f"(got {eig[0]:.3g}, {eig[1]:.3g}, {eig[2]:.3g}); CAD 'products of inertia' "
            "enter the tensor with a minus sign"
        )
    return None


def read_body(sec: Section, *, need_all: bool = False) -> BodyData:
    """mass [+ com + inertia]; a payload (`need_all`) needs all three."""
    mass = sec.number("mass", minimum=0.0, maximum=MAX_MASS, unit=" [kg]")
    sec.allow("com", "inertia")
    has_com, has_inertia = sec.has("com"), sec.has("inertia")
    if need_all and not (has_com and has_inertia):
        missing = "com" if not has_com else "inertia"
        raise sec.missing(
            missing,
            "mass, com and inertia together",
            f"a payload needs mass, com and inertia (no {missing} given)",
        )
    sec.require_pair(
        "com",
        has_com,
        "inertia",
        has_inertia,
        "give both, or neither for the default arc/plate model",
    )
    body = BodyData(mass)
    if has_com:
        com = sec.vector("com", 3, unit=" [m]")
        if np.abs(com).max() > MAX_RADIUS:
            raise sec.error("com", f"a centre of mass within {MAX_RADIUS:g} m of O", com)
        inertia = sec.matrix3("inertia")
        if np.abs(inertia).max() > MAX_INERTIA:
            raise sec.error("inertia", f"entries of at most {MAX_INERTIA:g} kg m^2", inertia)
        problem = inertia_problem(inertia)
        if problem:
            raise sec.error(
                "inertia", problem + " [kg m^2] about the centre of mass", inertia.tolist()
            )
        body = BodyData(mass, com, 0.5 * (inertia + inertia.T))
    sec.finish()
    return body


def read_robot(sec: Section) -> RobotConfig:
    radius = sec.number(
        "radius", PAPER_RADIUS, minimum=0.0, strict_min=True, maximum=MAX_RADIUS, unit=" [m]"
    )
    theta = sec.angle("theta", PAPER_THETA, minimum=-math.pi / 2, maximum=math.pi / 2, strict=True)
    delta = sec.angle("delta", PAPER_DELTA, minimum=-math.pi, maximum=math.pi)
    beta = sec.angle("beta", PAPER_BETA, minimum=0.0, maximum=math.pi, strict=True)
    gamma = sec.angle("gamma", PAPER_GAMMA, minimum=0.0, maximum=math.pi, strict=True)
    azimuths = sec.angle("leg_azimuths", np.array(PAPER_AZIMUTHS), n=3)
    gravity = sec.vector("gravity", 3, np.array(DEFAULT_GRAVITY), unit=" [m/s^2]")
    if np.linalg.norm(gravity) > MAX_GRAVITY:
        raise sec.error("gravity", f"a vector of at most {MAX_GRAVITY:g} m/s^2", gravity)

    def body(key, default_mass):
        s = sec.section(key)
        return BodyData(default_mass) if s is None else read_body(s)

    proximal = body("proximal", PAPER_LINK_MASS)
    distal = body("distal", PAPER_LINK_MASS)
    platform = body("platform", PAPER_PLATFORM_MASS)
    payload = None
    if sec.has("payload"):
        payload = read_body(sec.section("payload"), need_all=True)

    default_elbow = int(np.sign(delta))
    legs_sec = sec.section("legs")
    legs = []
    for i, name in enumerate(LEG_NAMES):
        leg_prox, leg_dist, elbow = proximal, distal, default_elbow
        leg_sec = legs_sec.section(name) if legs_sec is not None else None
        if leg_sec is not None:
            leg_sec.allow("proximal", "distal", "elbow")
            if leg_sec.has("proximal"):
                leg_prox = read_body(leg_sec.section("proximal"))
            if leg_sec.has("distal"):
                leg_dist = read_body(leg_sec.section("distal"))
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
            delta_key = "delta_deg" if sec.has("delta_deg") else "delta"
            raise ConfigError(
                f"{sec.key_path('legs')}.{name}.elbow",
                "1 or -1",
                None,
                sec.line_of(delta_key),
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
