"""The flat Python API gives what the command line writes, number for number."""

from __future__ import annotations

import json

import numpy as np
import pytest

import agile_wrist
from agile_wrist.cli import main
from agile_wrist.motion import sample_motion, trajectory_csv

STAICU = "configs/staicu_example.yaml"
REPORT = "configs/staicu_report.yaml"


def test_public_names_are_the_functions_and_types():
    import agile_wrist.optimal.solve  # noqa: F401  (importing submodules must not shadow them)
    import agile_wrist.reports.html  # noqa: F401

    assert callable(agile_wrist.report) and callable(agile_wrist.optimize)
    for name in agile_wrist.__all__:
        assert hasattr(agile_wrist, name), name


def test_no_public_name_hides_a_subpackage():
    """`import agile_wrist.simulation.run as r` must work: a function named like a subpackage
    would replace it on the package (agile_wrist.simulate is the function, .simulation the room)."""
    import importlib
    import pkgutil
    import types

    for info in pkgutil.iter_modules(agile_wrist.__path__):
        if info.ispkg:
            importlib.import_module(f"agile_wrist.{info.name}")
            assert isinstance(getattr(agile_wrist, info.name), types.ModuleType), info.name
    import agile_wrist.simulation.run as run  # noqa: F401


def test_torques_through_the_api_equal_the_command_line(tmp_path):
    assert main(["torques", STAICU, "--out", str(tmp_path / "out"), "--no-plots"]) == 0
    config = agile_wrist.load_config(STAICU)
    motion = sample_motion(config.motion)
    traj = agile_wrist.load(STAICU).evaluate(motion.t, motion.alpha, motion.dalpha, motion.ddalpha)
    assert (tmp_path / "out" / "torques.csv").read_text() == trajectory_csv(traj)


def test_report_through_the_api_equals_the_command_line(tmp_path):
    assert main(["report", REPORT, "--out", str(tmp_path / "out"), "--no-plots"]) == 1
    config = agile_wrist.load_config(REPORT)
    data = agile_wrist.report(agile_wrist.Model(config.robot), config)
    written = json.loads((tmp_path / "out" / "report.json").read_text())
    assert written == json.loads(json.dumps(data.to_json()))
    assert not data.feasible and written["feasible"] is False


@pytest.mark.slow
def test_optimize_through_the_api_equals_the_command_line(tmp_path):
    path = tmp_path / "task.yaml"
    path.write_text(
        "robot: {}\ntask: {objective: min_time, path: geodesic, goal: {euler_deg: [10, 20, 30]}}\n"
        "limits: {torque: [0.5, 0.5, 0.5], speed: [30, 30, 30]}\nsolver: {nodes: 30}\n"
    )
    assert main(["optimize", "-q", str(path), "--out", str(tmp_path / "out"), "--no-plots"]) == 0
    config = agile_wrist.load_config(path)
    result = agile_wrist.optimize(agile_wrist.Model(config.robot), config)
    assert result.status is agile_wrist.SolveStatus.SOLVED
    solution = json.loads((tmp_path / "out" / "solution.json").read_text())
    assert solution["duration"] == result.duration
    assert (tmp_path / "out" / "trajectory.csv").read_text() == trajectory_csv(result.trajectory)
    assert np.isfinite(result.objective_value)
