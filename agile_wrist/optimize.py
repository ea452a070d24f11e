"""Optimal reorientation: targets -> guess -> NLP -> dense re-check and refinement -> result.

resolve targets (pointing -> orientations) -> physical pre-checks (holding torque,
singularity margin, tilt) -> geodesic timing (the answer for path: geodesic, the initial
guess for path: free) -> free-path NLP -> re-check on a grid `check_factor` times finer,
add the violated points as constraints, re-solve warm -> OptimizationResult.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from enum import Enum

import numpy as np

from .config import LEG_NAMES, Config
from .feasibility import LimitSeries, limit_series
from .geodesic import path_coefficients, solve_geodesic
from .ocp import solve_free
from .plans import GeodesicPath, PathPlan, dense_fractions
from .results import Trajectory
from .rotations import euler_from_matrix, euler_to_matrix, pointing_matrix
from .task import Objective, PathKind

log = logging.getLogger(__name__)
ACCEPT = 0.01  # a result breaking a limit by more than 1 % on the dense grid is a failure
REFINE = 1e-3  # without back-off: points above 1 + REFINE of a limit become constraints


class SolveStatus(Enum):
    SOLVED = "solved"
    INFEASIBLE = "infeasible"  # the task cannot be done: the message says which limit
    FAILED = "failed"  # the solver gave up: the message says how


@dataclass
class OptimizationResult:
    status: SolveStatus
    message: str
    objective: Objective
    path: PathKind
    objective_value: float | None = None
    duration: float | None = None
    trajectory: Trajectory | None = None
    plan: object | None = None
    solve_time_s: float = 0.0
    build_time_s: float = 0.0
    iterations: int = 0
    refinements: int = 0
    nodes: int = 0
    ipopt_status: str = ""
    usage: list[LimitSeries] = field(default_factory=list)
    camera: np.ndarray | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.status is SolveStatus.SOLVED

    def binding(self, level: float = 0.99) -> list[dict]:
        """Limits reached (usage >= level) along the result, with the share of time there."""
        out = []
        if self.trajectory is None:
            return out
        t = self.trajectory.t
        for series in self.usage:
            if series.max_usage >= level:
                at = (series.usage >= level).astype(float)
                share = float(np.trapezoid(at, t) / (t[-1] - t[0])) if t[-1] > t[0] else 1.0
                out.append(
                    {
                        "limit": series.key,
                        "label": series.label,
                        "max_usage": series.max_usage,
                        "time_share_at_limit": share,
                    }
                )
        return out

    def to_json(self) -> dict:
        def num(x):
            return None if x is None or not math.isfinite(x) else float(x)

        return {
            "status": self.status.value,
            "message": self.message,
            "objective": num(self.objective_value),
            "objective_kind": self.objective.value,
            "objective_units": {
                "min_time": "s",
                "min_torque": "N^2 m^2 s",
                "min_energy": "J (positive mechanical work + regularisation)",
            }[self.objective.value],
            "path": self.path.value,
            "duration": num(self.duration),
            "solve_time_s": self.solve_time_s,
            "build_time_s": self.build_time_s,
            "iterations": self.iterations,
            "refinements": self.refinements,
            "nodes": self.nodes,
            "solver_status": self.ipopt_status,
            "binding_constraints": self.binding(),
            "limits": {
                s.key: {
                    "label": s.label,
                    "limit": s.limit,
                    "max_usage": s.max_usage,
                    "max_value": float(np.max(s.value))
                    if s.key != "conditioning"
                    else float(np.min(s.value)),
                }
                for s in self.usage
            },
            "notes": self.notes,
        }


# -- targets ------------------------------------------------------------------------------
def resolve_orientations(task) -> list[np.ndarray]:
    """A full orientation (passive a) for every target: pointing targets with a free roll take
    the shortest rotation from the previous orientation (the start: from the home pose)."""
    out, previous = [], np.eye(3)
    for target in [task.start, *task.via, task.goal]:
        if target.is_full:
            a = euler_to_matrix(target.alpha)
        else:
            a = pointing_matrix(task.camera_axis, target.direction, 0.0, reference=previous.T)
        out.append(a)
        previous = a
    return out


def _static_check(model, task, limits, targets, orientations) -> str | None:
    """Why a target pose cannot even be held at rest, or None."""
    f = model.inverse_dynamics_function()
    state = model.state_function(task.camera_axis)
    kin = model.kinematics_function()
    names = ["start"] + [f"via {i + 1}" for i in range(len(task.via))] + ["goal"]
    for name, target, a in zip(names, targets, orientations, strict=True):
        if target.is_full:
            candidates = [euler_from_matrix(a)]
        else:  # free roll: the best roll decides
            candidates = [
                euler_from_matrix(
                    pointing_matrix(task.camera_axis, target.direction, r, reference=a.T)
                )
                for r in np.linspace(-math.pi, math.pi, 73)[:-1]
            ]
        best, best_score = None, math.inf
        for alpha in candidates:
            out = kin(alpha, np.zeros(3), np.zeros(3))
            reach = np.asarray(out[5]).ravel()
            tau = np.abs(np.asarray(f(alpha, np.zeros(3), np.zeros(3))).ravel())
            margin_out = state(alpha, np.zeros(3))
            margin = min(float(margin_out[1]), float(np.min(np.asarray(margin_out[4]))))
            lim = limits.torque if limits.torque is not None else np.full(3, np.inf)
            if limits.stall_torque is not None:
                lim = np.minimum(lim, limits.stall_torque)
            score = max(float(np.max(tau / lim)), 0.0)
            if reach.min() < 0 or not margin >= limits.min_conditioning:
                score = math.inf
            if score < best_score:
                best, best_score = (alpha, tau, lim), score
        if best is None:
            alpha = candidates[0]
            out = kin(alpha, np.zeros(3), np.zeros(3))
            if np.asarray(out[5]).min() < 0:
                return f"the {name} pose cannot be reached by every leg"
            margin_out = state(alpha, np.zeros(3))
            margin = min(float(margin_out[1]), float(np.min(np.asarray(margin_out[4]))))
            return (
                f"the {name} pose is inside the singularity margin: min(1 / (|K|_F |K^-1|_F), "
                f"serial measure) = "
                f"{margin:.3g} < limits.min_conditioning {limits.min_conditioning:g}"
            )
        alpha, tau, lim = best
        if best_score > 1:
            i = int(np.argmax(tau / lim))
            return (
                f"motor {LEG_NAMES[i]} torque limit {lim[i]:.4g} N m is below the "
                f"{tau[i]:.4g} N m needed to hold the {name} pose against gravity"
            )
        if task.tilt_cone is not None:
            cam = np.asarray(state(alpha, np.zeros(3))[3]).ravel()
            angle = math.acos(float(np.clip(cam @ task.cone_axis, -1, 1)))
            if angle > task.tilt_cone + 1e-9:
                return (
                    f"the {name} pose tilts the camera {math.degrees(angle):.4g} deg, "
                    f"outside the {math.degrees(task.tilt_cone):.4g} deg tilt cone"
                )
    return None


def _geodesic_path_problem(model, task, limits, path: GeodesicPath) -> str | None:
    """Why the fixed geodesic path itself breaks a pose limit, or None."""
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
    if task.tilt_cone is not None:
        cosang = coef["camera"] @ task.cone_axis
        bad = np.flatnonzero(cosang < math.cos(task.tilt_cone) - 1e-12)
        if bad.size:
            return f"the geodesic path leaves the tilt cone at s = {s[bad[0]]:.3g}"
    return None


# -- dense re-check ---------------------------------------------------------------------------
def evaluate_plan(model, task, limits, plan, factor: int):
    """The plan on the dense grid: (Trajectory, usage series, k, theta, camera)."""
    k, theta = dense_fractions(plan.n_intervals, factor)
    t, alpha, dalpha, ddalpha = plan.at(k, theta)
    traj = model.evaluate(t, alpha, dalpha, ddalpha, min_conditioning=0.0)
    camera = None
    if task.tilt_cone is not None:
        f = model.state_function(task.camera_axis).map(t.size)
        camera = np.asarray(f(alpha.T, dalpha.T)[3], float).T
    usage = limit_series(
        traj, limits, camera_base=camera, tilt_cone=task.tilt_cone, cone_axis=task.cone_axis
    )
    return traj, usage, k, theta, camera


def hidden_margin_points(
    model, plan, traj, k, theta, margin_limit: float, factor: int, zoom: int = 16
) -> dict[int, list[float]]:
    """Points between dense rows where the singularity margin dips below its limit.

    A fold region can be narrower than the re-check grid when the platform crosses it fast;
    around every local minimum of the sampled margin below twice the limit, the stretch to
    the neighbouring rows is sampled `zoom` times finer and the points below the limit are
    returned as (interval, fractions) for the refinement."""
    margin = traj.singularity_margin
    if margin_limit <= 0 or margin.size < 3:
        return {}
    inner = np.arange(1, margin.size - 1)
    minima = inner[
        (margin[inner] <= margin[inner - 1])
        & (margin[inner] <= margin[inner + 1])
        & (margin[inner] < 2 * margin_limit)
    ]
    if minima.size == 0:
        return {}
    ks, ths = [], []
    step = 1.0 / factor
    for i in minima:
        for kk, lo, hi in ((k[i], theta[i] - step, theta[i] + step),):
            for th in np.linspace(lo, hi, 2 * zoom + 1):
                if th < 0:
                    kk2, th2 = kk - 1, th + 1
                elif th > 1:
                    kk2, th2 = kk + 1, th - 1
                else:
                    kk2, th2 = kk, th
                if 0 <= kk2 < plan.n_intervals:
                    ks.append(int(kk2))
                    ths.append(float(th2))
    ks, ths = np.array(ks), np.array(ths)
    t, alpha, dalpha, ddalpha = plan.at(ks, ths)
    fine = model.evaluate(t, alpha, dalpha, ddalpha, min_conditioning=0.0)
    out: dict[int, list[float]] = {}
    for kk, th, m in zip(ks, ths, fine.singularity_margin, strict=True):
        if m < margin_limit:
            out.setdefault(int(kk), []).append(th)
    return out


def _violated_points(usage, k, theta, level):
    bad = np.zeros(k.size, bool)
    for series in usage:
        bad |= series.usage > level
    extra: dict[int, list[float]] = {}
    for kk, th in zip(k[bad], theta[bad], strict=True):
        extra.setdefault(int(kk), []).append(float(th))
    return extra


def _merge(extra, more):
    out = {k: list(v) for k, v in extra.items()}
    for k, v in more.items():
        out.setdefault(k, [])
        out[k] = sorted(set(out[k]) | set(v))
    return out


# -- the driver -------------------------------------------------------------------------------
def optimize(
    model, config: Config, progress: Callable[[str], None] | None = None
) -> OptimizationResult:
    """Solve the config's task; never raises for an infeasible or failed solve."""
    say = progress or log.info
    task, limits, solver = config.task, config.limits, config.solver
    # The NLP sees limits tightened by solver.backoff, so that the motion between nodes keeps
    # the true limits, which the dense re-check (and `agile-wrist report`) hold it to.
    nlp_limits, nlp_task = backed_off(limits, task, solver.backoff)
    refine_level = 1 - solver.backoff / 2 if solver.backoff > 0 else 1 + REFINE
    targets = [task.start, *task.via, task.goal]
    result = OptimizationResult(
        SolveStatus.FAILED, "", task.objective, task.path, nodes=solver.nodes
    )
    orientations = resolve_orientations(task)
    reason = _static_check(model, task, limits, targets, orientations)
    if reason:
        result.status, result.message = SolveStatus.INFEASIBLE, reason
        return result
    path = GeodesicPath(orientations)
    if path.angles.min() < 1e-9 and task.path is PathKind.GEODESIC:
        result.status, result.message = (
            SolveStatus.INFEASIBLE,
            "start and goal are the same orientation: nothing to move along a geodesic",
        )
        return result
    path_problem = _geodesic_path_problem(model, task, limits, path)

    if task.path is PathKind.GEODESIC:
        if path_problem:
            result.status, result.message = SolveStatus.INFEASIBLE, path_problem
            return result
        say(
            f"geodesic {task.objective.value}: {solver.nodes} nodes, rotation "
            f"{np.degrees(path.angles.sum()):.4g} deg"
        )

        def solve(extra, warm):
            return solve_geodesic(
                model,
                nlp_task,
                nlp_limits,
                solver,
                path,
                objective=task.objective,
                duration=task.duration,
                extra=extra,
                warm=warm,
            )
    else:
        guess, phase_durations = _free_guess(
            model, nlp_task, nlp_limits, solver, path, path_problem, say, result
        )
        say(
            f"free-path {task.objective.value}: {solver.nodes} nodes, {len(targets) - 1} "
            f"phase(s), guess duration {sum(phase_durations):.4g} s"
        )
        state = {"guess": guess, "durations": phase_durations}

        functions = _nlp_functions(model, task, solver, result, say)

        def solve(extra, warm):
            plan, outcome = solve_free(
                model,
                nlp_task,
                nlp_limits,
                solver,
                targets,
                objective=task.objective,
                duration=task.duration,
                guess=state["guess"],
                phase_durations=state["durations"],
                extra=extra,
                warm=warm is not None,
                functions=functions,
            )
            return plan, outcome

    extra: dict[int, list[float]] = {}
    plan, warm = None, None
    for round_ in range(solver.refinements + 1):
        plan, outcome = solve(extra, warm)
        result.solve_time_s += outcome.solve_time_s
        result.build_time_s += outcome.build_time_s
        result.iterations += outcome.iterations
        result.ipopt_status = outcome.status
        if not outcome.success:
            return _diagnose_failure(model, config, result, outcome, say)
        traj, usage, k, theta, camera = evaluate_plan(
            model, task, limits, plan, solver.check_factor
        )
        worst = max((s.max_usage for s in usage), default=0.0)
        say(
            f"  solve {round_}: {outcome.status}, {outcome.iterations} iterations, "
            f"{outcome.solve_time_s:.3g} s; objective {outcome.objective:.6g}; worst limit "
            f"usage on the {solver.check_factor}x grid {worst:.6f}"
        )
        more = _merge(
            _violated_points(usage, k, theta, refine_level),
            hidden_margin_points(
                model, plan, traj, k, theta, limits.min_conditioning, solver.check_factor
            ),
        )
        if not more or round_ == solver.refinements:
            break
        extra = _merge(extra, more)
        result.refinements += 1
        warm = plan
        if task.path is PathKind.FREE:
            state["guess"] = plan
            state["durations"] = _phase_durations(plan, len(targets) - 1, solver.nodes)
        say(
            f"  refinement {result.refinements}: {sum(len(v) for v in more.values())} "
            f"points between nodes broke a limit; adding them"
        )

    result.plan, result.trajectory, result.usage, result.camera = plan, traj, usage, camera
    result.duration = plan.duration
    result.objective_value = outcome.objective
    worst = max((s.max_usage for s in usage), default=0.0)
    if worst > 1:
        bad = max(usage, key=lambda s: s.max_usage)
        result.notes.append(
            f"{bad.label} reaches {100 * bad.max_usage:.3f} % of its limit "
            "between nodes on the dense grid"
        )
    if worst > 1 + ACCEPT:
        result.status = SolveStatus.FAILED
        bad = max(usage, key=lambda s: s.max_usage)
        result.message = (
            f"after {result.refinements} refinements the dense re-check still "
            f"finds {bad.label} at {100 * bad.max_usage:.2f} % of its limit"
        )
        return result
    result.status = SolveStatus.SOLVED
    result.message = (
        f"{task.objective.value} over a {task.path.value} path: duration "
        f"{plan.duration:.6g} s, objective {outcome.objective:.6g}"
    )
    return result


