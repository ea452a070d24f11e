"""Initial guesses for the free path: the geodesic minimum-time motion where it exists, else
the geodesic on a cosine time law."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..config import Objective
from ..motion import GeodesicPath, PathPlan
from .free_path import FreeStart
from .geodesic import solve_geodesic_min_time
from .problem import Problem


@dataclass(frozen=True)
class Guess:
    """The free path's start, with what finding it cost and what the result should say."""

    start: FreeStart
    notes: tuple[str, ...] = ()
    solve_time_s: float = 0.0
    build_time_s: float = 0.0


def free_guess(problem: Problem, path_problem: str | None, say) -> Guess:
    """Initial guess for the free path. For minimum time, the geodesic minimum-time motion
    under the torque and speed limits (its duration the estimate), also where the geodesic
    breaks a pose limit (the singularity margin, the tilt cone): the free path leaves it
    there. Else, or where the geodesic leaves the legs' reach, the geodesic on a cosine time
    law.

    Measured on the sweep example (nine robots): where the geodesic passes within the
    singularity margin (proximal arc 105 deg), the cosine law of 1 s took 31, 37 and 439
    Ipopt iterations and ended 3.4 % above the optimum for two payloads (the smoothing term,
    scaled by the guess's accelerations, outweighed the time); from the geodesic timing, 22-24
    iterations to the optimum."""
    path, task = problem.path, problem.task
    n_phases = path.n_segments
    notes = [f"initial guess off the geodesic: {path_problem}"] if path_problem else []
    if task.objective is Objective.MIN_TIME:
        coarse = replace(
            problem, solver=replace(problem.solver, nodes=max(problem.solver.nodes, 20))
        )
        plan, outcome = solve_geodesic_min_time(coarse)
        spent = {"solve_time_s": outcome.solve_time_s, "build_time_s": outcome.build_time_s}
        if outcome.success and plan is not None:
            say(
                f"guess: geodesic minimum time {plan.duration:.6g} s "
                f"({outcome.solve_time_s:.3g} s to solve)"
                + (f", though {path_problem}" if path_problem else "")
            )
            if not path_problem:
                notes.append(f"geodesic minimum time {plan.duration:.9g} s")
            edges = np.flatnonzero(plan.b == 0)
            durations = [float(plan.t[edges[i + 1]] - plan.t[edges[i]]) for i in range(n_phases)]
            return Guess(FreeStart(plan, durations, sum(durations)), tuple(notes), **spent)
        say(
            f"guess: the geodesic minimum-time solve failed ({outcome.status}); "
            "starting from a cosine time law"
        )
    else:
        spent = {}
    duration = 1.0 if task.duration is None else task.duration
    durations = [duration / n_phases] * n_phases
    return Guess(FreeStart(cosine_timing(path, durations), durations), tuple(notes), **spent)


def cosine_timing(path: GeodesicPath, durations) -> PathPlan:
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
