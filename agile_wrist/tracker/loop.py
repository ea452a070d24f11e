"""Receding-horizon tracking of a moving target on the simulated plant: the offline
transcription (optimal.tracking) re-solved every interval from the plant's state, its first
interval handed to the simulator's controller. Imports `config`, `model`, `motion`,
`optimal`, `simulation` and `errors`.

Each re-plan is a Gauss-Newton real-time iteration (at most tracking.max_iterations SQP steps
with a line search) on the condensed horizon problem (the accelerations only: the double
integrator is linear), warm-started from the last plan shifted by one interval; each step one
dense convex QP (DAQP). The first plan is solved to convergence by Ipopt before the loop
starts, as a controller would at start-up, and is not counted among the re-plans. A re-plan
that ends with a limit broken goes on for up to CATCH_UP_ITERATIONS more iterations
(`catch_up_replans`); one whose iteration still fails (a QP the linearised limits make
infeasible) is re-solved by Ipopt from the failed iterate: slower, so it shows in the solve
times and deadline misses, and counted in `rescued_replans`.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ..config import Config, Preview
from ..errors import ConfigError, MotionError
from ..model import angle_between, euler_from_matrix
from ..optimal import (
    TargetPath,
    TrackingNlp,
    backed_off,
    pointing_guess,
    resolve_targets,
    tracking_metrics,
)
from ..simulation import ClosedLoop
from .result import TrackResult

# Real-time iterations a re-plan may add, before Ipopt, where max_iterations leave a limit
# broken. Measured with max_iterations 1 on the bench's 60 deg/s target: 3 of 199 re-plans
# (t = 0.03, 0.35 and 0.40 s, while the wrist catches up), where one step from the shifted
# plan leaves a torque limit broken on the horizon's last interval, converge in 10-20 more
# (18-32 ms), where Ipopt took 52 ms. Handing such plans over instead (the interval that
# runs holds every limit) was measured worse: the broken tails piled up until one re-plan
# needed Ipopt, 255 ms.
CATCH_UP_ITERATIONS = 20
MAX_REPLANS = 100_000  # about 10 minutes of re-planning at the bench's pace


def _shift(nlp: TrackingNlp, plan) -> np.ndarray:
    """The last plan moved one interval on (drop the first interval, extend by the last), as
    a starting point of `nlp`."""
    alpha, dalpha, ddalpha = plan.alpha, plan.dalpha, plan.u
    h = nlp.h
    a_end = alpha[-1] + dalpha[-1] * h + 0.5 * ddalpha[-1] * h**2
    v_end = dalpha[-1] + ddalpha[-1] * h
    return nlp.pack(
        np.vstack([alpha[1:], a_end]),
        np.vstack([dalpha[1:], v_end]),
        np.vstack([ddalpha[1:], ddalpha[-1:]]),
    )


def track(config: Config, progress: Callable[[int, int], None] | None = None) -> TrackResult:
    """Keep the camera on config.task.target over task.duration, re-planning every
    tracking.interval over tracking.horizon nodes, on the plant of the `simulate` section."""
    task, tr, sim = config.task, config.tracking, config.simulate
    per = tr.interval * sim.control_rate
    if abs(per - round(per)) > 1e-9 * per or round(per) < 1:
        raise ConfigError(
            "tracking.interval",
            f"a whole number of control periods (1 / simulate.control_rate = {sim.period:g} s)",
            tr.interval,
        )
    per = int(round(per))
    replans = int(round(task.duration / tr.interval))
    if replans < 1:
        raise ConfigError(
            "tracking.interval",
            f"at most task.duration ({task.duration:g} s): one re-plan at least",
            tr.interval,
        )
    if replans > MAX_REPLANS:
        raise ConfigError(
            "task.duration",
            f"at most {MAX_REPLANS:,} re-plans (task.duration / tracking.interval)",
            task.duration,
            message=f"{replans:,} re-plans ({task.duration:g} s every {tr.interval:g} s) would "
            f"take hours; at most {MAX_REPLANS:,} (a shorter task.duration or a longer "
            "tracking.interval)",
        )
    path = TargetPath(task.target)
    start_wp = resolve_targets(task)[0]
    alpha0 = euler_from_matrix(start_wp.orientation)
    build_start = time.perf_counter()
    loop = ClosedLoop(config, alpha0)
    nlp_limits, nlp_task = backed_off(config.limits, task, config.solver.backoff_for(exact=False))
    n, h = tr.horizon, tr.interval
    compiled = config.solver.compile.value != "false"
    # the first plan, solved to convergence before the loop starts (a controller's start-up);
    # then every re-plan takes at most max_iterations real-time iterations
    first = TrackingNlp(
        loop.nominal, nlp_task, nlp_limits, n, h, compiled=compiled, tol=config.solver.tol
    )
    nlp = TrackingNlp(
        loop.nominal,
        nlp_task,
        nlp_limits,
        n,
        h,
        compiled=compiled,
        max_iter=tr.max_iterations,
        method="rti",
        method_options={"qpsol": "daqp"},
        condensed=True,
    )
    build_time = time.perf_counter() - build_start

    hold = _Hold(alpha0)
    s = loop.initial_state(alpha0, np.zeros(3), (alpha0, np.zeros(3), np.zeros(3)))
    nodes = h * np.arange(n + 1)
    guess_alpha = pointing_guess(path, task.camera_axis, alpha0, nodes)
    guess_alpha[0] = alpha0
    guess_v = np.gradient(guess_alpha, h, axis=0)
    guess = first.pack(guess_alpha, guess_v, np.diff(guess_v, axis=0) / h)
    samples = {k: [] for k in ("x", "tau")}
    solve_t, iters, ok_flags, t_plans = [], [], [], []
    wall_start = time.perf_counter()
    stopped, initial_solve, rescues, catch_ups = "", 0.0, 0, 0
    for j in range(replans):
        t0 = j * h
        x_now = s[:6]
        if tr.preview is Preview.FULL:
            targets, mids = path.at(t0 + nodes), path.at(t0 + nodes[:-1] + h / 2)
        else:
            targets = path.predicted(t0, t0 + nodes, h)
            mids = path.predicted(t0, t0 + nodes[:-1] + h / 2, h)
        if j == 0:
            sol = first.solve(x_now, targets, mids, guess, t0=t0)
            initial_solve = sol.solve_time_s
        else:
            sol = nlp.solve(x_now, targets, mids, guess, t0=t0, warm=True)
            if not sol.success:  # limits still broken: more of the same iterations first
                more = nlp.solve(
                    x_now, targets, mids, sol.w, t0=t0, warm=True, max_iter=CATCH_UP_ITERATIONS
                )
                more.solve_time_s += sol.solve_time_s
                more.iterations += sol.iterations
                sol = more
                catch_ups += 1
            if not sol.success:  # the real-time iteration lost its way: re-solve robustly
                rescue = first.solve(x_now, targets, mids, _as_full(first, sol.plan), t0=t0)
                rescue.solve_time_s += sol.solve_time_s
                rescues += 1
                sol = rescue
        plan = sol.plan if np.all(np.isfinite(sol.w)) else hold
        t_plans.append(t0)
        solve_t.append(sol.solve_time_s)
        iters.append(sol.iterations)
        ok_flags.append(sol.success)
        refs = loop.references(plan, t0, per)
        with np.errstate(all="ignore"):
            out, s = loop.run(s, refs, per)
        samples["x"].append(out["x"])
        samples["tau"].append(out["tau"])
        if not np.all(np.isfinite(s)):
            stopped = f"the plant's state became non-finite at t = {t0 + h:.6g} s"
            break
        if np.all(np.isfinite(sol.w)):
            guess = _shift(nlp, sol.plan)
        if progress is not None:
            progress(j + 1, replans)
    wall = time.perf_counter() - wall_start

    x = np.vstack(samples["x"])
    t = np.arange(x.shape[0]) * sim.sample_period
    tau = np.vstack(samples["tau"])
    keep = t.size
    try:
        loop.plant_model.evaluate(
            t, x[:, :3], x[:, 3:], np.zeros((t.size, 3)), min_conditioning=sim.min_conditioning
        )
    except MotionError as exc:
        keep = max(int(np.searchsorted(t, exc.t)), 1)
        stopped = f"the plant stopped: {exc}"
    t, x, tau = t[:keep], x[:keep], tau[:keep]
    target = path.at(t)
    camera = loop.plant_model.camera_path(x[:, :3], task.camera_axis)
    error = angle_between(camera, target)
    metrics = tracking_metrics(t, error, tr.tolerance, None, tr.max_pointing_error)
    index = np.minimum((t / h + 1e-9).astype(int), len(solve_t) - 1)
    solve_time = np.asarray(solve_t)[index]
    iterations = np.asarray(iters, float)[index]
    ok = not stopped and not metrics.get("exceeded", False)
    if stopped:
        message = stopped
    elif metrics["acquired"]:
        message = (
            f"on target (within {metrics['tolerance_deg']:g} deg) from t = "
            f"{metrics['acquisition_time_s']:.4g} s; then at most "
            f"{metrics['max_pointing_error_deg']:.3g} deg"
        )
    else:
        message = (
            f"the wrist does not keep up with the target: the error ends at "
            f"{np.degrees(error[-1]):.4g} deg"
        )
    if metrics.get("exceeded") and not stopped:
        message += (
            f"; above tracking.max_pointing_error {metrics['max_pointing_error_bound_deg']:g} deg"
        )
    info = {
        "realtime_factor": float(t[-1] / max(wall, 1e-12)),
        "wall_time_s": wall,
        "build_time_s": build_time,
        "horizon": n,
        "interval": h,
        "preview": tr.preview.value,
        "max_iterations": tr.max_iterations,
        "initial_solve_time_s": initial_solve,
        "catch_up_replans": catch_ups,
        "rescued_replans": rescues,
        "control_rate": sim.control_rate,
    }
    return TrackResult(
        ok,
        message,
        t,
        x[:, :3],
        target,
        camera,
        error,
        tau,
        solve_time,
        iterations,
        np.asarray(t_plans),
        np.asarray(solve_t),
        np.asarray(iters),
        np.asarray(ok_flags, bool),
        h,
        metrics,
        info,
    )


def _as_full(nlp: TrackingNlp, plan) -> np.ndarray:
    """A plan as a starting point of `nlp` (any vector layout)."""
    return nlp.pack(plan.alpha, plan.dalpha, plan.u)


class _Hold:
    """A plan that holds a pose (where a solve returned no numbers)."""

    def __init__(self, alpha):
        self.alpha = np.asarray(alpha, float)

    def at_times(self, times):
        times = np.asarray(times, float)
        zero = np.zeros((times.size, 3))
        return times, np.tile(self.alpha, (times.size, 1)), zero, zero
