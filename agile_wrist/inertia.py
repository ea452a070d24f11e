"""Rigid-body inertial data and the default geometric inertia model of SPEC.md section 3.

All tensors are the inertia tensor proper (off-diagonal entries -integral(x y dm)), in kg m^2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Body:
    """Mass [kg], centre of mass `com` [m] and inertia tensor about the centre of mass
    `inertia` [kg m^2], both in the body's own frame (SPEC.md section 3)."""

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
    the point radius*start to radius*end (unit vectors, not antipodal), SPEC.md section 3.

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
