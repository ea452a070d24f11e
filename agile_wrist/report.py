"""Feasibility reports: can these motors drive this motion, by how much margin, and if not,
where and when does a limit break? Numbers only (no CasADi, no matplotlib): the JSON is
`ReportData.to_json()`, the HTML is built by `report_html` around the figures of plotting.py.
"""

from __future__ import annotations

import base64
import html
import math
from dataclasses import dataclass, field

import numpy as np

from .config import LEG_NAMES, LimitsConfig
from .feasibility import LimitSeries, usage_series
from .motors import MotorSet, ratings
from .results import Trajectory, rms

SCHEMA_ID = "agile-wrist-report/1"


@dataclass(frozen=True)
class Violation:
    limit: str  # "peak torque", "speed", "torque-speed envelope", "singularity margin"
    t_start: float
    t_end: float
    worst: float  # the worst value in the interval (torque, speed, usage or conditioning)
    worst_time: float

    def to_json(self) -> dict:
        return {
            "limit": self.limit,
            "t_start": self.t_start,
            "t_end": self.t_end,
            "worst": self.worst,
            "worst_time": self.worst_time,
        }


def _crossing(t, usage, i_inside, i_outside):
    """Time where usage crosses 1 between two rows (linear interpolation)."""
    u0, u1 = usage[i_outside], usage[i_inside]
    if not (np.isfinite(u0) and np.isfinite(u1)) or u1 == u0:
        return float(t[i_inside])
    frac = (1.0 - u0) / (u1 - u0)
    return float(t[i_outside] + np.clip(frac, 0, 1) * (t[i_inside] - t[i_outside]))


def violation_intervals(t, usage, value, label) -> list[Violation]:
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
        out.append(Violation(label, start, end, worst, float(t[j])))
    return out


def _pct(x):
    return None if x is None or not math.isfinite(x) else 100.0 * x


def _num(x):
    return None if x is None or not math.isfinite(float(x)) else float(x)


@dataclass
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
    conditioning: np.ndarray
    min_conditioning: float
    singularity_violations: list[Violation]
    closure_max: float
    usage: list[LimitSeries] = field(default_factory=list)
    reason: str | None = None  # set when the motion could not even be evaluated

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
                    f"{v.t_end:.4g} s (worst {v.worst:.4g} at t = {v.worst_time:.4g} s)"
                )
            if m.rms_exceeded:
                out.append(
                    f"motor {m.name}: RMS torque {m.rms_torque:.4g} N m above its "
                    f"continuous rating {m.rated_torque:.4g} N m"
                )
        for v in self.singularity_violations:
            out.append(
                f"singularity margin (min of inverse condition number, serial measure) below "
                f"{self.min_conditioning:g} from t = {v.t_start:.4g} s to {v.t_end:.4g} s "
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
            tail = f"; smallest margin {worst:.3g} %" if worst is not None else ""
            return f"FEASIBLE: every motor keeps every limit{tail}"
        return "NOT FEASIBLE: " + "; ".join(self.reasons())

    def to_json(self) -> dict:
        duration = float(self.t[-1] - self.t[0]) if self.t.size else 0.0
        j = int(np.argmin(self.conditioning)) if self.conditioning.size else 0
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
                "min_conditioning": _num(self.conditioning[j]) if self.conditioning.size else None,
                "time": _num(self.t[j]) if self.t.size else None,
                "limit": self.min_conditioning,
                "margin_pct": _num(100 * (self.conditioning[j] / self.min_conditioning - 1))
                if self.conditioning.size and self.min_conditioning > 0
                else None,
                "violations": [[v.t_start, v.t_end] for v in self.singularity_violations],
            },
            "closure_residual_max": _num(self.closure_max),
        }


