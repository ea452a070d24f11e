"""Tracking a moving target: the offline optimum (optimize, objective min_tracking) and the
receding-horizon tracker (agile-wrist track), against each other and against the limits."""

from __future__ import annotations

import copy
import csv
import json
import math

import numpy as np
import pytest

from agile_wrist.cli import main
from agile_wrist.config import parse_config
from agile_wrist.model import Model
from agile_wrist.model.orientation import euler_to_matrix
from agile_wrist.optimal import optimize
from agile_wrist.optimal.targets import TargetPath, rotate
from agile_wrist.tracker import CATCH_UP_ITERATIONS, track

LIMITS = {"torque": [0.5, 0.5, 0.5], "speed": [30, 30, 30], "min_conditioning": 0.05}
CONSTANT_RATE = {
    "law": "constant_rate",
    "start": {"point": [0.3, 0.0, 1.0]},
    "axis": [0, 0, 1],
    "rate_deg": 60,
}
SINUSOID = {
    "law": "sinusoid",
    "center": {"point": [0.0, 0.1, 1.0]},
    "amplitude_deg": [8, 5],
    "frequency": [1.5, 0.8],
    "phase_deg": [0, 90],
}


def config(target=CONSTANT_RATE, duration=2.0, tracking=None, limits=LIMITS, nodes=60):
    data = {
        "robot": {},
        "task": {
            "objective": "min_tracking",
            "target": copy.deepcopy(target),
            "duration": duration,
        },
        "limits": copy.deepcopy(limits),
        "solver": {"nodes": nodes},
        "tracking": {"tolerance_deg": 0.001, **(tracking or {})},
    }
    return parse_config(data, require_task=True)


def write(tmp_path, data, name="track.yaml"):
    import yaml

    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


# -- the target -----------------------------------------------------------------------------
def test_target_laws():
    """constant_rate turns about its axis at its rate; the sinusoid swings about its centre;
    a table is interpolated on the sphere; constant-velocity prediction is exact on a great
    circle."""
    path = TargetPath(config().task.target)
    d = path.at([0.0, 1.0])
    assert np.allclose(d[0], np.array([0.3, 0, 1]) / np.linalg.norm([0.3, 0, 1]))
    assert math.degrees(math.atan2(d[1][1], d[1][0])) == pytest.approx(60.0)
    assert d[1][2] == pytest.approx(d[0][2])
    great = {
        "law": "constant_rate",
        "start": {"point": [1, 0, 0]},
        "axis": [0, 0, 1],
        "rate_deg": 45,
    }
    p = TargetPath(config(great).task.target)
    assert np.abs(p.predicted(0.5, [0.5, 1.0, 2.0], 0.01) - p.at([0.5, 1.0, 2.0])).max() < 1e-12
    # the constant rate evaluated with its constant parts split off once: rotate() to 1e-15,
    # unit vectors, about an axis the start is not normal to
    slant = {**great, "start": {"point": [0.3, -0.2, 1]}, "axis": [0.2, 0.1, 1]}
    q = TargetPath(config(slant).task.target)
    times = np.linspace(-1.0, 7.0, 401)
    m = q.motion
    assert np.abs(q.at(times) - rotate(m.start, m.axis, m.rate * times)).max() < 1e-15
    assert np.abs(np.linalg.norm(q.at(times), axis=1) - 1).max() < 1e-15
    s = TargetPath(config(SINUSOID).task.target)
    centre = np.array([0, 0.1, 1.0]) / np.linalg.norm([0, 0.1, 1.0])
    angles = np.degrees(np.arccos(np.clip(s.at(np.linspace(0, 3, 301)) @ centre, -1, 1)))
    assert angles.max() == pytest.approx(math.hypot(8, 5), rel=0.05)


