"""Design sweeps on real Dask clusters (worker processes on loopback), results in a real SQLite
file: worker counts agree, a killed worker loses no case, resume runs only what is missing."""

from __future__ import annotations

import contextlib
import dataclasses
import os
import signal
import sqlite3
import threading
import time

import pytest
import yaml

from agile_wrist import sweep
from agile_wrist.cli import main
from agile_wrist.config import read_sweep
from agile_wrist.config.yamlio import load_yaml
from agile_wrist.usecases.sweep import run_case

distributed = pytest.importorskip("distributed")

BASE = {
    "robot": {
        "payload": {
            "mass": 0.05,
            "com": [0, 0, 0.03],
            "inertia": [[2e-5, 0, 0], [0, 2e-5, 0], [0, 0, 1e-5]],
        }
    },
    "motion": {"law": "cosine", "amplitude_deg": [5, 10, 15], "period": 3.0, "samples": 301},
}
TIMING = ("wall_s", "worker")


def make(tmp_path, vary, run="torques", base=None, **extra):
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base or BASE))
    spec = {"base": "base.yaml", "run": run, "vary": vary, **extra}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def stable(rows):
    return [{k: v for k, v in r.items() if k not in TIMING} for r in rows]


@contextlib.contextmanager
def two_workers():
    """A real cluster: scheduler and two single-threaded worker processes on loopback."""
    with (
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            silence_logs=40,
        ) as c,
        distributed.Client(c) as client,
    ):
        yield client


@pytest.fixture(scope="module")
def cluster():
    """Two workers shared by the tests that leave them alive."""
    with two_workers() as client:
        yield client


VARY = {"robot.beta_deg": [80, 90, 100], "robot.payload.mass": {"from": 0.0, "to": 0.1, "steps": 3}}


def test_two_workers_give_the_rows_of_one_and_of_each_case_alone(tmp_path, cluster):
    path = make(tmp_path, VARY)
    two = sweep(path, tmp_path / "two", client=cluster)
    one = sweep(path, tmp_path / "one", workers=1)
    assert two.workers == 2 and one.workers == 1
    assert len(two.rows) == 9 and [r["case_id"] for r in two.rows] == list(range(9))
    assert stable(two.rows) == stable(one.rows)
    assert len({r["worker"] for r in two.rows}) == 2  # both workers took cases
    spec = read_sweep(path)
    base = load_yaml(spec.base)
    for case_id, values in enumerate(spec.cases()):
        alone = run_case(case_id, values, base, str(spec.base), spec.run.value)
        assert stable([alone]) == stable([two.rows[case_id]])
    with sqlite3.connect(tmp_path / "two" / "sweep.db") as db:
        assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        assert db.execute("SELECT COUNT(*) FROM cases WHERE status = 'ok'").fetchone()[0] == 9


def test_a_worker_killed_mid_sweep_loses_no_case_and_counts_none_twice(tmp_path):
    slow = {**BASE, "motion": {**BASE["motion"], "samples": 40001}}  # about 0.3 s a case
    path = make(tmp_path, {"robot.platform.mass": {"from": 0.5, "to": 0.9, "steps": 12}}, base=slow)
    out = tmp_path / "out"
    with two_workers() as client:  # its own: a worker of it is killed
        pids = list(client.run(os.getpid).values())
        killed = []

        def killer():
            deadline = time.time() + 60
            while time.time() < deadline:
                try:
                    with sqlite3.connect(out / "sweep.db") as db:
                        n = db.execute("SELECT COUNT(*) FROM cases").fetchone()[0]
                except sqlite3.Error:
                    n = 0
                if n >= 2:
                    os.kill(pids[0], signal.SIGKILL)
                    killed.append(n)
                    return
                time.sleep(0.02)

        thread = threading.Thread(target=killer)
        thread.start()
        result = sweep(path, out, client=client)
        thread.join()
    assert killed, "the worker was not killed mid-sweep"
    assert killed[0] < 12
    with sqlite3.connect(out / "sweep.db") as db:
        ids = [r[0] for r in db.execute("SELECT case_id FROM cases ORDER BY case_id")]
        statuses = {r[0] for r in db.execute("SELECT status FROM cases")}
    assert ids == list(range(12))  # every case exactly once
    assert statuses == {"ok"}
    assert len(result.rows) == 12


