"""`agile-wrist COMMAND ...`: build the parser from the commands' table, then for the chosen
command load, run its use case, render and publish, and choose the exit code (0 success, 1
the robot cannot do it, 2 bad input, 130 Ctrl-C, 143 SIGTERM)."""

from __future__ import annotations

import argparse
import json
import logging
import signal
import sys

import numpy as np

from .. import __version__
from ..errors import AgileWristError, ConfigError, MotionError, NotIdentifiable
from ..publish import output_folder
from ..render import summary, sweep_plots, write, write_file
from ..usecases import CommandResult, Exit
from .commands import COMMANDS, Command
from .progress import Reporter
from .types import Help


class _Out(argparse.Action):
    """--out (or an older spelling, such as export's --mjcf): the path and the flag typed."""

    def __call__(self, parser, namespace, values, option_string=None):
        namespace.out = values
        namespace.out_flag = option_string


def _add_command(sub, cmd: Command) -> None:
    p = sub.add_parser(cmd.name, help=cmd.help, description=cmd.description, formatter_class=Help)
    p.add_argument(cmd.positional[0], help=cmd.positional[1])
    for flags, kwargs in cmd.options:
        p.add_argument(*flags, **kwargs)
    if cmd.one_of:
        group = p.add_mutually_exclusive_group(required=True)
        for flags, kwargs in cmd.one_of:
            group.add_argument(*flags, **kwargs)
    if cmd.output is not None:  # the shared options, declared here once
        metavar = "FILE" if cmd.output == "file" else "DIR"
        p.add_argument(
            "--out",
            *cmd.out_aliases,
            required=True,
            metavar=metavar,
            help=cmd.out_help,
            action=_Out,
        )
        p.add_argument("-q", "--quiet", action="store_true", help="no progress messages or bars")
    if cmd.plots:
        p.add_argument("--no-plots", action="store_true", help="no figures (tables and JSON)")
    p.set_defaults(command=cmd, out_flag="--out", quiet=False, no_plots=False)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="agile-wrist",
        description="Inverse dynamics of spherical parallel wrists (Agile Wrist / Agile Eye), "
        "after S. Staicu's recursive matrix method.",
    )
    parser.add_argument(
        "--version",
        action="version",
        version=f"agile-wrist {__version__}",
        help="print the version and exit",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress to stderr")
    sub = parser.add_subparsers(dest="name", required=True, metavar="COMMAND")
    for cmd in COMMANDS:
        _add_command(sub, cmd)
    return parser


def _wrote(files) -> None:
    print("wrote " + ", ".join(str(p) for p in files))


def _publish(cmd: Command, args, result: CommandResult, reporter: Reporter) -> None:
    """Write what the result writes, then print its summary (stdout) and what was written."""
    plots = not args.no_plots
    if cmd.output == "folder":
        with output_folder(args.out) as out:
            write(result, out.path, plots=plots, pdf=getattr(args, "pdf", False))
        text = summary(result)
        if text:
            print(text)
        if result.warning:
            print(f"agile-wrist: warning: {result.warning}", file=sys.stderr)
        _wrote(out.files)
    elif cmd.output == "journal":
        written = sweep_plots(result, plots=plots)
        print(summary(result))
        _wrote(written)
    elif cmd.output == "file":
        try:
            write_file(result, progress=reporter.frames, option=args.out_flag)
        finally:
            reporter.close()
        print(summary(result))
    elif getattr(args, "json", False):
        print(json.dumps(result.to_json(), indent=2))
    else:
        print(summary(result))


def execute(args) -> int:
    cmd: Command = args.command
    reporter = Reporter(cmd.name, "step", True)
    if cmd.progress is not None:
        reporter = Reporter(**cmd.progress, quiet=args.quiet)
    try:
        result = cmd.run(args, reporter)
    finally:
        if cmd.output != "file":  # a file's progress is its writing
            reporter.close(complete=cmd.name == "optimize")
    _publish(cmd, args, result, reporter)
    if result.failure:
        print(f"agile-wrist: {result.failure}", file=sys.stderr)
    return int(result.exit_code)


def _terminate(signum, frame):  # SIGTERM unwinds like Ctrl-C: temporary outputs are removed
    raise SystemExit(int(Exit.TERMINATED))


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING, format="%(name)s: %(message)s"
    )
    previous = signal.getsignal(signal.SIGTERM)
    try:
        signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread: leave the handler alone
        previous = None
    try:
        with np.errstate(all="ignore"):  # non-finite results are refused by name, not warned of
            return int(execute(args))
    except ConfigError as exc:
        print(f"agile-wrist: error: {exc}", file=sys.stderr)
        return int(Exit.BAD_INPUT)
    except MotionError as exc:
        print(f"agile-wrist: cannot follow the motion: {exc}", file=sys.stderr)
        return int(Exit.INFEASIBLE)
    except NotIdentifiable as exc:
        print(f"agile-wrist: not identifiable: {exc}; nothing was written", file=sys.stderr)
        return int(Exit.INFEASIBLE)
    except AgileWristError as exc:
        print(f"agile-wrist: error: {exc}", file=sys.stderr)
        return int(Exit.BAD_INPUT)
    except KeyboardInterrupt:
        print("agile-wrist: interrupted; nothing was written", file=sys.stderr)
        return int(Exit.INTERRUPTED)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
