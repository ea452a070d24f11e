"""Receding-horizon tracking of a moving target on the simulated plant: the offline
transcription (optimal.tracking) re-solved every interval from the plant's state, its plan
handed to the simulator's controller. Imports `config`, `model`, `motion`, `optimal`,
`simulation` and `errors`.

Each re-plan is one call of the compiled re-plan (optimal.realtime): at most
tracking.max_iterations Gauss-Newton real-time iterations on the condensed horizon problem,
warm-started from the newest plan shifted to the new start. The first plan is solved to
convergence by Ipopt before the loop starts, as a controller would at start-up, and is not
counted among the re-plans. A re-plan that ends with a limit broken goes on for up to
CATCH_UP_ITERATIONS more iterations (`catch_up_replans`); with latency none, one whose
iteration still fails (a QP the linearised limits make infeasible) is re-solved by Ipopt from
the failed iterate (`rescued_replans`).

When a plan reaches the plant (tracking.latency), with h the interval and T the control
period:
- interval (default): the re-plan at t_k starts from the state measured at t_k, predicted to
  t_k + h with the plan in force (the double integrator, exact), and takes over at t_k + h:
  the standard real-time scheme;
- measured: it starts from the state at t_k and takes over at t_k plus its measured compute
  time, rounded up to a whole control period;
- none: it starts from the state at t_k and drives the plant from t_k on (a computer
  infinitely fast: an idealisation, labelled so in the result).
A re-plan's time runs from its measurement to its plan: the target samples of its horizon,
the shifted guess and the multipliers it starts from, the prediction (latency interval) and
the compiled call. A re-plan that takes longer than h misses its deadline: with latency
interval or measured it is dropped and the plan in force runs on, shifted (its later
intervals), and the miss is counted; the status is then `late`, not `tracked`. With those
latencies a re-plan's catch-up takes only the iterations that fit in the interval (timed from
its first ones), and one that still fails is dropped too, the next starting again from the
newest plan that held the limits (`dropped_replans`; warm-starting from the failed iterate
instead was measured worse: at 1 kHz with nodes 10 ms, 10 Ipopt rescues where there was 1):
Ipopt, which a controller cannot wait for, only where the plan in force would end before
the next re-plan could take over. Measured on the bench's target with max_iterations 1: an inline
Ipopt rescue after a 14 ms catch-up took 1.5 s, the plan in force ran out and the RMS error
grew to 14 deg; with the budget and the drop, the same run tracks at 8.7e-6 deg.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from threadpoolctl import threadpool_limits

from ..config import CompileMode, Config, Latency, Preview
from ..errors import ConfigError, MotionError
from ..model import BufferedCall, Model, MotorLaw, angle_between, euler_from_matrix
from ..motion import PiecewiseQuadratic
from ..optimal import (
    Method,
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
# A catch-up within a deadline takes the iterations that fit at this many times the
# re-plan's own time per iteration: a catch-up's iterations bind limits and cost more than
# the re-plan's average (at 1 kHz, 1 iteration, nodes 10 ms apart: 2-iteration re-plans of
# 0.95-1.04 ms, three misses a run, where a margin of 1 let them start).
CATCH_UP_MARGIN = 1.5
MAX_REPLANS = 100_000  # about 10 minutes of re-planning at the bench's pace


@dataclass
class _Replan:
    """One plan as computed: when, from which state, the plan and its solve's numbers."""

    t: float  # when it was computed (its measurement)
    x0: np.ndarray  # the state it starts from (measured, or predicted one interval ahead)
    plan: object  # anything with at_times
    solve_time_s: float
    iterations: int
    success: bool


