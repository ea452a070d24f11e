"""The offline optimum of objective min_tracking (`optimize` with a moving target): the
tracking transcription solved by Ipopt in the refinement loop, and its result with the
pointing error on the dense grid."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ..config import CompileMode, Config
from ..model import Model, angle_between, euler_from_matrix
from .limits import backed_off
from .nlp import OPTIMIZED_BUILD
from .recheck import evaluate_plan, violated_points
from .refine import refine
from .result import OptimizationResult, SolveStatus
from .targets import TargetPath, holding_problem, resolve_targets
from .tracking import model_functions, pointing_guess, tracking_metrics
from .tracking_nlp import Method, TrackingNlp

log = logging.getLogger(__name__)


def optimize_tracking(
    model: Model, config: Config, progress: Callable[[str], None] | None = None
) -> OptimizationResult:
    """The offline optimum of objective min_tracking over task.duration (see the module
    docstring); the dense re-check and refinement as for the other objectives."""
    say = progress or log.info
    task, limits, solver = config.task, config.limits, config.solver
    start_wp = resolve_targets(task)[0]
    reason = holding_problem(model, task, limits, [start_wp])
    if reason:
        return OptimizationResult.of_task(config, SolveStatus.INFEASIBLE, reason)
    start_alpha = euler_from_matrix(start_wp.orientation)
    path = TargetPath(task.target)
    n, h = solver.nodes, task.duration / solver.nodes
    t = h * np.arange(n + 1)
    backoff = solver.backoff_for(exact=False)
    nlp_limits, nlp_task = backed_off(limits, task, backoff)
    refine_level = 1 - backoff / 2 if backoff > 0 else 1.001
    x0 = np.concatenate([start_alpha, np.zeros(3)])
    targets, mids = path.at(t), path.at(t[:-1] + h / 2)
    say(f"min_tracking: {n} nodes over {task.duration:g} s, target {task.target.law.value}")
    method = Method(
        compiled=solver.compile.value != "false",
        optimized=solver.compile is CompileMode.OPTIMIZED,
        max_iter=solver.max_iter,
        tol=solver.tol,
        verbose=solver.verbose,
    )
    if method.optimized:  # built here, where the 8 s build can be said before it starts
        model_functions(
            model,
            task.camera_axis,
            condensed=False,
            compiled=True,
            optimized=True,
            before=lambda: say(OPTIMIZED_BUILD),
        )

    def solve(extra, warm):
        nlp = TrackingNlp(model, nlp_task, nlp_limits, n, h, method=method, extra=extra)
        if warm is None:
            warm = nlp.pack(*_pointing_start(path, task.camera_axis, start_alpha, t))
        sol = nlp.solve(x0, targets, mids, warm)
        outcome = replace(sol.outcome, build_time_s=nlp.build_time_s)
        return sol.plan, outcome, sol.w

    def more(plan, check):
        points = violated_points(check.usage, check.k, check.theta, refine_level)
        count = sum(len(v) for v in points.values())
        return (
            (points, f"{count} points between nodes broke a limit; adding them") if points else None
        )

    refined = refine(
        solve,
        lambda plan: evaluate_plan(model, task, limits, plan, solver.check_factor),
        more,
        refinements=solver.refinements,
        say=say,
        grid=f"{solver.check_factor}x grid",
    )
    if refined.check is None:
        outcome = refined.outcome
        message = (
            f"the solver found no tracking motion within the limits (Ipopt: {outcome.status}, "
            f"{outcome.iterations} iterations)"
        )
        return OptimizationResult.of_task(
            config, SolveStatus.FAILED, message, **refined.tally.fields()
        )
    return _tracking_finish(model, config, path, refined)


def _pointing_start(path, camera_axis, start_alpha, t):
    """The first solve's guess: the camera along the target from rest at the start pose."""
    h = t[1] - t[0]
    alpha = pointing_guess(path, camera_axis, start_alpha, t)
    alpha[0] = start_alpha
    v = np.gradient(alpha, h, axis=0)
    v[0] = 0.0
    return alpha, v, np.diff(v, axis=0) / h


def _tracking_finish(model, config, path, refined) -> OptimizationResult:
    """The result of a loop whose last solve succeeded: the pointing error on the dense grid,
    its metrics, and the verdict of the dense re-check."""
    check, plan, task = refined.check, refined.plan, config.task
    traj = check.trajectory
    camera = model.camera_path(traj.alpha, task.camera_axis)
    target = path.at(traj.t)
    error = angle_between(camera, target)
    metrics = tracking_metrics(
        traj.t, error, config.tracking.tolerance, check.usage, config.tracking.max_pointing_error
    )
    if check.worst > 1.01:
        bad = check.worst_series()
        status, message = (
            SolveStatus.FAILED,
            (
                f"after {refined.tally.refinements} refinements the dense re-check still finds "
                f"{bad.label} at {100 * bad.max_usage:.2f} % of its limit"
            ),
        )
    elif metrics["acquired"]:
        status, message = (
            SolveStatus.SOLVED,
            (
                f"min_tracking: on target (within {metrics['tolerance_deg']:g} deg) from "
                f"t = {metrics['acquisition_time_s']:.4g} s; then at most "
                f"{metrics['max_pointing_error_deg']:.3g} deg"
            ),
        )
    else:
        binding = ", ".join(metrics["binding_limits"]) or "no limit at 99 %"
        status, message = (
            SolveStatus.SOLVED,
            (
                f"min_tracking: the wrist cannot keep up with the target: the error ends at "
                f"{np.degrees(error[-1]):.4g} deg above the {metrics['tolerance_deg']:g} deg "
                f"tolerance (binding: {binding})"
            ),
        )
    return OptimizationResult.of_task(
        config,
        status,
        message,
        plan=plan,
        trajectory=traj,
        usage=check.usage,
        camera=camera,
        duration=plan.duration,
        objective_value=refined.outcome.objective,
        tracking=metrics,
        target=target,
        pointing_error=error,
        **refined.tally.fields(),
    )
