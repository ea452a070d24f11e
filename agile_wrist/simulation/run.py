"""The closed loop: the controller at its rate, the plant integrated between its samples.

Each control period k (length T = 1 / control_rate) is one CasADi Function, `period`:

1. the controller reads the plant's motor angles phi10, quantised to the encoder's
   resolution 2 pi / (counts N) at the joint, and computes the PD command on the error
   e = phi10_ref - phi10_meas, u = kp e + kd d, held over the period (ZOH), with d the
   difference (e - e_prev) / T, or with derivative_cutoff_hz f_c that difference low-passed,
   d = a d_prev + (1 - a) (e - e_prev) / T, a = exp(-2 pi f_c T);
2. the feed-forward tau_ff of the nominal model is held too, as a digital controller holds
   its whole command: over the period, or over each of its pieces at
   simulate.feedforward_rate (a drive that updates its set-point faster than the loop). Each
   piece's value is the nominal torque at the piece's middle: held from its start it would
   lag by half a piece; at the middle the error is of second order, and half that of the
   piece's mean (`_piece_feedforward`);
3. the plant is integrated over each piece by fixed RK4 steps of length `step` under the
   constant joint torque command u + tau_ff. So the torque the plant receives is piecewise
   constant, one CSV row per piece, and another simulator driven by the rows' commands
   reproduces the motion.

`period` is compiled to C once per plant, controller and rates (cached, like the model's
compiled code), and `Function.mapaccum` runs it over a stretch of periods in one call: no
Python loop over integration steps.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from ..config import Config, ControllerConfig, SimulateConfig
from ..errors import ConfigError
from ..model import (
    C_FLAGS,
    C_PRELUDE,
    CKernel,
    CompilerUnavailable,
    Model,
    MotorLaw,
    angle_difference,
    build,
    dense_sparsities_c,
    external_api,
    generate_c,
    kernel_sources,
    with_compiler,
)
from .plant import Plant, feedforward_function, motor_side_inertia

log = logging.getLogger(__name__)
CHUNK = 500  # periods per mapaccum call: a progress report at least every 500 periods
MAX_STEPS = 5_000_000  # RK4 steps of one simulation (about 1 GB of reference samples)
PERIOD_FLAGS = ("-O1", "-fPIC", "-shared")


def gains(ctrl: ControllerConfig, model: Model, params: MotorLaw, alpha0) -> tuple:
    """(kp, kd) per motor: as given, or from simulate.controller.bandwidth_hz, critically
    damped on the nominal motor-side inertia I at the start pose: kp = I w^2, kd = 2 I w."""
    if ctrl.kp is not None:
        return ctrl.kp, ctrl.kd
    omega = 2 * np.pi * ctrl.bandwidth_hz
    inertia = motor_side_inertia(model, params, alpha0)
    return inertia * omega**2, 2 * inertia * omega


def encoder_quantum(sim: SimulateConfig, params: MotorLaw) -> np.ndarray | None:
    """The joint-side angle of one encoder count per motor [rad], or None (exact angles)."""
    if sim.encoder_counts is None:
        return None
    return 2 * np.pi / (sim.encoder_counts * params.gear)


def _quantise(phi, quantum):
    if quantum is None:
        return phi
    q = ca.DM(quantum)
    return q * ca.floor(phi / q + 0.5)


OUTPUTS = (
    ("x", 6),
    ("phi10", 3),
    ("phi10_ref", 3),
    ("w10", 3),
    ("tau_cmd", 3),
    ("tau", 3),
    ("saturated", 3),
    ("drive", 3),
    ("phi10_meas", 3),
)


def _piece_feedforward(ff: ca.Function, refs, first: int, steps: int) -> ca.MX:
    """The feed-forward held over the steps first .. first + steps - 1 of a period: the
    nominal torque at the piece's middle (a step's start for an even count of steps, a step's
    middle for an odd one).

    Held at its middle, a torque that varies over the piece leaves an error of the order
    T^2 / 24 of its change; held at its mean over the piece, T^2 / 12. Measured on a perfect
    plant with the feed-forward alone over 0.5 s at 1 kHz: 5.3e-4 deg at the middle, 1.06e-3
    deg at the mean (both fall 4.000x when the rate doubles), and the middle needs one
    evaluation of the nominal model per piece where the mean needs three per RK4 step."""
    j = first + steps // 2
    column = 3 * j if steps % 2 == 0 else 3 * j + 1
    r = refs[:, column]
    return ff(r[0:3], r[3:6], r[6:9])[0]


def period_function(
    plant: Plant, ff: ca.Function, sim: SimulateConfig, kp, kd, quantum, feedforward: bool
) -> ca.Function:
    """casadi.Function "period": (s[12] = (alpha, dalpha, e_prev, d_prev), R[9 x 3 n]: the
    reference (alpha, dalpha, ddalpha) at the start (limit from the right), middle and end
    (limit from the left) of each step) -> (s_next, y).

    The PD term is computed at the period's start and held over the period; the feed-forward
    is held over each of the period's `pieces` (simulate.feedforward_rate / control_rate, 1
    by default), so the joint-side command the motors receive is constant on each piece. y
    stacks, per piece, the samples of OUTPUTS: the state, motor angles, reference angles and
    speeds at the piece's start, the piece's command, the torque on the links over the piece
    (its mean, by the RK4 weights: the command itself where the motors add no losses and
    their limit does not move), whether the motor saturated during it, the drive N tau_m
    over it (the command after saturation, before the motor's own losses) and the motor
    angles as the encoders read them at its start."""
    n, h, period, pieces = sim.substeps, sim.step, sim.period, sim.feedforward_pieces
    per_piece = n // pieces

    x = ca.MX.sym("x", 6)
    u = ca.MX.sym("u", 3)
    stages = []
    for frac in (None, 0.5, 0.5, 1.0):
        xs = x if frac is None else x + frac * h * stages[-1][0]
        xdot, m10, sat, w10, drive = plant.dynamics(xs, u)
        stages.append((xdot, m10, sat, drive, w10))
    (k1, m1, s1, d1, w1), (k2, m2, s2, d2, _), (k3, m3, s3, d3, _), (k4, m4, s4, d4, _) = stages
    step = ca.Function(
        "rk4_step",
        [x, u],
        [
            x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4),
            (m1 + 2 * m2 + 2 * m3 + m4) / 6,
            ca.fmax(ca.fmax(s1, s2), ca.fmax(s3, s4)),
            (d1 + 2 * d2 + 2 * d3 + d4) / 6,
            w1,  # the motor speeds at the step's start
        ],
        ["x", "u"],
        ["x_next", "m10", "saturated", "drive", "w10"],
    )
    substeps = step.mapaccum("substeps", per_piece)

    s = ca.MX.sym("s", 12)
    refs = ca.MX.sym("R", 9, 3 * n)
    x0, e_prev, d_prev = s[0:6], s[6:9], s[9:12]
    phi = plant.motor_angles(x0[0:3])
    r0 = refs[:, 0]
    phi_ref = ff(r0[0:3], r0[3:6], r0[6:9])[1]
    # the angle between them: the motor angles are principal values, and a motor passing
    # +-pi would otherwise see an error of 2 pi and saturate
    e = angle_difference(phi_ref, _quantise(phi, quantum))
    cutoff = sim.controller.derivative_cutoff_hz
    a = 0.0 if cutoff is None else float(np.exp(-2 * np.pi * cutoff * period))
    d = a * d_prev + (1 - a) * (e - e_prev) / period
    u_pd = ca.DM(kp) * e + ca.DM(kd) * d
    ys, xk = [], x0
    for p in range(pieces):
        first = p * per_piece
        tau_cmd = u_pd + (_piece_feedforward(ff, refs, first, per_piece) if feedforward else 0)
        r = refs[:, 3 * first]
        phi_p = phi if p == 0 else plant.motor_angles(xk[0:3])
        phi_ref_p = phi_ref if p == 0 else ff(r[0:3], r[3:6], r[6:9])[1]
        xs, m10, saturated, drive, speeds = substeps(xk, ca.repmat(tau_cmd, 1, per_piece))
        w10 = speeds[:, 0]  # at the piece's start: the first step's first stage
        mean = ca.sum2(m10) / per_piece
        busy = ca.vertcat(*(ca.mmax(saturated[i, :]) for i in range(3)))
        held = ca.sum2(drive) / per_piece
        read = _quantise(phi_p, quantum)
        ys.append(ca.vertcat(xk, phi_p, phi_ref_p, w10, tau_cmd, mean, busy, held, read))
        xk = xs[:, -1]
    return ca.Function(
        "period", [s, refs], [ca.vertcat(xk, e, d), ca.vertcat(*ys)], ["s", "R"], ["s_next", "y"]
    )


def compiled(f: ca.Function) -> ca.Function:
    """`f` compiled to C (cached by its code), or `f` itself where no compiler works."""

    def c():
        code, _ = generate_c([f], f"{f.name()}_sim", batch=False)
        return ca.external(f.name(), str(build(code, f"{f.name()}_sim", PERIOD_FLAGS)))

    return with_compiler(c, lambda: f, what="the simulation")[0]


def run_periods(
    period: ca.Function,
    s0: np.ndarray,
    refs: np.ndarray,
    n_periods: int,
    width: int,
    progress: Callable[[int, int], None] | None = None,
    maps: dict | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(y of every period (24 pieces, n_periods), the state s after the last): `period`
    mapped over stretches of CHUNK periods, the state carried from one stretch to the next;
    `maps` keeps the mapped Functions between calls."""
    out = np.empty((period.size1_out(1), n_periods))
    maps = {} if maps is None else maps
    s = s0
    for start in range(0, n_periods, CHUNK):
        size = min(CHUNK, n_periods - start)
        if size not in maps:
            maps[size] = period.mapaccum("simulation", size)
        block = refs[:, start * width : (start + size) * width]
        states, y = maps[size](s, block)
        out[:, start : start + size] = np.asarray(y, float)
        s = np.asarray(states, float)[:, -1]
        if progress is not None:
            progress(start + size, n_periods)
    return out, s


class _ReferencesKernel(CKernel):
    """(starts, t, alpha, dalpha, u) -> R: a PiecewiseQuadratic of n intervals (knots t,
    alpha and dalpha 3 x (n + 1), u 3 x n) at the three RK4 stages (0, step / 2, step after
    each of the `steps` starts), column 3 i + j stage j of step i, rows alpha, dalpha, u:
    PiecewiseQuadratic.at_times's operations in its order (the time clipped to the knots,
    the last knot at or before it, at most n - 1, tau = ((time - t_k) / h) h)."""

    flags = (*C_FLAGS, "-ffp-contract=off")  # a fused multiply-add would change the bits

    def __init__(self, steps: int, n: int, step: float):
        self.steps, self.n, self.step = int(steps), int(n), float(step)
        step_c = self.step.hex().replace(".", "_").replace("-", "m").replace("+", "p")
        self.name = f"references_{self.steps}_{self.n}_{step_c}"  # a C identifier

    @cached_property
    def source(self) -> str:
        name, steps, n = self.name, self.steps, self.n
        shapes = {
            "s": (steps, 1),
            "t": (n + 1, 1),
            "a": (3, n + 1),
            "u": (3, n),
            "r": (9, 3 * steps),
        }
        return f"""
/* agile-wrist: a plan at the RK4 stages of the controller's prediction (simulation/run.py) */
{C_PRELUDE}
{dense_sparsities_c(name, shapes)}
static const casadi_real {name}_offset[3] = {{0.0, {self.step / 2!r}, {self.step!r}}};

CASADI_SYMBOL_EXPORT int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                                casadi_real* w, int mem) {{
  const casadi_real *starts = arg[0], *t = arg[1], *al = arg[2], *dal = arg[3], *u = arg[4];
  casadi_real *o, time, h, tau;
  casadi_int i, j, k, a;
  (void) iw; (void) w; (void) mem;
  if (!res[0]) return 0;
  for (i = 0; i < {steps}; ++i)
    for (j = 0; j < 3; ++j) {{
      time = starts[i] + {name}_offset[j];
      time = fmin(fmax(time, t[0]), t[{n}]);
      for (k = 0; k < {n - 1} && t[k + 1] <= time; ++k) {{}}
      h = t[k + 1] - t[k];
      tau = ((time - t[k]) / h) * h;
      o = res[0] + 9 * (3 * i + j);
      for (a = 0; a < 3; ++a) {{
        o[a] = al[a + 3 * k] + dal[a + 3 * k] * tau + 0.5 * u[a + 3 * k] * (tau * tau);
        o[3 + a] = dal[a + 3 * k] + u[a + 3 * k] * tau;
        o[6 + a] = u[a + 3 * k];
      }}
    }}
  return 0;
}}

{external_api(name, ["s", "t", "a", "a", "u"], ["r"], 0)}
"""


class ClosedLoop:
    """The compiled controller-and-plant period (see the module docstring), and the loop
    state it starts from: the controller of `sim` and its feed-forward on the nominal model
    and motor law, driving the plant's; the gains set at the start pose alpha0.
    `ClosedLoop.of(config, alpha0)` builds it from a config's robot, motors and plant."""

    def __init__(
        self,
        sim: SimulateConfig,
        nominal: Model,
        nominal_law: MotorLaw,
        plant: Model,
        plant_law: MotorLaw,
        alpha0,
    ):
        self.sim = sim
        self.nominal = nominal
        self.plant_model = plant
        self.plant_params = plant_law
        self.kp, self.kd = gains(sim.controller, nominal, nominal_law, alpha0)
        self.quantum = encoder_quantum(sim, self.plant_params)
        self.plant = Plant(self.plant_model, self.plant_params, sim.coulomb_speed)
        self.ff = feedforward_function(nominal, nominal_law, sim.coulomb_speed)
        self.period_graph = period_function(
            self.plant, self.ff, sim, self.kp, self.kd, self.quantum, sim.controller.feedforward
        )
        self.period = compiled(self.period_graph)
        self.width = 3 * sim.substeps
        self.maps: dict = {}

    @classmethod
    def of(cls, config: Config, alpha0) -> ClosedLoop:
        """The loop of `config`: its `simulate` section, the nominal robot and motors against
        the plant's (simulate.plant)."""
        return cls(
            config.simulate,
            Model(config.robot),
            MotorLaw.of(config.motors, config.limits),
            Model(config.plant_robot),
            MotorLaw.of(config.plant_motors, config.limits),
            alpha0,
        )

    def initial_state(self, alpha, dalpha, reference) -> np.ndarray:
        """s = (alpha, dalpha, e_prev, d_prev) with no derivative kick at the first sample."""
        phi = np.asarray(self.plant.motor_angles(alpha), float).ravel()
        phi_ref = np.asarray(self.ff(*reference)[1], float).ravel()
        q = self.quantum
        meas = phi if q is None else q * np.floor(phi / q + 0.5)
        e = angle_difference(phi_ref, meas)  # wrapped, as the loop's own error
        return np.concatenate([alpha, dalpha, e, np.zeros(3)])

    def references(self, plan, t0: float, n_periods: int) -> np.ndarray:
        """The plan (anything with `at_times`) at every RK4 stage of n_periods periods from t0:
        the R input of the period Function, (9, width n_periods)."""
        sim = self.sim
        steps = self.stage_starts(t0, n_periods)
        # one evaluation of the plan at every stage: column 3 k + j is stage j of step k
        times = (steps[:, None] + np.array([0.0, sim.step / 2, sim.step])).ravel()
        _, a, v, u = plan.at_times(times)
        return np.vstack([a.T, v.T, u.T])

    def stage_starts(self, t0: float, n_periods: int) -> np.ndarray:
        """The start of each RK4 step of n_periods periods from t0 (references())."""
        return t0 + np.arange(n_periods * self.sim.substeps) * self.sim.step

    def references_function(self, n_periods: int, n_intervals: int) -> ca.Function | None:
        """references() as one compiled call for a PiecewiseQuadratic of n_intervals:
        (stage_starts(t0, n_periods), t (n + 1), alpha, dalpha (3 x (n + 1)), ddalpha (3 x n))
        -> R, the same bits (the same operations as at_times, in C without contraction), where
        numpy's dozen calls took 161 us of a re-plan's prediction between the plant's periods
        (31 us in the loop this way, Python's calls around it included); None without a C
        compiler (references() is then the way, as for any other plan)."""
        kernel = _ReferencesKernel(n_periods * self.sim.substeps, n_intervals, self.sim.step)
        try:
            return kernel.function
        except CompilerUnavailable:
            return None

    def prediction_function(self, n_periods: int, n_intervals: int) -> ca.Function | None:
        """The loop run from state s for n_periods periods from t0 on a PiecewiseQuadratic of
        n_intervals, as one compiled call: (s, t0, t (n + 1), alpha, dalpha (3 x (n + 1)),
        ddalpha (3 x n)) -> the plant's (alpha, dalpha) after them. The plan sampled at the
        stages as references_function does, the periods as run() does: the same bits, with
        no Python between them (a controller's prediction of its state one re-plan ahead,
        tracker). None without a C compiler."""
        sim, n = self.sim, n_intervals
        sampling = self.references_function(n_periods, n)
        if sampling is None:
            return None
        name = f"prediction_{n_periods}_{n}"
        s, t0, knots = ca.MX.sym("s", 12), ca.MX.sym("t0"), ca.MX.sym("t", n + 1)
        alpha, dalpha = ca.MX.sym("alpha", 3, n + 1), ca.MX.sym("dalpha", 3, n + 1)
        u = ca.MX.sym("u", 3, n)
        starts = t0 + ca.DM(np.arange(n_periods * sim.substeps) * sim.step)  # stage_starts'
        refs = sampling(starts, knots, alpha, dalpha, u)
        states, _ = self.period_graph.mapaccum("periods", n_periods)(s, refs)
        f = ca.Function(name, [s, t0, knots, alpha, dalpha, u], [states[:6, -1]])
        code, _ = generate_c([f], f"{name}_sim", batch=False)
        code += kernel_sources(code)
        flags = (*PERIOD_FLAGS, "-ffp-contract=off")  # the kernel's bits
        try:
            return ca.external(name, str(build(code, f"{name}_sim", flags)))
        except CompilerUnavailable:
            return None

    def run(self, s, refs, n_periods):
        """(samples by OUTPUTS name, the state after) of n_periods periods from state s."""
        y, s = run_periods(self.period, s, refs, n_periods, self.width, maps=self.maps)
        return split_outputs(y), s


def split_outputs(y: np.ndarray) -> dict[str, np.ndarray]:
    """The rows of run_periods' y by OUTPUTS name, each (n_periods pieces, size), in time
    order (a period's pieces one after the other)."""
    width = sum(size for _, size in OUTPUTS)
    pieces = y.shape[0] // width
    # (pieces width, periods) -> (width, periods pieces): sample k p + j is piece j of period k
    y = y.reshape(pieces, width, -1).transpose(1, 2, 0).reshape(width, -1)
    out, row = {}, 0
    for name, size in OUTPUTS:
        out[name] = y[row : row + size].T
        row += size
    return out


@dataclass(frozen=True)
class LoopRun:
    """What simulate_loop ran: the samples by OUTPUTS name (and "t") at every held piece up
    to the end, the reference at those instants, the loop it built (models, motor laws,
    gains, encoder quantum) and the times it took [s]."""

    samples: dict[str, np.ndarray]
    reference: object
    loop: ClosedLoop
    build_time_s: float
    wall_time_s: float


def simulate_loop(
    config: Config,
    reference,
    progress: Callable[[int, int], None] | None = None,
) -> LoopRun:
    """Run the closed loop along `reference` from its start (plus simulate.initial_error)
    until its end plus simulate.settle."""
    sim = config.simulate
    build_start = time.perf_counter()
    end = reference.duration + sim.settle
    n_periods = int(round(end * sim.control_rate)) + 1
    n = sim.substeps
    if n_periods * n > MAX_STEPS:
        # the key that made the run long: a settle longer than the motion, else the step
        key = "simulate.settle" if sim.settle > reference.duration else "simulate.step"
        raise ConfigError(
            key,
            f"at most {MAX_STEPS:,} integration steps",
            n_periods * n,
            message=f"{n_periods * n:,} RK4 steps ({end:g} s at {sim.step:g} s) would need about "
            f"{n_periods * n * 220 / 1e9:.3g} GB of reference samples; at most {MAX_STEPS:,} "
            "(a longer simulate.step, a lower control_rate, a shorter settle or motion)",
            source=None if config.source is None else str(config.source),
        )
    width = 3 * n
    # the reference at the start (from the right), middle and end (from the left) of each step
    steps = np.arange(n_periods * n) * sim.step
    samples_at = [
        reference.at(steps, "right"),
        reference.at(steps + sim.step / 2),
        reference.at(steps + sim.step, "left"),
    ]
    refs = np.empty((9, width * n_periods))
    for j, r in enumerate(samples_at):
        refs[:, j::3] = np.vstack([r.alpha.T, r.dalpha.T, r.ddalpha.T])
    ref = samples_at[0]

    loop = ClosedLoop.of(config, ref.alpha[0])
    build_time = time.perf_counter() - build_start
    alpha0 = ref.alpha[0] + sim.initial_error
    s0 = loop.initial_state(alpha0, ref.dalpha[0], (ref.alpha[0], ref.dalpha[0], ref.ddalpha[0]))

    start = time.perf_counter()
    with np.errstate(all="ignore"):
        y, _ = run_periods(loop.period, s0, refs, n_periods, width, progress)
    wall = time.perf_counter() - start
    rows = int(round(end / sim.sample_period)) + 1  # the last period's pieces up to `end`
    samples = {name: value[:rows] for name, value in split_outputs(y).items()}
    samples["t"] = np.arange(rows) * sim.sample_period
    return LoopRun(samples, reference.at(samples["t"]), loop, build_time, wall)
