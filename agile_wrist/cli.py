"""Command line: `agile-wrist COMMAND CONFIG ...`. Only wiring: read the config, call the
library, publish the outputs, choose the exit code (0 success, 1 the robot cannot do it,
2 bad input).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import signal
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from . import __version__
from .config import load_config
from .errors import AgileWristError, ConfigError, MotionError
from .model import Model, near_singular_warning
from .motion import CSV_COLUMNS, csv_text, sample_motion, trajectory_csv, trajectory_rows
from .motion.tables import check_finite
from .publish import atomic_write_text, check_path, output_folder
from .reports.feasibility import DEFAULT_REFINE

EXIT_OK, EXIT_INFEASIBLE, EXIT_BAD_INPUT = 0, 1, 2
EXIT_INTERRUPTED = 130  # Ctrl-C (a sweep keeps its finished rows; nothing else is written)
EXIT_TERMINATED = 143  # SIGTERM: like Ctrl-C
MAX_MAP_POINTS = 200_000
MAX_FRAMES = 5_000
log = logging.getLogger("agile_wrist")


def _json(data: dict) -> str:
    """The JSON of a result; a non-finite number is refused (MotionError), never written."""
    try:
        return json.dumps(data, indent=2, allow_nan=False) + "\n"
    except ValueError:
        raise MotionError(
            "a result holds a non-finite number (the motion overflows the model's numbers: an "
            "extreme value in the config?); nothing was written"
        ) from None


class Bar:
    """A progress bar on stderr (tqdm: done / total, rate, ETA), shown only on a terminal and
    not with -q; a `progress(done, total)` callback for the library, which never prints.
    `delay`: seconds of work before it appears (short runs show nothing)."""

    def __init__(self, desc: str, unit: str, quiet: bool, delay: float = 0.0):
        self.desc, self.unit, self.delay = desc, unit, delay
        self.off = quiet or not sys.stderr.isatty()
        self.bar = None

    def __call__(self, done: int, total: int) -> None:
        if self.off:
            return
        if self.bar is None:
            from tqdm import tqdm

            try:  # a terminal reporting no size (some ptys) gets 80 x 24: tqdm hides bars
                size = os.get_terminal_size(sys.stderr.fileno())  # below its last row
                sized = size.columns > 0 and size.lines > 0
            except OSError:
                sized = False
            self.bar = tqdm(
                total=total,
                desc=self.desc,
                unit=self.unit,
                file=sys.stderr,
                delay=self.delay,
                dynamic_ncols=sized,
                ncols=None if sized else 80,
                nrows=None if sized else 24,
            )
        self.bar.total = total
        self.bar.update(done - self.bar.n)

    def write(self, line: str) -> None:
        """A message line that does not break the bar."""
        if self.bar is None:
            print(line, file=sys.stderr, flush=True)
        else:
            self.bar.write(line, file=sys.stderr)

    def close(self, complete: bool = False) -> None:
        if self.bar is not None:
            if complete:
                self.bar.update(self.bar.total - self.bar.n)
            self.bar.close()


def _wrote(files) -> None:
    print("wrote " + ", ".join(str(p) for p in files))


def cmd_torques(args) -> int:
    from .reports import torques_summary

    config = load_config(args.config, require_motion=True)
    motion = sample_motion(config.motion)
    model = Model(config.robot)
    start = time.perf_counter()
    traj = model.evaluate(
        motion.t,
        motion.alpha,
        motion.dalpha,
        motion.ddalpha,
        min_conditioning=config.motion.min_conditioning,
    )
    elapsed = time.perf_counter() - start
    check_finite(CSV_COLUMNS, trajectory_rows(traj))

    with output_folder(args.out) as out:
        atomic_write_text(out.path / "torques.csv", trajectory_csv(traj))
        if not args.no_plots:
            from . import plotting

            title = Path(args.config).name
            plotting.plot_torques(
                traj, out.path / "torques.png", f"Motor torques - {title}", config.limits.torque
            )
            plotting.plot_speeds(
                traj, out.path / "speeds.png", f"Motor speeds - {title}", config.limits.speed
            )
            plotting.plot_joints(traj, out.path / "joints.png", f"Joint angles - {title}")
    print(torques_summary(traj, args.config, elapsed, model.leg_names))
    warning = near_singular_warning(traj.t, traj.conditioning)
    if warning:
        print(f"agile-wrist: warning: {warning}", file=sys.stderr)
    _wrote(out.files)
    return EXIT_OK


def cmd_optimize(args) -> int:
    from .optimal import optimize
    from .reports import optimize_summary

    config = load_config(args.config, require_task=True)
    model = Model(config.robot)
    quiet = args.quiet

    bar = Bar("optimize: solves", "solve", quiet)

    def progress(message: str) -> None:
        if not quiet:
            bar.write(f"agile-wrist: {message}")

    if config.task.objective.value != "min_tracking":  # the refinement loop: at most this many
        bar(0, config.solver.refinements + 1)
    try:
        result = optimize(model, config, progress=progress, rounds=bar)
    finally:
        bar.close(complete=True)
    solution = result.to_json()
    solution["config"] = str(args.config)

    with output_folder(args.out) as out:
        atomic_write_text(out.path / "solution.json", _json(solution))
        traj = result.trajectory
        if traj is not None:
            extra = {}
            if result.target is not None:
                extra = {f"target_{c}": result.target[:, i] for i, c in enumerate("xyz")}
                extra["pointing_error_deg"] = np.degrees(result.pointing_error)
            atomic_write_text(out.path / "trajectory.csv", trajectory_csv(traj, extra))
        if traj is not None and not args.no_plots:
            from . import plotting

            title = Path(args.config).name
            plotting.plot_torques(
                traj, out.path / "torques.png", f"Motor torques - {title}", config.limits.torque
            )
            plotting.plot_speeds(
                traj, out.path / "speeds.png", f"Motor speeds - {title}", config.limits.speed
            )
            plotting.plot_motion(
                traj,
                model.camera_path(traj.alpha, config.task.camera_axis),
                out.path / "motion.png",
                f"Motion - {title}",
            )
            plotting.plot_usage(traj, result.usage, out.path / "limits.png", f"Limits - {title}")
    print(optimize_summary(result, model.leg_names))
    _wrote(out.files)
    if not result.ok:
        print(f"agile-wrist: no solution: {result.message}", file=sys.stderr)
        return EXIT_INFEASIBLE
    if result.tracking is not None and result.tracking.get("exceeded"):
        print(
            f"agile-wrist: the pointing error exceeds tracking.max_pointing_error_deg "
            f"{result.tracking['max_pointing_error_bound_deg']:g} deg: {result.message}",
            file=sys.stderr,
        )
        return EXIT_INFEASIBLE
    return EXIT_OK


def cmd_report(args) -> int:
    from .reports import report, report_html, report_summary

    config = load_config(args.config, require_motion=args.trajectory is None)
    data = report(Model(config.robot), config, args.trajectory, args.refine)

    with output_folder(args.out) as out:
        atomic_write_text(out.path / "report.json", _json(data.to_json()))
        figures = []
        if data.reason is None and not args.no_plots:
            from . import plotting

            figs = plotting.report_figures(data)
            if args.pdf:
                plotting.write_pdf(figs, out.path / "report.pdf")
            figures = plotting.render_png(figs)
        atomic_write_text(
            out.path / "report.html",
            report_html(data, figures, Path(args.trajectory or args.config).name),
        )
    if data.reason is None:
        print(report_summary(data))
    _wrote(out.files)
    if not data.feasible:
        print(f"agile-wrist: not feasible: {'; '.join(data.reasons())}", file=sys.stderr)
        return EXIT_INFEASIBLE
    return EXIT_OK


def cmd_codegen(args) -> int:
    from .model.compiled import generate_c

    config = load_config(args.config)
    f = Model(config.robot).inverse_dynamics_function()
    code, header = generate_c([f], "inverse_dynamics")

    with output_folder(args.out) as out:
        atomic_write_text(out.path / "inverse_dynamics.c", code)
        atomic_write_text(out.path / "inverse_dynamics.h", header)
    print(
        f"inverse dynamics of {args.config} as C: {f.n_instructions()} instructions; "
        "build with `cc -O3 -fPIC -shared inverse_dynamics.c -o libinverse_dynamics.so -lm`, "
        "load with casadi.external('inverse_dynamics', path) or call "
        "inverse_dynamics_batch() from C"
    )
    _wrote(out.files)
    return EXIT_OK


def cmd_fk(args) -> int:
    from .tools import ForwardKinematics, solutions_table

    config = load_config(args.config)
    motors = np.radians(args.motors_deg) if args.motors_deg else np.asarray(args.motors, float)
    solutions = ForwardKinematics(Model(config.robot)).solve_all(motors)
    if args.json:
        print(json.dumps([s.to_json() for s in solutions], indent=2))
    else:
        print(solutions_table(motors, solutions))
    if not solutions:
        print(
            "agile-wrist: no assembly mode: no platform orientation closes the three legs at "
            "these motor angles (they are out of the wrist's reach together)",
            file=sys.stderr,
        )
        return EXIT_INFEASIBLE
    return EXIT_OK


def cmd_workspace(args) -> int:
    from . import plotting
    from .config import DEFAULT_CAMERA_AXIS
    from .tools import workspace_csv, workspace_map

    config = load_config(args.config)
    points = args.tilt_steps * args.azimuth_steps * len(args.roll_deg)
    if points > MAX_MAP_POINTS:
        raise ConfigError(
            "--tilt-steps",
            f"at most {MAX_MAP_POINTS:,} orientations (tilt x azimuth x roll steps)",
            points,
            message=f"{points:,} orientations would take about {points * 40e-6:.3g} s and "
            f"{points * 3e-3 / 1e3:.3g} GB; at most {MAX_MAP_POINTS:,} (fewer --tilt-steps, "
            "--azimuth-steps or --roll-deg)",
        )
    camera = config.task.camera_axis if config.task is not None else DEFAULT_CAMERA_AXIS
    bar = Bar("workspace", "pt", args.quiet)
    try:
        ws = workspace_map(
            Model(config.robot),
            tilt_max=np.radians(args.tilt_max_deg),
            tilt_steps=args.tilt_steps,
            azimuth_steps=args.azimuth_steps,
            rolls=np.radians(args.roll_deg),
            camera_axis=camera,
            torque_limits=config.limits.torque,
            progress=bar,
        )
    finally:
        bar.close()
    name = Path(args.config).name
    with output_folder(args.out) as out:
        atomic_write_text(out.path / "workspace.csv", workspace_csv(ws))
        for quantity in ws.quantities:
            plotting.plot_workspace(ws, quantity, out.path / f"{quantity.value}.png", name)
    print(ws.summary(args.config, args.tilt_max_deg, args.roll_deg))
    _wrote(out.files)
    return EXIT_OK


def cmd_simulate(args) -> int:
    from .reports import simulate_summary
    from .simulation import simulate

    config = load_config(args.config, require_motion=args.trajectory is None)
    quiet, started = args.quiet, time.perf_counter()
    bar = Bar("simulate", "period", quiet, delay=1.0)

    def progress(done: int, total: int) -> None:  # only for runs longer than a second
        bar(done, total)
        if bar.off and not quiet and time.perf_counter() - started > 1.0:
            print(f"agile-wrist: simulated {done} / {total} control periods", file=sys.stderr)

    try:
        result = simulate(config, args.trajectory, progress=progress)
    finally:
        bar.close()
    columns, rows = result.table()
    with output_folder(args.out) as out:
        atomic_write_text(out.path / "simulation.csv", csv_text(columns, rows))
        summary = result.to_json()
        summary["config"] = str(args.config)
        atomic_write_text(out.path / "simulation.json", _json(summary))
        if not args.no_plots:
            from . import plotting

            plotting.plot_simulation(
                result, out.path, Path(args.config).name, config.simulate.max_pointing_error
            )
    print(simulate_summary(result))
    _wrote(out.files)
    if not result.ok:
        print(f"agile-wrist: {result.status.value}: {result.message}", file=sys.stderr)
        return EXIT_INFEASIBLE
    return EXIT_OK


def cmd_track(args) -> int:
    from .reports import track_summary
    from .tracker import track

    config = load_config(args.config, require_task=True)
    if config.task.objective.value != "min_tracking":
        raise ConfigError(
            "task.objective",
            "min_tracking (agile-wrist track follows a moving task.target)",
            config.task.objective.value,
        )
    quiet, started = args.quiet, time.perf_counter()
    bar = Bar("track: re-plans", "plan", quiet, delay=1.0)

    def progress(done: int, total: int) -> None:  # only for runs longer than a second
        bar(done, total)
        if bar.off and not quiet and time.perf_counter() - started > 1.0 and done % 50 == 0:
            print(f"agile-wrist: re-planned {done} / {total} times", file=sys.stderr)

    try:
        result = track(config, progress=progress)
    finally:
        bar.close()
    columns, rows = result.table()
    summary = result.to_json()
    summary["config"] = str(args.config)
    with output_folder(args.out) as out:
        atomic_write_text(out.path / "track.csv", csv_text(columns, rows))
        atomic_write_text(out.path / "track.json", _json(summary))
        if not args.no_plots:
            from . import plotting

            plotting.plot_track(result, out.path, Path(args.config).name, config.limits.torque)
    print(track_summary(result))
    _wrote(out.files)
    if not result.ok:
        print(f"agile-wrist: {result.message}", file=sys.stderr)
        return EXIT_INFEASIBLE
    return EXIT_OK


def cmd_sweep(args) -> int:
    from .sweeps import sweep

    quiet, last = args.quiet, [0.0]
    bar = Bar("sweep", "case", quiet)

    def progress(done: int, failed: int, total: int, elapsed: float) -> None:
        bar(done, total)
        if bar.bar is not None:
            bar.bar.set_postfix(failed=failed, refresh=False)
        now = time.perf_counter()
        if quiet or not bar.off or (now - last[0] < 1.0 and done < total):
            return
        last[0] = now
        rate = done / elapsed if elapsed > 0 else 0.0
        eta = (total - done) / rate if rate > 0 else float("inf")
        print(
            f"agile-wrist: sweep {done} / {total} done, {failed} failed, {rate:.3g} cases/s, "
            f"ETA {eta:.0f} s",
            file=sys.stderr,
            flush=True,
        )

    try:
        result = sweep(
            args.sweep,
            args.out,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            progress=progress,
        )
    finally:
        bar.close()
    written = [Path(args.out) / "sweep.db", Path(args.out) / "sweep.csv"]
    if result.rows:
        from . import plotting
        from .sweeps import plot_file_name

        for i, plot in enumerate(result.spec.plots):
            written.append(Path(args.out) / plot_file_name(i, plot))
            plotting.plot_sweep(result.rows, plot, result.fronts.get(i), written[-1])
    print(result.summary())
    _wrote(written)
    if result.interrupted:
        print(
            f"agile-wrist: interrupted: {len(result.rows)} of {result.total} cases kept in "
            f"{Path(args.out) / 'sweep.db'}; --resume runs the rest",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    return EXIT_OK


def cmd_export(args) -> int:
    from .config import DEFAULT_CAMERA_AXIS
    from .publish import atomic_file
    from .tools.mujoco import mjcf

    out = check_path(args.mjcf, "--mjcf")
    if out.suffix.lower() != ".xml" or not out.stem:
        raise ConfigError("--mjcf", "a FILE.xml path", str(out))
    config = load_config(args.config)
    robot, motors = (
        (config.plant_robot, config.plant_motors) if args.plant else (config.robot, config.motors)
    )
    camera = config.task.camera_axis if config.task is not None else DEFAULT_CAMERA_AXIS
    text = mjcf(
        robot,
        config.limits,
        motors if motors.any else None,
        timestep=config.simulate.step,
        camera_axis=camera,
        name=Path(args.config).stem,
    )
    if out.is_dir():
        raise ConfigError("--mjcf", "a file path", str(out), message=f"{out} is a folder")
    _make_parent(out, "--mjcf")
    try:
        with atomic_file(out) as tmp:
            tmp.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise ConfigError(
            "--mjcf",
            "a file that can be written",
            str(out),
            message=f"cannot write {out} ({exc.strerror})",
        ) from None
    print(
        f"wrote {out}: the {'plant' if args.plant else 'robot'} of {args.config} as MJCF "
        "(leg A in the tree, legs B and C closed by connect equalities; joint angle 0 is the "
        "home pose); load it with mujoco.MjModel.from_xml_path"
    )
    return EXIT_OK


def _int_at_least(low: int, high: int = 1_000_000):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text[:40]!r}") from None
        if value < low or value > high:
            raise argparse.ArgumentTypeError(
                f"expected an integer from {low} to {high:,}, got {value}"
            )
        return value

    return parse


def _angle_deg(text: str) -> float:
    value = _finite(text)
    if abs(value) > 360:
        raise argparse.ArgumentTypeError(f"expected an angle within +-360 deg, got {value:g}")
    return value


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not np.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _tilt(text: str) -> float:
    value = _finite(text)
    if not 0 < value <= 180:
        raise argparse.ArgumentTypeError(f"expected a tilt in (0, 180] degrees, got {value:g}")
    return value


def _make_parent(path: Path, option: str) -> None:
    try:
        path.absolute().parent.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=path.absolute().parent, prefix=".probe-")
        probe.close()
    except OSError as exc:
        raise ConfigError(
            option,
            "a place that can be written",
            str(path),
            message=f"cannot write {path} ({exc.strerror})",
        ) from None


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels, got {text!r}") from None
    if w < 64 or h < 64 or w > 8192 or h > 8192:
        raise argparse.ArgumentTypeError(f"between 64x64 and 8192x8192 pixels, got {text!r}")
    return w, h


def cmd_animate(args) -> int:
    from . import plotting
    from .tools import frames_at, poses

    out = check_path(args.out)
    if out.suffix.lower() not in (".gif", ".mp4", ".png") or not out.stem:
        raise ConfigError("--out", "a .gif, .mp4 or .png file", str(out))
    if out.is_dir():
        raise ConfigError("--out", "a file path", str(out), message=f"{out} is a folder")
    if args.frames > MAX_FRAMES:
        raise ConfigError("--frames", f"at most {MAX_FRAMES:,} frames", args.frames)
    config = load_config(args.config)
    model = Model(config.robot)
    still = out.suffix.lower() == ".png"
    times, alpha = poses(
        config,
        pose=None if args.pose_deg is None else np.radians(args.pose_deg),
        trajectory=args.trajectory,
        frames=1 if still else args.frames,
    )
    frames = frames_at(model, config, times, alpha)
    _make_parent(out, "--out")
    title = Path(args.config).name
    if still:
        plotting.draw_pose(frames, config.robot.radius, out, args.size, title)
    else:
        bar = Bar("animate", "frame", args.quiet)
        try:
            plotting.animate(
                frames, config.robot.radius, out, args.fps, args.size, title, progress=bar
            )
        except RuntimeError as exc:
            raise ConfigError(
                "--out", "a format this machine can write", str(out), message=str(exc)
            ) from None
        finally:
            bar.close()
    print(f"wrote {out} ({len(frames)} frame(s), {args.size[0]}x{args.size[1]} px)")
    return EXIT_OK


class _Help(argparse.RawDescriptionHelpFormatter):
    """Help with each option's default, where it has one (not for flags or required options)."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if default in (None, False, argparse.SUPPRESS) or "%(default)" in text or action.required:
            return text
        if isinstance(default, (list, tuple)):
            default = " ".join(str(x) for x in default)
        return f"{text} (default: {default})"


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
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    original_add = sub.add_parser

    def add_parser(name, **kwargs):  # every option's default shown in its help
        kwargs.setdefault("formatter_class", _Help)
        return original_add(name, **kwargs)

    sub.add_parser = add_parser
    p = sub.add_parser(
        "torques",
        help="motor torques for the config's prescribed motion",
        description="Evaluate the config's `motion` with the inverse dynamic "
        "model and write DIR/torques.csv and plots.",
    )
    p.add_argument("config", help="YAML config with `robot` and `motion` sections")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--no-plots", action="store_true", help="write the CSV only")
    p.set_defaults(run=cmd_torques)
    p = sub.add_parser(
        "optimize",
        help="minimum-time / -torque / -energy reorientation (Ipopt)",
        description="Solve the config's `task` under its `limits` and write "
        "DIR/trajectory.csv, DIR/solution.json and plots.",
    )
    p.add_argument("config", help="YAML config with `robot` and `task` (and `limits`, `solver`)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--no-plots", action="store_true", help="write the CSV and JSON only")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress messages or bars")
    p.set_defaults(run=cmd_optimize)
    p = sub.add_parser(
        "report",
        help="can these motors drive this motion? (exit 0 yes, 1 no)",
        description="Check the config's `motion`, or a trajectory CSV, against the motors of "
        "`limits` and `motors`; write DIR/report.html and DIR/report.json.",
    )
    p.add_argument("config", help="YAML config with `robot` (and `limits`, `motors`, `motion`)")
    p.add_argument("--trajectory", metavar="CSV", help="a trajectory file (t, alpha1..3, ...)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument(
        "--refine",
        type=_int_at_least(1),
        default=DEFAULT_REFINE,
        metavar="F",
        help=f"instants checked per sample interval (default {DEFAULT_REFINE}; 1: the samples "
        "only)",
    )
    p.add_argument("--pdf", action="store_true", help="also write DIR/report.pdf")
    p.add_argument("--no-plots", action="store_true", help="no figures in the report")
    p.set_defaults(run=cmd_report)
    p = sub.add_parser(
        "simulate",
        help="closed loop: does the plant as built follow the motion? (exit 0 yes, 1 no)",
        description="Drive the plant of the `simulate` section (the robot and motors as "
        "built) along the config's `motion` or a trajectory file, with its controller at "
        "its rate; write DIR/simulation.csv, DIR/simulation.json and plots.",
    )
    p.add_argument("config", help="YAML config with `robot`, `simulate` (and `motion`)")
    p.add_argument("--trajectory", metavar="CSV", help="a trajectory file to follow")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--no-plots", action="store_true", help="write the CSV and JSON only")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress messages or bars")
    p.set_defaults(run=cmd_simulate)
    p = sub.add_parser(
        "track",
        help="receding-horizon tracking of a moving target on the simulated plant",
        description="Keep the camera on task.target (objective: min_tracking), re-planning "
        "every tracking.interval over tracking.horizon nodes, on the plant and controller of "
        "the `simulate` section; write DIR/track.csv, DIR/track.json and plots.",
    )
    p.add_argument("config", help="YAML config with `robot`, `task` (min_tracking), `tracking`")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--no-plots", action="store_true", help="write the CSV and JSON only")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress messages or bars")
    p.set_defaults(run=cmd_track)
    p = sub.add_parser(
        "sweep",
        help="design sweeps: every case of a sweep file, on a local or your Dask cluster",
        description="Run the base config of SWEEP.yaml with the varied keys set, case by "
        "case, on Dask; write DIR/sweep.db (SQLite, as cases finish), DIR/sweep.csv, plots.",
    )
    p.add_argument("sweep", help="YAML sweep file (base, run, vary, sample, plots)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument(
        "--workers",
        type=_int_at_least(1),
        metavar="N",
        help="local worker processes (default: one per core)",
    )
    p.add_argument(
        "--scheduler", metavar="ADDRESS", help="a running Dask scheduler, e.g. tcp://host:8786"
    )
    p.add_argument("--resume", action="store_true", help="skip the cases already in sweep.db")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress messages or bars")
    p.set_defaults(run=cmd_sweep)
    p = sub.add_parser(
        "export",
        help="the robot as a MuJoCo model (MJCF)",
        description="Write the robot as MJCF: leg A in the tree up to the platform, legs B "
        "and C closed by connect equalities, motors on the phi10 joints.",
    )
    p.add_argument("config", help="YAML config with a `robot` section")
    p.add_argument("--mjcf", required=True, metavar="FILE.xml", help="the MJCF file to write")
    p.add_argument(
        "--plant", action="store_true", help="export simulate.plant (the robot as built)"
    )
    p.set_defaults(run=cmd_export)
    p = sub.add_parser(
        "codegen",
        help="the inverse dynamics as a self-contained C file (feed-forward of a controller)",
        description="Write DIR/inverse_dynamics.c and DIR/inverse_dynamics.h: the robot's "
        "inverse dynamics in CasADi's calling convention, plus inverse_dynamics_batch().",
    )
    p.add_argument("config", help="YAML config with a `robot` section")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.set_defaults(run=cmd_codegen)

    p = sub.add_parser(
        "fk",
        help="forward kinematics: every platform orientation for three motor angles",
        description="Print every assembly mode (up to eight), "
        "the one reached from the home pose first.",
    )
    p.add_argument("config", help="YAML config with a `robot` section")
    group = p.add_mutually_exclusive_group(required=True)
    group.add_argument(
        "--motors", nargs=3, type=_finite, metavar=("A", "B", "C"), help="motor angles phi10 [rad]"
    )
    group.add_argument(
        "--motors-deg",
        nargs=3,
        type=_finite,
        metavar=("A", "B", "C"),
        help="motor angles phi10 [deg]",
    )
    p.add_argument("--json", action="store_true", help="a JSON list of solutions")
    p.set_defaults(run=cmd_fk)

    p = sub.add_parser(
        "workspace",
        help="workspace and singularity maps over a tilt cone",
        description="Conditioning, serial/parallel singularities, holding "
        "torque and (with limits.torque) the acceleration from rest, over "
        "camera-axis tilt, azimuth and roll; DIR/workspace.csv and polar maps.",
    )
    p.add_argument("config", help="YAML config with a `robot` section")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument(
        "--tilt-max-deg",
        type=_tilt,
        default=60.0,
        help="largest tilt of the camera axis from the base z axis [deg]",
    )
    p.add_argument(
        "--tilt-steps", type=_int_at_least(2), default=13, help="tilts from 0 to the largest"
    )
    p.add_argument(
        "--azimuth-steps", type=_int_at_least(3), default=36, help="azimuths around the circle"
    )
    p.add_argument(
        "--roll-deg",
        type=_angle_deg,
        nargs="+",
        default=[-30.0, 0.0, 30.0],
        help="rolls about the camera axis, one map each [deg]",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=cmd_workspace)

    p = sub.add_parser(
        "animate",
        help="draw the wrist at a pose or animate a motion",
        description="A 3-D drawing (.png) at --pose-deg, or an animation "
        "(.gif, or .mp4 with ffmpeg) of --trajectory or the config's motion.",
    )
    p.add_argument("config", help="YAML config with a `robot` section")
    p.add_argument("--out", required=True, metavar="FILE", help="FILE.gif, FILE.mp4 or FILE.png")
    p.add_argument("--trajectory", metavar="CSV", help="a trajectory file to animate")
    p.add_argument(
        "--pose-deg",
        type=_finite,
        nargs=3,
        metavar=("A1", "A2", "A3"),
        help="one pose to draw: Euler angles alpha1..3 [deg]",
    )
    p.add_argument(
        "--frames", type=_int_at_least(1), default=60, help="frames, evenly spread over the motion"
    )
    p.add_argument(
        "--fps", type=_int_at_least(1, 240), default=20, help="frames per second of the animation"
    )
    p.add_argument(
        "--size", type=_size, default="640x480", metavar="WxH", help="picture size [pixels]"
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=cmd_animate)
    return parser


def _terminate(signum, frame):  # SIGTERM unwinds like Ctrl-C: temporary outputs are removed
    raise SystemExit(EXIT_TERMINATED)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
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
            return args.run(args)
    except ConfigError as exc:
        print(f"agile-wrist: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MotionError as exc:
        print(f"agile-wrist: cannot follow the motion: {exc}", file=sys.stderr)
        return EXIT_INFEASIBLE
    except AgileWristError as exc:
        print(f"agile-wrist: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("agile-wrist: interrupted; nothing was written", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
