"""Optimal reorientation and tracking, split as the solvers are:
- the problem statement: targets.py (targets, the pre-checks), problem.py (what a
  reorientation solve is asked), limits.py (the back-off; the limits are the model room's);
- the transcriptions: free_path.py, geodesic.py with path_form.py, tracking.py;
- the solvers: nlp.py (Ipopt, and the one outcome type NlpOutcome), reachability.py,
  realtime.py (the real-time Gauss-Newton iteration), tracking_nlp.py;
- the drivers: solve.py (`optimize`) and solve_tracking.py, with guess.py, the dense re-check
  (recheck.py) and the one refinement loop (refine.py); their result (result.py).
Imports `config`, `model`, `motion` and `errors`.
"""

from .limits import backed_off
from .realtime import ARENA_FLAGS, ARENA_LINK, qp_build_flags, replan_c, wraps_malloc
from .result import OptimizationResult, SolveStatus
from .solve import optimize
from .targets import TargetPath, Waypoint, resolve_targets
from .tracking import pointing_guess, tracking_metrics
from .tracking_nlp import Method, TrackingNlp

__all__ = [
    "ARENA_FLAGS",
    "ARENA_LINK",
    "Method",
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
    "wraps_malloc",
]
