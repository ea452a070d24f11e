"""The report as one self-contained HTML page: verdict, a table per motor, where and when
limits break, the wrist's singularity margin and closure, the plots embedded as PNG."""

from __future__ import annotations

import base64
import html

from .data import SCHEMA_ID, ReportData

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
    vrows = [
        f"<tr><td class='l'>{esc(f.subject)}</td><td class='l'>{esc(f.check)}</td>"
        f"<td class='l'>{esc(f.where)}</td><td>{_fmt(f.value)}</td><td>{_fmt(f.limit)}</td>"
        f"<td class='l'>{esc(f.unit)}</td><td class='l'>{esc(f.detail)}</td>"
        f"<td class='l'>{esc(f.fix)}</td></tr>"
        for f in data.findings
    ]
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
            "<table class='findings'><tr><th class='l'>where</th><th class='l'>check</th>"
            "<th class='l'>when</th><th>worst</th><th>limit</th><th class='l'>unit</th>"
            "<th class='l'>what was found</th><th class='l'>what would fix it</th></tr>"
            + "".join(vrows)
            + "</table>"
        )
        if vrows
        else "<p>None: every check behind the verdict passes.</p>"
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
<tr><td class='l'>lowest singularity margin</td><td>{_fmt(sing["min_margin"], 3)}</td>
<td class='l'>at t = {_fmt(sing["time"])} s; margin limit {_fmt(sing["limit"], 3)}</td></tr>
<tr><td class='l'>closure residual (eq. 5)</td><td>{_fmt(data.closure_max, 3)}</td>
<td class='l'>max |a30(phi) - a30(0) a| over the legs</td></tr></table>
<h2>Plots</h2>
{images}
<p class="small">agile-wrist report, schema {SCHEMA_ID}.</p>
</body></html>
"""
