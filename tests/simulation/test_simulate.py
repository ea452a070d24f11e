"""Closed-loop simulation: forward dynamics against inverse dynamics, the integrator's order,
a perfect plant, model error, saturation, sensors, and the command line."""

from __future__ import annotations

import copy
import csv
import json
import math

import casadi as ca
import numpy as np
import pytest

from agile_wrist.cli import main
from agile_wrist.config import parse_config
from agile_wrist.model import Model
from agile_wrist.model.orientation import euler_to_matrix
from agile_wrist.simulation import SimulationStatus, simulate

PAYLOAD = {"mass": 0.05, "com": [0, 0, 0.03], "inertia": [[2e-5, 0, 0], [0, 2e-5, 0], [0, 0, 1e-5]]}
PAPER = {
    "robot": {"payload": PAYLOAD},
    "motion": {"law": "cosine", "amplitude_deg": [5, 10, 15], "period": 3.0},
}


def config(simulate_section=None, **sections):
    data = copy.deepcopy(PAPER)
    data.update(copy.deepcopy(sections))
    data["simulate"] = simulate_section or {}
    return parse_config(data, require_motion=True)


def max_deg(x):
    return float(np.degrees(np.max(x)))


# -- forward dynamics -----------------------------------------------------------------------
@pytest.mark.parametrize("which", ["paper", "asymmetric"])
def test_forward_dynamics_inverts_inverse_dynamics(
    which, paper_model, asym_model, rng, cone_poses, well_conditioned
):
    """FD(alpha, dalpha, ID(alpha, dalpha, ddalpha)) = ddalpha at random states."""
    model = paper_model if which == "paper" else asym_model
    fd, inv = model.forward_dynamics_function(), model.inverse_dynamics_function()
    poses = well_conditioned(model, cone_poses(rng, 12, tilt_deg=25, roll_deg=25))
    assert len(poses) >= 6
    for al in poses:
        dal, ddal = rng.normal(scale=2.0, size=3), rng.normal(scale=20.0, size=3)
        back = np.asarray(fd(al, dal, inv(al, dal, ddal))).ravel()
        assert np.abs(back - ddal).max() <= 1e-9 * np.abs(ddal).max()


def test_mass_matrix_is_the_jacobian_of_the_torques_in_the_accelerations(asym_model, rng):
    """tau(a + h e_j) - tau(a - h e_j) = 2 h M e_j exactly (the torques are affine in a)."""
    m_fun, inv = asym_model.mass_matrix_function(), asym_model.inverse_dynamics_function()
    al, dal, ddal = rng.normal(scale=0.2, size=3), rng.normal(size=3), rng.normal(size=3)
    m = np.asarray(m_fun(al))
    for j in range(3):
        e = np.eye(3)[j]
        diff = np.asarray(inv(al, dal, ddal + e) - inv(al, dal, ddal - e)).ravel() / 2
        assert np.abs(diff - m[:, j]).max() < 1e-12 * np.abs(m).max()


# -- the integrator -------------------------------------------------------------------------
def _coasting(tmp_path, step, rate=100):
    """No gravity, no friction, no torque, starting with the velocity of a table's first row."""
    path = tmp_path / "coast.csv"
    t = np.linspace(0, 1, 11)
    rates = np.array([1.5, -1.0, 2.0])
    rows = [[ti, *(0.05 * np.array([1, -1, 2]) + rates * ti), *rates] for ti in t]
    path.write_text(
        "t,alpha1,alpha2,alpha3,dalpha1,dalpha2,dalpha3\n"
        + "\n".join(",".join(repr(float(x)) for x in r) for r in rows)
        + "\n"
    )
    data = {
        "robot": {"gravity": [0, 0, 0], "payload": PAYLOAD},
        "motion": {"law": "table", "file": str(path)},
        "simulate": {
            "control_rate": rate,
            "step": step,
            "settle": 0.0,
            "controller": {"feedforward": False, "kp": [0, 0, 0], "kd": [0, 0, 0]},
        },
    }
    result = simulate(parse_config(data, require_motion=True))
    assert result.status is SimulationStatus.TRACKED or result.status is SimulationStatus.EXCEEDED
    energy = Model(parse_config(data).robot).energy_function()
    kinetic = np.array(
        [float(energy(a, v)[0]) for a, v in zip(result.alpha, result.dalpha, strict=True)]
    )
    assert np.abs(result.tau).max() < 1e-15  # nothing drives the plant (round-off)
    return np.abs(kinetic - kinetic[0]).max() / kinetic[0], result


