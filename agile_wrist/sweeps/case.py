"""One case of a sweep: the base config with the varied keys set, through the same validation
as any config, run by the command of the sweep. A pure function of its arguments that knows
nothing of Dask: any worker, or a plain loop, can call it."""

from __future__ import annotations

import copy
import math
import os
import pickle
import socket
import time
from collections import OrderedDict
from pathlib import Path

import numpy as np

from ..config import RunKind, parse_config
from ..config.yamlio import LineDict, merge_over
from ..errors import ConfigError, MotionError
from ..model import Model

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


def with_values(base: dict, values: dict[str, object]) -> LineDict:
    """The base config mapping with each dotted key path set to its value (intermediate
    mappings made where missing; a key k replaces a k_deg given in the base, and the other way
    round)."""
    override = LineDict()
    for path, value in values.items():
        node = override
        parts = path.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, LineDict())
        node[parts[-1]] = value
    return merge_over(copy.deepcopy(base), override)


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def run_case(case_id: int, values: dict, base: dict, base_path: str, run: str) -> dict[str, object]:
    """The row of one case: case_id, the varied values, status (ok, infeasible, singular,
    bad_input, error), message, the run's metrics, wall_s and worker."""
    start = time.perf_counter()
    row: dict[str, object] = {"case_id": case_id, **values}
    kind = RunKind(run)
    try:
        data = with_values(base, values)
        config = parse_config(
            data,
            source=Path(base_path),
            require_motion=kind in (RunKind.TORQUES, RunKind.REPORT),
            require_task=kind is RunKind.OPTIMIZE,
        )
        status, message, metrics = _RUNS[kind](config)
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


def _torques(config):
    from ..motion import sample_motion

    motion = sample_motion(config.motion)
    traj = model_for(config.robot).evaluate(
        motion.t,
        motion.alpha,
        motion.dalpha,
        motion.ddalpha,
        min_conditioning=config.motion.min_conditioning,
    )
    peak = np.abs(traj.tau).max(axis=0)
    from ..model import rms

    tau_rms = rms(traj.t, traj.tau)
    metrics = {f"peak_torque_{x}": peak[i] for i, x in enumerate("ABC")}
    metrics.update({f"rms_torque_{x}": tau_rms[i] for i, x in enumerate("ABC")})
    metrics["peak_torque_max"] = peak.max()
    metrics["min_margin"] = traj.singularity_margin.min()
    return "ok", "", metrics


def _optimize(config):
    from ..optimal import SolveStatus, optimize

    result = optimize(model_for(config.robot), config)
    metrics = {
        "objective": result.objective_value,
        "duration": result.duration,
        "solve_time_s": result.solve_time_s,
        "iterations": result.iterations,
    }
    if result.trajectory is not None:
        metrics["peak_torque_max"] = np.abs(result.trajectory.tau).max()
        metrics["min_margin"] = result.trajectory.singularity_margin.min()
    status = {
        SolveStatus.SOLVED: "ok",
        SolveStatus.INFEASIBLE: "infeasible",
        SolveStatus.FAILED: "error",
    }[result.status]
    return status, "" if result.ok else result.message, metrics


def _report(config):
    from ..reports import report

    data = report(model_for(config.robot), config)
    if data.reason is not None:
        return "singular", data.reason, {"feasible": 0.0}
    margins = {}
    for m in data.motors:
        values = [v for v in m.margins.values() if v is not None]
        margins[f"margin_{m.name}"] = min(values) if values else None
    known = [v for v in margins.values() if v is not None]
    metrics = {
        "feasible": float(data.feasible),
        **margins,
        "margin_min": min(known) if known else None,
        "peak_torque_max": max(m.peak_torque for m in data.motors),
        "min_margin": float(data.singularity_margin.min()),
    }
    status = "ok" if data.feasible else "infeasible"
    return status, "" if data.feasible else "; ".join(data.reasons()), metrics


def _workspace(config):
    from ..config import DEFAULT_CAMERA_AXIS
    from ..tools import workspace_map
    from ..tools.workspace import PointKind

    camera = config.task.camera_axis if config.task is not None else DEFAULT_CAMERA_AXIS
    ws = workspace_map(model_for(config.robot), camera_axis=camera)
    cond = ws.conditioning[ws.reachable]
    kinds = ws.kind()
    singular = (kinds == PointKind.SERIAL.value) | (kinds == PointKind.PARALLEL.value)
    metrics = {
        "conditioning_min": cond.min() if cond.size else 0.0,
        "conditioning_mean": cond.mean() if cond.size else 0.0,
        "conditioning_median": float(np.median(cond)) if cond.size else 0.0,
        "singular_share": singular.mean(),
        "reachable_share": ws.reachable.mean(),
    }
    return "ok", "", metrics


_RUNS = {
    RunKind.TORQUES: _torques,
    RunKind.OPTIMIZE: _optimize,
    RunKind.REPORT: _report,
    RunKind.WORKSPACE: _workspace,
}
