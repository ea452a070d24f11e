"""The tracker's re-plan as one CasADi graph: up to `limit` Gauss-Newton real-time
iterations on the condensed horizon problem, each one dense convex QP and a backtracking line
search, with no Python between the measurement and the plan. The same graph runs on the CasADi
virtual machine or as C (the tracker's default, and what `agile-wrist codegen --tracker`
writes), so the Python tracker and a controller's C code compute the same plan.

At the iterate u (scaled accelerations; the states are w = S u + B x0, exact for the double
integrator) with residuals r(w), constraint values c(w) and their Jacobians J, G (times S):

    min_d  1/2 d' (2 J'J + mu I) d + (2 J'r)' d   s.t.   lbq - c <= G d <= ubq - c

(mu = 1e-10 of the mean diagonal of 2 J'J, at least 1e-10). Its unconstrained minimiser (a
Cholesky solve) is its solution where it keeps every linearised limit, as in most re-plans
once the target is acquired; else DAQP on the motor torque rows alone (the rows that bind
while the motors accelerate at their limits), whose solution is the QP's where it keeps the
other rows; else DAQP on every row. Each is exact: a minimiser over a larger set that lies in
the smaller one is the minimiser over the smaller. In C, DAQP starts from the working set of
the QP before (the iteration before, or the torque rows' QP; for a re-plan's first QP, the
multipliers it is given, lam0: the re-plan before's, moved on by the tracker).

Compiled (`kernels`), the condensing and the unconstrained step are C loops on the double
integrator's structure (optimal.condensing), and DAQP is given the QP in z = U' d (H + mu I =
U U'): H = I, so it neither factors H nor forms its own H^-1/2 G' on each call. There the QP
is first tried on the rows that can bind alone (those the unconstrained step breaks and those
the working set starts with, at most SELECTED_ROWS), only their rows of G U^-T formed, and
kept where its step keeps every other row; else on every row as above. On CasADi's virtual
machine, CasADi's sparse products and LDL', and DAQP on H. The two give the same
linearisation to round-off.

then u += t d, t = 1 where the full step stays feasible (l1 violation at most max(1e-6, the
current one)) and does not raise the objective, else the first of 1/2, 1/4, ... that lowers
the l1 merit f + rho |violation| by the Armijo rule (rho = 1.1 max |multiplier|, never
lowered: Han-Powell), t = 2^-10 at the least. Converged when max |t d| < STEP_TOL. A QP whose
step is not finite or breaks its own constraints by more than 1e-6 ends the iterations as a
failure, with the iterate before it.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ..model import (
    C_FLAGS,
    CompilerUnavailable,
    build,
    generate_c,
    kernel_sources,
    native_flags,
)
from .condensing import (
    BackKernel,
    ChainKernel,
    CondensingKernel,
    DoubleIntegrator,
    FormKernel,
    SelectKernel,
    SpreadKernel,
    StepKernel,
    TimesKernel,
)

STEP_TOL = 1e-6  # converged below this step (scaled accelerations)
QP_TOL = 1e-6  # a QP step breaking its own linear constraints by more than this failed
SHORTEST = 2.0**-10  # the line search's last step length
# slots of the QP on the rows that can bind (SelectKernel): on the bench's re-plans the rows
# the unconstrained step breaks and the warm start's were at most 31 of 260, and that QP's
# solution kept the other rows in 37 of 38 QPs
SELECTED_ROWS = 48

# status codes of the outputs
RUNNING, CONVERGED, FAILED = 0.0, 1.0, 2.0
RTI_STATUS = {0: "iteration limit", 1: "converged", 2: "QP failed"}


def _violation(c, lo, hi):
    """l1 distance of c from [lo, hi] (lo, hi numpy; infinite bounds never count)."""
    lo_f, hi_f = np.isfinite(lo), np.isfinite(hi)
    out = 0
    if lo_f.any():
        idx = list(np.flatnonzero(lo_f))
        out += ca.sum1(ca.fmax(ca.DM(lo[lo_f]) - c[idx], 0))
    if hi_f.any():
        idx = list(np.flatnonzero(hi_f))
        out += ca.sum1(ca.fmax(c[idx] - ca.DM(hi[hi_f]), 0))
    return out


@dataclass(frozen=True)
class CondensedProblem:
    """A horizon problem posed in the scaled accelerations u: the residuals and the limits
    as expressions in the full vector w and the parameters p, w = S u + B x0 exactly (x0 the
    first six entries of p), the limits' bounds."""

    residual: ca.MX
    constraints: ca.MX
    w: ca.MX
    p: ca.MX
    s_matrix: np.ndarray
    b_matrix: np.ndarray
    lbq: np.ndarray
    ubq: np.ndarray
    first_rows: np.ndarray | None = None  # (rows,) bool: the limits the QP tries alone first
    lifted: object | None = None  # tracking.LiftedNodes: residual, constraints in its symbols
    layout: DoubleIntegrator | None = None  # S's structure, for the condensing kernel

    @property
    def nu(self) -> int:
        return self.s_matrix.shape[1]


