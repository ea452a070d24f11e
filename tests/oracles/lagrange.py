"""An independent formulation of the wrist for the tests: Lagrange's equations from the energy.

Nothing here calls the package's kinematics or dynamics. The legs are solved with vector
algebra instead of the closed-form angles: z2 is the intersection of the cone of half-angle
beta about z1 with the cone of half-angle gamma about z3; the link frames are built from the
axes; angular velocities come from differentiating the rotation matrices
(omega~ = -dR/dt R^T for a passive R); the torques from
d/dt dL/d(dalpha) - dL/dalpha = (d phi10 / d alpha)^T tau.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def rz(p):
    c, s = ca.cos(p), ca.sin(p)
    return ca.blockcat([[c, s, 0], [-s, c, 0], [0, 0, 1]])


def ry(p):
    c, s = ca.cos(p), ca.sin(p)
    return ca.blockcat([[c, 0, -s], [0, 1, 0], [s, 0, c]])


def rx(p):
    c, s = ca.cos(p), ca.sin(p)
    return ca.blockcat([[1, 0, 0], [0, c, s], [0, -s, c]])


def _unskew(m):
    return ca.vertcat(m[2, 1], m[0, 2], m[1, 0])


def _frame(z, x):
    """Rows x, y = z cross x, z: the passive base -> frame matrix."""
    return ca.vertcat(x.T, ca.cross(z, x).T, z.T)


def _inertia_about_origin(body):
    c = np.asarray(body.com, float)
    return np.asarray(body.inertia) + body.mass * (c @ c * np.eye(3) - np.outer(c, c))


class LagrangeWrist:
    """Torques, energies and frames of a robot by Lagrange's equations (CasADi SX + AD).

    `robot` is a RobotConfig; `bodies` its bodies with the config's defaults resolved
    (agile_wrist.model.robot_bodies: the inertial data are inputs here, not checked)."""

    def __init__(self, robot, bodies):
        r = robot
        q, dq, ddq = ca.SX.sym("q", 3), ca.SX.sym("dq", 3), ca.SX.sym("ddq", 3)
        a = rz(q[2]) @ ry(q[1]) @ rx(q[0])  # passive base -> platform
        sb, cb, sg, cg = np.sin(r.beta), np.cos(r.beta), np.sin(r.gamma), np.cos(r.gamma)
        theta1 = np.array([[0.0, 0, -1], [0, 1, 0], [1, 0, 0]])
        theta2 = np.diag([-1.0, -1.0, 1.0])
        g = np.asarray(r.gravity, float)

        rotations, masses, phi10 = [], [], []
        for leg, links in zip(r.legs, bodies.links, strict=True):
            a10_home = theta1 @ ry(r.theta) @ rz(leg.azimuth)
            a20_home = rz(r.delta) @ ry(r.beta) @ theta2 @ a10_home
            a30_home = ry(r.gamma) @ a20_home
            z1 = ca.DM(a10_home)[2, :].T
            z3 = a.T @ ca.DM(a30_home)[2, :].T  # platform joint axis, base coords
            c = ca.dot(z1, z3)
            x = (cb - c * cg) / (1 - c**2)
            y = (cg - c * cb) / (1 - c**2)
            n = ca.cross(z1, z3)
            w2 = (1 - x**2 - y**2 - 2 * x * y * c) / ca.dot(n, n)
            # elbow sign = sign(z1 . (z2 x z3)) = -sign(w)
            z2 = x * z1 + y * z3 - leg.elbow * ca.sqrt(w2) * n
            r1 = _frame(z1, (cb * z1 - z2) / sb)
            r2 = _frame(z2, (z3 - cg * z2) / sg)
            rel = r1 @ ca.DM(a10_home).T  # = rz(phi10)
            phi10.append(ca.atan2(rel[0, 1], rel[0, 0]))
            rotations += [r1, r2]
            masses += list(links)
        plat = [bodies.platform] + ([bodies.payload] if bodies.payload is not None else [])
        for body in plat:
            rotations.append(a)
            masses.append(body)

        kinetic, potential = 0, 0
        for rot, body in zip(rotations, masses, strict=True):
            rdot = ca.reshape(ca.jtimes(ca.reshape(rot, 9, 1), q, dq), 3, 3)
            omega = _unskew(-rdot @ rot.T)  # body-frame angular velocity
            j_o = ca.DM(_inertia_about_origin(body))
            kinetic += 0.5 * ca.dot(omega, j_o @ omega)
            potential -= ca.dot(rot @ g, ca.DM(body.mass * np.asarray(body.com, float)))
        lag = kinetic - potential
        dl_ddq = ca.gradient(lag, dq)
        generalized = (
            ca.jacobian(dl_ddq, dq) @ ddq + ca.jacobian(dl_ddq, q) @ dq - ca.gradient(lag, q)
        )
        phi10 = ca.vertcat(*phi10)
        jac = ca.jacobian(phi10, q)  # d phi10 / d alpha
        tau = ca.solve(jac.T, generalized)
        self.torques = ca.Function("lagrange_torques", [q, dq, ddq], [tau])
        self.energy = ca.Function("lagrange_energy", [q, dq], [kinetic, potential])
        self.phi10 = ca.Function("lagrange_phi10", [q], [phi10])
        self.frames = ca.Function("lagrange_frames", [q], rotations[:6])