def test_interrupted_sweep_resumes_with_only_the_missing_cases(tmp_path, cluster):
    path = make(tmp_path, VARY)
    out = tmp_path / "out"

    def stop_after_three(done, failed, total, elapsed):
        if done >= 3:
            raise KeyboardInterrupt

    first = sweep(path, out, client=cluster, progress=stop_after_three)
    assert first.interrupted and 3 <= len(first.rows) < 9
    kept = {r["case_id"] for r in first.rows}
    with pytest.raises(Exception, match="--resume"):
        sweep(path, out, client=cluster)  # never overwrites a sweep by accident
    second = sweep(path, out, client=cluster, resume=True)
    assert second.ran == 9 - len(kept)
    assert [r["case_id"] for r in second.rows] == list(range(9))
    full = sweep(path, tmp_path / "fresh", client=cluster)
    assert stable(second.rows) == stable(full.rows)


def test_sweeps_one_after_another_on_one_client_keep_every_case(tmp_path, cluster):
    """The base config is scattered once per sweep under a key of its own: the second sweep of
    the same base must not lose its data when the first one's is released."""
    path = make(tmp_path, VARY)
    for i in range(3):
        result = sweep(path, tmp_path / f"out{i}", client=cluster)
        assert result.counts()["ok"] == 9, result.rows[0]["message"]


def test_a_bad_case_is_a_row_not_the_end(tmp_path, cluster):
    path = make(tmp_path, {"robot.beta_deg": [90, 200]})
    result = sweep(path, tmp_path / "out", client=cluster)
    by_value = {r["robot.beta_deg"]: r for r in result.rows}
    assert by_value[90]["status"] == "ok"
    assert by_value[200]["status"] == "bad_input"
    assert "robot.beta_deg" in by_value[200]["message"]
    assert by_value[200]["peak_torque_max"] is None
    assert result.counts()["bad_input"] == 1


@pytest.mark.parametrize(
    ("vary", "needle"),
    [
        ({"robot.betta_deg": [90]}, "vary.robot.betta_deg"),
        ({"robot.beta_deg": {"from": 90, "to": 80, "steps": 3}}, "vary.robot.beta_deg.to"),
        ({"robot.beta_deg": {"from": 90, "to": 100, "steps": 0}}, "vary.robot.beta_deg.steps"),
        ({"robot.beta_deg": []}, "vary.robot.beta_deg"),
        ({"robot.beta_deg": [{"a": 1}]}, "vary.robot.beta_deg"),
    ],
)
def test_a_bad_sweep_file_exits_2_and_writes_nothing(tmp_path, capsys, vary, needle):
    path = make(tmp_path, vary)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    assert needle in capsys.readouterr().err
    assert not out.exists()


def test_bad_sweep_keys_and_plots_exit_2(tmp_path, capsys):
    for spec, needle in (
        ({"run": "dance"}, "run"),
        ({"plots": [{"x": "robot.beta_deg", "y": "nothing"}]}, "plots[0].y"),
        ({"sample": {"count": 0}}, "sample.count"),
        ({"extra": 1}, "extra"),
    ):
        path = make(tmp_path, VARY, **({} if "run" in spec else {}))
        data = yaml.safe_load(path.read_text())
        data.update(spec)
        path.write_text(yaml.safe_dump(data))
        assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
        assert needle in capsys.readouterr().err
        assert not (tmp_path / "out").exists()


def test_sweep_cli_writes_the_table_the_plots_and_a_summary(tmp_path, capsys):
    path = make(
        tmp_path,
        VARY,
        plots=[
            {"x": "robot.beta_deg", "y": "robot.payload.mass", "value": "peak_torque_max"},
            {"x": "min_margin", "y": "peak_torque_max"},
        ],
    )
    out = tmp_path / "out"
    assert main(["sweep", "-q", str(path), "--out", str(out), "--workers", "2"]) == 0
    text = capsys.readouterr().out
    assert "status: ok 9" in text and "Pareto front" in text and "best peak_torque_max" in text
    names = sorted(p.name for p in out.iterdir())
    assert "sweep.csv" in names and "sweep.db" in names
    assert sum(n.endswith(".png") for n in names) == 2
    lines = (out / "sweep.csv").read_text().splitlines()
    assert len(lines) == 10 and lines[0].startswith("case_id,robot.beta_deg,robot.payload.mass")