def _reindexed(x: ca.MX, linear) -> ca.MX:
    """linear(x) for a linear map that only moves and scales x's nonzeros (here: selections
    and permutations by constant 0/1 matrices), as an indexing of them: the map is applied
    once at build to numbers, to find where each nonzero lands and with what factor, where
    CasADi's generated code would multiply sparse matrices on every call (0.15 million
    instructions an iteration on the bench's problem). Checked exact at build."""
    sp = x.sparsity()
    probe = ca.MX.sym("probe", sp)
    f = ca.Function("reindex_probe", [probe], [linear(probe)])
    ones = f(ca.DM(sp, 1.0))
    scale = np.asarray(ones.nonzeros(), float)
    labels = np.asarray(f(ca.DM(sp, np.arange(1.0, sp.nnz() + 1))).nonzeros(), float) / scale
    source = np.rint(labels).astype(int) - 1
    if not np.array_equal(labels, source + 1.0) or np.unique(source).size != source.size:
        raise ValueError("the map does not move each nonzero to one place")
    rng = np.random.default_rng(0)
    test = ca.DM(sp, rng.normal(size=sp.nnz()))
    moved = np.asarray(test.nonzeros())[source] * scale
    if not np.array_equal(moved, np.asarray(f(test).nonzeros(), float)):
        raise ValueError("the map is not a reindexing of the nonzeros")
    return ca.sparsity_cast(x.nz[list(source)] * ca.DM(scale), ones.sparsity())


def _jacobians(pr: CondensedProblem, kernels: bool = False):
    """(residual, constraints) for the values, then (residual, constraints, d residual / dw,
    d constraints / dw) for the linearisation, expressions in (w, p). Where the problem lifts
    the node outputs (pr.lifted), the model's Jacobian is chained in from the node Function's
    own SX Jacobian, node by node: the same numbers (to 1e-19 on the bench's problem) in 254
    us against 294 us a linearisation; the linearisation takes the node values from the same
    call (the Jacobian's forward sweep computes them: 181 more instructions a node, against
    1828 for a call of the node Function); with `kernels`, the chain rule's sparse product
    and sum in C (ChainKernel)."""
    lifted = pr.lifted
    if lifted is None:
        jacobians = ca.jacobian(pr.residual, pr.w), ca.jacobian(pr.constraints, pr.w)
        return (pr.residual, pr.constraints), (pr.residual, pr.constraints, *jacobians)
    f = lifted.function
    a, v = ca.SX.sym("alpha", 3), ca.SX.sym("dalpha", 3)
    out = f(a, v)
    stacked = ca.vertcat(*[ca.vec(o) for o in out])
    node_jac = ca.Function(
        "tracking_node_jacobian",
        [a, v],
        [stacked, ca.jacobian(stacked, ca.vertcat(a, v))],
        {"cse": True},
    )
    states = lifted.states
    m, rows = states.shape[1], stacked.shape[0]
    dx_dw = ca.jacobian(ca.vec(states), pr.w)
    if ca.depends_on(dx_dw, pr.w) or ca.depends_on(dx_dw, pr.p):
        raise ValueError("the lifted node states must be affine in w")
    # rows x m: node k's outputs in column k; rows x 6 m: node k's Jacobian at 6 k
    node_values, blocks = node_jac.map(m)(states[:3, :], states[3:, :])
    # dn/dw = P (diag of the nodes' blocks) dx/dw, with P from node-major rows to the symbols'
    # (output by output, vec of each): by_node's rows run node by node
    sizes = [f.size1_out(i) for i in range(f.n_out())]
    starts = m * np.concatenate([[0], np.cumsum(sizes)[:-1]])
    order = [  # the output-major index of each node-major row
        int(starts[i] + size * k + j)
        for k in range(m)
        for i, size in enumerate(sizes)
        for j in range(size)
    ]
    to_outputs = ca.DM(ca.Sparsity.triplet(rows * m, rows * m, order, list(range(rows * m))), 1.0)
    dx = ca.DM(ca.evalf(dx_dw))

    def chain(b):
        by_node = ca.diagcat(*[b[:, 6 * k : 6 * k + 6] for k in range(m)])
        return ca.mtimes(to_outputs, ca.mtimes(by_node, dx))

    dn_dw = _reindexed(blocks, chain)
    symbols = lifted.symbols
    # the symbols' values from the Jacobian's call (output by output: the node-major rows
    # of node_values moved to `order`), for the linearisation alone: the values (and the
    # line search) call the node Function, which costs a sixth of its Jacobian
    from_jacobian = ca.vec(node_values)[list(np.argsort(order))]

    def chained(expr):
        direct, partial = ca.jacobian(expr, pr.w), ca.jacobian(expr, symbols)
        if kernels:
            kernel = ChainKernel(direct.sparsity(), partial.sparsity(), dn_dw.sparsity())
            total = kernel.function(direct, partial, dn_dw)
        else:
            total = direct + ca.mtimes(partial, dn_dw)
        return ca.substitute(total, symbols, from_jacobian)

    def valued(values):
        return tuple(ca.substitute(e, symbols, values) for e in (pr.residual, pr.constraints))

    linearised = (*valued(from_jacobian), chained(pr.residual), chained(pr.constraints))
    return valued(lifted.evaluated()), linearised


def _condensed_by_kernel(pr: CondensedProblem, residual, jac_w, jac_c):
    """(H, g, G) by the condensing kernel, where S is the layout's double integrator (to
    round-off: the kernel's loops are written from the formula, not from S)."""
    s_formula, s_given = pr.layout.matrix(), pr.s_matrix
    scale = max(1.0, float(np.abs(s_given).max()))
    if s_formula.shape != s_given.shape or np.abs(s_formula - s_given).max() > 1e-12 * scale:
        raise ValueError("the problem's S is not its layout's double integrator")
    kernel = CondensingKernel(pr.layout, jac_w.sparsity(), jac_c.sparsity())
    return tuple(kernel.function(jac_w, residual, jac_c)), kernel.g_extent


