"""Inverse dynamics by virtual power, eq. (12), (15)-(16) of the paper, and the energy.

All bodies rotate about O, where the link frames have their origins, so the linear
acceleration gamma_k0 of eq. (14) vanishes and the force terms F_k of eq. (16) never enter a
moment about O: they are left out.
"""

from __future__ import annotations

import casadi as ca

from .kinematics import LegKinematics, inverse_3x3_rows, wrist_jacobian


def body_moment(j_origin, first_moment, omega, eps, gravity_frame):
    """M_k0 of eq. (16) about O, in the body frame [N m]:

    J_O eps + omega x (J_O omega) - (m r_C) x g, where J_O is the inertia tensor about O and
    m r_C x g is the moment m*_k of the weight (the only applied load f*_k, m*_k here).
    """
    return (
        j_origin @ eps + ca.cross(omega, j_origin @ omega) - ca.cross(first_moment, gravity_frame)
    )


def leg_moments(leg: LegKinematics, link_data, gravity_base, platform_data=None):
    """Recursion (16) for M_3, M_2, M_1 of one leg: M_k = M_k0 + a_{k+1,k}^T M_{k+1}.

    link_data: [(J_O, m r_C) of body 1, (J_O, m r_C) of body 2] in link frames;
    platform_data: (J_O, m r_C) of the platform in this leg's frame 3, or None (the platform
    is counted in one leg only). Returns u3^T M_k for k = 1, 2, 3 as a 3-vector.
    """
    a_k0 = leg.a_k0
    m3 = ca.SX.zeros(3)
    if platform_data is not None:
        m3 = body_moment(*platform_data, leg.omega[2], leg.eps[2], a_k0[2] @ gravity_base)
    m2 = (
        body_moment(*link_data[1], leg.omega[1], leg.eps[1], a_k0[1] @ gravity_base)
        + leg.a32.T @ m3
    )
    m1 = (
        body_moment(*link_data[0], leg.omega[0], leg.eps[0], a_k0[0] @ gravity_base)
        + leg.a21.T @ m2
    )
    return ca.vertcat(m1[2], m2[2], m3[2])


def virtual_velocities(legs: list[LegKinematics]):
    """Eq. (12): virtual joint rates of every leg for a unit virtual rate of each motor.

    The platform's virtual angular velocity for motor X alone is column X of K^-1 (K the wrist
    Jacobian, w10 = K omega); leg Y's joint rates follow from its Jacobian. Returns, per leg,
    the 3x3 matrix V_Y with V_Y[j, X] = virtual rate of joint j of leg Y for motor X.
    """
    k_inv = inverse_3x3_rows(wrist_jacobian(legs))
    out = []
    for leg in legs:
        rows = (
            ca.horzcat(
                ca.cross(leg.z2, leg.z3), ca.cross(leg.z3, leg.z1), ca.cross(leg.z1, leg.z2)
            ).T
            / leg.det
        )
        out.append(rows @ k_inv)
    return out


def motor_torques(legs, link_data, platform_data, gravity_base):
    """Eq. (15): m10_X = sum over legs Y and joints j of (virtual rate of j) u3^T M_j^Y [N m].

    For motor X the virtual rates of the other motors are zero and its own is one, so the
    joint-1 terms of legs Y != X drop out, as in the paper's formula.
    """
    v = virtual_velocities(legs)
    tau = ca.SX.zeros(3)
    for i, leg in enumerate(legs):
        g = leg_moments(leg, link_data[i], gravity_base, platform_data if i == 0 else None)
        tau += v[i].T @ g
    return tau


def energies(legs, link_data, platform_data, gravity_base):
    """Kinetic energy sum 1/2 omega^T J_O omega and potential energy -sum m g . r_C [J]."""
    kinetic = 0
    potential = 0
    for i, leg in enumerate(legs):
        data = list(link_data[i]) + ([platform_data] if i == 0 else [])
        for k, (j_origin, first_moment) in enumerate(data):
            omega = leg.omega[k]
            kinetic += 0.5 * ca.dot(omega, j_origin @ omega)
            potential -= ca.dot(leg.a_k0[k] @ gravity_base, first_moment)
    return kinetic, potential