def _nlp_functions(model, task, solver, result, say):
    """The model Functions the free-path NLP calls: compiled with their derivatives unless
    solver.compile is false (or, for auto, no C compiler works)."""
    import time

    from .compiled import CompilerUnavailable

    if solver.compile == "false":
        return model.nlp_functions(task.camera_axis)
    start = time.perf_counter()
    try:
        functions = model.nlp_functions(task.camera_axis, compiled=True)
    except CompilerUnavailable as exc:
        if solver.compile == "true":
            raise
        result.notes.append(f"NLP derivatives evaluated by the CasADi VM: {exc}")
        return model.nlp_functions(task.camera_axis)
    elapsed = time.perf_counter() - start
    result.build_time_s += elapsed
    if elapsed > 0.5:
        say(f"compiled the model and its derivatives to C in {elapsed:.3g} s (cached)")
    return functions


def backed_off(limits, task, backoff: float):
    """Limits and task with every bound tightened by the fraction `backoff`."""
    if backoff == 0:
        return limits, task
    keep = 1 - backoff

    def scale(x):
        return None if x is None else x * keep

    nlp_limits = replace(
        limits,
        torque=scale(limits.torque),
        speed=scale(limits.speed),
        stall_torque=scale(limits.stall_torque),
        no_load_speed=scale(limits.no_load_speed),
        min_conditioning=limits.min_conditioning * (1 + backoff),
    )
    nlp_task = replace(task, tilt_cone=scale(task.tilt_cone))
    return nlp_limits, nlp_task


