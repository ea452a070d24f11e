"""The dynamic regressor: the drive torques are linear in the inertial parameters of the
bodies and in the motor terms, drive = Y(alpha, dalpha, ddalpha) pi, from the same graph as
the torques (eq. 15-16 with symbolic body data).

Parameters, in this order (72):

- per body (proximal A, distal A, proximal B, distal B, proximal C, distal C, platform with
  its payload), nine: the first moment m c = (mx, my, mz) [kg m] and the inertia tensor about
  O, (Ixx, Ixy, Ixz, Iyy, Iyz, Izz) [kg m^2] (the tensor proper: Ixy = -integral x y dm), in
  the body's own frame (a link's frame a_k0; the platform frame). Every axis passes through
  O, so only moments about O enter: a body's mass alone never does;
- per motor X (joint side, with the gear ratio N known): the armature N^2 J [kg m^2], the
  damping N^2 b [N m s/rad] and the Coulomb friction N c [N m], entering as
  N^2 J dw10 + N^2 b w10 + N c tanh(N w10 / w_s).

`parameters(bodies, law)` is the vector of a robot and its motors, `regressor_function` the
casadi.Function `(alpha, dalpha, ddalpha) -> Y (3 x 72)`.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..config import LEG_NAMES
from .dynamics import motor_torques
from .inertia import Body, RobotBodies

BODIES = tuple(f"{part}_{leg}" for leg in LEG_NAMES for part in ("proximal", "distal")) + (
    "platform",
)
BODY_FIELDS = ("mx", "my", "mz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz")
MOTOR_FIELDS = ("armature", "damping", "coulomb")
NAMES = tuple(f"{body}.{f}" for body in BODIES for f in BODY_FIELDS) + tuple(
    f"motor_{leg}.{f}" for leg in LEG_NAMES for f in MOTOR_FIELDS
)
N_BODY = len(BODIES) * len(BODY_FIELDS)  # 63


def body_vector(body: Body) -> np.ndarray:
    """(m c, the six entries of J_O) of one body in its frame."""
    j = body.inertia_about_origin()
    return np.concatenate(
        [body.first_moment(), [j[0, 0], j[0, 1], j[0, 2], j[1, 1], j[1, 2], j[2, 2]]]
    )


def body_from_vector(values: np.ndarray, mass: float) -> Body:
    """The Body of a mass and (m c, J_O): centre of mass c = (m c) / m, inertia about it by
    the parallel-axis theorem (zero first moment for a massless body)."""
    v = np.asarray(values, float)
    j = np.array([[v[3], v[4], v[5]], [v[4], v[6], v[7]], [v[5], v[7], v[8]]])
    com = v[:3] / mass if mass > 0 else np.zeros(3)
    j_com = j - mass * (com @ com * np.eye(3) - np.outer(com, com))
    return Body(mass, com, 0.5 * (j_com + j_com.T))


def parameters(bodies: RobotBodies, law) -> np.ndarray:
    """pi (72) of a robot's bodies and its motors (`MotorLaw`)."""
    parts = [body_vector(b) for links in bodies.links for b in links]
    parts.append(body_vector(bodies.platform_with_payload()))
    motors = np.column_stack(
        [np.broadcast_to(x, (3,)) for x in (law.armature, law.damping, law.frictionloss)]
    ).ravel()
    return np.concatenate(parts + [motors])


def _symbolic_body(p: ca.SX):
    """(J_O, m c) of a body from its nine parameters."""
    j = ca.vertcat(
        ca.horzcat(p[3], p[4], p[5]), ca.horzcat(p[4], p[6], p[7]), ca.horzcat(p[5], p[7], p[8])
    )
    return j, p[0:3]


def regressor_expression(legs, gravity, gear, coulomb_speed: float) -> tuple[ca.SX, ca.SX]:
    """(drive(pi) symbolic in pi, pi): the model's torque graph with symbolic body data plus
    the motor terms; Y is its Jacobian in pi (exact: the drive is linear in pi)."""
    pi = ca.SX.sym("pi", len(NAMES))
    link_data = [
        [_symbolic_body(pi[9 * (2 * i + k) : 9 * (2 * i + k + 1)]) for k in range(2)]
        for i in range(3)
    ]
    j_p, h_p = _symbolic_body(pi[9 * 6 : 9 * 7])
    c = ca.DM(np.asarray(legs[0].a30_home, float))  # platform frame -> frame 3 of leg A
    platform_data = (c @ j_p @ c.T, c @ h_p)
    tau = motor_torques(legs, link_data, platform_data, ca.DM(gravity))
    w10 = ca.vertcat(*(leg.dphi[0] for leg in legs))
    dw10 = ca.vertcat(*(leg.ddphi[0] for leg in legs))
    motors = pi[N_BODY:]
    n = ca.DM(np.broadcast_to(np.asarray(gear, float), (3,)))
    friction = ca.tanh(n * w10 / coulomb_speed)
    drive = tau + motors[0::3] * dw10 + motors[1::3] * w10 + motors[2::3] * friction
    return drive, pi
