"""Tracking a moving target: one transcription for the offline optimum (`optimize` with
objective min_tracking) and for the receding-horizon tracker (`agile-wrist track`).

Over n intervals of length h, states alpha, dalpha at the nodes, ddalpha = u_k constant on
each interval (the double integrator integrated exactly), the start state x0 and the target
directions at the nodes and the interval midpoints as parameters. Objective

    integral of  w_pointing e^2 + w_torque sum_X (m10_X / tau_ref_X)^2 + w_roll (omega . c)^2

(pointing and roll by Simpson's rule on nodes and midpoints, so that the motion between
nodes is held to the target too; torques trapezoidal on the interval ends), e the angle
between the camera axis c and the target, as the chord |c - d|^2 = 4 sin^2(e / 2) (e^2 to
second order: 2.5e-5 relative at 1 deg), tau_ref the torque limits (1 N m where none), the
roll term only with roll: min_rate. The objective is a sum of squared residuals divided by
w_torque T (T = n h), so Ipopt sees numbers of order one and a Gauss-Newton real-time
iteration (method "rti", for the tracker) solves one convex QP per iteration.
Every limit of optimal.limits applies: torques at both ends of every interval, speeds,
envelope, singularity margin and serial measure, reach and tilt cone at the nodes.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..config import CompileMode, Config, Objective, PathKind, RollMode
from ..model import (
    LimitSet,
    Model,
    angle_between,
    euler_from_matrix,
    pointing_matrix,
    with_compiler,
)
from ..motion import PiecewiseQuadratic
from .limits import backed_off
from .nlp import check_points, model_at_check_points
from .realtime import FAILED, RTI_STATUS, CondensedProblem, compile_replan, replan_function
from .recheck import evaluate_plan, merge_points, violated_points
from .result import OptimizationResult, SolveStatus
from .targets import TargetPath, holding_problem, resolve_targets

log = logging.getLogger(__name__)
V_SCALE, U_SCALE = 1.0, 100.0  # [rad/s], [rad/s^2]: variable scaling of the transcription


@dataclass
class TrackingSolution:
    plan: PiecewiseQuadratic
    w: np.ndarray
    success: bool
    status: str
    iterations: int
    solve_time_s: float
    objective: float


class _Evaluator:
    """A casadi.Function evaluated into preallocated numpy arrays (Function.buffer): no
    conversion of its outputs, which costs more than the arithmetic at these sizes. Returns
    scalars as floats, vectors as 1-D arrays and matrices as 2-D (dense outputs only)."""

    def __init__(self, f: ca.Function):
        self.f = f
        self._buffer, self._trigger = f.buffer()
        self._in = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
        self._out = []
        for i in range(f.n_out()):
            rows, cols = f.size_out(i)
            out = np.zeros((rows, cols), order="F") if cols > 1 else np.zeros(rows)
            self._out.append(out)
            self._buffer.set_res(i, memoryview(out.reshape(-1, order="F")))
        for i, arr in enumerate(self._in):
            self._buffer.set_arg(i, memoryview(arr))

    def __call__(self, *args):
        for buf, arg in zip(self._in, args, strict=True):
            buf[:] = np.ravel(arg)
        self._trigger()
        if self._buffer.ret():
            raise RuntimeError(f"{self.f.name()} failed (return code {self._buffer.ret()})")
        return [float(out[0]) if out.size == 1 else out.copy() for out in self._out]


def _model_functions(model: Model, camera_axis, condensed: bool, compiled: bool):
    """(node, pointing) Functions: plain graphs for the condensed re-plan (compiled as a
    whole, optimal.realtime); for Ipopt, the model's compiled pieces with their derivatives
    (where a C compiler is found)."""
    if condensed:
        return model.node_function(camera_axis), model.pointing_function(camera_axis)
    funs, _ = with_compiler(
        lambda: (
            model.node_function(camera_axis, compiled=True),
            model.pointing_function(camera_axis, compiled=True),
        ),
        lambda: (model.node_function(camera_axis), model.pointing_function(camera_axis)),
        CompileMode.AUTO if compiled else CompileMode.OFF,
        "the tracking transcription",
    )
    return funs


@dataclass(frozen=True)
class Transcription:
    """The tracking problem as expressions: variables w = (alpha, vel, acc) node by node,
    parameters p = (x0, target directions at the nodes, at the midpoints), the weighted
    residuals (objective |r|^2), the constraints with their bounds; the first n_dynamics rows
    are the start state and the exact integration."""

    w: ca.MX
    p: ca.MX
    residual: ca.MX
    constraints: ca.MX
    lbg: np.ndarray
    ubg: np.ndarray
    n_dynamics: int


class _Rows:
    """Constraint rows and their bounds, added block by block."""

    def __init__(self):
        self.g, self.lo, self.hi = [], [], []

    def add(self, expr, lo, hi) -> None:
        expr = ca.vec(expr)
        self.g.append(expr)
        self.lo.append(np.full(expr.shape[0], lo))
        self.hi.append(np.full(expr.shape[0], hi))


def _limit_rows(rows: _Rows, limit_set: LimitSet, tau, state, pk, pth) -> None:
    """Every limit: torques at the check points, speeds, envelope at the intervals' ends, the
    singularity margin and serial measure, reach, tilt cone (node 0 is the given start)."""
    node_of = np.where(pth == 0, pk, pk + 1)  # the node whose speed goes with a torque
    ends = np.flatnonzero((pth == 0) | (pth == 1))
    for i, motor in enumerate(limit_set.motors):
        if motor.torque is not None:
            rows.add(motor.torque.scaled(tau[i, :]), -1, 1)
        if motor.speed is not None:  # node 0 is the given start state
            rows.add(motor.speed.scaled(state["w10"][i, 1:]), -1, 1)
        if motor.envelope is not None:
            w_at = state["w10"][i, list(node_of[ends])]
            for expr in motor.envelope.scaled(tau[i, list(ends)], w_at):
                rows.add(expr, -np.inf, 1)
    if limit_set.margin is not None:
        rows.add(state["margin"][:, 1:] - limit_set.margin.bound, 0, np.inf)
        rows.add(state["serial"][:, 1:] - limit_set.margin.bound, 0, np.inf)
    if limit_set.margin is None:  # else implied: a leg stretched flat breaks the serial bound
        rows.add(state["reach"][:, 1:], 0, np.inf)
    if limit_set.tilt is not None:
        rows.add(
            ca.mtimes(ca.DM(limit_set.tilt.axis).T, state["camera"][:, 1:])
            - math.cos(limit_set.tilt.half_angle),
            0,
            np.inf,
        )


def _residuals(point, mid, tau, targets, t_mid, task, limits, n: int, h: float) -> list:
    """The objective's weighted residuals: pointing (and roll) by Simpson's rule on every
    interval, nodes and midpoints, so that the motion between nodes is held to the target
    too (node weights h/6 at the ends, 2 h/6 inside, 4 h/6 at every midpoint); torques
    trapezoidal on the interval ends; all divided by w_torque T."""
    weights = task.weights
    ref = limits.torque if limits.torque is not None else np.ones(3)
    scale = weights.torque * n * h if weights.torque > 0 else weights.pointing * n * h
    node_w = np.r_[1.0, 2.0 * np.ones(n - 1), 1.0] * h / 6
    mid_w = 4.0 * h / 6 * np.ones(n)

    def weighted(columns, weights_per_column, weight):
        root = ca.DM(np.sqrt(weight * weights_per_column / scale)).T
        return ca.vec(columns * ca.repmat(root, columns.shape[0], 1))

    residuals = [
        weighted(point["camera"] - targets, node_w, weights.pointing),
        weighted(mid["camera"] - t_mid, mid_w, weights.pointing),
        weighted(tau[:, : 2 * n] / ca.DM(ref), np.full(2 * n, h / 2), weights.torque),
    ]
    if task.roll is RollMode.MIN_RATE:

        def roll(p):
            return ca.sum1(p["omega"] * p["camera"])

        residuals += [
            weighted(roll(point), node_w, weights.roll_rate),
            weighted(roll(mid), mid_w, weights.roll_rate),
        ]
    return residuals


def transcribe(node_fun, point_fun, task, limits, n: int, h: float, extra=None) -> Transcription:
    """The tracking transcription over n intervals of h (see the module docstring)."""
    acc = ca.MX.sym("acc", 3, n)
    x0 = ca.MX.sym("x0", 6)
    targets = ca.MX.sym("targets", 3, n + 1)
    u = U_SCALE * acc
    rows = _Rows()
    alpha = ca.MX.sym("alpha", 3, n + 1)
    vel = ca.MX.sym("vel", 3, n + 1)
    v = V_SCALE * vel
    rows.add(alpha[:, 0] - x0[0:3], 0, 0)
    rows.add((v[:, 0] - x0[3:6]) / V_SCALE, 0, 0)
    rows.add(alpha[:, 1:] - alpha[:, :-1] - v[:, :-1] * h - 0.5 * u * h**2, 0, 0)
    rows.add((v[:, 1:] - v[:, :-1] - u * h) / V_SCALE, 0, 0)
    n_dynamics = 6 * (n + 1)  # the rows above: x0 and the exact integration
    w = ca.vertcat(ca.vec(alpha), ca.vec(vel), ca.vec(acc))

    pk, pth = check_points(n, extra)
    tau_h = ca.repmat(ca.DM(pth).T * h, 3, 1)
    tau, model_out, _, _ = model_at_check_points(node_fun, alpha, v, u, tau_h, pk, pth)
    node_keys = ("w10", "margin", "serial", "reach", "camera")  # limits held at the nodes
    state = {key: model_out[key][:, : n + 1] for key in node_keys}
    point = point_fun.map(n + 1).call({"alpha": alpha, "dalpha": v})
    _limit_rows(rows, LimitSet.from_config(limits, task), tau, state, pk, pth)

    a_mid = alpha[:, :-1] + v[:, :-1] * (h / 2) + u * (h**2 / 8)
    v_mid = v[:, :-1] + u * (h / 2)
    mid = point_fun.map(n).call({"alpha": a_mid, "dalpha": v_mid})
    t_mid = ca.MX.sym("targets_mid", 3, n)
    residuals = _residuals(point, mid, tau, targets, t_mid, task, limits, n, h)
    return Transcription(
        w=w,
        p=ca.vertcat(x0, ca.vec(targets), ca.vec(t_mid)),
        residual=ca.vertcat(*residuals),
        constraints=ca.vertcat(*rows.g),
        lbg=np.concatenate(rows.lo),
        ubg=np.concatenate(rows.hi),
        n_dynamics=n_dynamics,
    )


class TrackingNlp:
    """The transcription, built once: `solve(x0, targets, guess)` for any start state and
    target directions (parameters), warm-started from `guess`."""

    def __init__(
        self,
        model: Model,
        task,
        limits,
        n: int,
        h: float,
        *,
        compiled: bool = True,
        max_iter: int = 1000,
        tol: float = 1e-8,
        extra: dict[int, list[float]] | None = None,
        verbose: bool = False,
        method: str = "ipopt",
        method_options: dict | None = None,
    ):
        self.n, self.h = n, h
        self.condensed = method == "rti"
        start = time.perf_counter()
        node_fun, point_fun = _model_functions(model, task.camera_axis, self.condensed, compiled)
        tr = transcribe(node_fun, point_fun, task, limits, n, h, extra)
        self._sizes = (3 * (n + 1), 3 * (n + 1), 3 * n)
        self._x0 = np.zeros(6)
        self._n_dynamics = tr.n_dynamics
        self.lbg, self.ubg = tr.lbg, tr.ubg
        self.method = method
        self._lam_g = None
        self._lam_x = None
        if method == "rti":
            self._build_rti(
                tr.w, tr.p, tr.residual, tr.constraints, max_iter, method_options or {}, compiled
            )
        else:
            opts = {
                "print_time": False,
                "expand": False,
                "ipopt.print_level": 5 if verbose else 0,
                "ipopt.sb": "yes",
                "ipopt.max_iter": max_iter,
                "ipopt.tol": tol,
                "ipopt.constr_viol_tol": 1e-9,
                "ipopt.warm_start_init_point": "yes",
                "ipopt.warm_start_bound_push": 1e-9,
                "ipopt.warm_start_mult_bound_push": 1e-9,
                "ipopt.mu_init": 1e-4,
            }
            nlp = {"x": tr.w, "p": tr.p, "f": ca.sumsqr(tr.residual), "g": tr.constraints}
            self.solver = ca.nlpsol("tracking", "ipopt", nlp, opts)
        self.build_time_s = time.perf_counter() - start

    def _build_rti(self, w, p, residual, constraints, max_iter, options, compiled):
        """The re-plan as one graph (optimal.realtime): on the condensed problem, posed in the
        scaled accelerations u alone (3 n variables, no dynamics rows: the double integrator
        is linear, so w = S u + B x0 exactly), at most `max_iter` Gauss-Newton iterations per
        call (up to CATCH_UP more when asked). As C (DAQP linked in) where `compiled`."""
        self._s_matrix = self._condensing_matrix()
        self._b_matrix = self._start_matrix()
        self._lbq, self._ubq = self.lbg[self._n_dynamics :], self.ubg[self._n_dynamics :]
        self._max_iter = max_iter
        problem = CondensedProblem(
            residual,
            constraints[self._n_dynamics :],  # the dynamics hold by construction
            w,
            p,
            self._s_matrix,
            self._b_matrix,
            self._lbq,
            self._ubq,
        )
        f = replan_function(
            problem,
            iterations=max(max_iter, options.get("max_catch_up", max_iter)),
            qpsol=options.get("qpsol", "daqp"),
            regularisation=options.get("regularisation", 1e-10),
        )
        self.replan_graph = f  # what `codegen --tracker` writes as C
        self.replan, self.compile_error = with_compiler(
            lambda: compile_replan(f),
            lambda: f,
            CompileMode.AUTO if compiled else CompileMode.OFF,
            "the tracker's re-plan",
        )
        self.replan_compiled = self.replan is not f
        self._replan = _Evaluator(self.replan)

    def _condensing_matrix(self) -> np.ndarray:
        """S with w = S u_scaled + B x0: alpha_k, vel_k of the exact integration per unit
        scaled acceleration."""
        n, h = self.n, self.h
        na, nv, nu = self._sizes
        s = np.zeros((na + nv + nu, nu))
        for j in range(n):
            for i in range(3):
                col = 3 * j + i
                for k in range(j + 1, n + 1):
                    s[3 * k + i, col] = U_SCALE * ((k - j - 1) * h**2 + 0.5 * h**2)
                    s[na + 3 * k + i, col] = U_SCALE * h / V_SCALE
                s[na + nv + col, col] = 1.0
        return s

    def _start_matrix(self) -> np.ndarray:
        """B with w = S u_scaled + B x0: the states of zero accelerations from x0,
        alpha_k = alpha0 + k h dalpha0, vel_k = dalpha0 / V_SCALE."""
        n, h = self.n, self.h
        na, nv, nu = self._sizes
        b = np.zeros((na + nv + nu, 6))
        for k in range(n + 1):
            for i in range(3):
                b[3 * k + i, i] = 1.0
                b[3 * k + i, 3 + i] = k * h
                b[na + 3 * k + i, 3 + i] = 1.0 / V_SCALE
        return b

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(alpha (n+1, 3), dalpha (n+1, 3), ddalpha (n, 3)) of a solution vector (condensed:
        the states integrated from the last start state)."""
        na, nv, nu = self._sizes
        ddalpha = U_SCALE * np.asarray(w, float)[-nu:].reshape(-1, 3)
        if not self.condensed:
            return w[:na].reshape(-1, 3), V_SCALE * w[na : na + nv].reshape(-1, 3), ddalpha
        alpha, dalpha = [self._x0[:3]], [self._x0[3:]]
        for uk in ddalpha:
            alpha.append(alpha[-1] + dalpha[-1] * self.h + 0.5 * uk * self.h**2)
            dalpha.append(dalpha[-1] + uk * self.h)
        return np.array(alpha), np.array(dalpha), ddalpha

    def pack(self, alpha, dalpha, ddalpha) -> np.ndarray:
        if self.condensed:
            return np.ravel(ddalpha) / U_SCALE
        return np.concatenate(
            [np.ravel(alpha), np.ravel(dalpha) / V_SCALE, np.ravel(ddalpha) / U_SCALE]
        )

    @staticmethod
    def parameters(x0, targets, mids) -> np.ndarray:
        """The parameter vector p of a horizon: the start state (6), the target directions at
        the nodes ((n+1, 3), node by node) and at the midpoints ((n, 3))."""
        return np.concatenate(
            [
                np.asarray(x0, float),
                np.ravel(np.asarray(targets, float).T, order="F"),
                np.ravel(np.asarray(mids, float).T, order="F"),
            ]
        )

    @property
    def n_qp_constraints(self) -> int:
        """The limits of a re-plan's QP (rows of G; the dynamics are condensed away)."""
        return int(self._lbq.size)

    def solve(
        self, x0, targets, mids, guess, *, t0: float = 0.0, warm: bool = False, max_iter=None
    ):
        """From state x0 (6), the target directions at the nodes (n+1, 3) and at the interval
        midpoints (n, 3), warm-started from the solution vector `guess`."""
        start = time.perf_counter()
        self._x0 = np.asarray(x0, float).copy()  # the condensed states start here
        args = {
            "x0": guess,
            "p": self.parameters(x0, targets, mids),
            "lbg": self.lbg,
            "ubg": self.ubg,
        }
        if self.method == "rti":
            w, code, iterations, f, violation = self._replan(
                guess, args["p"], float(max_iter or self._max_iter)
            )
            iterations = int(iterations)
            status = RTI_STATUS[int(code)]
            # at the iteration limit a plan that holds every limit is a plan
            success = code != FAILED and bool(violation < 1e-6) and bool(np.all(np.isfinite(w)))
        else:
            if warm and self._lam_g is not None:
                args["lam_g0"], args["lam_x0"] = self._lam_g, self._lam_x
            sol = self.solver(**args)
            stats = self.solver.stats()
            w = np.asarray(sol["x"], float).ravel()
            self._lam_g = np.asarray(sol["lam_g"], float).ravel()
            self._lam_x = np.asarray(sol["lam_x"], float).ravel()
            success = bool(stats.get("success", False))
            status = str(stats.get("return_status", ""))
            iterations, f = int(stats.get("iter_count", -1)), float(sol["f"])
        elapsed = time.perf_counter() - start
        alpha, dalpha, ddalpha = self.unpack(w)
        t = t0 + self.h * np.arange(self.n + 1)
        return TrackingSolution(
            PiecewiseQuadratic(t, alpha, dalpha, ddalpha),
            w,
            success,
            status,
            iterations,
            elapsed,
            f,
        )


