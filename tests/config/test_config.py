"""Config validation: defaults, units, and every kind of bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from agile_wrist import ConfigError, load
from agile_wrist.config import load_config
from agile_wrist.optimal import resolve_targets


def write(tmp_path, text, name="c.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_defaults_are_the_paper_values(tmp_path):
    cfg = load_config(write(tmp_path, "robot: {}\n"))
    r = cfg.robot
    assert r.radius == 0.074
    assert math.isclose(math.sin(r.theta), 1 / math.sqrt(3), rel_tol=1e-15)
    assert math.isclose(r.delta, math.pi / 6) and r.beta == r.gamma == math.pi / 2
    assert [leg.azimuth for leg in r.legs] == [0.0, 2 * math.pi / 3, -2 * math.pi / 3]
    assert [leg.proximal.mass for leg in r.legs] == [0.14] * 3
    assert r.platform.mass == 0.7 and list(r.gravity) == [0, 0, -9.81]
    assert [leg.elbow for leg in r.legs] == [1, 1, 1]
    assert cfg.motion is None


def test_example_config_spells_out_the_defaults():
    a = load_config("configs/staicu_example.yaml")
    d = a.robot
    assert math.isclose(d.theta, math.asin(1 / math.sqrt(3)), rel_tol=1e-15)
    assert np.allclose(
        a.motion.amplitude, [math.pi / 36, math.pi / 18, math.pi / 12], rtol=1e-15, atol=0
    )
    assert a.motion.samples == 301 and a.motion.duration == 3.0


def test_degrees_and_radians_agree(tmp_path):
    a = load_config(write(tmp_path, "robot: {delta_deg: 20, leg_azimuths_deg: [0, 90, 180]}\n"))
    text = (
        f"robot: {{delta: {math.radians(20)!r}, leg_azimuths: [0, {math.pi / 2!r}, {math.pi!r}]}}\n"
    )
    b = load_config(write(tmp_path, text, "d.yaml"))
    assert a.robot.delta == pytest.approx(b.robot.delta, abs=1e-16)
    assert [x.azimuth for x in a.robot.legs] == pytest.approx([x.azimuth for x in b.robot.legs])


def test_python_entry_point():
    model = load("configs/staicu_example.yaml")
    f = model.inverse_dynamics_function()
    assert f.name() == "inverse_dynamics"
    assert f.name_in() == ["alpha", "dalpha", "ddalpha"] and f.name_out() == ["tau"]
    assert f.size_in(0) == (3, 1) and f.size_out(0) == (3, 1)
    assert model.inverse_dynamics_function() is f  # built once


@pytest.mark.parametrize(
    "text, fragments",
    [
        ("robot: {delta: 0.5, delta_deg: 30}\n", ["robot.delta_deg", "line 1", "not both"]),
        ("robot:\n  radius: 0.07\n  radias: 0.07\n", ["robot.radias", "line 3", "unknown key"]),
        ("robot:\n  radius: fast\n", ["robot.radius", "line 2", "number", "'fast'"]),
        ("robot:\n  radius: -0.07\n", ["robot.radius", "> 0", "-0.07"]),
        ("robot:\n  gravity: [0, -9.81]\n", ["robot.gravity", "list of 3 numbers", "[0, -9.81]"]),
        ("robot:\n  proximal: {mass: -0.1}\n", ["robot.proximal.mass", ">= 0", "-0.1"]),
        ("robot:\n  proximal: {mass: 0.1, com: [0, 0, 0]}\n", ["robot.proximal.inertia", "both"]),
        (
            "robot:\n  platform: {mass: 1, com: [0, 0, 0],\n"
            "    inertia: [[1, 2, 0], [0, 1, 0], [0, 0, 1]]}\n",
            ["robot.platform.inertia", "symmetric"],
        ),
        (
            "robot:\n  platform: {mass: 1, com: [0, 0, 0],\n"
            "    inertia: [[-1, 0, 0], [0, 1, 0], [0, 0, 1]]}\n",
            ["robot.platform.inertia", "positive semi-definite"],
        ),
        (
            "robot:\n  platform: {mass: 1, com: [0, 0, 0], inertia: [[1, 0], [0, 1]]}\n",
            ["robot.platform.inertia", "3x3"],
        ),
        ("robot:\n  payload: {mass: 0.1}\n", ["robot.payload.com", "payload needs"]),
        ("robot:\n  legs: {D: {elbow: 1}}\n", ["robot.legs.D", "unknown key"]),
        ("robot:\n  legs: {A: {elbow: 2}}\n", ["robot.legs.A.elbow", "1 or -1"]),
        ("robot:\n  beta_deg: 180\n", ["robot.beta_deg", "< 180"]),
        (
            "robot: {}\nmotion: {law: spiral, amplitude_deg: [1, 1, 1]}\n",
            ["motion.law", "cosine | table", "'spiral'"],
        ),
        ("robot: {}\nmotion: {amplitude_deg: [1, 1, 1], samples: 1}\n", ["motion.samples", ">= 2"]),
        ("robot: {}\nmotion: {amplitude_deg: [1, 1, 1], period: 0}\n", ["motion.period", "> 0"]),
        ("robot: {}\nmotion: {period: 2}\n", ["motion.amplitude_deg", "missing"]),
        ("robot: {}\nmotion: {law: table, file: nowhere.csv}\n", ["motion.file", "existing CSV"]),
        ("robot: {}\nlimits: {torque: [1, 1, -1]}\n", ["limits.torque", "positive"]),
        ("robot: {}\nrobot: {}\n", ["robot", "line 2", "twice"]),
        ("motion: {amplitude_deg: [1, 1, 1]}\n", ["robot", "missing"]),
        ("robot: {}\ntask: {objective: min_time}\n", ["task.goal", "missing"]),
        ("robot: {}\nmotors: {A: {gear_ratio: -2}}\n", ["motors.A.gear_ratio", "> 0", "-2"]),
        ("robot:\n  radius: [0.07\n", ["line", "malformed YAML"]),
        ("robot:\n\tradius: 1\n", ["line 2", "malformed YAML"]),
        ("- 1\n- 2\n", ["top level", "mapping"]),
    ],
)
def test_bad_config_names_key_line_expected_and_got(tmp_path, text, fragments):
    with pytest.raises(ConfigError) as info:
        load_config(write(tmp_path, text))
    message = str(info.value)
    for fragment in fragments:
        assert fragment in message, message


T = "robot: {}\ntask: {objective: min_time, "  # an open task mapping, completed per case
TASK_OK = "robot: {}\ntask:\n  objective: min_time\n  goal: {euler_deg: [1, 2, 3]}\n"


@pytest.mark.parametrize(
    "text, fragments",
    [
        (
            "robot: {}\ntask: {objective: fastest, goal: {euler: [0, 0, 0]}}\n",
            ["task.objective", "min_time | min_torque | min_energy", "'fastest'"],
        ),
        (
            "robot: {}\ntask: {objective: min_torque, goal: {euler: [0, 0, 0]}}\n",
            ["task.duration", "missing", "min_torque"],
        ),
        (
            T + "goal: {point: [0, 0, 0]}}\n",
            ["task.goal.point", "non-zero"],
        ),
        (
            T + "goal: {point: [0, 0, 1], euler: [0, 0, 0]}}\n",
            ["task.goal", "exactly one"],
        ),
        (
            T + "goal: {matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}}\n",
            ["task.goal.matrix", "rotation matrix"],
        ),
        (
            T + "goal: {euler: [0, 0, 0]}, via: {euler: [0, 0, 0]}}\n",
            ["task.via", "list of targets"],
        ),
        (
            T + "goal: {euler: [0, 0, 0]}, via: [{eulr: [0, 0, 0]}]}\n",
            ["task.via[0]", "exactly one"],
        ),
        (
            T + "path: geodesic, rest: false, goal: {euler: [0, 0, 1]}}\n",
            ["task.rest", "geodesic"],
        ),
        (
            "robot: {}\ntask: {objective: excitation, period: 5, margin: 0.7}\n",
            ["task.margin", "<= 0.5", "0.7"],
        ),
        (
            T + "goal: {euler: [0, 0, 1]}, margin: 0.1}\n",  # an excitation's key only
            ["task.margin", "unknown key"],
        ),
        (
            T + "goal: {euler: [0, 0, 1]}, objectve: x}\n",
            ["task.objectve", "unknown key"],
        ),
        (TASK_OK + "solver: {nodes: 2}\n", ["solver.nodes", ">= 4"]),
        (TASK_OK + "solver: {backoff: high}\n", ["solver.backoff", "auto or a number", "high"]),
        (TASK_OK + "solver: {backoff: 0.5}\n", ["solver.backoff", "<= 0.1"]),
        (TASK_OK + "solver: {reachability_factor: 0}\n", ["solver.reachability_factor", ">= 1"]),
        (
            TASK_OK + "solver: {compile: fast}\n",
            ["solver.compile", "auto, true, false or optimized", "fast"],
        ),
        (TASK_OK + "limits: {stall_torque: [1, 1, 1]}\n", ["limits.no_load_speed", "both"]),
        (TASK_OK + "limits: {min_conditioning: 1.5}\n", ["limits.min_conditioning", "< 1"]),
        (TASK_OK + "limits: {speed: [1, 1]}\n", ["limits.speed", "3 numbers"]),
    ],
)
def test_bad_task_config_names_key(tmp_path, text, fragments):
    with pytest.raises(ConfigError) as info:
        load_config(write(tmp_path, text), require_task=True)
    for fragment in fragments:
        assert fragment in str(info.value), str(info.value)


def test_task_targets_in_every_form(tmp_path):
    a = np.array([[0.0, 1, 0], [-1, 0, 0], [0, 0, 1]])  # rz(90 deg), base -> platform
    text = (
        "robot: {}\ntask:\n  objective: min_time\n  start: {euler_deg: [0, 0, 90]}\n"
        f"  goal: {{matrix: {a.tolist()}}}\n"
        "  via: [{point: [0, 0.2, 1]}, {point: [0.2, 0, 1], roll_deg: 10}]\n"
    )
    task = load_config(write(tmp_path, text), require_task=True).task
    start, *_, goal = resolve_targets(task)  # the optimiser's reading of the targets
    assert np.allclose(start.alpha, [0, 0, math.pi / 2])
    assert np.allclose(goal.alpha, [0, 0, math.pi / 2], atol=1e-15)
    assert not task.via[0].is_full and task.via[0].roll is None
    assert task.via[1].is_full and task.via[1].roll == pytest.approx(math.radians(10))
    assert task.rest and task.tilt_cone is None


def test_exponent_without_decimal_point_is_a_number(tmp_path):
    """YAML 1.1 would read 2e-5 as a string; engineers write inertia that way."""
    text = (
        "robot:\n  payload: {mass: 5e-2, com: [0, 0, 3E-2], "
        "inertia: [[2e-5, 0, 0], [0, 2e-5, 0], [0, 0, 1e-5]]}\n  radius: 7.4e-2\n"
    )
    robot = load_config(write(tmp_path, text)).robot
    assert robot.payload.inertia[0, 0] == 2e-5 and robot.payload.mass == 0.05
    assert robot.radius == 0.074 and robot.payload.com[2] == 0.03


def test_backoff_auto_tightens_ipopt_more_than_the_exact_solve(tmp_path):
    auto = load_config(write(tmp_path, TASK_OK), require_task=True).solver
    assert auto.backoff is None
    assert auto.backoff_for(exact=False) == 2e-3 and auto.backoff_for(exact=True) == 1e-4
    given = load_config(write(tmp_path, TASK_OK + "solver: {backoff: 0.01}\n"), require_task=True)
    assert given.solver.backoff_for(exact=True) == given.solver.backoff_for(exact=False) == 0.01


def test_solver_compile_takes_every_mode(tmp_path):
    from agile_wrist.config import CompileMode

    for mode in ("auto", "true", "false", "optimized"):
        cfg = load_config(
            write(tmp_path, TASK_OK + f"solver: {{compile: {mode}}}\n"), require_task=True
        )
        assert cfg.solver.compile is CompileMode(mode)


def test_a_leg_that_names_a_model_starts_from_that_model(tmp_path):
    """Each later layer over the earlier: the leg's own model (else the default's), the
    default's inline fields, the leg's inline fields; nothing of the default's model reaches a
    leg that names its own (a motor must not inherit another motor's ratings)."""
    (tmp_path / "lib.yaml").write_text(
        "big: {gear_ratio: 14, peak_torque: 0.09, stall_torque: 0.12, no_load_speed: 1100}\n"
        "small: {gear_ratio: 5, peak_torque: 0.03, rated_torque: 0.012}\n"
    )
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        "robot: {}\nmotors:\n  library: lib.yaml\n"
        "  default: {model: big, coulomb_friction: 1.0e-3}\n"
        "  B: {coulomb_friction: 2.0e-3}\n"
        "  C: {model: small}\n"
    )
    a, b, c = load_config(cfg).motors.entries
    assert (a.name, a.gear_ratio, a.stall_torque, a.coulomb_friction) == ("big", 14, 0.12, 1e-3)
    assert (b.name, b.stall_torque, b.coulomb_friction) == ("big", 0.12, 2e-3)
    assert c.name == "small" and c.gear_ratio == 5 and c.peak_torque == 0.03
    assert c.stall_torque is None and c.no_load_speed is None  # not big's envelope
    assert c.coulomb_friction == 1e-3  # the default's inline field reaches every motor
    cfg.write_text(cfg.read_text().replace("coulomb_friction: 1.0e-3", "gear_ratio: 20"))
    assert [m.gear_ratio for m in load_config(cfg).motors.entries] == [20, 20, 20]


def test_the_report_example_checks_motor_c_against_its_own_ratings():
    root = Path(__file__).resolve().parents[2]
    config = load_config(root / "configs" / "staicu_report.yaml")
    c = config.motors.entries[2]
    assert c.name == "bldc-22-g5" and c.peak_torque == 0.03
    assert c.stall_torque is None and c.no_load_speed is None
    committed = json.loads((root / "results" / "staicu_report" / "report.json").read_text())
    motor_c = committed["motors"]["C"]
    assert motor_c["motor"] == "bldc-22-g5" and motor_c["torque_limit"] == 0.03
    assert motor_c["stall_torque"] is None and motor_c["no_load_speed"] is None
    assert "envelope" not in motor_c["margins_pct"]
