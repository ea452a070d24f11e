"""Command line: `agile-wrist torques CONFIG --out DIR` (SPEC.md section 6).

Only wiring: read the config, run the model, write the files, choose the exit code
(0 success, 1 the robot cannot do it, 2 bad input).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from . import __version__
from .config import LEG_NAMES, load_config
from .errors import AgileWristError, ConfigError, MotionError
from .model import Model
from .motion import sample_motion
from .results import atomic_write_text, default_mode, rms, trajectory_csv

EXIT_OK, EXIT_INFEASIBLE, EXIT_BAD_INPUT = 0, 1, 2
# Below this inverse condition number the torques are amplified tenfold or more against a
# well-conditioned pose (the paper's wrist is 0.43 at home): worth a warning.
NEAR_SINGULAR = 0.05
log = logging.getLogger("agile_wrist")


def _prepare_out(out: Path) -> Path:
    """A fresh temporary folder beside `out`; its files move into `out` at the end."""
    if out.exists() and not out.is_dir():
        raise ConfigError(
            "--out", "a folder", str(out), message=f"{out} exists and is not a folder"
        )
    parent = out.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=parent))
        tmp.chmod(default_mode(directory=True))
        return tmp
    except OSError as exc:
        raise ConfigError(
            "--out",
            "a folder that can be created",
            str(out),
            message=f"cannot create {out} ({exc.strerror})",
        ) from None


def _publish(tmp: Path, out: Path) -> list[Path]:
    """Move every file of `tmp` into `out` (renames: each file appears whole or not at all)."""
    names = sorted(p.name for p in tmp.iterdir())
    if not out.exists():
        os.rename(tmp, out)
    else:
        for name in names:
            os.replace(tmp / name, out / name)
        tmp.rmdir()
    return [out / n for n in names]


def _with_output(out: Path, work: Callable[[Path], None]) -> list[Path]:
    tmp = _prepare_out(out)
    try:
        work(tmp)
        return _publish(tmp, out)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def _summary(traj, source: str, elapsed: float) -> str:
    t = traj.t
    peak_i = np.argmax(np.abs(traj.tau), axis=0)
    tau_rms = rms(t, traj.tau)
    speed = np.abs(traj.motor_speed)
    lines = [
        f"agile-wrist torques: {source}: {t.size} samples, t = {t[0]:g} .. {t[-1]:g} s "
        f"(model evaluated in {elapsed * 1e3:.1f} ms)",
        "",
        f"{'motor':<6}{'peak |m10| [N m]':>18}{'at t [s]':>10}{'RMS m10 [N m]':>15}"
        f"{'peak |w10| [rad/s]':>20}",
    ]
    for i, leg in enumerate(LEG_NAMES):
        lines.append(
            f"{leg:<6}{abs(traj.tau[peak_i[i], i]):>18.6g}{t[peak_i[i]]:>10.4g}"
            f"{tau_rms[i]:>15.6g}{speed[:, i].max():>20.6g}"
        )
    j = int(np.argmin(traj.conditioning))
    lines += [
        "",
        f"closure residual (eq. 5): max {traj.closure.max():.2g}; "
        f"wrist conditioning: min {traj.conditioning[j]:.3g} at t = {t[j]:.4g} s",
    ]
    return "\n".join(lines)


def cmd_torques(args) -> int:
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
    if not np.all(np.isfinite(traj.table())):
        raise MotionError("the model returned non-finite values; nothing was written")

    def write(folder: Path) -> None:
        atomic_write_text(folder / "torques.csv", trajectory_csv(traj))
        if not args.no_plots:
            from . import plotting

            title = Path(args.config).name
            plotting.plot_torques(
                traj, folder / "torques.png", f"Motor torques - {title}", config.limits.torque
            )
            plotting.plot_speeds(traj, folder / "speeds.png", f"Motor speeds - {title}")
            plotting.plot_joints(traj, folder / "joints.png", f"Joint angles - {title}")

    written = _with_output(Path(args.out), write)
    print(_summary(traj, args.config, elapsed))
    j = int(np.argmin(traj.conditioning))
    if traj.conditioning[j] < NEAR_SINGULAR:
        print(
            f"agile-wrist: warning: the motion comes near a singularity (inverse condition "
            f"number {traj.conditioning[j]:.3g} < {NEAR_SINGULAR} at t = {traj.t[j]:.4g} s); "
            "the torques there are sensitive to the pose",
            file=sys.stderr,
        )
    print("wrote " + ", ".join(str(p) for p in written))
    return EXIT_OK


def _optimize_summary(result) -> str:
    lines = [f"status: {result.status.value}: {result.message}"]
    if result.trajectory is not None:
        traj = result.trajectory
        lines.append(
            f"solve {result.solve_time_s:.3g} s (+ build {result.build_time_s:.3g} s), "
            f"{result.iterations} Ipopt iterations, {result.refinements} refinement(s), "
            f"{traj.t.size} rows re-checked"
        )
        lines.append("")
        lines.append(
            f"{'motor':<6}{'peak |m10| [N m]':>18}{'RMS m10 [N m]':>15}{'peak |w10| [rad/s]':>20}"
        )
        tau_rms = rms(traj.t, traj.tau)
        for i, leg in enumerate(LEG_NAMES):
            lines.append(
                f"{leg:<6}{np.abs(traj.tau[:, i]).max():>18.6g}{tau_rms[i]:>15.6g}"
                f"{np.abs(traj.motor_speed[:, i]).max():>20.6g}"
            )
        binding = result.binding()
        if binding:
            lines.append("")
            lines.append(
                "binding limits: "
                + ", ".join(
                    f"{b['label']} ({100 * b['time_share_at_limit']:.0f} % of the time)"
                    for b in binding
                )
            )
    return "\n".join(lines)


def cmd_optimize(args) -> int:
    from .optimize import optimize

    config = load_config(args.config, require_task=True)
    model = Model(config.robot)
    quiet = args.quiet

    def progress(message: str) -> None:
        if not quiet:
            print(f"agile-wrist: {message}", file=sys.stderr, flush=True)

    result = optimize(model, config, progress=progress)
    solution = result.to_json()
    solution["config"] = str(args.config)

    def write(folder: Path) -> None:
        atomic_write_text(
            folder / "solution.json", json.dumps(solution, indent=2, allow_nan=False) + "\n"
        )
        if result.trajectory is None:
            return
        atomic_write_text(folder / "trajectory.csv", trajectory_csv(result.trajectory))
        if not args.no_plots:
            from . import plotting

            title = Path(args.config).name
            traj = result.trajectory
            plotting.plot_torques(
                traj, folder / "torques.png", f"Motor torques - {title}", config.limits.torque
            )
            plotting.plot_speeds(
                traj, folder / "speeds.png", f"Motor speeds - {title}", config.limits.speed
            )
            plotting.plot_motion(
                traj, _camera_path(model, config, traj), folder / "motion.png", f"Motion - {title}"
            )
            plotting.plot_usage(traj, result.usage, folder / "limits.png", f"Limits - {title}")

    written = _with_output(Path(args.out), write)
    print(_optimize_summary(result))
    print("wrote " + ", ".join(str(p) for p in written))
    if not result.ok:
        print(f"agile-wrist: no solution: {result.message}", file=sys.stderr)
        return EXIT_INFEASIBLE
    return EXIT_OK


def _report_summary(data) -> str:
    lines = [data.verdict(), ""]
    lines.append(
        f"{'motor':<6}{'peak |torque|':>15}{'limit':>10}{'RMS':>12}{'rating':>10}"
        f"{'peak |speed|':>14}{'limit':>10}  verdict"
    )
    for m in data.motors:

        def f(x):
            return "-" if x is None else f"{x:.4g}"

        lines.append(
            f"{m.name:<6}{m.peak_torque:>15.4g}{f(m.torque_limit):>10}"
            f"{m.rms_torque:>12.4g}{f(m.rated_torque):>10}{m.peak_speed:>14.4g}"
            f"{f(m.speed_limit):>10}  {'ok' if m.feasible else 'FAIL'}"
        )
    lines.append(f"torques: {data.torque_basis}; {data.t.size} instants checked")
    return "\n".join(lines)


def cmd_report(args) -> int:
    from .motion import refine_table
    from .report import ReportData, build_report, report_html
    from .results import read_motion_csv

    config = load_config(args.config, require_motion=args.trajectory is None)
    if args.trajectory is not None:
        table = read_motion_csv(Path(args.trajectory))
        motion = refine_table(table, args.refine)
        source = {
            "config": str(args.config),
            "trajectory": str(args.trajectory),
            "rows": int(table.t.size),
            "refine": args.refine,
        }
    else:
        motion = sample_motion(config.motion, refine=args.refine)
        source = {
            "config": str(args.config),
            "motion": config.motion.law.value,
            "refine": args.refine,
        }
    model = Model(config.robot)
    try:
        traj = model.evaluate(
            motion.t, motion.alpha, motion.dalpha, motion.ddalpha, min_conditioning=0.0
        )
        data = build_report(traj, config.limits, config.motors, source)
    except MotionError as exc:
        data = ReportData(
            source,
            np.zeros(0),
            [],
            "",
            np.zeros(0),
            config.limits.min_conditioning,
            [],
            0.0,
            reason=str(exc),
        )
    summary = data.to_json()

    def write(folder: Path) -> None:
        atomic_write_text(
            folder / "report.json", json.dumps(summary, indent=2, allow_nan=False) + "\n"
        )
        figures = []
        if data.reason is None and not args.no_plots:
            from . import plotting

            figs = plotting.report_figures(data)
            if args.pdf:
                plotting.write_pdf(figs, folder / "report.pdf")
            figures = plotting.render_png(figs)
        atomic_write_text(
            folder / "report.html",
            report_html(data, figures, Path(args.trajectory or args.config).name),
        )

    written = _with_output(Path(args.out), write)
    if data.reason is None:
        print(_report_summary(data))
    print("wrote " + ", ".join(str(p) for p in written))
    if not data.feasible:
        print(f"agile-wrist: not feasible: {'; '.join(data.reasons())}", file=sys.stderr)
        return EXIT_INFEASIBLE
    return EXIT_OK


def cmd_codegen(args) -> int:
    from .compiled import generate_c

    config = load_config(args.config)
    f = Model(config.robot).inverse_dynamics_function()
    code, header = generate_c([f], "inverse_dynamics")

    def write(folder: Path) -> None:
        atomic_write_text(folder / "inverse_dynamics.c", code)
        atomic_write_text(folder / "inverse_dynamics.h", header)

    written = _with_output(Path(args.out), write)
    print(
        f"inverse dynamics of {args.config} as C: {f.n_instructions()} instructions; "
        "build with `cc -O3 -fPIC -shared inverse_dynamics.c -o libinverse_dynamics.so -lm`, "
        "load with casadi.external('inverse_dynamics', path) or call "
        "inverse_dynamics_batch() from C"
    )
    print("wrote " + ", ".join(str(p) for p in written))
    return EXIT_OK


def cmd_fk(args) -> int:
    from .fk import ForwardKinematics

    config = load_config(args.config)
    motors = np.radians(args.motors_deg) if args.motors_deg else np.asarray(args.motors, float)
    model = Model(config.robot)
    solutions = ForwardKinematics(model).solve_all(motors)
    if args.json:
        print(json.dumps([s.to_json() for s in solutions], indent=2))
    else:
        print(
            f"forward kinematics for motor angles {np.degrees(motors).round(6).tolist()} deg: "
            f"{len(solutions)} assembly mode(s)"
        )
        print(f"{'#':>2}  {'alpha1..3 [deg]':<36}{'elbows A B C':<14}{'residual':>10}")
        for i, sol in enumerate(solutions):
            euler = ", ".join(f"{x:9.4f}" for x in np.degrees(sol.euler))
            tag = "  (home assembly)" if sol.home else ""
            elbows = " ".join(f"{e:+d}" for e in sol.elbows)
            print(f"{i:>2}  {euler:<36}{elbows:<14}{sol.residual:>10.1e}{tag}")
    return EXIT_OK if solutions else EXIT_INFEASIBLE


def cmd_workspace(args) -> int:
    from . import plotting
    from .workspace import workspace_csv, workspace_map

    config = load_config(args.config)
    model = Model(config.robot)
    camera = config.task.camera_axis if config.task is not None else (0.0, 0.0, 1.0)
    ws = workspace_map(
        model,
        tilt_max=np.radians(args.tilt_max_deg),
        tilt_steps=args.tilt_steps,
        azimuth_steps=args.azimuth_steps,
        rolls=np.radians(args.roll_deg),
        camera_axis=camera,
        torque_limits=config.limits.torque,
    )
    name = Path(args.config).name

    def write(folder: Path) -> None:
        atomic_write_text(folder / "workspace.csv", workspace_csv(ws))
        plotting.plot_workspace(
            ws,
            "conditioning",
            folder / "conditioning.png",
            "inverse condition number of K",
            f"Conditioning (x: serial, +: parallel singularity) - {name}",
        )
        plotting.plot_workspace(
            ws,
            "serial",
            folder / "serial.png",
            "min over legs of |z1 . (z2 x z3)|",
            f"Serial measure (0: a leg folded or stretched flat) - {name}",
        )
        plotting.plot_workspace(
            ws,
            "static_torque",
            folder / "static_torque.png",
            "largest motor torque at rest [N m]",
            f"Torque to hold the pose against gravity - {name}",
        )
        if ws.max_acceleration is not None:
            plotting.plot_workspace(
                ws,
                "max_acceleration",
                folder / "max_acceleration.png",
                "angular acceleration available in every direction [rad/s^2]",
                f"Acceleration from rest - {name}",
            )

    written = _with_output(Path(args.out), write)
    kinds = ws.kind()
    print(
        f"workspace of {args.config}: {kinds.size} orientations (tilt 0..{args.tilt_max_deg} "
        f"deg, rolls {args.roll_deg} deg): {int(ws.reachable.sum())} reachable, "
        f"{int((kinds == 'serial').sum())} serial and {int((kinds == 'parallel').sum())} "
        f"parallel singular; conditioning {ws.conditioning[ws.reachable].min():.3g} .. "
        f"{ws.conditioning.max():.3g}"
    )
    print("wrote " + ", ".join(str(p) for p in written))
    return EXIT_OK


def _int_at_least(low: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {value}")
        return value

    return parse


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


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels, got {text!r}") from None
    if w < 64 or h < 64:
        raise argparse.ArgumentTypeError(f"at least 64x64 pixels, got {text!r}")
    return w, h


def cmd_animate(args) -> int:
    from . import plotting
    from .results import read_motion_csv

    out = Path(args.out)
    if out.suffix.lower() not in (".gif", ".mp4", ".png"):
        raise ConfigError("--out", "a .gif, .mp4 or .png file", str(out))
    config = load_config(args.config)
    model = Model(config.robot)
    if args.pose_deg is not None:
        times, alpha = np.zeros(1), np.radians([args.pose_deg])
    elif args.trajectory is not None:
        table = read_motion_csv(Path(args.trajectory))
        times, alpha = table.t, table.alpha
    elif config.motion is not None:
        motion = sample_motion(config.motion)
        times, alpha = motion.t, motion.alpha
    else:
        raise ConfigError(
            "motion",
            "--pose-deg, --trajectory or a motion section",
            None,
            message="nothing to draw: give --pose-deg, --trajectory or a `motion` section",
        )
    if out.suffix.lower() == ".png":
        times, alpha = times[:1], alpha[:1]
    else:
        pick = np.unique(
            np.linspace(0, times.size - 1, min(args.frames, times.size)).round().astype(int)
        )
        times, alpha = times[pick], alpha[pick]
    model.evaluate(
        times, alpha, np.zeros_like(alpha), np.zeros_like(alpha), min_conditioning=0.0
    )  # raises for unreachable poses
    axes = model.joint_axes(alpha)
    camera_axis = config.task.camera_axis if config.task is not None else (0.0, 0.0, 1.0)
    cams = np.asarray(
        model.state_function(camera_axis).map(times.size)(alpha.T, np.zeros((3, times.size)))[3],
        float,
    ).T
    frames = [
        ([tuple(axes[i, leg]) for leg in range(3)], cams[i], float(times[i]))
        for i in range(times.size)
    ]
    out.absolute().parent.mkdir(parents=True, exist_ok=True)
    title = Path(args.config).name
    if out.suffix.lower() == ".png":
        plotting.draw_pose(frames, config.robot.radius, out, args.size, title)
    else:
        try:
            plotting.animate(frames, config.robot.radius, out, args.fps, args.size, title)
        except RuntimeError as exc:
            raise ConfigError(
                "--out", "a format this machine can write", str(out), message=str(exc)
            ) from None
    print(f"wrote {out} ({len(frames)} frame(s), {args.size[0]}x{args.size[1]} px)")
    return EXIT_OK


def _camera_path(model, config, traj):
    f = model.state_function(config.task.camera_axis).map(traj.t.size)
    return np.asarray(f(traj.alpha.T, traj.dalpha.T)[3], float).T


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="agile-wrist",
        description="Inverse dynamics of spherical parallel wrists (Agile Wrist / Agile Eye), "
        "after S. Staicu's recursive matrix method.",
    )
    parser.add_argument("--version", action="version", version=f"agile-wrist {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress to stderr")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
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
    p.add_argument("-q", "--quiet", action="store_true", help="no progress messages")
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
        default=4,
        metavar="F",
        help="instants checked per sample interval (default 4; 1: the samples only)",
    )
    p.add_argument("--pdf", action="store_true", help="also write DIR/report.pdf")
    p.add_argument("--no-plots", action="store_true", help="no figures in the report")
    p.set_defaults(run=cmd_report)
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
    p.add_argument("--tilt-max-deg", type=_tilt, default=60.0)
    p.add_argument("--tilt-steps", type=_int_at_least(2), default=13)
    p.add_argument("--azimuth-steps", type=_int_at_least(3), default=36)
    p.add_argument("--roll-deg", type=_finite, nargs="+", default=[-30.0, 0.0, 30.0])
    p.set_defaults(run=cmd_workspace)

    p = sub.add_parser(
        "animate",
        help="draw the wrist at a pose or animate a motion",
        description="A 3-D drawing (.png) at --pose-deg, or an animation "
        "(.gif, or .mp4 with ffmpeg) of --trajectory or the config's motion.",
    )
    p.add_argument("config", help="YAML config with a `robot` section")
    p.add_argument("--out", required=True, metavar="FILE", help="FILE.gif, FILE.mp4 or FILE.png")
    p.add_argument("--trajectory", metavar="CSV")
    p.add_argument("--pose-deg", type=_finite, nargs=3, metavar=("A1", "A2", "A3"))
    p.add_argument("--frames", type=_int_at_least(1), default=60)
    p.add_argument("--fps", type=_int_at_least(1), default=20)
    p.add_argument("--size", type=_size, default=(640, 480), metavar="WxH")
    p.set_defaults(run=cmd_animate)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING, format="%(name)s: %(message)s"
    )
    try:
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


if __name__ == "__main__":
    sys.exit(main())
