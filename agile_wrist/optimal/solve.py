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
from .free_path import FreeStart, plan_phase_durations, solve_free
from .geodesic import by_reachability, path_problem, solve_geodesic, solve_geodesic_min_time
from .guess import free_guess
from .limits import backed_off
from .nlp import OPTIMIZED_BUILD
from .problem import Problem
from .recheck import (
    Check,
    arc_midpoints,
    evaluate_plan,
    hidden_margin_points,
    merge_points,
    violated_points,
)
from .refine import Refined, Tally, refine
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
        from .solve_tracking import optimize_tracking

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
    problem = Problem.of(model, nlp_task, nlp_limits, solver, resolve_targets(task))
    reason, off_path = _pre_check(model, task, limits, problem)
    if reason:
        return OptimizationResult.of_task(config, SolveStatus.INFEASIBLE, reason)
    if task.path is PathKind.GEODESIC:
        say(
            f"geodesic {task.objective.value}: {solver.nodes} nodes, rotation "
            f"{np.degrees(problem.path.angles.sum()):.4g} deg"
        )
        solve, tally, notes = _geodesic_solve(problem), Tally(), ()
    else:
        solve, tally, notes = _free_solve(problem, off_path, say)
    refine_level = 1 - backoff / 2 if backoff > 0 else 1 + REFINE
    refined = refine(
        solve,
        lambda plan: evaluate_plan(model, task, limits, plan, solver.check_factor),
        _more_points(model, limits, solver, refine_level, 1 - backoff),
        refinements=solver.refinements,
        say=say,
        grid=f"{solver.check_factor}x grid",
        rounds=rounds,
    )
    tally = refined.tally.add_time(tally.solve_time_s, tally.build_time_s)  # + guess, compile
    if refined.check is None:
        return diagnose_failure(model, config, tally, notes, refined.outcome, say)
    return _finish(config, refined, tally, notes)


def _pre_check(model, task, limits, problem: Problem) -> tuple[str | None, str | None]:
    """(why the task cannot be done, or None; why the geodesic itself breaks a pose limit, or
    None): the holding torque at every target, a geodesic of no length, and for path:
    geodesic the path's own reach, margin and tilt (for path: free that last one only says
    the guess leaves the geodesic)."""
    reason = holding_problem(model, task, limits, list(problem.waypoints))
    if reason is None and problem.path.angles.min() < 1e-9 and task.path is PathKind.GEODESIC:
        reason = "start and goal are the same orientation: nothing to move along a geodesic"
    off_path = None if reason else path_problem(model, task, limits, problem.path)
    if task.path is PathKind.GEODESIC and reason is None:
        reason = off_path
    return reason, off_path


def _geodesic_solve(problem: Problem):
    """The loop's solve for the geodesic: the path form, warm from the last profile."""

    def solve(extra, warm):
        if problem.objective is Objective.MIN_TIME:
            plan, outcome = solve_geodesic_min_time(problem, extra=extra, warm=warm)
        else:
            plan, outcome = solve_geodesic(problem, extra=extra, warm=warm)
        return plan, outcome, plan

    return solve


def _free_solve(problem: Problem, off_path: str | None, say):
    """The loop's solve for the free path, from the guess (guess.py) and then from the last
    solve; also the statistics and notes of finding the guess and compiling the model."""
    guess = free_guess(problem, off_path, say)
    start = guess.start
    say(
        f"free-path {problem.objective.value}: {problem.solver.nodes} nodes, "
        f"{len(problem.waypoints) - 1} phase(s), guess duration "
        f"{sum(start.phase_durations):.4g} s"
    )
    functions, compile_s, compile_note = nlp_functions(problem, say)
    problem = replace(problem, functions=functions)
    notes = guess.notes + compile_note
    tally = Tally().add_time(guess.solve_time_s, guess.build_time_s + compile_s)
    n_phases = len(problem.waypoints) - 1

    def solve(extra, last):
        begin = start
        if last is not None:
            durations = plan_phase_durations(last, n_phases, problem.solver.nodes)
            begin = FreeStart(last, durations, last.duration)
        plan, outcome = solve_free(problem, begin, extra=extra, warm=last is not None)
        return plan, outcome, plan

    return solve, tally, notes


