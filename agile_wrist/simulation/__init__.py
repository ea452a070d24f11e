"""Closed-loop simulation: the robot as built (plant), its motors, a controller at its own
rate, and the tracking error of the camera. Imports `config`, `model`, `motion` and `errors`.
"""

from .reference import Reference, reference_from
from .result import SimulationResult, SimulationStatus, errors
from .run import ClosedLoop, simulate_loop
from .verdict import simulate

__all__ = [
    "ClosedLoop",
    "Reference",
    "SimulationResult",
    "SimulationStatus",
    "errors",
    "reference_from",
    "simulate",
    "simulate_loop",
]
