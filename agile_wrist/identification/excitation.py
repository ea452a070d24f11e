"""Excitation trajectories (task.objective: excitation): the periodic motion identification
reads best, within every limit that optimize keeps.

Each Euler angle is a finite Fourier series of `task.harmonics` harmonics of 1 / `task.period`
(Swevers et al.), alpha_j(t) = sum_k a_jk sin(k w t) + b_jk (cos(k w t) - 1), which starts and
ends at home; the motion also starts and ends at rest (sum_k k a_jk = 0, sum_k k^2 b_jk = 0).
The coefficients maximise log det of the information matrix of the base regressor with unit
columns, sum_i W_i^T W_i normalised to its diagonal: the log of a number in (0, 1] that is 1
for orthogonal columns, the conditioning the estimate needs. The torque, speed, singularity
margin and tilt-cone limits hold at the sample points, and so do the ratings of every motor
with an entry in `motors`, at its shaft: peak torque, speed and torque-speed envelope at
every point, the rated torque as the RMS over the period, the shaft torque being the drive
over the gear (link torque, rotor inertia and friction), as `report` checks it. All are
tightened by `task.margin` (room for a robot as built that needs more torque than its
config) plus the solver's back-off, and re-checked on a grid `solver.check_factor` times
finer. Where the re-check finds a limit used beyond 1 - margin by more than 5 %, the problem
is solved again on twice the points, and closer, with every bound tightened by the excess,
from the last coefficients, up to `solver.refinements` times; where the motion leaves the
reachable poses between its points, or Ipopt meets the workspace's edge (infinite
derivatives), again from the coefficients scaled towards home.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..config import Config, IdentifySettings, Objective, PathKind, ratings
from ..errors import MotionError
from ..model import (
    LimitSeries,
    LimitSet,
    Model,
    MotorLaw,
    limit_series,
    parameters,
    rms,
    shaft_side,
    with_compiler,
)
from ..optimal import OptimizationResult, SolveStatus, backed_off
from .pipeline import N_PARAMS, structural_base

ACCEPT = 0.01  # a limit broken by more than 1 % on the dense grid is a failure


def fourier_basis(t: np.ndarray, period: float, harmonics: int):
    """(alpha, dalpha, ddalpha) basis matrices (points, 2 H): columns sin(k w t), then
    cos(k w t) - 1, for k = 1 .. H, and their time derivatives."""
    w = 2 * np.pi / period
    k = np.arange(1, harmonics + 1)
    wt = np.outer(t, k * w)
    s, c = np.sin(wt), np.cos(wt)
    kw = k * w
    base = np.hstack([s, c - 1])
    first = np.hstack([kw * c, -kw * s])
    second = np.hstack([-(kw**2) * s, -(kw**2) * c])
    return base, first, second


def motion_of(coefficients: np.ndarray, t: np.ndarray, period: float, harmonics: int):
    """(alpha, dalpha, ddalpha) (points, 3) of the coefficients (3, 2 H)."""
    b0, b1, b2 = fourier_basis(t, period, harmonics)
    c = np.asarray(coefficients, float).reshape(3, 2 * harmonics)
    return b0 @ c.T, b1 @ c.T, b2 @ c.T


def condition_number(w: np.ndarray) -> float:
    """The condition number of W with unit columns (what identification's excitation check
    reports)."""
    scale = np.sqrt((w**2).sum(axis=0))
    ws = w / np.where(scale > 0, scale, 1.0)
    s = np.linalg.svd(ws, compute_uv=False)
    return float(s[0] / s[-1]) if s.size and s[-1] > 0 else float("inf")


def base_regressor(regressor, base, columns, alpha, dalpha, ddalpha) -> np.ndarray:
    """The stacked base regressor (3 points, r) of a sampled motion."""
    n = alpha.shape[0]
    y = np.asarray(regressor.map(n)(alpha.T, dalpha.T, ddalpha.T), float)
    rows = y.reshape(3, n, N_PARAMS).transpose(1, 0, 2).reshape(3 * n, N_PARAMS)
    return base.columns(rows[:, columns])


@dataclass(frozen=True)
class _Shaft:
    """The ratings of the motors with an entry in `motors`, at their shafts (NaN where a motor
    has no entry or no such rating): the excitation keeps them as `report` checks them. The
    shaft torque is the drive over the gear, tau_m = Y(alpha, dalpha, ddalpha) pi / N (the
    regressor times the config's parameters: the link torque plus the motor's rotor inertia
    and friction, model.motors)."""

    law: MotorLaw
    entries: tuple
    peak: np.ndarray
    rated: np.ndarray  # RMS over the period
    max_speed: np.ndarray
    stall: np.ndarray
    no_load: np.ndarray

    @classmethod
    def of(cls, config: Config):
        """The report's ratings (an entry's own, else the `limits` section's) of the motors
        with an entry; a motor without one has only the joint-side limits."""
        entries = config.motors.entries
        rate = ratings(config.motors, config.limits)
        has = np.array([e is not None for e in entries])

        def rating(name):
            return np.where(has, getattr(rate, name), np.nan)

        return cls(
            MotorLaw.of(config.motors, config.limits),
            tuple(entries),
            *(rating(k) for k in ("peak_torque", "rated_torque", "max_speed")),
            *(rating(k) for k in ("stall_torque", "no_load_speed")),
        )

    @property
    def any(self) -> bool:
        return any(e is not None for e in self.entries)

    def limits(self, keep: float = 1.0) -> LimitSet:
        """The peak, speed and envelope ratings as limits on (shaft torque, shaft speed),
        each scaled by `keep`."""
        return LimitSet.of(
            torque=keep * self.peak,
            speed=keep * self.max_speed,
            stall_torque=keep * self.stall,
            no_load_speed=keep * self.no_load,
        )

    def rows(self, drive, w10, backoff: float):
        """(expression, lower, upper) of every shaft rating at the sample points (drive,
        w10: 3 x points, uniform over one period), bounds tightened by `backoff`."""
        keep = 1.0 - backoff
        ones = np.ones(drive.shape[1])
        for i, motor in enumerate(self.limits(keep).motors):
            gear = float(self.law.gear[i])
            tau, speed = drive[i, :] / gear, gear * w10[i, :]
            if motor.torque is not None:
                yield ca.vec(motor.torque.scaled(tau)), -ones, ones
            if motor.speed is not None:
                yield ca.vec(motor.speed.scaled(speed)), -ones, ones
            if motor.envelope is not None:
                for e in motor.envelope.scaled(tau, speed):
                    yield ca.vec(e), -np.inf * ones, ones
            if np.isfinite(self.rated[i]):  # the mean of the periodic samples: the RMS
                mean_square = ca.sumsqr(tau / self.rated[i]) / ones.size
                yield mean_square, np.array([-np.inf]), np.array([keep**2])

    def series(self, traj) -> list[LimitSeries]:
        """Usage of every shaft rating along a dense trajectory of one period, as the report
        computes it (Coulomb friction exact)."""
        if not self.any:
            return []
        torque, speed = shaft_side(self.entries, traj.tau, traj.motor_speed, traj.ddphi[:, 0::3])
        out = [
            LimitSeries(
                f"shaft_{x.key}", f"{x.label} at the shaft", x.unit, x.value, x.limit, x.usage
            )
            for x in self.limits().series(torque, speed, traj.singularity_margin)
        ]
        for i, leg in enumerate("ABC"):
            if np.isfinite(self.rated[i]):
                value = np.full(traj.t.size, float(rms(traj.t, torque[:, i])))
                out.append(
                    LimitSeries(
                        f"shaft_rms_{leg}",
                        f"motor {leg} RMS torque at the shaft",
                        "N m",
                        value,
                        float(self.rated[i]),
                        value / self.rated[i],
                    )
                )
        return out


@dataclass(frozen=True)
class _Setting:
    """What every round of the design shares: the model, its regressor (3 x 72) and the base
    parameters of the requested columns, the config's parameters pi and its motors' shaft
    ratings."""

    model: Model
    regressor: ca.Function
    base: object
    columns: np.ndarray
    pi: np.ndarray
    shaft: _Shaft


class _Problem:
    """The excitation NLP on `points` samples of one period, bounds tightened by `backoff`
    (`limits` and `task` come tightened already)."""

    def __init__(self, setting: _Setting, task, limits, solver, points: int, backoff: float):
        model, regressor, base, columns = (
            setting.model,
            setting.regressor,
            setting.base,
            setting.columns,
        )
        h = task.harmonics
        t = np.arange(points) * task.period / points
        b0, b1, b2 = (ca.DM(m) for m in fourier_basis(t, task.period, h))
        x = ca.MX.sym("coefficients", 3 * 2 * h)
        c = ca.reshape(x, 2 * h, 3)  # column j: the coefficients of alpha_j
        alpha, dalpha, ddalpha = (b @ c for b in (b0, b1, b2))  # (points, 3)
        # compiled with its derivatives where solver.compile allows: the constraint Jacobian
        # took 1.29 s of a 2.8 s solve on the VM, 0.10 s compiled (paper's robot, 2
        # harmonics); the test's design at 3 harmonics went from 65 s to 13 s
        axis = task.camera_axis
        node, _ = with_compiler(
            lambda: model.node_function(axis, compiled=True),
            lambda: model.node_function(axis),
            solver.compile,
            "the excitation's model",
        )
        node = node.map(points)
        out = node.call({"alpha": alpha.T, "dalpha": dalpha.T})
        m9, hh = out["M9"], out["h"]
        tau = ca.vertcat(
            *[
                sum(m9[i + 3 * j, :] * ddalpha[:, j].T for j in range(3)) + hh[i, :]
                for i in range(3)
            ]
        )
        y = regressor.map(points)(alpha.T, dalpha.T, ddalpha.T)  # (3, 72 points)
        picked = [N_PARAMS * i + int(columns[j]) for i in range(points) for j in base.independent]
        ysel = y[:, picked]
        r = base.count
        w = ca.vertcat(*[ysel[:, r * i : r * (i + 1)] for i in range(points)])
        info = w.T @ w
        d = 1 / ca.sqrt(ca.diag(info))
        corr = info * (d @ d.T)
        objective = -ca.log(ca.det(corr))
        g, lbg, ubg = [], [], []
        rows = list(_rows(limits, tau, out, task))
        if setting.shaft.any:
            # the drive N tau_m at every point: Y pi, point by point (Y: 3 x 72 per point)
            blocks = ca.reshape(y.T, N_PARAMS, 3 * points).T  # row i points + k: motor i, point k
            drive = ca.reshape(ca.mtimes(blocks, ca.DM(setting.pi)), points, 3).T
            rows += setting.shaft.rows(drive, out["w10"], backoff)
        for row, lo, hi in rows:
            g.append(row)
            lbg.append(lo)
            ubg.append(hi)
        k = np.arange(1, h + 1)
        rest = ca.vertcat(ca.DM(k).T @ c[:h, :], ca.DM(k**2).T @ c[h:, :])  # at t = 0
        g.append(ca.vec(rest))
        lbg.append(np.zeros(6))
        ubg.append(np.zeros(6))
        self.nlp = {"x": x, "f": objective, "g": ca.vertcat(*g)}
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        self.solver = ca.nlpsol(
            "excitation",
            "ipopt",
            self.nlp,
            {
                "print_time": False,
                # a trial step into a pose the legs cannot reach evaluates to NaN; Ipopt
                # shortens it, and CasADi's warning of each one would only alarm the user
                "show_eval_warnings": False,
                "ipopt": {
                    "print_level": 5 if solver.verbose else 0,
                    "max_iter": min(solver.max_iter, 300),
                    "tol": 1e-6,
                    "acceptable_tol": 1e-4,
                    "sb": "yes",
                    # exact second derivatives of log det through the regressor at every
                    # point are costly to build; quasi-Newton needs the gradient only
                    "hessian_approximation": "limited-memory",
                },
            },
        )

    def solve(self, x0):
        start = time.perf_counter()
        sol = self.solver(x0=x0, lbg=self.lbg, ubg=self.ubg)
        stats = self.solver.stats()
        return np.asarray(sol["x"], float).ravel(), stats, time.perf_counter() - start


def _rows(limits, tau, out, task):
    """(expression, lower, upper) per limit at the points: the torque and speed boxes, the
    singularity margin, the legs' working modes, the tilt cone."""
    n = tau.shape[1]

    def ones(e):
        return np.ones(e.numel())

    if limits.torque is not None:
        e = ca.vec(tau / ca.repmat(ca.DM(limits.torque), 1, n))
        yield e, -ones(e), ones(e)
    if limits.speed is not None:
        e = ca.vec(out["w10"] / ca.repmat(ca.DM(limits.speed), 1, n))
        yield e, -ones(e), ones(e)
    if limits.min_conditioning > 0:
        e = ca.vec(out["margin"])
        yield e, limits.min_conditioning * ones(e), np.inf * ones(e)
    e = ca.vec(out["serial"])  # each leg in its working mode, as far from folding as K
    yield e, max(limits.min_conditioning, 1e-3) * ones(e), np.inf * ones(e)
    if task.tilt_cone is not None:
        e = ca.vec(ca.DM(task.cone_axis).T @ out["camera"])
        yield e, np.cos(task.tilt_cone) * ones(e), np.inf * ones(e)


