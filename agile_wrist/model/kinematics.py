"""Kinematics of one leg as CasADi expressions: eq. (1)-(2), (5)-(14) of the paper.

Every body rotates about the fixed centre O, so the joint centres A_k of the paper sit at O:
r_{k,k-1} = 0, v_k0 = 0 and gamma_k0 = 0 in eq. (9) and (14), and only the angular
quantities remain.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .frames import U3, rx, ry, rz_cs

E1 = ca.DM([1.0, 0.0, 0.0])
E2 = ca.DM([0.0, 1.0, 0.0])


def euler_rate_matrix(alpha):
    """E(alpha) with omega_platform (base coordinates) = E @ dalpha, right side of eq. (10).

    Columns: u1, a1^T u2, a1^T a2^T u3 (axes of the moving-axes rotations, base coordinates).
    """
    a1 = rx(alpha[0])
    a2 = ry(alpha[1])
    return ca.horzcat(E1, a1.T @ E2, a1.T @ a2.T @ U3)


def platform_motion(alpha, dalpha, ddalpha):
    """Platform angular velocity and acceleration in base coordinates, eq. (10) and (13).

    eps = E ddalpha + dE/dt dalpha, where the axis a1^T u2 turns with dalpha1 u1 and the axis
    a1^T a2^T u3 with dalpha1 u1 + dalpha2 a1^T u2.
    """
    e = euler_rate_matrix(alpha)
    ax1, ax2, ax3 = e[:, 0], e[:, 1], e[:, 2]
    omega = e @ dalpha
    eps = (
        e @ ddalpha
        + dalpha[0] * dalpha[1] * ca.cross(ax1, ax2)
        + dalpha[2] * ca.cross(dalpha[0] * ax1 + dalpha[1] * ax2, ax3)
    )
    return omega, eps


@dataclass
class LegKinematics:
    """Symbolic kinematics of one leg in its working mode (all CasADi SX).

    phi, dphi, ddphi: (phi10, phi21, phi32) and their rates [rad, rad/s, rad/s^2];
    a10, a21, a32: relative matrices of eq. (1); a30_home = a30(0);
    z1, z2, z3: joint axes in base coordinates (columns of the leg Jacobian of eq. (10));
    det: z1 . (z2 x z3), the leg Jacobian's determinant (0 at a serial singularity);
    reach: 1 - (C / sqrt(A^2 + B^2))^2 of the IK, < 0 where the leg cannot reach the pose;
    omega, eps: absolute angular velocity/acceleration of bodies 1, 2, 3 in their own frames,
    eq. (7)-(8) and (14); closure: a30(phi) - a30(0) a, eq. (5)-(6).
    """

    phi: ca.SX
    dphi: ca.SX
    ddphi: ca.SX
    a10: ca.SX
    a21: ca.SX
    a32: ca.SX
    a30_home: ca.DM
    z1: ca.SX
    z2: ca.SX
    z3: ca.SX
    det: ca.SX
    reach: ca.SX
    omega: list
    eps: list
    closure: ca.SX

    @property
    def a_k0(self):
        """Base -> link-frame matrices a10, a20, a30 (eq. 2)."""
        a20 = self.a21 @ self.a10
        return [self.a10, a20, self.a32 @ a20]


def leg_inverse_kinematics(c1, c2, c3, beta: float, gamma: float, elbow: int, a):
    """Closed-form inverse kinematics of one leg from the closure condition (5)-(6).

    z3 (base) = row 3 of a30(0) a. With w = c1 z3, the condition z2 . z3 = cos(gamma) reads
    A cos(phi10) + B sin(phi10) = C, A = -sin(beta) w1, B = -sin(beta) w2,
    C = cos(gamma) - cos(beta) w3, so phi10 = atan2(B, A) + s atan2(sqrt(D), C) with
    D = A^2 + B^2 - C^2, written as one atan2. The branch s = -elbow gives the elbow angle
    phi21 + delta the sign `elbow` (the working mode, docs/conventions.md); then phi21 puts z3
    in the x-z plane of frame 2 and phi32 is read off a32 = a30(0) a a20^T.
    Returns phi10, phi21, phi32, reach (= D / (A^2 + B^2)), a10, a21, a32.
    """
    a30_home = c3 @ c2 @ c1
    target = a30_home @ a  # a30 that closes the chain, eq. (5)
    z3 = target[2, :].T
    w = c1 @ z3
    sb, cb, cg = ca.sin(beta), ca.cos(beta), ca.cos(gamma)
    big_a = -sb * w[0]
    big_b = -sb * w[1]
    big_c = cg - cb * w[2]
    rho2 = big_a**2 + big_b**2
    disc = rho2 - big_c**2
    root = ca.sqrt(ca.fmax(disc, 0.0))
    s = -float(elbow)
    # cos and sin of each angle straight from the geometry (the angles themselves are only
    # outputs): |(x10, y10)| = rho2 exactly, and r32 is rz(phi32) itself
    x10, y10 = big_a * big_c - s * big_b * root, big_b * big_c + s * big_a * root
    a10 = rz_cs(x10 / rho2, y10 / rho2) @ c1
    v = c2 @ (a10 @ z3)
    norm21 = ca.sqrt(v[0] ** 2 + v[1] ** 2)
    a21 = rz_cs(v[0] / norm21, v[1] / norm21) @ c2
    r32 = target @ (a21 @ a10).T @ c3.T
    a32 = rz_cs(r32[0, 0], r32[0, 1]) @ c3
    phi10, phi21, phi32 = ca.atan2(y10, x10), ca.atan2(v[1], v[0]), ca.atan2(r32[0, 1], r32[0, 0])
    return phi10, phi21, phi32, disc / rho2, a10, a21, a32


def _solve_columns(z1, z2, z3, rhs):
    """x with [z1 z2 z3] x = rhs, by the adjugate (rows z2 x z3, z3 x z1, z1 x z2) / det."""
    det = ca.dot(z1, ca.cross(z2, z3))
    rows = ca.horzcat(ca.cross(z2, z3), ca.cross(z3, z1), ca.cross(z1, z2)).T
    return (rows @ rhs) / det, det


@dataclass(frozen=True)
class LegGeometry:
    """One leg as built: its constant rotations c1, c2, c3 (frames.leg_constants), the arcs
    beta, gamma of its links [rad] and its working mode (elbow +1 or -1)."""

    c1: ca.DM
    c2: ca.DM
    c3: ca.DM
    beta: float
    gamma: float
    elbow: int


def leg_kinematics(leg: LegGeometry, a, omega_p, eps_p) -> LegKinematics:
    """Positions, rates and accelerations of one leg for a platform motion (base coordinates):
    the platform's rotation `a`, angular velocity omega_p and acceleration eps_p.

    Rates from the connectivity relations (10): z1 w10 + z2 w21 + z3 w32 = omega_platform.
    Accelerations from (13), its time derivative:
    [z1 z2 z3] eps = eps_platform - w21 (w10 z1 x z2) - w32 ((w10 z1 + w21 z2) x z3),
    since each axis z_k turns with the body before it.
    """
    c1, c2, c3 = leg.c1, leg.c2, leg.c3
    phi10, phi21, phi32, reach, a10, a21, a32 = leg_inverse_kinematics(
        c1, c2, c3, leg.beta, leg.gamma, leg.elbow, a
    )
    a20 = a21 @ a10
    a30 = a32 @ a20
    z1, z2, z3 = a10[2, :].T, a20[2, :].T, a30[2, :].T
    dphi, det = _solve_columns(z1, z2, z3, omega_p)
    w10, w21, w32 = dphi[0], dphi[1], dphi[2]
    bias = w21 * ca.cross(w10 * z1, z2) + w32 * ca.cross(w10 * z1 + w21 * z2, z3)
    ddphi, _ = _solve_columns(z1, z2, z3, eps_p - bias)

    # Recursions (7)-(8) and (14) in body frames: omega_k0 = a_{k,k-1} omega_{k-1,0} + w u3,
    # eps_k0 = a_{k,k-1} eps_{k-1,0} + e u3 + w (a_{k,k-1} omega_{k-1,0}) x u3.
    omega, eps = [], []
    om_prev, ep_prev = ca.SX.zeros(3), ca.SX.zeros(3)
    for a_rel, w, e in ((a10, w10, ddphi[0]), (a21, w21, ddphi[1]), (a32, w32, ddphi[2])):
        om_carried = a_rel @ om_prev
        om = om_carried + w * U3
        ep = a_rel @ ep_prev + e * U3 + w * ca.cross(om_carried, U3)
        omega.append(om)
        eps.append(ep)
        om_prev, ep_prev = om, ep

    a30_home = c3 @ c2 @ c1
    closure = a30 - a30_home @ a
    return LegKinematics(
        ca.vertcat(phi10, phi21, phi32),
        dphi,
        ddphi,
        a10,
        a21,
        a32,
        a30_home,
        z1,
        z2,
        z3,
        det,
        reach,
        omega,
        eps,
        closure,
    )


def wrist_jacobian(legs: list[LegKinematics]):
    """K with motor rates w10 = K omega_platform (base coordinates), from eq. (10): row X is
    (z2 x z3) / (z1 . (z2 x z3)) of leg X, the first row of that leg's Jacobian inverse."""
    return ca.horzcat(*[ca.cross(leg.z2, leg.z3) / leg.det for leg in legs]).T


def inverse_3x3_rows(k):
    """Inverse of a 3x3 matrix with rows k0, k1, k2: columns (k1 x k2, k2 x k0, k0 x k1) / det."""
    r0, r1, r2 = k[0, :].T, k[1, :].T, k[2, :].T
    det = ca.dot(r0, ca.cross(r1, r2))
    return ca.horzcat(ca.cross(r1, r2), ca.cross(r2, r0), ca.cross(r0, r1)) / det
