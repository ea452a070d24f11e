"""Pieces shared by the transcriptions: Ipopt options, solve outcome, check points and the
model evaluated at them."""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

# A fixed-duration objective (an integral of about 1e-3 J or N^2 m^2 s) is scaled to this at
# the guess: unscaled, Ipopt's first barrier terms outweigh it and the solve wanders.
FIXED_DURATION_SCALE = 100.0
# said before the model's derivatives are built for solver.compile: optimized (8 s on the
# paper's robot, once per robot)
OPTIMIZED_BUILD = "compiling the model's derivatives at -O1 (solver.compile: optimized), about 8 s"


@dataclass(frozen=True)
class NlpOutcome:
    """What one NLP solve reported: success flag, Ipopt's return status, iterations, times."""

    success: bool
    status: str
    iterations: int
    solve_time_s: float
    build_time_s: float
    objective: float

    def after(self, earlier: NlpOutcome, *, iterations: bool = True) -> NlpOutcome:
        """This solve, continued from `earlier` on the same problem: its solve time (and
        unless `iterations` is false, its iterations) added in."""
        return replace(
            self,
            solve_time_s=self.solve_time_s + earlier.solve_time_s,
            iterations=self.iterations + (earlier.iterations if iterations else 0),
        )


def ipopt_options(solver, warm: bool = False) -> dict:
    opts = {
        "print_time": False,
        # keep the MX graph: it calls the model's mapped Functions (compiled to C with their
        # derivatives where solver.compile allows) instead of expanding them into SX
        "expand": False,
        "ipopt.print_level": 5 if solver.verbose else 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": solver.max_iter,
        "ipopt.tol": solver.tol,
        "ipopt.constr_viol_tol": 1e-9,
    }
    if warm:
        opts.update(
            {
                "ipopt.warm_start_init_point": "yes",
                "ipopt.mu_init": 1e-6,
                "ipopt.warm_start_bound_push": 1e-9,
                "ipopt.warm_start_mult_bound_push": 1e-9,
            }
        )
    return opts


def scale_at_guess(opti: ca.Opti, opts: dict, scale: float = FIXED_DURATION_SCALE) -> None:
    """Set Ipopt's objective scaling so that the objective is `scale` at the initial guess
    (left alone where it is 0 there)."""
    guess_value = abs(float(opti.debug.value(opti.f, opti.initial())))
    if guess_value > 0:
        opts["ipopt.obj_scaling_factor"] = scale / guess_value


def solve_opti(opti: ca.Opti, build_start: float):
    """Solve; return (value function for variables/expressions, outcome). Never raises on a
    solver failure: the last iterate and Ipopt's status are returned instead."""
    build_time = time.perf_counter() - build_start
    start = time.perf_counter()
    try:
        sol = opti.solve()
        value = sol.value
    except RuntimeError:
        value = opti.debug.value
    elapsed = time.perf_counter() - start
    stats = opti.stats()
    status = str(stats.get("return_status", "unknown"))
    try:
        objective = float(value(opti.f))
    except RuntimeError:
        objective = float("nan")
    outcome = NlpOutcome(
        bool(stats.get("success", False)),
        status,
        int(stats.get("iter_count", -1)),
        elapsed,
        build_time,
        objective,
    )
    return value, outcome


def check_points(n_intervals: int, extra: dict[int, list[float]] | None):
    """(k, theta) of the constrained points: both ends of every interval plus `extra`."""
    k = list(np.repeat(np.arange(n_intervals), 2))
    theta = [0.0, 1.0] * n_intervals
    for kk, thetas in sorted((extra or {}).items()):
        for th in thetas:
            k.append(int(kk))
            theta.append(float(th))
    return np.array(k, int), np.array(theta, float)


def model_at_check_points(node_fun: ca.Function, alpha, v, u, tau_h, pk, pth):
    """The model at the check points (k, theta) of a transcription with states alpha, v at
    the N+1 nodes and ddalpha = u constant on each interval; tau_h (3 x points) the time from
    each point's node. Evaluated once per state, at the nodes and at the points inside
    intervals: tau = M ddalpha + h, so the torques at both ends of an interval, and on the two
    sides of a node (each with its interval's ddalpha), share the state's M and h.

    Returns (tau (3 x points), the node Function's outputs (columns: the N+1 nodes, then the
    points inside intervals), at_state (each point's column), inner (the indices of the
    points inside intervals))."""
    (s_alpha, s_vel), at_state, inner = check_states(alpha, v, u, tau_h, pk, pth)
    state = node_fun.map(s_alpha.shape[1]).call({"alpha": s_alpha, "dalpha": s_vel})
    return torques_at(state, u, pk, at_state), state, at_state, inner


def check_states(alpha, v, u, tau_h, pk, pth):
    """((alpha, dalpha) of the states the model is evaluated at: the N+1 nodes, then the
    points inside intervals), at_state, inner: see model_at_check_points."""
    n = u.shape[1]
    inner = np.flatnonzero((pth > 0) & (pth < 1))
    at_state = np.where(np.isin(pth, (0.0, 1.0)), pk + pth.astype(int), 0)
    at_state[inner] = n + 1 + np.arange(inner.size)
    s_alpha, s_vel = alpha, v
    if inner.size:
        k, th = list(pk[inner]), tau_h[:, list(inner)]
        s_alpha = ca.horzcat(alpha, alpha[:, k] + v[:, k] * th + 0.5 * u[:, k] * th**2)
        s_vel = ca.horzcat(v, v[:, k] + u[:, k] * th)
    return (s_alpha, s_vel), at_state, inner


def torques_at(state, u, pk, at_state):
    """tau = M ddalpha + h (3 x points) from the node outputs at the states (`state`, columns
    as check_states orders them)."""
    m9, h = state["M9"][:, list(at_state)], state["h"][:, list(at_state)]
    u_pts = u[:, list(pk)]
    return ca.vertcat(
        *[sum(m9[i + 3 * j, :] * u_pts[j, :] for j in range(3)) + h[i, :] for i in range(3)]
    )


def energy_regularisation(limits, duration: float) -> float:
    """Weight eps of eps * integral(sum m10^2 dt) added to the positive work [1 / (N m s)]:
    small (1e-3 of the work of a motor at its torque limit, or at 1 N m) and only there to
    make the minimiser unique where positive work alone is flat."""
    tau_ref = float(np.max(limits.torque)) if limits.torque is not None else 1.0
    return 1e-3 / (tau_ref * duration)
