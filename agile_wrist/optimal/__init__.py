"""Optimal reorientation: targets, the limits (each written once), the free-path and
geodesic transcriptions, initial guesses, the dense re-check and refinement, the driver and
its result. Imports `config`, `model`, `motion` and `errors`.
"""

from .limits import LimitSeries, LimitSet, limit_series
from .result import OptimizationResult, SolveStatus
from .solve import optimize
from .targets import Waypoint, resolve_targets

__all__ = [
    "LimitSeries",
    "LimitSet",
    "OptimizationResult",
    "SolveStatus",
    "Waypoint",
    "limit_series",
    "optimize",
    "resolve_targets",
]
