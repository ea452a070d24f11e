"""Hostile input and hostile conditions, for every command: a clear message with the key, the
documented exit code, no traceback, and nothing written (or, for a folder that exists, the
old one intact); outputs published whole under signals and concurrent runs."""

from __future__ import annotations

import copy
import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from agile_wrist.cli import main
from agile_wrist.config import load_config, parse_config, read_sweep
from agile_wrist.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent
CLI = [sys.executable, "-m", "agile_wrist"]  # the command line, as a user runs it
VALID = {
    "robot": {
        "radius": 0.074,
        "delta_deg": 30,
        "proximal": {"mass": 0.14},
        "platform": {"mass": 0.7},
        "payload": {
            "mass": 0.05,
            "com": [0, 0, 0.03],
            "inertia": [[2e-5, 0, 0], [0, 2e-5, 0], [0, 0, 1e-5]],
        },
    },
    "motion": {"law": "cosine", "amplitude_deg": [5, 10, 15], "period": 3.0, "samples": 31},
    "limits": {"torque": [0.5, 0.5, 0.5], "speed": [30, 30, 30]},
    "task": {"objective": "min_time", "goal": {"euler_deg": [10, 20, 30]}},
    "simulate": {"control_rate": 500, "controller": {"bandwidth_hz": 10}},
}


def run(args, capsys):
    """(exit code, stderr) of the command line, in process: any exception is a failure."""
    code = main([str(a) for a in args])
    return code, capsys.readouterr().err


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


# -- the categories of the issue, case by case ----------------------------------------------
CASES = [
    ("robot: {radius: 1e200}\nmotion: {amplitude_deg: [1, 1, 1]}\n", ["robot.radius", "<= 10"]),
    ("robot: {}\nmotion: {amplitude_deg: [1, 1, 1], period: 1e-300}\n", ["motion.period"]),
    (
        "robot: {platform: {mass: 1e308}}\nmotion: {amplitude_deg: [1, 1, 1]}\n",
        ["robot.platform.mass"],
    ),
    ("robot: {}\nmotion: {amplitude_deg: [1, 1, 1], samples: 1e8}\n", ["motion.samples", "GB"]),
    ("robot: {gravity: [0, 0, -1e9]}\nmotion: {amplitude_deg: [1, 1, 1]}\n", ["robot.gravity"]),
    ("robot: {delta: 0}\nmotion: {amplitude_deg: [1, 1, 1]}\n", ["robot.legs.A.elbow", "line 1"]),
    (
        "robot: {legs: {A: {proximl: {mass: 1}}}}\nmotion: {amplitude_deg: [1, 1, 1]}\n",
        ["robot.legs.A.proximl", "did you mean 'proximal'", "distal"],
    ),
    (
        "robot: {}\nmotion: {amplitude_deg: [1, 1, 1]}\nmotors: {default: {gear_ratoi: 3}}\n",
        ["motors.default.gear_ratoi", "gear_ratio", "rotor_inertia"],
    ),
    (
        "robot: {}\nmotion: {amplitude_deg: [0.1, 0.2, 0.30000000000000004]}\n"
        "limits: {torque: [0.1, 0.1, -0.1]}\n",
        ["limits.torque", "0.1"],
    ),
    (
        "robot:\n  radius: ["
        + ", ".join(["0.1"] * 5000)
        + "]\nmotion: {amplitude_deg: [1, 1, 1]}\n",
        ["robot.radius"],
    ),
]


@pytest.mark.parametrize(("text", "needles"), CASES)
def test_bad_values_name_the_key_and_write_nothing(tmp_path, capsys, text, needles):
    out = tmp_path / "out"
    code, err = run(["torques", write(tmp_path / "c.yaml", text), "--out", out], capsys)
    assert code == 2, err
    for needle in needles:
        assert needle in err, (needle, err)
    assert "np.float64" not in err and "Traceback" not in err
    assert len(err) < 1200  # values echoed cut short
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml"]


