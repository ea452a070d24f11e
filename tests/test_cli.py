"""`agile-wrist torques` end to end: outputs, exit codes, bad input leaves nothing behind."""

from __future__ import annotations

import csv
import subprocess
import sys

import numpy as np
import pytest

from agile_wrist import load
from agile_wrist.cli import main
from agile_wrist.motion import CSV_COLUMNS, cosine_law

SMALL = """\
robot:
  radius: 0.074
  proximal: {mass: 0.14}
  distal: {mass: 0.14}
  platform: {mass: 0.7}
motion:
  law: cosine
  amplitude_deg: [5, 10, 15]
  period: 3.0
  samples: 21
"""


def run(tmp_path, text, *extra, name="c.yaml"):
    cfg = tmp_path / name
    cfg.write_text(text)
    out = tmp_path / "out"
    code = main(["torques", str(cfg), "--out", str(out), *extra])
    return code, out


def read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array([[float(x) for x in r] for r in rows[1:]])


def test_torques_end_to_end(tmp_path, capsys):
    code, out = run(tmp_path, SMALL)
    assert code == 0
    header, data = read_csv(out / "torques.csv")
    assert header == CSV_COLUMNS
    for required in ("t", "alpha1", "phi32_C", "w10_B", "m10_A", "dalpha3", "ddalpha1"):
        assert required in header
    assert data.shape == (21, len(CSV_COLUMNS))
    m = cosine_law(np.linspace(0, 3, 21), np.radians([5, 10, 15]), 3.0)
    f = load(tmp_path / "c.yaml").inverse_dynamics_function()
    tau = np.asarray(f.map(21)(m.alpha.T, m.dalpha.T, m.ddalpha.T)).T
    col = {n: i for i, n in enumerate(header)}
    got = data[:, [col["m10_A"], col["m10_B"], col["m10_C"]]]
    assert np.array_equal(got, tau)  # full float64 precision: the CSV round-trips exactly
    assert np.array_equal(data[:, col["t"]], m.t)
    for png in ("torques.png", "speeds.png", "joints.png"):
        assert (out / png).stat().st_size > 10_000
    stdout = capsys.readouterr().out
    assert "peak |m10|" in stdout and "RMS" in stdout
    peak_a = np.abs(tau[:, 0]).max()
    assert f"{peak_a:.6g}" in stdout
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]


