"""The MuJoCo export: the model loads, its inverse dynamics is the project's, and a MuJoCo
forward simulation driven by the simulator's torques follows the simulator's motion."""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np
import pytest

from agile_wrist.cli import main
from agile_wrist.config import parse_config
from agile_wrist.model import Model
from agile_wrist.model.orientation import euler_from_matrix
from agile_wrist.motion import cosine_law
from agile_wrist.simulation import simulate
from agile_wrist.tools.mujoco import mjcf

PAYLOAD = {"mass": 0.05, "com": [0, 0, 0.03], "inertia": [[2e-5, 0, 0], [0, 2e-5, 0], [0, 0, 1e-5]]}


def tree_index(m) -> list[int]:
    """For each MuJoCo joint, the index of that joint angle in the model's phi (9)."""
    where = {
        f"phi{k}_{leg}": 3 * i + j
        for i, leg in enumerate("ABC")
        for j, k in enumerate(("10", "21", "32"))
    }
    return [where[m.joint(i).name] for i in range(m.njnt)]


def test_exported_model_loads_with_the_names_and_ranges(tmp_path):
    robot = parse_config({"robot": {"payload": PAYLOAD, "gravity": [0.5, 0, -9.7]}}).robot
    limits = parse_config({"robot": {}, "limits": {"torque": [0.5, 0.4, 0.3]}}).limits
    path = tmp_path / "wrist.xml"
    path.write_text(mjcf(robot, limits))
    m = mujoco.MjModel.from_xml_path(str(path))
    joints = {m.joint(i).name for i in range(m.njnt)}
    assert joints == {"phi10_A", "phi21_A", "phi32_A", "phi10_B", "phi21_B", "phi10_C", "phi21_C"}
    bodies = {m.body(i).name for i in range(m.nbody)}
    assert {"proximal_A", "distal_C", "platform", "payload"} <= bodies
    assert m.neq == 2 and np.allclose(m.opt.gravity, [0.5, 0, -9.7])
    for i, leg in enumerate("ABC"):
        act = m.actuator(f"motor_{leg}")
        assert m.joint(act.trnid[0]).name == f"phi10_{leg}"
        assert np.allclose(act.ctrlrange, [-(0.5, 0.4, 0.3)[i], (0.5, 0.4, 0.3)[i]])
    # joint angle 0 is the home pose: the platform frame is the base frame
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert np.abs(d.xmat[m.body("platform").id].reshape(3, 3) - np.eye(3)).max() < 1e-15
    assert d.nefc == 6 and np.abs(d.efc_pos).max() < 1e-15  # both loops close at home


@pytest.mark.parametrize("which", ["paper", "asymmetric"])
def test_mujoco_inverse_dynamics_equals_the_projects(which, asymmetric_data):
    """mj_inverse of the open tree, projected on the motors by the closed chain's velocity
    map G = dq_tree / dw10, gives the project's torques along the paper's motion."""
    data = {"robot": {"payload": PAYLOAD}} if which == "paper" else asymmetric_data
    robot = parse_config(data).robot
    m = mujoco.MjModel.from_xml_string(mjcf(robot))
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    d = mujoco.MjData(m)
    model = Model(robot)
    t = np.linspace(0, 3, 61)
    motion = cosine_law(t, np.radians([5, 10, 15]), 3.0)
    traj = model.evaluate(t, motion.alpha, motion.dalpha, motion.ddalpha)
    sel = tree_index(m)
    a = ca.SX.sym("a", 3)
    jac = ca.Function(
        "j", [a], [ca.jacobian(model.inverse_kinematics_function()(alpha=a)["phi"], a)]
    )
    worst = 0.0
    for i in range(t.size):
        d.qpos[:], d.qvel[:], d.qacc[:] = traj.phi[i, sel], traj.dphi[i, sel], traj.ddphi[i, sel]
        mujoco.mj_inverse(m, d)
        j = np.asarray(jac(motion.alpha[i]))
        g = j[sel] @ np.linalg.inv(j[[0, 3, 6]])
        worst = max(worst, np.abs(g.T @ d.qfrc_inverse - traj.tau[i]).max())
    assert worst < 1e-9
    assert np.abs(traj.tau).max() > 0.05


