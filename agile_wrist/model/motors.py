"""The motor law, written once: every command that knows of motors (the report, the
simulator's plant and feed-forward, the MuJoCo export) takes it from here.

Motor X has a gear ratio N (motor turns per link turn), a rotor inertia J, viscous friction b
and Coulomb friction c, all on the motor side. Delivering the shaft torque tau_m, it turns its
proximal link with

    m10 = N tau_m - L,   L = N^2 J dw10/dt + N^2 b w10 + N c f(N w10),

L the joint-side torque the motor spends on itself (`losses`; MuJoCo calls its coefficients
armature N^2 J, damping N^2 b and frictionloss N c). f is sign(w), or its smoothing
tanh(w / w_s) at the shaft speed scale w_s where an integrator needs a continuous right-hand
side. The shaft torque a joint motion needs is tau_m = (m10 + L) / N (`shaft`), at shaft speed
N w10.

Saturation: the shaft torque is held within +-min(peak, stall (1 - |N w10| / no_load)), the
peak torque and the linear torque-speed envelope at the present shaft speed (`torque_limit`);
an unrated limit is infinite.

`MotorLaw.of(motors, limits)` gives the three motors of a config (a motor without an entry:
N = 1, no losses, the `limits` section's ratings); the methods take numpy arrays or CasADi
expressions alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..config import Motor, MotorSet, ratings


def _symbolic(*xs) -> bool:
    return any(isinstance(x, (ca.SX, ca.MX)) for x in xs)


@dataclass(frozen=True)
class MotorLaw:
    """Per motor (arrays of the same shape, (3,) for a config's motors): gear ratio, rotor
    inertia [kg m^2], viscous [N m s/rad] and Coulomb [N m] friction (motor side); the shaft
    ratings peak torque, stall torque [N m] and no-load speed [rad/s] (inf where not rated)."""

    gear: np.ndarray
    rotor_inertia: np.ndarray
    viscous: np.ndarray
    coulomb: np.ndarray
    peak: np.ndarray
    stall: np.ndarray
    no_load: np.ndarray

    @classmethod
    def of(cls, motors: MotorSet, limits) -> MotorLaw:
        """The config's three motors, their ratings from `ratings` (entry, else limits)."""

        def field(name, default):
            return np.array(
                [default if m is None else float(getattr(m, name)) for m in motors.entries]
            )

        rate = ratings(motors, limits)

        def rated(x):
            return np.where(np.isfinite(x), x, np.inf)

        return cls(
            field("gear_ratio", 1.0),
            field("rotor_inertia", 0.0),
            field("viscous_friction", 0.0),
            field("coulomb_friction", 0.0),
            rated(rate.peak_torque),
            rated(rate.stall_torque),
            rated(rate.no_load_speed),
        )

    @classmethod
    def of_motor(cls, motor: Motor) -> MotorLaw:
        """One motor entry alone (scalars; its own ratings)."""

        def rated(x):
            return np.inf if x is None else float(x)

        return cls(
            np.float64(motor.gear_ratio),
            np.float64(motor.rotor_inertia),
            np.float64(motor.viscous_friction),
            np.float64(motor.coulomb_friction),
            rated(motor.peak_torque),
            rated(motor.stall_torque),
            rated(motor.no_load_speed),
        )

    # the joint-side coefficients of the losses
    @property
    def armature(self):
        return self.gear**2 * self.rotor_inertia

    @property
    def damping(self):
        return self.gear**2 * self.viscous

    @property
    def frictionloss(self):
        return self.gear * self.coulomb

    def losses(self, w10, dw10, coulomb_speed: float | None = None):
        """L, the joint-side torque the motor spends on itself; Coulomb friction as sign, or
        smoothed as tanh at `coulomb_speed` [rad/s, shaft side]."""
        if _symbolic(w10, dw10):
            n, j, b, c = (
                ca.DM(x) for x in (self.gear, self.rotor_inertia, self.viscous, self.coulomb)
            )
            friction = (
                ca.sign(n * w10) if coulomb_speed is None else ca.tanh(n * w10 / coulomb_speed)
            )
        else:
            n, j, b, c = self.gear, self.rotor_inertia, self.viscous, self.coulomb
            shaft_speed = n * np.asarray(w10)
            friction = (
                np.sign(shaft_speed)
                if coulomb_speed is None
                else np.tanh(shaft_speed / coulomb_speed)
            )
        return n**2 * j * dw10 + n**2 * b * w10 + n * c * friction

    def shaft(self, m10, w10, dw10):
        """(shaft torque tau_m = (m10 + L) / N [N m], shaft speed N w10 [rad/s]) of a joint
        motion, Coulomb friction exact (sign)."""
        n = self.gear
        tau = (
            m10 / n
            + self.rotor_inertia * n * dw10
            + self.viscous * n * w10
            + self.coulomb * np.sign(w10)
        )
        return tau, n * w10

    def torque_limit(self, w10):
        """The shaft torque the motor can give at joint speed w10 (peak and envelope)."""
        if _symbolic(w10):
            n = ca.DM(self.gear)
            slope = ca.fmax(0, 1 - ca.fabs(n * w10) / ca.DM(self.no_load))
            return ca.fmin(ca.DM(self.peak), ca.DM(self.stall) * slope)
        slope = np.maximum(0.0, 1 - np.abs(self.gear * w10) / self.no_load)
        return np.minimum(self.peak, self.stall * slope)

    def joint_limit(self) -> np.ndarray:
        """The largest joint-side torque at rest, N min(peak, stall) [N m] (inf: unrated)."""
        return self.gear * np.minimum(self.peak, self.stall)


def shaft_side(entries, m10, w10, dw10) -> tuple[np.ndarray, np.ndarray]:
    """(torque, speed) (N, 3) each motor delivers at its shaft for the joint motion (m10, w10,
    dw10: (N, 3)), Coulomb friction exact; the joint side for a leg without a motor entry."""
    shaft = [
        MotorLaw.of_motor(entry).shaft(m10[:, i], w10[:, i], dw10[:, i])
        if entry is not None
        else (m10[:, i].copy(), w10[:, i].copy())
        for i, entry in enumerate(entries)
    ]
    return np.column_stack([s[0] for s in shaft]), np.column_stack([s[1] for s in shaft])