def build_report(
    traj: Trajectory, limits: LimitsConfig, motors: MotorSet, source: dict
) -> ReportData:
    """Check the evaluated motion against the motors: peaks, RMS, envelope, margins,
    violation intervals, singularity margin and closure residual."""
    t = traj.t
    rate = ratings(motors, limits)
    dw = traj.ddphi[:, 0::3]
    shaft = [
        entry.shaft(traj.tau[:, i], traj.motor_speed[:, i], dw[:, i])
        if entry is not None
        else (traj.tau[:, i].copy(), traj.motor_speed[:, i].copy())
        for i, entry in enumerate(motors.entries)
    ]
    torque = np.column_stack([s[0] for s in shaft])
    speed = np.column_stack([s[1] for s in shaft])
    usage = usage_series(
        torque,
        speed,
        traj.singularity_margin,
        torque_limit=rate.peak_torque,
        speed_limit=rate.max_speed,
        stall_torque=rate.stall_torque,
        no_load_speed=rate.no_load_speed,
        min_conditioning=limits.min_conditioning,
    )
    by_key = {series.key: series for series in usage}
    out = []
    for i, leg in enumerate(LEG_NAMES):
        entry = motors.entries[i]
        a_t = np.abs(torque[:, i])
        k = int(np.argmax(a_t))
        violations, margins = [], {}
        for kind, label in _LIMIT_LABELS.items():
            series = by_key.get(f"{kind}_{leg}")
            if series is not None:
                violations += violation_intervals(t, series.usage, series.value, label)
                margins[kind] = _pct(1 - series.max_usage)
        torque_rms, rated = float(rms(t, torque[:, i])), rate.rated_torque[i]
        rms_exceeded = False
        if np.isfinite(rated):
            margins["rms"] = _pct(1 - torque_rms / rated)
            rms_exceeded = torque_rms > rated
        violations.sort(key=lambda v: v.t_start)
        out.append(
            MotorReport(
                leg,
                entry.name if entry is not None else None,
                torque[:, i],
                speed[:, i],
                float(a_t[k]),
                float(t[k]),
                torque_rms,
                float(np.abs(speed[:, i]).max()),
                _num(rate.peak_torque[i]),
                _num(rate.max_speed[i]),
                _num(rated),
                _num(rate.stall_torque[i]),
                _num(rate.no_load_speed[i]),
                entry.gear_ratio if entry is not None else 1.0,
                margins,
                violations,
                rms_exceeded,
            )
        )
    sing = by_key.get("conditioning")
    sing_violations = (
        [] if sing is None else violation_intervals(t, sing.usage, sing.value, "singularity margin")
    )
    basis = (
        "motor shaft: m10 / gear + rotor inertia, viscous and Coulomb friction"
        if motors.any and any(e is not None and e.adds_dynamics for e in motors.entries)
        else "joint torque m10 (no motor data)"
    )
    return ReportData(
        source,
        t,
        out,
        basis,
        traj.singularity_margin,
        limits.min_conditioning,
        sing_violations,
        float(traj.closure.max()),
        usage,
    )


_LIMIT_LABELS = {"torque": "peak torque", "speed": "speed", "envelope": "torque-speed envelope"}


# -- HTML -------------------------------------------------------------------------------------
_CSS = """
body { font-family: -apple-system, Segoe UI, Helvetica, Arial, sans-serif; margin: 2em auto;
       max-width: 1100px; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; }
.verdict { padding: 1em 1.2em; border-radius: 6px; font-size: 1.1em; font-weight: 600; }
.ok { background: #e3f5e1; border: 2px solid #3c9a3c; }
.bad { background: #fbe4e4; border: 2px solid #c0392b; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: right; }
th { background: #f3f3f3; } td.l, th.l { text-align: left; }
td.fail { color: #c0392b; font-weight: 600; } td.pass { color: #2d7a2d; font-weight: 600; }
img { max-width: 100%; border: 1px solid #eee; margin: 0.4em 0; }
.small { color: #666; font-size: 0.85em; }
"""


def _fmt(x, digits=4):
    if x is None:
        return "-"
    return f"{x:.{digits}g}"


