"""Optimal reorientation, the driver: targets -> pre-checks -> guess -> NLP -> dense re-check
and refinement -> OptimizationResult.

resolve the targets (targets.py) -> physical pre-checks (holding torque, singularity margin,
tilt) -> geodesic timing (the answer for path: geodesic, the initial guess for path: free)
-> free-path NLP -> re-check on a grid `check_factor` times finer, add the violated points as
constraints, re-solve warm. Never raises for an infeasible or failed solve: the result says.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ..config import CompileMode, Config, Objective, PathKind
from ..model import Model, with_compiler
from ..motion import GeodesicPath
from .free_path import plan_phase_durations, solve_free
from .geodesic import by_reachability, path_problem, solve_geodesic, solve_geodesic_min_time
from .guess import free_guess
from .limits import backed_off
from .recheck import (
    arc_midpoints,
    evaluate_plan,
    hidden_margin_points,
    merge_points,
    violated_points,
)
from .result import OptimizationResult, SolveStatus
from .targets import holding_problem, resolve_targets

log = logging.getLogger(__name__)
ACCEPT = 0.01  # a result breaking a limit by more than 1 % on the dense grid is a failure
REFINE = 1e-3  # without back-off: points above 1 + REFINE of a limit become constraints


def optimize(
    model: Model,
    config: Config,
    progress: Callable[[str], None] | None = None,
    rounds: Callable[[int, int], None] | None = None,
) -> OptimizationResult:
    """Solve the config's task under its limits; `progress` receives one line per step and
    `rounds(done, most)` is told each finished solve of the refinement loop (most: 1 +
    solver.refinements; the loop stops early once the dense re-check passes)."""
    say = progress or log.info
    task, limits, solver = config.task, config.limits, config.solver
    if task.objective is Objective.EXCITATION:
        from ..errors import ConfigError

        raise ConfigError(
            "task.objective",
            "an objective of optimal.optimize (excitation is designed by "
            "agile_wrist.usecases.optimize.run, or agile-wrist optimize)",
            task.objective.value,
        )
    if task.objective is Objective.MIN_TRACKING:
        from .tracking import optimize_tracking

        return optimize_tracking(model, config, progress)
    # The solve sees limits tightened by the back-off, so that the motion between its points
    # keeps the true limits, which the dense re-check (and `agile-wrist report`) hold it to.
    exact = (
        task.path is PathKind.GEODESIC
        and task.objective is Objective.MIN_TIME
        and by_reachability(limits)
    )
    backoff = solver.backoff_for(exact)
    nlp_limits, nlp_task = backed_off(limits, task, backoff)
    refine_level = 1 - backoff / 2 if backoff > 0 else 1 + REFINE
    result = OptimizationResult(
        SolveStatus.FAILED, "", task.objective, task.path, nodes=solver.nodes
    )
    waypoints = resolve_targets(task)
    reason = holding_problem(model, task, limits, waypoints)
    if reason:
        result.status, result.message = SolveStatus.INFEASIBLE, reason
        return result
    path = GeodesicPath([wp.orientation for wp in waypoints])
    if path.angles.min() < 1e-9 and task.path is PathKind.GEODESIC:
        result.status, result.message = (
            SolveStatus.INFEASIBLE,
            "start and goal are the same orientation: nothing to move along a geodesic",
        )
        return result
    problem = path_problem(model, task, limits, path)

    if task.path is PathKind.GEODESIC:
        if problem:
            result.status, result.message = SolveStatus.INFEASIBLE, problem
            return result
        say(
            f"geodesic {task.objective.value}: {solver.nodes} nodes, rotation "
            f"{np.degrees(path.angles.sum()):.4g} deg"
        )

        def solve(extra, warm):
            if task.objective is Objective.MIN_TIME:
                return solve_geodesic_min_time(
                    model, nlp_task, nlp_limits, solver, path, extra=extra, warm=warm
                )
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
        guess, durations, estimate = free_guess(
            model, nlp_task, nlp_limits, solver, path, problem, say, result
        )
        say(
            f"free-path {task.objective.value}: {solver.nodes} nodes, {len(waypoints) - 1} "
            f"phase(s), guess duration {sum(durations):.4g} s"
        )
        state = {"guess": guess, "durations": durations, "estimate": estimate}
        functions = nlp_functions(model, task, solver, result, say)

        def solve(extra, warm):
            return solve_free(
                model,
                nlp_task,
                nlp_limits,
                solver,
                waypoints,
                objective=task.objective,
                duration=task.duration,
                guess=state["guess"],
                phase_durations=state["durations"],
                time_estimate=state["estimate"],
                extra=extra,
                warm=warm is not None,
                functions=functions,
            )

    extra: dict[int, list[float]] = {}
    plan, warm = None, None
    for round_ in range(solver.refinements + 1):
        plan, outcome = solve(extra, warm)
        result.solve_time_s += outcome.solve_time_s
        result.build_time_s += outcome.build_time_s
        result.iterations += outcome.iterations
        result.ipopt_status = outcome.status
        if not outcome.success:
            return diagnose_failure(model, config, result, outcome, say)
        traj, usage, k, theta, camera = evaluate_plan(
            model, task, limits, plan, solver.check_factor
        )
        worst = max((s.max_usage for s in usage), default=0.0)
        if rounds is not None:
            rounds(round_ + 1, solver.refinements + 1)
        say(
            f"  solve {round_}: {outcome.status}, {outcome.iterations} iterations, "
            f"{outcome.solve_time_s:.3g} s; objective {outcome.objective:.6g}; worst limit "
            f"usage on the {solver.check_factor}x grid {worst:.6f}"
        )
        more = merge_points(
            violated_points(usage, k, theta, refine_level),
            hidden_margin_points(
                model, plan, traj, k, theta, limits.min_conditioning, solver.check_factor
            ),
        )
        if not more or round_ == solver.refinements:
            break
        broke = sum(len(v) for v in more.values())
        arcs = arc_midpoints(usage, k, refine_level, 1 - backoff)
        extra = merge_points(extra, merge_points(more, arcs))
        result.refinements += 1
        warm = plan
        if task.path is PathKind.FREE:
            state["guess"] = plan
            state["durations"] = plan_phase_durations(plan, len(waypoints) - 1, solver.nodes)
            state["estimate"] = plan.duration
        say(
            f"  refinement {result.refinements}: {broke} points between nodes broke a limit; "
            f"adding them and the midpoints of the {len(arcs)} intervals where that limit is "
            "held"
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


def nlp_functions(model, task, solver, result, say):
    """The model Function the free-path NLP calls (Model.node_function): compiled with its
    derivatives unless solver.compile is false (or, for auto, no C compiler works)."""
    start = time.perf_counter()
    functions, failed = with_compiler(
        lambda: model.node_function(task.camera_axis, compiled=True),
        lambda: model.node_function(task.camera_axis),
        solver.compile,
        "NLP derivatives",
    )
    if failed is not None:
        result.notes.append(f"NLP derivatives evaluated by the CasADi VM: {failed}")
    if failed is not None or solver.compile is CompileMode.OFF:
        return functions
    elapsed = time.perf_counter() - start
    result.build_time_s += elapsed
    if elapsed > 0.5:
        say(f"compiled the model and its derivatives to C in {elapsed:.3g} s (cached)")
    return functions


def diagnose_failure(model, config, result, outcome, say):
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
