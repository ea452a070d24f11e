"""Rigid-body inertial data, and the default geometric model of the bodies a config leaves out.

All tensors are the inertia tensor proper (off-diagonal entries -integral(x y dm)), in kg m^2.
Each body's data live in its own frame: a link's frame is a_k0 (origin O), the platform's (and
its payload's) the platform frame. Where the config gives a mass alone, each link is a thin
uniform arc of radius r, the shorter great-circle arc from the point r z_k to r z_(k+1)
(proximal: z1 to z2, distal: z2 to z3), and the platform a thin uniform triangular plate with
corners at the points r z3 of the three legs in the home pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import BodyData, RobotConfig
from .frames import leg_constants


@dataclass(frozen=True)
class Body:
    """Mass [kg], centre of mass `com` [m] and inertia tensor about the centre of mass
    `inertia` [kg m^2], both in the body's own frame."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def inertia_about_origin(self) -> np.ndarray:
        """Inertia tensor about the frame origin O (parallel-axis theorem), 3x3 [kg m^2]."""
        c = self.com
        return self.inertia + self.mass * (c @ c * np.eye(3) - np.outer(c, c))

    def first_moment(self) -> np.ndarray:
        """mass * com [kg m]."""
        return self.mass * self.com


def combine(bodies: list[Body]) -> Body:
    """One rigid body equivalent to several bodies sharing a frame."""
    mass = sum(b.mass for b in bodies)
    moment = sum((b.first_moment() for b in bodies), np.zeros(3))
    j_origin = sum((b.inertia_about_origin() for b in bodies), np.zeros((3, 3)))
    com = moment / mass if mass > 0 else np.zeros(3)
    j_com = j_origin - mass * (com @ com * np.eye(3) - np.outer(com, com))
    return Body(mass, com, j_com)


def _body_from_second_moment(mass: float, com: np.ndarray, second: np.ndarray) -> Body:
    """Body from its second moment S = integral(p p^T dm) about O: J_O = tr(S) I - S."""
    j_origin = np.trace(second) * np.eye(3) - second
    j_com = j_origin - mass * (com @ com * np.eye(3) - np.outer(com, com))
    return Body(mass, com, 0.5 * (j_com + j_com.T))


def circular_arc(mass: float, radius: float, start: np.ndarray, end: np.ndarray) -> Body:
    """Thin uniform arc of a circle of `radius` centred on O, the shorter great-circle arc from
    the point radius*start to radius*end (unit vectors, not antipodal).

    With e1 = start, e2 the unit vector towards `end` normal to e1 and span phi:
    p(s) = r (cos s e1 + sin s e2), s in [0, phi]; com = r/phi (sin phi e1 + (1 - cos phi) e2).
    """
    start = np.asarray(start, float) / np.linalg.norm(start)
    end = np.asarray(end, float) / np.linalg.norm(end)
    cos_phi = float(np.clip(start @ end, -1.0, 1.0))
    normal = end - cos_phi * start
    sin_phi = float(np.linalg.norm(normal))
    if sin_phi < 1e-12 and cos_phi > 0:  # zero-length arc: a point mass at radius*start
        com = radius * start
        return Body(mass, com, np.zeros((3, 3)))
    if sin_phi < 1e-12:
        raise ValueError("arc end points are antipodal: the shorter arc is not defined")
    e1, e2 = start, normal / sin_phi
    phi = float(np.arctan2(sin_phi, cos_phi))
    com = radius / phi * (np.sin(phi) * e1 + (1.0 - np.cos(phi)) * e2)
    icc = phi / 2 + np.sin(2 * phi) / 4
    iss = phi / 2 - np.sin(2 * phi) / 4
    ics = np.sin(phi) ** 2 / 2
    second = (
        mass
        * radius**2
        / phi
        * (
            icc * np.outer(e1, e1)
            + iss * np.outer(e2, e2)
            + ics * (np.outer(e1, e2) + np.outer(e2, e1))
        )
    )
    return _body_from_second_moment(mass, com, second)


def triangular_plate(mass: float, vertices: np.ndarray) -> Body:
    """Thin uniform triangular plate with the three rows of `vertices` [m] as corners.

    For a uniform triangle E[p p^T] = (sum_i v_i v_i^T + s s^T) / 12 with s = sum_i v_i.
    """
    v = np.asarray(vertices, float)
    s = v.sum(axis=0)
    second = mass / 12.0 * (v.T @ v + np.outer(s, s))
    return _body_from_second_moment(mass, s / 3.0, second)


@dataclass(frozen=True)
class RobotBodies:
    """Every body of a robot with its inertial data resolved: per leg (proximal, distal) in
    link frames, the platform and the payload (or None) in the platform frame."""

    links: tuple[tuple[Body, Body], ...]
    platform: Body
    payload: Body | None

    def platform_with_payload(self) -> Body:
        """The platform and its payload as one rigid body."""
        return combine([self.platform] + ([self.payload] if self.payload is not None else []))


def robot_bodies(robot: RobotConfig) -> RobotBodies:
    """The bodies of `robot`, each one given by mass alone built from the geometry: the
    proximal and distal arcs, the platform plate (see the module docstring)."""
    r = robot.radius
    z_1 = np.array([0.0, 0.0, 1.0])
    z2_in_1 = np.array([-math.sin(robot.beta), 0.0, math.cos(robot.beta)])
    z3_in_2 = np.array([math.sin(robot.gamma), 0.0, math.cos(robot.gamma)])

    def plate(mass: float) -> Body:
        corners = []
        for leg in robot.legs:
            c1, c2, c3 = leg_constants(
                robot.theta, robot.delta, robot.beta, robot.gamma, leg.azimuth
            )
            a30_home = np.asarray(c3 @ c2 @ c1, float)
            corners.append(r * a30_home[2, :])  # r z3 at home, where base = platform frame
        return triangular_plate(mass, np.array(corners))

    def resolve(data: BodyData, default) -> Body:
        if data.is_default:
            return default(data.mass)
        return Body(data.mass, data.com, data.inertia)

    links = tuple(
        (
            resolve(leg.proximal, lambda m: circular_arc(m, r, z_1, z2_in_1)),
            resolve(leg.distal, lambda m: circular_arc(m, r, z_1, z3_in_2)),
        )
        for leg in robot.legs
    )
    payload = None if robot.payload is None else resolve(robot.payload, None)
    return RobotBodies(links, resolve(robot.platform, plate), payload)
