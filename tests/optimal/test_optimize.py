"""Optimal reorientation: analytic and independent references, structure, limits, convergence."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from agile_wrist.cli import main
from agile_wrist.config import parse_config
from agile_wrist.model import Model, rms
from agile_wrist.model.orientation import euler_to_matrix
from agile_wrist.motion import CSV_COLUMNS, GeodesicPath, SampledMotion
from agile_wrist.optimal import SolveStatus, optimize

ROBOT = {"robot": {}}
TASK = {
    "objective": "min_time",
    "path": "free",
    "start": {"euler_deg": [0, 0, 0]},
    "goal": {"euler_deg": [10, 20, 30]},
}
LIMITS = {"torque": [0.5, 0.5, 0.5], "speed": [30, 30, 30]}


def config(task=None, limits=None, nodes=30, robot=None, **solver):
    data = {
        "robot": robot if robot is not None else {},
        "task": {**TASK, **(task or {})},
        "limits": LIMITS if limits is None else limits,
        "solver": {"nodes": nodes, **solver},
    }
    return parse_config(data, require_task=True)


def solve(cfg):
    return optimize(Model(cfg.robot), cfg, progress=lambda m: None)


@pytest.fixture(scope="session")
def free_min_time():
    return solve(config())


@pytest.fixture(scope="session")
def geodesic_min_time():
    return solve(config({"path": "geodesic"}))


def motor_usage(result, limits=LIMITS):
    return np.abs(result.trajectory.tau) / np.array(limits["torque"])


# -- analytic case ----------------------------------------------------------------------------
SPHERE = {
    "gravity": [0, 0, 0],
    "proximal": {"mass": 0},
    "distal": {"mass": 0},
    "platform": {
        "mass": 1.0,
        "com": [0, 0, 0],
        "inertia": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]],
    },
}


def _phase_plane_minimum_time(accel_bound, s):
    """Exact minimum time of s_ddot in [-A(s), A(s)], rest to rest on [0, 1]: accelerate to the
    switch s* where the accelerating and braking curves s_dot^2 = 2 int A meet, then brake."""
    cum = np.concatenate([[0], np.cumsum(0.5 * (accel_bound[1:] + accel_bound[:-1]) * np.diff(s))])
    up, down = 2 * cum, 2 * (cum[-1] - cum)
    sdot = np.sqrt(np.minimum(up, down))
    # integrate dt = ds / s_dot with the endpoint singularities handled by s_dot ~ sqrt(s)
    mid = 0.5 * (sdot[1:] + sdot[:-1])
    return float(np.sum(2 * np.diff(s) / (sdot[1:] + sdot[:-1] + (mid == 0))))


@pytest.mark.slow
def test_bang_bang_1dof_rotation_about_z_matches_analytic_minimum_time():
    """A massless-leg wrist carrying an isotropic body (I = 0.01 kg m^2, centre at O) without
    gravity, turning about the vertical: tau = I theta s_ddot K^-T e_z, a 1-DoF problem whose
    minimum time is 2 sqrt(theta I k / tau_max) for constant k = max_i |(K^-T e_z)_i| and, in
    general, the phase-plane integral of the bound A(s) = tau_max / (I theta k(s))."""
    theta = math.radians(20)
    cfg = config(
        {"path": "geodesic", "goal": {"euler_deg": [0, 0, 20]}},
        limits={"torque": [0.05, 0.05, 0.05]},
        nodes=200,
        robot=SPHERE,
        backoff=0,
    )
    result = solve(cfg)
    assert result.status is SolveStatus.SOLVED
    model = Model(cfg.robot)
    kin = model.evaluation_function()
    s = np.linspace(0, 1, 4001)
    k = []
    for si in s:
        out = kin(alpha=[0, 0, theta * si], dalpha=np.zeros(3), ddalpha=np.zeros(3))
        jac = np.asarray(out["jacobian"])
        k.append(np.abs(np.linalg.solve(jac.T, [0, 0, 1.0])).max())
    k = np.array(k)
    accel_bound = 0.05 / (0.01 * theta * k)
    exact = _phase_plane_minimum_time(accel_bound, s)
    assert result.duration == pytest.approx(exact, rel=2e-3)
    # the closed form at the home value of k, as the variation of k along the path allows
    closed = 2 * math.sqrt(theta * 0.01 * k[0] / 0.05)
    spread = math.sqrt(k.max() / k.min()) - 1
    assert abs(result.duration / closed - 1) <= spread + 2e-3


# -- structure and limits ---------------------------------------------------------------------
@pytest.mark.slow
def test_min_time_is_bang_bang_and_keeps_limits_on_dense_grid(free_min_time):
    r = free_min_time
    assert r.status is SolveStatus.SOLVED
    usage = motor_usage(r).max(axis=1)
    # at almost every node (where the limits are imposed, backed off by 0.2 %) a motor is at
    # its limit, and between nodes (ddalpha constant, the torque drifts) one is within 5 %
    assert (usage[::8] >= 0.997).mean() >= 0.9
    assert usage.min() >= 0.95
    assert max(s.max_usage for s in r.usage) <= 1.0  # the back-off keeps the true limits
    assert r.trajectory.t.size == r.nodes * 8 + 1


@pytest.mark.slow
def test_written_trajectory_keeps_limits_when_re_evaluated(tmp_path):
    cfg_path = tmp_path / "task.yaml"
    cfg_path.write_text(
        json.dumps({"robot": {}, "task": TASK, "limits": LIMITS, "solver": {"nodes": 24}})
    )
    assert main(["optimize", str(cfg_path), "--out", str(tmp_path / "out"), "-q"]) == 0
    rows = np.genfromtxt(tmp_path / "out" / "trajectory.csv", delimiter=",", names=True)
    assert list(rows.dtype.names) == CSV_COLUMNS
    alpha = np.column_stack([rows[f"alpha{i}"] for i in (1, 2, 3)])
    dalpha = np.column_stack([rows[f"dalpha{i}"] for i in (1, 2, 3)])
    ddalpha = np.column_stack([rows[f"ddalpha{i}"] for i in (1, 2, 3)])
    model = Model(parse_config({"robot": {}}).robot)
    traj = model.evaluate(rows["t"], alpha, dalpha, ddalpha)
    assert np.abs(traj.tau).max() <= 0.5
    assert np.abs(traj.motor_speed).max() <= 30
    assert np.array_equal(traj.tau[:, 0], rows["m10_A"])
    solution = json.loads((tmp_path / "out" / "solution.json").read_text())
    for key in (
        "status",
        "objective",
        "duration",
        "solve_time_s",
        "build_time_s",
        "iterations",
        "binding_constraints",
    ):
        assert key in solution
    assert solution["status"] == "solved"
    assert solution["duration"] == pytest.approx(rows["t"][-1], rel=1e-12)
    for png in ("torques.png", "speeds.png", "motion.png", "limits.png"):
        assert (tmp_path / "out" / png).stat().st_size > 10_000


def test_geodesic_min_time_output_passes_the_report_with_the_same_limits(tmp_path, capsys):
    """The reachability solve backs off only 1e-4 (its points hold their limits exactly): the
    written motion, speed-bound so that the motion between knots matters, still passes
    `agile-wrist report` with the same limits, and the summary says how it was solved."""
    cfg_path = tmp_path / "task.yaml"
    limits = {"torque": [0.5] * 3, "speed": [3, 3, 3]}
    task = {**TASK, "path": "geodesic"}
    cfg_path.write_text(json.dumps({"robot": {}, "task": task, "limits": limits}))
    assert main(["optimize", str(cfg_path), "--out", str(tmp_path / "o")]) == 0
    assert "by reachability (no Ipopt)" in capsys.readouterr().out
    trajectory = str(tmp_path / "o" / "trajectory.csv")
    report_out = tmp_path / "r"
    args = ["report", str(cfg_path), "--trajectory", trajectory, "--out", str(report_out)]
    assert main([*args, "--no-plots"]) == 0
    report = json.loads((report_out / "report.json").read_text())
    assert report["feasible"], report["verdict"]


def test_free_path_no_slower_than_geodesic(free_min_time, geodesic_min_time):
    assert geodesic_min_time.status is SolveStatus.SOLVED
    assert free_min_time.duration <= geodesic_min_time.duration * (1 + 1e-6)


@pytest.mark.slow
def test_roll_free_pointing_no_slower_than_fixed_roll():
    direction = [0.3, -0.2, 1.0]
    free_roll = solve(config({"goal": {"point": direction}}, nodes=24))
    fixed = solve(config({"goal": {"point": direction, "roll_deg": 25}}, nodes=24))
    assert free_roll.ok and fixed.ok
    assert free_roll.duration <= fixed.duration * (1 + 1e-6)
    # the camera really points there at the end
    model = Model(parse_config({"robot": {}}).robot)
    end = model.camera_path(free_roll.trajectory.alpha[-1])[0]
    d = np.array(direction) / np.linalg.norm(direction)
    assert np.abs(np.asarray(end).ravel() - d).max() < 1e-8


# -- independent reference: TOPP-RA -----------------------------------------------------------
def test_geodesic_min_time_at_the_default_settings_is_within_0_05_percent_of_toppra(
    geodesic_min_time,
):
    """TOPP-RA on 3201 grid points (its collocation scheme converges from below) against ours
    with every solver setting at its default (60 nodes, automatic back-off): ours is never
    faster than the converged optimum, and at most 0.05 % slower (0.036 % measured)."""
    toppra = pytest.importorskip("toppra")
    from oracles.toppra_geodesic import EulerGeodesic, torque_box

    model = Model(parse_config({"robot": {}}).robot)
    path = GeodesicPath([euler_to_matrix([0, 0, 0]), euler_to_matrix(np.radians([10, 20, 30]))])
    algo = toppra.algorithm.TOPPRA(
        [torque_box(model, 0.5)],
        EulerGeodesic(path),
        gridpoints=np.linspace(0, 1, 3201),
        solver_wrapper="seidel",
    )
    traj = algo.compute_trajectory(0, 0)
    assert traj is not None
    # the speed limits do not bind on this task (peak |w10| is well below 30 rad/s)
    assert max(s.max_usage for s in geodesic_min_time.usage if s.key.startswith("speed")) < 0.9
    cfg = parse_config(
        {"robot": {}, "task": {**TASK, "path": "geodesic"}, "limits": LIMITS}, require_task=True
    )
    result = solve(cfg)
    assert result.status is SolveStatus.SOLVED
    assert 0 <= result.duration / traj.duration - 1 <= 5e-4
    assert max(s.max_usage for s in result.usage) <= 1.0


# -- fixed-duration objectives ----------------------------------------------------------------
def _quintic(duration, goal_deg, n=401):
    t = np.linspace(0, duration, n)
    x = t / duration
    delta = np.radians(goal_deg)
    p = 10 * x**3 - 15 * x**4 + 6 * x**5
    dp = (30 * x**2 - 60 * x**3 + 30 * x**4) / duration
    ddp = (60 * x - 180 * x**2 + 120 * x**3) / duration**2
    return SampledMotion(t, np.outer(p, delta), np.outer(dp, delta), np.outer(ddp, delta))


def _integral_sq(traj):
    return float(np.trapezoid((traj.tau**2).sum(axis=1), traj.t))


def _positive_work(traj):
    return float(np.trapezoid(np.maximum(traj.tau * traj.motor_speed, 0).sum(axis=1), traj.t))


@pytest.mark.parametrize("path", ["free", "geodesic"])
@pytest.mark.parametrize(
    "objective, measure", [("min_torque", _integral_sq), ("min_energy", _positive_work)]
)
@pytest.mark.slow
def test_fixed_duration_objectives_beat_a_quintic(path, objective, measure):
    cfg = config({"objective": objective, "path": path, "duration": 0.3}, nodes=30)
    result = solve(cfg)
    assert result.status is SolveStatus.SOLVED, result.message
    assert result.duration == pytest.approx(0.3, rel=1e-9)
    q = _quintic(0.3, [10, 20, 30])
    quintic = Model(cfg.robot).evaluate(q.t, q.alpha, q.dalpha, q.ddalpha)
    ours = measure(result.trajectory)
    if objective == "min_energy":  # the regularisation eps * int(tau^2) may cost a little
        slack = 1e-3 / (0.5 * 0.3) * _integral_sq(quintic)
    else:
        slack = 1e-9
    assert ours <= measure(quintic) + slack
    assert rms(result.trajectory.t, result.trajectory.tau).max() > 0


def test_min_energy_converges_where_an_unscaled_objective_stalled():
    """Turning to (30, -10, 0) deg in 0.4 s at 100 nodes: with the integral (about 3e-4 J)
    left unscaled, Ipopt declared the task infeasible after 517 iterations; scaled at the
    guess it solves, and beats the minimum-torque motion of the same duration (feasible for
    it) on positive work."""
    task = {"objective": "min_energy", "goal": {"euler_deg": [30, -10, 0]}, "duration": 0.4}
    energy = solve(config(task, nodes=100))
    assert energy.status is SolveStatus.SOLVED, energy.message
    torque = solve(config({**task, "objective": "min_torque"}, nodes=100))
    assert torque.status is SolveStatus.SOLVED, torque.message
    slack = 1e-3 / (0.5 * 0.4) * _integral_sq(torque.trajectory)  # the regularisation
    assert _positive_work(energy.trajectory) <= _positive_work(torque.trajectory) + slack


def test_min_energy_objective_is_the_positive_work_of_its_plan():
    """The free-path minimum energy solves with the torques as variables tied to the model
    by equality rows; its reported objective must still be the trapezoid of sum max(0, m10 w10)
    plus eps * sum m10^2 over both ends of every interval, recomputed here from the plan by
    the model's own inverse dynamics (a wrong scale or pairing of the lifted torques shows)."""
    from agile_wrist.optimal.limits import backed_off
    from agile_wrist.optimal.nlp import energy_regularisation

    cfg = config({"objective": "min_energy", "duration": 0.3}, nodes=30)
    result = solve(cfg)
    assert result.status is SolveStatus.SOLVED, result.message
    plan = result.plan
    n = plan.n_intervals
    k = np.repeat(np.arange(n), 2)
    t, alpha, dalpha, ddalpha = plan.at(k, np.tile([0.0, 1.0], n))
    traj = Model(cfg.robot).evaluate(t, alpha, dalpha, ddalpha)
    power = np.maximum(traj.tau * traj.motor_speed, 0).sum(axis=1)
    square = (traj.tau**2).sum(axis=1)
    h = np.diff(plan.t)
    nlp_limits, _ = backed_off(cfg.limits, cfg.task, cfg.solver.backoff_for(False))
    eps = energy_regularisation(nlp_limits, 0.3)
    expected = (
        np.dot(h, power[0::2] + power[1::2]) / 2 + eps * np.dot(h, square[0::2] + square[1::2]) / 2
    )
    # The lifted torques equal the model's to Ipopt's constraint tolerance (1e-9 N m); the
    # work slacks exceed max(0, m10 w10) by what is left of the barrier (measured 8e-7).
    assert result.objective_value == pytest.approx(expected, rel=5e-6)


