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


def torque_box(model, limit, interpolation: bool = False):
    """|m10_i| <= limit (one number, or one per motor) through the model's inverse dynamics.
    TOPP-RA's default discretisation imposes it at the grid points only (collocation); with
    `interpolation`, also at the next grid point with the same path acceleration: the rows of
    our transcription."""
    f = model.inverse_dynamics_function()
    limit = np.broadcast_to(np.asarray(limit, float), (3,))

    def inv_dyn(q, qd, qdd):
        return np.asarray(f(q, qd, qdd), float).ravel()

    constraint = toppra.constraint.JointTorqueConstraint(
        inv_dyn, np.column_stack([-limit, limit]), np.zeros(3)
    )
    if interpolation:
        constraint.discretization_type = toppra.constraint.DiscretizationType.Interpolation
    return constraint
