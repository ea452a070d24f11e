"""Time scaling along a fixed geodesic path: the path-coordinate form with b = s_dot^2.

Along alpha(s) the torques are affine in (s_ddot, b): tau = a(s) s_ddot + B(s) b + c(s), with
c = f(alpha, 0, 0), a = f(alpha, 0, alpha') - c, B = f(alpha, alpha', alpha'') - c (f the
inverse dynamics); the motor speeds are w = w_hat(s) sqrt(b). With s_ddot = u constant on
each interval, b is linear in s there: b(k, theta) = (1 - theta) b_k + theta b_k+1 and
b_k+1 - b_k = 2 u_k ds. Box torque and speed limits are then linear in (u, b), and the
duration sum 2 ds / (sqrt(b_k) + sqrt(b_k+1)) is convex in b: minimum time is a convex
problem (Verscheure et al. 2009; the reachability view of TOPP-RA, Pham & Pham 2018).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..config import LimitsConfig, Objective
from ..model import LimitSet
from ..motion import GeodesicPath, PathPlan
from .nlp import check_points, energy_regularisation, ipopt_options, scale_at_guess, solve_opti
from .path_form import knot_times, knots, path_coefficients
from .problem import Problem


def path_problem(model, task, limits, path: GeodesicPath) -> str | None:
    """Why the fixed geodesic path itself breaks a pose limit (reach, singularity margin,
    tilt cone), or None: then only its timing is left to choose."""
    s = np.linspace(0, path.n_segments, 40 * path.n_segments + 1)
    coef = path_coefficients(model, task.camera_axis, path, s)
    if coef["reach"].min() < 0:
        i = int(np.argmin(coef["reach"].min(axis=1)))
        return f"the geodesic path leaves the reach of the legs at s = {s[i]:.3g}"
    bad = np.flatnonzero(
        np.minimum(coef["margin"], coef["serial"].min(axis=1)) < limits.min_conditioning
    )
    if bad.size:
        return (
            f"the geodesic path passes within the singularity margin "
            f"({limits.min_conditioning:g}) at s = {s[bad[0]]:.3g} of {path.n_segments}"
        )
    tilt = LimitSet.from_config(limits, task).tilt
    if tilt is not None:
        bad = np.flatnonzero(~tilt.contains(coef["camera"], slack=1e-12))
        if bad.size:
            return f"the geodesic path leaves the tilt cone at s = {s[bad[0]]:.3g}"
    return None


def _guess_b(coef_knots, limits: LimitsConfig, s, junctions, objective, duration, angles):
    """A starting profile b(s): a sin^2 bump per segment under a crude velocity bound, or the
    cosine time law of the requested duration."""
    seg_pos = s - np.floor(np.minimum(s, len(angles) - 1e-12))
    shape = np.sin(np.pi * seg_pos) ** 2
    shape[junctions] = 0.0
    if objective is not Objective.MIN_TIME and duration is not None:
        t_seg = duration / len(angles)
        return (np.pi / t_seg) ** 2 * seg_pos * (1 - seg_pos)
    bound = np.inf
    if limits.torque is not None:
        room = limits.torque - np.abs(coef_knots["c"])
        with np.errstate(divide="ignore", invalid="ignore"):
            bound = min(
                bound, np.nanmin(np.where(room > 0, room / np.abs(coef_knots["B"]), np.inf))
            )
    if limits.speed is not None:
        with np.errstate(divide="ignore"):
            bound = min(
                bound, np.min(limits.speed**2 / np.maximum(coef_knots["w_hat"] ** 2, 1e-300))
            )
    if not np.isfinite(bound):
        bound = 1.0
    return 0.5 * max(bound, 1e-8) * shape


def by_reachability(limits: LimitsConfig) -> bool:
    """Whether the geodesic minimum time is solved by reachability: every limit linear in
    (s_ddot, b), so no torque-speed envelope."""
    return limits.stall_torque is None


def solve_geodesic_min_time(problem: Problem, extra=None, warm=None):
    """Minimum time along `problem.path`: by reachability (optimal.reachability, the same
    transcription solved exactly by a backward and a forward pass, on nodes x
    reachability_factor intervals since it costs a few microseconds per interval) where every
    limit is linear in (s_ddot, b); with the torque-speed envelope, by Ipopt on `nodes`."""
    model, task, limits, solver, path = (
        problem.model,
        problem.task,
        problem.limits,
        problem.solver,
        problem.path,
    )
    if by_reachability(limits):
        from .reachability import solve_reachability

        s, junctions = knots(path, solver.nodes * solver.reachability_factor)
        fixed = np.zeros(s.size, bool)
        fixed[junctions] = True
        return solve_reachability(model, task, limits, path, s, fixed, extra, solver.compile)
    return solve_geodesic(problem, objective=Objective.MIN_TIME, extra=extra, warm=warm)


@dataclass
class _PathNlp:
    """The path-coordinate transcription being built: knots, check points, the profile
    b = s_dot^2 at the knots (0 at the rest points) and u = s_ddot on each interval."""

    opti: ca.Opti
    s: np.ndarray
    ds: np.ndarray
    is_fixed: np.ndarray
    pk: np.ndarray
    pth: np.ndarray
    coef: dict
    b: ca.MX
    u: ca.MX

    @property
    def n(self) -> int:
        return self.s.size - 1


def _path_variables(problem: Problem, objective, extra, warm) -> _PathNlp:
    """Knots, check points, path coefficients there, the variables (scaled at the guess)
    and the profile's own rows: b >= 0 and b_k+1 - b_k = 2 u_k ds."""
    solver, path = problem.solver, problem.path
    s, junctions = knots(path, solver.nodes)
    n = s.size - 1
    ds = np.diff(s)
    is_fixed = np.zeros(s.size, bool)
    is_fixed[junctions] = True  # rest at the ends and at every via point
    free_idx = np.flatnonzero(~is_fixed)
    pk, pth = check_points(n, extra)
    s_pts = s[pk] + pth * ds[pk]
    coef = path_coefficients(problem.model, problem.task.camera_axis, path, s_pts, solver.compile)

    if warm is not None:
        b0 = warm.b.copy()
    else:
        # the knots are among the check points: (k, 0) for every interval, then (n - 1, 1)
        at_knots = np.append(np.arange(0, 2 * n, 2), 2 * n - 1)
        coef_knots = {key: value[at_knots] for key, value in coef.items()}
        b0 = _guess_b(
            coef_knots, problem.limits, s, junctions, objective, problem.duration, path.angles
        )
    b_scale = max(float(np.max(b0)), 1e-12)
    u0 = np.diff(b0) / (2 * ds)
    u_scale = max(float(np.max(np.abs(u0))), b_scale)

    opti = ca.Opti()
    b_var = opti.variable(free_idx.size)
    u_var = opti.variable(n)
    opti.set_initial(b_var, b0[free_idx] / b_scale)
    opti.set_initial(u_var, u0 / u_scale)
    parts, j = [], 0
    for i in range(s.size):
        if is_fixed[i]:
            parts.append(ca.MX(0))
        else:
            parts.append(b_scale * b_var[j])
            j += 1
    b = ca.vertcat(*parts)
    u = u_scale * u_var
    opti.subject_to(b_var >= 0)
    opti.subject_to((b[1:] - b[:-1] - 2 * ca.DM(ds) * u) / b_scale == 0)
    return _PathNlp(opti, s, ds, is_fixed, pk, pth, coef, b, u)


