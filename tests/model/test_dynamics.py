"""Inverse dynamics (15)-(16) by virtual power against Lagrange's equations, power balance,
symmetry, zero and static cases."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from oracles.lagrange import LagrangeWrist

from agile_wrist.model import Model, robot_bodies
from agile_wrist.motion import cosine_law


@pytest.mark.parametrize("which", ["paper", "asymmetric"])
def test_eq15_eq16_virtual_power_equals_lagrange(
    which, paper_robot, asym_robot, rng, assert_close, cone_poses, well_conditioned
):
    robot = paper_robot if which == "paper" else asym_robot
    model = Model(robot)
    oracle = LagrangeWrist(robot, robot_bodies(robot))
    f = model.inverse_dynamics_function()
    poses = well_conditioned(model, cone_poses(rng, 40, tilt_deg=25, roll_deg=25))
    assert len(poses) >= 20
    for al in poses:
        dal, ddal = rng.normal(scale=2.0, size=3), rng.normal(scale=20.0, size=3)
        tau = np.asarray(f(al, dal, ddal)).ravel()
        ref = np.asarray(oracle.torques(al, dal, ddal)).ravel()
        assert_close(tau, ref, 1e-12, "tau vs Lagrange")
        assert_close(
            model.inverse_kinematics_function()(alpha=al)["phi"][0::3],
            oracle.phi10(al),
            1e-12,
            "phi10",
        )


def test_energy_equals_independent_energy(
    asym_model, asym_robot, rng, assert_close, cone_poses, well_conditioned
):
    oracle = LagrangeWrist(asym_robot, robot_bodies(asym_robot))
    for al in well_conditioned(asym_model, cone_poses(rng, 10)):
        dal = rng.normal(size=3)
        ours = [float(x) for x in asym_model.energy_function()(al, dal)]
        ref = [float(x) for x in oracle.energy(al, dal)]
        assert_close(ours, ref, 1e-13, "kinetic, potential")


def _exact_power_balance(model, t, alpha, dalpha, ddalpha):
    """max |sum m10 w10 - dE/dt| with dE/dt by AD of the energy Function, and max |power|."""
    a, da = ca.SX.sym("a", 3), ca.SX.sym("da", 3)
    dda = ca.SX.sym("dda", 3)
    kin, pot = model.energy_function()(a, da)
    energy = kin + pot
    de_dt = ca.Function("dE", [a, da, dda], [ca.jtimes(energy, a, da) + ca.jtimes(energy, da, dda)])
    traj = model.evaluate(t, alpha, dalpha, ddalpha)
    power = (traj.tau * traj.motor_speed).sum(axis=1)
    ref = np.asarray(de_dt.map(t.size)(alpha.T, dalpha.T, ddalpha.T)).ravel()
    return np.abs(power - ref).max(), np.abs(power).max(), traj


def test_power_balance_along_paper_motion(paper_model):
    m = cosine_law(np.linspace(0, 3, 301), np.radians([5, 10, 15]), 3.0)
    err, scale, traj = _exact_power_balance(paper_model, m.t, m.alpha, m.dalpha, m.ddalpha)
    assert err < 1e-14 + 1e-12 * scale
    # and against finite differences of the energy written in the trajectory
    energy = traj.kinetic + traj.potential
    fd = np.gradient(energy, m.t, edge_order=2)
    power = (traj.tau * traj.motor_speed).sum(axis=1)
    assert np.abs(power - fd).max() < 1e-3 * scale


@pytest.mark.parametrize("seed", range(3))
def test_power_balance_along_random_motions(asym_model, seed):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, 101)
    freq = rng.uniform(0.5, 2.0, 3)
    amp = np.radians(rng.uniform(-6, 6, 3))
    phase = rng.uniform(0, 2 * np.pi, 3)
    arg = 2 * np.pi * freq * t[:, None] + phase
    alpha = amp * np.sin(arg)
    dalpha = amp * 2 * np.pi * freq * np.cos(arg)
    ddalpha = -amp * (2 * np.pi * freq) ** 2 * np.sin(arg)
    err, scale, _ = _exact_power_balance(asym_model, t, alpha, dalpha, ddalpha)
    assert err < 1e-14 + 1e-12 * scale


def test_paper_example_symmetric_about_t_1_5(paper_model):
    m = cosine_law(np.linspace(0, 3, 301), np.radians([5, 10, 15]), 3.0)
    traj = paper_model.evaluate(m.t, m.alpha, m.dalpha, m.ddalpha)
    assert np.abs(traj.tau - traj.tau[::-1]).max() < 1e-14
    assert np.abs(traj.motor_speed + traj.motor_speed[::-1]).max() < 1e-14
    assert traj.closure.max() < 1e-10


@pytest.mark.parametrize("which", ["paper", "asymmetric"])
def test_zero_motion_without_gravity_gives_zero_torque(
    which, rng, asymmetric_data, cone_poses, robot_from, well_conditioned
):
    data = {"robot": dict((asymmetric_data if which == "asymmetric" else {"robot": {}})["robot"])}
    data["robot"]["gravity"] = [0, 0, 0]
    model = Model(robot_from(data))
    f = model.inverse_dynamics_function()
    for al in well_conditioned(model, cone_poses(rng, 10)):
        assert np.abs(np.asarray(f(al, np.zeros(3), np.zeros(3)))).max() < 1e-16


def test_static_pose_gives_gravity_torque(
    asym_model, rng, assert_close, cone_poses, well_conditioned
):
    """At rest, grad_alpha V = (d phi10 / d alpha)^T tau (virtual work of the motors)."""
    pot = asym_model.energy_function()
    ik = asym_model.inverse_kinematics_function()
    f = asym_model.inverse_dynamics_function()
    h = 1e-5
    for al in well_conditioned(asym_model, cone_poses(rng, 10)):
        grad = np.zeros(3)
        jac = np.zeros((3, 3))
        for i in range(3):
            e = np.zeros(3)
            e[i] = h
            up = float(pot(alpha=al + e, dalpha=np.zeros(3))["potential"])
            down = float(pot(alpha=al - e, dalpha=np.zeros(3))["potential"])
            grad[i] = (up - down) / (2 * h)
            jac[:, i] = (
                np.asarray(ik(alpha=al + e)["phi"])[0::3]
                - np.asarray(ik(alpha=al - e)["phi"])[0::3]
            ).ravel() / (2 * h)
        tau = np.asarray(f(al, np.zeros(3), np.zeros(3))).ravel()
        assert_close(jac.T @ tau, grad, 1e-8, "static torque")


def test_static_gravity_torque_paper_home_pose_is_zero(paper_model):
    """At home every leg's plane holds the vertical and the platform's centre of mass is above
    O: gravity has no moment about any motor axis."""
    tau = np.asarray(paper_model.inverse_dynamics_function()(np.zeros(3), np.zeros(3), np.zeros(3)))
    assert np.abs(tau).max() < 1e-15


def test_payload_adds_to_platform(
    rng, assert_close, asymmetric_data, cone_poses, robot_from, well_conditioned
):
    """A payload is the same as putting its mass into the platform body (combined inertia)."""
    from agile_wrist.model.inertia import combine

    base = robot_from(asymmetric_data)
    bodies = robot_bodies(base)
    merged = combine([bodies.platform, bodies.payload])
    data = {"robot": dict(asymmetric_data["robot"])}
    del data["robot"]["payload"]
    data["robot"]["platform"] = {
        "mass": merged.mass,
        "com": merged.com.tolist(),
        "inertia": merged.inertia.tolist(),
    }
    a, b = Model(base), Model(robot_from(data))
    for al in well_conditioned(a, cone_poses(rng, 5)):
        dal, ddal = rng.normal(size=3), rng.normal(size=3)
        assert_close(
            a.inverse_dynamics_function()(al, dal, ddal),
            b.inverse_dynamics_function()(al, dal, ddal),
            1e-13,
            "payload",
        )


def test_120_degree_symmetry_of_torques(
    paper_model, rng, assert_close, cone_poses, well_conditioned
):
    """Turning a motion by 120 deg about the base z axis (gravity along z) hands the torque of
    motor A to motor B, B to C and C to A."""
    from scipy.spatial.transform import Rotation

    from agile_wrist.model import frames as geometry
    from agile_wrist.model.kinematics import euler_rate_matrix, platform_motion

    e_fun = ca.Function("E", [a := ca.SX.sym("a", 3)], [euler_rate_matrix(a)])
    d, dd = ca.SX.sym("d", 3), ca.SX.sym("dd", 3)
    motion = ca.Function("pm", [a, d, dd], list(platform_motion(a, d, dd)))
    s = np.asarray(geometry.rz(2 * math.pi / 3), float).T
    f = paper_model.inverse_dynamics_function()
    for al in well_conditioned(paper_model, cone_poses(rng, 10, tilt_deg=20)):
        dal, ddal = rng.normal(size=3), rng.normal(size=3)
        omega, eps = (np.asarray(x).ravel() for x in motion(al, dal, ddal))
        a_turned = s @ np.asarray(geometry.platform_rotation(ca.DM(al)), float) @ s.T
        al_t = Rotation.from_matrix(a_turned.T).as_euler("XYZ")
        e_t = np.asarray(e_fun(al_t))
        dal_t = np.linalg.solve(e_t, s @ omega)
        bias = np.asarray(motion(al_t, dal_t, np.zeros(3))[1]).ravel()
        ddal_t = np.linalg.solve(e_t, s @ eps - bias)
        tau = np.asarray(f(al, dal, ddal)).ravel()
        tau_t = np.asarray(f(al_t, dal_t, ddal_t)).ravel()
        assert_close(tau_t[[1, 2, 0]], tau, 1e-12, "120-degree symmetry")


@pytest.mark.parametrize("which", ["paper", "asymmetric"])
def test_path_form_reassembles_the_inverse_dynamics(
    which, paper_robot, asym_robot, rng, assert_close, cone_poses, well_conditioned
):
    """Along alpha(s): tau(alpha, alpha' s_dot, alpha' s_ddot + alpha'' s_dot^2) =
    a s_ddot + B s_dot^2 + c and w10 = w_hat s_dot, for random (s_dot, s_ddot); a wrong sign
    or a swapped term in a, B or c breaks it at the first sample."""
    model = Model(paper_robot if which == "paper" else asym_robot)
    f, state = model.inverse_dynamics_function(), model.state_function()
    form = model.path_form_function()
    poses = well_conditioned(model, cone_poses(rng, 20, tilt_deg=25, roll_deg=25))
    for al in poses:
        d1, d2 = rng.normal(size=3), rng.normal(size=3)
        sd, sdd = rng.normal(scale=3.0), rng.normal(scale=30.0)
        out = form(alpha=al, dalpha=d1, ddalpha=d2)
        a, b, c = (np.asarray(out[k]).ravel() for k in ("a", "B", "c"))
        tau = np.asarray(f(al, d1 * sd, d1 * sdd + d2 * sd**2)).ravel()
        assert_close(a * sdd + b * sd**2 + c, tau, 1e-12, "tau from the path form")
        w = np.asarray(state(alpha=al, dalpha=d1 * sd)["w10"]).ravel()
        assert_close(np.asarray(out["w_hat"]).ravel() * sd, w, 1e-12, "w10 from the path form")
        for key in ("margin", "reach", "camera", "serial"):
            assert_close(out[key], state(alpha=al, dalpha=d1)[key], 1e-15, key)


def test_node_function_reassembles_the_inverse_dynamics(
    asym_robot, rng, assert_close, cone_poses, well_conditioned
):
    """M ddalpha + h from one evaluation per state is the inverse dynamics for any ddalpha
    (both sides of a node in the free-path transcription), and the state outputs are
    state_function's."""
    model = Model(asym_robot)
    f, state, node = (
        model.inverse_dynamics_function(),
        model.state_function(),
        model.node_function(),
    )
    for al in well_conditioned(model, cone_poses(rng, 15, tilt_deg=25, roll_deg=25)):
        dal = rng.normal(scale=2.0, size=3)
        out = node(alpha=al, dalpha=dal)
        m = np.asarray(out["M9"]).reshape(3, 3, order="F")
        for _ in range(2):
            ddal = rng.normal(scale=20.0, size=3)
            tau = np.asarray(f(al, dal, ddal)).ravel()
            assert_close(m @ ddal + np.asarray(out["h"]).ravel(), tau, 1e-12, "M ddalpha + h")
        ref = state(alpha=al, dalpha=dal)
        for key in ("w10", "margin", "reach", "camera", "serial"):
            assert_close(out[key], ref[key], 1e-15, key)