def pointing_guess(path: TargetPath, camera_axis, start_alpha, t) -> np.ndarray:
    """Euler angles that point the camera along the target at times t, each roll the shortest
    turn from the orientation before (the first from the start pose)."""
    from ..model import euler_to_matrix

    previous = euler_to_matrix(start_alpha)
    out = []
    for d in path.at(t):
        a = pointing_matrix(camera_axis, d, 0.0, reference=previous.T)
        out.append(euler_from_matrix(a))
        previous = a
    return np.unwrap(np.array(out), axis=0)


def tracking_metrics(t, error, tolerance, usage=None, bound=None) -> dict:
    """Acquisition (from then on the error stays below `tolerance`), max and RMS error after
    it (over the whole motion where it never comes), the limits binding while the error
    exceeds the tolerance, and whether `bound` is exceeded after acquisition."""
    t, error = np.asarray(t, float), np.asarray(error, float)
    above = np.flatnonzero(error >= tolerance)
    if above.size == 0:
        k = 0
    elif above[-1] == t.size - 1:
        k = None
    else:
        k = int(above[-1]) + 1
    after = slice(k if k is not None else 0, None)
    tail_t, tail_e = t[after], error[after]
    if tail_t.size > 1 and tail_t[-1] > tail_t[0]:
        rms = float(np.sqrt(np.trapezoid(tail_e**2, tail_t) / (tail_t[-1] - tail_t[0])))
    else:
        rms = float(np.sqrt(np.mean(tail_e**2)))
    binding = []
    if usage is not None and above.size:
        off = error >= tolerance
        for series in usage:
            if np.any(series.usage[off] >= 0.99):
                binding.append(series.label)
    max_after = float(np.degrees(tail_e.max()))
    out = {
        "acquired": k is not None,
        "acquisition_time_s": None if k is None else float(t[k]),
        "max_pointing_error_deg": max_after,
        "rms_pointing_error_deg": float(np.degrees(rms)),
        "tolerance_deg": float(np.degrees(tolerance)),
        "binding_limits": binding,
    }
    if bound is not None:
        out["max_pointing_error_bound_deg"] = float(np.degrees(bound))
        out["exceeded"] = bool(k is None or max_after > np.degrees(bound))
    return out