def _shift(nlp: TrackingNlp, plan, t_start: float) -> np.ndarray:
    """The plan moved on to start at t_start, as a starting point of `nlp`: its acceleration
    at the middle of each interval of the new horizon, the last one held past its end. Where
    the re-plans are one node spacing apart, these are its intervals from t_start on."""
    times = t_start + nlp.h * (np.arange(nlp.n) + 0.5)
    if isinstance(plan, PiecewiseQuadratic):
        return nlp.pack(None, None, plan.accelerations_at(times))
    _, _, _, u = plan.at_times(times)
    return nlp.pack(None, None, u)


class _Predictor:
    """The controller's own prediction of the state one interval ahead: its nominal model in
    the same closed loop (PD and feed-forward on the plan in force, the same rates and
    encoder), from the loop state measured now, integrated by one RK4 step per held piece
    (the control period, or the feed-forward's): the simulator's finer steps change the
    prediction by 2e-10 rad on the bench's motion, and cost 0.4 ms more per re-plan.
    Propagating the measured state with the plan's accelerations alone ignores the PD pulling
    the wrist back to the plan, and was measured unstable (the error grew to degrees)."""

    def __init__(self, config: Config, alpha0, per: int):
        sim = replace(
            config.simulate, plant_robot=None, plant_motors=None, step=config.simulate.sample_period
        )
        nominal = Model(config.robot)
        law = MotorLaw.of(config.motors, config.limits)
        self.loop = ClosedLoop(sim, nominal, law, nominal, law, alpha0)
        self.per = per
        # into preallocated arrays: a CasADi call from Python converts its arguments and
        # results, 49 us of the 168 us a prediction took at one period (9.5 us this way)
        self.interval = BufferedCall(self.loop.period.mapaccum("prediction", per))
        # a plan the tracker computes (horizon intervals): sampled at the stages and run
        # through the periods in one compiled call (ClosedLoop.prediction_function), the
        # same bits as numpy's sampling and the mapped periods; in the loop the sampling
        # alone went 161 -> 36 us (compiled SX) -> 31 us (a C kernel, Python's calls
        # around it) -> none
        self.n = config.tracking.horizon
        whole = self.loop.prediction_function(per, self.n)
        self.whole = None if whole is None else BufferedCall(whole)

    def __call__(self, s: np.ndarray, plan, t: float) -> np.ndarray:
        fits = isinstance(plan, PiecewiseQuadratic) and plan.n_intervals == self.n
        if fits and self.whole is not None:
            with np.errstate(all="ignore"):
                return self.whole(s, t, plan.t, plan.alpha.T, plan.dalpha.T, plan.u.T)[0]
        refs = self.loop.references(plan, t, self.per)  # the hold before a first plan, say
        with np.errstate(all="ignore"):
            states, _ = self.interval(s, refs)
        return np.reshape(states, (-1, self.per))[:6, -1]


def _checked_counts(config: Config) -> tuple[int, int]:
    """(control periods per interval, re-plans) of a tracking config, or ConfigError."""
    task, tr, sim = config.task, config.tracking, config.simulate
    per = tr.interval * sim.control_rate
    if abs(per - round(per)) > 1e-9 * per or round(per) < 1:
        raise ConfigError(
            "tracking.interval",
            f"a whole number of control periods (1 / simulate.control_rate = {sim.period:g} s)",
            tr.interval,
        )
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
    return int(round(per)), replans