# -- offline --------------------------------------------------------------------------------
@pytest.mark.slow
def test_offline_tracks_a_reachable_target_and_writes_what_it_says(tmp_path):
    """60 deg/s on the paper's robot with the reorientation limits: after acquisition the error
    stays below 1e-3 deg; the written error equals one recomputed from the alpha columns."""
    data = {
        "robot": {},
        "task": {"objective": "min_tracking", "target": CONSTANT_RATE, "duration": 2.0},
        "limits": LIMITS,
        "solver": {"nodes": 60},
        "tracking": {"tolerance_deg": 0.001},
    }
    out = tmp_path / "out"
    assert main(["optimize", "-q", str(write(tmp_path, data)), "--out", str(out)]) == 0
    solution = json.loads((out / "solution.json").read_text())
    m = solution["tracking"]
    assert m["acquired"] and m["acquisition_time_s"] < 0.5
    assert m["max_pointing_error_deg"] < 1e-3
    with open(out / "trajectory.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {"target_x", "target_y", "target_z", "pointing_error_deg"} <= set(rows[0])
    after = [r for r in rows if float(r["t"]) >= m["acquisition_time_s"]]
    assert max(float(r["pointing_error_deg"]) for r in after) < 1e-3
    for row in rows[::37]:
        a = euler_to_matrix([float(row[f"alpha{i}"]) for i in (1, 2, 3)])
        camera = a.T @ np.array([0, 0, 1.0])
        target = np.array([float(row[f"target_{c}"]) for c in "xyz"])
        angle = math.degrees(2 * math.asin(min(1.0, np.linalg.norm(camera - target) / 2)))
        assert float(row["pointing_error_deg"]) == pytest.approx(angle, rel=1e-6, abs=1e-10)
    late = [float(r["pointing_error_deg"]) for r in rows if float(r["t"]) > 0.6]
    assert max(late) < 1e-5  # once acquired it converges far below the tolerance


@pytest.mark.slow
def test_offline_tracking_under_compile_optimized_is_the_same_optimum():
    """solver.compile: optimized builds the tracking transcription's model pieces at -O1 too
    (the free path's are tested in test_compiled): the same optimum and iterations as the -O0
    build, and the build is said before it starts."""
    import dataclasses

    from agile_wrist.config import CompileMode

    cfg = config(duration=1.0, nodes=30)
    said, results = [], []
    for mode in (CompileMode.ON, CompileMode.OPTIMIZED):
        run = dataclasses.replace(cfg, solver=dataclasses.replace(cfg.solver, compile=mode))
        results.append(optimize(Model(run.robot), run, progress=said.append))
    assert all(r.ok for r in results)
    assert results[1].objective_value == pytest.approx(results[0].objective_value, rel=1e-8)
    assert results[1].iterations == results[0].iterations
    assert any("at -O1 (solver.compile: optimized)" in m for m in said)


@pytest.mark.slow
def test_a_target_too_fast_names_the_binding_limit_and_exits_1_on_the_bound(tmp_path, capsys):
    fast = {**CONSTANT_RATE, "rate_deg": 120}
    slow_motors = {**LIMITS, "speed": [0.2, 0.2, 0.2]}  # the roll is free: |omega| across c
    result = optimize(Model(config().robot), config(fast, limits=slow_motors))
    m = result.tracking
    assert not m["acquired"]
    assert any("speed" in label for label in m["binding_limits"])
    error = np.degrees(result.pointing_error[result.trajectory.t > 0.5])
    assert error.min() > 1.0  # it cannot close in: a lasting lag of degrees
    data = {
        "robot": {},
        "task": {"objective": "min_tracking", "target": fast, "duration": 2.0},
        "limits": slow_motors,
        "solver": {"nodes": 60},
        "tracking": {"tolerance_deg": 0.001, "max_pointing_error_deg": 0.5},
    }
    out = tmp_path / "out"
    assert main(["optimize", "-q", str(write(tmp_path, data)), "--out", str(out)]) == 1
    assert "max_pointing_error" in capsys.readouterr().err
    assert json.loads((out / "solution.json").read_text())["tracking"]["exceeded"] is True


# -- online ---------------------------------------------------------------------------------
@pytest.mark.slow
def test_online_with_full_preview_is_within_2x_of_the_offline_optimum():
    cfg = config(tracking={"preview": "full"})
    online = track(cfg)
    offline = optimize(Model(cfg.robot), cfg)
    # `late` where this machine missed a 10 ms deadline (about 3 ms per re-plan here): a
    # timing, which the test does not assert; the tracking is what it checks
    assert online.status in ("tracked", "late") and offline.tracking["acquired"]
    on, off = online.metrics, offline.tracking
    assert on["acquired"]
    assert on["rms_pointing_error_deg"] <= 2 * off["rms_pointing_error_deg"]
    assert on["acquisition_time_s"] <= 2 * off["acquisition_time_s"]
    j = online.to_json()
    assert j["replans"] + j["skipped_replans"] == 199 and j["unconverged_replans"] == 0
    assert j["iterations"]["max"] <= cfg.tracking.max_iterations
    assert np.isfinite(online.table()[1]).all()


def test_real_time_iterations_converge_to_the_ipopt_optimum_of_the_same_horizon():
    """The tracker's Gauss-Newton SQP on the condensed problem (Jacobians times the condensing
    matrix inside the Function, QPs called through their buffers) iterated to convergence
    reaches the KKT point Ipopt finds on the full transcription of the same horizon, from the
    same start: a wrong condensing matrix, Jacobian or QP layout would stop elsewhere."""
    from agile_wrist.model.orientation import euler_from_matrix
    from agile_wrist.optimal import Method, TrackingNlp, pointing_guess
    from agile_wrist.optimal.limits import backed_off
    from agile_wrist.optimal.targets import resolve_targets

    cfg = config()
    model = Model(cfg.robot)
    limits, task = backed_off(cfg.limits, cfg.task, 2e-3)
    n, h = 10, 0.01
    ipopt = TrackingNlp(model, task, limits, n, h, method=Method(tol=1e-12))
    rti = TrackingNlp(model, task, limits, n, h, method=Method("rti", max_iter=100))
    path = TargetPath(cfg.task.target)
    alpha0 = euler_from_matrix(resolve_targets(cfg.task)[0].orientation)
    nodes = h * np.arange(n + 1)

    def targets(t0):
        return path.at(t0 + nodes), path.at(t0 + nodes[:-1] + h / 2)

    # the tracker's start: Ipopt from the pointing guess; then one interval on, both methods
    # from that plan shifted (as every re-plan starts)
    guess_alpha = pointing_guess(path, cfg.task.camera_axis, alpha0, nodes)
    guess_alpha[0] = alpha0
    guess_v = np.gradient(guess_alpha, h, axis=0)
    guess = ipopt.pack(guess_alpha, guess_v, np.diff(guess_v, axis=0) / h)
    first = ipopt.solve(np.r_[alpha0, 0.0, 0.0, 0.0], *targets(0.0), guess).plan
    shifted = [np.vstack([x[1:], x[-1:]]) for x in (first.alpha, first.dalpha, first.u)]
    x0 = np.r_[first.alpha[1], first.dalpha[1]]
    a = ipopt.solve(x0, *targets(h), ipopt.pack(*shifted), t0=h)
    b = rti.solve(x0, *targets(h), rti.pack(*shifted), t0=h)
    assert a.success and b.success and b.iterations < 100
    # RTI stops at a step below 1e-4 rad/s^2, which moves the end of the horizon by 5e-7 rad
    assert np.abs(b.plan.alpha - a.plan.alpha).max() < 5e-7
    assert np.abs(b.plan.u - a.plan.u).max() < 1e-5 * np.abs(a.plan.u).max()
    assert b.objective == pytest.approx(a.objective, rel=1e-8)


def test_one_iteration_per_replan_catches_up_where_a_limit_stays_broken():
    """With max_iterations 1, a few re-plans while the wrist catches the target end with a
    torque limit broken (the shifted plan's last interval brakes too hard); they go on with
    more real-time iterations instead of Ipopt, are counted, and every re-plan ends within
    the limits. Here with latency none, the catch-up alone: see the next test for what its
    extra time costs on a controller."""
    result = track(
        config(duration=0.5, tracking={"preview": "full", "max_iterations": 1, "latency": "none"})
    )
    j = result.to_json()
    replan_iterations = result.replan_iterations[1:]  # the first is the start-up Ipopt solve
    assert j["catch_up_replans"] >= 1 and j["rescued_replans"] == 0
    assert j["catch_up_replans"] == int((replan_iterations > 1).sum())
    assert replan_iterations.max() <= 1 + CATCH_UP_ITERATIONS
    assert j["unconverged_replans"] == 0 and result.replan_success.all()
    assert j["status"] == "tracked" and j["latency"] == "none" and j["idealised"]


def test_on_a_controller_a_catch_up_takes_only_the_iterations_that_fit_its_interval():
    """The same run at the default latency (interval): the catch-ups are there, but each
    takes only the iterations that fit in the 10 ms interval (timed from its first), so no
    deadline is missed and no Ipopt rescue runs (measured before the budget: a 14 ms catch-up,
    a dropped plan, then a 1.5 s inline Ipopt rescue and an RMS error of 14 deg)."""
    cfg = config(duration=0.5, tracking={"preview": "full", "max_iterations": 1})
    assert cfg.tracking.latency.value == "interval"
    result = track(cfg)
    j = result.to_json()
    assert j["latency"] == "interval" and not j["idealised"]
    assert j["catch_up_replans"] >= 1 and j["rescued_replans"] == 0
    times = result.replan_solve_time[1:]
    assert np.array_equal(result.replan_late, times > cfg.tracking.interval)
    # no deadline is asserted missed or kept (a timing); the status must agree with the count
    assert j["status"] == ("late" if j["deadline_misses"] else "tracked")
    assert j["max_pointing_error_deg"] < 1e-3


def test_a_horizon_coarser_than_the_replanning_interval():
    """Re-planning every 2 ms over nodes 10 ms apart (node_spacing): every plan spans 0.2 s
    on its own grid from its start, warm-started from the last plan sampled at the new
    nodes. It acquires the target and holds it within 1e-3 deg, as the 2 ms grid does, with
    fewer Ipopt rescues while it acquires (measured: 5 against 14, all before t = 0.15 s).
    With latency none, so that no assertion depends on how fast this machine computes."""
    runs = {}
    for spacing in (0.01, None):
        tracking = {"preview": "full", "interval": 0.002, "latency": "none"}
        if spacing is not None:
            tracking["node_spacing"] = spacing
        runs[spacing] = track(config(duration=0.4, tracking=tracking))
    coarse, fine = (runs[k].to_json() for k in (0.01, None))
    assert coarse["node_spacing"] == 0.01 and fine["node_spacing"] == 0.002
    assert coarse["interval"] == 0.002 and coarse["replans"] == 199
    assert np.allclose(np.diff(runs[0.01].replan_t[1:]), 0.002)
    for j in (coarse, fine):
        assert j["status"] == "tracked" and j["max_pointing_error_deg"] < 1e-3
    assert runs[0.01].replan_success.all()
    assert coarse["rescued_replans"] < fine["rescued_replans"]


def test_a_coarser_horizon_on_a_controller():
    """The same grid at the default latency (interval), re-planning every 5 ms over nodes
    10 ms apart: each plan starts from the state predicted one interval ahead and takes over
    then; the target is acquired and held within 1e-3 deg. A re-plan takes about 1 ms here,
    a fifth of its deadline; no deadline is asserted kept (a timing: with two busy processes
    beside it some are missed, and the ticks after them skipped), the status must agree with
    the count."""
    tracking = {"preview": "full", "interval": 0.005, "node_spacing": 0.01}
    cfg = config(duration=0.4, tracking=tracking)
    assert cfg.tracking.latency.value == "interval" and cfg.tracking.spacing == 0.01
    result = track(cfg)
    j = result.to_json()
    assert j["node_spacing"] == 0.01 and j["interval"] == 0.005 and not j["idealised"]
    ticks = result.replan_t[1:] / 0.005  # on the 5 ms grid (a late one skips ticks after it)
    assert np.allclose(ticks, np.round(ticks)) and np.all(np.diff(ticks) > 0.5)
    assert j["status"] == ("late" if j["deadline_misses"] else "tracked")
    assert j["max_pointing_error_deg"] < 1e-3 and j["rescued_replans"] == 0


def test_a_shifted_plan_is_sampled_at_its_new_nodes():
    """The warm start of a re-plan: a whole node on, the plan's own intervals from there
    (bit for bit), the last held; a fraction of a node on, the acceleration at the middle of
    each new interval."""
    from agile_wrist.motion.plans import PiecewiseQuadratic
    from agile_wrist.tracker.loop import _shift

    class Grid:  # what _shift needs of a TrackingNlp: its grid and its packing
        n, h = 4, 0.01

        @staticmethod
        def pack(alpha, dalpha, ddalpha):
            return np.asarray(ddalpha)

    u = np.arange(12.0).reshape(4, 3)
    plan = PiecewiseQuadratic(0.5 + 0.01 * np.arange(5), np.zeros((5, 3)), np.zeros((5, 3)), u)
    assert np.array_equal(_shift(Grid, plan, 0.5), u)
    assert np.array_equal(_shift(Grid, plan, 0.51), np.vstack([u[1:], u[-1:]]))
    assert np.array_equal(_shift(Grid, plan, 0.513), np.vstack([u[1:], u[-1:]]))
    assert np.array_equal(_shift(Grid, plan, 0.516), np.vstack([u[2:], u[-1:], u[-1:]]))


def test_a_tracker_slower_than_its_interval_is_late_exit_3(tmp_path, capsys):
    """Re-planning every 0.2 ms (a 5 kHz loop) is beyond any re-plan here (about 1 ms): every
    plan misses its deadline, is dropped and the plan in force runs on; the run ends `late`,
    exit 3, with everything written and the misses named on stderr."""
    data = {
        "robot": {},
        "task": {"objective": "min_tracking", "target": CONSTANT_RATE, "duration": 0.01},
        "limits": LIMITS,
        "simulate": {"control_rate": 5000},
        "tracking": {"interval": 2e-4, "preview": "full", "max_iterations": 1},
    }
    out = tmp_path / "out"
    assert main(["track", "-q", str(write(tmp_path, data)), "--out", str(out)]) == 3
    err = capsys.readouterr().err
    assert "missed their 0.2 ms deadline" in err and "Traceback" not in err
    summary = json.loads((out / "track.json").read_text())
    assert summary["status"] == "late" and summary["deadline_misses"] >= 1
    assert summary["deadline_misses"] + summary["skipped_replans"] == 49


@pytest.mark.slow
def test_constant_velocity_prediction_lags_full_preview_within_a_bound():
    """On a sinusoid (8 and 5 deg at 1.5 and 0.8 Hz), extrapolating the target at constant
    velocity lags knowing its future, measurably, but stays within 0.2 deg after the first
    second (measured: 0.09 deg, against 6e-5 deg with full preview). Latency none: this
    compares previews, not compute times (the next test runs the default)."""
    ideal = {"tolerance_deg": 0.05, "latency": "none"}
    full = track(config(SINUSOID, 3.0, {"preview": "full", **ideal}))
    cv = track(config(SINUSOID, 3.0, {"preview": "constant_velocity", **ideal}))
    late_full = np.degrees(full.pointing_error[full.t > 1.0])
    late_cv = np.degrees(cv.pointing_error[cv.t > 1.0])
    assert late_cv.max() > 10 * late_full.max()  # the lag is there
    assert late_cv.max() < 0.2  # and bounded


def test_a_tracker_that_loses_its_way_on_a_controller_says_so():
    """The sinusoid with full preview at the default latency: at t = 0.06 s the real-time
    iteration cannot repair the shifted plan (its tail runs into a torque 5x the limit near a
    singularity). With latency none, Ipopt repairs it in 0.15 s, which a controller cannot
    wait for: here the failed re-plans are dropped, the plan in force goes stale, the QPs of
    its shifted tail become infeasible, and the plant leaves the workspace at about 0.28 s.
    A known limit of this tracker. How far it gets depends on which re-plans this machine
    finishes in time (a timing, not asserted); what must hold: the failure at 0.06 s is
    counted (dropped, or rescued where the plan in force ran out), and the status says what
    happened (stopped with the reason, or late with the misses, never a silent success)."""
    result = track(config(SINUSOID, 0.5, {"preview": "full", "tolerance_deg": 0.05}))
    j = result.to_json()
    assert j["dropped_replans"] + j["rescued_replans"] >= 1
    assert j["unconverged_replans"] >= 1 or j["rescued_replans"] >= 1
    if j["status"] == "stopped":  # singular, unreachable, or its numbers overflowed
        assert j["message"].startswith(("the plant stopped", "the plant's state became"))
    elif j["deadline_misses"]:
        assert j["status"] == "late" and "missed" in j["message"]
    else:
        assert j["status"] == "tracked"


@pytest.mark.slow
def test_track_cli_end_to_end(tmp_path):
    data = {
        "robot": {},
        "task": {"objective": "min_tracking", "target": CONSTANT_RATE, "duration": 0.5},
        "limits": LIMITS,
        "tracking": {"tolerance_deg": 0.01, "preview": "full"},
    }
    out = tmp_path / "out"
    # 0 tracked, or 3 late where this machine missed a deadline (a timing, not asserted)
    assert main(["track", "-q", str(write(tmp_path, data)), "--out", str(out)]) in (0, 3)
    assert sorted(p.name for p in out.iterdir()) == [
        "solve_times.png",
        "sphere.png",
        "torques.png",
        "track.csv",
        "track.json",
        "tracking_error.png",
    ]
    summary = json.loads((out / "track.json").read_text())
    for key in (
        "acquisition_time_s",
        "max_pointing_error_deg",
        "rms_pointing_error_deg",
        "deadline_misses",
        "realtime_factor",
    ):
        assert key in summary
    assert set(summary["solve_time_s"]) == {"p50", "p95", "max"}
    with open(out / "track.csv") as fh:
        header = next(csv.reader(fh))
    assert header == [
        "t",
        "alpha1",
        "alpha2",
        "alpha3",
        "target_x",
        "target_y",
        "target_z",
        "pointing_error_deg",
        "tau_A",
        "tau_B",
        "tau_C",
        "solve_time_s",
        "iterations",
    ]


# -- bad input ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("target", "needle"),
    [
        ({**CONSTANT_RATE, "axis": [0, 0, 0]}, "task.target.axis"),
        ({**CONSTANT_RATE, "law": "spiral"}, "task.target.law"),
        ({"law": "table", "file": "nowhere.csv"}, "task.target.file"),
        ({**CONSTANT_RATE, "start": {"point": [0, 0, 0]}}, "task.target.start.point"),
        ({**SINUSOID, "frequency": [1, -1]}, "task.target.frequency"),
        ({**CONSTANT_RATE, "speed": 3}, "task.target.speed"),
    ],
)
@pytest.mark.parametrize("command", ["optimize", "track"])
def test_bad_targets_exit_2_name_the_key_and_write_nothing(
    tmp_path, capsys, command, target, needle
):
    data = {"robot": {}, "task": {"objective": "min_tracking", "target": target, "duration": 1.0}}
    out = tmp_path / "out"
    assert main([command, str(write(tmp_path, data)), "--out", str(out)]) == 2
    assert needle in capsys.readouterr().err
    assert not out.exists()


