"""The robot as a MuJoCo model (MJCF), for users who simulate in MuJoCo.

The closed chain as a tree plus two loop closures:

- leg A is in the tree up to the platform: proximal_A (joint phi10_A) -> distal_A (phi21_A)
  -> platform (phi32_A) -> payload (welded);
- legs B and C stop at their distal links (joints phi10_X, phi21_X); a `connect` equality
  joins each distal link to the platform at the point r z3_X. All axes pass through O, so
  that point alone leaves only the rotation about z3_X, the joint phi32_X.

Every body starts in the home pose, so joint angle 0 is the home pose and a positive angle
turns the body about +z_k, as in the model. Each link's frame is its link frame (origin O,
orientation a_k0 at home), the platform's the platform frame; inertias are full tensors about
the centre of mass in those frames (model.inertia's defaults where the config gives a mass
alone). The motors `motor_X` act on the phi10_X joints, torque at the joint (gear 1), with
`ctrlrange` from limits.torque; motor data, where given, add the reflected rotor inertia
N^2 J (armature), viscous N^2 b (damping) and Coulomb N c (frictionloss) friction to phi10_X.
Geoms only draw the wrist (no mass, no contacts).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np

from ..config import LimitsConfig, MotorSet, RobotConfig
from ..model import LEG_NAMES, Body, MotorLaw, leg_constants, robot_bodies

DEFAULT_TIMESTEP = 1e-4
# Loop closures nearly rigid: a time constant of twice the step, full impedance.
CONNECT_SOLREF = (2e-4, 1.0)
CONNECT_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)


def _num(x: float) -> str:
    return repr(float(x))


def _vec(v) -> str:
    return " ".join(_num(x) for x in np.asarray(v, float).ravel())


def _xyaxes(rotation: np.ndarray) -> str:
    """MuJoCo's xyaxes of a child frame whose axes are the columns of `rotation` (parent)."""
    return _vec(np.concatenate([rotation[:, 0], rotation[:, 1]]))


def _on_the_triangle(j: np.ndarray) -> np.ndarray:
    """The tensor, its two smaller principal moments lifted by round-off where a flat body
    (an arc, a plate: I1 + I2 = I3 exactly) falls below MuJoCo's strict I1 + I2 >= I3."""
    eig, vec = np.linalg.eigh(0.5 * (j + j.T))
    # a rod's zero moment too: MuJoCo wants every one positive, above its mjMINVAL (1e-15:
    # measured, a fullinertia of 1e-15 I is refused and 1e-14 I loads)
    floor = max(1e-13 * eig[2], MIN_MOMENT)
    short = eig[2] - eig[0] - eig[1]
    if short <= -floor and eig[0] > floor:
        return j
    lift = max((short + floor) / 2, 0.0)
    eig = np.maximum(eig + np.array([lift, lift, 0.0]), floor)
    return vec @ np.diag(eig) @ vec.T


# MuJoCo refuses a moving body without mass or with a singular inertia; a body the config
# makes massless (mass: 0, or below this mass: a config's 2e-276 kg was refused) is exported
# with this mass [kg] and inertia [kg m^2], a billionth of the wrist's bodies, and the export
# says so
MASSLESS = (1e-9, 1e-15)
MIN_MOMENT = 1e-14  # [kg m^2] the smallest principal moment of a fullinertia written


def _inertial(body: Body) -> str:
    if body.mass < MASSLESS[0] or not np.any(body.inertia):
        mass, inertia = MASSLESS
        return (
            f'<inertial pos="{_vec(body.com)}" mass="{_num(mass)}" '
            f'diaginertia="{_vec([inertia] * 3)}"/> <!-- massless in the config -->'
        )
    j = _on_the_triangle(body.inertia)
    full = (j[0, 0], j[1, 1], j[2, 2], j[0, 1], j[0, 2], j[1, 2])
    return f'<inertial pos="{_vec(body.com)}" mass="{_num(body.mass)}" fullinertia="{_vec(full)}"/>'


