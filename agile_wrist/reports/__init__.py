"""Feasibility reports: can these motors drive this motion? The checks, the report data and
the standalone HTML page. Imports `config`, `model`, `motion`, `optimal` (the limits),
`simulation` and `errors`; never matplotlib (the figures come from the rendering room).
"""

from .data import SCHEMA_ID, MotorReport, ReportData, Violation, build_report
from .feasibility import DEFAULT_REFINE, report, report_motion
from .html import report_html

__all__ = [
    "DEFAULT_REFINE",
    "SCHEMA_ID",
    "MotorReport",
    "ReportData",
    "Violation",
    "build_report",
    "report",
    "report_html",
    "report_motion",
]