@pytest.mark.parametrize("robot", [{}, {"beta_deg": 105}], ids=["paper", "beta105"])
def test_free_min_time_from_a_cosine_guess_reaches_the_optimum_of_the_geodesic_guess(robot):
    """Where the geodesic timing is no guess (the geodesic leaves the legs' reach, or its
    solve fails), the free-path minimum time starts from the geodesic on a 1 s cosine law.
    From there it must reach the optimum found from the geodesic timing: before, the
    unscaled duration let the barrier walk to 0.38 s (paper's robot), and the smoothing
    penalty in units of the slow guess's accelerations cost 1.7 % (beta 105 deg)."""
    from agile_wrist.config import Objective
    from agile_wrist.optimal.free_path import FreeStart, solve_free
    from agile_wrist.optimal.geodesic import solve_geodesic_min_time
    from agile_wrist.optimal.guess import cosine_timing
    from agile_wrist.optimal.limits import backed_off
    from agile_wrist.optimal.problem import Problem
    from agile_wrist.optimal.targets import resolve_targets

    cfg = config(robot=robot)
    model = Model(cfg.robot)
    limits, task = backed_off(cfg.limits, cfg.task, cfg.solver.backoff_for(False))
    waypoints = resolve_targets(cfg.task)
    path = GeodesicPath([w.orientation for w in waypoints])
    task = replace(task, objective=Objective.MIN_TIME, duration=None)
    problem = Problem.of(model, task, limits, cfg.solver, waypoints)
    timing, _ = solve_geodesic_min_time(problem)
    ref, a = solve_free(problem, FreeStart(timing, [timing.duration], timing.duration))
    slow, b = solve_free(problem, FreeStart(cosine_timing(path, [1.0]), [1.0]))
    assert a.success and b.success
    assert slow.duration == pytest.approx(ref.duration, rel=1e-4)  # measured 2e-5, 3e-6


