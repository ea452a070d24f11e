"""The path-coordinate form of a motion along a fixed geodesic: knots and the coefficients of
the torques, speeds and pose measures as functions of (s_ddot, b = s_dot^2), shared by the
Ipopt transcription (geodesic.py) and the reachability solver (reachability.py)."""

from __future__ import annotations

import numpy as np

from ..model import call_mapped
from ..motion import GeodesicPath


def path_coefficients(model, camera_axis, path: GeodesicPath, s: np.ndarray) -> dict:
    """a, B, c (P, 3), w_hat (P, 3), margin (P,), reach, camera, serial (P, 3) along the path."""
    f = model.inverse_dynamics_function()
    alpha, d1, d2 = path.euler(s)
    zero = np.zeros_like(alpha)
    c = call_mapped(f, alpha, zero, zero)["tau"]
    a = call_mapped(f, alpha, zero, d1)["tau"] - c
    b = call_mapped(f, alpha, d1, d2)["tau"] - c
    state = call_mapped(model.state_function(camera_axis), alpha, d1)
    return {
        "a": a.T,
        "B": b.T,
        "c": c.T,
        "w_hat": state["w10"].T,
        "margin": state["margin"].ravel(),
        "reach": state["reach"].T,
        "camera": state["camera"].T,
        "serial": state["serial"].T,
        "alpha": alpha,
    }


def knots(path: GeodesicPath, nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Path knots (about `nodes` intervals shared by the segments, at least 2 each) and the
    indices of the segment junctions (where the motion stops)."""
    per = max(2, int(round(nodes / path.n_segments)))
    s = np.concatenate(
        [
            j + np.linspace(0, 1, per + 1)[: (None if j == path.n_segments - 1 else -1)]
            for j in range(path.n_segments)
        ]
    )
    return s, np.arange(0, s.size, per)