def test_kinetic_energy_is_kept_to_the_integrators_order(tmp_path):
    """A free wrist keeps its kinetic energy; RK4's drift falls 16x when the step halves."""
    drift, result = _coasting(tmp_path, 1e-2)
    half, _ = _coasting(tmp_path, 5e-3)
    assert result.t[-1] == pytest.approx(1.0)
    assert np.abs(result.dalpha).max() > 1.0  # it really moves
    assert 1e-10 < drift < 1e-4
    assert 12 < drift / half < 20


# -- a perfect plant ------------------------------------------------------------------------
def test_perfect_plant_follows_on_feed_forward_alone():
    """The nominal model's torques alone keep a perfect plant on the reference as long as the
    open loop allows (0.5 s), within what holding them over each control period costs.

    The feed-forward is held at each period's middle, as a digital controller holds its
    command: the hold leaves an error of second order in the period, about T^2 / 24 of the
    torque's change, which the open-loop unstable wrist grows. Measured: 5.3e-4 deg at 1 kHz
    over 0.5 s, exactly 4x less at 2 kHz, and 100x less with the feed-forward updated at
    10 kHz. The test asserts 1e-3 deg at 1 kHz and the second order (a ratio of 4 +- 2 %)."""

    def run(**sim):
        cfg = config(
            {"settle": 0.0, "controller": {"kp": [0, 0, 0], "kd": [0, 0, 0]}, **sim},
            motion={"law": "cosine", "amplitude_deg": [5, 10, 15], "period": 3.0, "duration": 0.5},
        )
        result = simulate(cfg)
        assert result.ok
        return max_deg(result.orientation_error), max_deg(result.pointing_error)

    orientation, pointing = run()
    assert 1e-5 < orientation < 1e-3 and pointing < 1e-3
    faster, _ = run(control_rate=2000)
    assert orientation / faster == pytest.approx(4.0, rel=0.02)
    updated, _ = run(feedforward_rate=10_000)
    assert orientation / updated == pytest.approx(100.0, rel=0.05)


def test_perfect_plant_with_pd_follows_the_whole_motion():
    result = simulate(config({"controller": {"kp": [2, 2, 2], "kd": [0.05, 0.05, 0.05]}}))
    assert result.ok and result.t[-1] == pytest.approx(3.1)
    assert max_deg(result.orientation_error) < 1e-6
    assert not result.saturated.any()


def test_without_feedback_the_open_loop_falls_away():
    """The platform's centre of mass is above O: without feedback small errors grow."""
    result = simulate(config({"controller": {"kp": [0, 0, 0], "kd": [0, 0, 0]}}))
    assert max_deg(result.orientation_error) > 1e-3 or result.status is SimulationStatus.SINGULAR


# -- model error, saturation, sensors -------------------------------------------------------
def test_heavier_payload_errs_and_stiffer_gains_reduce_the_error():
    soft = simulate(
        config(
            {"controller": {"bandwidth_hz": 8}, "plant": {"robot": {"payload": {"mass": 0.075}}}}
        )
    )
    stiff = simulate(
        config(
            {"controller": {"bandwidth_hz": 30}, "plant": {"robot": {"payload": {"mass": 0.075}}}}
        )
    )
    assert soft.ok and stiff.ok
    assert max_deg(soft.pointing_error) > 1e-3  # the model error shows
    assert max_deg(stiff.pointing_error) < 0.5 * max_deg(soft.pointing_error)


def test_torque_limit_below_the_peak_saturates_and_errs_more():
    plant = {"controller": {"bandwidth_hz": 20}, "plant": {"robot": {"payload": {"mass": 0.075}}}}
    free = simulate(config(plant))
    peak = np.abs(free.tau).max(axis=0)
    limited = simulate(config(plant, limits={"torque": (0.9 * peak).tolist()}))
    assert not free.saturated.any()
    sat = limited.saturated_time()
    assert max(sat.values()) > 0
    assert np.all(np.abs(limited.tau) <= 0.9 * peak * (1 + 1e-9))  # clipped at the limit
    assert limited.pointing_error.max() > free.pointing_error.max()


def test_pd_gains_from_bandwidth_are_critically_damped_on_the_motor_side_inertia():
    cfg = config({"controller": {"bandwidth_hz": 15}})
    result = simulate(cfg)
    model = Model(cfg.robot)
    a = ca.SX.sym("a", 3)
    phi10 = model.inverse_kinematics_function()(alpha=a)["phi"][0::3]
    jac = np.asarray(ca.Function("j", [a], [ca.jacobian(phi10, a)])(np.zeros(3)))
    inertia = np.diag(np.asarray(model.mass_matrix_function()(np.zeros(3))) @ np.linalg.inv(jac))
    omega = 2 * math.pi * 15
    assert np.allclose(result.info["controller"]["kp"], inertia * omega**2, rtol=1e-12)
    assert np.allclose(result.info["controller"]["kd"], 2 * inertia * omega, rtol=1e-12)


