"""Feasibility reports: can these motors drive this motion, by how much margin, and if not,
where and when does a limit break? Numbers only (no CasADi, no matplotlib): the JSON is
`ReportData.to_json()`; report.html builds the page around the figures of plotting.py.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..config import LimitsConfig, MotorSet, ratings
from ..model import (
    LEG_NAMES,
    LimitSeries,
    LimitSet,
    SingularityMargin,
    Trajectory,
    rms,
    shaft_side,
)
from .findings import Finding, closure_findings, motor_findings, singularity_findings

SCHEMA_ID = "agile-wrist-report/2"


@dataclass(frozen=True)
class Violation:
    limit: str  # "peak torque", "speed", "torque-speed envelope", "singularity margin"
    t_start: float
    t_end: float
    worst: float  # the worst value in the interval (torque, speed, usage or singularity margin)
    worst_time: float
    unit: str = ""  # of `worst` ("" for a usage or a margin, which have none)

    def to_json(self) -> dict:
        return {
            "limit": self.limit,
            "t_start": self.t_start,
            "t_end": self.t_end,
            "worst": self.worst,
            "worst_time": self.worst_time,
            "unit": self.unit,
        }

    def worst_text(self) -> str:
        """The worst value with its unit, or what it is where it has none."""
        if self.unit:
            return f"{self.worst:.4g} {self.unit}"
        if self.limit == "torque-speed envelope":
            return f"{100 * self.worst:.4g} % of the envelope"
        return f"{self.worst:.4g}"


def _crossing(t, usage, i_inside, i_outside):
    """Time where usage crosses 1 between two rows (linear interpolation)."""
    u0, u1 = usage[i_outside], usage[i_inside]
    if not (np.isfinite(u0) and np.isfinite(u1)) or u1 == u0:
        return float(t[i_inside])
    frac = (1.0 - u0) / (u1 - u0)
    return float(t[i_outside] + np.clip(frac, 0, 1) * (t[i_inside] - t[i_outside]))


def violation_intervals(t, usage, value, label, unit: str = "") -> list[Violation]:
    """Intervals where usage > 1, the ends interpolated to the crossing of 1; the worst value is
    `value` where the usage peaks (for a lower bound, usage = limit / value: the smallest)."""
    bad = usage > 1.0
    out = []
    if not bad.any():
        return out
    edges = np.flatnonzero(np.diff(np.concatenate([[0], bad.view(np.int8), [0]])))
    for i0, i1 in zip(edges[0::2], edges[1::2] - 1, strict=True):
        start = float(t[i0]) if i0 == 0 else _crossing(t, usage, i0, i0 - 1)
        end = float(t[i1]) if i1 == t.size - 1 else _crossing(t, usage, i1, i1 + 1)
        seg = slice(i0, i1 + 1)
        j = i0 + int(np.argmax(usage[seg]))
        worst = float(value[j])
        out.append(Violation(label, start, end, worst, float(t[j]), unit))
    return out


def _pct(x):
    return None if x is None or not math.isfinite(x) else 100.0 * x


def _num(x):
    return None if x is None or not math.isfinite(float(x)) else float(x)


@dataclass(kw_only=True)
class MotorReport:
    name: str
    motor: str | None
    torque: np.ndarray  # what the motor delivers, per row [N m]
    speed: np.ndarray  # motor shaft speed, per row [rad/s]
    peak_torque: float
    peak_torque_time: float
    rms_torque: float
    peak_speed: float
    torque_limit: float | None
    speed_limit: float | None
    rated_torque: float | None
    stall_torque: float | None
    no_load_speed: float | None
    gear_ratio: float
    margins: dict[str, float | None]
    violations: list[Violation]
    rms_exceeded: bool

    @property
    def feasible(self) -> bool:
        return not self.violations and not self.rms_exceeded

    def to_json(self) -> dict:
        return {
            "motor": self.motor,
            "feasible": self.feasible,
            "peak_torque": self.peak_torque,
            "peak_torque_time": self.peak_torque_time,
            "rms_torque": self.rms_torque,
            "peak_speed": self.peak_speed,
            "torque_limit": _num(self.torque_limit),
            "speed_limit": _num(self.speed_limit),
            "rated_torque": _num(self.rated_torque),
            "stall_torque": _num(self.stall_torque),
            "no_load_speed": _num(self.no_load_speed),
            "gear_ratio": self.gear_ratio,
            "margins_pct": {k: _num(v) for k, v in self.margins.items()},
            "violations": [[v.t_start, v.t_end] for v in self.violations],
            "violation_details": [v.to_json() for v in self.violations],
        }


@dataclass
class ReportData:
    source: dict
    t: np.ndarray
    motors: list[MotorReport]
    torque_basis: str
    singularity_margin: np.ndarray  # per row: min(inverse condition number of K, serial measure)
    margin_limit: float  # limits.min_conditioning
    singularity_violations: list[Violation]
    closure_max: float
    usage: list[LimitSeries] = field(default_factory=list)
    reason: str | None = None  # set when the motion could not even be evaluated
    findings: list[Finding] = field(default_factory=list)  # one per failing check, with a fix

    @property
    def feasible(self) -> bool:
        return (
            self.reason is None
            and all(m.feasible for m in self.motors)
            and not self.singularity_violations
            and self.closure_max < 1e-9
        )

    def reasons(self) -> list[str]:
        if self.reason is not None:
            return [self.reason]
        out = []
        for m in self.motors:
            for v in m.violations:
                out.append(
                    f"motor {m.name}: {v.limit} exceeded from t = {v.t_start:.4g} s to "
                    f"{v.t_end:.4g} s (worst {v.worst_text()} at t = {v.worst_time:.4g} s)"
                )
            if m.rms_exceeded:
                out.append(
                    f"motor {m.name}: RMS torque {m.rms_torque:.4g} N m above its "
                    f"continuous rating {m.rated_torque:.4g} N m"
                )
        for v in self.singularity_violations:
            out.append(
                f"singularity margin (min of inverse condition number, serial measure) below "
                f"{self.margin_limit:g} from t = {v.t_start:.4g} s to {v.t_end:.4g} s "
                f"(lowest {v.worst:.3g})"
            )
        if self.closure_max >= 1e-9:
            out.append(f"closure residual {self.closure_max:.3g} (model check failed)")
        return out

    def verdict(self) -> str:
        if self.feasible:
            worst = min(
                (v for m in self.motors for v in m.margins.values() if v is not None), default=None
            )
            tail = f"; smallest margin {worst:.3g} % of a limit" if worst is not None else ""
            return f"FEASIBLE: every motor keeps every limit{tail}"
        return "NOT FEASIBLE: " + "; ".join(self.reasons())

    def to_json(self) -> dict:
        duration = float(self.t[-1] - self.t[0]) if self.t.size else 0.0
        margin = self.singularity_margin
        j = int(np.argmin(margin)) if margin.size else 0
        return {
            "schema": SCHEMA_ID,
            "feasible": self.feasible,
            "verdict": self.verdict(),
            "reasons": self.reasons(),
            "source": self.source,
            "duration": duration,
            "samples": int(self.t.size),
            "torque_basis": self.torque_basis,
            "motors": {m.name: m.to_json() for m in self.motors},
            "singularity": {
                "min_margin": _num(margin[j]) if margin.size else None,
                "time": _num(self.t[j]) if self.t.size else None,
                "limit": self.margin_limit,
                "margin_pct": _num(100 * (margin[j] / self.margin_limit - 1))
                if margin.size and self.margin_limit > 0
                else None,
                "violations": [[v.t_start, v.t_end] for v in self.singularity_violations],
            },
            "closure_residual_max": _num(self.closure_max),
            "findings": [f.to_json() for f in self.findings],
        }


def build_report(
    traj: Trajectory, limits: LimitsConfig, motors: MotorSet, source: dict
) -> ReportData:
    """Check the evaluated motion against the motors: peaks, RMS, envelope, margins,
    violation intervals, singularity margin and closure residual."""
    t = traj.t
    rate = ratings(motors, limits)
    dw = traj.ddphi[:, 0::3]
    torque, speed = shaft_side(motors.entries, traj.tau, traj.motor_speed, dw)
    usage = LimitSet.of(
        torque=rate.peak_torque,
        speed=rate.max_speed,
        stall_torque=rate.stall_torque,
        no_load_speed=rate.no_load_speed,
        min_conditioning=limits.min_conditioning,
    ).series(torque, speed, traj.singularity_margin)
    by_key = {series.key: series for series in usage}
    out = [
        _motor_report(i, t, torque[:, i], speed[:, i], motors.entries[i], rate, by_key)
        for i in range(len(LEG_NAMES))
    ]
    sing = by_key.get(SingularityMargin.key)
    sing_violations = (
        [] if sing is None else violation_intervals(t, sing.usage, sing.value, "singularity margin")
    )
    basis = (
        "motor shaft: m10 / gear + rotor inertia, viscous and Coulomb friction"
        if motors.any and any(e is not None and e.adds_dynamics for e in motors.entries)
        else "joint torque m10 (no motor data)"
    )
    closure = float(traj.closure.max())
    findings = [
        f
        for i, m in enumerate(out)
        for f in motor_findings(
            m, motors.entries[i], traj.tau[:, i], traj.motor_speed[:, i], dw[:, i], t
        )
    ]
    findings += singularity_findings(sing_violations, limits.min_conditioning)
    findings += closure_findings(closure)
    return ReportData(
        source,
        t,
        out,
        basis,
        traj.singularity_margin,
        limits.min_conditioning,
        sing_violations,
        closure,
        usage,
        findings=findings,
    )


def _motor_report(i: int, t, torque, speed, entry, rate, by_key) -> MotorReport:
    """Motor i's peaks, RMS against its rating, margins and violation intervals."""
    leg = LEG_NAMES[i]
    a_t = np.abs(torque)
    k = int(np.argmax(a_t))
    violations, margins = [], {}
    for kind, label in _LIMIT_LABELS.items():
        series = by_key.get(f"{kind}_{leg}")
        if series is not None:
            violations += violation_intervals(t, series.usage, series.value, label, series.unit)
            margins[kind] = _pct(1 - series.max_usage)
    torque_rms, rated = float(rms(t, torque)), rate.rated_torque[i]
    rms_exceeded = False
    if np.isfinite(rated):
        margins["rms"] = _pct(1 - torque_rms / rated)
        rms_exceeded = torque_rms > rated
    violations.sort(key=lambda v: v.t_start)
    return MotorReport(
        name=leg,
        motor=entry.name if entry is not None else None,
        torque=torque,
        speed=speed,
        peak_torque=float(a_t[k]),
        peak_torque_time=float(t[k]),
        rms_torque=torque_rms,
        peak_speed=float(np.abs(speed).max()),
        torque_limit=_num(rate.peak_torque[i]),
        speed_limit=_num(rate.max_speed[i]),
        rated_torque=_num(rated),
        stall_torque=_num(rate.stall_torque[i]),
        no_load_speed=_num(rate.no_load_speed[i]),
        gear_ratio=entry.gear_ratio if entry is not None else 1.0,
        margins=margins,
        violations=violations,
        rms_exceeded=rms_exceeded,
    )


_LIMIT_LABELS = {"torque": "peak torque", "speed": "speed", "envelope": "torque-speed envelope"}


def placeholder_report(source: dict, limits: LimitsConfig, reason: str) -> ReportData:
    """The report of a motion the model could not even evaluate (unreachable or singular):
    not feasible, for `reason`."""
    finding = Finding(
        "motion evaluation",
        "wrist",
        "see the detail",
        math.nan,
        math.nan,
        "",
        reason,
        "Change the motion so that every pose is reachable and away from singular poses.",
    )
    return ReportData(
        source,
        np.zeros(0),
        [],
        "",
        np.zeros(0),
        limits.min_conditioning,
        [],
        0.0,
        reason=reason,
        findings=[finding],
    )
