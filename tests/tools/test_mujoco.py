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


def test_mujoco_forward_follows_the_simulators_motion():
    """MuJoCo driven by the tau columns (PD only, so each is held over its control period),
    restarted from the simulator's state every 0.2 s, stays on the simulator's motion."""
    data = {
        "robot": {"payload": PAYLOAD},
        "motion": {"law": "cosine", "amplitude_deg": [5, 10, 15], "period": 3.0},
        "simulate": {"controller": {"feedforward": False, "bandwidth_hz": 20}, "settle": 0.0},
    }
    cfg = parse_config(data, require_motion=True)
    result = simulate(cfg)
    assert result.ok and result.pointing_error.max() > 1e-3  # a motion worth following
    m = mujoco.MjModel.from_xml_string(mjcf(cfg.robot, timestep=cfg.simulate.step))
    d = mujoco.MjData(m)
    model, sel = Model(cfg.robot), tree_index(m)
    platform = m.body("platform").id
    steps = cfg.simulate.substeps
    worst = 0.0
    for i in range(result.t.size - 1):
        if i % 200 == 0:
            start = model.evaluate(
                result.t[i : i + 1],
                result.alpha[i : i + 1],
                result.dalpha[i : i + 1],
                np.zeros((1, 3)),
            )
            mujoco.mj_resetData(m, d)
            d.qpos[:], d.qvel[:] = start.phi[0, sel], start.dphi[0, sel]
            mujoco.mj_forward(m, d)
        d.ctrl[:] = result.tau[i]
        for _ in range(steps):
            mujoco.mj_step(m, d)
        alpha = euler_from_matrix(d.xmat[platform].reshape(3, 3).T)
        worst = max(worst, np.abs(alpha - result.alpha[i + 1]).max())
    assert np.degrees(worst) < 1e-5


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
