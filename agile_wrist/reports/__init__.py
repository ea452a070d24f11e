"""Feasibility reports: can these motors drive this motion? The checks and the report data,
the standalone HTML, the text summaries. Imports `config`, `model`, `motion`, `optimal`
(the limits), `simulate` and `errors`; never matplotlib (the figures come from plotting.py).
"""

from .data import SCHEMA_ID, MotorReport, ReportData, Violation, build_report
from .feasibility import DEFAULT_REFINE, report, report_motion
from .html import report_html
from .summaries import (
    optimize_summary,
    report_summary,
    simulate_summary,
    torques_summary,
    track_summary,
)

__all__ = [
    "DEFAULT_REFINE",
    "SCHEMA_ID",
    "MotorReport",
    "ReportData",
    "Violation",
    "build_report",
    "optimize_summary",
    "report",
    "report_html",
    "report_motion",
    "report_summary",
    "simulate_summary",
    "torques_summary",
    "track_summary",
]