def optimize_tracking(
    model: Model, config: Config, progress: Callable[[str], None] | None = None
) -> OptimizationResult:
    """The offline optimum of objective min_tracking over task.duration (see the module
    docstring); the dense re-check and refinement as for the other objectives."""
    say = progress or log.info
    task, limits, solver = config.task, config.limits, config.solver
    result = OptimizationResult(
        SolveStatus.FAILED, "", Objective.MIN_TRACKING, PathKind.FREE, nodes=solver.nodes
    )
    start_wp = resolve_targets(task)[0]
    reason = holding_problem(model, task, limits, [start_wp])
    if reason:
        result.status, result.message = SolveStatus.INFEASIBLE, reason
        return result
    start_alpha = euler_from_matrix(start_wp.orientation)
    path = TargetPath(task.target)
    n, h = solver.nodes, task.duration / solver.nodes
    t = h * np.arange(n + 1)
    backoff = solver.backoff_for(exact=False)
    nlp_limits, nlp_task = backed_off(limits, task, backoff)
    refine_level = 1 - backoff / 2 if backoff > 0 else 1.001
    guess_alpha = pointing_guess(path, task.camera_axis, start_alpha, t)
    guess_alpha[0] = start_alpha
    guess_v = np.gradient(guess_alpha, h, axis=0)
    guess_v[0] = 0.0
    guess_u = np.diff(guess_v, axis=0) / h
    x0 = np.concatenate([start_alpha, np.zeros(3)])
    targets, mids = path.at(t), path.at(t[:-1] + h / 2)
    say(f"min_tracking: {n} nodes over {task.duration:g} s, target {task.target.law.value}")

    extra: dict[int, list[float]] = {}
    guess = None
    compiled = solver.compile.value != "false"
    for round_ in range(solver.refinements + 1):
        nlp = TrackingNlp(
            model,
            nlp_task,
            nlp_limits,
            n,
            h,
            compiled=compiled,
            max_iter=solver.max_iter,
            tol=solver.tol,
            extra=extra,
            verbose=solver.verbose,
        )
        if guess is None:
            guess = nlp.pack(guess_alpha, guess_v, guess_u)
        sol = nlp.solve(x0, targets, mids, guess)
        result.build_time_s += nlp.build_time_s
        result.solve_time_s += sol.solve_time_s
        result.iterations += sol.iterations
        result.ipopt_status = sol.status
        if not sol.success:
            result.status = SolveStatus.FAILED
            result.message = (
                f"the solver found no tracking motion within the limits (Ipopt: {sol.status}, "
                f"{sol.iterations} iterations)"
            )
            return result
        traj, usage, k, theta, camera = evaluate_plan(
            model, task, limits, sol.plan, solver.check_factor
        )
        worst = max((s.max_usage for s in usage), default=0.0)
        say(
            f"  solve {round_}: {sol.status}, {sol.iterations} iterations, "
            f"{sol.solve_time_s:.3g} s; worst limit usage on the dense grid {worst:.6f}"
        )
        more = violated_points(usage, k, theta, refine_level)
        if not more or round_ == solver.refinements:
            break
        extra = merge_points(extra, more)
        result.refinements += 1
        guess = sol.w
    camera = model.camera_path(traj.alpha, task.camera_axis)
    target = path.at(traj.t)
    error = angle_between(camera, target)
    metrics = tracking_metrics(
        traj.t, error, config.tracking.tolerance, usage, config.tracking.max_pointing_error
    )
    result.plan, result.trajectory, result.usage, result.camera = sol.plan, traj, usage, camera
    result.duration = sol.plan.duration
    result.objective_value = sol.objective
    result.tracking = metrics
    result.target = target
    result.pointing_error = error
    worst = max((s.max_usage for s in usage), default=0.0)
    if worst > 1.01:
        bad = max(usage, key=lambda s: s.max_usage)
        result.status = SolveStatus.FAILED
        result.message = (
            f"after {result.refinements} refinements the dense re-check still finds "
            f"{bad.label} at {100 * bad.max_usage:.2f} % of its limit"
        )
        return result
    result.status = SolveStatus.SOLVED
    if metrics["acquired"]:
        result.message = (
            f"min_tracking: on target (within {metrics['tolerance_deg']:g} deg) from "
            f"t = {metrics['acquisition_time_s']:.4g} s; then at most "
            f"{metrics['max_pointing_error_deg']:.3g} deg"
        )
    else:
        binding = ", ".join(metrics["binding_limits"]) or "no limit at 99 %"
        result.message = (
            f"min_tracking: the wrist cannot keep up with the target: the error ends at "
            f"{np.degrees(error[-1]):.4g} deg above the {metrics['tolerance_deg']:g} deg "
            f"tolerance (binding: {binding})"
        )
    return result
