"""`simulate`: drive the closed loop along the reference, then judge what the plant did
(tracked, exceeded its pointing bound, or stopped at a singularity), with the errors."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..config import DEFAULT_CAMERA_AXIS, Config
from ..errors import MotionError
from ..model import LEG_NAMES
from .reference import reference_from
from .result import SimulationResult, SimulationStatus, errors
from .run import LoopRun, simulate_loop


def simulate(
    config: Config,
    trajectory: str | Path | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SimulationResult:
    """Drive the config's plant along the reference (a trajectory file, or the config's
    `motion`) with the `simulate` section's controller. Never raises for a plant that fails
    to follow: the result's status says (tracked, exceeded, singular) and why.
    `progress(done, total)` is told the control periods simulated so far."""
    sim = config.simulate
    camera_axis = config.task.camera_axis if config.task is not None else DEFAULT_CAMERA_AXIS
    reference = reference_from(config, trajectory)
    raw = simulate_loop(config, reference, progress=progress)
    s, ref, loop = raw.samples, raw.reference, raw.loop
    t, x = s["t"], s["x"]
    keep, status, message = _where_it_stopped(raw, sim.min_conditioning)
    cut = slice(0, keep)
    alpha, alpha_ref = x[cut, :3], ref.alpha[cut]
    pointing, orientation = errors(
        alpha,
        alpha_ref,
        loop.plant_model.camera_path(alpha, camera_axis),
        loop.nominal.camera_path(alpha_ref, camera_axis),
    )
    saturated = s["saturated"][cut] > 0.5
    if status is SimulationStatus.TRACKED:
        status, message = _pointing_verdict(t, pointing, sim.max_pointing_error)
    busy = [leg for leg, on in zip("ABC", saturated.any(axis=0), strict=True) if on]
    if busy:
        message += f"; motor(s) {', '.join(busy)} saturated"
    return SimulationResult(
        status=status,
        message=message,
        t=t[cut],
        alpha=alpha,
        dalpha=x[cut, 3:],
        alpha_ref=alpha_ref,
        phi10=s["phi10"][cut],
        phi10_ref=s["phi10_ref"][cut],
        w10=s["w10"][cut],
        tau_cmd=s["tau_cmd"][cut],
        tau=s["tau"][cut],
        saturated=saturated,
        pointing_error=pointing,
        orientation_error=orientation,
        torque_limit=loop.plant_params.joint_limit(),
        info=_info(raw, sim, reference, t, keep),
        drive=_sensed(s["drive"][cut], sim.drive_noise, sim.noise_seed),
        phi10_meas=s["phi10_meas"][cut],
    )


def _where_it_stopped(raw: LoopRun, min_conditioning: float):
    """(samples to keep, status, message): all of them and TRACKED, or up to where the plant
    reached a singularity or its state became non-finite, and SINGULAR."""
    s, plant = raw.samples, raw.loop.plant_model
    t, x = s["t"], s["x"]
    status, message = SimulationStatus.TRACKED, ""
    finite = np.isfinite(x).all(axis=1) & np.isfinite(s["tau"]).all(axis=1)
    keep = int(np.argmin(finite)) if not finite.all() else t.size
    try:
        plant.evaluate(
            t[:keep],
            x[:keep, :3],
            x[:keep, 3:],
            np.zeros((keep, 3)),
            min_conditioning=min_conditioning,
        )
    except MotionError as exc:
        keep = int(np.searchsorted(t, exc.t))
        status, message = SimulationStatus.SINGULAR, f"the plant stopped: {exc}"
    if status is SimulationStatus.TRACKED and keep < t.size:
        status = SimulationStatus.SINGULAR
        message = (
            f"the plant's state became non-finite at t = {t[keep]:.6g} s: a singularity "
            "between two samples, or the integration diverged (try a smaller step)"
        )
        if keep > 0:
            message += "; " + _nearest_singularity(plant, t, x, keep - 1)
    return max(keep, 1), status, message


def _pointing_verdict(t, pointing, bound):
    """TRACKED or EXCEEDED (simulate.max_pointing_error), with the worst pointing error."""
    worst = int(np.argmax(pointing))
    if bound is not None and pointing[worst] > bound:
        return SimulationStatus.EXCEEDED, (
            f"the pointing error reaches {np.degrees(pointing[worst]):.4g} deg at t = "
            f"{t[worst]:.4g} s, above simulate.max_pointing_error "
            f"{np.degrees(bound):.4g} deg"
        )
    return SimulationStatus.TRACKED, (
        f"the plant followed the reference: pointing error at most "
        f"{np.degrees(pointing[worst]):.4g} deg (t = {t[worst]:.4g} s)"
    )


def _info(raw: LoopRun, sim, reference, t, keep: int) -> dict:
    """simulation.json's run information: times, rates, the controller's gains, the encoder
    quantum and the reference's source."""
    ctrl, loop = sim.controller, raw.loop
    return {
        "wall_time_s": raw.wall_time_s,
        "build_time_s": raw.build_time_s,
        "realtime_factor": float((t[keep - 1] - t[0]) / max(raw.wall_time_s, 1e-12)),
        "control_rate": sim.control_rate,
        "feedforward_rate": sim.control_rate * sim.feedforward_pieces,
        "step": sim.step,
        "substeps": sim.substeps,
        "controller": {
            "feedforward": ctrl.feedforward,
            "kp": np.asarray(loop.kp, float).tolist(),
            "kd": np.asarray(loop.kd, float).tolist(),
            "bandwidth_hz": ctrl.bandwidth_hz,
            "derivative_cutoff_hz": ctrl.derivative_cutoff_hz,
        },
        "encoder_quantum_rad": None if loop.quantum is None else loop.quantum.tolist(),
        "coulomb_speed": sim.coulomb_speed,
        "reference": reference.source,
        "reference_duration_s": reference.duration,
    }


def _nearest_singularity(model, t, x, i: int) -> str:
    """Which measure was closest to a singularity at the last finite sample i: a leg's serial
    measure, or the wrist Jacobian's conditioning (a parallel singularity of legs A, B, C)."""
    row = slice(i, i + 1)
    try:
        traj = model.evaluate(
            t[row], x[row, :3], x[row, 3:], np.zeros((1, 3)), min_conditioning=0.0
        )
    except MotionError as exc:
        return str(exc)
    serial = np.abs(traj.leg_det[0])
    leg = int(np.argmin(serial))
    if serial[leg] <= traj.conditioning[0]:
        return (
            f"at t = {t[i]:.6g} s leg {LEG_NAMES[leg]} was nearest a serial singularity "
            f"(|z1 . (z2 x z3)| = {serial[leg]:.3g})"
        )
    return (
        f"at t = {t[i]:.6g} s the wrist was nearest a parallel singularity (legs A, B, C: "
        f"inverse condition number {traj.conditioning[0]:.3g})"
    )


def _sensed(drive: np.ndarray, std, seed: int) -> np.ndarray:
    """The drive torques as their sensor reads them: with simulate.noise.drive, plus Gaussian
    noise of that standard deviation per motor [N m] (the plant is not affected)."""
    if std is None:
        return drive
    rng = np.random.default_rng(seed)
    return drive + rng.normal(size=drive.shape) * np.asarray(std, float)
