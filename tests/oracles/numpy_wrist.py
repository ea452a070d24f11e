"""The inverse dynamics in plain numpy, one sample at a time: a test and bench oracle.

The same model as the CasADi graph (closed-form IK of eq. (5)-(6), connectivity (10), (13),
recursions (7), (14), virtual power (12), (15)-(16)), written without CasADi: the speed
baseline of scripts/bench.py and one more cross-check in the tests. Not part of the package.
"""

from __future__ import annotations

import numpy as np

from agile_wrist.config import RobotConfig
from agile_wrist.model import robot_bodies


def _rz(p):
    c, s = np.cos(p), np.sin(p)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(p):
    c, s = np.cos(p), np.sin(p)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def _rx(p):
    c, s = np.cos(p), np.sin(p)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


class NumpyWrist:
    def __init__(self, robot: RobotConfig):
        self.r = robot
        t1, t2 = _ry(np.pi / 2), np.diag([-1.0, -1.0, 1.0])
        self.consts = [
            (
                t1 @ _ry(robot.theta) @ _rz(leg.azimuth),
                _rz(robot.delta) @ _ry(robot.beta) @ t2,
                _ry(robot.gamma),
                leg.elbow,
            )
            for leg in robot.legs
        ]
        bodies = robot_bodies(robot)
        self.links = [
            [(b.inertia_about_origin(), b.first_moment()) for b in links] for links in bodies.links
        ]
        plat = bodies.platform_with_payload()
        self.platform = (plat.inertia_about_origin(), plat.first_moment())

    def torques(self, alpha, dalpha, ddalpha) -> np.ndarray:
        r = self.r
        a1, a2 = _rx(alpha[0]), _ry(alpha[1])
        a = _rz(alpha[2]) @ a2 @ a1
        e = np.column_stack([[1.0, 0, 0], a1.T @ [0, 1.0, 0], a1.T @ a2.T @ [0, 0, 1.0]])
        omega_p = e @ dalpha
        eps_p = (
            e @ ddalpha
            + dalpha[0] * dalpha[1] * np.cross(e[:, 0], e[:, 1])
            + dalpha[2] * np.cross(dalpha[0] * e[:, 0] + dalpha[1] * e[:, 1], e[:, 2])
        )
        sb, cb, cg = np.sin(r.beta), np.cos(r.beta), np.cos(r.gamma)
        legs = []
        for c1, c2, c3, elbow in self.consts:
            target = c3 @ c2 @ c1 @ a
            z3 = target[2]
            w = c1 @ z3
            big_a, big_b, big_c = -sb * w[0], -sb * w[1], cg - cb * w[2]
            root = np.sqrt(max(big_a**2 + big_b**2 - big_c**2, 0.0))
            s = -elbow
            phi10 = np.arctan2(big_b * big_c + s * big_a * root, big_a * big_c - s * big_b * root)
            a10 = _rz(phi10) @ c1
            v = c2 @ a10 @ z3
            a21 = _rz(np.arctan2(v[1], v[0])) @ c2
            r32 = target @ (a21 @ a10).T @ c3.T
            a32 = _rz(np.arctan2(r32[0, 1], r32[0, 0])) @ c3
            a20 = a21 @ a10
            jac = np.column_stack([a10[2], a20[2], (a32 @ a20)[2]])
            rates = np.linalg.solve(jac, omega_p)
            bias = rates[1] * np.cross(rates[0] * jac[:, 0], jac[:, 1]) + rates[2] * np.cross(
                rates[0] * jac[:, 0] + rates[1] * jac[:, 1], jac[:, 2]
            )
            accs = np.linalg.solve(jac, eps_p - bias)
            legs.append((a10, a21, a32, jac, rates, accs))
        k = np.array([np.linalg.solve(leg[3], np.eye(3))[0] for leg in legs])  # w10 = K omega
        k_inv = np.linalg.inv(k)
        g = np.asarray(r.gravity, float)
        tau = np.zeros(3)
        for i, (a10, a21, a32, jac, rates, accs) in enumerate(legs):
            frames = [a10, a21 @ a10, a32 @ a21 @ a10]
            rel = [a10, a21, a32]
            om, ep = np.zeros(3), np.zeros(3)
            moments = []
            bodies = self.links[i] + ([self.platform] if i == 0 else [])
            for kk in range(3):
                carried = rel[kk] @ om
                om_new = carried + rates[kk] * np.array([0, 0, 1.0])
                ep = (
                    rel[kk] @ ep
                    + accs[kk] * np.array([0, 0, 1.0])
                    + rates[kk] * np.cross(carried, [0, 0, 1.0])
                )
                om = om_new
                if kk < len(bodies):
                    j_o, mc = bodies[kk]
                    if kk == 2:  # platform data in leg A's frame 3 (a30(0) = c3 c2 c1)
                        c = self.consts[0][2] @ self.consts[0][1] @ self.consts[0][0]
                        j_o, mc = c @ j_o @ c.T, c @ mc
                    moments.append(j_o @ ep + np.cross(om, j_o @ om) - np.cross(mc, frames[kk] @ g))
                else:
                    moments.append(np.zeros(3))
            m3 = moments[2]
            m2 = moments[1] + a32.T @ m3
            m1 = moments[0] + a21.T @ m2
            virtual = np.linalg.solve(jac, k_inv)  # joint rates of this leg per unit motor rate
            tau += virtual.T @ np.array([m1[2], m2[2], m3[2]])
        return tau
