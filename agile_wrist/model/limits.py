"""Every limit on a motion, written once with its equation, in the forms its users need.

    torque box          |m10_X| <= tau_max_X                                    [N m]
    speed box           |w10_X| <= w_max_X                                      [rad/s]
    torque-speed        |m10_X| / stall_X + |w10_X| / no_load_X <= 1
      envelope          (the linear envelope |m10| <= stall (1 - |w10| / no_load))
    singularity margin  min(1 / (|K|_F |K^-1|_F), elbow_X z1 . (z2 x z3)) >= c_min
                        (the Frobenius bound is smooth and <= the inverse condition number
                        of K, so it implies it; the re-check uses the exact number)
    tilt cone           angle(camera axis, cone axis) <= tilt_max

Each class gives
- `scaled(...)` or `rows(...)`: CasADi expressions for the NLP, scaled so the limit reads
  <= 1 (or within [-1, 1]), for the free path (states alpha, dalpha) and, where the path form
  differs, `path_rows` for the geodesic path form (b = s_dot^2, w10 = w_hat sqrt(b)), in which
  the torque and speed boxes are linear in (s_ddot, b);
- `series(...)`: the usage along a sampled motion (value / limit, above 1 where it breaks),
  which the optimiser's dense re-check and the feasibility report read (both from here).
As in TOPP-RA's constraint modules, the equation is stated once and its coefficients given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..config import LEG_NAMES, LimitsConfig
from .trajectory import Trajectory


@dataclass(frozen=True)
class LimitSeries:
    key: str  # e.g. "torque_A", "speed_B", "envelope_C", "conditioning" (the margin), "tilt"
    label: str  # e.g. "motor A torque"
    unit: str
    value: np.ndarray  # the checked quantity per row
    limit: float
    usage: np.ndarray  # <= 1 where the limit holds

    @property
    def max_usage(self) -> float:
        return float(np.max(self.usage))

    @property
    def is_lower_bound(self) -> bool:
        """True where the limit bounds the value from below (the singularity margin)."""
        return self.key == SingularityMargin.key


@dataclass(frozen=True)
class _MotorBox:
    """|value| <= limit for one motor `leg`; the subclasses say which value."""

    leg: str
    limit: float
    quantity = ""
    unit = ""

    def scaled(self, value):
        """value / limit, to be kept within [-1, 1] (any expression affine in the value)."""
        return value / self.limit

    def series(self, value: np.ndarray) -> LimitSeries:
        value = np.abs(value)
        return LimitSeries(
            f"{self.quantity}_{self.leg}",
            f"motor {self.leg} {self.quantity}",
            self.unit,
            value,
            self.limit,
            value / self.limit,
        )


@dataclass(frozen=True)
class TorqueBox(_MotorBox):
    """|m10| <= limit [N m] for motor `leg`."""

    quantity = "torque"
    unit = "N m"


@dataclass(frozen=True)
class SpeedBox(_MotorBox):
    """|w10| <= limit [rad/s] for motor `leg`."""

    quantity = "speed"
    unit = "rad/s"

    def path_rows(self, w_hat: np.ndarray, b):
        """Path form: w10 = w_hat sqrt(b), so w_hat^2 b / limit^2 <= 1, linear in b."""
        return ca.DM(w_hat**2) * b / self.limit**2


@dataclass(frozen=True)
class TorqueSpeedEnvelope:
    """|m10| / stall + |w10| / no_load <= 1 for motor `leg`: linear in (m10, w10) on each
    quadrant of signs, so four rows for signed speeds, two for a speed known to be >= 0."""

    leg: str
    stall: float
    no_load: float

    def scaled(self, tau, w) -> list:
        """(s_t m10 + s_w stall / no_load w10) / stall for the four sign pairs, each <= 1."""
        k = self.stall / self.no_load
        return [
            (sign_t * tau + sign_w * k * w) / self.stall for sign_t in (1, -1) for sign_w in (1, -1)
        ]

    def rows(self, tau, w) -> list:
        """The four rows scaled(...) <= 1."""
        return [e <= 1 for e in self.scaled(tau, w)]

    def path_rows(self, tau, w_hat: np.ndarray, sqrt_b) -> list:
        """Path form, |w10| = |w_hat| sqrt(b):
        (+-m10 + stall / no_load |w_hat| sqrt(b)) / stall <= 1."""
        kw = ca.DM(self.stall / self.no_load * np.abs(w_hat)) * sqrt_b
        return [(tau + kw) / self.stall <= 1, (-tau + kw) / self.stall <= 1]

    def series(self, tau: np.ndarray, w: np.ndarray) -> LimitSeries:
        usage = (np.abs(tau) + self.stall / self.no_load * np.abs(w)) / self.stall
        return LimitSeries(
            f"envelope_{self.leg}", f"motor {self.leg} torque-speed envelope", "", usage, 1.0, usage
        )


@dataclass(frozen=True)
class SingularityMargin:
    """margin >= bound, the margin the smaller of K's inverse condition number and the serial
    measures (in the NLP: the smooth Frobenius bound, and each leg's signed serial measure)."""

    bound: float
    key = "conditioning"  # the key solution.json has always used for the margin

    def rows(self, margin) -> list:
        return [margin >= self.bound]

    def series(self, margin: np.ndarray) -> LimitSeries:
        with np.errstate(divide="ignore"):
            usage = np.where(margin > 0, self.bound / margin, np.inf)
        return LimitSeries(
            self.key,
            "singularity margin (inverse condition number, serial measure)",
            "",
            np.asarray(margin),
            self.bound,
            usage,
        )


@dataclass(frozen=True)
class TiltCone:
    """angle(camera axis, axis) <= half_angle [rad]: axis . camera >= cos(half_angle)."""

    half_angle: float
    axis: np.ndarray

    def rows(self, camera) -> list:
        """`camera`: 3 x n camera axes in base coordinates."""
        return [ca.mtimes(ca.DM(self.axis).T, camera) >= np.cos(self.half_angle)]

    def angle(self, camera: np.ndarray) -> np.ndarray:
        """Tilt [rad] of camera axes (n, 3) from the cone axis."""
        return np.arccos(np.clip(np.asarray(camera) @ np.asarray(self.axis), -1.0, 1.0))

    def contains(self, camera: np.ndarray, slack: float = 0.0) -> np.ndarray:
        return np.asarray(camera) @ self.axis >= math.cos(self.half_angle) - slack

    def series(self, camera: np.ndarray) -> LimitSeries:
        angle = self.angle(camera)
        return LimitSeries(
            "tilt", "camera tilt cone", "rad", angle, self.half_angle, angle / self.half_angle
        )


@dataclass(frozen=True)
class MotorLimits:
    """The limits of one motor, None where not given."""

    torque: TorqueBox | None
    speed: SpeedBox | None
    envelope: TorqueSpeedEnvelope | None


@dataclass(frozen=True)
class LimitSet:
    """All the limits of a task: per motor (A, B, C), the singularity margin, the tilt cone."""

    motors: tuple[MotorLimits, MotorLimits, MotorLimits]
    margin: SingularityMargin | None
    tilt: TiltCone | None

    @classmethod
    def of(
        cls,
        *,
        torque=None,
        speed=None,
        stall_torque=None,
        no_load_speed=None,
        min_conditioning: float = 0.0,
        tilt_cone: float | None = None,
        cone_axis=None,
    ) -> LimitSet:
        """From per-motor arrays (3,), None or NaN where a motor is not rated."""

        def rated(values, i):
            return values is not None and np.isfinite(values[i])

        motors = []
        for i, leg in enumerate(LEG_NAMES):
            motors.append(
                MotorLimits(
                    TorqueBox(leg, float(torque[i])) if rated(torque, i) else None,
                    SpeedBox(leg, float(speed[i])) if rated(speed, i) else None,
                    TorqueSpeedEnvelope(leg, float(stall_torque[i]), float(no_load_speed[i]))
                    if rated(stall_torque, i)
                    else None,
                )
            )
        margin = SingularityMargin(min_conditioning) if min_conditioning > 0 else None
        tilt = None
        if tilt_cone is not None:
            tilt = TiltCone(tilt_cone, np.asarray(cone_axis, float))
        return cls(tuple(motors), margin, tilt)

    @classmethod
    def from_config(cls, limits: LimitsConfig, task=None) -> LimitSet:
        """The `limits` section, and the task's tilt cone where it has one."""
        return cls.of(
            torque=limits.torque,
            speed=limits.speed,
            stall_torque=limits.stall_torque,
            no_load_speed=limits.no_load_speed,
            min_conditioning=limits.min_conditioning,
            tilt_cone=task.tilt_cone if task is not None else None,
            cone_axis=task.cone_axis if task is not None else None,
        )

    def series(self, torque, speed, margin, camera=None) -> list[LimitSeries]:
        """Usage of every limit for torques and speeds (N, 3), the singularity margin (N,)
        and, with a tilt cone, the camera axes in base coordinates (N, 3)."""
        out = []
        for i, m in enumerate(self.motors):
            if m.torque is not None:
                out.append(m.torque.series(torque[:, i]))
            if m.speed is not None:
                out.append(m.speed.series(speed[:, i]))
            if m.envelope is not None:
                out.append(m.envelope.series(torque[:, i], speed[:, i]))
        if self.margin is not None:
            out.append(self.margin.series(margin))
        if self.tilt is not None and camera is not None:
            out.append(self.tilt.series(camera))
        return out


def limit_series(
    traj: Trajectory, limits: LimitsConfig, *, camera=None, task=None
) -> list[LimitSeries]:
    """Usage of every limit of `limits` (and of the task's tilt cone, given the camera axis in
    base coordinates per row) along `traj`: joint torques m10 and motor speeds w10."""
    return LimitSet.from_config(limits, task).series(
        traj.tau, traj.motor_speed, traj.singularity_margin, camera
    )
