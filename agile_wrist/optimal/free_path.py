"""Free-path optimal reorientation: direct transcription in the Euler angles of eq. (4).

States alpha, dalpha at N+1 nodes; the control ddalpha = u_k is constant on each interval,
so the double integrator is integrated exactly and the motion between nodes is known in
closed form (motion.PiecewiseQuadratic). The inverse dynamics, motor speeds and singularity
margin of the model (named Functions, mapped over all check points) are constrained at both
ends of every interval and at any extra points the refinement adds. Via targets split the
horizon into phases of equal node counts, each with its own duration.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..config import LimitsConfig, Objective
from ..model import LimitSet, call_mapped, orthonormal_complement, platform_rotation
from ..motion import PiecewiseQuadratic
from .nlp import (
    check_points,
    energy_regularisation,
    ipopt_options,
    model_at_check_points,
    scale_at_guess,
    solve_opti,
)
from .problem import Problem
from .targets import Waypoint

MIN_TIME_SCALE = 10.0  # the scaled objective of a free-path minimum time at the guessed duration

# Minimum energy. Its optimum sits where most power products m10 w10 are 0 (the motors coast
# with no torque between a short push and a short brake), and Ipopt's barrier problems there
# are strongly indefinite (m10 w10 is a saddle): some 40 iterations at one barrier value.
# Measured on the paper's robot under 0.5 N m and 30 rad/s, turning to Euler angles
# (10, 20, 30) deg in 0.3 and 0.6 s, (30, -10, 0) in 0.4 s and (-20, 15, 10) in 0.35 s, at 50,
# 100 and 200 nodes: with the torques lifted into variables (_lift_torques), the rows on one
# variable passed to Ipopt as bounds, a first barrier parameter of 1e-3 and each barrier
# problem solved to 30 mu instead of 10 mu, the twelve solves take 415 iterations instead of
# 665 (5.6 s instead of 12.6 s); none ends higher and eight reach optima 0.4-17 % lower. The
# options without the lifting: 477 iterations (8.4 s); the lifting and bounds without the
# options: 1108. On twelve random tasks (goals within 35 deg, durations 1.5-3 x the minimum,
# vias and torque-speed envelopes among them, 50 nodes) 12.1 s became 10.5 s, and the local
# optimum reached moved both ways: three 0.6-4.1 % lower, three 0.6-3.0 % higher (the
# positive work has many local minima; which one Ipopt reaches depends on its path). Tried
# and no better: the other barrier updates, smoothing max(0, m10 w10), Gauss-Newton or no
# Hessian for the power rows, lifting the speeds too, warm starts.
ENERGY_OPTIONS = {"detect_simple_bounds": True, "ipopt.barrier_tol_factor": 30.0}
ENERGY_COLD_START = {"ipopt.mu_init": 1e-3}


def _lift_torques(opti: ca.Opti, tau, limits: LimitsConfig):
    """The motor torques as decision variables, in units of the largest torque limit (1 N m
    where none), tied to the model's M ddalpha + h by equality rows; returns them in N m.
    The torque limits become bounds on single variables, and the power products of minimum
    energy act on variables instead of on the model's expressions."""
    ref = float(np.max(limits.torque)) if limits.torque is not None else 1.0
    lifted = opti.variable(*tau.shape)
    opti.subject_to(ca.vec(lifted - tau / ref) == 0)
    opti.set_initial(lifted, np.asarray(opti.debug.value(tau, opti.initial())) / ref)
    return ref * lifted


def _acceleration_scale(node_fun, alpha, limits: LimitsConfig) -> float | None:
    """The Euler acceleration the torque limits give at rest at pose `alpha`: the largest
    limit over the largest singular value of M (tau = M ddalpha + h); None without torque
    limits."""
    if limits.torque is None:
        return None
    m9 = np.asarray(call_mapped(node_fun, alpha[None, :], np.zeros((1, 3)))["M9"], float)
    norm = float(np.linalg.norm(m9.reshape(3, 3), 2))
    return float(np.max(limits.torque)) / norm if norm > 0 else None


def _serial_watch(state_fun, alpha, dalpha, level: float) -> set[int]:
    """Nodes of the guess where some leg's serial measure is below `level`."""
    serial = call_mapped(state_fun, alpha, dalpha)["serial"]
    return {int(k) for k in np.flatnonzero(serial.min(axis=0) < level)}


def phase_layout(nodes: int, n_phases: int) -> list[int]:
    """Nodes per phase (the stretches between waypoints): equal shares, at least 2 each."""
    per = max(2, int(round(nodes / n_phases)))
    return [per] * n_phases


