"""Config files: YAML with lines -> validated, frozen, SI-unit sections (robot, motion,
limits, task, solver, motors, simulate, tracking). Imports nothing of the package but `errors`.
"""

from .identify import AUTO as AUTO_CUTOFF
from .identify import DEFAULT_CUTOFF_HZ, IdentifySettings
from .limits import DEFAULT_MIN_CONDITIONING, LimitsConfig
from .loader import Config, load_config, parse_config
from .motion import MAX_SAMPLES, SAMPLE_COST, MotionConfig, MotionLaw
from .motors import Motor, MotorSet, ratings
from .robot import LEG_NAMES, BodyData, LegConfig, RobotConfig
from .simulate import ControllerConfig, SimulateConfig
from .solver import CompileMode, SolverConfig
from .sweep import Plot, RunKind, SweepSpec, read_sweep
from .task import (
    DEFAULT_CAMERA_AXIS,
    Objective,
    PathKind,
    RollMode,
    Target,
    TargetKind,
    TargetLaw,
    TargetMotion,
    TaskConfig,
    TrackingWeights,
)
from .tracking import Latency, Preview, TrackingConfig
from .yamlio import LineDict, load_yaml, merge_over

__all__ = [
    "AUTO_CUTOFF",
    "DEFAULT_CUTOFF_HZ",
    "MAX_SAMPLES",
    "SAMPLE_COST",
    "ratings",
    "DEFAULT_CAMERA_AXIS",
    "DEFAULT_MIN_CONDITIONING",
    "LEG_NAMES",
    "BodyData",
    "CompileMode",
    "ControllerConfig",
    "Config",
    "LegConfig",
    "IdentifySettings",
    "LimitsConfig",
    "LineDict",
    "MotionConfig",
    "MotionLaw",
    "Motor",
    "MotorSet",
    "Objective",
    "PathKind",
    "Preview",
    "RollMode",
    "RobotConfig",
    "RunKind",
    "SimulateConfig",
    "SolverConfig",
    "Plot",
    "SweepSpec",
    "Target",
    "TargetKind",
    "TargetLaw",
    "TargetMotion",
    "TaskConfig",
    "TrackingConfig",
    "Latency",
    "TrackingWeights",
    "load_config",
    "load_yaml",
    "merge_over",
    "parse_config",
    "read_sweep",
]
