"""The wrist model: frames, orientations, bodies, kinematics and virtual-power dynamics as
CasADi graphs, the `Model` that builds them once, compiled code, the `Trajectory` type.
Imports `config` and `errors` only.
"""

from ..config import LEG_NAMES
from .inertia import Body, RobotBodies, robot_bodies
from .singularity import NEAR_SINGULAR, inverse_condition_numbers, near_singular_warning
from .trajectory import Trajectory, rms
from .wrist import Model, call_mapped, split_mapped

__all__ = [
    "LEG_NAMES",
    "NEAR_SINGULAR",
    "Body",
    "Model",
    "RobotBodies",
    "Trajectory",
    "call_mapped",
    "inverse_condition_numbers",
    "near_singular_warning",
    "rms",
    "robot_bodies",
    "split_mapped",
]