class _Pieces:
    """The Functions one iteration calls: the values (|r|^2, c) and the linearisation at a
    full vector, the QP, and w(u) for the current parameters. With `kernels`, the condensing
    runs in C loops on S's structure (optimal.condensing), else as CasADi's sparse products."""

    def __init__(self, problem: CondensedProblem, qpsol: str, kernels: bool = False):
        pr = problem
        # S structurally sparse: node k's states depend on the accelerations before it only
        self.s, self.b = ca.sparsify(ca.DM(pr.s_matrix)), ca.sparsify(ca.DM(pr.b_matrix))
        self.lbq, self.ubq, self.p = pr.lbq, pr.ubq, pr.p
        (residual, constraints), linearisation = _jacobians(pr, kernels)
        self.values = ca.Function(
            "tracking_values",
            [pr.w, pr.p],
            [ca.sumsqr(residual), constraints],
            {"cse": True},
        )
        residual, constraints, jac_w, jac_c = linearisation
        extent = None
        if kernels and pr.layout is not None:
            condensed, extent = _condensed_by_kernel(pr, residual, jac_w, jac_c)
        else:
            # Gauss-Newton on the full vector, then condensed: H = S' (2 Jw' Jw) S,
            # g = S' (2 Jw' r), G = Gw S, with Jw, Gw the sparse Jacobians in w (a residual or
            # a limit depends on one node's state and one interval's acceleration): measured
            # 4x cheaper than forming J = Jw S first and then J'J (60 columns at horizon 20)
            hess_w = 2 * ca.mtimes(jac_w.T, jac_w)
            condensed = (
                ca.mtimes(self.s.T, ca.mtimes(hess_w, self.s)),
                ca.mtimes(self.s.T, 2 * ca.mtimes(jac_w.T, residual)),
                ca.mtimes(jac_c, self.s),
            )
        hess, grad, gc = condensed
        self.linearised = ca.Function(
            "tracking_linearised",
            [pr.w, pr.p],
            [ca.sumsqr(residual), hess, grad, constraints, gc],
            {"cse": True},
        )
        self.qp = _dense_qp("tracking_qp", qpsol, pr.nu, pr.constraints.shape[0])
        # with kernels, the regularisation, the unconstrained step and the QP's
        # least-distance form in C (StepKernel, FormKernel), and the QP on the rows that can
        # bind first (SelectKernel: at most SELECTED_ROWS of them, where there are more rows)
        nq = pr.constraints.shape[0]
        self.step = StepKernel(pr.nu, nq, extent).function if kernels else None
        self.form = FormKernel(pr.nu, nq, extent).function if kernels else None
        self.back = BackKernel(pr.nu).function if kernels else None
        self.select = None
        if kernels and SELECTED_ROWS < nq:
            self.select = SelectKernel(pr.nu, nq, SELECTED_ROWS, extent).function
            self.spread = SpreadKernel(nq, SELECTED_ROWS).function
            self.qp_selected = _dense_qp("tracking_qp_selected", qpsol, pr.nu, SELECTED_ROWS)
        self._times: dict[tuple[int, int], ca.Function] = {}  # TimesKernel by shape
        first = pr.first_rows
        self.first = None  # the rows the reduced QP holds, where some but not all are
        if first is not None and first.any() and not first.all():
            self.first = np.flatnonzero(first)
            self.qp_first = _dense_qp("tracking_qp_first", qpsol, pr.nu, self.first.size)
            self.others = np.flatnonzero(~first)
            self.qp_others = _dense_qp("tracking_qp_others", qpsol, pr.nu, self.others.size)

    def times(self, a, x):
        """a x for a dense a: by TimesKernel with the kernels (one per shape), else CasADi's
        product."""
        if self.step is None:
            return ca.mtimes(a, x)
        if a.shape not in self._times:
            self._times[a.shape] = TimesKernel(*a.shape).function
        return self._times[a.shape](a, x)

    def w_of(self, u):
        return ca.mtimes(self.s, u) + ca.mtimes(self.b, self.p[:6])

    def violation(self, c):
        return _violation(c, self.lbq, self.ubq)

    def merit(self, u, rho):
        f_u, c_u = self.values(self.w_of(u), self.p)
        return f_u + rho * self.violation(c_u)


def _line_search(pc: _Pieces, nu: int) -> ca.Function:
    """(t, done, u, d, p, rho, merit, slope) -> t: from t (1/2), halving until the merit at
    u + t d passes the Armijo test, the halvings skipped (Switch) once one has or `done`:
    1/2 .. 2^-9 tried, 2^-10 the last."""
    t, done, rho, merit, slope = (ca.MX.sym(k) for k in ("t", "done", "rho", "m", "sl"))
    u, d = ca.MX.sym("u", nu), ca.MX.sym("d", nu)
    inputs = [t, done, u, d, pc.p, rho, merit, slope]
    noise = 1e-10 * ca.fmax(1.0, ca.fabs(merit))
    ok = pc.merit(u + t * d, rho) <= merit + 1e-4 * t * ca.fmin(slope, 0.0) + noise
    test = ca.Function("tracking_ls_test", inputs, [ca.if_else(ok, t, t / 2), ok])
    keep = ca.Function("tracking_ls_keep", inputs, [t, done])
    halving = ca.Function.if_else("tracking_ls_step", keep, test)
    t_k, done_k = t, done
    for _ in range(int(round(-np.log2(SHORTEST))) - 1):
        t_k, done_k = halving(done_k, t_k, done_k, *inputs[2:])
    return ca.Function("tracking_line_search", inputs, [t_k])