def _path_limits(nlp: _PathNlp, limits: LimitsConfig):
    """Torques and speeds at the check points, and the limit rows on them; returns
    (tau per motor, speed per motor) as columns over the check points."""
    opti, coef, b, pk, pth = nlp.opti, nlp.coef, nlp.b, nlp.pk, nlp.pth
    # b at the check points, linear in the knots; exactly 0 where both ends are rest points
    b_pts = ca.vertcat(
        *[
            (1 - th) * b[k] + th * b[k + 1] if 0 < th < 1 else b[k + int(th)]
            for k, th in zip(pk, pth, strict=True)
        ]
    )
    zero_pts = np.array(
        [
            (th == 0 and nlp.is_fixed[k]) or (th == 1 and nlp.is_fixed[k + 1])
            for k, th in zip(pk, pth, strict=True)
        ]
    )
    u_pts = nlp.u[list(pk)]
    tau = []
    for i in range(3):
        tau.append(
            ca.DM(coef["a"][:, i]) * u_pts + ca.DM(coef["B"][:, i]) * b_pts + ca.DM(coef["c"][:, i])
        )
    sqrt_b = ca.vertcat(*[ca.MX(0) if z else ca.sqrt(b_pts[p]) for p, z in enumerate(zero_pts)])
    speed = [ca.DM(coef["w_hat"][:, i]) * sqrt_b for i in range(3)]
    for i, motor in enumerate(LimitSet.from_config(limits).motors):
        if motor.torque is not None:
            opti.subject_to(opti.bounded(-1, motor.torque.scaled(tau[i]), 1))
        if motor.speed is not None:
            opti.subject_to(motor.speed.path_rows(coef["w_hat"][:, i], b_pts) <= 1)
        if motor.envelope is not None:
            for row in motor.envelope.path_rows(tau[i], coef["w_hat"][:, i], sqrt_b):
                opti.subject_to(row)
    return tau, speed


