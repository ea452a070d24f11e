"""Progress on long work: the library reports through callbacks (and never prints), the
command line draws a tqdm bar on a terminal only, and -q silences it."""

from __future__ import annotations

import fcntl
import os
import pty
import struct
import subprocess
import sys
import termios
from pathlib import Path

import numpy as np
import pytest

from agile_wrist import load
from agile_wrist.config import load_config
from agile_wrist.optimal import optimize
from agile_wrist.tools import workspace as ws_module
from agile_wrist.tools import workspace_map

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
STAICU, REORIENT = str(CONFIGS / "staicu_example.yaml"), str(CONFIGS / "reorient_example.yaml")
SMALL = {"tilt_steps": 4, "azimuth_steps": 7, "rolls": np.radians([-20.0, 0.0, 20.0])}


def test_workspace_reports_every_chunk_and_chunking_changes_no_number(monkeypatch, capsys):
    model = load(STAICU)
    whole = workspace_map(model, torque_limits=[0.5] * 3, **SMALL)
    calls = []
    monkeypatch.setattr(ws_module, "CHUNK", 10)
    parts = workspace_map(
        model, torque_limits=[0.5] * 3, progress=lambda d, n: calls.append((d, n)), **SMALL
    )
    n = 4 * 7 * 3
    assert calls[-1] == (5 * n, 5 * n) and len(calls) == 5 * 9  # 5 passes of ceil(84 / 10)
    assert all(b[0] > a[0] for a, b in zip(calls, calls[1:], strict=False))
    for name in ("conditioning", "serial", "parallel", "static_torque", "max_acceleration"):
        assert np.array_equal(getattr(whole, name), getattr(parts, name)), name
    assert capsys.readouterr() == ("", "")  # the library never prints


def test_animation_reports_each_frame(tmp_path, capsys):
    from agile_wrist import render as plotting
    from agile_wrist.tools import frames_at, poses

    config = load_config(STAICU)
    model = load(STAICU)
    times, alpha = poses(config, pose=None, trajectory=None, frames=5)
    calls = []
    plotting.animate(
        frames_at(model, config, times, alpha),
        config.robot.radius,
        tmp_path / "a.gif",
        size=(160, 120),
        progress=lambda d, n: calls.append((d, n)),
    )
    assert calls == [(i, 5) for i in range(1, 6)]
    assert capsys.readouterr() == ("", "")


def test_optimize_reports_its_solves():
    config = load_config(REORIENT)
    calls = []
    result = optimize(
        load(REORIENT),
        config,
        progress=lambda m: None,
        rounds=lambda d, n: calls.append((d, n)),
    )
    assert result.ok
    most = config.solver.refinements + 1
    assert calls == [(i, most) for i in range(1, result.refinements + 2)]


def _run_on_a_terminal(args, rows=24, columns=100):
    """Run the command with stderr on a pseudo-terminal of that size (0 x 0: one that
    reports no size); what the terminal showed."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", rows, columns, 0, 0))
    proc = subprocess.Popen(
        [sys.executable, "-m", "agile_wrist", *args],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=slave,
    )
    os.close(slave)
    shown = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # EIO: the child closed the terminal
            break
        if not chunk:
            break
        shown += chunk
    os.close(master)
    stdout, _ = proc.communicate(timeout=120)
    return proc.returncode, shown.decode(errors="replace"), stdout.decode()


@pytest.mark.parametrize("quiet, size", [(False, (24, 100)), (False, (0, 0)), (True, (24, 100))])
def test_bar_on_a_terminal_and_none_with_q(tmp_path, quiet, size):
    args = ["workspace", STAICU, "--out", str(tmp_path / "ws")]
    args += ["--tilt-steps", "3", "--azimuth-steps", "4", "--roll-deg", "0"]
    code, shown, stdout = _run_on_a_terminal(args + (["-q"] if quiet else []), *size)
    assert code == 0, shown
    if quiet:
        assert "workspace:" not in shown and "%|" not in shown
    else:
        assert "workspace: 100%|" in shown and "12/12" in shown and "pt/s" in shown
    assert "%|" not in stdout  # the summary on stdout stays clean


def test_no_bar_through_a_pipe(tmp_path):
    args = ["workspace", STAICU, "--out", str(tmp_path / "ws")]
    args += ["--tilt-steps", "3", "--azimuth-steps", "4", "--roll-deg", "0"]
    proc = subprocess.run(
        [sys.executable, "-m", "agile_wrist", *args], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0 and "%|" not in proc.stderr and "%|" not in proc.stdout


def test_a_piped_animation_says_how_far_it_is(tmp_path):
    """Through a pipe (no bar), an animation that runs past a second prints plain lines of
    the frames drawn; -q silences them."""
    args = ["animate", STAICU, "--out", str(tmp_path / "a.gif"), "--frames", "40"]
    proc = subprocess.run(
        [sys.executable, "-m", "agile_wrist", *args], capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if "frames" in ln]
    assert lines and lines[-1] == "agile-wrist: drew 40 / 40 frames"
    assert "%|" not in proc.stderr
    quiet = subprocess.run(
        [sys.executable, "-m", "agile_wrist", *args, "-q"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert quiet.returncode == 0 and "drew" not in quiet.stderr
