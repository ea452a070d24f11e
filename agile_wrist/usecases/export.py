"""`agile-wrist export`: the robot (or the plant as built) as a MuJoCo model (MJCF)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..config import DEFAULT_CAMERA_AXIS, Config
from ..publish import check_file
from ..tools import MASSLESS, mjcf
from .base import CommandResult


@dataclass(frozen=True, kw_only=True)
class ExportResult(CommandResult):
    out: Path
    text: str  # the MJCF
    plant: bool


def check_out(out: str | Path, option: str = "--out") -> Path:
    return check_file(str(out), option, (".xml",), "a FILE.xml path")


def run(config: Config, *, out: str | Path, plant: bool = False) -> ExportResult:
    """The MJCF of the config's robot (of simulate.plant with `plant`)."""
    path = check_out(out)
    robot, motors = (
        (config.plant_robot, config.plant_motors) if plant else (config.robot, config.motors)
    )
    camera = config.task.camera_axis if config.task is not None else DEFAULT_CAMERA_AXIS
    text = mjcf(
        robot,
        config.limits,
        motors if motors.any else None,
        timestep=config.simulate.step,
        camera_axis=camera,
        name=Path(config.source or "agile_wrist").stem,
    )
    message = (
        f"the {'plant' if plant else 'robot'} of {config.source} as MJCF (leg A in the "
        "tree, legs B and C closed by connect equalities; joint angle 0 is the home pose); load "
        "it with mujoco.MjModel.from_xml_path"
    )
    massless = text.count("massless in the config")
    if massless:
        message += (
            f"; {massless} massless bod{'y' if massless == 1 else 'ies'} written with "
            f"{MASSLESS[0]:g} kg, as MuJoCo needs a mass for every moving body"
        )
    return ExportResult(
        source=str(config.source), out=path, text=text, plant=plant, message=message
    )
