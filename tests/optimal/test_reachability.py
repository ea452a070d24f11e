"""Minimum time along the geodesic by reachability: the same transcription as the Ipopt path
form, solved by a backward and a forward pass, must give the same answer."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from agile_wrist.config import CompileMode, Objective, parse_config
from agile_wrist.model import Model
from agile_wrist.model.orientation import euler_to_matrix
from agile_wrist.motion import GeodesicPath
from agile_wrist.optimal.geodesic import knots, solve_geodesic
from agile_wrist.optimal.problem import Problem
from agile_wrist.optimal.reachability import solve_reachability

PAYLOAD = {
    "mass": 0.3,
    "com": [0.01, 0.02, 0.04],
    "inertia": [[2e-4, 0, 1e-5], [0, 3e-4, 0], [1e-5, 0, 1.5e-4]],
}


ASYMMETRIC = {
    "theta_deg": 25,
    "delta_deg": 20,
    "beta_deg": 80,
    "gamma_deg": 100,
    "gravity": [1.2, -0.8, -9.7],
    "payload": PAYLOAD,
}


def setup(robot, limits, targets_deg, nodes=80):
    data = {
        "robot": robot,
        "task": {
            "objective": "min_time",
            "path": "geodesic",
            "goal": {"euler_deg": targets_deg[-1]},
        },
        "limits": limits,
        "solver": {"nodes": nodes, "tol": 1e-12},
    }
    cfg = parse_config(data, require_task=True)
    path = GeodesicPath([euler_to_matrix(np.radians(t)) for t in targets_deg])
    s, junctions = knots(path, nodes)
    fixed = np.zeros(s.size, bool)
    fixed[junctions] = True
    return cfg, Model(cfg.robot), path, s, fixed


@pytest.mark.parametrize(
    ("robot", "limits", "targets"),
    [
        ({}, {"torque": [0.5] * 3, "speed": [30] * 3}, [[0, 0, 0], [10, 20, 30]]),
        (
            ASYMMETRIC,
            {"torque": [0.6, 0.5, 0.4], "speed": [3, 3, 3]},
            [[0, 0, 0], [10, 20, 30]],
        ),
        ({}, {"torque": [0.5] * 3, "speed": [2, 2, 2]}, [[0, 0, 0], [15, 0, 10], [5, 20, 30]]),
    ],
    ids=["paper", "asymmetric-speed-bound", "paper-via"],
)
def test_reachability_equals_the_ipopt_path_form_at_the_same_knots(robot, limits, targets):
    cfg, model, path, s, fixed = setup(robot, limits, targets)
    plan, outcome = solve_reachability(model, cfg.task, cfg.limits, path, s, fixed)
    ipopt, ip_out = solve_geodesic(
        Problem(model, cfg.task, cfg.limits, cfg.solver, (), path), objective=Objective.MIN_TIME
    )
    assert outcome.success and ip_out.success
    assert plan.duration == pytest.approx(ipopt.duration, rel=1e-6)
    assert np.abs(plan.b - ipopt.b).max() <= 1e-4 * ipopt.b.max()
    assert np.all(plan.b[fixed] == 0)  # rest at the ends and at the via
    # every row of the transcription holds: torques at both interval ends within the limits
    k = np.repeat(np.arange(plan.n_intervals), 2)
    theta = np.tile([0.0, 1.0], plan.n_intervals)
    t, alpha, dalpha, ddalpha = plan.at(k, theta)
    traj = model.evaluate(t, alpha, dalpha, ddalpha, min_conditioning=0.0)
    assert np.all(np.abs(traj.tau) <= np.asarray(limits["torque"]) * (1 + 1e-9))
    assert np.all(np.abs(traj.motor_speed) <= np.asarray(limits["speed"]) * (1 + 1e-9))


@pytest.mark.parametrize(
    ("robot", "torque"), [({}, [0.5] * 3), (ASYMMETRIC, [0.6, 0.5, 0.4])], ids=["paper", "asym"]
)
def test_reachability_equals_toppra_on_the_same_grid(robot, torque):
    """TOPP-RA (an independent implementation, its own LP solver) with the interpolation
    discretisation imposes the same rows on the same grid: the same minimum time and the same
    profile b = s_dot^2."""
    toppra = pytest.importorskip("toppra")
    from oracles.toppra_geodesic import EulerGeodesic, torque_box

    cfg, model, path, s, fixed = setup(robot, {"torque": torque}, [[0, 0, 0], [10, 20, 30]])
    plan, outcome = solve_reachability(model, cfg.task, cfg.limits, path, s, fixed)
    algo = toppra.algorithm.TOPPRA(
        [torque_box(model, torque, interpolation=True)],
        EulerGeodesic(path),
        gridpoints=s,
        solver_wrapper="seidel",
    )
    _, sd, _ = algo.compute_parameterization(0, 0)
    t_ref = np.sum(2 * np.diff(s) / (sd[:-1] + sd[1:]))
    assert outcome.success
    assert plan.duration == pytest.approx(t_ref, rel=1e-8)
    assert np.abs(plan.b - sd**2).max() <= 1e-8 * plan.b.max()


def test_refined_points_and_the_c_build_change_nothing_but_what_they_should(tmp_path, monkeypatch):
    """Points added inside intervals (as the refinement loop adds them) give the same answer
    as Ipopt with the same points; the compiled path coefficients give the VM's answer."""
    monkeypatch.setenv("AGILE_WRIST_CACHE", str(tmp_path))
    cfg, model, path, s, fixed = setup({}, {"torque": [0.5] * 3}, [[0, 0, 0], [10, 20, 30]])
    extra = {3: [0.5], 17: [0.25, 0.75], 40: [0.5]}
    plan, outcome = solve_reachability(model, cfg.task, cfg.limits, path, s, fixed, extra)
    ipopt, ip_out = solve_geodesic(
        Problem(model, cfg.task, cfg.limits, cfg.solver, (), path),
        objective=Objective.MIN_TIME,
        extra=extra,
    )
    assert outcome.success and ip_out.success
    assert plan.duration == pytest.approx(ipopt.duration, rel=1e-6)
    plain = solve_reachability(model, cfg.task, cfg.limits, path, s, fixed)[0]
    assert plan.duration >= plain.duration  # more rows, never faster
    if shutil.which("cc") or shutil.which("gcc"):
        built = solve_reachability(
            model, cfg.task, cfg.limits, path, s, fixed, extra, CompileMode.ON
        )[0]
        assert np.abs(built.b - plan.b).max() <= 1e-12 * plan.b.max()


