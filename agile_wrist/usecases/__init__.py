"""The use cases: one module per command, each `run(config, ...)` with explicit arguments,
returning a `CommandResult` (base). The command line, the Python API and a sweep case call
the same functions, so a limit or a check exists once and holds everywhere. The `Config` is
unpacked here, and only here. Imports every room below it (`config`, `model`, `motion`,
`optimal`, `simulation`, `tracker`, `reports`, `tools`, `sweeps`, `publish`, `errors`);
never matplotlib (the rendering room draws the results).
"""

from . import (
    animate,
    codegen,
    export,
    fk,
    identify,
    optimize,
    report,
    simulate,
    sweep,
    torques,
    track,
    workspace,
)
from .animate import AnimateResult
from .base import CommandResult, Exit, Progress, json_text
from .codegen import CodegenResult
from .export import ExportResult
from .fk import FkResult
from .identify import IdentifyResult
from .optimize import OptimizeResult
from .report import ReportResult
from .simulate import SimulateResult
from .sweep import SweepRunResult, sweep_cases
from .torques import TorquesResult
from .track import TrackingResult
from .workspace import WorkspaceResult

__all__ = [
    "AnimateResult",
    "CodegenResult",
    "CommandResult",
    "Exit",
    "ExportResult",
    "FkResult",
    "IdentifyResult",
    "OptimizeResult",
    "Progress",
    "ReportResult",
    "SimulateResult",
    "SweepRunResult",
    "TorquesResult",
    "TrackingResult",
    "WorkspaceResult",
    "animate",
    "codegen",
    "export",
    "fk",
    "identify",
    "json_text",
    "optimize",
    "report",
    "simulate",
    "sweep",
    "sweep_cases",
    "torques",
    "track",
    "workspace",
]