def plan_phase_durations(plan, n_phases: int, nodes: int) -> list[float]:
    """The duration of each phase of a free-path plan."""
    edges = np.concatenate([[0], np.cumsum(phase_layout(nodes, n_phases))])
    return [float(plan.t[edges[i + 1]] - plan.t[edges[i]]) for i in range(n_phases)]


def _waypoint_constraints(opti, alpha_col, waypoint: Waypoint, camera_axis):
    """The orientation itself, or for a roll-free pointing the camera axis along the direction
    (its components across the direction zero, along it positive)."""
    if waypoint.is_full:
        opti.subject_to(alpha_col == ca.DM(waypoint.alpha))
        return
    cam = platform_rotation(alpha_col).T @ ca.DM(camera_axis)
    u, v = orthonormal_complement(waypoint.direction)
    opti.subject_to(ca.dot(cam, ca.DM(u)) == 0)
    opti.subject_to(ca.dot(cam, ca.DM(v)) == 0)
    opti.subject_to(ca.dot(cam, ca.DM(waypoint.direction)) >= 0)


@dataclass(frozen=True)
class FreeStart:
    """Where a free-path solve starts: any plan with `at_times` (a geodesic timing, a cosine
    law, the last solve), the duration of each phase on it, and a minimum time it makes likely
    (the geodesic one, or the last solve's; None for a plain guess), which scales a
    minimum-time objective."""

    guess: object
    phase_durations: list[float]
    time_estimate: float | None = None


@dataclass
class _FreeNlp:
    """The transcription being built: variables (scaled by the guess's largest speed and
    acceleration), the interval lengths h and the guess at the nodes."""

    opti: ca.Opti
    phases: list[int]
    alpha: ca.MX
    vel: ca.MX  # scaled: v = v_scale vel
    acc: ca.MX  # scaled: u = u_scale acc
    v: ca.MX
    u: ca.MX
    t_phase: ca.MX | ca.DM
    h: ca.MX  # 1 x N interval lengths
    h3: ca.MX  # the same, 3 x N
    a0: np.ndarray
    v0: np.ndarray
    v_scale: float
    u_scale: float

    @property
    def n(self) -> int:
        return sum(self.phases)


def _guess_at_nodes(start: FreeStart, phases: list[int]):
    """The guess on the node grid of its phase durations: (alpha, dalpha, ddalpha) rows."""
    durations = start.phase_durations
    t_nodes = np.concatenate(
        [[0.0]]
        + [
            t0 + np.linspace(0, d, p + 1)[1:]
            for t0, d, p in zip(
                np.concatenate([[0], np.cumsum(durations)[:-1]]),
                durations,
                phases,
                strict=True,
            )
        ]
    )
    _, a0, v0, _ = start.guess.at_times(t_nodes)
    u0 = np.diff(v0, axis=0) / np.diff(t_nodes)[:, None]
    return a0, v0, u0


def _free_variables(problem: Problem, start: FreeStart) -> _FreeNlp:
    """States at the N+1 nodes, controls on the N intervals and the phase durations (a
    variable for minimum time or with vias, summing to the task's duration then)."""
    phases = phase_layout(problem.solver.nodes, len(problem.waypoints) - 1)
    n = sum(phases)
    phase_of = np.repeat(np.arange(len(phases)), phases)
    a0, v0, u0 = _guess_at_nodes(start, phases)
    v_scale = max(float(np.max(np.abs(v0))), 1e-3)
    u_scale = max(float(np.max(np.abs(u0))), 1e-3)

    opti = ca.Opti()
    alpha = opti.variable(3, n + 1)
    vel = opti.variable(3, n + 1)
    acc = opti.variable(3, n)
    opti.set_initial(alpha, a0.T)
    opti.set_initial(vel, v0.T / v_scale)
    opti.set_initial(acc, u0.T / u_scale)
    objective = problem.objective
    if objective is Objective.MIN_TIME or len(phases) > 1:
        t_phase = opti.variable(len(phases))
        opti.set_initial(t_phase, start.phase_durations)
        opti.subject_to(t_phase >= 1e-4)
        if objective is not Objective.MIN_TIME:
            opti.subject_to(ca.sum1(t_phase) == problem.duration)
    else:
        t_phase = ca.DM([problem.duration])
    h = ca.horzcat(*[t_phase[phase_of[k]] / phases[phase_of[k]] for k in range(n)])
    return _FreeNlp(
        opti,
        phases,
        alpha,
        vel,
        acc,
        v_scale * vel,
        u_scale * acc,
        t_phase,
        h,
        ca.repmat(h, 3, 1),
        a0,
        v0,
        v_scale,
        u_scale,
    )