class Planner:
    """The start-up solve (Ipopt, to convergence) and the compiled re-plan of one config on
    the nominal `model`, with the catch-up and the Ipopt rescue; counts both. What `track`
    runs, and what `codegen --tracker` writes and records."""

    def __init__(self, config: Config, model):
        task, tr = config.task, config.tracking
        self.camera_axis = task.camera_axis
        limits, nlp_task = backed_off(config.limits, task, config.solver.backoff_for(exact=False))
        n, h = tr.horizon, tr.spacing
        compiled = config.solver.compile.value != "false"
        self.path = TargetPath(task.target)
        self.preview = tr.preview
        self.nodes = h * np.arange(n + 1)
        self.h = h  # the node spacing
        self.interval = tr.interval  # the re-planning period
        optimized = config.solver.compile is CompileMode.OPTIMIZED
        first = Method(compiled=compiled, optimized=optimized, tol=config.solver.tol)
        self.first = TrackingNlp(model, nlp_task, limits, n, h, method=first)
        rti = Method(
            "rti",
            compiled=compiled,
            max_iter=tr.max_iterations,
            options={"qpsol": "daqp", "max_catch_up": CATCH_UP_ITERATIONS},
        )
        self.nlp = TrackingNlp(model, nlp_task, limits, n, h, method=rti)
        self.catch_ups = self.rescues = self.dropped = 0
        self._lam = None  # (its start, the last re-plan's QP multipliers): where the next starts

    def _targets(self, t_now: float, t_start: float):
        """The target directions at the nodes and midpoints of a horizon from t_start, as
        known at t_now (the future of the target, or its extrapolation), in one evaluation."""
        n = self.nodes.size
        times = t_start + np.concatenate([self.nodes, self.nodes[:-1] + self.h / 2])
        if self.preview is Preview.FULL:
            both = self.path.at(times)
        else:
            both = self.path.predicted(t_now, times, self.h)
        return both[:n], both[n:]

    def start_up(self, x0) -> _Replan:
        """The first plan, from the state x0 (at rest), solved to convergence from the guess
        that points the camera along the target."""
        alpha = pointing_guess(self.path, self.camera_axis, x0[:3], self.nodes)
        alpha[0] = x0[:3]
        v = np.gradient(alpha, self.h, axis=0)
        guess = self.first.pack(alpha, v, np.diff(v, axis=0) / self.h)
        targets = self._targets(0.0, 0.0)
        sol = self.first.solve(x0, *targets, guess, t0=0.0)
        self._lam = (0.0, sol.multipliers)
        # the compiled re-plan run once on this horizon, its result dropped, as a controller
        # runs its code once before it goes live: the first call of it pays for page faults
        # and its work arrays' first touch (measured 0.2 ms on the example's 0.44 ms re-plan)
        if np.all(np.isfinite(sol.w)):
            self.nlp.solve(x0, *targets, _shift(self.nlp, sol.plan, 0.0), lam0=sol.multipliers)
        return self._record(0.0, x0, sol)

    def warm_multipliers(self, t_start: float):
        """The multipliers of the newest plan's limits (the last re-plan's QP, or the start-up
        solve's active limits) moved to a horizon from t_start: where its DAQP starts, not
        its plan (None: cold)."""
        if self._lam is None:
            return None
        t_last, lam = self._lam
        return self.nlp.shifted_multipliers(lam, round((t_start - t_last) / self.h))

    def replan_inputs(self, t_now: float, x0, t_start: float, latest):
        """(guess, p) of the compiled re-plan for a horizon from (t_start, x0), measured at
        t_now, warm-started from the plan `latest` shifted to t_start."""
        return _shift(self.nlp, latest, t_start), self.nlp.parameters(
            x0, *self._targets(t_now, t_start)
        )

    def replan(
        self, t_now: float, x0, t_start: float, latest, *, budget=None, fallback=True
    ) -> _Replan:
        """A re-plan measured at t_now for a horizon from (t_start, x0), warm-started from the
        newest plan. Where its iterations leave a limit broken: more of them, at most as many
        as fit in `budget` [s] (None: CATCH_UP_ITERATIONS); then, where it still fails, Ipopt
        if `fallback`, else the re-plan is returned failed (a controller drops it and runs the
        plan in force on; the next re-plan starts from the newest plan that held the
        limits)."""
        nlp = self.nlp
        started = time.perf_counter()  # the target samples and the guess count as the re-plan's
        targets, mids = self._targets(t_now, t_start)
        guess = _shift(nlp, latest, t_start)
        lam0 = self.warm_multipliers(t_start)
        prepared = time.perf_counter() - started
        sol = nlp.solve(x0, targets, mids, guess, t0=t_start, lam0=lam0)
        sol = replace(sol, outcome=replace(sol.outcome, solve_time_s=sol.solve_time_s + prepared))
        limit = CATCH_UP_ITERATIONS
        if budget is not None:  # the iterations that fit before the deadline, with a margin
            per_iteration = CATCH_UP_MARGIN * sol.solve_time_s / max(sol.iterations, 1)
            limit = min(limit, int((budget - sol.solve_time_s) / max(per_iteration, 1e-9)))
        if not sol.success and sol.status != "QP failed" and limit >= 1:
            more = nlp.solve(
                x0, targets, mids, sol.w, t0=t_start, max_iter=limit, lam0=sol.multipliers
            )
            sol = more.after(sol)
            self.catch_ups += 1
        if not sol.success and fallback:  # the real-time iteration lost its way: Ipopt
            rescue = self.first.solve(x0, targets, mids, _as_full(self.first, sol.plan), t0=t_start)
            self.rescues += 1
            sol = rescue.after(sol, iterations=False)
        elif not sol.success:
            self.dropped += 1
        if sol.multipliers is not None and np.all(np.isfinite(sol.multipliers)):
            self._lam = (t_start, sol.multipliers)
        return self._record(t_now, x0, sol)

    @staticmethod
    def _record(t_now: float, x0, sol) -> _Replan:
        finite = bool(np.all(np.isfinite(sol.w)))
        return _Replan(
            t_now,
            np.array(x0, float),
            sol.plan if finite else None,
            sol.solve_time_s,
            sol.iterations,
            sol.success,
        )