def _phase_durations(plan, n_phases, nodes):
    from .ocp import phase_layout

    phases = phase_layout(nodes, n_phases)
    edges = np.concatenate([[0], np.cumsum(phases)])
    return [float(plan.t[edges[i + 1]] - plan.t[edges[i]]) for i in range(n_phases)]


def _free_guess(model, task, limits, solver, path, path_problem, say, result):
    """Initial guess for the free path: the geodesic minimum-time motion where it exists,
    else the geodesic (or a straight Euler-angle line) on a cosine time law."""
    n_phases = path.n_segments
    duration = task.duration
    if task.objective is Objective.MIN_TIME and path_problem is None:
        plan, outcome = solve_geodesic(
            model,
            task,
            limits,
            replace(solver, nodes=max(solver.nodes, 20)),
            path,
            objective=Objective.MIN_TIME,
        )
        result.solve_time_s += outcome.solve_time_s
        result.build_time_s += outcome.build_time_s
        if outcome.success:
            say(
                f"guess: geodesic minimum time {plan.duration:.6g} s "
                f"({outcome.solve_time_s:.3g} s to solve)"
            )
            edges = np.flatnonzero(plan.b == 0)
            durations = [float(plan.t[edges[i + 1]] - plan.t[edges[i]]) for i in range(n_phases)]
            result.notes.append(f"geodesic minimum time {plan.duration:.9g} s")
            return plan, durations
        say(
            f"guess: the geodesic minimum-time solve failed ({outcome.status}); "
            "starting from a cosine time law"
        )
    if duration is None:
        duration = 1.0
    if path_problem:
        result.notes.append(f"initial guess off the geodesic: {path_problem}")
    durations = [duration / n_phases] * n_phases
    return _cosine_timing(path, durations), durations


