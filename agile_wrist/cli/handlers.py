"""How each command's arguments become a call of its use case, and the shape of a command
(`Command`) that the table in commands.py fills in."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..config import load_config, load_yaml, read_sweep
from ..errors import ConfigError
from ..usecases import (
    CommandResult,
    animate,
    codegen,
    export,
    fk,
    identify,
    optimize,
    report,
    simulate,
    sweep,
    torques,
    track,
    workspace,
)
from .progress import Reporter

Option = tuple[tuple[str, ...], dict]


@dataclass(frozen=True)
class Command:
    """One subcommand. `output`: "folder" (an --out folder published whole), "file" (one
    --out file), "journal" (the sweep's folder, written as cases finish) or None (stdout
    only); `plots`: it draws figures (--no-plots); `progress`: the Reporter's words, where it
    reports progress; `run(args, reporter)`: its use case."""

    name: str
    help: str
    description: str
    positional: tuple[str, str]
    run: Callable[[argparse.Namespace, Reporter], CommandResult]
    options: tuple[Option, ...] = ()
    one_of: tuple[Option, ...] = ()  # a required choice of exactly one of these
    output: str | None = "folder"
    out_help: str = "output folder"
    out_aliases: tuple[str, ...] = ()
    plots: bool = False
    progress: dict | None = None


def _config(**requires):
    return lambda args: load_config(args.config, **requires)


def run_torques(args, reporter):
    return torques.run(_config(require_motion=True)(args))


def run_optimize(args, reporter):
    return optimize.run(_config(require_task=True)(args), progress=reporter)


def run_report(args, reporter):
    config = _config(require_motion=args.trajectory is None)(args)
    return report.run(config, trajectory=args.trajectory, refine=args.refine)


def run_simulate(args, reporter):
    config = _config(require_motion=args.trajectory is None)(args)
    return simulate.run(config, trajectory=args.trajectory, progress=reporter)


def run_track(args, reporter):
    track.check_objective(load_yaml(args.config), args.config)  # before the task's own keys
    return track.run(_config(require_task=True)(args), progress=reporter)


def run_sweep(args, reporter):
    if not args.quiet:
        try:
            spec = read_sweep(args.sweep)
            note = sweep.solving_note(spec, load_yaml(spec.base))
        except ConfigError:  # the run itself refuses it, with its own message
            note = None
        if note:
            print(f"sweep: {note}", file=sys.stderr)
    return sweep.run(
        args.sweep,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        progress=reporter,
    )


def run_export(args, reporter):
    out = export.check_out(args.out, args.out_flag)  # before any work, named as typed
    return export.run(_config()(args), out=out, plant=args.plant)


def run_identify(args, reporter):
    return identify.run(_config()(args), logs=args.log, validate=args.validate)


def run_codegen(args, reporter):
    if args.tracker:
        track.check_objective(load_yaml(args.config), args.config)
        return codegen.run(_config(require_task=True)(args), tracker=True)
    return codegen.run(_config()(args))


def run_fk(args, reporter):
    motors = np.radians(args.motors_deg) if args.motors_deg else np.asarray(args.motors, float)
    return fk.run(_config()(args), motors=motors)


def run_workspace(args, reporter):
    return workspace.run(
        _config()(args),
        tilt_max_deg=args.tilt_max_deg,
        tilt_steps=args.tilt_steps,
        azimuth_steps=args.azimuth_steps,
        roll_deg=tuple(args.roll_deg),
        progress=reporter,
    )


def run_animate(args, reporter):
    animate.check_out(args.out, args.frames)  # before the config is read
    return animate.run(
        _config()(args),
        out=args.out,
        pose_deg=args.pose_deg,
        trajectory=args.trajectory,
        frames=args.frames,
        fps=args.fps,
        size=args.size,
    )