def track(config: Config, progress: Callable[[int, int], None] | None = None) -> TrackResult:
    """Keep the camera on config.task.target over task.duration, re-planning every
    tracking.interval over tracking.horizon nodes, on the plant of the `simulate` section,
    with the compute latency of tracking.latency, on tracking.threads threads."""
    with threadpool_limits(limits=config.tracking.threads):
        return _track(config, progress)


def _track(config: Config, progress) -> TrackResult:
    task, tr, sim = config.task, config.tracking, config.simulate
    per, replans = _checked_counts(config)
    latency, h, period = tr.latency, tr.interval, sim.period
    start_wp = resolve_targets(task)[0]
    alpha0 = euler_from_matrix(start_wp.orientation)
    build_start = time.perf_counter()
    loop = ClosedLoop.of(config, alpha0)
    planner = Planner(config, loop.nominal)
    predict = _Predictor(config, alpha0, per) if latency is Latency.INTERVAL else None
    build_time = time.perf_counter() - build_start

    s = loop.initial_state(alpha0, np.zeros(3), (alpha0, np.zeros(3), np.zeros(3)))
    start = planner.start_up(s[:6].copy())
    if start.plan is None:
        start.plan = _Hold(alpha0, h * tr.horizon)
    records, late = [start], []
    in_force = latest = start.plan  # the plan driving the plant; the newest computed
    busy_until = 0.0  # the controller's compute thread is busy until then
    skipped = 0
    samples = {k: [] for k in ("x", "tau")}
    wall_start = time.perf_counter()
    stopped = ""
    for j in range(replans):
        t_j = j * h
        takeover, new = per, None  # control periods into this interval when `new` takes over
        wanted = j + 1 < replans if latency is Latency.INTERVAL else j > 0
        if wanted and t_j < busy_until - 1e-12:
            skipped += 1  # a late re-plan still runs: no new one at this tick
        elif wanted:
            new = _replan_at(planner, predict, latency, s, t_j, per, (in_force, latest))
            records.append(new)
            late.append(new.solve_time_s > h)
            if new.plan is not None and new.success:
                latest = new.plan  # a late plan still warm-starts the next re-plan
            if latency is not Latency.NONE:
                busy_until = t_j + new.solve_time_s
            if latency is Latency.MEASURED:
                takeover = math.ceil(new.solve_time_s / period - 1e-9)
            elif latency is Latency.NONE:
                takeover = 0
            if new.plan is None or (latency is not Latency.NONE and (late[-1] or not new.success)):
                new = None  # dropped: the plan in force runs on, shifted
        refs, in_force = _references(loop, in_force, new, t_j, takeover, per)
        with np.errstate(all="ignore"):
            out, s = loop.run(s, refs, per)
        samples["x"].append(out["x"])
        samples["tau"].append(out["tau"])
        if not np.all(np.isfinite(s)):
            stopped = f"the plant's state became non-finite at t = {t_j + h:.6g} s"
            break
        if progress is not None:
            progress(j + 1, replans)
    wall = time.perf_counter() - wall_start
    return _result(
        config,
        loop,
        planner,
        records,
        np.asarray(late, bool),
        samples,
        stopped,
        {"wall_time_s": wall, "build_time_s": build_time, "skipped_replans": skipped},
    )