def _cosine_timing(path: GeodesicPath, durations) -> PathPlan:
    """The geodesic on the rest-to-rest law s = (1 - cos(pi t / T)) / 2 per segment."""
    per = 64
    s, b, t = [], [], []
    t0 = 0.0
    for j, d in enumerate(durations):
        tt = np.linspace(0, d, per + 1)
        if j:
            tt = tt[1:]
        sl = (1 - np.cos(np.pi * tt / d)) / 2
        sd = np.pi / (2 * d) * np.sin(np.pi * tt / d)
        s.append(j + sl)
        b.append(sd**2)
        t.append(t0 + tt)
        t0 += d
    s, b, t = (np.concatenate(x) for x in (s, b, t))
    u = np.diff(b) / (2 * np.diff(s))
    return PathPlan(path, s, b, u, t)


def _diagnose_failure(model, config, result, outcome, say):
    """A failed solve in physical terms: for a fixed duration, the shortest that works."""
    task = config.task
    result.ipopt_status = outcome.status
    infeasible = "Infeasible" in outcome.status or "infeasible" in outcome.status
    if task.objective is not Objective.MIN_TIME:
        say(
            f"  {task.objective.value} failed ({outcome.status}); looking for the shortest "
            "feasible duration"
        )
        fastest = optimize(
            model,
            replace(config, task=replace(task, objective=Objective.MIN_TIME)),
            progress=lambda m: say("    " + m),
        )
        if fastest.ok and fastest.duration > task.duration:
            result.status = SolveStatus.INFEASIBLE
            result.message = (
                f"duration {task.duration:.6g} s is too short: the shortest "
                f"{task.path.value}-path motion within the limits takes "
                f"{fastest.duration:.6g} s"
            )
            return result
        if not fastest.ok:
            result.status, result.message = fastest.status, fastest.message
            return result
    result.status = SolveStatus.INFEASIBLE if infeasible else SolveStatus.FAILED
    result.message = (
        f"the solver found no motion within the limits (Ipopt: "
        f"{outcome.status}, {outcome.iterations} iterations)"
    )
    if result.refinements:
        result.message += (
            f", after {result.refinements} refinement(s) adding points between nodes where a "
            "limit or the singularity margin broke: the task may have to cross a singular "
            "region (try a smaller limits.min_conditioning, more nodes or via targets)"
        )
    return result