def test_free_min_time_starts_from_the_geodesic_timing_where_the_geodesic_breaks_the_margin():
    """The sweep example's robot with a 105 deg proximal arc and a 0.1 kg camera: the
    geodesic passes within the singularity margin near the goal. Its minimum-time profile
    under the torque and speed limits is still the guess (the free path leaves the geodesic
    there): measured 23 Ipopt iterations to 0.0881156 s, where the 1 s cosine law took 37 to
    0.0911924 s (and 439 with a 0.2 kg camera)."""
    from pathlib import Path

    from agile_wrist.config.yamlio import load_yaml

    data = load_yaml(Path(__file__).parents[2] / "configs" / "reorient_example.yaml")
    data["robot"]["beta_deg"] = 105
    data["robot"]["payload"]["mass"] = 0.1
    cfg = parse_config(data, require_task=True)
    lines = []
    result = optimize(Model(cfg.robot), cfg, progress=lines.append)
    assert result.status is SolveStatus.SOLVED, result.message
    assert any("guess: geodesic minimum time" in line and "margin" in line for line in lines)
    assert any("initial guess off the geodesic" in note for note in result.notes)
    assert result.duration < 0.0885
    assert result.iterations < 60


def test_a_refinement_adds_the_midpoints_of_the_arc_where_the_broken_limit_is_held():
    """Unit: midpoints go to every interval where a limit that broke is above the back-off
    level, not where another limit merely is; end to end: the task whose bulge wandered over
    intervals 29, 28 and 31 of one torque arc (three refinements) now needs one."""
    from agile_wrist.optimal.limits import LimitSeries
    from agile_wrist.optimal.recheck import arc_midpoints

    k = np.repeat(np.arange(8), 4)
    held = np.full(k.size, 0.9)
    held[(k >= 2) & (k <= 5)] = 0.9985
    held[k == 3] = [0.9985, 0.9995, 0.9996, 0.9985]  # the bulge over 0.999
    near_only = np.where(k == 7, 0.9985, 0.5)  # within the back-off, never over 0.999

    def series(u):
        return LimitSeries("torque_A", "motor A torque", "N m", u, 1.0, u)

    got = arc_midpoints([series(held), series(near_only)], k, 0.999, 0.998)
    assert got == {2: [0.5], 3: [0.5], 4: [0.5], 5: [0.5]}
    assert arc_midpoints([series(near_only)], k, 0.999, 0.998) == {}

    cfg = config({"goal": {"euler_deg": [-30.1, 13.6, 11.8]}}, nodes=40)
    cfg = replace(cfg, limits=replace(cfg.limits, min_conditioning=0.05))
    lines = []
    result = optimize(Model(cfg.robot), cfg, progress=lines.append)
    assert result.status is SolveStatus.SOLVED, result.message
    assert result.refinements == 1, "\n".join(lines)
    assert max(s.max_usage for s in result.usage) <= 1 - 1e-3


