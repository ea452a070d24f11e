"""Tools beside the main flow: forward kinematics, workspace and singularity maps, and what a
drawing of the wrist shows. Import `config`, `model`, `motion` and `errors`.
"""

from .drawing import Frame, frames_at, poses
from .fk import FkSolution, ForwardKinematics, solutions_table
from .mujoco import MASSLESS, mjcf
from .workspace import MapQuantity, PointKind, WorkspaceMap, workspace_csv, workspace_map

__all__ = [
    "MASSLESS",
    "FkSolution",
    "ForwardKinematics",
    "Frame",
    "MapQuantity",
    "PointKind",
    "WorkspaceMap",
    "frames_at",
    "mjcf",
    "poses",
    "solutions_table",
    "workspace_csv",
    "workspace_map",
]