def _dense_qp(name: str, qpsol: str, nu: int, rows: int) -> ca.Function:
    return ca.conic(
        name,
        qpsol,
        {"h": ca.Sparsity.dense(nu, nu), "a": ca.Sparsity.dense(rows, nu)},
        {"error_on_fail": False},
    )


def _inside(pc: _Pieces, value, lo, hi, rows=None):
    """Whether value[rows] lies within [lo, hi][rows] where the limits' bounds are finite (a
    NaN compares false)."""
    keep = np.ones(pc.lbq.size, bool) if rows is None else np.isin(np.arange(pc.lbq.size), rows)
    checks = [ca.DM(1.0)]
    for bound, finite, sign in ((lo, np.isfinite(pc.lbq), 1.0), (hi, np.isfinite(pc.ubq), -1.0)):
        idx = list(np.flatnonzero(keep & finite))
        if idx:
            checks.append(ca.mmin(sign * (value[idx] - bound[idx])) >= 0)
    out = checks[0]
    for check in checks[1:]:
        out = ca.logic_and(out, check)
    return out


def _qp_inputs(nu: int, nq: int) -> list:
    """The symbols (h, g, a, lba, uba, free, lam0) of the QP step's branches: lam0 the
    multipliers of the QP before, whose nonzeros DAQP starts from as its working set."""
    return [
        ca.MX.sym("h", nu, nu),
        ca.MX.sym("g", nu),
        ca.MX.sym("a", nq, nu),
        ca.MX.sym("lba", nq),
        ca.MX.sym("uba", nq),
        ca.MX.sym("free", nu),
        ca.MX.sym("lam0", nq),
    ]


def _warm_or_cold(qp: ca.Function, nu: int, nq: int) -> ca.Function:
    """(h, g, a, lba, uba, lam0) -> (x, lam_a) of `qp`, warm started from lam0 (in C); where
    that fails (a working set DAQP cannot start from, say more rows than variables) the same
    QP cold, skipped (Switch) otherwise."""
    h, g, a = ca.MX.sym("h", nu, nu), ca.MX.sym("g", nu), ca.MX.sym("a", nq, nu)
    lo, hi, lam0 = ca.MX.sym("lba", nq), ca.MX.sym("uba", nq), ca.MX.sym("lam0", nq)
    args = [h, g, a, lo, hi]
    warm = qp(h=h, g=g, a=a, lba=lo, uba=hi, lam_a0=lam0)
    cold = qp(h=h, g=g, a=a, lba=lo, uba=hi)
    x, lam = ca.MX.sym("x", nu), ca.MX.sym("lam", nq)
    keep = ca.Function("keep", [*args, x, lam], [x, lam])
    again = ca.Function("cold", [*args, x, lam], [cold["x"], cold["lam_a"]])
    pick = ca.Function.if_else(qp.name() + "_or_cold", keep, again)
    ok = ca.sum1(ca.fabs(warm["x"])) < np.inf  # NaN compares false
    return ca.Function(
        qp.name() + "_warm", [*args, lam0], pick(ok, *args, warm["x"], warm["lam_a"])
    )


def _rows_then_all(pc: _Pieces, nu: int, nq: int, rows, qp_rows, full, name: str):
    """(h, g, a, lba, uba, free, lam0) -> (x, lam_a): DAQP on `rows` alone (`qp_rows`), kept
    where its solution keeps the other rows too (the QP on fewer rows has a larger feasible
    set: a minimiser of it that is feasible for all is the minimiser of all), else `full` on
    every row, warm started from the first one's working set."""
    inputs = _qp_inputs(nu, nq)
    h_, g_, a_, lo_, hi_, _, lam0 = inputs
    rows = list(rows)
    part = _warm_or_cold(qp_rows, nu, len(rows))(
        h_, g_, a_[rows, :], lo_[rows], hi_[rows], lam0[rows]
    )
    x_r = part[0]
    lam_r = ca.MX.zeros(nq)
    lam_r[rows] = part[1]
    others = np.setdiff1d(np.arange(nq), rows)
    keeps = ca.logic_and(
        _inside(pc, pc.times(a_, x_r), lo_, hi_, others), ca.sum1(ca.fabs(x_r)) < np.inf
    )
    extra = [ca.MX.sym("x_r", nu), ca.MX.sym("lam_r", nq)]
    reduced = ca.Function(f"tracking_qp_{name}_kept", inputs + extra, extra)
    warm_full = full.call([*inputs[:6], extra[1]])
    every = ca.Function(f"tracking_qp_{name}_all", inputs + extra, warm_full)
    pick = ca.Function.if_else(f"tracking_qp_{name}_which", reduced, every)
    return ca.Function(f"tracking_qp_{name}", inputs, pick(keeps, *inputs, x_r, lam_r))


