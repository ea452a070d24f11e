#!/usr/bin/env python3
"""Benchmarks of agile-wrist; prints a table a reader can rerun: `python scripts/bench.py`.

Inverse dynamics of the whole closed chain (IK of the three legs, rates, accelerations,
torques) per sample, by each evaluation path the package offers; the median of several runs.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import agile_wrist
from agile_wrist.config import CompileMode
from agile_wrist.model.compiled import CompilerUnavailable
from agile_wrist.motion import cosine_law

ROOT = Path(__file__).resolve().parent.parent


def _oracle(name: str):
    """A test oracle kept out of the package (tests/oracles/NAME.py), as a module."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "tests" / "oracles" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


NumpyWrist = _oracle("numpy_wrist").NumpyWrist


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--config", default=str(ROOT / "configs" / "staicu_example.yaml"))
    parser.add_argument("--samples", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument(
        "--free-repeats", type=int, default=1, help="runs per free-path solve (slow: seconds each)"
    )
    parser.add_argument("--nodes", default="25,50,100,200")
    parser.add_argument("--skip-optimisation", action="store_true")
    parser.add_argument(
        "--only",
        choices=("simulation", "tracking", "identification", "sweep", "optimisation"),
        help="print one table only",
    )
    args = parser.parse_args()
    if args.only:
        cpu = platform.processor() or platform.machine()
        version = platform.python_version()
        print(f"agile-wrist {agile_wrist.__version__} bench - {cpu}, Python {version}")
        globals()[f"bench_{args.only}"](args)
        return

    start = time.perf_counter()
    model = agile_wrist.load(args.config)
    f = model.inverse_dynamics_function()
    build = time.perf_counter() - start
    n = args.samples
    m = cosine_law(np.linspace(0, 3, n), np.radians([5, 10, 15]), 3.0)
    a, da, dda = m.alpha.T.copy(), m.dalpha.T.copy(), m.ddalpha.T.copy()

    def single(k=200):
        for i in range(k):
            f(a[:, i], da[:, i], dda[:, i])

    batched = f.map(n)
    threaded = f.map(n, "thread", 2)
    full = model.evaluation_function().map(n)
    reference = NumpyWrist(model.robot)

    def numpy_loop(k=200):
        for i in range(k):
            reference.torques(m.alpha[i], m.dalpha[i], m.ddalpha[i])

    def timed(fn, per):
        return median_time(fn, args.repeats) / per

    rows = [
        ("plain numpy, one sample at a time", median_time(numpy_loop, 3) / 200),
        ("single call (Python loop, SX VM)", timed(single, 200)),
        (f"Function.map({n}), serial, SX VM", timed(lambda: batched(a, da, dda), n)),
        (f"Function.map({n}), 2 threads, SX VM", timed(lambda: threaded(a, da, dda), n)),
        (
            "Model.evaluate (all outputs + checks)",
            timed(lambda: model.evaluate(m.t, m.alpha, m.dalpha, m.ddalpha), n),
        ),
        ("evaluation Function (all outputs), map", timed(lambda: full(a, da, dda), n)),
    ]
    try:
        start = time.perf_counter()
        compiled = model.compiled_inverse_dynamics()
        compile_time = time.perf_counter() - start
        ext = compiled.function.map(n)
        rows += [
            (f"compiled C, casadi.external map({n})", timed(lambda: ext(a, da, dda), n)),
            (
                f"compiled C, batch on numpy ({n}, 3) arrays",
                timed(lambda: compiled.batch(m.alpha, m.dalpha, m.ddalpha), n),
            ),
        ]
    except CompilerUnavailable as exc:
        compile_time = None
        print(f"(no compiled rows: {exc})")
    cpu = platform.processor() or platform.machine()
    print(
        f"agile-wrist {agile_wrist.__version__} bench - {cpu}, Python "
        f"{platform.python_version()}, {n} samples, median of {args.repeats}"
    )
    print(
        f"graph build + Function creation: {build * 1e3:.1f} ms; inverse_dynamics SX graph: "
        f"{f.n_instructions()} instructions"
        + (f"; C build (or cache hit): {compile_time:.2f} s" if compile_time else "")
    )
    print()
    numpy_time = rows[0][1]
    print(f"| {'inverse dynamics, per sample':<44} | {'time [us]':>10} | {'vs numpy':>9} |")
    print(f"|{'-' * 46}|{'-' * 12}|{'-' * 11}|")
    for name, seconds in rows:
        print(f"| {name:<44} | {seconds * 1e6:>10.3f} | {numpy_time / seconds:>8.0f}x |")
    print()
    bench_simulation(args)
    print()
    bench_tracking(args)
    print()
    bench_identification(args)
    print()
    bench_sweep(args)
    if args.skip_optimisation:
        return
    print()
    bench_geodesic(args)
    print()
    bench_optimisation(args)
    print()
    bench_fatrop(model, args)


def bench_simulation(args) -> None:
    """Closed loop on the paper's 3 s motion: wall time per configuration (median), the
    simulator's period Function compiled (its build is cached, so the first run pays it)."""
    from agile_wrist.config import parse_config
    from agile_wrist.simulation import simulate

    base = {
        "robot": {},
        "motion": {"law": "cosine", "amplitude_deg": [5, 10, 15], "period": 3.0},
    }
    cases = [
        ("1 kHz, 1e-4 s RK4 steps, PD + feed-forward", {"control_rate": 1000}),
        (
            "1 kHz, + encoder, motors, heavier payload",
            {
                "control_rate": 1000,
                "encoder_counts": 4096,
                "plant": {
                    "robot": {"platform": {"mass": 0.9}},
                    "motors": {"default": {"gear_ratio": 14, "coulomb_friction": 1e-3}},
                },
            },
        ),
        ("1 kHz, feed-forward updated at 10 kHz", {"control_rate": 1000, "feedforward_rate": 1e4}),
        ("2 kHz control, 5e-5 s steps", {"control_rate": 2000}),
        ("1 kHz control, 2e-4 s steps", {"control_rate": 1000, "step": 2e-4}),
    ]
    print(
        f"| {'closed loop, paper motion 3 s + 0.1 s settle':<48} | {'build [s]':>9} "
        f"| {'wall [s]':>8} | {'x real time':>11} |"
    )
    print(f"|{'-' * 50}|{'-' * 11}|{'-' * 10}|{'-' * 13}|")
    for name, section in cases:
        cfg = parse_config({**base, "simulate": section}, require_motion=True)
        first = simulate(cfg)
        walls = [first.info["wall_time_s"]] + [
            simulate(cfg).info["wall_time_s"] for _ in range(max(args.repeats // 2, 2))
        ]
        wall = statistics.median(walls)
        print(
            f"| {name:<48} | {first.info['build_time_s']:>9.2f} | {wall:>8.3f} "
            f"| {first.t[-1] / wall:>10.1f}x |",
            flush=True,
        )


def bench_identification(args) -> None:
    """`identify` on logs of configs/identify_example.yaml's plant (noise, encoder) along the
    Fourier excitation of scripts/excitation_motion.py: 5 s and 20 s at 1 kHz, filtering,
    forward kinematics, the regressor and the consistent estimate included; median."""
    import tempfile

    from agile_wrist.config import load_config
    from agile_wrist.identification import identify
    from agile_wrist.motion import csv_text
    from agile_wrist.simulation import simulate

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from excitation_motion import fourier_motion

    config = load_config(Path(__file__).resolve().parents[1] / "configs" / "identify_example.yaml")
    print(
        f"| {'identify, log at 1 kHz':<32} | {'rows':>7} | {'samples used':>12} | {'wall [s]':>8} |"
    )
    print(f"|{'-' * 34}|{'-' * 9}|{'-' * 14}|{'-' * 10}|")
    with tempfile.TemporaryDirectory() as folder:
        for duration in (5.0, 20.0):
            motion = Path(folder) / f"motion{duration:g}.csv"
            motion.write_text(csv_text(*fourier_motion(0, duration, 5.0, 5, 0.25)))
            log = Path(folder) / f"log{duration:g}.csv"
            log.write_text(csv_text(*simulate(config, motion).table()))
            walls = []
            for _ in range(max(args.repeats // 2, 1)):
                start = time.perf_counter()
                result = identify(config, [log])
                walls.append(time.perf_counter() - start)
            rows = int(duration * 1000) + 1
            print(
                f"| {f'{duration:g} s, noise and encoder':<32} | {rows:>7} | {result.samples:>12} "
                f"| {statistics.median(walls):>8.2f} |",
                flush=True,
            )


def bench_geodesic(args) -> None:
    """Geodesic minimum time, the paper's robot to Euler (10, 20, 30) deg under 0.5 N m: ours by
    reachability (path coefficients on the CasADi VM and compiled to C) and by the Ipopt path
    form on the same knots, beside TOPP-RA (seidel) on the same path and inverse dynamics with
    its default (collocation) and its interpolation discretisation (our rows), in the same
    run; medians, warm. Last, `optimize` at the default settings against TOPP-RA's converged
    value (3201 grid points)."""
    from agile_wrist.config import CompileMode, Objective, parse_config
    from agile_wrist.model import Model
    from agile_wrist.model.orientation import euler_to_matrix
    from agile_wrist.motion import GeodesicPath
    from agile_wrist.optimal import optimize
    from agile_wrist.optimal.geodesic import knots, solve_geodesic
    from agile_wrist.optimal.problem import Problem
    from agile_wrist.optimal.reachability import solve_reachability

    data = {
        "robot": {},
        "task": {"objective": "min_time", "path": "geodesic", "goal": {"euler_deg": [10, 20, 30]}},
        "limits": {"torque": [0.5] * 3},
    }
    cfg = parse_config({**data, "solver": {"nodes": 100}}, require_task=True)
    model = Model(cfg.robot)
    path = GeodesicPath([euler_to_matrix([0, 0, 0]), euler_to_matrix(np.radians([10, 20, 30]))])
    rows = []
    for nodes in (100, 400):
        s, junctions = knots(path, nodes)
        fixed = np.zeros(s.size, bool)
        fixed[junctions] = True
        for mode, label in ((CompileMode.OFF, "VM"), (CompileMode.AUTO, "C")):

            def reach(s=s, fixed=fixed, mode=mode):
                return solve_reachability(model, cfg.task, cfg.limits, path, s, fixed, None, mode)

            rows.append(
                (
                    f"reachability ({label}), {nodes} nodes",
                    median_time(reach, 7),
                    reach()[0].duration,
                )
            )
        solver = type(cfg.solver)(nodes=nodes)

        def ipopt(solver=solver):
            problem = Problem(model, cfg.task, cfg.limits, solver, (), path)
            return solve_geodesic(problem, objective=Objective.MIN_TIME)

        rows.append((f"Ipopt path form, {nodes} nodes", median_time(ipopt, 3), ipopt()[0].duration))
    converged = None
    try:
        import toppra

        oracle = _oracle("toppra_geodesic")
    except ImportError:
        toppra = None
    if toppra is not None:
        for interpolation, points_list in ((False, (101, 401, 3201)), (True, (101, 401))):
            constraint = oracle.torque_box(model, 0.5, interpolation=interpolation)
            name = "interpolation" if interpolation else "collocation"
            for points in points_list:

                def run(points=points, constraint=constraint):
                    algo = toppra.algorithm.TOPPRA(
                        [constraint],
                        oracle.EulerGeodesic(path),
                        gridpoints=np.linspace(0, 1, points),
                        solver_wrapper="seidel",
                    )
                    return algo.compute_trajectory(0, 0)

                traj = run()
                seconds = median_time(run, 3 if points < 3201 else 1)
                rows.append((f"TOPP-RA {name}, {points} points", seconds, traj.duration))
                if points == 3201:
                    converged = traj.duration
    default = parse_config(data, require_task=True)
    result = optimize(model, default, progress=lambda m: None)
    rows.append(
        (
            "optimize, default settings",
            median_time(lambda: optimize(model, default, progress=lambda m: None), 5),
            result.duration,
        )
    )
    print(f"| {'geodesic minimum time':<38} | {'time [ms]':>9} | {'duration [s]':>13} |")
    print(f"|{'-' * 40}|{'-' * 11}|{'-' * 15}|")
    for name, seconds, duration in rows:
        print(f"| {name:<38} | {1e3 * seconds:>9.2f} | {duration:>13.7f} |", flush=True)
    times = dict((name, seconds) for name, seconds, _ in rows)
    if converged is not None:
        ratio = times["reachability (C), 100 nodes"] / times["TOPP-RA collocation, 101 points"]
        print(
            f"reachability (C) at 100 nodes / TOPP-RA at 101 points: {ratio:.2f}; optimize at "
            f"the defaults {100 * (result.duration / converged - 1):+.4f} % from TOPP-RA's "
            "converged minimum time"
        )


def _tracking_config(interval=0.01, iterations=3, latency="interval", preview="full", **extra):
    """The bench's tracking problem: the paper's robot with the reorientation example's
    limits, a target turning at 60 deg/s, horizon 20, 2 s (configs/track_example.yaml)."""
    from agile_wrist.config import parse_config

    tracking = {
        "tolerance_deg": 0.01,
        "preview": preview,
        "max_iterations": iterations,
        "interval": interval,
        "latency": latency,
        **extra,
    }
    return parse_config(
        {
            "robot": {},
            "task": {
                "objective": "min_tracking",
                "duration": 2.0,
                "target": {
                    "law": "constant_rate",
                    "start": {"point": [0.3, 0, 1]},
                    "axis": [0, 0, 1],
                    "rate_deg": 60,
                },
            },
            "limits": {"torque": [0.5] * 3, "speed": [30] * 3, "min_conditioning": 0.05},
            "tracking": tracking,
        },
        require_task=True,
    )


def _busy():
    """A process that keeps one core busy (the bench's 'one busy process beside it')."""
    import subprocess
    import sys

    return subprocess.Popen([sys.executable, "-c", "while True: pass"])


def bench_tracking(args) -> None:
    """The receding-horizon tracker beside do-mpc on the same problem (configs/
    track_example.yaml): re-plan times (the start-up solve left out), deadline misses, and the
    RMS pointing error after 0.5 s (the target is acquired by then in every row)."""
    from agile_wrist.tracker import track

    def row(label, times, misses, t, err_deg, note=""):
        after = err_deg[t > 0.5]
        rms = float(np.sqrt(np.mean(after**2)))
        print(
            f"| {label:<44} | {1e3 * np.percentile(times, 50):>8.3f} "
            f"| {1e3 * np.percentile(times, 95):>8.3f} | {1e3 * times.max():>8.2f} "
            f"| {misses:>6d} | {rms:>13.3g} | {note}",
            flush=True,
        )
        return float(np.percentile(times, 95)), rms

    print(
        f"| {'tracker (horizon 20)':<44} | {'p50 [ms]':>8} | {'p95 [ms]':>8} "
        f"| {'max [ms]':>8} | {'misses':>6} | {'RMS err [deg]':>13} |"
    )
    print(f"|{'-' * 46}|{'-' * 10}|{'-' * 10}|{'-' * 10}|{'-' * 8}|{'-' * 15}|")
    runs = [
        ("agile-wrist, 10 ms, 3 iter, latency interval", {}, False),
        ("agile-wrist, 10 ms, 3 iter, latency none", {"latency": "none"}, False),
        ("agile-wrist, 10 ms, 2 iter, latency interval", {"iterations": 2}, False),
        ("agile-wrist, 10 ms, 1 iter, latency interval", {"iterations": 1}, False),
        ("agile-wrist, 1 ms, 1 iter, latency interval", {"interval": 1e-3, "iterations": 1}, False),
        (
            "agile-wrist, 1 ms, 1 iter, nodes 10 ms",
            {"interval": 1e-3, "iterations": 1, "node_spacing": 0.01},
            False,
        ),
        (
            "agile-wrist, same, latency none",
            {"interval": 1e-3, "iterations": 1, "node_spacing": 0.01, "latency": "none"},
            False,
        ),
        (
            "agile-wrist, 2 ms, 1 iter, nodes 10 ms",
            {"interval": 2e-3, "iterations": 1, "node_spacing": 0.01},
            False,
        ),
        ("agile-wrist, 10 ms, 3 iter, one busy process", {}, True),
        ("agile-wrist, same, busy, threads 2", {"threads": 2}, True),
    ]
    ours = {}  # label: (p95 [s], RMS error [deg])
    for label, kwargs, busy in runs:
        load = _busy() if busy else None
        try:
            result = track(_tracking_config(**kwargs))
        finally:
            if load is not None:
                load.kill()
        j = result.to_json()
        times = result.replan_solve_time[1:]
        ours[label] = row(
            label,
            times,
            j["deadline_misses"],
            result.t,
            np.degrees(result.pointing_error),
            j["status"],
        )
    if importlib.util.find_spec("do_mpc") is None:
        print("(no do-mpc rows: pip install do-mpc)")
        return
    for label, ipopt in (
        ("do-mpc, 10 ms, Ipopt defaults", {}),
        (
            "do-mpc, 10 ms, 3 Ipopt iterations, warm",
            {"ipopt.max_iter": 3, "ipopt.warm_start_init_point": "yes"},
        ),
    ):
        times, t, err = _do_mpc_tracking(_tracking_config(), ipopt)
        peer = row(label, times, int((times > 0.01).sum()), t, err, "latency none")
    # the comparison: do-mpc's fastest setting (the last row) against ours at 10 ms,
    # at p95, each with its error after acquisition (the same run)
    for label in (
        "agile-wrist, 10 ms, 3 iter, latency interval",
        "agile-wrist, 10 ms, 1 iter, latency interval",
    ):
        p95, rms = ours[label]
        print(
            f"do-mpc's fastest p95 / {label.removeprefix('agile-wrist, ')}: "
            f"{peer[0] / p95:.0f}x, at {rms:.3g} deg against its {peer[1]:.3g} deg"
        )


def _do_mpc_tracking(config, ipopt: dict):
    """do-mpc (CasADi + Ipopt, multiple shooting) on the tracker's problem: the same model,
    horizon, weights, limits (torques, motor speeds, singularity margins) and plant; its first
    interval handed to the same controller as the tracker's (latency none). Returns (solve
    times of the steps after the first, sample times, pointing error [deg])."""
    import warnings

    import casadi as ca

    with warnings.catch_warnings():  # its optional features', not ours
        warnings.simplefilter("ignore")
        import do_mpc
    # do-mpc calls numpy on CasADi values (CasADi's legacy behaviour, which it keeps)
    warnings.filterwarnings("ignore", category=FutureWarning, module="casadi")
    from agile_wrist.model import angle_between, euler_from_matrix
    from agile_wrist.motion import PiecewiseQuadratic
    from agile_wrist.optimal import TargetPath, backed_off, resolve_targets
    from agile_wrist.simulation import ClosedLoop

    task, tr = config.task, config.tracking
    h, n = tr.interval, tr.horizon
    alpha0 = euler_from_matrix(resolve_targets(task)[0].orientation)
    loop = ClosedLoop.of(config, alpha0)
    limits, _ = backed_off(config.limits, task, config.solver.backoff_for(exact=False))
    idyn = loop.nominal.inverse_dynamics_function()
    node = loop.nominal.node_function(task.camera_axis)
    point = loop.nominal.pointing_function(task.camera_axis)
    m = do_mpc.model.Model("discrete")
    x = m.set_variable("_x", "x", (6, 1))
    u = m.set_variable("_u", "u", (3, 1))
    d = m.set_variable("_tvp", "target", (3, 1))
    a, v = x[:3], x[3:]
    m.set_rhs("x", ca.vertcat(a + v * h + 0.5 * u * h * h, v + u * h))
    w = task.weights
    tau, camera = idyn(a, v, u), point(a, v)[0]
    scale = w.torque * n * h  # as the tracker's objective, so that Ipopt sees the same numbers
    ref = np.asarray(config.limits.torque, float)
    m.set_expression(
        "lterm", (w.pointing * ca.sumsqr(camera - d) + w.torque * ca.sumsqr(tau / ref)) * h / scale
    )
    m.set_expression("mterm", w.pointing * ca.sumsqr(camera - d) * h / scale)
    state = node(a, v)
    for name, expr in (("tau", tau), ("w10", state[2]), ("margin", state[3]), ("serial", state[6])):
        m.set_expression(name, expr)
    m.setup()
    mpc = do_mpc.controller.MPC(m)
    mpc.settings.n_horizon, mpc.settings.t_step = n, h
    mpc.settings.store_full_solution = False
    mpc.settings.nlpsol_opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": 0, **ipopt}
    mpc.set_objective(lterm=m.aux["lterm"], mterm=m.aux["mterm"])
    mpc.set_rterm(u=0.0)
    bound = float(limits.torque[0])
    mpc.set_nl_cons("tau_hi", m.aux["tau"], ub=bound)
    mpc.set_nl_cons("tau_lo", -m.aux["tau"], ub=bound)
    mpc.set_nl_cons("w_hi", m.aux["w10"], ub=float(limits.speed[0]))
    mpc.set_nl_cons("w_lo", -m.aux["w10"], ub=float(limits.speed[0]))
    margin = float(limits.min_conditioning)
    mpc.set_nl_cons("margin", -m.aux["margin"], ub=-margin)
    mpc.set_nl_cons("serial", -m.aux["serial"], ub=-margin)
    path = TargetPath(task.target)
    tvp = mpc.get_tvp_template()

    def tvp_fun(t_now):
        for k in range(n + 1):
            tvp["_tvp", k, "target"] = path.at([t_now + k * h])[0]
        return tvp

    mpc.set_tvp_fun(tvp_fun)
    mpc.setup()
    s = loop.initial_state(alpha0, np.zeros(3), (alpha0, np.zeros(3), np.zeros(3)))
    mpc.x0 = s[:6]
    mpc.set_initial_guess()
    per = int(round(h * config.simulate.control_rate))
    times, xs = [], []
    for j in range(int(round(task.duration / h))):
        t_j, x_now = j * h, s[:6].copy()
        start = time.perf_counter()
        u0 = np.asarray(mpc.make_step(x_now), float).ravel()
        times.append(time.perf_counter() - start)
        a1, v1 = x_now[:3] + x_now[3:] * h + 0.5 * u0 * h * h, x_now[3:] + u0 * h
        plan = PiecewiseQuadratic(
            np.array([t_j, t_j + h]),
            np.vstack([x_now[:3], a1]),
            np.vstack([x_now[3:], v1]),
            u0[None, :],
        )
        out, s = loop.run(s, loop.references(plan, t_j, per), per)
        xs.append(out["x"])
    xs = np.vstack(xs)
    t = np.arange(xs.shape[0]) * config.simulate.sample_period
    camera_path = loop.plant_model.camera_path(xs[:, :3], task.camera_axis)
    return np.asarray(times[1:]), t, np.degrees(angle_between(camera_path, path.at(t)))


def bench_sweep(args) -> None:
    """Sweep throughput on a LocalCluster of 1 and 2 single-threaded worker processes: cases
    per second, and Dask's overhead per case (wall x workers - the cases' own time, per case,
    against the mean case time). The cluster's start is left out (it is paid once)."""
    import tempfile

    import yaml
    from distributed import Client, LocalCluster

    from agile_wrist.sweeps import sweep

    root = Path(tempfile.mkdtemp())
    (root / "base.yaml").write_text((ROOT / "configs" / "reorient_example.yaml").read_text())
    runs = {
        "torques, 48 cases": {
            "run": "torques",
            "vary": {
                "robot.beta_deg": list(range(80, 104, 2)),
                "robot.platform.mass": [0.6, 0.7, 0.8, 0.9],
            },
        },
        "optimize, 8 cases": {
            "run": "optimize",
            "vary": {"robot.beta_deg": [84, 88, 92, 96], "robot.payload.mass": [0.03, 0.07]},
        },
    }
    base = yaml.safe_load((root / "base.yaml").read_text())
    base["motion"] = {"law": "cosine", "amplitude_deg": [5, 10, 15], "period": 3.0}
    (root / "base.yaml").write_text(yaml.safe_dump(base))
    print(
        f"| {'sweep':<20} | {'workers':>7} | {'cases/s':>8} | {'speed-up':>8} "
        f"| {'case [s]':>8} | {'overhead':>8} |"
    )
    print(f"|{'-' * 22}|{'-' * 9}|{'-' * 10}|{'-' * 10}|{'-' * 10}|{'-' * 10}|")
    for name, run in runs.items():
        path = root / f"{run['run']}.yaml"
        path.write_text(
            yaml.safe_dump({"base": "base.yaml", "run": run["run"], "vary": run["vary"]})
        )
        first = None
        for n in (1, 2):
            with (
                LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",
                    silence_logs=40,
                ) as c,
                Client(c) as client,
            ):
                sweep(path, root / f"warm-{name}-{n}", client=client)  # builds and compiles
                result = sweep(path, root / f"{name}-{n}", client=client)
            cases = len(result.rows)
            own = sum(r["wall_s"] for r in result.rows)
            rate = cases / result.wall_s
            first = first or rate
            overhead = (result.wall_s * n - own) / cases / (own / cases)
            print(
                f"| {name:<20} | {n:>7d} | {rate:>8.3g} | {rate / first:>7.2f}x "
                f"| {own / cases:>8.3g} | {100 * overhead:>7.1f}% |",
                flush=True,
            )


def bench_optimisation(args) -> None:
    """Solve time (Ipopt wall time, refinements included) per objective, path and node count,
    on the paper's robot turning to Euler angles (10, 20, 30) deg under 0.5 N m, 30 rad/s."""
    from agile_wrist.config import parse_config
    from agile_wrist.model import Model
    from agile_wrist.optimal import optimize

    nodes = [int(n) for n in args.nodes.split(",")]
    cases = [(o, p) for p in ("geodesic", "free") for o in ("min_time", "min_torque", "min_energy")]
    robot = parse_config({"robot": {}}).robot
    model = Model(robot)
    header = f"| {'objective':<11} | {'path':<9} | " + " | ".join(f"{n:>5} nodes" for n in nodes)
    print(
        f"Optimisation: Ipopt wall time [s], refinements included; median of {args.repeats} "
        f"(geodesic) / {args.free_repeats} (free) runs; growth p of time ~ nodes^p"
    )
    print(header + " | growth |")
    print(
        "|" + "|".join("-" * (len(c) + 2) for c in header.strip("| ").split(" | ")) + "|--------|"
    )
    table = {}
    for objective, path in cases:
        repeats = args.repeats if path == "geodesic" else args.free_repeats
        times = table[objective, path] = []
        for n in nodes:
            task = {
                "objective": objective,
                "path": path,
                "start": {"euler_deg": [0, 0, 0]},
                "goal": {"euler_deg": [10, 20, 30]},
            }
            if objective != "min_time":
                task["duration"] = 0.3
            cfg = parse_config(
                {
                    "robot": {},
                    "task": task,
                    "limits": {"torque": [0.5] * 3, "speed": [30] * 3},
                    "solver": {"nodes": n},
                },
                require_task=True,
            )
            runs = []
            for _ in range(repeats):
                result = optimize(model, cfg, progress=lambda m: None)
                runs.append(result.solve_time_s if result.ok else float("nan"))
            times.append(statistics.median(runs))
        # growth exponent p of time ~ nodes^p between the first and last node counts
        growth = np.log(times[-1] / times[0]) / np.log(nodes[-1] / nodes[0])
        cells = " | ".join(f"{t:>11.3f}" for t in times)
        print(f"| {objective:<11} | {path:<9} | {cells} | {growth:>6.2f} |", flush=True)
    ratios = np.array(table["min_energy", "free"]) / np.array(table["min_time", "free"])
    print(
        "free path, minimum energy / minimum time: "
        + ", ".join(f"{r:.2f} at {n}" for r, n in zip(ratios, nodes, strict=True))
    )
    _free_path_against_plain_opti(model, args)


def _free_path_against_plain_opti(model, args, nodes: int = 50) -> None:
    """`optimize`'s free-path minimum time against a plain Opti transcription of the same
    problem (0.5 N m torque boxes at both ends of every interval, the singularity margin at
    0.02; Ipopt at its defaults on the model's CasADi graphs), in the same run: solve times
    (`optimize` warm, median of --free-repeats; refinements included) and minimum times."""
    from agile_wrist.config import parse_config
    from agile_wrist.optimal import optimize

    cfg = parse_config(
        {
            "robot": {},
            "task": {
                "objective": "min_time",
                "path": "free",
                "start": {"euler_deg": [0, 0, 0]},
                "goal": {"euler_deg": [10, 20, 30]},
            },
            "limits": {"torque": [0.5] * 3, "min_conditioning": 0.02},
            "solver": {"nodes": nodes},
        },
        require_task=True,
    )
    timed = {}  # solver.compile: (median solve time [s], last run)
    for mode in ("auto", "optimized"):
        cfg_mode = dataclasses.replace(
            cfg, solver=dataclasses.replace(cfg.solver, compile=CompileMode(mode))
        )
        optimize(model, cfg_mode, progress=lambda m: None)  # its compiled pieces built, cached
        runs = [
            optimize(model, cfg_mode, progress=lambda m: None) for _ in range(args.free_repeats)
        ]
        timed[mode] = (statistics.median(r.solve_time_s for r in runs), runs[-1])
    wall, iterations, plain = stagewise_min_time(model, "ipopt", nodes, 1e-8, plain=True)
    for mode, (ours, run) in timed.items():
        print(
            f"free-path minimum time, {nodes} nodes, compile {mode}: optimize {ours:.3f} s "
            f"({run.duration:.6f} s), plain Opti transcription {wall:.3f} s "
            f"({iterations} iterations, {plain:.6f} s): {ours / wall:.3f}x"
        )
    print("the NLP derivatives' build on an empty cache: " + _derivative_builds(model))


def _derivative_builds(model) -> str:
    """Wall time of the node Function's derivative library built both ways into an empty
    cache folder (what a new robot costs once)."""
    import os
    import tempfile

    from agile_wrist.model.compiled import with_derivatives

    f, cells = model.node_function(), []
    saved = os.environ.get("AGILE_WRIST_CACHE")
    try:
        for optimized, label in ((False, "auto (-O0)"), (True, "optimized (-O1)")):
            with tempfile.TemporaryDirectory() as tmp:
                os.environ["AGILE_WRIST_CACHE"] = tmp
                started = time.perf_counter()
                with_derivatives(f, optimized)
                cells.append(f"{label} {time.perf_counter() - started:.1f} s")
    finally:
        if saved is None:
            os.environ.pop("AGILE_WRIST_CACHE", None)
        else:
            os.environ["AGILE_WRIST_CACHE"] = saved
    return ", ".join(cells)


def stagewise_min_time(model, solver_name, nodes, tol, plain=False):
    """Free-path minimum time written stage by stage (x_k = [alpha, dalpha, T], u_k = ddalpha,
    x_k+1 = F(x_k, u_k) first in each stage), the layout fatrop's structure detection needs;
    torque limits at both interval ends, the singularity margin at the nodes. The model's
    pieces compiled with their derivatives, or with `plain` its CasADi graphs as they are (a
    plain Opti transcription, as a CasADi user would first write it)."""
    import casadi as ca

    from agile_wrist.model.compiled import with_derivatives

    tau_f, state_f = model.inverse_dynamics_function(), model.state_function()
    if not plain:
        tau_f, state_f = with_derivatives(tau_f), with_derivatives(state_f)
    goal, t0, lim, u_scale = np.radians([10, 20, 30]), 0.11, 0.5, 300.0
    opti = ca.Opti()
    xs, us = [], []
    for _ in range(nodes):
        xs.append(opti.variable(7))
        us.append(opti.variable(3))
    xs.append(opti.variable(7))

    def step(x, u):
        h = x[6] / nodes
        return ca.vertcat(x[:3] + x[3:6] * h + 0.5 * u * h**2, x[3:6] + u * h, x[6])

    for k in range(nodes):
        x, u = xs[k], u_scale * us[k]
        opti.subject_to(xs[k + 1] == step(x, u))
        if k == 0:
            opti.subject_to(x[:6] == 0)
        for theta in (0.0, 1.0):
            dt = theta * x[6] / nodes
            tau = tau_f(x[:3] + x[3:6] * dt + 0.5 * u * dt**2, x[3:6] + u * dt, u)
            opti.subject_to(opti.bounded(-1, tau / lim, 1))
        opti.subject_to(state_f(alpha=x[:3], dalpha=x[3:6])["margin"] >= 0.02)
        opti.subject_to(x[6] >= 1e-3)
    opti.subject_to(xs[nodes][:3] == ca.DM(goal))
    opti.subject_to(xs[nodes][3:6] == 0)
    for k in range(nodes + 1):
        s = k / nodes
        opti.set_initial(
            xs[k],
            ca.vertcat(
                goal * (10 * s**3 - 15 * s**4 + 6 * s**5),
                goal * (30 * s**2 - 60 * s**3 + 30 * s**4) / t0,
                t0,
            ),
        )
    opti.minimize(xs[0][6])
    if solver_name == "fatrop":
        opts = {
            "structure_detection": "auto",
            "fatrop": {"mu_init": 0.1, "tol": tol, "print_level": 0},
        }
    else:
        opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.tol": tol}
    opts["print_time"] = False
    opti.solver(solver_name, opts)
    start = time.perf_counter()
    try:
        sol = opti.solve()
        value = float(sol.value(xs[0][6]))
    except RuntimeError:
        value = float("nan")
    return time.perf_counter() - start, opti.stats().get("iter_count", -1), value


def bench_fatrop(model, args) -> None:
    """Ipopt against fatrop on the same stage-wise free-path minimum-time problem."""
    import casadi as ca

    if not ca.has_nlpsol("fatrop"):
        print("fatrop: not in this CasADi build")
        return
    print(
        "Ipopt vs fatrop, stage-wise free-path minimum time (wall s incl. setup / iterations"
        " / minimum time [s]):"
    )
    print("| nodes | tol  | Ipopt                    | fatrop                   |")
    print("|-------|------|--------------------------|--------------------------|")
    for nodes in (25, 50, 100):
        for tol in (1e-6, 1e-8):
            cells = []
            for name in ("ipopt", "fatrop"):
                wall, iters, value = stagewise_min_time(model, name, nodes, tol)
                cells.append(f"{wall:6.2f} / {iters:4d} / {value:.6f}")
            print(f"| {nodes:5d} | {tol:.0e} | {cells[0]:<24} | {cells[1]:<24} |", flush=True)


if __name__ == "__main__":
    main()
