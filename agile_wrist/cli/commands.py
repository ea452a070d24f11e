"""The commands: each one's words for the parser, and the handler (handlers.py) that turns
its arguments into a call of its use case. Shared options (`--out`, `-q`, `--no-plots`) are
declared in main.py, once."""

from __future__ import annotations

from ..reports import DEFAULT_REFINE
from ..usecases import workspace
from . import handlers
from .handlers import Command
from .progress import after_a_second, each_second
from .types import angle_deg, finite, int_at_least, size, tilt

_CONFIG = "YAML config with a `robot` section"
_TRAJECTORY = (("--trajectory",), {"metavar": "CSV", "help": "a trajectory file to follow"})


def _motor_angles(flag: str, unit: str):
    help_ = f"motor angles phi10 [{unit}]"
    return ((flag,), {"nargs": 3, "type": finite, "metavar": ("A", "B", "C"), "help": help_})


COMMANDS = (
    Command(
        "torques",
        "motor torques for the config's prescribed motion",
        "Evaluate the config's `motion` with the inverse dynamic model and write "
        "DIR/torques.csv and plots.",
        ("config", "YAML config with `robot` and `motion` sections"),
        handlers.run_torques,
        plots=True,
    ),
    Command(
        "optimize",
        "minimum-time / -torque / -energy reorientation (Ipopt)",
        "Solve the config's `task` under its `limits` and write DIR/trajectory.csv, "
        "DIR/solution.json and plots.",
        ("config", "YAML config with `robot` and `task` (and `limits`, `solver`)"),
        handlers.run_optimize,
        plots=True,
        progress={"desc": "optimize: solves", "unit": "solve", "notes": True},
    ),
    Command(
        "report",
        "can these motors drive this motion? (exit 0 yes, 1 no)",
        "Check the config's `motion`, or a trajectory CSV, against the motors of `limits` and "
        "`motors`; write DIR/report.html and DIR/report.json.",
        ("config", "YAML config with `robot` (and `limits`, `motors`, `motion`)"),
        handlers.run_report,
        options=(
            (("--trajectory",), {"metavar": "CSV", "help": "a trajectory file (t, alpha1..3)"}),
            (
                ("--refine",),
                {
                    "type": int_at_least(1),
                    "default": DEFAULT_REFINE,
                    "metavar": "F",
                    "help": "instants checked per sample interval (1: the samples only)",
                },
            ),
            (("--pdf",), {"action": "store_true", "help": "also write DIR/report.pdf"}),
        ),
        plots=True,
    ),
    Command(
        "simulate",
        "closed loop: does the plant as built follow the motion? (exit 0 yes, 1 no)",
        "Drive the plant of the `simulate` section (the robot and motors as built) along the "
        "config's `motion` or a trajectory file, with its controller at its rate; write "
        "DIR/simulation.csv, DIR/simulation.json and plots.",
        ("config", "YAML config with `robot`, `simulate` (and `motion`)"),
        handlers.run_simulate,
        options=(_TRAJECTORY,),
        plots=True,
        progress={
            "desc": "simulate",
            "unit": "period",
            "delay": 1.0,
            "plain": after_a_second(lambda d, n: f"simulated {d} / {n} control periods"),
        },
    ),
    Command(
        "track",
        "receding-horizon tracking of a moving target on the simulated plant",
        "Keep the camera on task.target (objective: min_tracking), re-planning every "
        "tracking.interval over tracking.horizon nodes, on the plant and controller of the "
        "`simulate` section; write DIR/track.csv, DIR/track.json and plots.",
        ("config", "YAML config with `robot`, `task` (min_tracking), `tracking`"),
        handlers.run_track,
        plots=True,
        progress={
            "desc": "track: re-plans",
            "unit": "plan",
            "delay": 1.0,
            "plain": after_a_second(lambda d, n: f"re-planned {d} / {n} times", every=50),
        },
    ),
    Command(
        "sweep",
        "design sweeps: every case of a sweep file, on a local or your Dask cluster",
        "Run the base config of SWEEP.yaml with the varied keys set, case by case, on Dask; "
        "write DIR/sweep.db (SQLite, as cases finish), DIR/sweep.csv, plots.",
        ("sweep", "YAML sweep file (base, run, vary, sample, plots)"),
        handlers.run_sweep,
        options=(
            (
                ("--workers",),
                {
                    "type": int_at_least(1),
                    "metavar": "N",
                    "help": "local worker processes (default: one per core)",
                },
            ),
            (
                ("--scheduler",),
                {"metavar": "ADDRESS", "help": "a running Dask scheduler, e.g. tcp://host:8786"},
            ),
            (("--resume",), {"action": "store_true", "help": "skip the cases in sweep.db"}),
        ),
        output="journal",
        plots=True,
        progress={"desc": "sweep", "unit": "case", "postfix": True, "plain": each_second("sweep")},
    ),
    Command(
        "identify",
        "the robot's bodies and motor friction from its own logs",
        "Estimate the bodies and motor terms of the config's robot from logs of motor angles "
        "and drive torques (or currents): DIR/identified.yaml (the config with the estimate "
        "written in), DIR/identification.json and plots. Exit 1 where the logs do not excite "
        "what the `identify` section asks for.",
        ("config", "YAML config with a `robot` (and `motors`, `identify`) section: the prior"),
        handlers.run_identify,
        options=(
            (
                ("--log",),
                {
                    "action": "append",
                    "required": True,
                    "metavar": "LOG.csv",
                    "help": "a log: t, phi10_A..C, drive_A..C (or current_A..C); repeat for more",
                },
            ),
            (
                ("--validate",),
                {"metavar": "LOG.csv", "help": "a held-out log the estimate is checked on"},
            ),
        ),
        plots=True,
    ),
    Command(
        "export",
        "the robot as a MuJoCo model (MJCF)",
        "Write the robot as MJCF: leg A in the tree up to the platform, legs B and C closed by "
        "connect equalities, motors on the phi10 joints.",
        ("config", _CONFIG),
        handlers.run_export,
        options=(
            (
                ("--plant",),
                {"action": "store_true", "help": "export simulate.plant (the robot as built)"},
            ),
        ),
        output="file",
        out_help="the MJCF file to write (FILE.xml)",
        out_aliases=("--mjcf",),
    ),
    Command(
        "codegen",
        "the inverse dynamics, or the tracker's re-plan, as C for a controller",
        "Write DIR/inverse_dynamics.c and DIR/inverse_dynamics.h: the robot's inverse dynamics "
        "in CasADi's calling convention, plus inverse_dynamics_batch(). With --tracker (a "
        "min_tracking config): DIR/tracking_replan.c and .h, the whole re-plan of `track` "
        "(state, target samples and previous plan in, plan out; DAQP linked statically), "
        "tracker_driver.c and a Makefile that times one recorded re-plan.",
        ("config", _CONFIG),
        handlers.run_codegen,
        options=(
            (
                ("--tracker",),
                {
                    "action": "store_true",
                    "help": "the tracker's re-plan (task.objective min_tracking) and a driver",
                },
            ),
        ),
    ),
    Command(
        "fk",
        "forward kinematics: every platform orientation for three motor angles",
        "Print every assembly mode (up to eight), the one reached from the home pose first.",
        ("config", _CONFIG),
        handlers.run_fk,
        options=((("--json",), {"action": "store_true", "help": "a JSON list of solutions"}),),
        one_of=(_motor_angles("--motors", "rad"), _motor_angles("--motors-deg", "deg")),
        output=None,
    ),
    Command(
        "workspace",
        "workspace and singularity maps over a tilt cone",
        "Conditioning, serial/parallel singularities, holding torque and (with limits.torque) "
        "the acceleration from rest, over camera-axis tilt, azimuth and roll; "
        "DIR/workspace.csv and polar maps.",
        ("config", _CONFIG),
        handlers.run_workspace,
        options=(
            (
                ("--tilt-max-deg",),
                {
                    "type": tilt,
                    "default": workspace.DEFAULT_TILT_MAX_DEG,
                    "help": "largest tilt of the camera axis from the base z axis [deg]",
                },
            ),
            (
                ("--tilt-steps",),
                {
                    "type": int_at_least(2),
                    "default": workspace.DEFAULT_TILT_STEPS,
                    "help": "tilts from 0 to the largest",
                },
            ),
            (
                ("--azimuth-steps",),
                {
                    "type": int_at_least(3),
                    "default": workspace.DEFAULT_AZIMUTH_STEPS,
                    "help": "azimuths around the circle",
                },
            ),
            (
                ("--roll-deg",),
                {
                    "type": angle_deg,
                    "nargs": "+",
                    "default": list(workspace.DEFAULT_ROLL_DEG),
                    "help": "rolls about the camera axis, one map each [deg]",
                },
            ),
        ),
        plots=True,
        progress={"desc": "workspace", "unit": "pt"},
    ),
    Command(
        "animate",
        "draw the wrist at a pose or animate a motion",
        "A 3-D drawing (.png) at --pose-deg, or an animation (.gif, or .mp4 with ffmpeg) of "
        "--trajectory or the config's motion.",
        ("config", _CONFIG),
        handlers.run_animate,
        options=(
            (("--trajectory",), {"metavar": "CSV", "help": "a trajectory file to animate"}),
            (
                ("--pose-deg",),
                {
                    "type": finite,
                    "nargs": 3,
                    "metavar": ("A1", "A2", "A3"),
                    "help": "one pose to draw: Euler angles alpha1..3 [deg]",
                },
            ),
            (
                ("--frames",),
                {
                    "type": int_at_least(1),
                    "default": 60,
                    "help": "frames, evenly spread over the motion",
                },
            ),
            (
                ("--fps",),
                {
                    "type": int_at_least(1, 240),
                    "default": 20,
                    "help": "frames per second of the animation",
                },
            ),
            (
                ("--size",),
                {
                    "type": size,
                    "default": "640x480",
                    "metavar": "WxH",
                    "help": "picture size [pixels]",
                },
            ),
        ),
        output="file",
        out_help="FILE.gif, FILE.mp4 or FILE.png",
        progress={
            "desc": "animate",
            "unit": "frame",
            # a GIF of the paper's motion takes about 9 s: say so where no bar is shown
            "plain": after_a_second(lambda d, n: f"drew {d} / {n} frames", every=10),
        },
    ),
)