def _qp_routes(pc: _Pieces, nu: int, nq: int) -> list[ca.Function]:
    """The QP's DAQP routes, each (h, g, a, lba, uba, free, lam0) -> (x, lam_a): DAQP on
    every row; where the problem marks its likely rows (first_rows), [on the other rows
    first, on the marked rows first] (_rows_then_all), _qp_step choosing by which rows the
    unconstrained step keeps (measured on the bench: 6 of its 12 re-plans that bind a limit
    bind a speed or conditioning row, where the torque rows' QP answered nothing and DAQP ran
    twice). In C, each DAQP call starts from the working set of lam0 (_QP_PATCHES; CasADi's
    own DAQP interface ignores it, and the QP's solution is the same: it is strictly
    convex)."""
    inputs = _qp_inputs(nu, nq)
    h_, g_, a_, lo_, hi_, _, lam0 = inputs
    sol = _warm_or_cold(pc.qp, nu, nq)(h_, g_, a_, lo_, hi_, lam0)
    full = ca.Function("tracking_qp_all", inputs, list(sol))
    if pc.first is None:
        return [full]
    return [
        _rows_then_all(pc, nu, nq, pc.others, pc.qp_others, full, "others"),
        _rows_then_all(pc, nu, nq, pc.first, pc.qp_first, full, "first"),
    ]


def _in_d(pc: _Pieces, route: ca.Function, nu: int, nq: int) -> ca.Function:
    """route(h, g, a, lba, uba, free, lam0) -> (z, lam) of the QP in z = U' d (StepKernel) as
    (h, g, G, ..., U') -> (U^-T z, lam), with a = M = G U^-T formed (FormKernel) and U^-T z
    solved (BackKernel): the step and its multipliers, the same for both forms."""
    inputs, back = _qp_inputs(nu, nq), ca.MX.sym("back", nu, nu)
    h, g, a, *rest = inputs
    z, lam = route(h, g, pc.form(a, back), *rest)
    return ca.Function(route.name() + "_in_d", [*inputs, back], [pc.back(back, z), lam])


def _formed(pc: _Pieces, nu: int, nq: int) -> ca.Function:
    """(h, g, G, lba, uba, free, lam0, U', G free) -> (d, lam, G d): the QP on every row in z
    (_qp_routes; with marked rows, on the other rows first where the unconstrained step keeps
    the marked ones, else on the marked rows first)."""
    inputs = [*_qp_inputs(nu, nq), ca.MX.sym("back", nu, nu), ca.MX.sym("g_free", nq)]
    *routes, last = (_in_d(pc, r, nu, nq) for r in _qp_routes(pc, nu, nq))
    if routes:
        lo, hi, g_free = inputs[3], inputs[4], inputs[8]
        index = ca.if_else(_inside(pc, g_free, lo, hi, pc.first), 0, 1)
        out = ca.Function.conditional("tracking_qp_formed_which", routes, last)(index, *inputs[:8])
    else:
        out = last(*inputs[:8])
    return ca.Function("tracking_qp_formed", inputs, [*out, pc.times(inputs[2], out[0])])


def _selected(pc: _Pieces, nu: int, nq: int, formed: ca.Function) -> ca.Function:
    """(h, g, G, lba, uba, free, lam0, U', G free) -> (d, lam, G d): DAQP on the rows that can bind
    (SelectKernel: those the unconstrained step breaks and those lam0 starts active, in
    SELECTED_ROWS slots), kept where its step keeps every other row (a QP on fewer rows has
    the larger feasible set: its minimiser that is feasible for all is the minimiser of all),
    else `formed` on every row, warm started from its working set. Measured on the bench: 37
    of its 38 QPs were answered on at most 31 rows, where every row's M took a quarter of a
    re-plan that binds a limit."""
    inputs = [*_qp_inputs(nu, nq), ca.MX.sym("back", nu, nu), ca.MX.sym("g_free", nq)]
    h, g, a, lo, hi, _, lam0, back, g_free = inputs
    slots = SELECTED_ROWS
    m_s, lo_s, hi_s, lam0_s, rows, fits = pc.select(a, back, g_free, lo, hi, lam0)
    z, lam_s = _warm_or_cold(pc.qp_selected, nu, slots)(h, g, m_s, lo_s, hi_s, lam0_s)
    d, lam = pc.back(back, z), pc.spread(rows, lam_s)
    chosen = pc.spread(rows, ca.DM.ones(slots))
    g_d = pc.times(a, d)
    outside = ca.fmax(lo - g_d, 0) + ca.fmax(g_d - hi, 0)  # 0 at an infinite bound
    kept = ca.logic_and(
        ca.logic_and(fits, ca.sum1(ca.fabs(d)) + ca.sum1(ca.fabs(lam)) < np.inf),
        ca.dot(outside, 1 - chosen) <= 0,  # the other rows: within their bounds
    )
    extra = [ca.MX.sym("d", nu), ca.MX.sym("lam", nq), ca.MX.sym("g_d", nq)]
    keep = ca.Function("tracking_qp_selected_kept", inputs + extra, extra)
    every = ca.Function(
        "tracking_qp_selected_all", inputs + extra, formed(*inputs[:6], extra[1], back, g_free)
    )
    pick = ca.Function.if_else("tracking_qp_selected_which", keep, every)
    return ca.Function("tracking_qp_selected_route", inputs, pick(kept, *inputs, d, lam, g_d))


