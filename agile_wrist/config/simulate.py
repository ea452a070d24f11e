"""The `simulate` section of `agile-wrist simulate`: controller rate and gains, integration
step, the plant as built (robot and motor keys merged over the config's), sensors, and the
pointing-error bound."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .motors import MotorSet, read_motors
from .robot import RobotConfig, read_robot
from .schema import Section
from .yamlio import merge_over

DEFAULT_BANDWIDTH_HZ = 20.0


@dataclass(frozen=True)
class ControllerConfig:
    """Feed-forward of the nominal model along the reference, plus PD on the motor angles:
    `kp` [N m/rad] and `kd` [N m s/rad] per motor (joint side), or gains from `bandwidth_hz`
    (critically damped on the nominal motor-side inertia at the start pose); the derivative
    of the error optionally low-passed at `derivative_cutoff_hz`."""

    feedforward: bool = True
    kp: np.ndarray | None = None
    kd: np.ndarray | None = None
    bandwidth_hz: float | None = DEFAULT_BANDWIDTH_HZ
    derivative_cutoff_hz: float | None = None  # first-order low-pass on the D term


@dataclass(frozen=True)
class SimulateConfig:
    control_rate: float = 1000.0  # [Hz]
    step: float = 1e-4  # [s], divides the control period
    settle: float = 0.1  # [s] after the reference ends, holding its last pose
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    plant_robot: RobotConfig | None = None  # None: the config's robot
    plant_motors: MotorSet | None = None  # None: the config's motors
    encoder_counts: int | None = None  # per motor-shaft turn
    initial_error: np.ndarray = field(default_factory=lambda: np.zeros(3))  # Euler angles [rad]
    max_pointing_error: float | None = None  # [rad]
    coulomb_speed: float = 1e-2  # [rad/s] motor shaft: c tanh(w / coulomb_speed)
    min_conditioning: float = 1e-3  # the plant stops below this singularity measure
    feedforward_rate: float | None = None  # [Hz], a multiple of control_rate; None: the same
    drive_noise: np.ndarray | None = None  # [N m] std of the logged drive torques, per motor
    noise_seed: int = 0

    @property
    def period(self) -> float:
        return 1.0 / self.control_rate

    @property
    def substeps(self) -> int:
        return int(round(self.period / self.step))

    @property
    def feedforward_pieces(self) -> int:
        """Feed-forward updates per control period (each held over its piece)."""
        if self.feedforward_rate is None:
            return 1
        return int(round(self.feedforward_rate / self.control_rate))

    @property
    def sample_period(self) -> float:
        """The time between two samples (rows) of a simulation: one held piece [s]."""
        return self.period / self.feedforward_pieces


def _gains(sec: Section) -> ControllerConfig:
    d = ControllerConfig()
    feedforward = sec.raw("feedforward", d.feedforward)
    if not isinstance(feedforward, bool):
        raise sec.error("feedforward", "true or false", feedforward)
    sec.allow("kp", "kd", "bandwidth_hz", "derivative_cutoff_hz")
    cutoff = None
    if sec.has("derivative_cutoff_hz"):
        cutoff = sec.number("derivative_cutoff_hz", minimum=0.0, strict_min=True, unit=" [Hz]")
    has_kp, has_kd, has_bw = sec.has("kp"), sec.has("kd"), sec.has("bandwidth_hz")
    sec.require_pair("kp", has_kp, "kd", has_kd, "PD gains come as a pair (or bandwidth_hz)")
    if has_bw and has_kp:
        raise sec.error(
            "bandwidth_hz",
            "either kp and kd, or bandwidth_hz",
            None,
            message="give either kp and kd, or bandwidth_hz (the gains it implies), not both",
        )
    if has_kp:
        gains = {}
        for key, unit in (("kp", " [N m/rad]"), ("kd", " [N m s/rad]")):
            vec = sec.vector(key, 3, unit=unit)
            if np.any(vec < 0):
                raise sec.error(key, f"3 numbers >= 0{unit}", vec.tolist())
            gains[key] = vec
        sec.finish()
        return ControllerConfig(feedforward, gains["kp"], gains["kd"], None, cutoff)
    bandwidth = sec.number(
        "bandwidth_hz", d.bandwidth_hz, minimum=0.0, strict_min=True, unit=" [Hz]"
    )
    sec.finish()
    return ControllerConfig(feedforward, None, None, bandwidth, cutoff)


def read_simulate(
    sec: Section | None,
    robot_data: dict | None,
    motors_data: dict | None,
    robot: RobotConfig,
    motors: MotorSet,
    base_dir: Path,
) -> SimulateConfig:
    """The section; `robot_data` and `motors_data` are the config's raw sections, under which
    the plant's keys are merged."""
    d = SimulateConfig()
    if sec is None:
        return d
    rate = sec.number(
        "control_rate", d.control_rate, minimum=0.0, strict_min=True, maximum=1e6, unit=" [Hz]"
    )
    if rate < 1e-3:
        raise sec.error("control_rate", "a rate >= 0.001 Hz", rate)
    step = sec.number("step", 0.1 / rate, minimum=0.0, strict_min=True, maximum=1e3, unit=" [s]")
    if step < 1e-8:
        raise sec.error("step", "a step >= 1e-8 s", step)
    substeps = (1.0 / rate) / step
    if step > 1.0 / rate * (1 + 1e-12) or abs(substeps - round(substeps)) > 1e-6 * substeps:
        raise sec.error(
            "step",
            f"a step that divides the control period 1 / control_rate = {1.0 / rate:g} s",
            step,
        )
    settle = sec.number("settle", d.settle, minimum=0.0, maximum=1e4, unit=" [s]")
    ff_rate = _feedforward_rate(sec, rate, step)
    drive_noise, seed = _noise(sec.section("noise"))
    ctrl_sec = sec.section("controller")
    controller = ControllerConfig() if ctrl_sec is None else _gains(ctrl_sec)
    plant_robot, plant_motors = robot, motors
    plant_sec = sec.section("plant")
    if plant_sec is not None:
        plant_sec.allow("robot", "motors")
        if plant_sec.has("robot"):
            over = plant_sec.section("robot")
            merged = merge_over(robot_data, over.data)
            plant_robot = read_robot(Section(merged, over.path, source=sec.source))
        if plant_sec.has("motors"):
            over = plant_sec.section("motors")
            merged = merge_over(motors_data, over.data)
            plant_motors = read_motors(Section(merged, over.path, source=sec.source), base_dir)
        plant_sec.finish()
    counts = (
        sec.integer("encoder_counts", minimum=1, maximum=2**40)
        if sec.has("encoder_counts")
        else None
    )
    initial = sec.angle("initial_error", np.zeros(3), n=3)
    max_err = sec.angle("max_pointing_error", None, minimum=0.0, maximum=math.pi, strict=True)
    coulomb_speed = sec.number(
        "coulomb_speed", d.coulomb_speed, minimum=0.0, strict_min=True, unit=" [rad/s]"
    )
    min_cond = sec.number("min_conditioning", d.min_conditioning, minimum=0.0, maximum=1.0)
    sec.finish()
    return SimulateConfig(
        rate,
        step,
        settle,
        controller,
        plant_robot,
        plant_motors,
        counts,
        initial,
        max_err,
        coulomb_speed,
        min_cond,
        ff_rate,
        drive_noise,
        seed,
    )