def design_excitation(config: Config, progress=None) -> OptimizationResult:
    """The excitation motion of `config.task` (objective: excitation); never raises for a
    problem without solution (the result says)."""
    task, limits, solver = config.task, config.limits, config.solver
    model = Model(config.robot)
    law = MotorLaw.of(config.motors, config.limits)
    regressor = model.regressor_function(law.gear, config.simulate.coulomb_speed)
    settings = config.identify or IdentifySettings()
    columns = np.flatnonzero(settings.mask())
    base = structural_base(model, regressor, columns)
    setting = _Setting(
        model, regressor, base, columns, parameters(model.bodies, law), _Shaft.of(config)
    )
    # the margin for the robot as built on top of the usual back-off; the refinement aims at
    # 1 - margin of every limit on the dense grid
    target = 1.0 - task.margin
    backoff = task.margin + solver.backoff_for(False)
    points = max(solver.nodes, 16 * task.harmonics)
    rng = np.random.default_rng(0)
    x = rng.normal(scale=0.02, size=6 * task.harmonics) / np.tile(
        np.arange(1, task.harmonics + 1), 6
    )
    tally = {"solve_time_s": 0.0, "iterations": 0, "refinements": 0, "ipopt_status": ""}
    for round_ in range(solver.refinements + 1):
        nlp_limits, nlp_task = backed_off(limits, task, backoff)
        problem = _Problem(setting, nlp_task, nlp_limits, solver, points, backoff)
        start = x
        x, stats, elapsed = problem.solve(x)
        tally["solve_time_s"] += elapsed
        tally["iterations"] += stats["iter_count"]
        tally["ipopt_status"] = stats["return_status"]
        if progress is not None:
            progress(f"  excitation solve {round_}: {stats['return_status']}, {points} points")
        usable = stats["success"] or stats["return_status"] == "Maximum_Iterations_Exceeded"
        if not usable or not np.all(np.isfinite(x)):
            if stats["return_status"] == "Invalid_Number_Detected" and round_ < solver.refinements:
                # an iterate reached the edge of the workspace, where the model's derivatives
                # are infinite: again, from the round's start nearer home
                x = _pulled_home(setting, task, limits, 0.8 * start, points * solver.check_factor)
                tally["refinements"] += 1
                continue
            message = f"Ipopt: {stats['return_status']} ({points} points)"
            return _result(SolveStatus.FAILED, message, **tally)
        try:
            checked = _dense_check(setting, task, limits, x, points * solver.check_factor)
        except MotionError as exc:  # between the points the motion left the reachable poses
            if round_ == solver.refinements:
                return _result(SolveStatus.FAILED, f"the dense re-check: {exc}", **tally)
            points *= 2
            x = _pulled_home(setting, task, limits, x, points * solver.check_factor)
            tally["refinements"] += 1
            continue
        worst = checked.worst
        if worst <= target or round_ == solver.refinements:
            break
        # between the points the motion came nearer a limit than the margin: far off, twice
        # the points; close, every bound tightened by the excess
        if worst > 1.05 * target:
            points *= 2
        else:
            backoff = min(backoff + (worst - target) + 0.005, 0.9)
        tally["refinements"] += 1
    return _finish(setting, task, checked, x, points, tally)