# -- convergence, vias, cones, envelope ---------------------------------------------------------
@pytest.mark.slow
def test_min_time_converges_as_nodes_grow():
    durations = [solve(config({"path": "geodesic"}, nodes=n)).duration for n in (25, 50, 100, 200)]
    steps = np.abs(np.diff(durations))
    assert steps[1] < steps[0] and steps[2] < steps[1]
    assert steps[-1] / durations[-1] < 2e-3


@pytest.mark.slow
def test_via_target_is_visited():
    via = [5, 0, 10]
    r = solve(config({"via": [{"euler_deg": via}]}, nodes=30))
    assert r.ok, r.message
    hit = np.abs(r.trajectory.alpha - np.radians(via)).max(axis=1).min()
    assert hit < 1e-8


@pytest.mark.slow
def test_tilt_cone_and_envelope_hold():
    r = solve(
        config(
            {"goal": {"point": [0.4, 0.0, 1.0]}, "tilt_cone_deg": 25},
            limits={
                "torque": [0.5, 0.5, 0.5],
                "stall_torque": [0.6, 0.6, 0.6],
                "no_load_speed": [12, 12, 12],
            },
            nodes=24,
        )
    )
    assert r.ok, r.message
    keys = {s.key for s in r.usage}
    assert {"envelope_A", "tilt"} <= keys
    assert max(s.max_usage for s in r.usage) <= 1.0