def _arc(start: np.ndarray, end: np.ndarray, radius: float, pieces: int = 4) -> list[str]:
    """Capsules along the shorter great-circle arc from radius*start to radius*end."""
    cos_phi = float(np.clip(start @ end, -1, 1))
    phi = math.acos(cos_phi)
    normal = end - cos_phi * start
    e2 = normal / np.linalg.norm(normal) if np.linalg.norm(normal) > 1e-12 else normal
    points = [
        radius * (math.cos(s) * start + math.sin(s) * e2) for s in np.linspace(0, phi, pieces + 1)
    ]
    return [
        f'<geom type="capsule" material="link" size="{_num(0.04 * radius)}" '
        f'fromto="{_vec(a)} {_vec(b)}"/>'
        for a, b in zip(points[:-1], points[1:], strict=True)
    ]


@dataclass(frozen=True)
class _Tree:
    """What the body tree is written from: the robot, its bodies, each leg's link frames at
    home (a10, a20, a30 as numpy) and motor entries."""

    robot: RobotConfig
    bodies: object
    homes: list
    motors: tuple

    @classmethod
    def of(cls, robot: RobotConfig, motors: MotorSet | None) -> _Tree:
        homes = []
        for leg in robot.legs:
            c1, c2, c3 = (
                np.asarray(c, float)
                for c in leg_constants(
                    robot.theta, robot.delta, robot.beta, robot.gamma, leg.azimuth
                )
            )
            homes.append((c1, c2 @ c1, c3 @ c2 @ c1))  # a10, a20, a30 at home
        entries = tuple(motors.entries) if motors is not None else (None, None, None)
        return cls(robot, robot_bodies(robot), homes, entries)

    @property
    def z2_in_1(self) -> np.ndarray:
        return np.array([-math.sin(self.robot.beta), 0.0, math.cos(self.robot.beta)])

    @property
    def z3_in_2(self) -> np.ndarray:
        return np.array([math.sin(self.robot.gamma), 0.0, math.cos(self.robot.gamma)])


def _motor_joint(entry, leg: str) -> str:
    """The motor's hinge, with the rotor inertia and friction of its MotorLaw."""
    extra = ""
    if entry is not None:
        law = MotorLaw.of_motor(entry)
        extra = (
            f' armature="{_num(law.armature)}"'
            f' damping="{_num(law.damping)}"'
            f' frictionloss="{_num(law.frictionloss)}"'
        )
    return f'<joint name="phi10_{leg}" type="hinge" axis="0 0 1"{extra}/>'


def _leg_bodies(tree: _Tree, i: int, indent: int, inner: list[str]) -> list[str]:
    """Leg i's proximal and distal bodies, `inner` (the platform, in leg A) inside."""
    leg = LEG_NAMES[i]
    a10, a20, _ = tree.homes[i]
    prox, dist = tree.bodies.links[i]
    r, e3 = tree.robot.radius, np.array([0.0, 0.0, 1.0])
    pad = " " * indent
    return [
        f'{pad}<body name="proximal_{leg}" xyaxes="{_xyaxes(a10.T)}">',
        f"{pad}  {_motor_joint(tree.motors[i], leg)}",
        f"{pad}  {_inertial(prox)}",
        *(f"{pad}  {g}" for g in _arc(e3, tree.z2_in_1, r)),
        f'{pad}  <body name="distal_{leg}" xyaxes="{_xyaxes(a10 @ a20.T)}">',
        f'{pad}    <joint name="phi21_{leg}" type="hinge" axis="0 0 1"/>',
        f"{pad}    {_inertial(dist)}",
        *(f"{pad}    {g}" for g in _arc(e3, tree.z3_in_2, r)),
        *inner,
        f"{pad}  </body>",
        f"{pad}</body>",
    ]


