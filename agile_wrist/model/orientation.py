"""Orientation helpers: Euler angles of eq. (4) <-> matrices, rotation vectors, pointing.

Conventions (docs/conventions.md): `a` is passive, base -> platform coordinates, a = a3 a2 a1;
its transpose Q = a^T is the active rotation (platform -> base, columns = platform axes in base
coordinates), Q = Rx(alpha1) Ry(alpha2) Rz(alpha3) with active elementary rotations.
The extraction functions use CasADi operations, so they serve floats and SX alike.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from .frames import platform_rotation


def euler_to_matrix(alpha) -> np.ndarray:
    """Passive base -> platform matrix a of eq. (4), as a numpy array."""
    return np.asarray(platform_rotation(ca.DM(np.asarray(alpha, float))), float)


def matrix_to_euler(a):
    """Euler angles (alpha1, alpha2, alpha3) of a passive matrix a = a3 a2 a1.

    With Q = a^T = Rx(alpha1) Ry(alpha2) Rz(alpha3): Q02 = sin(alpha2), Q00 = c2 c3,
    Q01 = -c2 s3, Q12 = -s1 c2, Q22 = c1 c2; alpha2 in [-pi/2, pi/2].
    """
    q = a.T
    alpha2 = ca.atan2(q[0, 2], ca.sqrt(q[0, 0] ** 2 + q[0, 1] ** 2))
    alpha3 = ca.atan2(-q[0, 1], q[0, 0])
    alpha1 = ca.atan2(-q[1, 2], q[2, 2])
    return ca.vertcat(alpha1, alpha2, alpha3)


def euler_from_matrix(a: np.ndarray) -> np.ndarray:
    """Numeric matrix_to_euler."""
    return np.asarray(matrix_to_euler(ca.DM(a)), float).ravel()


def axis_angle_matrix(axis: np.ndarray, angle):
    """Active rotation by `angle` (float or CasADi expression) about the numeric unit `axis`:
    I + sin(angle) [n]x + (1 - cos(angle)) [n]x^2 (Rodrigues)."""
    k = ca.DM(skew_matrix(np.asarray(axis, float)))
    return ca.DM.eye(3) + ca.sin(angle) * k + (1 - ca.cos(angle)) * (k @ k)


def skew_matrix(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rotvec_to_matrix(v: np.ndarray) -> np.ndarray:
    """Active rotation exp([v]x) of a rotation vector, numeric."""
    v = np.asarray(v, float)
    theta = float(np.linalg.norm(v))
    if theta == 0.0:
        return np.eye(3)
    return np.asarray(axis_angle_matrix(v / theta, theta), float)


def matrix_to_rotvec(q: np.ndarray) -> np.ndarray:
    """Rotation vector of an active rotation matrix (log map), numeric, angle in [0, pi]."""
    q = np.asarray(q, float)
    cos_t = np.clip((np.trace(q) - 1) / 2, -1.0, 1.0)
    theta = float(np.arccos(cos_t))
    w = np.array([q[2, 1] - q[1, 2], q[0, 2] - q[2, 0], q[1, 0] - q[0, 1]])
    if theta < 1e-8:
        return 0.5 * w
    if np.pi - theta < 1e-6:  # near pi: axis from the symmetric part
        b = (q + np.eye(3)) / 2
        axis = b[:, int(np.argmax(np.diag(b)))]
        axis /= np.linalg.norm(axis)
        if w @ axis < 0:
            axis = -axis
        return theta * axis
    return theta / (2 * np.sin(theta)) * w


def shortest_rotation(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The active rotation of least angle taking unit vector u to unit vector v (not -u)."""
    u = np.asarray(u, float) / np.linalg.norm(u)
    v = np.asarray(v, float) / np.linalg.norm(v)
    axis = np.cross(u, v)
    s, c = np.linalg.norm(axis), float(u @ v)
    if s < 1e-15:
        if c > 0:
            return np.eye(3)
        raise ValueError("opposite directions: the shortest rotation is not unique")
    return rotvec_to_matrix(axis / s * np.arctan2(s, c))


def pointing_matrix(
    camera_axis: np.ndarray, direction: np.ndarray, roll: float, reference: np.ndarray | None = None
) -> np.ndarray:
    """Passive a of the platform pointing `camera_axis` (platform frame) along `direction`
    (base frame), rolled by `roll` about it: Q = Rot(direction, roll) Q_min, where Q_min takes
    the camera axis as it is in `reference` (an active Q, default identity: the home pose) to
    `direction` by the shortest rotation."""
    q_ref = np.eye(3) if reference is None else np.asarray(reference, float)
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    q_min = shortest_rotation(q_ref @ camera_axis, d) @ q_ref
    q = rotvec_to_matrix(d * roll) @ q_min
    return q.T


def orthonormal_complement(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors that complete unit d to an orthonormal basis."""
    d = np.asarray(d, float) / np.linalg.norm(d)
    helper = np.eye(3)[int(np.argmin(np.abs(d)))]
    u = np.cross(d, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(d, u)


def euler_to_matrices(alpha: np.ndarray) -> np.ndarray:
    """The passive matrices a = rz(alpha3) ry(alpha2) rx(alpha1) of eq. (4) for Euler angles
    (n, 3), as an array (n, 3, 3) (numpy, vectorised)."""
    alpha = np.atleast_2d(np.asarray(alpha, float))
    c, s = np.cos(alpha), np.sin(alpha)
    n = alpha.shape[0]
    one, zero = np.ones(n), np.zeros(n)

    def stack(rows):
        return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)

    rx = stack([[one, zero, zero], [zero, c[:, 0], s[:, 0]], [zero, -s[:, 0], c[:, 0]]])
    ry = stack([[c[:, 1], zero, -s[:, 1]], [zero, one, zero], [s[:, 1], zero, c[:, 1]]])
    rz = stack([[c[:, 2], s[:, 2], zero], [-s[:, 2], c[:, 2], zero], [zero, zero, one]])
    return rz @ ry @ rx


def angle_difference(a, b):
    """a - b wrapped to (-pi, pi], atan2(sin, cos) of the difference (exact to round-off
    where |a - b| < pi): the angle from b to a, for angles given as principal values. Numpy
    arrays or CasADi expressions."""
    d = a - b
    if isinstance(d, (ca.SX, ca.MX, ca.DM)):
        return ca.atan2(ca.sin(d), ca.cos(d))
    return np.arctan2(np.sin(d), np.cos(d))


def angle_between(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Angle [rad] between unit vectors (rows), 2 atan2(|u - v|, |u + v|): exact near 0."""
    return 2 * np.arctan2(np.linalg.norm(u - v, axis=1), np.linalg.norm(u + v, axis=1))


def rotation_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle [rad] of the rotation between orientations (n, 3, 3): |a - b|_F = 2 sqrt(2)
    sin(theta / 2), exact near 0 where the trace formula loses half the digits."""
    chord = np.linalg.norm(a - b, axis=(1, 2)) / (2 * math.sqrt(2))
    return 2 * np.arcsin(np.clip(chord, 0.0, 1.0))
