"""`agile-wrist sweep`: every case of a sweep file on Dask, each case the use case of the
sweep's `run` command with the varied keys set, its metrics recorded as a row."""

from __future__ import annotations

import math
import os
import pickle
import socket
import time
from collections import OrderedDict
from dataclasses import dataclass, replace
from pathlib import Path

from ..config import CompileMode, RunKind, SweepSpec, parse_config
from ..errors import ConfigError, MotionError
from ..model import Model
from ..sweeps import SweepResult, with_values
from ..sweeps import sweep as drive
from . import optimize, report, torques, workspace
from .base import CommandResult, Exit, Progress

_RUNS = {
    RunKind.TORQUES: torques.run,
    RunKind.OPTIMIZE: optimize.run,
    RunKind.REPORT: report.run,
    RunKind.WORKSPACE: workspace.run,
}
_MODELS: OrderedDict = OrderedDict()  # per worker process: robots built once, compiled once
_MODEL_CACHE_SIZE = 32


def model_for(robot) -> Model:
    """The Model of `robot`, shared by the cases of the same robot on this worker process (its
    graph and compiled code are built once)."""
    key = pickle.dumps(robot)
    if key in _MODELS:
        _MODELS.move_to_end(key)
        return _MODELS[key]
    model = Model(robot)
    _MODELS[key] = model
    if len(_MODELS) > _MODEL_CACHE_SIZE:
        _MODELS.popitem(last=False)
    return model


def on_the_vm_if_new_robots(config, values: dict):
    """A case that varies the robot solves on the CasADi VM where solver.compile is auto.
    Each such case is a new robot, and its C code is compiled before its first solve:
    measured on the sweep example's optimize (cold cache, this 2-core VM), 3.0 s to compile
    and 0.2 s to solve, against 1.0 s on the VM. With solver.compile: true or optimized in
    the base the cases compile anyway; a sweep that varies only limits, motors or the task
    shares one robot, compiled once per worker."""
    if config.solver.compile is not CompileMode.AUTO:
        return config
    if not any(key.startswith("robot.") for key in values):
        return config
    return replace(config, solver=replace(config.solver, compile=CompileMode.OFF))


def solving_note(spec: SweepSpec, base: dict) -> str | None:
    """What an optimize sweep's cases compile, said before it starts (the cost a first run
    pays): None where nothing is compiled per case."""
    if spec.run is not RunKind.OPTIMIZE:
        return None
    solver = base.get("solver") if isinstance(base.get("solver"), dict) else {}
    mode = str(solver.get("compile", "auto")).lower()
    robots = any(key.startswith("robot.") for key in spec.vary)
    if mode == "auto" and robots:
        return (
            "the cases vary the robot: each solves on the CasADi VM (solver.compile: auto), "
            "since compiling a new robot's C costs more than its solve; give solver.compile: "
            "true in the base to compile each robot first (slower the first time, faster when "
            "the sweep is run again)"
        )
    if mode == "optimized" and robots:
        return (
            "the cases vary the robot: each compiles its robot's C before its first solve, "
            "optimised (solver.compile: optimized, about 8 s a robot)"
        )
    if mode in ("auto", "true") and robots:
        return "the cases vary the robot: each compiles its robot's C before its first solve"
    return None


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def run_case(case_id: int, values: dict, base: dict, base_path: str, run: str) -> dict[str, object]:
    """The row of one case: case_id, the varied values, status (ok, infeasible, singular,
    bad_input, error), message, the run's metrics, wall_s and worker. A pure function of its
    arguments that knows nothing of Dask: any worker, or a plain loop, can call it."""
    start = time.perf_counter()
    row: dict[str, object] = {"case_id": case_id, **values}
    kind = RunKind(run)
    try:
        config = parse_config(
            with_values(base, values),
            source=Path(base_path),
            require_motion=kind in (RunKind.TORQUES, RunKind.REPORT),
            require_task=kind is RunKind.OPTIMIZE,
        )
        config = on_the_vm_if_new_robots(config, values)
        result: CommandResult = _RUNS[kind](config, model=model_for(config.robot))
        status, metrics = result.status, result.metrics()
        message = "" if result.ok else result.message  # a row says why only where it failed
    except ConfigError as exc:
        status, message, metrics = "bad_input", str(exc), {}
    except MotionError as exc:
        status, message, metrics = "singular", str(exc), {}
    except Exception as exc:  # a case that breaks is a row, never the end of the sweep
        status, message, metrics = "error", f"{type(exc).__name__}: {exc}", {}
    row.update({"status": status, "message": message[:2000]})
    row.update({k: _finite(v) if v is not None else None for k, v in metrics.items()})
    row["wall_s"] = time.perf_counter() - start
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row


@dataclass(frozen=True, kw_only=True)
class SweepRunResult(CommandResult):
    sweep: SweepResult
    out: Path

    @property
    def exit_code(self) -> Exit:
        if self.sweep.interrupted:
            return Exit.INTERRUPTED
        if self.sweep.rows and not self.sweep.ran_any:
            return Exit.BAD_INPUT  # every case was bad input or broke: nothing was computed
        return super().exit_code

    def metrics(self) -> dict[str, float | None]:
        counts = self.sweep.counts()
        return {f"cases_{k}": float(v) for k, v in counts.items()}


def run(
    spec: SweepSpec | str | Path,
    out: str | Path,
    *,
    client=None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: Progress | None = None,
) -> SweepRunResult:
    """Run every case (see `sweeps.sweep`), writing DIR/sweep.db as cases finish and then
    DIR/sweep.csv; `progress(done, total, note)` is told each finished case."""

    def tell(done: int, failed: int, total: int, elapsed: float) -> None:
        if progress is not None:
            progress(done, total, f"{failed} failed")

    result = drive(
        spec,
        out,
        run_case,
        client=client,
        workers=workers,
        scheduler=scheduler,
        resume=resume,
        progress=tell,
    )
    failure = ""
    if result.interrupted:
        failure = (
            f"interrupted: {len(result.rows)} of {result.total} cases kept in "
            f"{Path(out) / 'sweep.db'}; --resume runs the rest"
        )
    elif result.rows and not result.ran_any:
        count, reason = result.most_common_failure()
        failure = (
            f"error: no case of {result.spec.source} ran: all {len(result.rows)} failed "
            f"({count} with: {reason})"
        )
    return SweepRunResult(
        source=str(result.spec.source), failure=failure, sweep=result, out=Path(out)
    )


def sweep_cases(spec: SweepSpec | str | Path, out: str | Path, **options) -> SweepResult:
    """The Python API's `agile_wrist.sweep`: `sweeps.sweep` with this module's case runner
    (`progress(done, failed, total, elapsed)`, as documented there)."""
    return drive(spec, out, run_case, **options)