def _platform(tree: _Tree, camera_axis) -> list[str]:
    """The platform (and payload) in the tree of leg A: its frame is the base frame at
    home; a triangle between the legs' joints and the camera axis as a rod."""
    r, bodies = tree.robot.radius, tree.bodies
    a20_a, a30_a = tree.homes[0][1], tree.homes[0][2]
    corners = [r * h[2][2] for h in tree.homes]  # r z3 of each leg at home
    cam = np.asarray(camera_axis, float) / np.linalg.norm(camera_axis)
    platform = [
        f'      <body name="platform" xyaxes="{_xyaxes(a20_a)}">',
        f'        <joint name="phi32_A" type="hinge" axis="{_vec(a30_a[2])}"/>',
        f"        {_inertial(bodies.platform)}",
        *(
            f'        <geom type="capsule" material="platform" size="{_num(0.05 * r)}" '
            f'fromto="{_vec(corners[i])} {_vec(corners[(i + 1) % 3])}"/>'
            for i in range(3)
        ),
        f'        <geom type="capsule" material="camera" size="{_num(0.03 * r)}" '
        f'fromto="0 0 0 {_vec(1.4 * r * cam)}"/>',
    ]
    if bodies.payload is not None:
        platform += [
            '        <body name="payload">',
            f"          {_inertial(bodies.payload)}",
            "        </body>",
        ]
    platform.append("      </body>")
    return platform


def _actuators(limits: LimitsConfig) -> list[str]:
    """One torque motor per leg, its control range the torque limit where one is given."""
    out = []
    for i, leg in enumerate(LEG_NAMES):
        if limits.torque is not None:
            lim = _num(limits.torque[i])
            rng = f' ctrllimited="true" ctrlrange="-{lim} {lim}"'
        else:
            rng = ' ctrllimited="false"'
        out.append(f'    <motor name="motor_{leg}" joint="phi10_{leg}" gear="1"{rng}/>')
    return out


def mjcf(
    robot: RobotConfig,
    limits: LimitsConfig | None = None,
    motors: MotorSet | None = None,
    *,
    timestep: float = DEFAULT_TIMESTEP,
    camera_axis=(0.0, 0.0, 1.0),
    name: str = "agile_wrist",
) -> str:
    """The MJCF text of `robot` (see the module docstring)."""
    tree = _Tree.of(robot, motors)
    solref, solimp = _vec(CONNECT_SOLREF), _vec(CONNECT_SOLIMP)
    equality = [
        f'    <connect name="close_{leg}" body1="distal_{leg}" body2="platform" '
        f'anchor="{_vec(robot.radius * tree.z3_in_2)}" solref="{solref}" solimp="{solimp}"/>'
        for leg in LEG_NAMES[1:]
    ]
    lines = [
        f"<mujoco model={quoteattr(name)}>",
        "  <!-- agile-wrist export: the closed chain as a tree (leg A) and two connect",
        "       equalities (legs B, C). Joint angle 0 is the home pose. -->",
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
        f'  <option timestep="{_num(timestep)}" gravity="{_vec(robot.gravity)}" integrator="RK4"/>',
        "  <default>",
        '    <geom contype="0" conaffinity="0" density="0"/>',
        "  </default>",
        "  <asset>",
        '    <material name="link" rgba="0.25 0.45 0.8 1"/>',
        '    <material name="platform" rgba="0.85 0.55 0.2 1"/>',
        '    <material name="camera" rgba="0.6 0.2 0.7 1"/>',
        "  </asset>",
        "  <worldbody>",
        '    <light pos="0 0 1" dir="0 0 -1"/>',
        *_leg_bodies(tree, 0, 4, _platform(tree, camera_axis)),
        *_leg_bodies(tree, 1, 4, []),
        *_leg_bodies(tree, 2, 4, []),
        "  </worldbody>",
        "  <equality>",
        *equality,
        "  </equality>",
        "  <actuator>",
        *_actuators(limits or LimitsConfig()),
        "  </actuator>",
        "</mujoco>",
    ]
    return "\n".join(lines) + "\n"