def _replan_at(planner, predict, latency, s, t_j, per, plans) -> _Replan:
    """The re-plan measured at t_j, warm-started from the newest plan: with latency interval
    for t_j + h from the state the plan in force leads to there (the prediction's time counts
    as the re-plan's), else for t_j from the state now. `plans`: (in force, newest). h: the
    re-planning interval."""
    h = planner.interval
    in_force, latest = plans
    # Ipopt only where the plan in force would run out before the next re-plan could help (a
    # controller cannot wait for it); always with latency none
    fallback = latency is Latency.NONE or in_force.t[-1] < t_j + 3 * h
    budget = None if latency is Latency.NONE else h
    if latency is not Latency.INTERVAL:
        return planner.replan(t_j, s[:6].copy(), t_j, latest, budget=budget, fallback=fallback)
    started = time.perf_counter()
    x_next = predict(s, in_force, t_j)
    predicted_in = time.perf_counter() - started
    new = planner.replan(t_j, x_next, t_j + h, latest, budget=h - predicted_in, fallback=fallback)
    new.solve_time_s += predicted_in
    return new


def _references(loop, in_force, new, t_j, takeover, per):
    """(the references of the interval from t_j, the plan in force after it): the plan in
    force up to `takeover` control periods, then `new` (which stays in force), if any."""
    period = loop.sim.period
    if new is None:
        return loop.references(in_force, t_j, per), in_force
    if takeover >= per:  # it takes over at the interval's end
        return loop.references(in_force, t_j, per), new.plan
    refs = np.hstack(
        [
            loop.references(in_force, t_j, takeover)[:, : takeover * loop.width],
            loop.references(new.plan, t_j + takeover * period, per - takeover),
        ]
    )
    return refs, new.plan