def test_coarse_encoder_costs_accuracy():
    base = {"controller": {"bandwidth_hz": 20, "derivative_cutoff_hz": 100}}
    exact = simulate(config(base))
    coarse = simulate(config({**base, "encoder_counts": 512}))
    q = coarse.info["encoder_quantum_rad"][0]
    assert q == pytest.approx(2 * math.pi / 512)
    assert coarse.pointing_error.max() > 100 * exact.pointing_error.max()
    # the controller saw whole counts: the command jumps at every count, not smoothly
    assert (
        np.abs(np.diff(coarse.tau_cmd, axis=0)).max()
        > 10 * np.abs(np.diff(exact.tau_cmd, axis=0)).max()
    )


def test_initial_error_is_pulled_in():
    result = simulate(
        config({"initial_error_deg": [0.5, -0.5, 0.3], "controller": {"bandwidth_hz": 20}})
    )
    assert max_deg(result.orientation_error[:1]) > 0.4
    assert max_deg(result.orientation_error[-100:]) < 0.01


def test_a_plant_that_falls_into_a_singularity_stops_there_and_says_so():
    cfg = config(
        {"controller": {"kp": [0, 0, 0], "kd": [0, 0, 0]}, "settle": 2.0},
        motion={"law": "cosine", "amplitude_deg": [5, 10, 15], "period": 3.0},
    )
    result = simulate(cfg)
    assert result.status is SimulationStatus.SINGULAR
    assert "t = " in result.message and ("leg" in result.message or "legs" in result.message)
    assert np.isfinite(result.table()[1]).all()


