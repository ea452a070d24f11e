"""What a closed-loop simulation found: the samples, the tracking errors and a verdict."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from ..model import LEG_NAMES, angle_between, euler_to_matrices, rms, rotation_angle


class SimulationStatus(Enum):
    TRACKED = "tracked"  # the plant followed (within simulate.max_pointing_error, if given)
    EXCEEDED = "exceeded"  # the pointing error broke simulate.max_pointing_error
    SINGULAR = "singular"  # the plant reached a singular or unreachable pose: it stopped there


@dataclass(kw_only=True)
class SimulationResult:
    """Samples at the controller's instants t (N,) [s]: plant alpha, dalpha (N, 3); the
    reference alpha_ref; motor angles phi10 and phi10_ref, speeds w10; the command tau_cmd and
    the torque on each link tau (after saturation and the motor's own losses); saturated
    flags; the camera-axis pointing error and the orientation error [rad]."""

    status: SimulationStatus
    message: str
    t: np.ndarray
    alpha: np.ndarray
    dalpha: np.ndarray
    alpha_ref: np.ndarray
    phi10: np.ndarray
    phi10_ref: np.ndarray
    w10: np.ndarray
    tau_cmd: np.ndarray
    tau: np.ndarray
    saturated: np.ndarray
    pointing_error: np.ndarray
    orientation_error: np.ndarray
    torque_limit: np.ndarray  # joint side, per motor (inf: unrated)
    info: dict = field(default_factory=dict)
    drive: np.ndarray | None = None  # N tau_m per row, as its sensor reads it (simulate.noise)
    phi10_meas: np.ndarray | None = None  # the motor angles as the encoders read them

    @property
    def ok(self) -> bool:
        return self.status is SimulationStatus.TRACKED

    @property
    def period(self) -> float:
        return float(self.t[1] - self.t[0]) if self.t.size > 1 else 0.0

    def saturated_time(self) -> dict[str, float]:
        """Seconds each motor spent saturated (samples x period)."""
        return {
            leg: float(self.saturated[:, i].sum() * self.period) for i, leg in enumerate(LEG_NAMES)
        }

    def to_json(self) -> dict:
        def deg(x):
            return float(np.degrees(x))

        return {
            "status": self.status.value,
            "message": self.message,
            "max_pointing_error_deg": deg(self.pointing_error.max()),
            "rms_pointing_error_deg": deg(rms(self.t, self.pointing_error)),
            "max_orientation_error_deg": deg(self.orientation_error.max()),
            "final_orientation_error_deg": deg(self.orientation_error[-1]),
            "saturated_time_s": self.saturated_time(),
            "sim_time_s": float(self.t[-1] - self.t[0]),
            **self.info,
        }

    def table(self) -> tuple[list[str], np.ndarray]:
        """The columns and rows of simulation.csv."""
        cols = (
            ["t"]
            + [f"alpha{i}" for i in (1, 2, 3)]
            + [f"dalpha{i}" for i in (1, 2, 3)]
            + [f"alpha_ref{i}" for i in (1, 2, 3)]
            + [f"phi10_{x}" for x in LEG_NAMES]
            + [f"phi10_ref_{x}" for x in LEG_NAMES]
            + [f"w10_{x}" for x in LEG_NAMES]
            + [f"tau_cmd_{x}" for x in LEG_NAMES]
            + [f"tau_{x}" for x in LEG_NAMES]
            + [f"saturated_{x}" for x in LEG_NAMES]
            + ["pointing_error_deg", "orientation_error_deg"]
            + [f"drive_{x}" for x in LEG_NAMES]
            + [f"phi10_meas_{x}" for x in LEG_NAMES]
        )
        rows = np.column_stack(
            [
                self.t,
                self.alpha,
                self.dalpha,
                self.alpha_ref,
                self.phi10,
                self.phi10_ref,
                self.w10,
                self.tau_cmd,
                self.tau,
                self.saturated.astype(float),
                np.degrees(self.pointing_error),
                np.degrees(self.orientation_error),
                self.tau if self.drive is None else self.drive,
                self.phi10 if self.phi10_meas is None else self.phi10_meas,
            ]
        )
        return cols, rows


def errors(alpha, alpha_ref, camera, camera_ref) -> tuple[np.ndarray, np.ndarray]:
    """(pointing error, orientation error) [rad] per sample."""
    pointing = angle_between(camera, camera_ref)
    orientation = rotation_angle(euler_to_matrices(alpha), euler_to_matrices(alpha_ref))
    return pointing, orientation
