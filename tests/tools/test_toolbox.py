"""Kinematics toolbox: forward kinematics, working modes, workspace maps, drawings."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import minimize, root

from agile_wrist.cli import main
from agile_wrist.model import Model, inverse_condition_numbers
from agile_wrist.model.orientation import euler_to_matrix
from agile_wrist.tools import ForwardKinematics

AGILE_EYE = {"robot": {"delta": 0, "legs": {n: {"elbow": 1} for n in "ABC"}}}


@pytest.fixture(scope="module")
def fk_paper(robot_from):
    return ForwardKinematics(Model(robot_from({"robot": {}})))


def test_forward_of_inverse_and_inverse_of_forward(fk_paper, rng, cone_poses, well_conditioned):
    model = fk_paper.model
    ik = model.inverse_kinematics_function()
    for alpha in well_conditioned(model, cone_poses(rng, 12, tilt_deg=30, roll_deg=30)):
        motors = np.asarray(ik(alpha=alpha)["phi"]).ravel()[0::3]
        solutions = fk_paper.solve_all(motors)
        home = solutions[0]
        assert home.home and home.elbows == (1, 1, 1)
        assert np.abs(euler_to_matrix(home.euler) - euler_to_matrix(alpha)).max() < 1e-12
        for sol in solutions:  # every assembly mode closes and has these motor angles
            assert sol.residual < 1e-12
            assert np.abs(np.angle(np.exp(1j * (sol.phi[0::3] - motors)))).max() < 1e-12
        # tracking from a nearby orientation, as in a control loop
        tracked = fk_paper.track(motors, alpha + 0.02)
        assert np.abs(euler_to_matrix(tracked) - euler_to_matrix(alpha)).max() < 1e-12


def _brute_force_count(robot, motors, starts=300, seed=0):
    """Assembly modes by Newton from many random orientations (independent of fk.py):
    z2 of each leg from its motor angle, platform axes p, equations z2 . Q p = cos(gamma)."""
    from scipy.spatial.transform import Rotation

    def rz(p):
        c, s = math.cos(p), math.sin(p)
        return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1.0]])

    def ry(p):
        c, s = math.cos(p), math.sin(p)
        return np.array([[c, 0, -s], [0, 1.0, 0], [s, 0, c]])

    t1, t2 = ry(math.pi / 2), np.diag([-1.0, -1.0, 1.0])
    z2, p = [], []
    for leg, phi in zip(robot.legs, motors, strict=True):
        a10 = rz(phi) @ t1 @ ry(robot.theta) @ rz(leg.azimuth)
        z2.append(a10.T @ [-math.sin(robot.beta), 0, math.cos(robot.beta)])
        home = (
            ry(robot.gamma)
            @ rz(robot.delta)
            @ ry(robot.beta)
            @ t2
            @ t1
            @ ry(robot.theta)
            @ rz(leg.azimuth)
        )
        p.append(home[2])

    def eqs(v):
        q = Rotation.from_rotvec(v).as_matrix()
        return [z2[i] @ q @ p[i] - math.cos(robot.gamma) for i in range(3)]

    found = []
    rng = np.random.default_rng(seed)
    for q0 in Rotation.random(starts, random_state=rng):
        sol = root(eqs, q0.as_rotvec(), method="hybr", tol=1e-14)
        if sol.success and np.abs(eqs(sol.x)).max() < 1e-10:
            q = Rotation.from_rotvec(sol.x).as_matrix()
            if all(np.abs(q - f).max() > 1e-6 for f in found):
                found.append(q)
    return len(found)


@pytest.mark.parametrize("seed", range(4))
def test_number_of_assembly_modes_matches_brute_force(fk_paper, seed):
    rng = np.random.default_rng(100 + seed)
    motors = rng.uniform(-0.8, 0.8, 3)
    assert len(fk_paper.solve_all(motors)) == _brute_force_count(fk_paper.r, motors)


def test_agile_eye_conditioning_reaches_one_and_zero(robot_from):
    model = Model(robot_from(AGILE_EYE))
    kin = model.evaluation_function()

    def inv_cond(alpha):
        """The package's measure: inverse condition number of K, 0 where K is undefined."""
        out = kin(alpha=alpha, dalpha=np.zeros(3), ddalpha=np.zeros(3))
        jac = np.asarray(out["jacobian"])[None]
        return float(inverse_condition_numbers(jac, np.asarray(out["leg_det"]).reshape(1, 3))[0])

    assert inv_cond(np.zeros(3)) < 1e-8  # home: every leg folded flat
    traj = model.evaluate([0.0], [np.zeros(3)], [np.zeros(3)], [np.zeros(3)], min_conditioning=0.0)
    assert traj.conditioning[0] < 1e-8
    best = max(
        (
            minimize(
                lambda a: -inv_cond(a),
                x0,
                method="Nelder-Mead",
                options={"xatol": 1e-10, "fatol": 1e-13, "maxiter": 4000},
            )
            for x0 in np.random.default_rng(5).uniform(-1.2, 1.2, (6, 3))
        ),
        key=lambda r: -r.fun,
    )
    assert -best.fun == pytest.approx(1.0, abs=1e-6)


