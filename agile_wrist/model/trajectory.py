"""A sampled motion of the wrist with its joint motion and torques, as plain numpy arrays."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Trajectory:
    """A sampled motion of the wrist with its torques, arrays over N samples (SI units).

    alpha, dalpha, ddalpha (N, 3): Euler angles of eq. (4) and their derivatives;
    phi, dphi, ddphi (N, 9): (phi10, phi21, phi32) of legs A, B, C and derivatives;
    tau (N, 3): motor torques m10 [N m]; omega (N, 3): platform angular velocity (base);
    conditioning (N,): inverse condition number of the wrist Jacobian; leg_det (N, 3);
    closure (N,): closure residual of eq. (5); kinetic, potential (N,) [J].
    """

    t: np.ndarray
    alpha: np.ndarray
    dalpha: np.ndarray
    ddalpha: np.ndarray
    phi: np.ndarray
    dphi: np.ndarray
    ddphi: np.ndarray
    tau: np.ndarray
    omega: np.ndarray
    conditioning: np.ndarray
    leg_det: np.ndarray
    closure: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray

    @property
    def singularity_margin(self) -> np.ndarray:
        """The smaller of the inverse condition number of K and the serial measure
        min_X |z1 . (z2 x z3)| (N,): 0 at any singularity, serial or parallel."""
        return np.minimum(self.conditioning, np.abs(self.leg_det).min(axis=1))

    @property
    def motor_speed(self) -> np.ndarray:
        """w10 of legs A, B, C (N, 3) [rad/s]."""
        return self.dphi[:, 0::3]


def rms(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Time-weighted RMS along axis 0: sqrt(integral(y^2 dt) / duration), trapezoidal rule."""
    t = np.asarray(t, float)
    if t.size < 2 or t[-1] == t[0]:
        return np.sqrt(np.mean(np.asarray(y) ** 2, axis=0))
    return np.sqrt(np.trapezoid(np.asarray(y) ** 2, t, axis=0) / (t[-1] - t[0]))