def _qp_step(pc: _Pieces, hess, grad, lba, uba, gc, lam0=None, free_step=None):
    """(step d, multipliers, gc d) of the QP min 1/2 d' hess d + grad' d s.t. lba <= gc d <=
    uba.
    Its unconstrained minimiser `free` where that keeps every linearised limit, as it does in
    most re-plans once the target is acquired: then it is the QP's solution, exactly, with
    zero multipliers. Else a DAQP route, one Switch choosing, the others skipped. lam0: the
    multipliers DAQP starts from. gc d is the one each branch has (g_free for the
    unconstrained step: gc times a dense vector in CasADi's code was 8 % of a re-plan that
    binds no limit).

    free_step: (free, g_free = G free, needs_qp, U') from StepKernel, where (hess, grad) are
    the QP's least-distance form in z (I, U^-1 g) and d = U^-T z: then DAQP on the rows that
    can bind first (_selected), else on every row (_formed). Without it, an LDL' solve of
    hess, then DAQP on H (_qp_routes: with marked rows, on the other rows first where the
    unconstrained step keeps the marked ones), which forms hess^-1/2 G' on every call (0.59
    ms of a 1.0 ms iteration on the bench's problem, before the kernels)."""
    nu, nq = gc.shape[1], gc.shape[0]
    inputs = _qp_inputs(nu, nq)
    lam0 = ca.DM.zeros(nq) if lam0 is None else lam0
    if free_step is not None:
        free, g_free, needs_qp, back = free_step
        formed = _formed(pc, nu, nq)
        route = formed if pc.select is None else _selected(pc, nu, nq, formed)
        extra = [ca.MX.sym("back", nu, nu), ca.MX.sym("g_free", nq)]
        unconstrained = ca.Function(
            "tracking_qp_free", [*inputs, *extra], [inputs[5], ca.DM.zeros(nq), extra[1]]
        )
        pick = ca.Function.if_else("tracking_qp_step", route, unconstrained)
        return pick(needs_qp, hess, grad, ca.densify(gc), lba, uba, free, lam0, back, g_free)
    free = ca.solve(hess, -grad, "ldl")
    g_free = ca.mtimes(gc, free)
    needs_qp = ca.logic_not(_inside(pc, g_free, lba, uba))  # a NaN step goes to the QP
    *routes, last = _qp_routes(pc, nu, nq)
    unconstrained = ca.Function("tracking_qp_free", inputs, [inputs[5], ca.DM.zeros(nq)])
    # 0: the unconstrained step; with marked rows, 1: the other rows first, where the step
    # keeps the marked ones; else the last route
    index = ca.if_else(needs_qp, 1, 0)
    if routes:
        first_kept = _inside(pc, g_free, lba, uba, pc.first)
        index = ca.if_else(needs_qp, ca.if_else(first_kept, 1, 2), 0)
    pick = ca.Function.conditional("tracking_qp_step", [unconstrained, *routes], last)
    d, lam = pick(index, ca.densify(hess), grad, ca.densify(gc), lba, uba, free, lam0)
    return d, lam, ca.mtimes(gc, d)


def _iteration(pc: _Pieces, nu: int, regularisation: float) -> ca.Function:
    """One real-time iteration, skipped (Switch) unless `running`: (running, u, rho, status,
    count, f, lam, p, limit) -> (u, rho, status, count, f, lam), lam the QP's multipliers
    (DAQP's next working set starts from their nonzeros)."""
    u = ca.MX.sym("u", nu)
    rho, status, count, f_in, limit = (
        ca.MX.sym(k) for k in ("rho", "status", "count", "f", "limit")
    )
    lam_in = ca.MX.sym("lam", pc.lbq.size)
    p = pc.p
    f, hess, grad, c, gc = pc.linearised(pc.w_of(u), p)
    lba, uba = ca.DM(pc.lbq) - c, ca.DM(pc.ubq) - c
    if pc.step is not None:  # the same in C, the QP in its least-distance form
        free, g_free, needs_qp, back, grad_z = pc.step(hess, grad, gc, regularisation, lba, uba)
        free_step = (free, g_free, needs_qp, back)
        d, lam, g_d = _qp_step(pc, ca.DM.eye(nu), grad_z, lba, uba, gc, lam_in, free_step)
    else:  # relative to the mean curvature, so that DAQP's Cholesky factor exists at any scale
        hess = hess + regularisation * ca.fmax(1.0, ca.trace(hess) / nu) * ca.DM.eye(nu)
        d, lam, g_d = _qp_step(pc, hess, grad, lba, uba, gc, lam_in)
    viol = pc.violation(c)
    lin_viol = pc.violation(g_d + c)  # of the linearised constraints
    step_ok = ca.logic_and(
        ca.sum1(ca.fabs(d)) + ca.sum1(ca.fabs(lam)) < np.inf,  # finite (NaN compares false)
        lin_viol <= QP_TOL,
    )
    rho_new = ca.fmax(rho, 1.1 * ca.mmax(ca.fabs(lam)))
    merit = f + rho_new * viol
    slope = ca.dot(grad, d) + rho_new * (lin_viol - viol)  # of the merit along d
    f_full, c_full = pc.values(pc.w_of(u + d), p)
    viol_full = pc.violation(c_full)
    full_ok = ca.logic_and(
        viol_full <= ca.fmax(1e-6, viol), f_full <= f + 1e-10 * ca.fmax(1.0, ca.fabs(f))
    )
    # the full step's merit is known: the line search starts at 1/2 where both tests fail,
    # and is skipped (every halving kept) where one passes
    m_full_ok = f_full + rho_new * viol_full <= merit + 1e-4 * ca.fmin(
        slope, 0.0
    ) + 1e-10 * ca.fmax(1.0, ca.fabs(merit))
    accepted = ca.logic_or(full_ok, m_full_ok)
    t_search = _line_search(pc, nu)(0.5, accepted, u, d, p, rho_new, merit, slope)
    t = ca.if_else(accepted, 1.0, t_search)
    converged = ca.mmax(ca.fabs(t * d)) < STEP_TOL
    inputs = [u, rho, status, count, f_in, lam_in, p, limit]
    iterate = ca.Function(
        "tracking_iteration",
        inputs,
        [
            ca.if_else(step_ok, u + t * d, u),
            rho_new,
            ca.if_else(step_ok, ca.if_else(converged, CONVERGED, RUNNING), FAILED),
            count + 1,
            ca.if_else(step_ok, f, f_in),
            ca.if_else(step_ok, lam, lam_in),
        ],
    )
    hold = ca.Function("tracking_hold", inputs, [u, rho, status, count, f_in, lam_in])
    return ca.Function.if_else("tracking_step", iterate, hold)


