"""The result of a tracking run: samples at the controller's instants and per re-plan
statistics, with their JSON and CSV forms."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, kw_only=True)
class TrackResult:
    """Samples at the controller's instants t: plant alpha, target directions, pointing error
    [rad], torques on the links, and per sample the solve time and iterations of the re-plan
    computed then; per plan (the start-up solve first): when it was computed, its solve time,
    iterations and success; per re-plan, whether it missed its deadline.

    status: tracked (on target, every deadline kept), late (deadlines missed with a latency
    that counts them), exceeded (tracking.max_pointing_error broken, or never on target with
    it set) or stopped (the plant left the workspace or its numbers)."""

    status: str
    message: str
    t: np.ndarray
    alpha: np.ndarray
    target: np.ndarray
    camera: np.ndarray
    pointing_error: np.ndarray
    tau: np.ndarray
    solve_time: np.ndarray
    iterations: np.ndarray
    replan_t: np.ndarray
    replan_solve_time: np.ndarray
    replan_iterations: np.ndarray
    replan_success: np.ndarray
    replan_late: np.ndarray
    replan_x0: np.ndarray  # (plans, 6): the start state each plan was computed from
    interval: float
    metrics: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "tracked"

    def to_json(self) -> dict:
        # the first plan is solved to convergence before the loop starts: not a re-plan
        times = (
            self.replan_solve_time[1:]
            if self.replan_solve_time.size > 1
            else self.replan_solve_time
        )
        its = (
            self.replan_iterations[1:]
            if self.replan_iterations.size > 1
            else self.replan_iterations
        )
        return {
            "status": self.status,
            "message": self.message,
            "acquisition_time_s": self.metrics["acquisition_time_s"],
            "max_pointing_error_deg": self.metrics["max_pointing_error_deg"],
            "rms_pointing_error_deg": self.metrics["rms_pointing_error_deg"],
            "tracking": self.metrics,
            "solve_time_s": {
                "p50": float(np.percentile(times, 50)),
                "p95": float(np.percentile(times, 95)),
                "max": float(times.max()),
            },
            "iterations": {"mean": float(its.mean()), "max": int(its.max())},
            "replans": int(times.size),
            "unconverged_replans": int((~self.replan_success[1:]).sum()),
            "deadline_misses": int(self.replan_late.sum()),
            **self.info,
        }

    def table(self) -> tuple[list[str], np.ndarray]:
        cols = ["t", "alpha1", "alpha2", "alpha3", "target_x", "target_y", "target_z"] + [
            "pointing_error_deg",
            "tau_A",
            "tau_B",
            "tau_C",
            "solve_time_s",
            "iterations",
        ]
        rows = np.column_stack(
            [
                self.t,
                self.alpha,
                self.target,
                np.degrees(self.pointing_error),
                self.tau,
                self.solve_time,
                self.iterations,
            ]
        )
        return cols, rows
