"""Excitation trajectories (task.objective: excitation): the periodic motion identification
reads best, within every limit that optimize keeps.

Each Euler angle is a finite Fourier series of `task.harmonics` harmonics of 1 / `task.period`
(Swevers et al.), alpha_j(t) = sum_k a_jk sin(k w t) + b_jk (cos(k w t) - 1), which starts and
ends at home; the motion also starts and ends at rest (sum_k k a_jk = 0, sum_k k^2 b_jk = 0).
The coefficients maximise log det of the information matrix of the base regressor with unit
columns, sum_i W_i^T W_i normalised to its diagonal: the log of a number in (0, 1] that is 1
for orthogonal columns, the conditioning the estimate needs. The torque, speed, singularity
margin and tilt-cone limits hold at the sample points (tightened by the solver's back-off)
and are re-checked on a grid `solver.check_factor` times finer; where the re-check finds a
limit broken by more than 5 %, the problem is solved again on twice the points, and closer,
with every bound tightened by the excess, from the last coefficients, up to
`solver.refinements` times.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from ..config import Config, IdentifySettings, Objective, PathKind
from ..model import Model, MotorLaw, limit_series, with_compiler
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
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


def base_regressor(regressor, base, columns, alpha, dalpha, ddalpha) -> np.ndarray:
    """The stacked base regressor (3 points, r) of a sampled motion."""
    n = alpha.shape[0]
    y = np.asarray(regressor.map(n)(alpha.T, dalpha.T, ddalpha.T), float)
    rows = y.reshape(3, n, N_PARAMS).transpose(1, 0, 2).reshape(3 * n, N_PARAMS)
    return base.columns(rows[:, columns])


class _Problem:
    """The excitation NLP on `points` samples of one period."""

    def __init__(self, model, regressor, base, columns, task, limits, solver, points):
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
        for row, lo, hi in _rows(limits, tau, out, task):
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
    backoff = solver.backoff_for(False)
    points = max(solver.nodes, 16 * task.harmonics)
    rng = np.random.default_rng(0)
    x = rng.normal(scale=0.02, size=6 * task.harmonics) / np.tile(
        np.arange(1, task.harmonics + 1), 6
    )
    tally = {"solve_time_s": 0.0, "iterations": 0, "refinements": 0, "ipopt_status": ""}
    for round_ in range(solver.refinements + 1):
        nlp_limits, nlp_task = backed_off(limits, task, backoff)
        problem = _Problem(model, regressor, base, columns, nlp_task, nlp_limits, solver, points)
        x, stats, elapsed = problem.solve(x)
        tally["solve_time_s"] += elapsed
        tally["iterations"] += stats["iter_count"]
        tally["ipopt_status"] = stats["return_status"]
        if progress is not None:
            progress(f"  excitation solve {round_}: {stats['return_status']}, {points} points")
        usable = stats["success"] or stats["return_status"] == "Maximum_Iterations_Exceeded"
        if not usable or not np.all(np.isfinite(x)):
            message = f"Ipopt: {stats['return_status']} ({points} points)"
            return _result(SolveStatus.FAILED, message, **tally)
        motion, traj, usage, camera = _dense_check(
            model, task, limits, x, points * solver.check_factor
        )
        worst = max((s.max_usage for s in usage), default=0.0)
        if worst <= 1.0 or round_ == solver.refinements:
            break
        # between the points the motion broke a limit: far off, twice the points; close, every
        # bound tightened by the excess
        if worst > 1.05:
            points *= 2
        else:
            backoff = min(backoff + (worst - 1.0) + 0.005, 0.5)
        tally["refinements"] += 1
    w = base_regressor(regressor, base, columns, *(m[:-1] for m in motion))
    cond = condition_number(w)
    status, message = (
        SolveStatus.SOLVED,
        (
            f"excitation over {task.period:g} s, {task.harmonics} harmonics: condition number "
            f"{cond:.4g} of the base regressor ({base.count} base parameters)"
        ),
    )
    if worst > 1 + ACCEPT:
        bad = max(usage, key=lambda s: s.max_usage)
        status, message = (
            SolveStatus.FAILED,
            (f"the dense re-check finds {bad.label} at {100 * bad.max_usage:.2f} % of its limit"),
        )
    fields = {"trajectory": traj, "usage": tuple(usage), "camera": camera, "plan": x}
    return _result(
        status, message, duration=task.period, objective_value=cond, nodes=points, **fields, **tally
    )


def _dense_check(model, task, limits, x, samples: int):
    """The motion of coefficients `x` on `samples` intervals of the period: ((alpha, dalpha,
    ddalpha), trajectory, limit usage, camera axis where a tilt cone asks)."""
    dense = np.arange(samples + 1) * task.period / samples
    coefficients = x.reshape(3, 2 * task.harmonics)  # CasADi: column j, alpha_j
    alpha, dalpha, ddalpha = motion_of(coefficients, dense, task.period, task.harmonics)
    traj = model.evaluate(dense, alpha, dalpha, ddalpha, min_conditioning=0.0)
    camera = model.camera_path(alpha, task.camera_axis) if task.tilt_cone else None
    usage = limit_series(traj, limits, camera=camera, task=task)
    return (alpha, dalpha, ddalpha), traj, usage, camera


def _result(status, message, **fields) -> OptimizationResult:
    return OptimizationResult(
        status=status, message=message, objective=Objective.EXCITATION, path=PathKind.FREE, **fields
    )
