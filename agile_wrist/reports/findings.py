"""What each failing check of a report found, and one sentence on what would fix it.

A finding covers one check behind the verdict: a peak limit (torque, speed) broken over
intervals, the torque-speed envelope left at some operating points, an RMS rating broken over
the whole motion, the singularity margin. The fix is computed where the motor data allows it:
the smallest rating that passes, and the range of gear ratios that would pass with the same
motor (the shaft torque m10 / n + J_r n dw10 + b n w10 + c sign(w10) and speed n w10 are
re-evaluated for each ratio n, every rating of the motor checked at once).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..config import Motor
from ..model import MotorLaw, rms


@dataclass(frozen=True)
class Finding:
    check: str  # "peak torque", "speed", "torque-speed envelope", "RMS torque", ...
    subject: str  # "motor A", ..., or "wrist"
    where: str  # "t = 0.1 s to 0.3 s; ..." or "the whole motion"
    value: float  # the worst value (peak, RMS, envelope usage, lowest margin)
    limit: float
    unit: str
    detail: str  # e.g. the heat-budget share, the operating points outside
    fix: str  # one sentence

    def to_json(self) -> dict:
        return {
            "check": self.check,
            "subject": self.subject,
            "where": self.where,
            "value": _finite(self.value),
            "limit": _finite(self.limit),
            "unit": self.unit,
            "detail": self.detail,
            "fix": self.fix,
        }


def _finite(x):
    return float(x) if x is not None and math.isfinite(float(x)) else None


def _intervals_text(violations) -> str:
    parts = [f"t = {v.t_start:.4g} s to {v.t_end:.4g} s" for v in violations[:4]]
    more = len(violations) - len(parts)
    return "; ".join(parts) + (f"; and {more} more" if more > 0 else "")


def _passes(motor: Motor, m10, w10, dw10, t) -> bool:
    """Every rating the motor has, checked at the shaft for this joint motion."""
    tau, w = MotorLaw.of_motor(motor).shaft(m10, w10, dw10)
    a_tau, a_w = np.abs(tau), np.abs(w)
    if motor.peak_torque is not None and a_tau.max() > motor.peak_torque:
        return False
    if motor.max_speed is not None and a_w.max() > motor.max_speed:
        return False
    if motor.stall_torque is not None and motor.no_load_speed is not None:
        if (a_tau / motor.stall_torque + a_w / motor.no_load_speed).max() > 1.0:
            return False
    return not (motor.rated_torque is not None and rms(t, tau) > motor.rated_torque)


def passing_gear_ratios(
    motor: Motor, m10, w10, dw10, t, span: float = 20.0, points: int = 241
) -> tuple[float, float] | None:
    """The interval of gear ratios, nearest the motor's own, for which every rating passes
    (searched over [n / span, n span] on a geometric grid, the ends refined by bisection to
    0.1 %); None if no ratio in that range passes."""
    n0 = motor.gear_ratio
    grid = n0 * np.geomspace(1.0 / span, span, points)

    def ok(n):
        return _passes(replace(motor, gear_ratio=float(n)), m10, w10, dw10, t)

    good = np.array([ok(n) for n in grid])
    if not good.any():
        return None
    idx = np.flatnonzero(good)
    j = idx[np.argmin(np.abs(np.log(grid[idx] / n0)))]
    lo, hi = j, j
    while lo > 0 and good[lo - 1]:
        lo -= 1
    while hi < grid.size - 1 and good[hi + 1]:
        hi += 1

    def edge(inside, outside):
        a, b = inside, outside  # ok(a), not ok(b)
        while abs(math.log(b / a)) > 1e-3:
            mid = math.sqrt(a * b)
            a, b = (mid, b) if ok(mid) else (a, mid)
        return a

    low = grid[lo] if lo == 0 else edge(grid[lo], grid[lo - 1])
    high = grid[hi] if hi == grid.size - 1 else edge(grid[hi], grid[hi + 1])
    return float(low), float(high)


def _gear_sentence(motor: Motor | None, m10, w10, dw10, t) -> str:
    if motor is None:
        return ""
    found = passing_gear_ratios(motor, m10, w10, dw10, t)
    n = motor.gear_ratio
    if found is None:
        return f" No gear ratio from {n / 20:.3g} to {n * 20:.3g} makes this motor pass."
    low, high = found
    if high >= n * 20 * 0.999:
        return f" A gear ratio of at least {low:.3g} (now {n:.3g}) would pass every rating."
    return f" A gear ratio from {low:.3g} to {high:.3g} (now {n:.3g}) would pass every rating."


def motor_findings(m, motor: Motor | None, m10, w10, dw10, t) -> list[Finding]:
    """The findings of one motor report `m` (a MotorReport), with `motor` its entry (None
    without motor data) and (m10, w10, dw10) the joint motion behind it."""
    if motor is not None:  # the ratings the report checked (the limits section's fill gaps)
        motor = replace(
            motor,
            peak_torque=m.torque_limit,
            max_speed=m.speed_limit,
            rated_torque=m.rated_torque,
            stall_torque=m.stall_torque,
            no_load_speed=m.no_load_speed,
        )
    gear = None  # computed once, only if something fails

    def gear_text():
        nonlocal gear
        if gear is None:
            gear = _gear_sentence(motor, m10, w10, dw10, t)
        return gear

    by_limit: dict[str, list] = {}
    for v in m.violations:
        by_limit.setdefault(v.limit, []).append(v)
    out = []
    for limit, finding in _FINDINGS.items():
        if limit in by_limit:
            out.append(finding(m, _intervals_text(by_limit[limit]), t, gear_text))
    if m.rms_exceeded:
        out.append(_rms_finding(m, gear_text))
    return out


def _peak_torque_finding(m, when: str, t, gear_text) -> Finding:
    return Finding(
        "peak torque",
        f"motor {m.name}",
        when,
        m.peak_torque,
        m.torque_limit,
        "N m",
        f"peak |torque| {m.peak_torque:.4g} N m at t = {m.peak_torque_time:.4g} s, "
        f"{100 * m.peak_torque / m.torque_limit:.4g} % of the limit",
        f"A peak rating of at least {m.peak_torque:.4g} N m would pass." + gear_text(),
    )


def _speed_finding(m, when: str, t, gear_text) -> Finding:
    return Finding(
        "speed",
        f"motor {m.name}",
        when,
        m.peak_speed,
        m.speed_limit,
        "rad/s",
        f"peak |speed| {m.peak_speed:.4g} rad/s, "
        f"{100 * m.peak_speed / m.speed_limit:.4g} % of the limit",
        f"A speed rating of at least {m.peak_speed:.4g} rad/s would pass." + gear_text(),
    )


def _envelope_finding(m, when: str, t, gear_text) -> Finding:
    """The worst operating point outside the envelope, and the stall torque (or no-load
    speed) that would take every point inside."""
    stall, no_load = m.stall_torque, m.no_load_speed
    use = np.abs(m.torque) / stall + np.abs(m.speed) / no_load
    outside = np.flatnonzero(use > 1.0)
    k = int(np.argmax(use))
    detail = (
        f"{outside.size} of {use.size} operating points outside; worst at t = {t[k]:.4g} s: "
        f"torque {m.torque[k]:.4g} N m at speed {m.speed[k]:.4g} rad/s "
        f"({100 * use[k]:.4g} % of the envelope)"
    )
    a_w = np.abs(m.speed)
    if a_w.max() >= no_load:
        fix = (
            f"The speed reaches the no-load speed {no_load:.4g} rad/s, so no stall torque "
            f"helps: a no-load speed above {a_w.max():.4g} rad/s is needed."
        )
    else:
        need = float(np.max(np.abs(m.torque) / (1.0 - a_w / no_load)))
        fix = f"A stall torque of at least {need:.4g} N m (same no-load speed) would pass."
    return Finding(
        "torque-speed envelope",
        f"motor {m.name}",
        when,
        float(use[k]),
        1.0,
        "usage",
        detail,
        fix + gear_text(),
    )


def _rms_finding(m, gear_text) -> Finding:
    share = (m.rms_torque / m.rated_torque) ** 2
    return Finding(
        "RMS torque",
        f"motor {m.name}",
        "the whole motion",
        m.rms_torque,
        m.rated_torque,
        "N m",
        f"RMS {m.rms_torque:.4g} N m against a continuous rating of "
        f"{m.rated_torque:.4g} N m: {100 * share:.4g} % of the heat budget "
        f"(heat goes as torque squared)",
        f"A continuous rating of at least {m.rms_torque:.4g} N m would pass." + gear_text(),
    )


# the findings of the limits a violation interval can break, in the report's order
_FINDINGS = {
    "peak torque": _peak_torque_finding,
    "speed": _speed_finding,
    "torque-speed envelope": _envelope_finding,
}


def singularity_findings(violations, margin_limit: float) -> list[Finding]:
    if not violations:
        return []
    worst = min(violations, key=lambda v: v.worst)
    return [
        Finding(
            "singularity margin",
            "wrist",
            _intervals_text(violations),
            worst.worst,
            margin_limit,
            "",
            f"lowest margin {worst.worst:.3g} at t = {worst.worst_time:.4g} s against "
            f"{margin_limit:.3g} (min of K's inverse condition number and the serial measure)",
            "Move the path away from that orientation, or re-plan it with agile-wrist "
            "optimize, which keeps limits.min_conditioning along the whole motion.",
        )
    ]


def closure_findings(closure_max: float) -> list[Finding]:
    if closure_max < 1e-9:
        return []
    return [
        Finding(
            "closure residual",
            "wrist",
            "the whole motion",
            closure_max,
            1e-9,
            "",
            "the legs do not meet at the platform: the kinematics did not converge",
            "This is a model failure, not a motor one: please report it with the config.",
        )
    ]
