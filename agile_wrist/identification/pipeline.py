"""Identification of the robot as built from its own logs: the platform motion by forward
kinematics, velocities and accelerations by zero-phase filtering, the regressor at every
sample, the base parameters by least squares, the full parameters physically consistent.

Each log row's drive is held until the next row; the motion at a sample is paired with the
drives held around it, weighted as the central second difference weights the acceleration
(`signals.held_at_samples`): the dynamics is linear in the acceleration, so the pair is
exact to the difference's order. The motion is low-pass filtered before it is differentiated
(a flat passband: a smooth motion passes unchanged); samples where a motor reverses, where
Coulomb friction steps faster than any log resolves, are left out.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..config import AUTO_CUTOFF, DEFAULT_CUTOFF_HZ, Config
from ..errors import ConfigError, MotionError, NotIdentifiable
from ..model import BODIES, PARAMETER_NAMES, Model, MotorLaw, call_mapped, parameters
from ..tools import ForwardKinematics
from .base import BaseParameters, base_parameters
from .estimate import consistent, least_squares
from .log import MotorLog, read_log
from .signals import LowPass, derivatives, held_at_samples, needs_filter

N_PARAMS = len(PARAMETER_NAMES)
EXCITATION_TOL = 1e-7  # smallest singular value of the scaled base regressor / the largest
MOTOR_TERMS = ("armature", "damping", "coulomb")


@dataclass(frozen=True)
class Samples:
    """One log reduced to identification samples: times, motion, drive (n, 3), regressor
    rows (3 n, 72), the drive stacked as its right-hand side (3 n,)."""

    source: str
    t: np.ndarray
    alpha: np.ndarray
    dalpha: np.ndarray
    ddalpha: np.ndarray
    drive: np.ndarray
    y: np.ndarray
    cutoff_hz: float | None = None  # the low-pass it went through (None: none)

    def rhs(self) -> np.ndarray:
        return self.drive.reshape(-1)


def motion_from_log(log: MotorLog, model: Model) -> np.ndarray:
    """Euler angles at every row: forward kinematics in the config's assembly mode (reached
    from home), then tracked row by row."""
    fk = ForwardKinematics(model)
    alpha = fk.track_from_home(log.phi10[0])
    if alpha is None:
        raise MotionError(
            f"{log.source}: forward kinematics finds no orientation reached from the home pose "
            f"for the motor angles of the first row (t = {log.t[0]:g} s)",
            t=float(log.t[0]),
        )
    try:
        return fk.track_all(log.phi10, alpha)
    except MotionError as exc:
        raise MotionError(f"{log.source}: {exc}") from None


def samples_of(
    log: MotorLog, model: Model, lowpass: LowPass | None, regressor, gear, coulomb_speed: float
) -> Samples:
    """The identification samples of one log (see the module docstring)."""
    dt = np.diff(log.t)
    step = float(np.median(dt))
    uneven = np.flatnonzero(np.abs(dt - step) > 1e-6 * step)
    if uneven.size:
        k = int(uneven[0])
        raise ConfigError(
            "t",
            "a uniformly sampled log",
            float(dt[k]),
            source=log.source,
            message=f"column t: the log is not uniformly sampled (rows {k + 2} and {k + 3} are "
            f"{dt[k]:g} s apart, the log's step is {step:g} s)",
        )
    alpha, drive, t = motion_from_log(log, model), log.drive, log.t
    guard = 0
    if lowpass is not None:
        if alpha.shape[0] <= lowpass.kernel.size + 4:
            raise ConfigError(
                "identify.cutoff_hz",
                "a log longer than the filter",
                alpha.shape[0],
                source=log.source,
                message=f"the log has {alpha.shape[0]} rows; the {lowpass.cutoff_hz:g} Hz "
                f"filter needs more than {lowpass.kernel.size + 4} (a longer log, or a higher "
                "identify.cutoff_hz)",
            )
        cut = lowpass.margin
        alpha, drive, t = lowpass(alpha), drive[cut:-cut], t[cut:-cut]
        guard = max(lowpass.margin // 4, 1)
    a, da, dda = derivatives(alpha, step)
    drive, t = held_at_samples(drive), t[1:-1]
    keep = away_from_reversals(model, a, da, gear, coulomb_speed, guard)
    if keep.sum() < 2:  # it never leaves the reversal band: the excitation check says so
        keep[:] = True
    a, da, dda, drive, t = a[keep], da[keep], dda[keep], drive[keep], t[keep]
    y = call_mapped(regressor, a, da, dda)["Y"]
    rows = y.reshape(3, t.size, N_PARAMS).transpose(1, 0, 2).reshape(3 * t.size, N_PARAMS)
    return Samples(log.source, t, a, da, dda, drive, rows)


REVERSAL_BAND = 20.0  # x coulomb_speed: where tanh(N w10 / w_s) is +-1 to round-off


def away_from_reversals(model, alpha, dalpha, gear, coulomb_speed: float, guard: int):
    """The samples where every motor turns one way: outside the band |N w10| < 20 w_s in
    which Coulomb friction reverses (a step no sampled log resolves), and `guard` samples
    further on each side of it (where a filter has smeared the step)."""
    zero = np.zeros_like(alpha)
    w10 = call_mapped(model.evaluation_function(), alpha, dalpha, zero)["dphi"][0::3].T
    shaft = np.asarray(gear, float) * w10
    near = (np.abs(shaft) < REVERSAL_BAND * coulomb_speed).any(axis=1)
    if guard > 0 and near.any():
        reach = np.convolve(near.astype(float), np.ones(2 * guard + 1), mode="same") > 0
        near = reach
    return ~near


def structural_base(model: Model, regressor, columns: np.ndarray, seed: int = 7):
    """The base parameters of the estimated columns, from the regressor at 400 random states
    of the robot's workspace (what the closed chain can identify at all): orientations
    within 20 deg of home, or nearer where a robot does not reach that far. States it cannot
    reach in the config's working modes (no real inverse kinematics, or a leg or the platform
    through a singularity: a margin <= 0) are drawn again: the regressor there is NaN or
    meaningless, and it hid the rank (a robot with 70 / 95 deg arcs, which reaches 55 % of
    those draws, showed no gap in the singular values and 12 base parameters instead of
    39)."""
    rng = np.random.default_rng(seed)
    node = model.node_function()
    n, spread, kept = 400, 0.35, []
    while sum(len(k) for k in kept) < n and spread > 1e-3:
        alpha = rng.uniform(-spread, spread, size=(n, 3))
        y = call_mapped(regressor, alpha, rng.normal(size=(n, 3)), rng.normal(size=(n, 3)))["Y"]
        states = y.reshape(3, n, N_PARAMS).transpose(1, 0, 2)  # (state, motor, parameter)
        at = call_mapped(node, alpha, np.zeros((n, 3)))
        margin = np.minimum(at["margin"].ravel(), at["serial"].min(axis=0))
        reach = at["reach"].min(axis=0)  # < 0: no real inverse kinematics (the model clamps)
        reached = np.isfinite(states).all(axis=(1, 2)) & (margin > 0) & (reach >= 0)
        kept.append(states[reached])
        if reached.mean() < 0.5:
            spread /= 2
    rows = np.concatenate(kept)[:n].reshape(-1, N_PARAMS)
    names = tuple(PARAMETER_NAMES[i] for i in columns)
    return base_parameters(rows[:, columns], names)


@dataclass(frozen=True)
class Identification:
    """What the logs gave: the prior and the estimate (pi, 72), the base parameters (their
    least-squares estimate and deviation, the consistent estimate's values, the prior's),
    the excitation (condition number of the scaled base regressor), residual and validation
    errors per motor."""

    prior: np.ndarray
    estimate: np.ndarray
    masses: np.ndarray  # (7,) [kg]: the prior's, moved only as far as consistency needed
    prior_masses: np.ndarray  # (7,) [kg]
    estimated: np.ndarray  # bool (72,): the parameters the logs could move
    base: BaseParameters
    base_columns: np.ndarray  # indices (into pi) of the estimated columns
    beta_ls: np.ndarray
    beta_std: np.ndarray
    condition_number: float
    residual_rms: np.ndarray  # (3,) [N m], of the consistent estimate on the logs
    drive_rms: np.ndarray  # (3,) [N m], of the logged drive
    samples: int
    solver_status: str
    validation: dict = field(default_factory=dict)
    fits: list = field(default_factory=list)  # (Samples, predicted drive) per log

    def beta(self, pi: np.ndarray) -> np.ndarray:
        return self.base.of(pi[self.base_columns])


def _poorly_excited(w_scaled: np.ndarray, names) -> tuple[float, list[str]]:
    s, v = np.linalg.svd(w_scaled, full_matrices=False)[1:]
    cond = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    weak = np.flatnonzero(s < EXCITATION_TOL * s[0])
    culprits = set()
    for i in weak:
        culprits |= {names[j] for j in np.flatnonzero(np.abs(v[i]) > 0.3)}
    return cond, sorted(culprits)


@dataclass(frozen=True)
class _Setup:
    """What every log of one identification is read against: the prior model, its motors,
    the regressor, the prior parameters, what is estimated and its base parameters."""

    model: Model
    law: MotorLaw
    regressor: object
    prior: np.ndarray
    estimated: np.ndarray
    columns: np.ndarray
    base: BaseParameters
    settings: object
    torque_constant: list
    coulomb_speed: float

    @property
    def minimum(self) -> int:
        return max(self.base.count + 1, 8)

    def samples(self, path) -> Samples:
        """One log as identification samples (read, checked, filtered, differentiated)."""
        log = read_log(path, self.torque_constant, self.law.gear, minimum_rows=self.minimum)
        rate = 1.0 / float(np.median(np.diff(log.t)))
        cutoff = self.settings.cutoff_hz
        if cutoff == AUTO_CUTOFF:
            noisy = needs_filter(np.asarray(log.phi10, float), 1.0 / rate)
            cutoff = DEFAULT_CUTOFF_HZ if noisy and DEFAULT_CUTOFF_HZ < rate / 2 else None
        if cutoff is not None and cutoff >= rate / 2:
            raise ConfigError(
                "identify.cutoff_hz",
                f"a cut-off below half the log's rate ({rate / 2:g} Hz)",
                cutoff,
                source=str(path),
            )
        lowpass = None if cutoff is None else LowPass(cutoff, rate)
        samples = samples_of(
            log, self.model, lowpass, self.regressor, self.law.gear, self.coulomb_speed
        )
        return replace(samples, cutoff_hz=cutoff)


def _setup(config: Config, settings) -> _Setup:
    model = Model(config.robot)
    law = MotorLaw.of(config.motors, config.limits)
    coulomb_speed = config.simulate.coulomb_speed
    regressor = model.regressor_function(law.gear, coulomb_speed)
    estimated = settings.mask()
    columns = np.flatnonzero(estimated)
    return _Setup(
        model=model,
        law=law,
        regressor=regressor,
        prior=parameters(model.bodies, law),
        estimated=estimated,
        columns=columns,
        base=structural_base(model, regressor, columns),
        settings=settings,
        torque_constant=[None if m is None else m.torque_constant for m in config.motors.entries],
        coulomb_speed=coulomb_speed,
    )


def _check_excitation(w: np.ndarray, base: BaseParameters) -> float:
    """The condition number of the scaled base regressor; NotIdentifiable naming the base
    parameters the logs leave (nearly) unexcited."""
    scale = np.sqrt((w**2).sum(axis=0))
    names = base.names
    cond, weak = _poorly_excited(w / np.where(scale > 0, scale, 1.0), names)
    unexcited = [names[j] for j in np.flatnonzero(scale <= 1e-12 * max(scale.max(), 1e-300))]
    weak = sorted(set(weak) | set(unexcited))
    if weak:
        raise NotIdentifiable(
            f"the log does not excite {len(weak)} of the {base.count} base parameters: "
            f"{', '.join(weak[:8])}{' ...' if len(weak) > 8 else ''}; a motion that moves "
            "every motor back and forth at several speeds and accelerations over the "
            "workspace would (a Fourier series per Euler angle, such as "
            "scripts/excitation_motion.py writes, played by simulate --trajectory or the robot's "
            "controller; the optimised excitation is not in this version)"
        )
    return cond


def identify(config: Config, logs, validate=None, *, settings=None) -> Identification:
    """Estimate the config's bodies and motor terms from `logs` (paths); `validate` (a
    path) is a held-out log the estimate is checked on. Raises ConfigError for a bad log or
    setting, and NotIdentifiable (exit 1) where the logs do not excite the requested
    parameters."""
    from ..config import IdentifySettings

    setup = _setup(config, settings or config.identify or IdentifySettings())
    base, columns, prior, estimated = setup.base, setup.columns, setup.prior, setup.estimated
    data = [setup.samples(path) for path in logs]
    y_all = np.vstack([d.y for d in data])
    rhs = np.concatenate([d.rhs() for d in data])
    n = y_all.shape[0] // 3
    if n < setup.minimum:
        raise ConfigError(
            "--log",
            f"at least {setup.minimum} samples after filtering",
            n,
            message=f"{n} samples after filtering: fewer than the {base.count} base "
            "parameters need (a longer log)",
        )
    w = base.columns(y_all[:, columns])
    cond = _check_excitation(w, base)
    beta, std, _ = least_squares(w, rhs - y_all[:, ~estimated] @ prior[~estimated])
    bodies = [b for links in setup.model.bodies.links for b in links]
    bodies.append(setup.model.bodies.platform_with_payload())
    masses = [b.mass for b in bodies]
    pi, masses_hat, status = consistent(
        (base, columns, beta, np.linalg.cholesky(w.T @ w).T),
        prior,
        bodies,
        masses,
        estimated,
        setup.settings.prior_weight,
    )
    fits = [(d, (d.y @ pi).reshape(-1, 3)) for d in data]
    residual = sum(((p - d.drive) ** 2).sum(axis=0) for d, p in fits)
    drive_sq = sum((d.drive**2).sum(axis=0) for d in data)
    result = Identification(
        prior=prior,
        estimate=pi,
        masses=np.asarray(masses_hat, float),
        prior_masses=np.asarray(masses, float),
        estimated=estimated,
        base=base,
        base_columns=columns,
        beta_ls=beta,
        beta_std=std,
        condition_number=cond,
        residual_rms=np.sqrt(residual / n),
        drive_rms=np.sqrt(drive_sq / n),
        samples=n,
        solver_status=status,
        fits=fits,
    )
    if validate is not None:
        result.validation.update(validation(setup.samples(validate), pi, prior))
    return result


def validation(samples: Samples, pi: np.ndarray, prior: np.ndarray) -> dict:
    """Per motor: RMS of the measured drive, RMS error of the identified and of the prior
    model's prediction, both also relative to the drive's RMS."""
    measured = samples.drive
    out = {"source": samples.source, "samples": int(samples.t.size), "motors": {}}
    for name, p in (("identified", pi), ("prior", prior)):
        out[name] = (samples.y @ p).reshape(-1, 3)
    rms = np.sqrt((measured**2).mean(axis=0))
    for i, leg in enumerate("ABC"):
        err = {
            k: float(np.sqrt(((out[k][:, i] - measured[:, i]) ** 2).mean()))
            for k in ("identified", "prior")
        }
        out["motors"][leg] = {
            "drive_rms": float(rms[i]),
            "error_rms": err["identified"],
            "error_rms_relative": err["identified"] / rms[i] if rms[i] > 0 else None,
            "prior_error_rms": err["prior"],
            "prior_error_rms_relative": err["prior"] / rms[i] if rms[i] > 0 else None,
        }
    out["t"] = samples.t
    out["measured"] = measured
    return out


__all__ = ["BODIES", "MOTOR_TERMS", "Identification", "identify"]