def test_sampled_sweeps_are_seeded(tmp_path):
    path = make(tmp_path, VARY, sample={"count": 7, "seed": 3})
    a, b = read_sweep(path).cases(), read_sweep(path).cases()
    assert a == b and len(a) == 7
    assert all(0.0 <= c["robot.payload.mass"] <= 0.1 for c in a)
    assert all(c["robot.beta_deg"] in (80, 90, 100) for c in a)


def test_cases_over_robots_solve_on_the_vm_unless_compilation_is_asked_for():
    """Each case that varies the robot is a new robot: under solver.compile auto it solves
    on the CasADi VM (compiling its C first costs 3 times the VM's solve, measured); a case
    of the same robot, or a base that asks for compilation, is left alone."""
    from agile_wrist.config import CompileMode, load_config
    from agile_wrist.usecases.sweep import on_the_vm_if_new_robots

    config = load_config("configs/reorient_example.yaml", require_task=True)
    assert config.solver.compile is CompileMode.AUTO
    over_robots = on_the_vm_if_new_robots(config, {"robot.beta_deg": 80})
    assert over_robots.solver.compile is CompileMode.OFF
    assert over_robots.robot == config.robot and over_robots.task == config.task
    assert on_the_vm_if_new_robots(config, {"limits.torque": [0.4] * 3}) is config
    asked = dataclasses.replace(
        config, solver=dataclasses.replace(config.solver, compile=CompileMode.ON)
    )
    assert on_the_vm_if_new_robots(asked, {"robot.beta_deg": 80}) is asked
    optimized = dataclasses.replace(
        config, solver=dataclasses.replace(config.solver, compile=CompileMode.OPTIMIZED)
    )
    assert on_the_vm_if_new_robots(optimized, {"robot.beta_deg": 80}) is optimized


def test_an_optimize_sweep_says_what_its_cases_compile():
    """Said before a sweep starts: the VM for new robots under auto, a build per robot under
    true, the longer optimised one under optimized, nothing where the robot does not vary."""
    from pathlib import Path

    from agile_wrist.config import RunKind, SweepSpec
    from agile_wrist.usecases.sweep import solving_note

    def note(mode, vary):
        spec = SweepSpec(Path("sweep.yaml"), Path("base.yaml"), RunKind.OPTIMIZE, vary)
        return solving_note(spec, {"solver": {"compile": mode}})

    robots = {"robot.beta_deg": [80, 90]}
    assert "CasADi VM" in note("auto", robots)
    assert "compiles its robot's C" in note(True, robots)
    assert "optimized, about 8 s a robot" in note("optimized", robots)
    assert note("optimized", {"limits.torque": [[0.4] * 3]}) is None


def test_the_command_line_says_what_it_compiles_and_keeps_dask_quiet(tmp_path):
    """Run as a user runs it: the cluster's own INFO lines stay out of the terminal (the
    sweep sets them to WARNING, after importing distributed, whose import resets them), and
    an optimize sweep over robots says before it starts that its cases solve on the VM."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    path = make(tmp_path, {"robot.beta_deg": [80, 90]}, run="optimize", base=_optimize_base())
    out = subprocess.run(
        [sys.executable, "-m", "agile_wrist", "sweep", str(path), "--out", str(tmp_path / "o"),
         "--workers", "1", "--no-plots"],
        cwd=root, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "distributed." not in out.stderr and "tornado" not in out.stderr
    assert "each solves on the CasADi VM" in out.stderr
    assert "status: ok 2" in out.stdout


def _optimize_base() -> dict:
    return {
        "robot": {},
        "limits": {"torque": [0.5, 0.5, 0.5]},
        "task": {"objective": "min_time", "goal": {"euler_deg": [5, 5, 5]}},
        "solver": {"nodes": 20},
    }
