"""The dense re-check: a plan, exact between its nodes, evaluated with the model on a grid
`check_factor` times finer; the points where a limit breaks become constraints of the next
solve (the refinement).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import LimitSeries, Trajectory, limit_series
from ..motion import dense_fractions


@dataclass(frozen=True)
class Check:
    """A plan on the dense grid: the model's trajectory, the usage of every limit, the
    grid's (interval, fraction) and the camera axis where a tilt cone asks."""

    trajectory: Trajectory
    usage: tuple[LimitSeries, ...]
    k: np.ndarray
    theta: np.ndarray
    camera: np.ndarray | None

    @property
    def worst(self) -> float:
        """The largest usage of any limit (1 = at the limit)."""
        return max((s.max_usage for s in self.usage), default=0.0)

    def worst_series(self) -> LimitSeries:
        return max(self.usage, key=lambda s: s.max_usage)


def evaluate_plan(model, task, limits, plan, factor: int) -> Check:
    """The plan on a grid `factor` times finer than its intervals."""
    k, theta = dense_fractions(plan.n_intervals, factor)
    t, alpha, dalpha, ddalpha = plan.at(k, theta)
    traj = model.evaluate(t, alpha, dalpha, ddalpha, min_conditioning=0.0)
    camera = None
    if task.tilt_cone is not None:
        camera = model.camera_path(alpha, task.camera_axis)
    usage = limit_series(traj, limits, camera=camera, task=task)
    return Check(traj, tuple(usage), k, theta, camera)


def hidden_margin_points(
    model, plan, traj, k, theta, margin_limit: float, factor: int, zoom: int = 16
) -> dict[int, list[float]]:
    """Points between dense rows where the singularity margin dips below its limit.

    A fold region can be narrower than the re-check grid when the platform crosses it fast;
    around every local minimum of the sampled margin below twice the limit, the stretch to
    the neighbouring rows is sampled `zoom` times finer and the points below the limit are
    returned as (interval, fractions) for the refinement."""
    margin = traj.singularity_margin
    if margin_limit <= 0 or margin.size < 3:
        return {}
    inner = np.arange(1, margin.size - 1)
    minima = inner[
        (margin[inner] <= margin[inner - 1])
        & (margin[inner] <= margin[inner + 1])
        & (margin[inner] < 2 * margin_limit)
    ]
    if minima.size == 0:
        return {}
    ks, ths = [], []
    step = 1.0 / factor
    for i in minima:
        for kk, lo, hi in ((k[i], theta[i] - step, theta[i] + step),):
            for th in np.linspace(lo, hi, 2 * zoom + 1):
                if th < 0:
                    kk2, th2 = kk - 1, th + 1
                elif th > 1:
                    kk2, th2 = kk + 1, th - 1
                else:
                    kk2, th2 = kk, th
                if 0 <= kk2 < plan.n_intervals:
                    ks.append(int(kk2))
                    ths.append(float(th2))
    ks, ths = np.array(ks), np.array(ths)
    t, alpha, dalpha, ddalpha = plan.at(ks, ths)
    fine = model.evaluate(t, alpha, dalpha, ddalpha, min_conditioning=0.0)
    out: dict[int, list[float]] = {}
    for kk, th, m in zip(ks, ths, fine.singularity_margin, strict=True):
        if m < margin_limit:
            out.setdefault(int(kk), []).append(th)
    return out


def violated_points(usage, k, theta, level) -> dict[int, list[float]]:
    """The dense points (interval, fractions) where some limit's usage exceeds `level`."""
    bad = np.zeros(k.size, bool)
    for series in usage:
        bad |= series.usage > level
    extra: dict[int, list[float]] = {}
    for kk, th in zip(k[bad], theta[bad], strict=True):
        extra.setdefault(int(kk), []).append(float(th))
    return extra


def arc_midpoints(usage, k, level: float, near: float) -> dict[int, list[float]]:
    """The midpoints of the intervals where a limit that exceeds `level` somewhere on the
    dense grid is above `near` (within the back-off of its bound). On an arc where a limit is
    held, the motion bulges over it between the nodes of every interval; refining only the
    worst interval moves the bulge to a neighbour (measured on one arc of motor A's torque:
    intervals 29, 28 and 31 in three refinements). Over 27 random minimum-time tasks this
    cut the refinements from 25 to 18 at 40 nodes (9.9 -> 8.5 s) and from 11 to 8 at 60
    (7.7 -> 7.6 s)."""
    mark = np.zeros(k.size, bool)
    for series in usage:
        if np.any(series.usage > level):
            mark |= series.usage > near
    return {int(kk): [0.5] for kk in np.unique(k[mark])}


def merge_points(extra, more) -> dict[int, list[float]]:
    """The union of two sets of points (interval -> sorted fractions)."""
    out = {k: list(v) for k, v in extra.items()}
    for k, v in more.items():
        out.setdefault(k, [])
        out[k] = sorted(set(out[k]) | set(v))
    return out
