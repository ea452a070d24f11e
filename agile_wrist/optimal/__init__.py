"""Optimal reorientation: targets, the free-path and geodesic transcriptions, initial
guesses, the dense re-check and refinement, the solver's back-off, the driver and its result.
The limits are the model room's, shared with the report. Imports `config`, `model`, `motion`
and `errors`.
"""

from .limits import backed_off
from .realtime import qp_build_flags, replan_c
from .result import OptimizationResult, SolveStatus
from .solve import optimize
from .targets import TargetPath, Waypoint, resolve_targets
from .tracking import TrackingNlp, pointing_guess, tracking_metrics

__all__ = [
    "OptimizationResult",
    "SolveStatus",
    "TargetPath",
    "TrackingNlp",
    "Waypoint",
    "backed_off",
    "optimize",
    "pointing_guess",
    "qp_build_flags",
    "replan_c",
    "resolve_targets",
    "tracking_metrics",
]