# -- infeasible tasks -------------------------------------------------------------------------
def test_holding_torque_infeasible_names_motor_and_pose(tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        json.dumps(
            {
                "robot": {},
                "task": {**TASK, "goal": {"euler_deg": [20, 20, 0]}},
                "limits": {"torque": [0.01, 0.01, 0.01]},
            }
        )
    )
    assert main(["optimize", str(cfg), "--out", str(tmp_path / "o"), "-q"]) == 1
    err = capsys.readouterr().err
    assert "torque limit 0.01 N m is below the" in err and "hold the goal pose" in err
    solution = json.loads((tmp_path / "o" / "solution.json").read_text())
    assert solution["status"] == "infeasible" and "hold the goal pose" in solution["message"]
    assert not (tmp_path / "o" / "trajectory.csv").exists()


def test_too_short_duration_reports_the_shortest_that_works():
    cfg = config({"objective": "min_torque", "path": "geodesic", "duration": 0.05}, nodes=30)
    r = solve(cfg)
    assert r.status is SolveStatus.INFEASIBLE
    assert "too short" in r.message and "takes" in r.message
    shortest = float(r.message.split("takes ")[1].split(" s")[0])
    assert shortest == pytest.approx(
        solve(
            replace(cfg, task=replace(cfg.task, objective=type(cfg.task.objective)("min_time")))
        ).duration,
        rel=1e-4,
    )