def _finish(setting: _Setting, task, checked: _Checked, x, points: int, tally):
    """The result of the design's last round: solved where every limit holds on the dense
    grid (the message gives the margin left to the nearest), failed where one breaks."""
    motion = checked.motion
    w = base_regressor(setting.regressor, setting.base, setting.columns, *(m[:-1] for m in motion))
    cond = condition_number(w)
    nearest = max(checked.usage, key=lambda s: s.max_usage, default=None)
    margin = (
        ""
        if nearest is None
        else (
            f"; nearest limit: {nearest.label} at {100 * nearest.max_usage:.1f} %"
            f" (margin asked: {100 * task.margin:g} %)"
        )
    )
    status, message = (
        SolveStatus.SOLVED,
        f"excitation over {task.period:g} s, {task.harmonics} harmonics: condition number "
        f"{cond:.4g} of the base regressor ({setting.base.count} base parameters){margin}",
    )
    if checked.worst > 1 + ACCEPT:
        status, message = (
            SolveStatus.FAILED,
            f"the dense re-check finds {nearest.label} at {100 * nearest.max_usage:.2f} % of "
            "its limit",
        )
    fields = {
        "trajectory": checked.trajectory,
        "usage": tuple(checked.usage),
        "camera": checked.camera,
        "plan": x,
    }
    return _result(
        status, message, duration=task.period, objective_value=cond, nodes=points, **fields, **tally
    )