def test_non_increasing_target_table_exits_2_with_the_line(tmp_path, capsys):
    (tmp_path / "target.csv").write_text("t,x,y,z\n0,0,0,1\n0.5,0.1,0,1\n0.5,0.2,0,1\n")
    data = {
        "robot": {},
        "task": {
            "objective": "min_tracking",
            "target": {"law": "table", "file": "target.csv"},
            "duration": 1.0,
        },
    }
    out = tmp_path / "out"
    assert main(["track", str(write(tmp_path, data)), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "column t" in err and "line 4" in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("section", "needle"),
    [
        ({"interval": 0.0105}, "tracking.interval"),
        ({"interval": 0.01, "horizon": 4, "node_spacing": 0.004}, "tracking.node_spacing"),
        ({"node_spacing": "fast"}, "tracking.node_spacing"),
        ({"node_spacing": 0.0}, "tracking.node_spacing"),
        ({"horizon": 1}, "tracking.horizon"),
        ({"preview": "psychic"}, "tracking.preview"),
        ({"max_iterations": 0}, "tracking.max_iterations"),
        ({"tolerance_deg": -1}, "tracking.tolerance_deg"),
    ],
)
def test_bad_tracking_sections_exit_2(tmp_path, capsys, section, needle):
    data = {
        "robot": {},
        "task": {"objective": "min_tracking", "target": CONSTANT_RATE, "duration": 1.0},
        "tracking": section,
    }
    out = tmp_path / "out"
    assert main(["track", str(write(tmp_path, data)), "--out", str(out)]) == 2
    assert needle in capsys.readouterr().err
    assert not out.exists()


def test_track_needs_a_tracking_task(tmp_path, capsys):
    data = {"robot": {}, "task": {"objective": "min_time", "goal": {"euler_deg": [0, 0, 10]}}}
    assert main(["track", str(write(tmp_path, data)), "--out", str(tmp_path / "o")]) == 2
    assert "task.objective" in capsys.readouterr().err
