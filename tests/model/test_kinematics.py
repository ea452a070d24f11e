"""Kinematics: eq. (1)-(2), (4), (5)-(6) closure, IK branches, (7)-(14) rates and recursions."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from oracles.lagrange import LagrangeWrist

from agile_wrist.model import Model, robot_bodies
from agile_wrist.model import frames as geometry

TOL = 1e-12


def _rates_fd(f, alpha, dalpha, ddalpha, h=1e-4):
    """4th-order central differences in time along alpha(t) = alpha + dalpha t + ddalpha t^2/2."""

    def at(t):
        return np.asarray(f(alpha + dalpha * t + 0.5 * ddalpha * t**2), float).ravel()

    first = (-at(2 * h) + 8 * at(h) - 8 * at(-h) + at(-2 * h)) / (12 * h)
    second = (-at(2 * h) + 16 * at(h) - 30 * at(0) + 16 * at(-h) - at(-2 * h)) / (12 * h**2)
    return first, second


def test_eq4_home_pose_is_identity_and_joint_angles_zero(paper_model):
    a = np.asarray(geometry.platform_rotation(ca.DM.zeros(3)), float)
    assert np.abs(a - np.eye(3)).max() == 0
    phi, reach = paper_model.inverse_kinematics_function()(np.zeros(3))
    assert np.abs(np.asarray(phi)).max() < TOL
    assert np.all(np.asarray(reach) > 0)


@pytest.mark.parametrize("which", ["paper", "asymmetric"])
def test_eq1_home_triangle_side(which, robot_from, asymmetric_data):
    """Platform joint points r z3 at home are l = r sqrt(2 + sin^2 delta) apart (paper's l)."""
    robot = robot_from({"robot": {}} if which == "paper" else asymmetric_data)
    corners = []
    for leg in robot.legs:
        c1, c2, c3 = geometry.leg_constants(
            robot.theta, robot.delta, robot.beta, robot.gamma, leg.azimuth
        )
        corners.append(robot.radius * np.asarray(c3 @ c2 @ c1, float)[2])
    sides = [np.linalg.norm(corners[i] - corners[j]) for i, j in ((0, 1), (1, 2), (2, 0))]
    if which == "asymmetric":  # non-paper geometry: only check the triangle is not degenerate
        assert min(sides) > 0.1 * robot.radius
        return
    expected = robot.radius * math.sqrt(2 + math.sin(robot.delta) ** 2)
    assert np.allclose(sides, expected, rtol=0, atol=1e-15)


def test_eq1_paper_motor_axes_mutually_orthogonal(paper_robot):
    axes = []
    for leg in paper_robot.legs:
        c1, _, _ = geometry.leg_constants(
            paper_robot.theta, paper_robot.delta, paper_robot.beta, paper_robot.gamma, leg.azimuth
        )
        axes.append(np.asarray(c1, float)[2])
    gram = np.array(axes) @ np.array(axes).T
    assert np.abs(gram - np.eye(3)).max() < 1e-15
    assert all(math.isclose(z[2], -math.sin(paper_robot.theta), abs_tol=1e-15) for z in axes)


@pytest.mark.parametrize("which", ["paper", "asymmetric"])
def test_eq5_closure_on_random_cone_poses(which, paper_model, asym_model, rng, cone_poses):
    model = paper_model if which == "paper" else asym_model
    alpha = cone_poses(rng, 200)
    out = model.evaluation_function().map(len(alpha))(
        alpha.T, np.zeros((3, len(alpha))), np.zeros((3, len(alpha)))
    )
    names = model.evaluation_function().name_out()
    val = dict(zip(names, (np.asarray(v) for v in out), strict=True))
    ok = val["reach"].min(axis=0) > 0
    assert ok.mean() > 0.9
    assert val["closure"][:, ok].max() < 1e-10


def test_eq5_closure_along_trajectory_with_non_paper_geometry(asym_model):
    t = np.linspace(0, 2, 101)
    amp = np.radians([12.0, -8.0, 20.0])
    w = 2 * np.pi / 2
    alpha = amp * (1 - np.cos(w * t))[:, None]
    traj = asym_model.evaluate(
        t, alpha, amp * w * np.sin(w * t)[:, None], amp * w**2 * np.cos(w * t)[:, None]
    )
    assert traj.closure.max() < 1e-10


def test_working_mode_elbow_sign_and_other_branch(rng, cone_poses, robot_from):
    """The elbow angle phi21 + delta keeps the configured sign; the other branch closes too."""
    base = {"robot": {"legs": {"A": {"elbow": -1}, "C": {"elbow": -1}}}}
    flipped = Model(robot_from(base))
    default = Model(robot_from({"robot": {}}))
    alpha = cone_poses(rng, 50, tilt_deg=20, roll_deg=20)
    delta = math.pi / 6
    for model, signs in ((default, (1, 1, 1)), (flipped, (-1, 1, -1))):
        f = model.evaluation_function()
        for al in alpha:
            res = f(alpha=al, dalpha=np.zeros(3), ddalpha=np.zeros(3))
            phi = np.asarray(res["phi"]).ravel()
            closure = np.asarray(res["closure"]).ravel()
            elbow = np.angle(np.exp(1j * (phi[1::3] + delta)))
            assert np.all(np.sign(elbow) == signs)
            assert closure.max() < 1e-10
            leg_det = np.asarray(res["leg_det"]).ravel()
            assert np.all(np.sign(leg_det) == signs)  # the branch is the sign of z1.(z2 x z3)


def test_agile_eye_needs_explicit_working_modes(robot_from):
    from agile_wrist.errors import ConfigError

    with pytest.raises(ConfigError, match=r"robot\.legs\.A\.elbow"):
        robot_from({"robot": {"delta": 0}})
    robot = robot_from({"robot": {"delta": 0, "legs": {n: {"elbow": 1} for n in "ABC"}}})
    assert [leg.elbow for leg in robot.legs] == [1, 1, 1]


@pytest.mark.parametrize("which", ["paper", "asymmetric"])
def test_eq10_eq13_rates_equal_derivatives_of_ik(
    which, paper_model, asym_model, rng, assert_close, cone_poses, well_conditioned
):
    """Connectivity relations (10), (13) against AD and 4th-order finite differences of the IK."""
    model = paper_model if which == "paper" else asym_model
    ik = model.inverse_kinematics_function()
    kin = model.evaluation_function()
    alpha_s = ca.SX.sym("a", 3)
    phi_s = ik(alpha=alpha_s)["phi"]
    jac = ca.Function("j", [alpha_s], [ca.jacobian(phi_s, alpha_s)])
    poses = well_conditioned(model, cone_poses(rng, 30, tilt_deg=25, roll_deg=25))
    assert len(poses) >= 15
    for al in poses:
        dal, ddal = rng.normal(size=3), rng.normal(size=3)
        out = kin(alpha=al, dalpha=dal, ddalpha=ddal)
        dphi, ddphi = np.asarray(out["dphi"]).ravel(), np.asarray(out["ddphi"]).ravel()
        assert_close(dphi, np.asarray(jac(al)) @ dal, 1e-12, "dphi vs AD")
        fd1, fd2 = _rates_fd(lambda x: ik(alpha=x)["phi"], al, dal, ddal)
        assert_close(dphi, fd1, 1e-9, "dphi vs FD")
        assert_close(ddphi, fd2, 1e-6, "ddphi vs FD")
        # platform angular velocity (10) against the rotation matrix: omega~ = Qdot Q^T, Q = a^T
        d1, _ = _rates_fd(_platform_matrix, al, dal, ddal)
        w_skew = d1.reshape(3, 3).T @ _platform_matrix(al)
        omega = np.array([w_skew[2, 1], w_skew[0, 2], w_skew[1, 0]])
        assert_close(out["omega"], omega, 1e-9, "platform omega")
        # platform angular acceleration (13): time derivative of omega along the motion
        eps = _time_derivative(
            lambda x, v, dd=ddal: np.asarray(kin(alpha=x, dalpha=v, ddalpha=dd)["omega"]).ravel(),
            al,
            dal,
            ddal,
        )
        assert_close(out["eps"], eps, 1e-8, "platform eps")
        # leg accelerations of (13) against the time derivative of the rates of (10)
        ddphi_fd = _time_derivative(
            lambda x, v, dd=ddal: np.asarray(kin(alpha=x, dalpha=v, ddalpha=dd)["dphi"]).ravel(),
            al,
            dal,
            ddal,
        )
        assert_close(ddphi, ddphi_fd, 1e-8, "ddphi vs d/dt dphi")


def _platform_matrix(alpha):
    return np.asarray(geometry.platform_rotation(ca.DM(alpha)), float)


def _time_derivative(f, alpha, dalpha, ddalpha, h=1e-4):
    """d/dt f(alpha(t), dalpha(t)) at t = 0 along a constant-acceleration motion (4th order)."""

    def at(t):
        return f(alpha + dalpha * t + 0.5 * ddalpha * t**2, dalpha + ddalpha * t)

    return (-at(2 * h) + 8 * at(h) - 8 * at(-h) + at(-2 * h)) / (12 * h)


def test_eq7_eq14_body_recursions_match_base_frame_kinematics(
    asym_model, asym_robot, rng, assert_close, cone_poses, well_conditioned
):
    """a_k0 equal the frames of the independent oracle (built from the joint axes); omega_k0
    and eps_k0 of recursions (7), (14) equal the time derivatives of those frames."""
    oracle = LagrangeWrist(asym_robot, robot_bodies(asym_robot))
    frames = asym_model.leg_frames_function()
    kin = asym_model.evaluation_function()
    for al in well_conditioned(asym_model, cone_poses(rng, 8, tilt_deg=20, roll_deg=20)):
        dal, ddal = rng.normal(size=3), rng.normal(size=3)
        got = {k: np.asarray(v) for k, v in frames(alpha=al, dalpha=dal, ddalpha=ddal).items()}
        for i, leg in enumerate("ABC"):
            for k in (1, 2):
                rot = got[f"a{k}0_{leg}"]
                assert np.abs(rot - np.asarray(oracle.frames(al)[2 * i + k - 1])).max() < 1e-12
                d1, _ = _rates_fd(
                    lambda x, j=2 * i + k - 1: np.asarray(oracle.frames(x)[j]), al, dal, ddal
                )
                w = -d1.reshape(3, 3) @ rot.T  # passive R: omega~ (body) = -Rdot R^T
                omega = np.array([w[2, 1], w[0, 2], w[1, 0]])
                assert_close(got[f"omega{k}0_{leg}"], omega, 1e-9, "omega_k0")

                def omega_base(x, v, key=f"{k}0_{leg}", dd=ddal):
                    g = frames(alpha=x, dalpha=v, ddalpha=dd)
                    return (np.asarray(g["a" + key]).T @ np.asarray(g["omega" + key])).ravel()

                eps = rot @ _time_derivative(omega_base, al, dal, ddal)
                assert_close(got[f"eps{k}0_{leg}"], eps, 1e-8, "eps_k0")
        # frame 3 is the platform frame turned by the constant a30(0): omega30 = a30 omega (base)
        out = kin(alpha=al, dalpha=dal, ddalpha=ddal)
        om_base, eps_base = np.asarray(out["omega"]).ravel(), np.asarray(out["eps"]).ravel()
        for leg in "ABC":
            a30 = got[f"a30_{leg}"]
            assert np.abs(got[f"omega30_{leg}"].ravel() - a30 @ om_base).max() < 1e-12
            assert np.abs(got[f"eps30_{leg}"].ravel() - a30 @ eps_base).max() < 1e-11


def test_wrist_jacobian_maps_platform_velocity_to_motor_rates(asym_model, rng, cone_poses):
    kin = asym_model.evaluation_function()
    for al in cone_poses(rng, 10):
        dal = rng.normal(size=3)
        out = kin(alpha=al, dalpha=dal, ddalpha=np.zeros(3))
        k = np.asarray(out["jacobian"])
        assert (
            np.abs(
                k @ np.asarray(out["omega"]).ravel() - np.asarray(out["dphi"]).ravel()[0::3]
            ).max()
            < 1e-12
        )


def test_120_degree_symmetry_of_joint_angles(paper_model, rng, cone_poses):
    """Turning the motion by 120 deg about the base z axis hands leg A's angles to leg B."""
    from scipy.spatial.transform import Rotation

    ik = paper_model.inverse_kinematics_function()
    s = np.asarray(geometry.rz(2 * math.pi / 3), float).T  # active rotation by +120 deg about z
    for al in cone_poses(rng, 20, tilt_deg=20):
        a = np.asarray(geometry.platform_rotation(ca.DM(al)), float)
        a_turned = s @ a @ s.T
        al_turned = Rotation.from_matrix(a_turned.T).as_euler("XYZ")
        phi = np.asarray(ik(alpha=al)["phi"]).reshape(3, 3)
        phi_t = np.asarray(ik(alpha=al_turned)["phi"]).reshape(3, 3)
        assert np.abs(phi_t[[1, 2, 0]] - phi).max() < 1e-12


def test_batched_evaluation_equals_single_calls(asym_model, rng, cone_poses, well_conditioned):
    """Model.evaluate (Function.map) gives sample by sample what single calls give."""
    alpha = well_conditioned(asym_model, cone_poses(rng, 12, tilt_deg=15, roll_deg=15))
    dalpha, ddalpha = rng.normal(size=alpha.shape), rng.normal(size=alpha.shape)
    traj = asym_model.evaluate(np.arange(len(alpha)), alpha, dalpha, ddalpha)
    kin = asym_model.evaluation_function()
    for i in range(len(alpha)):
        out = kin(alpha=alpha[i], dalpha=dalpha[i], ddalpha=ddalpha[i])
        sv = np.linalg.svd(np.asarray(out["jacobian"]), compute_uv=False)
        assert traj.conditioning[i] == pytest.approx(sv[2] / sv[0], rel=1e-14)
        assert np.array_equal(traj.tau[i], np.asarray(out["tau"]).ravel())
        assert np.array_equal(traj.phi[i], np.asarray(out["phi"]).ravel())
        assert np.array_equal(traj.leg_det[i], np.asarray(out["leg_det"]).ravel())