@pytest.mark.slow
def test_free_end_velocity_and_pointing_start():
    """rest: false lets the motion end moving (no slower than rest-to-rest); a pointing start
    leaves its roll to the optimiser and still points where it says."""
    rest = solve(config(nodes=20))
    moving = solve(config({"rest": False}, nodes=20))
    assert rest.ok and moving.ok
    assert moving.duration <= rest.duration * (1 + 1e-6)
    assert np.abs(moving.trajectory.dalpha[-1]).max() > 1e-3  # it does end moving
    start = solve(config({"start": {"point": [0.1, 0.0, 1.0]}}, nodes=20))
    assert start.ok, start.message
    model = Model(parse_config({"robot": {}}).robot)
    cam0 = model.camera_path(start.trajectory.alpha[0])[0]
    assert np.abs(cam0 - np.array([0.1, 0, 1.0]) / np.linalg.norm([0.1, 0, 1.0])).max() < 1e-8
    assert np.abs(start.trajectory.dalpha[0]).max() < 1e-9


def test_recheck_finds_a_margin_dip_between_rows():
    """Turning about the vertical, the paper's legs nearly fold together near alpha3 = -35
    deg (serial measure 0.092). Sampled every 10 deg the rows all clear 0.095; the zoom
    around the sampled minimum finds the points below it."""
    from agile_wrist.motion import PiecewiseQuadratic
    from agile_wrist.optimal.recheck import hidden_margin_points

    model = Model(parse_config({"robot": {}}).robot)
    t = np.arange(7) * 0.1
    alpha = np.column_stack([np.zeros(7), np.zeros(7), -np.radians(10) * np.arange(7)])
    dalpha = np.tile([0.0, 0.0, -np.radians(100)], (7, 1))
    plan = PiecewiseQuadratic(t, alpha, dalpha, np.zeros((6, 3)))
    k, theta = np.append(np.arange(6), 5), np.append(np.zeros(6), 1.0)
    rows = model.evaluate(*plan.at(k, theta), min_conditioning=0.0)
    assert rows.singularity_margin.min() > 0.095
    hidden = hidden_margin_points(model, plan, rows, k, theta, 0.095, factor=1)
    assert hidden
    kk = np.concatenate([[key] * len(v) for key, v in hidden.items()])
    th = np.concatenate(list(hidden.values()))
    fine = model.evaluate(*plan.at(kk.astype(int), th), min_conditioning=0.0)
    assert fine.singularity_margin.max() < 0.095
    alpha3 = np.degrees(plan.at(kk.astype(int), th)[1][:, 2])
    assert np.all((alpha3 < -30) & (alpha3 > -40))