def test_the_motor_law_is_one_law_in_numpy_casadi_and_the_shaft_form():
    """The joint-side losses L (numpy and CasADi, sign and tanh) and the shaft torque
    (m10 + L) / N are one law: each form against the others, term by term."""
    import casadi as ca

    from agile_wrist.config import Motor, MotorSet
    from agile_wrist.config.limits import LimitsConfig
    from agile_wrist.model import MotorLaw

    motors = MotorSet(
        (
            Motor(gear_ratio=10, rotor_inertia=1e-5, viscous_friction=1e-4, coulomb_friction=3e-3),
            None,
            Motor(
                gear_ratio=4,
                coulomb_friction=1e-3,
                peak_torque=0.1,
                stall_torque=0.2,
                no_load_speed=50.0,
            ),
        )
    )
    law = MotorLaw.of(motors, LimitsConfig())
    rng = np.random.default_rng(3)
    m10, w10, dw10 = (rng.normal(size=3) for _ in range(3))
    exact = law.losses(w10, dw10)
    w, dw = ca.SX.sym("w", 3), ca.SX.sym("dw", 3)
    symbolic = ca.Function("L", [w, dw], [law.losses(w, dw)])
    assert np.allclose(np.asarray(symbolic(w10, dw10)).ravel(), exact, rtol=1e-15, atol=0)
    smooth = ca.Function("Ls", [w, dw], [law.losses(w, dw, coulomb_speed=1e-9)])
    assert np.allclose(np.asarray(smooth(w10, dw10)).ravel(), exact, rtol=1e-12, atol=0)
    for i, entry in enumerate(motors.entries):
        if entry is None:
            assert exact[i] == 0.0
            continue
        tau, speed = MotorLaw.of_motor(entry).shaft(m10[i], w10[i], dw10[i])
        n = entry.gear_ratio
        assert tau == pytest.approx((m10[i] + exact[i]) / n, rel=1e-13)
        assert speed == pytest.approx(n * w10[i], rel=1e-15)
    assert law.armature[0] == pytest.approx(100 * 1e-5) and law.damping[0] == pytest.approx(1e-2)
    assert law.frictionloss[2] == pytest.approx(4e-3)
    # the envelope: peak at rest, the line stall (1 - |N w| / no_load) beyond
    limit = law.torque_limit(np.array([0.0, 0.0, 10.0]))
    assert limit[2] == pytest.approx(min(0.1, 0.2 * (1 - 40 / 50)))
    assert np.isinf(limit[1])


