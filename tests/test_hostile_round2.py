"""Hostile input, second round (simulate, track, export and sweep): each kind found by trying
the commands as a careless user or a flaky cluster would, and what it does now."""

from __future__ import annotations

import socket
import time

import pytest
import yaml
from test_hostile import VALID, run, write

from agile_wrist.cli import main

SWEEP = "base: {base}\nrun: torques\nvary:\n  robot.beta_deg: [80, 90]\n"


def base_config(tmp_path):
    return write(tmp_path / "base.yaml", yaml.safe_dump(VALID))


def test_a_scheduler_that_is_not_there_fails_at_once_and_writes_nothing(tmp_path, capsys):
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    spec = write(tmp_path / "s.yaml", SWEEP.format(base=base_config(tmp_path)))
    out = tmp_path / "out"
    start = time.perf_counter()
    code, err = run(["sweep", spec, "--out", out, "--scheduler", f"tcp://127.0.0.1:{port}"], capsys)
    assert code == 2 and "--scheduler" in err and "dask scheduler" in err
    assert time.perf_counter() - start < 30  # no 30 s wait (measured: at once)
    assert not out.exists()
    code, err = run(["sweep", spec, "--out", out, "--scheduler", "foo://x:1"], capsys)
    assert code == 2 and "unknown address scheme" in err and not out.exists()


@pytest.mark.parametrize("kind", ["folder", "junk"])
def test_a_damaged_journal_is_refused_by_name(tmp_path, capsys, kind):
    spec = write(tmp_path / "s.yaml", SWEEP.format(base=base_config(tmp_path)))
    out = tmp_path / "out"
    out.mkdir()
    if kind == "folder":
        (out / "sweep.db").mkdir()
    else:
        (out / "sweep.db").write_text("not a database\n" * 100)
    code, err = run(["sweep", spec, "--out", out, "--resume"], capsys)
    assert code == 2 and "sweep.db" in err and "not a sweep journal" in err


def test_resume_refuses_the_journal_of_another_sweep(tmp_path, capsys):
    base = base_config(tmp_path)
    first = write(tmp_path / "a.yaml", SWEEP.format(base=base))
    other = write(tmp_path / "b.yaml", SWEEP.format(base=base).replace("[80, 90]", "[80, 95]"))
    out = tmp_path / "out"
    assert run(["sweep", "-q", first, "--out", out, "--workers", "1"], capsys)[0] == 0
    code, err = run(["sweep", "-q", other, "--out", out, "--resume", "--workers", "1"], capsys)
    assert code == 2 and "holds another sweep" in err
    # the same sweep resumes and reports its own rows
    code, _ = run(["sweep", "-q", first, "--out", out, "--resume", "--workers", "1"], capsys)
    assert code == 0


@pytest.mark.parametrize(
    ("vary", "needle"),
    [
        ("  robot.beta_deg: {from: 1, to: 100, steps: 1000000000}\n", "1,000,000,000 cases"),
        ("  robot.beta_deg: [80, 90]\nsample: {count: 1e8}\n", "100,000,000 cases"),
    ],
)
def test_caps_are_checked_from_the_spec_before_any_case_is_built(tmp_path, capsys, vary, needle):
    spec = write(tmp_path / "s.yaml", f"base: {base_config(tmp_path)}\nrun: torques\nvary:\n{vary}")
    start = time.perf_counter()
    code, err = run(["sweep", spec, "--out", tmp_path / "out"], capsys)
    assert code == 2 and needle in err and time.perf_counter() - start < 20
    assert not (tmp_path / "out").exists()


def test_a_sweep_where_no_case_ran_exits_2_with_the_commonest_reason(tmp_path, capsys):
    data = dict(VALID)
    data["robot"] = {k: v for k, v in VALID["robot"].items() if k != "payload"}
    base = write(tmp_path / "base.yaml", yaml.safe_dump(data))
    spec = write(
        tmp_path / "s.yaml",
        f"base: {base}\nrun: torques\nvary:\n  robot.payload.mass: [0.1, 0.2]\n",
    )
    code = main(["sweep", "-q", str(spec), "--out", str(tmp_path / "out"), "--workers", "1"])
    captured = capsys.readouterr()
    assert code == 2
    assert "no case" in captured.err and "a payload needs mass, com and inertia" in captured.err
    assert "2 of 2 cases failed" in captured.out


@pytest.mark.parametrize(
    ("section", "needle"),
    [
        ("simulate: {control_rate: 1.0e-4}\n", "simulate.control_rate"),
        ("simulate: {settle: 1.0e+4}\n", "simulate.settle"),
        ("simulate: {controller: {ki: 1}}\n", "unknown key 'ki'; the keys valid here"),
    ],
)
def test_simulate_messages_point_at_the_right_key(tmp_path, capsys, section, needle):
    cfg = write(tmp_path / "c.yaml", "robot: {}\nmotion: {amplitude_deg: [1, 1, 1]}\n" + section)
    code, err = run(["simulate", cfg, "--out", tmp_path / "out"], capsys)
    assert code == 2 and needle in err and "np.float64" not in err
    if "settle" in section:
        assert str(cfg) in err  # the step cap names the file
    assert not (tmp_path / "out").exists()


TRACK = """robot: {}
limits: {torque: [0.5, 0.5, 0.5]}
task:
  objective: min_tracking
  duration: %s
  target: {law: sinusoid, center: {point: [0, 0, 1]}, amplitude_deg: [5, 5], frequency: %s}
tracking: {interval: %s}
"""


@pytest.mark.parametrize(
    ("values", "needle"),
    [
        (("1.0e+4", "[0.5, 0.5]", "0.01"), "re-plans"),
        (("0.05", "[0.5, 0.5]", "0.1"), "tracking.interval"),
        (("0.5", "[1.0e+300, 0.5]", "0.01"), "task.target.frequency"),
    ],
)
def test_track_caps_and_ranges_exit_2_before_any_work(tmp_path, capsys, values, needle):
    cfg = write(tmp_path / "t.yaml", TRACK % values)
    code, err = run(["track", cfg, "--out", tmp_path / "out"], capsys)
    assert code == 2 and needle in err
    assert not (tmp_path / "out").exists()


def test_track_names_the_objective_before_the_task_keys(tmp_path, capsys):
    cfg = write(tmp_path / "t.yaml", "robot: {}\ntask: {objective: min_time}\n")
    code, err = run(["track", cfg, "--out", tmp_path / "out"], capsys)
    assert code == 2 and "task.objective" in err and "min_tracking" in err


def test_export_behind_a_file_names_the_file_in_the_way(tmp_path, capsys):
    blocker = write(tmp_path / "out", "a file")
    cfg = write(tmp_path / "c.yaml", "robot: {}\n")
    code, err = run(["export", cfg, "--mjcf", blocker / "robot.xml"], capsys)
    assert code == 2 and "--mjcf" in err and f"{blocker} is a file" in err


def test_a_target_table_has_a_row_cap(tmp_path, capsys, monkeypatch):
    import agile_wrist.motion.tables as tables

    monkeypatch.setattr(tables, "MAX_ROWS", 10)
    rows = "\n".join(f"{k * 0.1},0,0,1" for k in range(20))
    write(tmp_path / "target.csv", "t,x,y,z\n" + rows + "\n")
    cfg = write(
        tmp_path / "t.yaml",
        "robot: {}\ntask:\n  objective: min_tracking\n  duration: 1.0\n"
        "  target: {law: table, file: target.csv}\n",
    )
    code, err = run(["track", cfg, "--out", tmp_path / "out"], capsys)
    assert code == 2 and "more than 10 rows" in err and "target.csv" in err
