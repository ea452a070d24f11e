"""The geodesic minimum-time problem handed to TOPP-RA (an independent implementation of
time-optimal path parameterisation), for the tests and scripts/bench.py."""

from __future__ import annotations

import numpy as np
import toppra
from toppra.interpolator import AbstractGeometricPath


class EulerGeodesic(AbstractGeometricPath):
    """A GeodesicPath's Euler angles and their path derivatives, s in [0, 1]."""

    def __init__(self, path):
        self.path = path

    def __call__(self, ss, order=0):
        out = self.path.euler(np.atleast_1d(ss))[order]
        return out[0] if np.ndim(ss) == 0 else out

    @property
    def dof(self):
        return 3

    @property
    def path_interval(self):
        return np.array([0.0, 1.0])


def torque_box(model, limit: float):
    """|m10| <= limit on every motor, through the model's inverse dynamics."""
    f = model.inverse_dynamics_function()

    def inv_dyn(q, qd, qdd):
        return np.asarray(f(q, qd, qdd), float).ravel()

    return toppra.constraint.JointTorqueConstraint(
        inv_dyn, np.array([[-limit, limit]] * 3), np.zeros(3)
    )