def replan_function(
    problem: CondensedProblem,
    *,
    iterations: int,
    qpsol: str = "daqp",
    regularisation: float = 1e-10,
    name: str = "tracking_replan",
    kernels: bool = False,
) -> ca.Function:
    """`name`(guess, p, limit, lam0) -> (u, status, iterations, f, violation, lam): at most
    min(limit, `iterations`) real-time iterations from the guess (see the module docstring),
    unrolled, each skipped once the iterations have ended. status: 1 converged, 2 a QP failed,
    0 the iteration limit reached; f = |r|^2 and the l1 violation of the limits at the
    returned iterate. lam0: multipliers of the limits whose nonzeros the first QP's DAQP
    starts from as its working set (zeros: a cold start), say those of the re-plan before,
    shifted to this horizon; lam: those of the last QP. In C they change where DAQP starts,
    not the plan (each QP is strictly convex: one solution); on CasADi's virtual machine
    they are ignored."""
    nu = problem.nu
    pc = _Pieces(problem, qpsol, kernels)
    step = _iteration(pc, nu, regularisation)
    guess, limit = ca.MX.sym("guess", nu), ca.MX.sym("limit")
    lam0 = ca.MX.sym("lam0", pc.lbq.size)
    state = [guess, ca.MX(0.0), ca.MX(RUNNING), ca.MX(0.0), ca.MX(np.nan), lam0]
    for _ in range(iterations):
        running = ca.logic_and(state[2] == RUNNING, state[3] < limit)
        state = list(step(running, *state, pc.p, limit))
    u_out, _, status_out, count_out, _, lam_out = state
    f_out, c_out = pc.values(pc.w_of(u_out), pc.p)
    return ca.Function(
        name,
        [guess, pc.p, limit, lam0],
        [u_out, status_out, count_out, f_out, pc.violation(c_out), lam_out],
        ["guess", "p", "limit", "lam0"],
        ["u", "status", "iterations", "f", "violation", "lam"],
    )


# DAQP's setup allocates its workspace in every QP and frees it after (its api.c calls malloc
# and free, the only allocations in a re-plan). Linked with GNU ld's --wrap, those calls are
# served from one arena per thread, opened before DAQP's setup and closed after its frees: the
# arena grows (from the system allocator) only after a QP that needed more than any before, so
# once each QP of a horizon has run, a re-plan allocates nothing. agile_wrist_system_allocations()
# counts the system allocations made for QPs (-1: built without the arena). It relies on DAQP
# freeing, within the QP, all it allocated there: true of these QPs, which have no binary
# variables (DAQP's branch and bound keeps its tree between calls).
ARENA_FLAGS = ("-DAGILE_WRIST_DAQP_ARENA",)
ARENA_LINK = ("-Wl,--wrap=malloc", "-Wl,--wrap=free")
DAQP_ARENA_C = r"""
/* agile-wrist: DAQP's workspace from an arena (optimal/realtime.py, ARENA_FLAGS) */
#include <stddef.h>
#ifdef AGILE_WRIST_DAQP_ARENA
void* __real_malloc(size_t n);
void __real_free(void* p);
static _Thread_local unsigned char* aw_arena;
static _Thread_local size_t aw_capacity, aw_used, aw_demand, aw_peak;
static _Thread_local int aw_open;
static _Thread_local long aw_system;
static void agile_wrist_arena_open(void) {
  if (aw_peak > aw_capacity) { /* the QPs so far needed more: grow it, once for that size */
    unsigned char* grown = (unsigned char*) __real_malloc(aw_peak);
    ++aw_system;
    if (grown) {
      __real_free(aw_arena);
      aw_arena = grown;
      aw_capacity = aw_peak;
    }
  }
  aw_used = aw_demand = 0;
  aw_open = 1;
}
static void agile_wrist_arena_close(void) { aw_open = 0; }
void* __wrap_malloc(size_t n) {
  size_t size = (n + 63) & ~(size_t) 63;
  void* p;
  if (!aw_open) return __real_malloc(n);
  aw_demand += size;
  if (aw_demand > aw_peak) aw_peak = aw_demand;
  if (aw_used + size <= aw_capacity) {
    p = aw_arena + aw_used;
    aw_used += size;
    return p;
  }
  ++aw_system;
  return __real_malloc(n);
}
void __wrap_free(void* p) {
  unsigned char* q = (unsigned char*) p;
  if (q && !(aw_arena && q >= aw_arena && q < aw_arena + aw_capacity)) __real_free(p);
}
CASADI_SYMBOL_EXPORT long agile_wrist_system_allocations(void) { return aw_system; }
#else
static void agile_wrist_arena_open(void) {}
static void agile_wrist_arena_close(void) {}
CASADI_SYMBOL_EXPORT long agile_wrist_system_allocations(void) { return -1; }
#endif
"""