def test_motion_through_a_serial_singularity_names_the_working_mode(tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        "robot: {delta: 0, legs: {A: {elbow: 1}, B: {elbow: -1}, C: {elbow: 1}}}\n"
        "motion: {amplitude_deg: [2, 2, 2], samples: 5}\n"
    )
    assert main(["torques", str(cfg), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "serial singularity" in err and "switch its working mode" in err


def test_fk_cli_json(tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("robot: {}\n")
    assert main(["fk", str(cfg), "--motors-deg", "10", "-5", "20", "--json"]) == 0
    solutions = json.loads(capsys.readouterr().out)
    assert solutions[0]["mode"]["home_assembly"] is True
    assert all(len(s["euler"]) == 3 and len(s["phi"]) == 9 for s in solutions)
    assert np.allclose([s["phi"][0] for s in solutions], math.radians(10), atol=1e-12)
    assert main(["fk", str(cfg), "--motors", "0.1", "0", "0"]) == 0
    assert "home assembly" in capsys.readouterr().out


def test_workspace_maps_from_a_small_config(tmp_path):
    from PIL import Image

    cfg = tmp_path / "c.yaml"
    cfg.write_text("robot: {}\nlimits: {torque: [0.5, 0.5, 0.5]}\n")
    out = tmp_path / "ws"
    assert (
        main(
            [
                "workspace",
                str(cfg),
                "--out",
                str(out),
                "--tilt-steps",
                "4",
                "--azimuth-steps",
                "6",
                "--roll-deg",
                "0",
                "20",
            ]
        )
        == 0
    )
    rows = (out / "workspace.csv").read_text().strip().split("\n")
    assert len(rows) == 1 + 2 * 4 * 6 and "nan" not in "".join(rows).lower()
    header = rows[0].split(",")
    assert {
        "conditioning",
        "serial_measure",
        "parallel_measure",
        "static_torque_A",
        "max_acceleration",
        "kind",
    } <= set(header)
    for name in ("conditioning", "serial", "static_torque", "max_acceleration"):
        image = Image.open(out / f"{name}.png")
        assert image.size[0] > 400 and image.size[1] > 300
        assert np.asarray(image).std() > 5  # not a blank picture


def test_workspace_acceleration_is_what_the_torques_allow(robot_from):
    """Accelerating at the reported value in any direction keeps every motor within its limit
    and puts one at it in the weakest direction; where gravity alone needs more than the
    limit the map says 0."""
    from agile_wrist.model.kinematics import euler_rate_matrix
    from agile_wrist.tools.workspace import fibonacci_sphere, workspace_map

    model = Model(robot_from({"robot": {}}))
    ws = workspace_map(
        model, tilt_steps=2, azimuth_steps=3, rolls=[0.0], torque_limits=[0.5, 0.5, 0.5]
    )
    f = model.inverse_dynamics_function()
    alpha, a_max = ws.alpha[0, 0, 1], ws.max_acceleration[0, 0, 1]  # tilt 0
    e = np.asarray(euler_rate_matrix(alpha), float)
    usage = [
        np.abs(np.asarray(f(alpha, np.zeros(3), np.linalg.solve(e, a_max * n)))).max() / 0.5
        for n in fibonacci_sphere(500)
    ]
    assert a_max > 0 and max(usage) == pytest.approx(1.0, abs=1e-9)
    # at 60 deg tilt motor C needs more than 0.5 N m to hold the pose: nothing is left
    held = np.abs(np.asarray(f(ws.alpha[0, 1, 1], np.zeros(3), np.zeros(3)))).max()
    assert held > 0.5 and ws.max_acceleration[0, 1, 1] == 0.0


@pytest.mark.parametrize("suffix, size", [(".gif", (200, 160)), (".png", (320, 240))])
def test_drawings_and_animations_have_the_requested_size(tmp_path, suffix, size):
    from PIL import Image

    cfg = tmp_path / "c.yaml"
    cfg.write_text("robot: {}\nmotion: {amplitude_deg: [5, 10, 15], samples: 31}\n")
    out = tmp_path / f"wrist{suffix}"
    args = [
        "animate",
        str(cfg),
        "--out",
        str(out),
        "--frames",
        "4",
        "--size",
        f"{size[0]}x{size[1]}",
    ]
    if suffix == ".png":
        args += ["--pose-deg", "10", "20", "30"]
    assert main(args) == 0
    image = Image.open(out)
    assert image.size == size
    if suffix == ".gif":
        assert image.n_frames == 4
    assert np.asarray(image.convert("L")).std() > 5