def test_yaml_nested_tens_of_thousands_deep_and_alias_bombs(tmp_path, capsys):
    deep = write(tmp_path / "deep.yaml", "robot: " + "[" * 30000 + "]" * 30000 + "\n")
    code, err = run(["torques", deep, "--out", tmp_path / "o"], capsys)
    assert code == 2 and "nested deeper" in err
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, 9):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    bomb = write(tmp_path / "bomb.yaml", "\n".join(lines) + "\nrobot: {radius: *a8}\n")
    start = time.perf_counter()
    code, err = run(["torques", bomb, "--out", tmp_path / "o"], capsys)
    assert code == 2 and "aliases" in err and len(err) < 500
    assert time.perf_counter() - start < 30
    small = write(tmp_path / "small.yaml", "a: &a [1, 2, 3]\nrobot: {radius: [*a, *a]}\n")
    code, err = run(["torques", small, "--out", tmp_path / "o"], capsys)
    assert code == 2 and "robot.radius" in err
    assert not (tmp_path / "o").exists()


def test_files_of_the_wrong_kind_say_what_they_look_like(tmp_path, capsys):
    for path, needle in (
        (ROOT / "configs" / "motor_library.yaml", "motor library"),
        (ROOT / "configs" / "sweep_example.yaml", "sweep file"),
        (ROOT / "results" / "staicu_example" / "torques.csv", "CSV table"),
    ):
        code, err = run(["torques", path, "--out", tmp_path / "o"], capsys)
        assert code == 2 and needle in err, err


def test_trajectory_rows_too_close_and_values_too_large(tmp_path, capsys):
    cfg = write(tmp_path / "c.yaml", "robot: {}\n")
    for body, needle in (
        ("0,0,0,0\n1e-300,0,0,0\n1,0,0,0\n", "column t"),
        ("0,0,0,0\n1,1e300,0,0\n", "column alpha1"),
        ("0,0,0,0\n1,nan,0,0\n", "column alpha1"),
        ("0,0,0,0\n", "needs at least 2"),
    ):
        table = write(tmp_path / "t.csv", "t,alpha1,alpha2,alpha3\n" + body)
        for command in ("report", "simulate"):
            out = tmp_path / "out"
            code, err = run([command, cfg, "--trajectory", table, "--out", out], capsys)
            assert code == 2 and needle in err, (command, err)
            assert not out.exists()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["torques", "CFG", "--out", ""], "empty path"),
        (["torques", "CFG", "--out", "x" * 300], "255"),
        (["report", "CFG", "--out", "OUT", "--refine", "1000000"], "--refine"),
        (
            [
                "workspace",
                "CFG",
                "--out",
                "OUT",
                "--tilt-steps",
                "20000",
                "--azimuth-steps",
                "20000",
            ],
            "--tilt-steps",
        ),
        (["animate", "CFG", "--out", "/proc/x.png"], "cannot write"),
        (["animate", "CFG", "--out", "OUT.gif", "--frames", "1000000"], "--frames"),
        (["export", "CFG", "--mjcf", "/proc/x.xml"], "cannot write"),
        (["export", "CFG", "--mjcf", ""], "empty path"),
    ],
)
def test_outputs_and_sizes_on_the_command_line(tmp_path, capsys, monkeypatch, args, needle):
    cfg = write(tmp_path / "c.yaml", yaml.safe_dump({k: VALID[k] for k in ("robot", "motion")}))
    argv = [
        str(cfg) if a == "CFG" else str(tmp_path / a) if a.startswith("OUT") else a for a in args
    ]
    monkeypatch.chdir(tmp_path)  # relative outputs land in tmp_path; restored after the test
    code, err = run(argv, capsys)
    assert code == 2 and needle in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml"]


