"""A whole config file: YAML with lines -> the section readers -> one frozen Config."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from .identify import IdentifySettings, read_identify
from .limits import LimitsConfig, read_limits
from .motion import MotionConfig, read_motion
from .motors import MotorSet, read_motors
from .robot import RobotConfig, read_robot
from .schema import Section
from .simulate import SimulateConfig, read_simulate
from .solver import SolverConfig, read_solver
from .task import TaskConfig, read_task
from .tracking import TrackingConfig, read_tracking
from .yamlio import load_yaml


@dataclass(frozen=True)
class Config:
    robot: RobotConfig
    motion: MotionConfig | None
    limits: LimitsConfig
    source: Path | None = None
    task: TaskConfig | None = None
    solver: SolverConfig = field(default_factory=SolverConfig)
    motors: MotorSet = field(default_factory=MotorSet)
    simulate: SimulateConfig = field(default_factory=SimulateConfig)
    tracking: TrackingConfig = field(default_factory=TrackingConfig)
    identify: IdentifySettings | None = None

    @property
    def plant_robot(self) -> RobotConfig:
        """The robot as built (simulate.plant.robot merged over robot)."""
        return self.simulate.plant_robot or self.robot

    @property
    def plant_motors(self) -> MotorSet:
        """The motors as built (simulate.plant.motors merged over motors)."""
        return self.simulate.plant_motors or self.motors


def parse_config(
    data: dict,
    *,
    source: Path | str | None = None,
    require_motion: bool = False,
    require_task: bool = False,
) -> Config:
    """Validate a config mapping (as loaded from YAML) into a frozen Config; `source` (a path,
    as a Path or a string) names the file in messages and anchors its relative paths."""
    source = Path(source) if source is not None else None
    src = str(source) if source is not None else None
    top = Section(data, "", source=src)
    if not top.has("robot"):
        _wrong_kind(data, src)
    robot = read_robot(top.section("robot", required=True))
    base_dir = source.parent if source is not None else Path.cwd()
    motion_sec = top.section("motion", required=require_motion)
    motion = read_motion(motion_sec, base_dir) if motion_sec is not None else None
    limits = read_limits(top.section("limits"))
    task_sec = top.section("task", required=require_task)
    task = read_task(task_sec, base_dir) if task_sec is not None else None
    solver = read_solver(top.section("solver"))
    motors = read_motors(top.section("motors"), base_dir)
    simulate = read_simulate(
        top.section("simulate"), data.get("robot"), data.get("motors"), robot, motors, base_dir
    )
    tracking = read_tracking(top.section("tracking"))
    identify = read_identify(top.section("identify"))
    top.finish()
    return Config(robot, motion, limits, source, task, solver, motors, simulate, tracking, identify)


def _wrong_kind(data: dict, source: str | None) -> None:
    """Where a file without `robot` is another kind of file of this tool, say which."""
    from ..errors import ConfigError
    from .motors import MOTOR_FIELDS

    kind = None
    if {"base", "vary"} <= set(data):
        kind = "a sweep file (agile-wrist sweep SWEEP.yaml)"
    elif data and all(isinstance(v, dict) for v in data.values()):
        if any(set(v) & set(MOTOR_FIELDS) for v in data.values()):
            kind = "a motor library (name it in motors.library of a config)"
    if kind is not None:
        raise ConfigError(
            "robot",
            "a config with a robot section",
            None,
            1,
            source=source,
            message=f"this looks like {kind}, not a robot config",
        )


def load_config(
    path: str | Path, *, require_motion: bool = False, require_task: bool = False
) -> Config:
    """Read and validate a YAML config file; ConfigError names the key path and line."""
    path = Path(path)
    return parse_config(
        load_yaml(path), source=path, require_motion=require_motion, require_task=require_task
    )