def _replay(cfg, result, every: float, xml: str | None = None, column: str = "tau") -> float:
    """The largest gap [deg] between the simulator's motion and a MuJoCo forward simulation
    of the exported plant (`xml`, else the plant's robot without motors) driven by the rows'
    `column` torques, each held until the next row, restarted from the simulator's state
    every `every` seconds."""
    xml = xml or mjcf(cfg.plant_robot, timestep=cfg.simulate.step)
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    model, sel = Model(cfg.plant_robot), tree_index(m)
    platform = m.body("platform").id
    dt = result.t[1] - result.t[0]
    restart, steps = int(round(every / dt)), int(round(dt / cfg.simulate.step))
    worst = 0.0
    for i in range(result.t.size - 1):
        if i % restart == 0:
            start = model.evaluate(
                result.t[i : i + 1],
                result.alpha[i : i + 1],
                result.dalpha[i : i + 1],
                np.zeros((1, 3)),
            )
            mujoco.mj_resetData(m, d)
            d.qpos[:], d.qvel[:] = start.phi[0, sel], start.dphi[0, sel]
            mujoco.mj_forward(m, d)
        d.ctrl[:] = getattr(result, column)[i]
        for _ in range(steps):
            mujoco.mj_step(m, d)
        alpha = euler_from_matrix(d.xmat[platform].reshape(3, 3).T)
        worst = max(worst, np.abs(alpha - result.alpha[i + 1]).max())
    return float(np.degrees(worst))


@pytest.mark.parametrize("feedforward_rate", [None, 10_000.0], ids=["default", "ff-10kHz"])
def test_mujoco_replays_the_simulators_motion_from_its_torque_rows(
    feedforward_rate, asymmetric_data
):
    """The default controller (feed-forward plus PD, 1 kHz, 1e-4 s steps) on an asymmetric
    plant whose payload is 50 % heavier, its centre of mass 7 mm off: MuJoCo driven by the
    tau columns of the rows, held between rows, stays on the simulator's motion (within 1e-6
    deg restarted every 0.1 s, 1e-5 deg every 0.2 s). Before the torque was held per row, the
    feed-forward changed at every RK4 stage and the rows did not hold what drove the plant:
    0.0115 and 0.077 deg on this motion."""
    data = asymmetric_data
    payload = data["robot"]["payload"]
    heavier = {**payload, "mass": 1.5 * payload["mass"]}
    heavier["com"] = [payload["com"][0] + 0.007, *payload["com"][1:]]
    data["motion"] = {"law": "cosine", "amplitude_deg": [5, 10, 15], "period": 3.0}
    data["simulate"] = {"settle": 0.0, "plant": {"robot": {"payload": heavier}}}
    if feedforward_rate is not None:
        data["simulate"]["feedforward_rate"] = feedforward_rate
    cfg = parse_config(data, require_motion=True)
    assert cfg.simulate.controller.feedforward  # the default path
    result = simulate(cfg)
    assert result.ok and result.pointing_error.max() > np.radians(0.01)  # the plant differs
    rows_per_s = feedforward_rate or cfg.simulate.control_rate
    assert result.t[1] - result.t[0] == pytest.approx(1 / rows_per_s, rel=1e-12)
    assert _replay(cfg, result, 0.1) < 1e-6
    assert _replay(cfg, result, 0.2) < 1e-5


def test_a_plant_with_motors_replays_from_its_command_rows(asymmetric_data):
    """With rotor inertia and viscous friction, the torque on a link is not constant over a
    row; the motors' command (tau_cmd, held per row) is. MuJoCo's exported plant carries the
    same motor law (armature N^2 J, damping N^2 b on phi10) and, driven by tau_cmd, replays
    the motion; the link torques tau are the rows' means and do not."""
    data = asymmetric_data
    data["motors"] = {
        "default": {"gear_ratio": 10, "rotor_inertia": 2e-6, "viscous_friction": 1e-5}
    }
    data["motion"] = {"law": "cosine", "amplitude_deg": [5, 10, 15], "period": 3.0, "duration": 1.0}
    heavier = {**data["robot"]["payload"], "mass": 0.45}
    data["simulate"] = {"settle": 0.0, "plant": {"robot": {"payload": heavier}}}
    cfg = parse_config(data, require_motion=True)
    result = simulate(cfg)
    assert result.ok and np.abs(result.tau_cmd - result.tau).max() > 1e-4  # the motors' losses
    xml = mjcf(cfg.plant_robot, cfg.limits, cfg.plant_motors, timestep=cfg.simulate.step)
    assert _replay(cfg, result, 0.1, xml, "tau_cmd") < 1e-6


