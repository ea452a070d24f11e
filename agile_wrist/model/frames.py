"""Elementary passive rotations and the constant factors of the leg matrices, eq. (1)-(2).

Matrices are passive: a_{k,k-1} maps coordinates in frame k-1 to frame k, and a_k0 maps base
coordinates to frame k (docs/conventions.md).

Written with CasADi operations so the same code builds symbolic graphs (SX) and, applied to
floats, numeric matrices (DM; `np.asarray(..., float)` turns them into numpy arrays).
"""

from __future__ import annotations

import casadi as ca

U3 = ca.DM([0.0, 0.0, 1.0])


def rz(p):
    """Passive rotation about z: [[c, s, 0], [-s, c, 0], [0, 0, 1]] (old to turned coordinates)."""
    c, s = ca.cos(p), ca.sin(p)
    return ca.vertcat(ca.horzcat(c, s, 0), ca.horzcat(-s, c, 0), ca.horzcat(0, 0, 1))


def rz_cs(c, s):
    """rz from its cosine and sine."""
    return ca.vertcat(ca.horzcat(c, s, 0), ca.horzcat(-s, c, 0), ca.horzcat(0, 0, 1))


def ry(p):
    """Passive rotation about y: [[c, 0, -s], [0, 1, 0], [s, 0, c]]."""
    c, s = ca.cos(p), ca.sin(p)
    return ca.vertcat(ca.horzcat(c, 0, -s), ca.horzcat(0, 1, 0), ca.horzcat(s, 0, c))


def rx(p):
    """Passive rotation about x: [[1, 0, 0], [0, c, s], [0, -s, c]]."""
    c, s = ca.cos(p), ca.sin(p)
    return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, s), ca.horzcat(0, -s, c))


THETA_1 = ry(ca.pi / 2)  # eq. (1): [[0, 0, -1], [0, 1, 0], [1, 0, 0]]
THETA_2 = ca.DM(ca.diag(ca.DM([-1.0, -1.0, 1.0])))


def platform_rotation(alpha):
    """Eq. (4): a = a3 a2 a1, base -> platform coordinates (moving x, y, z Euler angles)."""
    return rz(alpha[2]) @ ry(alpha[1]) @ rx(alpha[0])


def leg_constants(theta: float, delta: float, beta: float, gamma: float, azimuth: float):
    """The constant right factors of eq. (1) for one leg, as DM 3x3:

    a10 = rz(phi10) c1, a21 = rz(phi21) c2, a32 = rz(phi32) c3 with
    c1 = theta_1 a_theta rz(alpha_X), c2 = rz(delta) ry(beta) theta_2, c3 = ry(gamma).
    """
    c1 = THETA_1 @ ry(theta) @ rz(azimuth)
    c2 = rz(delta) @ ry(beta) @ THETA_2
    c3 = ry(gamma)
    return ca.DM(c1), ca.DM(c2), ca.DM(c3)