def wraps_malloc() -> bool:
    """Whether the linker takes --wrap (GNU ld and lld on Linux): the DAQP arena."""
    return sys.platform.startswith("linux")


def qp_build_flags(qpsol: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(compiler flags, link arguments) of generated code that calls `qpsol`: the headers and
    the static library CasADi's wheel ships, so the library needs nothing at run time (the
    static library first among the link arguments), and the DAQP arena where the linker
    wraps malloc."""
    root = Path(ca.__file__).parent
    if qpsol != "daqp":
        raise ValueError(f"no C build recipe for the QP solver {qpsol!r} (daqp has one)")
    static = root / "libdaqpstat.a"
    if not (root / "include" / "daqp" / "api.h").exists() or not static.exists():
        raise CompilerUnavailable(f"CasADi's DAQP headers or static library are missing in {root}")
    arena = wraps_malloc()
    flags = (*C_FLAGS, f"-I{root / 'include'}", *(ARENA_FLAGS if arena else ()))
    return flags, (str(static), *(ARENA_LINK if arena else ()))


# CasADi's generated DAQP call ends the whole function with an error where a QP fails (in
# code generation, error_on_fail is not honoured), and a failed setup leaves the success flag
# of the call before. The re-plan handles a failed QP itself (a NaN step ends the iterations
# with status FAILED), so the generated code is patched to say so. It is also patched to warm
# start DAQP from the multipliers given (lam_a0), and to open and close the DAQP arena around
# each QP's setup and frees (DAQP_ARENA_C). Each pattern must be found.
_QP_PATCHES = (
    ("struct casadi_daqp_prob {\n", DAQP_ARENA_C + "struct casadi_daqp_prob {\n"),
    (  # DAQP's setup allocates from the arena, and its frees at the end of the QP close it
        "  flag = setup_daqp(&d->daqp,&d->work,&(d->res.setup_time));\n",
        "  agile_wrist_arena_open();\n"
        "  flag = setup_daqp(&d->daqp,&d->work,&(d->res.setup_time));\n",
    ),
    (
        "  free_daqp_ldp(&d->work);\n",
        "  free_daqp_ldp(&d->work);\n  agile_wrist_arena_close();\n",
    ),
    (
        "  if (flag<0) return 1;\n",
        "  if (flag<0) { /* agile-wrist: a failed setup */\n"
        "    agile_wrist_arena_close();\n    d_qp->success = 0;\n    return 1;\n  }\n",
    ),
    (  # warm start: the rows with a nonzero lam_a0 (at a finite bound) start in DAQP's working
        # set (sense bits 1 active, 2 at the lower bound); CasADi resets them every call
        "    d->daqp.sense[p_qp->nx+i] = d_qp->lba[i]==d_qp->uba[i] ? 5 : 0;\n",
        "    d->daqp.sense[p_qp->nx+i] = d_qp->lba[i]==d_qp->uba[i] ? 5 : 0;\n"
        "    if (d_qp->lam_a0 && d_qp->lba[i] != d_qp->uba[i]) { /* agile-wrist: warm start */\n"
        "      if (d_qp->lam_a0[i] < 0 && d_qp->lba[i] > -1e30) d->daqp.sense[p_qp->nx+i] = 3;\n"
        "      if (d_qp->lam_a0[i] > 0 && d_qp->uba[i] < 1e30) d->daqp.sense[p_qp->nx+i] = 1;\n"
        "    }\n",
    ),
    (
        "  if (!d_qp.success) {\n    return -1;\n  }\n",
        "  if (!d_qp.success) { /* agile-wrist: a failed QP is a NaN step, not an error */\n"
        "    casadi_int k_;\n"
        "    for (k_ = 0; d_qp.x && k_ < p_qp.nx; ++k_) d_qp.x[k_] = NAN;\n  }\n",
    ),
)


def replan_c(f: ca.Function) -> tuple[str, str]:
    """(C source, header) of the re-plan `f`, the QP's failures made non-fatal, with the C of
    the kernels it calls."""
    code, header = generate_c([f], f.name(), batch=False)
    for old, new in _QP_PATCHES:
        if old not in code:
            raise RuntimeError(f"generated QP code changed: cannot find {old.strip()!r}")
        code = code.replace(old, new)
    return code + kernel_sources(code), header


def compile_replan(f: ca.Function, qpsol: str = "daqp", native: bool = True) -> ca.Function:
    """`f` (replan_function) as C in a shared library, loaded back as a casadi Function of the
    same name and calling convention; `native`: built for this machine's CPU where the
    compiler can (native_flags: the same numbers)."""
    code, _ = replan_c(f)
    flags, link = qp_build_flags(qpsol)
    if native:
        flags = (*flags, *native_flags())
    return ca.external(f.name(), str(build(code, f.name(), flags, link)))