def _more_points(model, limits, solver, level: float, backed: float):
    """The loop's refinement: the points between nodes where a limit or the singularity
    margin broke, and the midpoints of the intervals where a limit is held (an arc at the
    limit, which the points alone would chase one interval at a time)."""

    def more(plan, check: Check):
        broke = merge_points(
            violated_points(check.usage, check.k, check.theta, level),
            hidden_margin_points(
                model,
                plan,
                check.trajectory,
                check.k,
                check.theta,
                limits.min_conditioning,
                solver.check_factor,
            ),
        )
        if not broke:
            return None
        arcs = arc_midpoints(check.usage, check.k, level, backed)
        count = sum(len(v) for v in broke.values())
        return merge_points(broke, arcs), (
            f"{count} points between nodes broke a limit; adding them and the midpoints of "
            f"the {len(arcs)} intervals where that limit is held"
        )

    return more


def _finish(config: Config, refined: Refined, tally: Tally, notes) -> OptimizationResult:
    """The result of a loop whose last solve succeeded: solved, or failed where the dense
    re-check still finds a limit broken by more than ACCEPT."""
    check, plan, task = refined.check, refined.plan, config.task
    if check.worst > 1:
        bad = check.worst_series()
        notes = (
            *notes,
            f"{bad.label} reaches {100 * bad.max_usage:.3f} % of its limit "
            "between nodes on the dense grid",
        )
    status, message = (
        SolveStatus.SOLVED,
        (
            f"{task.objective.value} over a {task.path.value} path: duration "
            f"{plan.duration:.6g} s, objective {refined.outcome.objective:.6g}"
        ),
    )
    if check.worst > 1 + ACCEPT:
        bad = check.worst_series()
        status, message = (
            SolveStatus.FAILED,
            (
                f"after {tally.refinements} refinements the dense re-check still "
                f"finds {bad.label} at {100 * bad.max_usage:.2f} % of its limit"
            ),
        )
    return OptimizationResult.of_task(
        config,
        status,
        message,
        plan=plan,
        trajectory=check.trajectory,
        usage=check.usage,
        camera=check.camera,
        duration=plan.duration,
        objective_value=refined.outcome.objective,
        notes=tuple(notes),
        **tally.fields(),
    )


def nlp_functions(problem: Problem, say):
    """The model Function the free-path NLP calls (Model.node_function): compiled with its
    derivatives unless solver.compile is false (or, for auto and optimized, no C compiler
    works); at -O1 for optimized. Returns (Function, compile time [s], notes)."""
    model, solver, axis = problem.model, problem.solver, problem.task.camera_axis
    optimized = solver.compile is CompileMode.OPTIMIZED

    def before():  # the -O1 build takes 8 s on the paper's robot: said before it starts
        if optimized:
            say(OPTIMIZED_BUILD)

    start = time.perf_counter()
    functions, failed = with_compiler(
        lambda: model.node_function(axis, compiled=True, optimized=optimized, before=before),
        lambda: model.node_function(axis),
        solver.compile,
        "NLP derivatives",
    )
    if failed is not None:
        return functions, 0.0, (f"NLP derivatives evaluated by the CasADi VM: {failed}",)
    if solver.compile is CompileMode.OFF:
        return functions, 0.0, ()
    elapsed = time.perf_counter() - start
    if elapsed > 0.5:
        say(f"compiled the model and its derivatives to C in {elapsed:.3g} s (cached)")
    return functions, elapsed, ()


def diagnose_failure(model, config, tally: Tally, notes, outcome, say) -> OptimizationResult:
    """A failed solve in physical terms: for a fixed duration, the shortest that works."""
    task = config.task
    fields = {"notes": tuple(notes), **tally.fields()}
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
            message = (
                f"duration {task.duration:.6g} s is too short: the shortest "
                f"{task.path.value}-path motion within the limits takes "
                f"{fastest.duration:.6g} s"
            )
            return OptimizationResult.of_task(config, SolveStatus.INFEASIBLE, message, **fields)
        if not fastest.ok:
            return OptimizationResult.of_task(config, fastest.status, fastest.message, **fields)
    infeasible = "Infeasible" in outcome.status or "infeasible" in outcome.status
    message = (
        f"the solver found no motion within the limits (Ipopt: "
        f"{outcome.status}, {outcome.iterations} iterations)"
    )
    if tally.refinements:
        message += (
            f", after {tally.refinements} refinement(s) adding points between nodes where a "
            "limit or the singularity margin broke: the task may have to cross a singular "
            "region (try a smaller limits.min_conditioning, more nodes or via targets)"
        )
    status = SolveStatus.INFEASIBLE if infeasible else SolveStatus.FAILED
    return OptimizationResult.of_task(config, status, message, **fields)