def _result(config, loop, planner, records, late, samples, stopped, timing) -> TrackResult:
    """The TrackResult of a run: the plant's samples re-checked for singularities, the
    pointing error, the metrics and the message."""
    task, tr, sim = config.task, config.tracking, config.simulate
    h = tr.interval
    t, x, tau, stopped = _plant_samples(loop, samples, sim, stopped)
    target = planner.path.at(t)
    camera = loop.plant_model.camera_path(x[:, :3], task.camera_axis)
    error = angle_between(camera, target)
    metrics = tracking_metrics(t, error, tr.tolerance, None, tr.max_pointing_error)
    solve_t = np.array([r.solve_time_s for r in records])
    iters = np.array([r.iterations for r in records], float)
    # per sample: the re-plan computed during its interval (with latency interval, record
    # j + 1 is computed during interval j: record 0 is the start-up before it)
    offset = 1 if tr.latency is Latency.INTERVAL else 0
    index = np.minimum((t / h + 1e-9).astype(int) + offset, len(records) - 1)
    status, message = _verdict(tr, metrics, error, stopped, late, solve_t)
    info = {
        "realtime_factor": float(t[-1] / max(timing["wall_time_s"], 1e-12)),
        **timing,
        "horizon": tr.horizon,
        "interval": h,
        "node_spacing": tr.spacing,
        "preview": tr.preview.value,
        "latency": tr.latency.value,
        "idealised": tr.latency is Latency.NONE,
        "threads": tr.threads,
        "max_iterations": tr.max_iterations,
        "compiled_replan": planner.nlp.replan_compiled,
        "initial_solve_time_s": records[0].solve_time_s,
        "catch_up_replans": planner.catch_ups,
        "rescued_replans": planner.rescues,
        "dropped_replans": planner.dropped,
        "control_rate": sim.control_rate,
    }
    return TrackResult(
        status=status,
        message=message,
        t=t,
        alpha=x[:, :3],
        target=target,
        camera=camera,
        pointing_error=error,
        tau=tau,
        solve_time=solve_t[index],
        iterations=iters[index],
        replan_t=np.array([r.t for r in records]),
        replan_solve_time=solve_t,
        replan_iterations=iters,
        replan_success=np.array([r.success for r in records], bool),
        replan_late=late,
        replan_x0=np.array([r.x0 for r in records]),
        interval=h,
        metrics=metrics,
        info=info,
    )


def _plant_samples(loop, samples, sim, stopped):
    """(t, x, tau, stopped): the plant's samples up to where it reached a singular or
    unreachable pose (then `stopped` says so), all of them otherwise."""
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
    return t[:keep], x[:keep], tau[:keep], stopped


def _verdict(tr, metrics, error, stopped, late, solve_t):
    """(status, message): stopped, exceeded (tracking.max_pointing_error), late (a deadline
    missed, where the latency is counted) or tracked."""
    misses = int(late.sum())
    counted = tr.latency is not Latency.NONE
    exceeded = bool(metrics.get("exceeded", False))
    status = (
        "stopped"
        if stopped
        else "exceeded"
        if exceeded
        else "late"
        if misses and counted
        else "tracked"
    )
    message = stopped or _message(metrics, error)
    if exceeded and not stopped:
        message += (
            f"; above tracking.max_pointing_error {metrics['max_pointing_error_bound_deg']:g} deg"
        )
    if misses and not stopped:
        times = solve_t[1:]
        message += (
            f"; {misses} of {late.size} re-plans missed their {1e3 * tr.interval:g} ms deadline "
            f"(p95 {1e3 * np.percentile(times, 95):.3g} ms, max {1e3 * times.max():.3g} ms)"
            + (
                ": their plans were dropped and the plan in force ran on"
                if counted
                else " (latency none: ignored, as if the computer were infinitely fast)"
            )
        )
    return status, message


def _message(metrics, error) -> str:
    if metrics["acquired"]:
        return (
            f"on target (within {metrics['tolerance_deg']:g} deg) from t = "
            f"{metrics['acquisition_time_s']:.4g} s; then at most "
            f"{metrics['max_pointing_error_deg']:.3g} deg"
        )
    return (
        f"the wrist does not keep up with the target: the error ends at "
        f"{np.degrees(error[-1]):.4g} deg"
    )


def _as_full(nlp: TrackingNlp, plan) -> np.ndarray:
    """A plan as a starting point of `nlp` (any vector layout)."""
    return nlp.pack(plan.alpha, plan.dalpha, plan.u)


class _Hold:
    """A plan that holds a pose (where the start-up solve returned no numbers)."""

    def __init__(self, alpha, duration: float):
        self.alpha = np.asarray(alpha, float)
        self.t = np.array([0.0, duration])
        self.u = np.zeros((1, 3))

    def at_times(self, times):
        times = np.asarray(times, float)
        zero = np.zeros((times.size, 3))
        return times, np.tile(self.alpha, (times.size, 1)), zero, zero
