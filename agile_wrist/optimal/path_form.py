"""The path-coordinate form of a motion along a fixed geodesic: knots and the coefficients of
the torques, speeds and pose measures as functions of (s_ddot, b = s_dot^2), shared by the
Ipopt transcription (geodesic.py) and the reachability solver (reachability.py)."""

from __future__ import annotations

import numpy as np

from ..config import CompileMode
from ..model import call_mapped, with_compiler
from ..motion import GeodesicPath


def path_coefficients(
    model, camera_axis, path: GeodesicPath, s: np.ndarray, compile_mode=None
) -> dict:
    """a, B, c (P, 3), w_hat (P, 3), margin (P,), reach, camera, serial (P, 3) along the path
    (Model.path_form_function at the path points, in one batched call). `compile_mode`
    (config.CompileMode) selects the C build of that function; AUTO falls back to the CasADi
    VM without a C compiler."""
    alpha, d1, d2 = path.euler(s)
    f = model.path_form_function(camera_axis)

    def compiled():
        values = model.compiled_path_form(camera_axis).batch(alpha, d1, d2)
        return dict(zip(f.name_out(), values, strict=True))

    def vm():
        return {name: value.T for name, value in call_mapped(f, alpha, d1, d2).items()}

    coef, _ = with_compiler(compiled, vm, compile_mode or CompileMode.OFF, "the path form")
    coef["margin"] = coef["margin"].ravel()
    coef["alpha"] = alpha
    return coef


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


def knot_times(b: np.ndarray, ds: np.ndarray) -> np.ndarray:
    """The times at the knots of a profile b = s_dot^2 with s_ddot constant on each interval:
    the interval takes 2 ds / (sqrt(b_k) + sqrt(b_k+1)), inf where both ends are at rest."""
    sq = np.sqrt(b)
    with np.errstate(divide="ignore"):
        dt = 2 * ds / (sq[:-1] + sq[1:])
    return np.concatenate([[0.0], np.cumsum(dt)])
