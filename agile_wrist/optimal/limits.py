"""The solver's back-off: every bound tightened by a fraction, so that a plan that meets the
tightened bounds at its nodes meets the true ones between them. The limits themselves are the
model room's (`model.limits`); their names stay importable from here."""

from __future__ import annotations

from dataclasses import replace

from ..model import LimitSeries, LimitSet, limit_series

__all__ = ["LimitSeries", "LimitSet", "backed_off", "limit_series"]


def backed_off(limits, task, backoff: float):
    """Limits and task with every bound tightened by the fraction `backoff`."""
    if backoff == 0:
        return limits, task
    keep = 1 - backoff

    def scale(x):
        return None if x is None else x * keep

    nlp_limits = replace(
        limits,
        torque=scale(limits.torque),
        speed=scale(limits.speed),
        stall_torque=scale(limits.stall_torque),
        no_load_speed=scale(limits.no_load_speed),
        min_conditioning=limits.min_conditioning * (1 + backoff),
    )
    nlp_task = replace(task, tilt_cone=scale(task.tilt_cone))
    return nlp_limits, nlp_task
