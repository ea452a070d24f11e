"""Receding-horizon tracking of a moving target on the simulated plant (`loop`: the re-plan
loop; `result`: what it returns). Imports `config`, `model`, `motion`, `optimal`,
`simulation` and `errors`.
"""

from .loop import CATCH_UP_ITERATIONS, Planner, track
from .result import TrackResult

__all__ = ["CATCH_UP_ITERATIONS", "Planner", "TrackResult", "track"]