@pytest.mark.parametrize("command", ["torques", "sweep"])
def test_an_out_folder_behind_a_file_is_refused_with_the_reason(tmp_path, capsys, command):
    """--out below a regular file: the system refuses the folder; the message names it and
    the system's reason, exit 2, and the file is left as it was."""
    cfg = write(tmp_path / "c.yaml", yaml.safe_dump({k: VALID[k] for k in ("robot", "motion")}))
    if command == "sweep":
        cfg = write(
            tmp_path / "s.yaml", "base: c.yaml\nrun: torques\nvary: {robot.radius: [0.07, 0.08]}\n"
        )
    blocker = write(tmp_path / "blocker", "not a folder\n")
    out = blocker / "sub" / "out"
    code, err = run([command, cfg, "--out", out], capsys)
    assert code == 2 and f"cannot create {out}" in err and "Not a directory" in err, err
    assert blocker.read_text() == "not a folder\n"
    assert "Traceback" not in err


def test_animate_onto_a_folder_leaves_nothing(tmp_path, capsys):
    cfg = write(tmp_path / "c.yaml", yaml.safe_dump({k: VALID[k] for k in ("robot", "motion")}))
    (tmp_path / "movie.gif").mkdir()
    code, err = run(["animate", cfg, "--out", tmp_path / "movie.gif", "--frames", "2"], capsys)
    assert code == 2 and "folder" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml", "movie.gif"]
    assert list((tmp_path / "movie.gif").iterdir()) == []


def test_fk_without_assembly_mode_says_why(tmp_path, capsys):
    cfg = write(tmp_path / "c.yaml", "robot: {beta_deg: 20, gamma_deg: 20}\n")
    code, err = run(["fk", cfg, "--motors-deg", "90", "-90", "90"], capsys)
    assert code in (0, 1)
    if code == 1:
        assert "no assembly mode" in err


# -- publishing -----------------------------------------------------------------------------
def test_publishing_keeps_what_the_run_did_not_write_and_refuses_conflicts(tmp_path, capsys):
    cfg = write(tmp_path / "c.yaml", yaml.safe_dump({k: VALID[k] for k in ("robot", "motion")}))
    out = tmp_path / "out"
    assert run(["torques", cfg, "--out", out, "--no-plots"], capsys)[0] == 0
    (out / "notes.txt").write_text("mine")
    first = (out / "torques.csv").read_text()
    assert run(["torques", cfg, "--out", out, "--no-plots"], capsys)[0] == 0
    assert (out / "notes.txt").read_text() == "mine" and (out / "torques.csv").read_text() == first
    (out / "torques.csv").unlink()
    (out / "torques.csv").mkdir()  # something stands in the way
    code, err = run(["torques", cfg, "--out", out, "--no-plots"], capsys)
    assert code == 2 and "nothing was replaced" in err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "torques.csv"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out.tmp")]