def _noise(sec: Section | None) -> tuple[np.ndarray | None, int]:
    """simulate.noise: {drive: std [N m] (one number, or one per motor), seed: n}."""
    if sec is None:
        return None, 0
    sec.allow("drive", "seed")
    std = None
    if sec.has("drive"):
        value = sec.raw("drive")
        if isinstance(value, (list, tuple)):
            std = sec.vector("drive", 3, unit=" [N m] (one per motor A, B, C)")
            if (std < 0).any():
                raise sec.error("drive", "standard deviations >= 0 [N m]", value)
        else:
            std = np.full(3, sec.number("drive", minimum=0.0, unit=" [N m]"))
    seed = sec.integer("seed", 0, minimum=0, maximum=2**32 - 1) if sec.has("seed") else 0
    sec.finish()
    return std, seed


def _feedforward_rate(sec: Section, rate: float, step: float) -> float | None:
    """simulate.feedforward_rate: a whole multiple of control_rate whose period the step
    divides (each held piece is a whole number of steps)."""
    if not sec.has("feedforward_rate"):
        return None
    ff = sec.number(
        "feedforward_rate", None, minimum=0.0, strict_min=True, maximum=1e7, unit=" [Hz]"
    )
    pieces = ff / rate
    if abs(pieces - round(pieces)) > 1e-9 * pieces or round(pieces) < 1:
        raise sec.error(
            "feedforward_rate",
            f"a whole multiple of simulate.control_rate ({rate:g} Hz)",
            ff,
        )
    steps = (1.0 / ff) / step
    if abs(steps - round(steps)) > 1e-6 * steps or round(steps) < 1:
        raise sec.error(
            "feedforward_rate",
            f"a rate whose period 1 / feedforward_rate is a whole number of steps "
            f"(simulate.step = {step:g} s)",
            ff,
        )
    return float(round(pieces) * rate)