def _free_motion_rows(nlp: _FreeNlp, problem: Problem) -> None:
    """The double integrator integrated exactly, the targets at the phase junctions and rest
    at both ends where the task asks."""
    opti, alpha, v, u, h3 = nlp.opti, nlp.alpha, nlp.v, nlp.u, nlp.h3
    opti.subject_to((alpha[:, 1:] - alpha[:, :-1] - v[:, :-1] * h3 - 0.5 * u * h3**2) == 0)
    opti.subject_to((v[:, 1:] - v[:, :-1] - u * h3) / nlp.v_scale == 0)
    junction = np.concatenate([[0], np.cumsum(nlp.phases)])
    for j, waypoint in zip(junction, problem.waypoints, strict=True):
        _waypoint_constraints(opti, alpha[:, int(j)], waypoint, problem.task.camera_axis)
    if problem.task.rest:
        opti.subject_to(nlp.vel[:, 0] == 0)
        opti.subject_to(nlp.vel[:, nlp.n] == 0)


def _free_limit_rows(nlp: _FreeNlp, problem: Problem, node_fun, extra):
    """The model at the check points (both ends of every interval and `extra`) and every
    limit on it; returns the torques there (lifted into variables for minimum energy) and the
    motor speeds at the states."""
    opti, n, limits, task = nlp.opti, nlp.n, problem.limits, problem.task
    pk, pth = check_points(n, extra)
    tau_h = ca.repmat(ca.DM(pth).T, 3, 1) * nlp.h3[:, list(pk)]
    tau, state, at_state, xk = model_at_check_points(
        node_fun, nlp.alpha, nlp.v, nlp.u, tau_h, pk, pth
    )
    if problem.objective is Objective.MIN_ENERGY:
        tau = _lift_torques(opti, tau, limits)
    w, margin, serial = state["w10"], state["margin"], state["serial"]
    limit_set = LimitSet.from_config(limits, task)
    for i, motor in enumerate(limit_set.motors):
        if motor.torque is not None:
            opti.subject_to(opti.bounded(-1, motor.torque.scaled(tau[i, :]), 1))
        if motor.speed is not None:
            opti.subject_to(opti.bounded(-1, motor.speed.scaled(w[i, :]), 1))
        if motor.envelope is not None:
            # each torque point with the speed of its state (the extras on nodes repeat)
            points = list(range(2 * n)) + list(xk)
            rows = motor.envelope.rows(tau[i, points], w[i, list(at_state[points])])
            for row in rows:
                opti.subject_to(row)
    if limit_set.margin is not None:
        for row in limit_set.margin.rows(margin):
            opti.subject_to(row)
        # Each leg's serial measure (the Frobenius margin misses legs folding together):
        # imposed where the guess comes near it and at every point the refinement adds;
        # the dense re-check finds any other point. Imposed everywhere, these rows, though
        # never active, cost Ipopt five times the iterations (140 against 28 at 50 nodes).
        watch = _serial_watch(node_fun, nlp.a0, nlp.v0, 5 * limits.min_conditioning)
        watch |= {
            int(k) + int(th)
            for k, th in zip(pk[2 * n :], pth[2 * n :], strict=True)
            if th in (0.0, 1.0)
        }  # refined points that are nodes (k or k + 1)
        cols = sorted(watch) + list(range(n + 1, n + 1 + xk.size))
        if cols:
            for row in limit_set.margin.rows(ca.vec(serial[:, cols])):
                opti.subject_to(row)
    opti.subject_to(ca.vec(state["reach"]) >= 0)
    if limit_set.tilt is not None:
        for row in limit_set.tilt.rows(state["camera"]):
            opti.subject_to(row)
    return tau, w