def _as_at_a_terminal():
    """Ctrl-C as a terminal delivers it: a shell without job control (a CI script's `cmd &`,
    nohup) starts its background jobs with SIGINT ignored, the child inherits that, and
    Python then installs no KeyboardInterrupt handler at all."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _slow_workspace(tmp_path):
    """A workspace map that computes in about a second and then writes its maps for some
    seconds more, inside its temporary output folder."""
    cfg = write(tmp_path / "c.yaml", "robot: {}\n")
    return [
        *CLI,
        "workspace",
        str(cfg),
        "--out",
        str(tmp_path / "out"),
        "--tilt-steps",
        "30",
        "--azimuth-steps",
        "120",
        "--roll-deg",
        "-30",
        "0",
        "30",
    ]


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_run_leaves_no_temporary_folder(tmp_path, sig, code):
    proc = subprocess.Popen(
        _slow_workspace(tmp_path),
        cwd=ROOT,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_as_at_a_terminal,
    )
    deadline = time.time() + 60
    while time.time() < deadline and not any(
        p.name.startswith(".out.tmp") for p in tmp_path.iterdir()
    ):
        time.sleep(0.02)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    assert any(p.name.startswith(".out.tmp") for p in tmp_path.iterdir())  # mid-write
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml"]


@pytest.mark.parametrize("what", ["folder", "file"])
def test_a_signal_right_after_the_temporary_is_created_still_removes_it(
    tmp_path, monkeypatch, what
):
    """The race the test above can hit: SIGTERM arriving between the creation of the
    temporary and the `try` that removes it. Here it arrives at that very moment, every
    time: the temporary is made, then the process signals itself, with another thread alive
    (which a signal mask would let take the signal)."""
    import os
    import tempfile
    import threading

    from agile_wrist import publish

    def terminate(signum, frame):
        raise SystemExit(143)

    previous = signal.signal(signal.SIGTERM, terminate)
    name = "mkdtemp" if what == "folder" else "mkstemp"
    make = getattr(tempfile, name)

    def make_then_signal(*args, **kwargs):
        made = make(*args, **kwargs)
        os.kill(os.getpid(), signal.SIGTERM)
        return made

    monkeypatch.setattr(tempfile, name, make_then_signal)
    stop = threading.Event()
    other = threading.Thread(target=stop.wait, daemon=True)
    other.start()
    try:
        with pytest.raises(SystemExit):
            if what == "folder":
                with publish.output_folder(tmp_path / "out"):
                    pass
            else:
                publish.atomic_write_text(tmp_path / "f.txt", "x")
    finally:
        stop.set()
        signal.signal(signal.SIGTERM, previous)
    assert list(tmp_path.iterdir()) == []


def test_two_runs_onto_one_folder_end_with_one_whole_result(tmp_path):
    procs, expected = [], []
    for i, amplitude in enumerate(([5, 10, 15], [1, 2, 3])):
        data = copy.deepcopy({k: VALID[k] for k in ("robot", "motion")})
        data["motion"]["amplitude_deg"] = amplitude
        data["motion"]["samples"] = 2001
        cfg = write(tmp_path / f"c{i}.yaml", yaml.safe_dump(data))
        ref = tmp_path / f"ref{i}"
        subprocess.run(
            [
                *CLI,
                "torques",
                str(cfg),
                "--out",
                str(ref),
                "--no-plots",
            ],
            cwd=ROOT,
            check=True,
            capture_output=True,
        )
        expected.append((ref / "torques.csv").read_text())
        procs.append(
            [
                *CLI,
                "torques",
                str(cfg),
                "--out",
                str(tmp_path / "shared"),
            ]
        )
    for _ in range(3):
        running = [
            subprocess.Popen(p, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            for p in procs
        ]
        for p in running:
            assert p.wait(timeout=120) == 0, p.stderr.read()
        got = (tmp_path / "shared" / "torques.csv").read_text()
        assert got in expected  # one whole result, never a blend
        names = sorted(p.name for p in (tmp_path / "shared").iterdir())
        assert names == ["joints.png", "speeds.png", "torques.csv", "torques.png"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".shared")]


# -- property-based: mutated configs, tables and every reader -------------------------------
def _leaves(data, prefix=()):
    for key, value in data.items():
        if isinstance(value, dict):
            yield from _leaves(value, (*prefix, key))
        else:
            yield (*prefix, key)


LEAVES = sorted(_leaves(VALID))
NASTY = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e200, -1e308, 1e-300, 2**70, True, None, "", "abc", "1e3"]),
    st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32), max_size=5),
    st.dictionaries(st.sampled_from(["x", "mass", "law"]), st.integers(), max_size=2),
    st.just([[1, 2, 3], [4, 5, 6], [7, 8, 9]]),
)


@st.composite
def mutated(draw):
    data = copy.deepcopy(VALID)
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(LEAVES))
        node = data
        for key in path[:-1]:
            node = node.setdefault(key, {})
            if not isinstance(node, dict):
                break
        else:
            action = draw(st.sampled_from(["replace", "delete", "extra", "unit"]))
            if action == "replace":
                node[path[-1]] = draw(NASTY)
            elif action == "delete":
                node.pop(path[-1], None)
            elif action == "extra":
                node[draw(st.sampled_from(["radiuss", "mas", "x", "period_deg"]))] = 1
            else:  # the same key in both units
                key = path[-1]
                node[key[:-4] if key.endswith("_deg") else key + "_deg"] = 1.0
    return data


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=mutated())
def test_mutated_configs_exit_with_a_documented_code_and_write_nothing_on_failure(
    tmp_path_factory, capsys, data
):
    tmp = tmp_path_factory.mktemp("mutant")
    cfg = tmp / "c.yaml"
    cfg.write_text(yaml.safe_dump(data))
    out = tmp / "out"
    code, err = run(["torques", cfg, "--out", out, "--no-plots"], capsys)
    assert code in (0, 1, 2)
    if code:
        assert err.startswith("agile-wrist:") and "Traceback" not in err
        assert not out.exists()
    else:
        assert (out / "torques.csv").exists()
    # every other command's reader: a ConfigError or a config, nothing else
    for kwargs in ({}, {"require_task": True}, {"require_motion": True}):
        try:
            parse_config(yaml.safe_load(yaml.safe_dump(data)), source=cfg, **kwargs)
        except ConfigError as exc:
            assert str(exc) and len(str(exc)) < 1500


def _example(name: str) -> dict:
    return yaml.safe_load((ROOT / "configs" / name).read_text())


# the sections added since the first round: the tracking task and its target, the tracker,
# the closed loop and its plant, sensors and controller
SECTIONS = {
    "track": _example("track_example.yaml"),
    "simulate": _example("simulate_example.yaml"),
}
SECTION_LEAVES = {name: sorted(_leaves(data)) for name, data in SECTIONS.items()}


@st.composite
def mutated_section(draw):
    name = draw(st.sampled_from(sorted(SECTIONS)))
    data = copy.deepcopy(SECTIONS[name])
    _mutate(draw, data, SECTION_LEAVES[name], ["latncy", "ki", "rate", "threads_"])
    return name, data


def _mutate(draw, data: dict, leaves, misspelt) -> None:
    """One to three of `leaves` (key paths) replaced by a nasty value, deleted, or joined by
    one of the `misspelt` keys."""
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(leaves))
        node = data
        for key in path[:-1]:
            node = node.get(key) if isinstance(node, dict) else None
        if not isinstance(node, dict):
            continue
        action = draw(st.sampled_from(["replace", "delete", "extra"]))
        if action == "replace":
            node[path[-1]] = draw(NASTY)
        elif action == "delete":
            node.pop(path[-1], None)
        else:
            node[draw(st.sampled_from(misspelt))] = 1


@settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(case=mutated_section())
def test_mutated_tracking_and_simulate_sections_are_read_or_refused(case):
    """The track and simulate examples with values replaced by nasty ones, keys deleted or
    misspelt: the reader gives a config or a ConfigError that names a key, short and without
    numpy's reprs; a tracking config it accepts also passes the tracker's own checks or
    refuses with a ConfigError (before any work)."""
    from agile_wrist.tracker.loop import _checked_counts

    name, data = case
    try:
        config = parse_config(
            yaml.safe_load(yaml.safe_dump(data)),
            source=f"{name}.yaml",
            require_task=name == "track",
            require_motion=name == "simulate",
        )
    except ConfigError as exc:
        text = str(exc)
        assert text and len(text) < 1500 and "np.float64" not in text and "array(" not in text
        return
    if name == "track":
        try:
            per, replans = _checked_counts(config)
        except ConfigError as exc:
            assert "np.float64" not in str(exc)
        else:
            assert per >= 1 and 1 <= replans <= 100_000


@st.composite
def mutated_robot(draw):
    """The simulate example (robot, motors, limits and a plant) with one to three of those
    values replaced by nasty ones, deleted or joined by a misspelt key."""
    data = copy.deepcopy(SECTIONS["simulate"])
    library = data["motors"]["library"]  # relative to the config, which moves to tmp
    data["motors"]["library"] = str(ROOT / "configs" / library)
    leaves = [p for p in SECTION_LEAVES["simulate"] if p[0] in ("robot", "motors", "limits")]
    leaves += [p for p in SECTION_LEAVES["simulate"] if p[:2] == ("simulate", "plant")]
    _mutate(draw, data, leaves, ["mas", "gear", "radius_deg"])
    return data, draw(st.booleans())


@settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(case=mutated_robot())
def test_mutated_robots_export_a_model_mujoco_loads_or_are_refused(tmp_path_factory, capsys, case):
    """`export` (and `export --plant`) of a mutated robot: exit 0 with an MJCF that MuJoCo
    loads (three motors, the connect equalities of legs B and C), or exit 2 with one line
    naming a key and nothing written."""
    mujoco = pytest.importorskip("mujoco")
    data, plant = case
    tmp = tmp_path_factory.mktemp("export")
    cfg = write(tmp / "c.yaml", yaml.safe_dump(data))
    out = tmp / "robot.xml"
    code, err = run(["export", cfg, "--out", out] + (["--plant"] if plant else []), capsys)
    assert code in (0, 2), err
    if code == 2:
        assert not out.exists() and "Traceback" not in err
        assert err.startswith("agile-wrist: error:") and "np.float64" not in err
        assert len(err.strip().splitlines()) == 1
        return
    model = mujoco.MjModel.from_xml_path(str(out))
    assert model.nu == 3 and model.neq == 2
    assert not list(tmp.glob(".*.tmp*"))  # no temporary left beside it


CELL = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["", "x", "1e400", "-0", "1,2", " 3 "]),
)


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    rows=st.lists(st.lists(CELL, min_size=4, max_size=5), min_size=0, max_size=6),
    header=st.sampled_from(
        [
            "t,alpha1,alpha2,alpha3",
            "t,alpha1,alpha2",
            "alpha1,t,alpha2,alpha3",
            "t,alpha1,alpha2,alpha3,dalpha1",
        ]
    ),
)
def test_mutated_trajectory_files(tmp_path_factory, capsys, rows, header):
    tmp = tmp_path_factory.mktemp("table")
    cfg = write(tmp / "c.yaml", "robot: {}\n")
    table = write(tmp / "t.csv", header + "\n" + "\n".join(",".join(r) for r in rows) + "\n")
    out = tmp / "out"
    code, err = run(["report", cfg, "--trajectory", table, "--out", out, "--no-plots"], capsys)
    assert code in (0, 1, 2)
    if code == 2:
        assert not out.exists() and "Traceback" not in err
    assert "nan" not in (out / "report.json").read_text().lower() if out.exists() else True


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(value=NASTY, key=st.sampled_from(["base", "run", "vary", "sample", "plots", "retries"]))
def test_mutated_sweep_files_are_read_or_refused(tmp_path_factory, value, key):
    tmp = tmp_path_factory.mktemp("sweepfile")
    write(tmp / "base.yaml", yaml.safe_dump({k: VALID[k] for k in ("robot", "motion")}))
    spec = {"base": "base.yaml", "run": "torques", "vary": {"robot.beta_deg": [80, 90]}}
    spec[key] = value
    path = write(tmp / "s.yaml", yaml.safe_dump(spec))
    try:
        read_sweep(path)
    except ConfigError as exc:
        assert key in str(exc) or "base" in str(exc)


def test_every_exit_1_says_why(tmp_path, capsys):
    """The commands that answer 'the robot cannot' (exit 1) say why on stderr."""
    unreachable = write(  # every pose counts as singular at this bound
        tmp_path / "u.yaml",
        "robot: {}\nmotion: {amplitude_deg: [5, 10, 15], min_conditioning: 0.99}\n",
    )
    code, err = run(["torques", unreachable, "--out", tmp_path / "o"], capsys)
    assert code == 1 and "t = " in err and "leg" in err
    code, err = run(
        ["report", ROOT / "configs" / "staicu_report.yaml", "--out", tmp_path / "r", "--no-plots"],
        capsys,
    )
    assert code == 1 and "not feasible" in err
    summary = json.loads((tmp_path / "r" / "report.json").read_text())
    assert summary["feasible"] is False and math.isfinite(summary["duration"])
    cfg = load_config(ROOT / "configs" / "staicu_example.yaml")
    assert cfg.robot.radius == 0.074