def report_html(data: ReportData, figures: list[tuple[str, bytes]], title: str) -> str:
    """One self-contained HTML file: verdict, a table per motor, plots embedded as PNG."""
    esc = html.escape
    ok = data.feasible
    rows = []
    for m in data.motors:
        margins = ", ".join(f"{k} {_fmt(v, 3)} %" for k, v in m.margins.items()) or "-"
        rows.append(
            "<tr>"
            f"<td class='l'>{esc(m.name)}{' (' + esc(m.motor) + ')' if m.motor else ''}</td>"
            f"<td class='{'pass' if m.feasible else 'fail'}'>{'ok' if m.feasible else 'FAIL'}</td>"
            f"<td>{_fmt(m.peak_torque)}</td><td>{_fmt(m.peak_torque_time)}</td>"
            f"<td>{_fmt(m.torque_limit)}</td><td>{_fmt(m.rms_torque)}</td>"
            f"<td>{_fmt(m.rated_torque)}</td><td>{_fmt(m.peak_speed)}</td>"
            f"<td>{_fmt(m.speed_limit)}</td><td>{_fmt(m.gear_ratio)}</td>"
            f"<td class='l'>{esc(margins)}</td></tr>"
        )
    vrows = []
    for m in data.motors:
        for v in m.violations:
            vrows.append(
                f"<tr><td class='l'>{esc(m.name)}</td><td class='l'>{esc(v.limit)}</td>"
                f"<td>{_fmt(v.t_start)}</td><td>{_fmt(v.t_end)}</td>"
                f"<td>{_fmt(v.worst)}</td><td>{_fmt(v.worst_time)}</td></tr>"
            )
    for v in data.singularity_violations:
        vrows.append(
            f"<tr><td class='l'>wrist</td><td class='l'>singularity margin</td>"
            f"<td>{_fmt(v.t_start)}</td><td>{_fmt(v.t_end)}</td>"
            f"<td>{_fmt(v.worst)}</td><td>{_fmt(v.worst_time)}</td></tr>"
        )
    summary = data.to_json()
    sing = summary["singularity"]
    images = "\n".join(
        f"<h3>{esc(name)}</h3><img alt='{esc(name)}' src='data:image/png;base64,"
        f"{base64.b64encode(png).decode('ascii')}'>"
        for name, png in figures
    )
    source = ", ".join(f"{esc(str(k))}: {esc(str(v))}" for k, v in data.source.items())
    violations = (
        (
            "<table><tr><th class='l'>motor</th><th class='l'>limit</th><th>from t [s]"
            "</th><th>to t [s]</th><th>worst</th><th>at t [s]</th></tr>"
            + "".join(vrows)
            + "</table>"
        )
        if vrows
        else "<p>None.</p>"
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{esc(title)}</title>
<style>{_CSS}</style></head><body>
<h1>Motor feasibility report: {esc(title)}</h1>
<div class="verdict {"ok" if ok else "bad"}">{esc(data.verdict())}</div>
<p class="small">{source}; {data.t.size} instants checked over
{_fmt(summary["duration"])} s. Torques: {esc(data.torque_basis)}.</p>
<h2>Motors</h2>
<table><tr><th class='l'>motor</th><th>verdict</th><th>peak |torque| [N m]</th><th>at t [s]</th>
<th>peak limit [N m]</th><th>RMS torque [N m]</th><th>RMS rating [N m]</th>
<th>peak |speed| [rad/s]</th><th>speed limit [rad/s]</th><th>gear</th>
<th class='l'>margins</th></tr>
{"".join(rows)}</table>
<h2>Where and when limits break</h2>
{violations}
<h2>Wrist</h2>
<table><tr><th class='l'>check</th><th>value</th><th class='l'>note</th></tr>
<tr><td class='l'>lowest singularity margin</td><td>{_fmt(sing["min_conditioning"], 3)}</td>
<td class='l'>at t = {_fmt(sing["time"])} s; margin limit {_fmt(sing["limit"], 3)}</td></tr>
<tr><td class='l'>closure residual (eq. 5)</td><td>{_fmt(data.closure_max, 3)}</td>
<td class='l'>max |a30(phi) - a30(0) a| over the legs</td></tr></table>
<h2>Plots</h2>
{images}
<p class="small">agile-wrist report, schema {SCHEMA_ID}.</p>
</body></html>
"""