def _free_objective(nlp: _FreeNlp, problem: Problem, start: FreeStart, node_fun, tau, w):
    """The duration (with a tiny smoothing penalty), or at a fixed duration the torque or
    positive-work integral, trapezoidal on the interval ends."""
    opti, n, h, objective = nlp.opti, nlp.n, nlp.h, problem.objective
    base = 2 * n
    starts, ends = list(range(0, base, 2)), list(range(1, base, 2))
    if objective is Objective.MIN_TIME:
        # On singular arcs the duration does not decide the control; a tiny penalty on its
        # changes (1e-6 of the guessed duration per change of the guess's largest
        # acceleration) picks the smooth one. Where the guess is no minimum-time motion (the
        # 1 s cosine law), its accelerations are far too small a unit: the penalty made 6 % of
        # the objective and the optimum 3.4 % longer (sweep example, proximal arc 105 deg);
        # there the unit is the acceleration the torque limits give.
        u_ref = nlp.u_scale
        if start.time_estimate is None:
            u_ref = _acceleration_scale(node_fun, nlp.a0[0], problem.limits) or nlp.u_scale
        change = (nlp.u_scale / u_ref) * (nlp.acc[:, 1:] - nlp.acc[:, :-1])  # units of u_ref
        smooth = 1e-6 * sum(start.phase_durations) * ca.sumsqr(change)
        opti.minimize(ca.sum1(nlp.t_phase) + smooth)
        return
    sq = ca.sum1(tau[:, :base] ** 2)
    integral_sq = ca.dot(h, sq[starts] + sq[ends]) / 2
    if objective is Objective.MIN_TORQUE:
        opti.minimize(integral_sq)
        return
    # positive mechanical work: slack `work` >= max(0, m10 w10) at both interval ends
    w_base = ca.horzcat(w[:, :n], w[:, 1 : n + 1])  # nodes k (starts), k+1 (ends)
    t_base = ca.horzcat(tau[:, starts], tau[:, ends])
    work = opti.variable(3, base)
    opti.subject_to(ca.vec(work) >= 0)
    opti.subject_to(ca.vec(work - t_base * w_base) >= 0)
    # start on the slacks' lower bound, max(0, m10 w10) at the guess
    guess_power = np.asarray(opti.debug.value(t_base * w_base, opti.initial()))
    opti.set_initial(work, np.maximum(guess_power, 0.0))
    ws = ca.sum1(work)
    opti.minimize(
        ca.dot(h, ws[:n] + ws[n:]) / 2
        + energy_regularisation(problem.limits, problem.duration) * integral_sq
    )


def _free_options(opti: ca.Opti, problem: Problem, start: FreeStart, warm: bool) -> dict:
    """Ipopt's options for the objective: its scaling at the guess, and for minimum energy
    the barrier settings measured above."""
    objective = problem.objective
    opts = ipopt_options(problem.solver, warm=warm)
    if objective is Objective.MIN_TIME:
        # The duration is a tenth of a second, beside a log barrier over hundreds of rows: at
        # Ipopt's first barrier parameter (0.1) the barrier outweighs it, and the first steps
        # walk far from a good guess (measured: 0.08 s guess, 0.47 s at iteration 6, then a
        # worse local optimum). Scaled to 10 at the estimate, the guess is kept, and the
        # adaptive barrier update reaches the optimum in 17-24 iterations instead of 25-43.
        # Without an estimate (the 1 s cosine law), scaled at the guess's duration: unscaled,
        # one task ended at 0.38 s against 0.1076 s from the geodesic timing.
        scale = MIN_TIME_SCALE / (start.time_estimate or sum(start.phase_durations))
        opts["ipopt.obj_scaling_factor"] = scale
        if not warm:
            opts["ipopt.mu_strategy"] = "adaptive"
    else:
        # Likewise the integrals, about 1e-3 (J, N^2 m^2 s): scaled to 100 at the guess.
        # Measured on three fixed-duration tasks at 50 and 100 nodes: minimum energy
        # converges in 21-51 iterations (were 36-83, and one failure after 517), to optima up
        # to 14 % lower.
        scale_at_guess(opti, opts)
    if objective is Objective.MIN_ENERGY:
        opts.update(ENERGY_OPTIONS)
        if not warm:
            opts.update(ENERGY_COLD_START)
    return opts


def solve_free(
    problem: Problem,
    start: FreeStart,
    *,
    extra: dict[int, list[float]] | None = None,
    warm: bool = False,
):
    """Optimal free-path motion through `problem.waypoints` (start, vias..., goal) from
    `start`, with the check points `extra` added inside intervals; `warm` starts Ipopt's
    barrier where a last solve ended. Returns (PiecewiseQuadratic, NlpOutcome)."""
    build_start = time.perf_counter()
    node_fun = problem.node_function()
    nlp = _free_variables(problem, start)
    _free_motion_rows(nlp, problem)
    tau, w = _free_limit_rows(nlp, problem, node_fun, extra)
    _free_objective(nlp, problem, start, node_fun, tau, w)
    nlp.opti.solver("ipopt", _free_options(nlp.opti, problem, start, warm))
    value, outcome = solve_opti(nlp.opti, build_start)
    t_sol = np.concatenate([[0.0], np.cumsum(np.asarray(value(nlp.h), float).ravel())])
    plan = PiecewiseQuadratic(
        t_sol,
        np.asarray(value(nlp.alpha), float).T,
        np.asarray(value(nlp.v), float).T,
        np.asarray(value(nlp.u), float).T,
    )
    return plan, outcome
