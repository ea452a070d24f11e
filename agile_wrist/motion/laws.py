"""Prescribed platform motions: the paper's cosine law (3) and tabulated CSV motions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import MotionConfig, MotionLaw
from .spline import cubic_spline, hermite
from .tables import MotionTable, read_motion_csv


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


def sample_motion(motion: MotionConfig, refine: int = 1) -> SampledMotion:
    """The motion of a config's `motion` section, sampled at `samples` instants from 0 to
    `duration`, both included; `refine` > 1 puts refine - 1 more instants between
    consecutive samples."""
    if motion.law is MotionLaw.COSINE:
        t = np.linspace(0.0, motion.duration, (motion.samples - 1) * refine + 1)
        return cosine_law(t, motion.amplitude, motion.period, motion.offset)
    table = read_motion_csv(motion.file)
    if refine > 1:
        return refine_table(table, refine)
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


def _interpolate(table: MotionTable, k: np.ndarray, theta: np.ndarray) -> SampledMotion:
    """The motion at fractions `theta` of row intervals `k`: cubic Hermite interpolation of
    (alpha, dalpha) where the file has rates (exact where alpha is piecewise quadratic with
    breaks at rows, as in `optimize` output), else the not-a-knot spline."""
    t = table.t
    tq = t[k] + theta * (t[k + 1] - t[k])
    if table.dalpha is None:
        alpha, dalpha, ddalpha = cubic_spline(t, table.alpha, tq)
        return SampledMotion(tq, alpha, dalpha, ddalpha)
    alpha, dalpha, ddalpha = hermite(
        table.alpha[k],
        table.alpha[k + 1],
        table.dalpha[k],
        table.dalpha[k + 1],
        (t[k + 1] - t[k])[:, None],
        theta[:, None],
    )
    return SampledMotion(tq, alpha, dalpha, ddalpha)


def table_at(table: MotionTable, times) -> SampledMotion:
    """A tabulated motion at arbitrary `times` within its rows (see _interpolate)."""
    t = table.t
    times = np.clip(np.asarray(times, float), t[0], t[-1])
    k = np.clip(np.searchsorted(t, times, side="right") - 1, 0, t.size - 2)
    theta = (times - t[k]) / (t[k + 1] - t[k])
    return _interpolate(table, k, theta)


def refine_table(table: MotionTable, refine: int) -> SampledMotion:
    """A tabulated motion with refine - 1 instants between rows (see _interpolate); the rows
    keep their own values."""
    t = table.t
    frac = np.arange(refine) / refine
    k = np.append(np.repeat(np.arange(t.size - 1), refine), t.size - 2)
    theta = np.append(np.tile(frac, t.size - 1), 1.0)
    out = _interpolate(table, k, theta)
    if table.dalpha is None:
        return out
    alpha, dalpha, ddalpha = out.alpha, out.dalpha, out.ddalpha
    rows = np.append(np.flatnonzero(theta == 0), theta.size - 1)  # positions of the file's rows
    idx = np.append(k[theta == 0], t.size - 1)
    alpha[rows], dalpha[rows] = table.alpha[idx], table.dalpha[idx]
    if table.ddalpha is not None:
        ddalpha[rows] = table.ddalpha[idx]
    return SampledMotion(out.t, alpha, dalpha, ddalpha)