def _path_objective(nlp: _PathNlp, tau, speed, objective, limits, duration) -> None:
    """The duration sum 2 ds / (sqrt(b_k) + sqrt(b_k+1)), or at a fixed duration the torque
    or energy integral (trapezoidal on the interval ends)."""
    opti = nlp.opti
    sb = ca.sqrt(nlp.b)
    dt = 2 * ca.DM(nlp.ds) / (sb[:-1] + sb[1:])
    total_time = ca.sum1(dt)
    base = 2 * nlp.n  # check_points lists the interval ends first
    start_pts, end_pts = list(np.arange(0, base, 2)), list(np.arange(1, base, 2))

    def trapezoid(per_point):
        return ca.dot(dt, per_point[start_pts] + per_point[end_pts]) / 2

    if objective is Objective.MIN_TIME:
        opti.minimize(total_time)
        return
    opti.subject_to(total_time == duration)
    if objective is Objective.MIN_TORQUE:
        opti.minimize(trapezoid(sum(tau[i] ** 2 for i in range(3))))
        return
    work = opti.variable(3, base)
    opti.subject_to(ca.vec(work) >= 0)
    reg = energy_regularisation(limits, duration)
    for i in range(3):
        opti.subject_to(work[i, :].T >= tau[i][:base] * speed[i][:base])
    wsum = ca.sum1(work).T
    sq = sum(tau[i][:base] ** 2 for i in range(3))
    opti.minimize(trapezoid(wsum) + reg * trapezoid(sq))
    opti.set_initial(work, 0)


def solve_geodesic(
    problem: Problem,
    *,
    objective: Objective | None = None,
    extra: dict[int, list[float]] | None = None,
    warm: PathPlan | None = None,
):
    """Optimal timing of `problem.path` under its limits, for `objective` (the task's by
    default) and, at a fixed duration, the task's duration; returns (PathPlan, NlpOutcome)."""
    build_start = time.perf_counter()
    objective = objective or problem.objective
    nlp = _path_variables(problem, objective, extra, warm)
    tau, speed = _path_limits(nlp, problem.limits)
    _path_objective(nlp, tau, speed, objective, problem.limits, problem.duration)

    # b >= 0 as a true variable bound, never relaxed: the interior point then keeps every
    # iterate at b > 0, where sqrt(b) in the duration is defined
    opts = ipopt_options(problem.solver, warm=warm is not None)
    opts.update({"detect_simple_bounds": True, "ipopt.bound_relax_factor": 0.0})
    if objective is not Objective.MIN_TIME:  # the integrals scaled at the guess, as free_path
        scale_at_guess(nlp.opti, opts)
    nlp.opti.solver("ipopt", opts)
    value, outcome = solve_opti(nlp.opti, build_start)
    b_sol = np.maximum(np.asarray(value(nlp.b), float).ravel(), 0.0)
    b_sol[nlp.is_fixed] = 0.0
    u_sol = np.asarray(value(nlp.u), float).ravel()
    return PathPlan(problem.path, nlp.s, b_sol, u_sol, knot_times(b_sol, nlp.ds)), outcome
