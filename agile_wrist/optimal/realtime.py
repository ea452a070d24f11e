"""The tracker's re-plan as one CasADi graph: up to `limit` Gauss-Newton real-time
iterations on the condensed horizon problem, each one dense convex QP and a backtracking line
search, with no Python between the measurement and the plan. The same graph runs on the CasADi
virtual machine or as C (the tracker's default, and what `agile-wrist codegen --tracker`
writes), so the Python tracker and a controller's C code compute the same plan.

At the iterate u (scaled accelerations; the states are w = S u + B x0, exact for the double
integrator) with residuals r(w), constraint values c(w) and their Jacobians J, G (times S):

    min_d  1/2 d' (2 J'J + mu I) d + (2 J'r)' d   s.t.   lbq - c <= G d <= ubq - c

(mu = 1e-10 of the mean diagonal of 2 J'J, at least 1e-10)

then u += t d, t = 1 where the full step stays feasible (l1 violation at most max(1e-6, the
current one)) and does not raise the objective, else the first of 1/2, 1/4, ... that lowers
the l1 merit f + rho |violation| by the Armijo rule (rho = 1.1 max |multiplier|, never
lowered: Han-Powell), t = 2^-10 at the least. Converged when max |t d| < STEP_TOL. A QP whose
step is not finite or breaks its own constraints by more than 1e-6 ends the iterations as a
failure, with the iterate before it.
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np

from ..model import C_FLAGS, CompilerUnavailable, build, generate_c

STEP_TOL = 1e-6  # converged below this step (scaled accelerations)
QP_TOL = 1e-6  # a QP step breaking its own linear constraints by more than this failed
SHORTEST = 2.0**-10  # the line search's last step length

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


def replan_function(
    residual: ca.MX,
    constraints: ca.MX,
    w: ca.MX,
    p: ca.MX,
    s_matrix: np.ndarray,
    b_matrix: np.ndarray,
    lbq: np.ndarray,
    ubq: np.ndarray,
    *,
    iterations: int,
    qpsol: str = "daqp",
    regularisation: float = 1e-10,
    name: str = "tracking_replan",
) -> ca.Function:
    """`name`(u, p, limit) -> (u, status, iterations, f): at most min(limit, `iterations`)
    real-time iterations from the guess u (see the module docstring). `residual` and
    `constraints` are expressions in the full vector w and the parameters p, whose first six
    entries are the start state x0 (w = S u + B x0). status: 1 converged, 2 a QP failed, 0
    the iteration limit reached; f = |r|^2 and the l1 violation of the limits at the returned
    iterate."""
    nu = s_matrix.shape[1]
    # S structurally sparse: the states of node k depend on the accelerations before it only,
    # so J = J_w S is block lower triangular and J'J costs a third of a dense product
    s_dm, b_dm = ca.sparsify(ca.DM(s_matrix)), ca.sparsify(ca.DM(b_matrix))
    u = ca.MX.sym("u", nu)
    x0 = p[:6]
    w_of_u = ca.mtimes(s_dm, u) + ca.mtimes(b_dm, x0)
    values = ca.Function(
        "tracking_values", [w, p], [ca.sumsqr(residual), constraints], {"cse": True}
    )
    # Gauss-Newton on the full vector, then condensed: H = S' (2 J_w' J_w) S, g = S' (2 J_w' r),
    # G = G_w S, with J_w, G_w the sparse Jacobians in w (a residual or a limit depends on one
    # node's state and one interval's acceleration): measured 4x cheaper than forming J = J_w S
    # first and then J'J (block lower triangular, 60 columns at horizon 20)
    jac_w = ca.jacobian(residual, w)
    hess_w = 2 * ca.mtimes(jac_w.T, jac_w)
    linearised = ca.Function(
        "tracking_linearised",
        [w, p],
        [
            ca.sumsqr(residual),
            ca.mtimes(s_dm.T, ca.mtimes(hess_w, s_dm)),
            ca.mtimes(s_dm.T, 2 * ca.mtimes(jac_w.T, residual)),
            constraints,
            ca.mtimes(ca.jacobian(constraints, w), s_dm),
        ],
        {"cse": True},
    )
    nc = constraints.shape[0]
    qp = ca.conic(
        "tracking_qp",
        qpsol,
        {"h": ca.Sparsity.dense(nu, nu), "a": ca.Sparsity.dense(nc, nu)},
        {"error_on_fail": False},
    )

    def merit_at(z, rho):
        f_z, c_z = values(ca.mtimes(s_dm, z) + ca.mtimes(b_dm, x0), p)
        return f_z + rho * _violation(c_z, lbq, ubq)

    # one halving of the line search: (t, done, u, d, p, rho, merit, slope) -> (t, done)
    t_s, done_s, rho_s, m_s, sl_s = (ca.MX.sym(k) for k in ("t", "done", "rho", "m", "sl"))
    d_s = ca.MX.sym("d", nu)
    m_t = merit_at(u + t_s * d_s, rho_s)
    noise = 1e-10 * ca.fmax(1.0, ca.fabs(m_s))
    ok = m_t <= m_s + 1e-4 * t_s * ca.fmin(sl_s, 0.0) + noise
    test = ca.Function(
        "tracking_ls_test",
        [t_s, done_s, u, d_s, p, rho_s, m_s, sl_s],
        [ca.if_else(ok, t_s, t_s / 2), ok],
    )
    keep = ca.Function(
        "tracking_ls_keep",
        [t_s, done_s, u, d_s, p, rho_s, m_s, sl_s],
        [t_s, done_s],
    )
    halving = ca.Function.if_else("tracking_ls_step", keep, test)
    ls_in = [t_s, done_s, u, d_s, p, rho_s, m_s, sl_s]
    t_k, done_k = t_s, done_s
    for _ in range(int(round(-np.log2(SHORTEST))) - 1):  # 1/2 ... 2^-9 tried; 2^-10 last
        t_k, done_k = halving(done_k, t_k, done_k, *ls_in[2:])
    line_search = ca.Function("tracking_line_search", ls_in, [t_k])

    # one iteration: (u, rho, status, count, f, p, limit) -> (u, rho, status, count, f)
    rho, status, count, f_in = (ca.MX.sym(k) for k in ("rho", "status", "count", "f"))
    limit = ca.MX.sym("limit")
    f, hess, grad, c, gc = linearised(w_of_u, p)
    # relative to the mean curvature, so that DAQP's Cholesky factor exists at any scale
    hess = hess + regularisation * ca.fmax(1.0, ca.trace(hess) / nu) * ca.DM.eye(nu)
    sol = qp(h=hess, g=grad, a=gc, lba=ca.DM(lbq) - c, uba=ca.DM(ubq) - c)
    d, lam = sol["x"], sol["lam_a"]
    viol = _violation(c, lbq, ubq)
    lin_viol = _violation(ca.mtimes(gc, d) + c, lbq, ubq)  # of the linearised constraints
    step_ok = ca.logic_and(
        ca.sum1(ca.fabs(d)) + ca.sum1(ca.fabs(lam)) < np.inf,  # finite (NaN compares false)
        lin_viol <= QP_TOL,
    )
    rho_new = ca.fmax(rho, 1.1 * ca.mmax(ca.fabs(lam)))
    merit = f + rho_new * viol
    slope = ca.dot(grad, d) + rho_new * (lin_viol - viol)  # of the merit along d
    f_full, c_full = values(ca.mtimes(s_dm, u + d) + ca.mtimes(b_dm, x0), p)
    viol_full = _violation(c_full, lbq, ubq)
    full_ok = ca.logic_and(
        viol_full <= ca.fmax(1e-6, viol), f_full <= f + 1e-10 * ca.fmax(1.0, ca.fabs(f))
    )
    # the full step's merit is known: the line search starts at 1/2 where both tests fail,
    # and is skipped (every halving kept) where one passes
    m_full_ok = f_full + rho_new * viol_full <= merit + 1e-4 * ca.fmin(
        slope, 0.0
    ) + 1e-10 * ca.fmax(1.0, ca.fabs(merit))
    accepted = ca.logic_or(full_ok, m_full_ok)
    t_search = line_search(0.5, accepted, u, d, p, rho_new, merit, slope)
    t = ca.if_else(accepted, 1.0, t_search)
    u_next = ca.if_else(step_ok, u + t * d, u)
    converged = ca.mmax(ca.fabs(t * d)) < STEP_TOL
    status_next = ca.if_else(step_ok, ca.if_else(converged, CONVERGED, RUNNING), FAILED)
    f_next = ca.if_else(step_ok, f, f_in)
    iterate = ca.Function(
        "tracking_iteration",
        [u, rho, status, count, f_in, p, limit],
        [u_next, rho_new, status_next, count + 1, f_next],
    )
    hold = ca.Function(
        "tracking_hold",
        [u, rho, status, count, f_in, p, limit],
        [u, rho, status, count, f_in],
    )
    step = ca.Function.if_else("tracking_step", iterate, hold)

    guess = ca.MX.sym("guess", nu)
    state = [guess, ca.MX(0.0), ca.MX(RUNNING), ca.MX(0.0), ca.MX(np.nan)]
    for _ in range(iterations):
        running = ca.logic_and(state[2] == RUNNING, state[3] < limit)
        state = list(step(running, *state, p, limit))
    u_out, _, status_out, count_out, _ = state
    f_out, c_out = values(ca.mtimes(s_dm, u_out) + ca.mtimes(b_dm, x0), p)
    return ca.Function(
        name,
        [guess, p, limit],
        [u_out, status_out, count_out, f_out, _violation(c_out, lbq, ubq)],
        ["guess", "p", "limit"],
        ["u", "status", "iterations", "f", "violation"],
    )


def qp_build_flags(qpsol: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(compiler flags, link arguments) of generated code that calls `qpsol`: the headers and
    the static library CasADi's wheel ships, so the library needs nothing at run time."""
    root = Path(ca.__file__).parent
    if qpsol != "daqp":
        raise ValueError(f"no C build recipe for the QP solver {qpsol!r} (daqp has one)")
    static = root / "libdaqpstat.a"
    if not (root / "include" / "daqp" / "api.h").exists() or not static.exists():
        raise CompilerUnavailable(f"CasADi's DAQP headers or static library are missing in {root}")
    return (*C_FLAGS, f"-I{root / 'include'}"), (str(static),)