def test_angle_difference_is_the_wrapped_difference_in_numpy_and_casadi():
    """a - b where |a - b| < pi, else that minus the whole turns that bring it into
    (-pi, pi]; antisymmetric; numpy and CasADi give the same numbers."""
    import casadi as ca

    from agile_wrist.model import angle_difference

    rng = np.random.default_rng(5)
    a, b = rng.uniform(-3.1, 3.1, 200), rng.uniform(-3.1, 3.1, 200)
    d = angle_difference(a, b)
    assert np.all(np.abs(d) <= np.pi)
    turns = (a - b - d) / (2 * np.pi)
    assert np.allclose(turns, np.round(turns), atol=1e-12)
    near = np.abs(a - b) < np.pi
    assert np.allclose(d[near], (a - b)[near], rtol=0, atol=1e-15)  # to round-off
    assert np.allclose(angle_difference(b, a), -d, atol=1e-15)
    assert angle_difference(np.pi - 0.01, -np.pi + 0.01) == pytest.approx(-0.02, abs=1e-12)
    x, y = ca.MX.sym("x", 200), ca.MX.sym("y", 200)
    f = ca.Function("f", [x, y], [angle_difference(x, y)])
    assert np.allclose(np.asarray(f(a, b), float).ravel(), d, atol=1e-15)