@dataclass(frozen=True)
class _Checked:
    """A motion on the dense grid: (alpha, dalpha, ddalpha), its trajectory, the usage of
    every limit (the shaft ratings' too), the camera axis where a tilt cone asks."""

    motion: tuple
    trajectory: object
    usage: list
    camera: object

    @property
    def worst(self) -> float:
        return max((s.max_usage for s in self.usage), default=0.0)


def _pulled_home(setting: _Setting, task, limits, x, samples: int):
    """The coefficients scaled towards home (x = 0: at rest there, reachable) until their
    motion is reachable on the dense grid, so that the next solve starts where the model is
    defined."""
    for _ in range(30):
        x = 0.8 * x
        try:
            _dense_check(setting, task, limits, x, samples)
        except MotionError:
            continue
        return x
    return np.zeros_like(x)


def _dense_check(setting: _Setting, task, limits, x, samples: int):
    """The motion of coefficients `x` on `samples` intervals of the period, checked. Raises
    MotionError where the motion leaves the reachable poses."""
    model = setting.model
    dense = np.arange(samples + 1) * task.period / samples
    coefficients = x.reshape(3, 2 * task.harmonics)  # CasADi: column j, alpha_j
    alpha, dalpha, ddalpha = motion_of(coefficients, dense, task.period, task.harmonics)
    traj = model.evaluate(dense, alpha, dalpha, ddalpha, min_conditioning=0.0)
    camera = model.camera_path(alpha, task.camera_axis) if task.tilt_cone else None
    usage = limit_series(traj, limits, camera=camera, task=task) + setting.shaft.series(traj)
    return _Checked((alpha, dalpha, ddalpha), traj, usage, camera)


def _result(status, message, **fields) -> OptimizationResult:
    return OptimizationResult(
        status=status, message=message, objective=Objective.EXCITATION, path=PathKind.FREE, **fields
    )
