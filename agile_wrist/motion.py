"""Prescribed platform motions: the paper's cosine law (3) and tabulated CSV motions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import MotionConfig, MotionLaw
from .results import read_motion_csv
from .spline import cubic_spline


@dataclass(frozen=True)
class SampledMotion:
    """Times (N,) [s] and Euler angles with their derivatives (N, 3) [rad, rad/s, rad/s^2]."""

    t: np.ndarray
    alpha: np.ndarray
    dalpha: np.ndarray
    ddalpha: np.ndarray


def cosine_law(t, amplitude, period, offset=None) -> SampledMotion:
    """Eq. (3): alpha_l(t) = offset_l + A_l (1 - cos(2 pi t / period)) and its derivatives."""
    t = np.asarray(t, float)
    amplitude = np.asarray(amplitude, float)
    offset = np.zeros(3) if offset is None else np.asarray(offset, float)
    w = 2 * np.pi / period
    c, s = np.cos(w * t)[:, None], np.sin(w * t)[:, None]
    return SampledMotion(t, offset + amplitude * (1 - c), amplitude * w * s, amplitude * w**2 * c)


def sample_motion(motion: MotionConfig) -> SampledMotion:
    """The motion of a config's `motion` section, sampled (SPEC.md section 6)."""
    if motion.law is MotionLaw.COSINE:
        t = np.linspace(0.0, motion.duration, motion.samples)
        return cosine_law(t, motion.amplitude, motion.period, motion.offset)
    table = read_motion_csv(motion.file)
    if motion.samples is not None:
        t = np.linspace(table.t[0], table.t[-1], motion.samples)
        if table.dalpha is None:
            return SampledMotion(t, *cubic_spline(table.t, table.alpha, t))
        alpha = cubic_spline(table.t, table.alpha, t)[0]
        dalpha, ddalpha, _ = cubic_spline(table.t, table.dalpha, t)
        return SampledMotion(t, alpha, dalpha, ddalpha)
    # The file's own rows; the derivatives it lacks come from a spline of the next-lower one.
    dalpha, ddalpha = table.dalpha, table.ddalpha
    if dalpha is None:
        _, dalpha, spline_dd = cubic_spline(table.t, table.alpha, table.t)
        ddalpha = spline_dd if ddalpha is None else ddalpha
    elif ddalpha is None:
        ddalpha = cubic_spline(table.t, table.dalpha, table.t)[1]
    return SampledMotion(table.t, table.alpha, dalpha, ddalpha)