def test_an_impossible_path_is_reported_not_raised():
    """Motors too weak to hold the pose against gravity: no profile exists."""
    cfg, model, path, s, fixed = setup(
        {"payload": PAYLOAD}, {"torque": [1e-3] * 3}, [[0, 0, 0], [10, 20, 30]]
    )
    plan, outcome = solve_reachability(model, cfg.task, cfg.limits, path, s, fixed)
    assert plan is None and not outcome.success


def test_without_a_working_compiler_auto_falls_back_and_on_says_why(tmp_path, monkeypatch):
    from agile_wrist.model.compiled import CompilerUnavailable

    monkeypatch.setenv("AGILE_WRIST_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", shutil.which("false") or "/bin/false")
    cfg, model, path, s, fixed = setup({}, {"torque": [0.5] * 3}, [[0, 0, 0], [10, 20, 30]], 20)
    vm = solve_reachability(model, cfg.task, cfg.limits, path, s, fixed)[0]
    auto = solve_reachability(model, cfg.task, cfg.limits, path, s, fixed, None, CompileMode.AUTO)
    assert auto[1].success and np.array_equal(auto[0].b, vm.b)
    with pytest.raises(CompilerUnavailable, match="failed"):
        solve_reachability(model, cfg.task, cfg.limits, path, s, fixed, None, CompileMode.ON)