# CasADi's generated DAQP call ends the whole function with an error where a QP fails (in
# code generation, error_on_fail is not honoured), and a failed setup leaves the success flag
# of the call before. The re-plan handles a failed QP itself (a NaN step ends the iterations
# with status FAILED), so the generated code is patched to say so; each pattern must be found.
_QP_PATCHES = (
    (
        "  if (flag<0) return 1;\n",
        "  if (flag<0) { d_qp->success = 0; return 1; } /* agile-wrist: a failed setup */\n",
    ),
    (
        "  if (!d_qp.success) {\n    return -1;\n  }\n",
        "  if (!d_qp.success) { /* agile-wrist: a failed QP is a NaN step, not an error */\n"
        "    casadi_int k_;\n"
        "    for (k_ = 0; d_qp.x && k_ < p_qp.nx; ++k_) d_qp.x[k_] = NAN;\n  }\n",
    ),
)


def replan_c(f: ca.Function) -> tuple[str, str]:
    """(C source, header) of the re-plan `f`, the QP's failures made non-fatal."""
    code, header = generate_c([f], f.name(), batch=False)
    for old, new in _QP_PATCHES:
        if old not in code:
            raise RuntimeError(f"generated QP code changed: cannot find {old.strip()!r}")
        code = code.replace(old, new)
    return code, header


def compile_replan(f: ca.Function, qpsol: str = "daqp") -> ca.Function:
    """`f` (replan_function) as C in a shared library, loaded back as a casadi Function of the
    same name and calling convention."""
    code, _ = replan_c(f)
    flags, link = qp_build_flags(qpsol)
    return ca.external(f.name(), str(build(code, f.name(), flags, link)))