def test_existing_output_folder_keeps_other_files(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    code, _ = run(tmp_path, SMALL, "--no-plots")
    assert code == 0
    assert (out / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "torques.csv"]


def test_table_motion_through_cli(tmp_path):
    code, out = run(tmp_path, SMALL, "--no-plots")
    assert code == 0
    (tmp_path / "first.csv").write_bytes((out / "torques.csv").read_bytes())
    text = "robot: {}\nmotion: {law: table, file: first.csv}\n"
    cfg = tmp_path / "t.yaml"
    cfg.write_text(text)
    assert main(["torques", str(cfg), "--out", str(tmp_path / "again"), "--no-plots"]) == 0
    _, a = read_csv(out / "torques.csv")
    _, b = read_csv(tmp_path / "again" / "torques.csv")
    assert np.array_equal(a, b)  # the file's own derivative columns are used as they are


BAD = [
    (
        "robot:\n  radius: 0.07\n  radias: 0.07\nmotion: {amplitude_deg: [1, 1, 1]}\n",
        "robot.radias",
    ),
    ("robot:\n  proximal: {mass: -1}\nmotion: {amplitude_deg: [1, 1, 1]}\n", "robot.proximal.mass"),
    ("robot: {}\n", "motion"),
    ("robot: [1\n", "line"),
    ("robot: {}\nmotion: {amplitude_deg: [1, 1]}\n", "motion.amplitude_deg"),
]


@pytest.mark.parametrize("text, key", BAD)
def test_bad_input_exit_2_names_key_and_writes_nothing(tmp_path, capsys, text, key):
    code, out = run(tmp_path, text)
    assert code == 2
    err = capsys.readouterr().err
    assert key in err and "Traceback" not in err
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml"]


def test_missing_config_file_is_exit_2(tmp_path, capsys):
    assert main(["torques", str(tmp_path / "nope.yaml"), "--out", str(tmp_path / "o")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_out_is_a_file_is_exit_2(tmp_path, capsys):
    (tmp_path / "out").write_text("x")
    code, _ = run(tmp_path, SMALL)
    assert code == 2 and "--out" in capsys.readouterr().err


def test_unreachable_pose_exit_1_names_time_and_leg(tmp_path, capsys):
    text = (
        "robot: {beta_deg: 60, gamma_deg: 60}\nmotion: {amplitude_deg: [30, 0, 0], samples: 61}\n"
    )
    code, out = run(tmp_path, text)
    assert code == 1
    err = capsys.readouterr().err
    assert "leg B cannot reach" in err and "t = 0.35 s" in err
    assert not out.exists()


def test_singular_pose_exit_1_names_time_and_leg(tmp_path, capsys):
    text = (
        "robot: {delta: 0, legs: {A: {elbow: 1}, B: {elbow: 1}, C: {elbow: 1}}}\n"
        "motion: {amplitude_deg: [5, 5, 5], samples: 11}\n"
    )
    code, out = run(tmp_path, text)
    assert code == 1
    err = capsys.readouterr().err
    assert "leg A is at a serial singularity at t = 0 s" in err
    assert not out.exists()


def test_console_entry_point_runs_as_module(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(SMALL)
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "agile_wrist",
            "torques",
            str(cfg),
            "--out",
            str(tmp_path / "o"),
            "--no-plots",
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "o" / "torques.csv").exists()
    proc = subprocess.run(
        [sys.executable, "-m", "agile_wrist", "torques", str(cfg)], capture_output=True, text=True
    )
    assert proc.returncode == 2 and "--out" in proc.stderr


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["workspace", "{cfg}", "--out", "{out}", "--tilt-steps", "0"], "--tilt-steps"),
        (["workspace", "{cfg}", "--out", "{out}", "--tilt-max-deg", "200"], "--tilt-max-deg"),
        (["animate", "{cfg}", "--out", "{out}.gif", "--frames", "0"], "--frames"),
        (["animate", "{cfg}", "--out", "{out}.gif", "--fps", "0"], "--fps"),
        (["animate", "{cfg}", "--out", "{out}.gif", "--size", "10x10"], "--size"),
        (["animate", "{cfg}", "--out", "{out}.txt", "--pose-deg", "1", "2", "3"], "--out"),
        (["report", "{cfg}", "--out", "{out}", "--refine", "0"], "--refine"),
        (["fk", "{cfg}", "--motors-deg", "nan", "0", "0"], "--motors-deg"),
        (["fk", "{cfg}", "--motors", "1", "2"], "--motors"),
    ],
)
def test_bad_command_line_values_exit_2(tmp_path, capsys, args, fragment):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(SMALL)
    out = tmp_path / "out"
    argv = [a.format(cfg=cfg, out=out) for a in args]
    with pytest.raises(SystemExit) as info:
        code = main(argv)
        raise SystemExit(code)
    assert info.value.code == 2
    assert fragment in capsys.readouterr().err
    assert not [p for p in tmp_path.iterdir() if p.name.startswith("out")]


def test_every_option_of_every_command_has_help_with_its_default():
    """A user reads --help: every option says what it is, and its default where it has one."""
    import argparse

    from agile_wrist.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    listed = {choice.dest for choice in sub._choices_actions}
    assert listed == set(sub.choices)  # every command with a one-line help in --help
    assert all(choice.help for choice in sub._choices_actions)
    for name, command in sub.choices.items():
        text = command.format_help()
        for action in command._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            assert action.help, f"{name} {action.option_strings or action.dest}: no help"
            if (
                action.option_strings
                and action.default not in (None, False)
                and not action.required
            ):
                shown = action.default
                if isinstance(shown, (list, tuple)):
                    shown = " ".join(str(x) for x in shown)
                assert f"default: {shown}" in " ".join(text.split()), (name, action.dest)
