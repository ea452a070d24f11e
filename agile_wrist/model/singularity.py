"""How close a pose is to a singularity, and when that is worth a word to the user.

Two measures (docs/conventions.md, "Singularities"):
- serial, per leg: z1 . (z2 x z3), zero where the leg is folded or stretched flat;
- parallel: the inverse condition number of the wrist Jacobian K (w10 = K omega).
The singularity margin is the smaller of the two. When all three legs fold together their
1/det scales cancel in K's condition number, so the serial measure must be checked too.
"""

from __future__ import annotations

import numpy as np

SERIAL_ZERO = 1e-9  # |z1 . (z2 x z3)| below this: the leg is folded flat, K is undefined
# Below this inverse condition number the torques are amplified tenfold or more against a
# well-conditioned pose (the paper's wrist is 0.43 at home): worth a warning.
NEAR_SINGULAR = 0.05


def inverse_condition_numbers(jac: np.ndarray, leg_det: np.ndarray) -> np.ndarray:
    """s_min / s_max of the wrist Jacobians K (n, 3, 3); 0 where K is undefined: a leg
    folded or stretched flat (|z1 . (z2 x z3)| < SERIAL_ZERO; when all legs fold together
    their 1/det scales cancel in the ratio, so it must be caught here) or K not finite."""
    finite = np.isfinite(jac).all(axis=(1, 2)) & (np.abs(leg_det).min(axis=1) >= SERIAL_ZERO)
    sv = np.linalg.svd(np.where(finite[:, None, None], jac, 0.0), compute_uv=False)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(finite & (sv[:, 0] > 0), sv[:, 2] / sv[:, 0], 0.0)


def near_singular_warning(t: np.ndarray, conditioning: np.ndarray) -> str | None:
    """A warning where a motion comes within NEAR_SINGULAR of a parallel singularity."""
    j = int(np.argmin(conditioning))
    if conditioning[j] >= NEAR_SINGULAR:
        return None
    return (
        f"the motion comes near a singularity (inverse condition "
        f"number {conditioning[j]:.3g} < {NEAR_SINGULAR} at t = {t[j]:.4g} s); "
        "the torques there are sensitive to the pose"
    )