def test_export_cli_writes_a_loadable_file_and_refuses_bad_paths(tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        "robot: {}\nlimits: {torque: [0.5, 0.5, 0.5]}\nmotors:\n  default: {gear_ratio: 10, "
        "rotor_inertia: 1.0e-6, viscous_friction: 1.0e-6, coulomb_friction: 1.0e-3}\n"
        "simulate: {plant: {robot: {platform: {mass: 0.9}}}}\n"
    )
    out = tmp_path / "sub" / "wrist.xml"
    assert main(["export", str(cfg), "--mjcf", str(out)]) == 0
    m = mujoco.MjModel.from_xml_path(str(out))
    j = m.joint("phi10_B")
    assert m.dof_armature[j.dofadr[0]] == pytest.approx(100 * 1e-6)
    assert m.dof_damping[j.dofadr[0]] == pytest.approx(100 * 1e-6)
    assert m.dof_frictionloss[j.dofadr[0]] == pytest.approx(10 * 1e-3)
    plant = tmp_path / "plant.xml"
    assert main(["export", str(cfg), "--mjcf", str(plant), "--plant"]) == 0
    mp = mujoco.MjModel.from_xml_path(str(plant))
    assert mp.body_mass[mp.body("platform").id] == pytest.approx(0.9)
    assert m.body_mass[m.body("platform").id] == pytest.approx(0.7)
    capsys.readouterr()
    for bad in (str(tmp_path / "wrist.txt"), str(tmp_path)):
        assert main(["export", str(cfg), "--mjcf", bad]) == 2
        assert "--mjcf" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml", "plant.xml", "sub"]


def test_a_massless_body_exports_a_model_mujoco_loads(tmp_path, capsys):
    """The config reader takes `distal: {mass: 0}`; MuJoCo refuses a moving body without mass
    or inertia ("inertia must have positive eigenvalues"). The export writes those bodies with
    a billionth of a kilogram and says so (found by the hostile export test)."""
    path = tmp_path / "c.yaml"
    path.write_text("robot: {distal: {mass: 0.0}}\n")
    out = tmp_path / "r.xml"
    assert main(["export", str(path), "--out", str(out)]) == 0
    assert "3 massless bodies written with 1e-09 kg" in capsys.readouterr().out
    m = mujoco.MjModel.from_xml_path(str(out))
    distal = [m.body(f"distal_{x}").id for x in "ABC"]
    assert np.allclose(m.body_mass[distal], 1e-9) and m.nu == 3


def test_a_negligible_body_exports_a_model_mujoco_loads(tmp_path, capsys):
    """A mass the config reader takes but MuJoCo cannot hold (2e-276 kg: below its smallest
    mass, and an inertia that underflows; found by the hostile export test) is written as a
    massless body, and a principal moment below MuJoCo's smallest (a payload of 1e-16 kg m^2
    about one axis) is raised to MIN_MOMENT: MuJoCo loads both, and keeps the other masses."""
    from agile_wrist.tools.mujoco import MIN_MOMENT

    path = tmp_path / "c.yaml"
    path.write_text(
        "robot:\n  distal: {mass: 1.9628047644058167e-276}\n"
        "  payload: {mass: 0.05, com: [0, 0, 0.03],\n"
        "            inertia: [[2.0e-5, 0, 0], [0, 2.0e-5, 0], [0, 0, 1.0e-16]]}\n"
    )
    out = tmp_path / "r.xml"
    assert main(["export", str(path), "--out", str(out)]) == 0
    assert "3 massless bodies written with 1e-09 kg" in capsys.readouterr().out
    m = mujoco.MjModel.from_xml_path(str(out))
    assert np.allclose(m.body_mass[[m.body(f"distal_{x}").id for x in "ABC"]], 1e-9)
    payload = m.body("payload").id
    assert m.body_mass[payload] == pytest.approx(0.05)
    assert min(m.body_inertia[payload]) == pytest.approx(MIN_MOMENT, rel=1e-6)
