"""agile-wrist: inverse dynamics of spherical parallel wrists (the Agile Wrist / Agile Eye
family of 3-RRR robots) after S. Staicu's recursive matrix method, as CasADi graphs."""

from __future__ import annotations

from pathlib import Path

__version__ = "0.1.0"

from .config import Config, RobotConfig, load_config  # noqa: E402
from .errors import AgileWristError, ConfigError, MotionError  # noqa: E402
from .model import Model  # noqa: E402

__all__ = [
    "AgileWristError",
    "Config",
    "ConfigError",
    "Model",
    "MotionError",
    "RobotConfig",
    "load",
    "load_config",
]


def load(path: str | Path) -> Model:
    """The model of the robot described by the YAML config at `path` (its `robot` section)."""
    return Model(load_config(path).robot)
