"""Targets made orientations, once: every other piece of the optimiser reads these.

A target fixes the whole orientation (Euler angles, a matrix, or a pointing direction with
its roll given), or only the camera direction (roll free). Each becomes a `Waypoint` with a
full orientation: for a roll-free pointing, the shortest rotation of the camera axis from
the previous waypoint's orientation (from the home pose for the start).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import Target, TargetKind, TargetLaw, TargetMotion, TaskConfig
from ..errors import ConfigError
from ..model import (
    LEG_NAMES,
    Model,
    euler_from_matrix,
    euler_to_matrix,
    orthonormal_complement,
    pointing_matrix,
)
from ..motion import cubic_spline, read_direction_csv

ROLL_SAMPLES = 72  # rolls tried where the roll is free (every 5 degrees)


@dataclass(frozen=True)
class Waypoint:
    """A target as an orientation: `name` ("start", "via 1", "goal"), the config's `target`,
    `orientation` (passive base -> platform matrix) and, where the target fixes the whole
    orientation, its Euler angles `alpha` (None for a roll-free pointing)."""

    name: str
    target: Target
    orientation: np.ndarray
    alpha: np.ndarray | None

    @property
    def is_full(self) -> bool:
        return self.alpha is not None

    @property
    def direction(self) -> np.ndarray | None:
        """The camera direction (base frame) of a pointing target."""
        return self.target.direction

    def poses(self, camera_axis) -> list[np.ndarray]:
        """Euler angles of the poses the waypoint allows: its orientation, or where the roll is
        free, ROLL_SAMPLES rolls about the direction from it."""
        if self.is_full:
            return [euler_from_matrix(self.orientation)]
        return [
            euler_from_matrix(
                pointing_matrix(camera_axis, self.direction, r, reference=self.orientation.T)
            )
            for r in np.linspace(-math.pi, math.pi, ROLL_SAMPLES + 1)[:-1]
        ]


def _full_alpha(target: Target, camera_axis) -> np.ndarray | None:
    """Euler angles of a target that fixes the whole orientation, None for a free roll."""
    if target.kind is TargetKind.EULER:
        return target.euler
    if target.kind is TargetKind.MATRIX:
        alpha = euler_from_matrix(target.matrix)
        if np.abs(euler_to_matrix(alpha) - target.matrix).max() > 1e-9:
            raise ConfigError(
                f"{target.key}.matrix",
                "a rotation matrix",
                target.matrix.tolist(),
                target.line,
                source=target.source,
                message="this rotation has no Euler angles alpha1..3 that reproduce it "
                "(gimbal lock at alpha2 = +-90 deg)",
            )
        return alpha
    if target.roll is not None:
        return euler_from_matrix(pointing_matrix(camera_axis, target.direction, target.roll))
    return None


def resolve_targets(task: TaskConfig) -> list[Waypoint]:
    """start, vias..., goal as Waypoints."""
    names = ["start"] + [f"via {i + 1}" for i in range(len(task.via))] + ["goal"]
    out, previous = [], np.eye(3)
    for name, target in zip(names, task.targets, strict=True):
        alpha = _full_alpha(target, task.camera_axis)
        if alpha is not None:
            a = euler_to_matrix(alpha)
        else:
            a = pointing_matrix(task.camera_axis, target.direction, 0.0, reference=previous.T)
        out.append(Waypoint(name, target, a, alpha))
        previous = a
    return out


def holding_problem(
    model: Model, task: TaskConfig, limits, waypoints: list[Waypoint]
) -> str | None:
    """Why a waypoint cannot even be held at rest (unreachable, inside the singularity margin,
    beyond a motor's torque against gravity, outside the tilt cone), or None. Where the roll
    is free the best roll decides."""
    f = model.inverse_dynamics_function()
    state = model.state_function(task.camera_axis)
    zero = np.zeros(3)
    lim = limits.torque if limits.torque is not None else np.full(3, np.inf)
    if limits.stall_torque is not None:
        lim = np.minimum(lim, limits.stall_torque)

    def at_rest(alpha):
        out = state.call({"alpha": alpha, "dalpha": zero})
        margin = min(float(out["margin"]), float(np.min(np.asarray(out["serial"]))))
        return np.asarray(out["reach"]).ravel(), margin, np.asarray(out["camera"]).ravel()

    for wp in waypoints:
        candidates = wp.poses(task.camera_axis)
        best, best_score = None, math.inf
        for alpha in candidates:
            reach, margin, _ = at_rest(alpha)
            tau = np.abs(np.asarray(f(alpha, zero, zero)).ravel())
            score = max(float(np.max(tau / lim)), 0.0)
            if reach.min() < 0 or not margin >= limits.min_conditioning:
                score = math.inf
            if score < best_score:
                best, best_score = (alpha, tau), score
        if best is None:
            reach, margin, _ = at_rest(candidates[0])
            if reach.min() < 0:
                return f"the {wp.name} pose cannot be reached by every leg"
            return (
                f"the {wp.name} pose is inside the singularity margin: min(1 / (|K|_F |K^-1|_F), "
                f"serial measure) = "
                f"{margin:.3g} < limits.min_conditioning {limits.min_conditioning:g}"
            )
        alpha, tau = best
        if best_score > 1:
            i = int(np.argmax(tau / lim))
            return (
                f"motor {LEG_NAMES[i]} torque limit {lim[i]:.4g} N m is below the "
                f"{tau[i]:.4g} N m needed to hold the {wp.name} pose against gravity"
            )
        if task.tilt_cone is not None:
            cam = at_rest(alpha)[2]
            angle = math.acos(float(np.clip(cam @ task.cone_axis, -1, 1)))
            if angle > task.tilt_cone + 1e-9:
                return (
                    f"the {wp.name} pose tilts the camera {math.degrees(angle):.4g} deg, "
                    f"outside the {math.degrees(task.tilt_cone):.4g} deg tilt cone"
                )
    return None


def rotate(v: np.ndarray, axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues: the unit vectors v (n, 3) or (3,) turned by `angle` (n,) about the unit
    `axis` (n, 3) or (3,)."""
    angle = np.asarray(angle, float)[..., None]
    axis = np.broadcast_to(axis, np.broadcast_shapes(np.shape(axis), angle.shape[:-1] + (3,)))
    v = np.broadcast_to(v, axis.shape)
    cos, sin = np.cos(angle), np.sin(angle)
    along = np.sum(axis * v, axis=-1, keepdims=True)
    return v * cos + np.cross(axis, v) * sin + axis * along * (1 - cos)


class TargetPath:
    """The direction the camera must look at against time (task.target), unit, base frame:
    `at(t)` (n, 3); beyond a table's last row the direction holds."""

    def __init__(self, motion: TargetMotion):
        self.motion = motion
        if motion.law is TargetLaw.TABLE:
            self._t, self._d = read_direction_csv(motion.file)
        if motion.law is TargetLaw.SINUSOID:
            self._u, self._v = orthonormal_complement(motion.center)
        if motion.law is TargetLaw.CONSTANT_RATE:  # start = along + across, turning about axis
            along = motion.axis * float(motion.axis @ motion.start)
            self._turn = (motion.start - along, np.cross(motion.axis, motion.start), along)

    def at(self, t) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, float))
        m = self.motion
        if m.law is TargetLaw.CONSTANT_RATE:  # rotate()'s Rodrigues, its constant parts once
            across, normal, along = self._turn
            angle = (m.rate * t)[:, None]
            return across * np.cos(angle) + normal * np.sin(angle) + along
        if m.law is TargetLaw.SINUSOID:
            tilt = m.amplitude[None, :] * np.sin(
                2 * np.pi * m.frequency[None, :] * t[:, None] + m.phase[None, :]
            )
            return rotate(rotate(m.center, self._v, tilt[:, 1]), self._u, tilt[:, 0])
        # table: the not-a-knot spline of each component, normalised (C2, on the sphere)
        tq = np.clip(t, self._t[0], self._t[-1])
        d = cubic_spline(self._t, self._d, tq)[0]
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def predicted(self, now: float, times, dt: float) -> np.ndarray:
        """Directions at future `times`, extrapolated at constant angular velocity from the
        samples at now - dt and now (what a tracker that only sees the target can do)."""
        previous, current = self.at([now - dt, now])
        axis = np.cross(previous, current)
        s, c = np.linalg.norm(axis), float(previous @ current)
        if s < 1e-15:
            return np.repeat(current[None, :], np.size(times), axis=0)
        rate = np.arctan2(s, c) / dt
        return rotate(current, axis / s, rate * (np.asarray(times, float) - now))
