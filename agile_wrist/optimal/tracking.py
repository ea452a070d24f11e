"""Tracking a moving target, the transcription: one for the offline optimum (`optimize` with
objective min_tracking, solve_tracking.py) and for the receding-horizon tracker (`agile-wrist
track`); solved by tracking_nlp.py (Ipopt, or the real-time iteration).

Over n intervals of length h, states alpha, dalpha at the nodes, ddalpha = u_k constant on
each interval (the double integrator integrated exactly), the start state x0 and the target
directions at the nodes and the interval midpoints as parameters. Objective

    integral of  w_pointing e^2 + w_torque sum_X (m10_X / tau_ref_X)^2 + w_roll (omega . c)^2

(pointing and roll by Simpson's rule on nodes and midpoints, so that the motion between
nodes is held to the target too; torques trapezoidal on the interval ends), e the angle
between the camera axis c and the target, as the chord |c - d|^2 = 4 sin^2(e / 2) (e^2 to
second order: 2.5e-5 relative at 1 deg), tau_ref the torque limits (1 N m where none), the
roll term only with roll: min_rate. The objective is a sum of squared residuals divided by
w_torque T (T = n h), so Ipopt sees numbers of order one and a Gauss-Newton real-time
iteration (method "rti", for the tracker) solves one convex QP per iteration.
Every limit of optimal.limits applies: torques at both ends of every interval, speeds,
envelope, singularity margin and serial measure, reach and tilt cone at the nodes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..config import CompileMode, RollMode
from ..model import LimitSet, Model, euler_from_matrix, pointing_matrix, with_compiler
from .nlp import check_points, check_states, model_at_check_points, torques_at
from .targets import TargetPath

V_SCALE, U_SCALE = 1.0, 100.0  # [rad/s], [rad/s^2]: variable scaling of the transcription


def model_functions(
    model: Model, camera_axis, condensed: bool, compiled: bool, optimized: bool = False, before=None
):
    """(node, pointing) Functions: plain graphs for the condensed re-plan (compiled as a
    whole, optimal.realtime); for Ipopt, the model's compiled pieces with their derivatives
    (where a C compiler is found; at -O1 with `optimized`, solver.compile: optimized;
    `before()` is called before the node Function's compile)."""
    if condensed:
        return model.node_function(camera_axis), model.pointing_function(camera_axis)
    funs, _ = with_compiler(
        lambda: (
            model.node_function(camera_axis, compiled=True, optimized=optimized, before=before),
            model.pointing_function(camera_axis, compiled=True, optimized=optimized),
        ),
        lambda: (model.node_function(camera_axis), model.pointing_function(camera_axis)),
        CompileMode.AUTO if compiled else CompileMode.OFF,
        "the tracking transcription",
    )
    return funs


@dataclass(frozen=True)
class Transcription:
    """The tracking problem as expressions: variables w = (alpha, vel, acc) node by node,
    parameters p = (x0, target directions at the nodes, at the midpoints), the weighted
    residuals (objective |r|^2), the constraints with their bounds; the first n_dynamics rows
    are the start state and the exact integration."""

    w: ca.MX
    p: ca.MX
    residual: ca.MX
    constraints: ca.MX
    lbg: np.ndarray
    ubg: np.ndarray
    n_dynamics: int
    torque_rows: np.ndarray  # (rows,) bool: the motor torque limits (boxes, envelopes)
    lifted: LiftedNodes | None = None
    # (rows,) the node (or interval) each row holds at, and (rows,) what it is apart from
    # that (its block, its row in the block, its point in the interval): row_shift()
    row_nodes: np.ndarray | None = None
    row_kinds: np.ndarray | None = None


@dataclass(frozen=True)
class LiftedNodes:
    """The node Function's outputs at the transcription's states as symbols (`outputs`, one
    per output of `function`, columns the states), with the states they stand for (`states`:
    6 x states, alpha over dalpha, affine in w). The residuals and constraints are then
    expressions in (w, p, outputs), and whoever differentiates them chains the model's own
    Jacobian in: optimal.realtime takes it from the SX Function, 3.9 us a node against
    6.9 us by forward mode through the calls."""

    function: ca.Function
    states: ca.MX
    outputs: tuple[ca.MX, ...]

    def evaluated(self) -> ca.MX:
        """vec of the outputs, output by output, as the Function gives them at the states."""
        values = self.function.map(self.states.shape[1])(self.states[:3, :], self.states[3:, :])
        return ca.vertcat(*[ca.vec(v) for v in values])

    @property
    def symbols(self) -> ca.MX:
        return ca.vertcat(*[ca.vec(o) for o in self.outputs])


def row_shift(kinds: np.ndarray, nodes: np.ndarray, steps: int) -> np.ndarray:
    """For each row (its kind and node, Transcription.row_kinds and row_nodes), the index of
    the row of the same kind `steps` nodes later (-1: none): where a horizon that starts
    `steps` nodes later finds the counterpart of each of its rows in this one."""
    rows = list(zip(np.asarray(kinds).tolist(), np.asarray(nodes).tolist(), strict=True))
    index = {row: i for i, row in enumerate(rows)}
    return np.array([index.get((kind, node + steps), -1) for kind, node in rows], int)


class _Rows:
    """Constraint rows and their bounds, added block by block (the motor torque limits
    marked: the rows that bind while the motors accelerate at their limits), each row with
    the node it holds at and its kind (row_shift)."""

    def __init__(self):
        self.g, self.lo, self.hi, self.torque = [], [], [], []
        self.nodes, self.kinds = [], []

    def add(self, expr, lo, hi, *, torque: bool = False, nodes=None, points=None) -> None:
        """expr's columns hold at `nodes` (default 0, 1, ...), at `points` in their interval
        (default all 0)."""
        rows, cols = expr.shape
        nodes = np.arange(cols) if nodes is None else np.asarray(nodes, int)
        points = np.zeros(cols) if points is None else np.asarray(points, float)
        _, point_id = np.unique(points, return_inverse=True)
        if rows >= 64 or (point_id.size and point_id.max() >= 64):  # the kinds' encoding
            raise ValueError("a block of limits has fewer than 64 rows and points in an interval")
        block = len(self.g)
        self.nodes.append(np.repeat(nodes, rows))  # vec: column by column
        kind = 4096 * block + 64 * np.tile(np.arange(rows), cols)  # block, row in it, point
        self.kinds.append(kind + np.repeat(point_id, rows))
        expr = ca.vec(expr)
        self.g.append(expr)
        self.lo.append(np.full(expr.shape[0], lo))
        self.hi.append(np.full(expr.shape[0], hi))
        self.torque.append(np.full(expr.shape[0], torque))


def _limit_rows(rows: _Rows, limit_set: LimitSet, tau, state, pk, pth) -> None:
    """Every limit: torques at the check points, speeds, envelope at the intervals' ends, the
    singularity margin and serial measure, reach, tilt cone (node 0 is the given start)."""
    node_of = np.where(pth == 0, pk, pk + 1)  # the node whose speed goes with a torque
    nodes = np.arange(1, state["w10"].shape[1])  # the limits held at nodes 1..n
    ends = np.flatnonzero((pth == 0) | (pth == 1))
    for i, motor in enumerate(limit_set.motors):
        if motor.torque is not None:
            rows.add(motor.torque.scaled(tau[i, :]), -1, 1, torque=True, nodes=pk, points=pth)
        if motor.speed is not None:  # node 0 is the given start state
            rows.add(motor.speed.scaled(state["w10"][i, 1:]), -1, 1, nodes=nodes)
        if motor.envelope is not None:
            w_at = state["w10"][i, list(node_of[ends])]
            for expr in motor.envelope.scaled(tau[i, list(ends)], w_at):
                rows.add(expr, -np.inf, 1, torque=True, nodes=pk[ends], points=pth[ends])
    if limit_set.margin is not None:
        rows.add(state["margin"][:, 1:] - limit_set.margin.bound, 0, np.inf, nodes=nodes)
        rows.add(state["serial"][:, 1:] - limit_set.margin.bound, 0, np.inf, nodes=nodes)
    if limit_set.margin is None:  # else implied: a leg stretched flat breaks the serial bound
        rows.add(state["reach"][:, 1:], 0, np.inf, nodes=nodes)
    if limit_set.tilt is not None:
        rows.add(
            ca.mtimes(ca.DM(limit_set.tilt.axis).T, state["camera"][:, 1:])
            - math.cos(limit_set.tilt.half_angle),
            0,
            np.inf,
            nodes=nodes,
        )


def _residuals(point, mid, tau, targets, t_mid, task, limits, h: float) -> list:
    """The objective's weighted residuals: pointing (and roll) by Simpson's rule on every
    interval, nodes and midpoints, so that the motion between nodes is held to the target
    too (node weights h/6 at the ends, 2 h/6 inside, 4 h/6 at every midpoint); torques
    trapezoidal on the interval ends; all divided by w_torque T. `point` and `mid`: the
    pointing Function's outputs at the n + 1 nodes and the n midpoints."""
    n = targets.shape[1] - 1
    weights = task.weights
    ref = limits.torque if limits.torque is not None else np.ones(3)
    scale = weights.torque * n * h if weights.torque > 0 else weights.pointing * n * h
    node_w = np.r_[1.0, 2.0 * np.ones(n - 1), 1.0] * h / 6
    mid_w = 4.0 * h / 6 * np.ones(n)

    def weighted(columns, weights_per_column, weight):
        root = ca.DM(np.sqrt(weight * weights_per_column / scale)).T
        return ca.vec(columns * ca.repmat(root, columns.shape[0], 1))

    residuals = [
        weighted(point["camera"] - targets, node_w, weights.pointing),
        weighted(mid["camera"] - t_mid, mid_w, weights.pointing),
        weighted(tau[:, : 2 * n] / ca.DM(ref), np.full(2 * n, h / 2), weights.torque),
    ]
    if task.roll is RollMode.MIN_RATE:

        def roll(p):
            return ca.sum1(p["omega"] * p["camera"])

        residuals += [
            weighted(roll(point), node_w, weights.roll_rate),
            weighted(roll(mid), mid_w, weights.roll_rate),
        ]
    return residuals


def transcribe(
    node_fun, point_fun, task, limits, n: int, h: float, extra=None, *, lift: bool = False
) -> Transcription:
    """The tracking transcription over n intervals of h (see the module docstring); with
    `lift`, the node Function's outputs as symbols (LiftedNodes)."""
    acc = ca.MX.sym("acc", 3, n)
    x0 = ca.MX.sym("x0", 6)
    targets = ca.MX.sym("targets", 3, n + 1)
    u = U_SCALE * acc
    rows = _Rows()
    alpha = ca.MX.sym("alpha", 3, n + 1)
    vel = ca.MX.sym("vel", 3, n + 1)
    v = V_SCALE * vel
    rows.add(alpha[:, 0] - x0[0:3], 0, 0)
    rows.add((v[:, 0] - x0[3:6]) / V_SCALE, 0, 0)
    rows.add(alpha[:, 1:] - alpha[:, :-1] - v[:, :-1] * h - 0.5 * u * h**2, 0, 0)
    rows.add((v[:, 1:] - v[:, :-1] - u * h) / V_SCALE, 0, 0)
    n_dynamics = 6 * (n + 1)  # the rows above: x0 and the exact integration
    w = ca.vertcat(ca.vec(alpha), ca.vec(vel), ca.vec(acc))

    pk, pth = check_points(n, extra)
    tau_h = ca.repmat(ca.DM(pth).T * h, 3, 1)
    lifted = None
    if lift:
        (s_alpha, s_vel), at_state, _ = check_states(alpha, v, u, tau_h, pk, pth)
        m = s_alpha.shape[1]
        outputs = tuple(
            ca.MX.sym(name, node_fun.size1_out(i), m) for i, name in enumerate(node_fun.name_out())
        )
        lifted = LiftedNodes(node_fun, ca.vertcat(s_alpha, s_vel), outputs)
        model_out = dict(zip(node_fun.name_out(), outputs, strict=True))
        tau = torques_at(model_out, u, pk, at_state)
    else:
        tau, model_out, _, _ = model_at_check_points(node_fun, alpha, v, u, tau_h, pk, pth)
    node_keys = ("w10", "margin", "serial", "reach", "camera")  # limits held at the nodes
    state = {key: model_out[key][:, : n + 1] for key in node_keys}
    point = point_fun.map(n + 1).call({"alpha": alpha, "dalpha": v})
    _limit_rows(rows, LimitSet.from_config(limits, task), tau, state, pk, pth)

    a_mid = alpha[:, :-1] + v[:, :-1] * (h / 2) + u * (h**2 / 8)
    v_mid = v[:, :-1] + u * (h / 2)
    mid = point_fun.map(n).call({"alpha": a_mid, "dalpha": v_mid})
    t_mid = ca.MX.sym("targets_mid", 3, n)
    residuals = _residuals(point, mid, tau, targets, t_mid, task, limits, h)
    return Transcription(
        w=w,
        p=ca.vertcat(x0, ca.vec(targets), ca.vec(t_mid)),
        residual=ca.vertcat(*residuals),
        constraints=ca.vertcat(*rows.g),
        lbg=np.concatenate(rows.lo),
        ubg=np.concatenate(rows.hi),
        n_dynamics=n_dynamics,
        torque_rows=np.concatenate(rows.torque),
        lifted=lifted,
        row_nodes=np.concatenate(rows.nodes),
        row_kinds=np.concatenate(rows.kinds),
    )


def pointing_guess(path: TargetPath, camera_axis, start_alpha, t) -> np.ndarray:
    """Euler angles that point the camera along the target at times t, each roll the shortest
    turn from the orientation before (the first from the start pose)."""
    from ..model import euler_to_matrix

    previous = euler_to_matrix(start_alpha)
    out = []
    for d in path.at(t):
        a = pointing_matrix(camera_axis, d, 0.0, reference=previous.T)
        out.append(euler_from_matrix(a))
        previous = a
    return np.unwrap(np.array(out), axis=0)


def tracking_metrics(t, error, tolerance, usage=None, bound=None) -> dict:
    """Acquisition (from then on the error stays below `tolerance`), max and RMS error after
    it (over the whole motion where it never comes), the limits binding while the error
    exceeds the tolerance, and whether `bound` is exceeded after acquisition."""
    t, error = np.asarray(t, float), np.asarray(error, float)
    above = np.flatnonzero(error >= tolerance)
    if above.size == 0:
        k = 0
    elif above[-1] == t.size - 1:
        k = None
    else:
        k = int(above[-1]) + 1
    after = slice(k if k is not None else 0, None)
    tail_t, tail_e = t[after], error[after]
    if tail_t.size > 1 and tail_t[-1] > tail_t[0]:
        rms = float(np.sqrt(np.trapezoid(tail_e**2, tail_t) / (tail_t[-1] - tail_t[0])))
    else:
        rms = float(np.sqrt(np.mean(tail_e**2)))
    binding = []
    if usage is not None and above.size:
        off = error >= tolerance
        for series in usage:
            if np.any(series.usage[off] >= 0.99):
                binding.append(series.label)
    max_after = float(np.degrees(tail_e.max()))
    out = {
        "acquired": k is not None,
        "acquisition_time_s": None if k is None else float(t[k]),
        "max_pointing_error_deg": max_after,
        "rms_pointing_error_deg": float(np.degrees(rms)),
        "tolerance_deg": float(np.degrees(tolerance)),
        "binding_limits": binding,
    }
    if bound is not None:
        out["max_pointing_error_bound_deg"] = float(np.degrees(bound))
        out["exceeded"] = bool(k is None or max_after > np.degrees(bound))
    return out
