"""The refinement loop, one for every objective: solve, re-check the plan on the dense grid,
add the points where a limit broke between nodes as constraints, and solve again warm, until
the re-check passes or `solver.refinements` re-solves are spent.

The transcriptions (free_path, geodesic, tracking) and their solvers know nothing of the
loop; the drivers (solve, tracking) hand it three callables and read its `Refined`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

from .nlp import NlpOutcome
from .recheck import Check, merge_points

Points = dict[int, list[float]]  # interval -> fractions theta in (0, 1) of added check points


@dataclass(frozen=True)
class Tally:
    """The solver's statistics summed over every solve of one optimisation."""

    solve_time_s: float = 0.0
    build_time_s: float = 0.0
    iterations: int = 0
    refinements: int = 0
    ipopt_status: str = ""

    def add(self, outcome: NlpOutcome) -> Tally:
        """With one more solve of the loop (its times, iterations and status)."""
        return replace(
            self,
            solve_time_s=self.solve_time_s + outcome.solve_time_s,
            build_time_s=self.build_time_s + outcome.build_time_s,
            iterations=self.iterations + outcome.iterations,
            ipopt_status=outcome.status,
        )

    def add_time(self, solve_s: float = 0.0, build_s: float = 0.0) -> Tally:
        """With work done outside the loop (a guess, a compilation): its times only."""
        return replace(
            self,
            solve_time_s=self.solve_time_s + solve_s,
            build_time_s=self.build_time_s + build_s,
        )

    def fields(self) -> dict:
        """As the keyword arguments of OptimizationResult."""
        return {
            "solve_time_s": self.solve_time_s,
            "build_time_s": self.build_time_s,
            "iterations": self.iterations,
            "refinements": self.refinements,
            "ipopt_status": self.ipopt_status,
        }


@dataclass(frozen=True)
class Refined:
    """What the loop ends with. `check` is None when the last solve failed; `outcome` is that
    solve's."""

    plan: object
    outcome: NlpOutcome
    check: Check | None
    tally: Tally


Solve = Callable[[Points, object], tuple[object, NlpOutcome, object]]
Recheck = Callable[[object], Check]
MorePoints = Callable[[object, Check], tuple[Points, str] | None]


def refine(
    solve: Solve,
    recheck: Recheck,
    more_points: MorePoints,
    *,
    refinements: int,
    say: Callable[[str], None],
    grid: str,
    rounds: Callable[[int, int], None] | None = None,
) -> Refined:
    """Run the loop.

    - `solve(extra, warm)` -> (plan, outcome, warm for the next round); `warm` is None at
      first, then what the last solve returned.
    - `recheck(plan)` -> its Check on the dense grid.
    - `more_points(plan, check)` -> (points to add, what they are) or None when the plan
      holds every limit between its nodes.
    - `rounds(done, most)` is told each finished solve; `grid` names the dense grid in the
      progress lines."""
    extra: Points = {}
    tally, warm = Tally(), None
    for round_ in range(refinements + 1):
        plan, outcome, warm = solve(extra, warm)
        tally = tally.add(outcome)
        if not outcome.success:
            return Refined(plan, outcome, None, tally)
        check = recheck(plan)
        if rounds is not None:
            rounds(round_ + 1, refinements + 1)
        say(
            f"  solve {round_}: {outcome.status}, {outcome.iterations} iterations, "
            f"{outcome.solve_time_s:.3g} s; objective {outcome.objective:.6g}; worst limit "
            f"usage on the {grid} {check.worst:.6f}"
        )
        more = more_points(plan, check)
        if more is None or round_ == refinements:
            break
        points, what = more
        extra = merge_points(extra, points)
        tally = replace(tally, refinements=tally.refinements + 1)
        say(f"  refinement {tally.refinements}: {what}")
    return Refined(plan, outcome, check, tally)