# -- the command line -----------------------------------------------------------------------
def write(tmp_path, text, name="sim.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


SIM_YAML = """robot:
  payload: {mass: 0.05, com: [0, 0, 0.03], inertia: [[2e-5, 0, 0], [0, 2e-5, 0], [0, 0, 1e-5]]}
motion: {law: cosine, amplitude_deg: [5, 10, 15], period: 3.0, duration: 1.0}
task: {objective: min_time, goal: {euler_deg: [0, 0, 0]}, camera_axis: [0, 0.2, 1]}
simulate:
  controller: {bandwidth_hz: 20}
  plant: {robot: {payload: {mass: 0.08}}}
"""


def test_simulate_end_to_end_and_an_independent_pointing_error(tmp_path):
    out = tmp_path / "out"
    assert main(["simulate", str(write(tmp_path, SIM_YAML)), "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "motor_angles.png",
        "simulation.csv",
        "simulation.json",
        "torques.png",
        "tracking_error.png",
    ]
    with open(out / "simulation.csv") as fh:
        rows = list(csv.DictReader(fh))
    header = list(rows[0])
    expected = (
        ["t"]
        + [f"{c}{i}" for c in ("alpha", "dalpha", "alpha_ref") for i in (1, 2, 3)]
        + [
            f"{c}_{x}"
            for c in ("phi10", "phi10_ref", "w10", "tau_cmd", "tau", "saturated")
            for x in "ABC"
        ]
        + ["pointing_error_deg", "orientation_error_deg"]
        + [f"{c}_{x}" for c in ("drive", "phi10_meas") for x in "ABC"]
    )
    assert header == expected
    cam = np.array([0, 0.2, 1.0]) / np.linalg.norm([0, 0.2, 1.0])
    for row in rows[::97]:
        a = euler_to_matrix([float(row[f"alpha{i}"]) for i in (1, 2, 3)])
        r = euler_to_matrix([float(row[f"alpha_ref{i}"]) for i in (1, 2, 3)])
        u, v = a.T @ cam, r.T @ cam
        angle = math.degrees(math.atan2(np.linalg.norm(np.cross(u, v)), u @ v))
        assert float(row["pointing_error_deg"]) == pytest.approx(angle, rel=1e-6, abs=1e-12)
    summary = json.loads((out / "simulation.json").read_text())
    assert summary["status"] == "tracked"
    for key in (
        "max_pointing_error_deg",
        "rms_pointing_error_deg",
        "max_orientation_error_deg",
        "final_orientation_error_deg",
        "saturated_time_s",
        "sim_time_s",
        "wall_time_s",
    ):
        assert key in summary
    assert set(summary["saturated_time_s"]) == {"A", "B", "C"}
    assert summary["max_pointing_error_deg"] == pytest.approx(
        max(float(r["pointing_error_deg"]) for r in rows)
    )


def test_exceeded_bound_exits_1_and_says_so(tmp_path, capsys):
    text = SIM_YAML + "  max_pointing_error_deg: 1.0e-4\n"
    out = tmp_path / "out"
    assert main(["simulate", str(write(tmp_path, text)), "--out", str(out), "--no-plots"]) == 1
    assert "exceeded" in capsys.readouterr().err
    assert json.loads((out / "simulation.json").read_text())["status"] == "exceeded"


def test_simulate_follows_a_trajectory_file(tmp_path):
    traj = tmp_path / "traj"
    cfg = write(tmp_path, "robot: {}\nmotion: {amplitude_deg: [2, 3, 4], period: 1.0}\n", "m.yaml")
    assert main(["torques", str(cfg), "--out", str(traj), "--no-plots"]) == 0
    sim = write(tmp_path, "robot: {}\nsimulate: {controller: {bandwidth_hz: 20}, settle: 0}\n")
    out = tmp_path / "out"
    code = main(
        [
            "simulate",
            str(sim),
            "--trajectory",
            str(traj / "torques.csv"),
            "--out",
            str(out),
            "--no-plots",
        ]
    )
    assert code == 0
    summary = json.loads((out / "simulation.json").read_text())
    assert summary["sim_time_s"] == pytest.approx(1.0)
    assert summary["max_orientation_error_deg"] < 1e-6  # a perfect plant with feed-forward


@pytest.mark.parametrize(
    ("section", "needle"),
    [
        ("simulate: {control_rate: -5}\n", "simulate.control_rate"),
        ("simulate: {step: 3.0e-4}\n", "simulate.step"),
        ("simulate: {controller: {kp: [1, 1, 1]}}\n", "simulate.controller.kd"),
        (
            "simulate: {controller: {kp: [1, 1, 1], kd: [0, 0, 0], bandwidth_hz: 5}}\n",
            "bandwidth_hz",
        ),
        ("simulate: {controller: {kp: [1, 1], kd: [0, 0, 0]}}\n", "simulate.controller.kp"),
        (
            "simulate: {plant: {robot: {payload: {mass: -1}}}}\n",
            "simulate.plant.robot.payload.mass",
        ),
        ("simulate: {plant: {robot: {radius: 0}}}\n", "simulate.plant.robot.radius"),
        (
            "simulate: {plant: {motors: {default: {gear_ratio: 0}}}}\n",
            "simulate.plant.motors.default.gear_ratio",
        ),
        ("simulate: {plant: {wheels: 4}}\n", "simulate.plant.wheels"),
        ("simulate: {encoder_counts: 0}\n", "simulate.encoder_counts"),
        ("simulate: {initial_error_deg: [1, 2]}\n", "simulate.initial_error_deg"),
        ("simulate: {max_pointing_error_deg: -1}\n", "simulate.max_pointing_error_deg"),
        ("simulate: {controler: {}}\n", "simulate.controler"),
        ("simulate: {feedforward_rate: 1500}\n", "simulate.feedforward_rate"),
        ("simulate: {feedforward_rate: 500}\n", "simulate.feedforward_rate"),
        ("simulate: {feedforward_rate: 30000}\n", "simulate.feedforward_rate"),
        ("simulate: {feedforward_rate: -1}\n", "simulate.feedforward_rate"),
    ],
)
def test_bad_simulate_sections_exit_2_name_the_key_and_write_nothing(
    tmp_path, capsys, section, needle
):
    text = "robot: {}\nmotion: {amplitude_deg: [1, 1, 1]}\n" + section
    out = tmp_path / "out"
    assert main(["simulate", str(write(tmp_path, text)), "--out", str(out)]) == 2
    assert needle in capsys.readouterr().err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["sim.yaml"]


def test_feedforward_rate_writes_a_row_per_update_and_holds_each(tmp_path, capsys):
    """simulation.csv has a row at each feed-forward update; the command changes from row to
    row and the PD part only at the control samples (every 10th row)."""
    text = (
        "robot: {}\nmotion: {amplitude_deg: [5, 10, 15], period: 3.0, duration: 0.2}\n"
        "simulate: {feedforward_rate: 10000, settle: 0.0}\n"
    )
    out = tmp_path / "out"
    assert main(["simulate", str(write(tmp_path, text)), "--out", str(out), "--no-plots"]) == 0
    rows = np.loadtxt(out / "simulation.csv", delimiter=",", skiprows=1)
    summary = json.loads((out / "simulation.json").read_text())
    assert summary["feedforward_rate"] == 10000 and summary["control_rate"] == 1000
    assert rows.shape[0] == 2001 and np.allclose(np.diff(rows[:, 0]), 1e-4, rtol=1e-9)
    capsys.readouterr()


def test_bad_trajectory_file_exits_2_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,alpha1,alpha2,alpha3\n0,0,0,0\n0,0,0,0\n")
    cfg = write(tmp_path, "robot: {}\n")
    out = tmp_path / "out"
    assert main(["simulate", str(cfg), "--trajectory", str(bad), "--out", str(out)]) == 2
    assert "column t" in capsys.readouterr().err
    assert not out.exists()
