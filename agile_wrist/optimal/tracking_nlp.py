"""The tracking transcription (tracking.py) as a solver: Ipopt, warm started from the last
solution, for the offline optimum and the tracker's start-up; or the real-time Gauss-Newton
iteration on the condensed problem (realtime.py), generated as C, for the tracker's re-plans.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from functools import cached_property

import casadi as ca
import numpy as np

from ..config import CompileMode
from ..model import BufferedCall, Model, with_compiler
from ..motion import PiecewiseQuadratic
from .condensing import DoubleIntegrator
from .nlp import NlpOutcome
from .realtime import FAILED, RTI_STATUS, CondensedProblem, compile_replan, replan_function
from .tracking import U_SCALE, V_SCALE, model_functions, row_shift, transcribe


@dataclass(frozen=True)
class TrackingSolution:
    """One solve of the tracking transcription: the plan, the solution vector (a warm start
    for the next) and the solve's outcome."""

    plan: PiecewiseQuadratic
    w: np.ndarray
    outcome: NlpOutcome
    # multipliers of the limits (one per QP row): the real-time iteration's last QP's, or
    # Ipopt's where they mark an active limit (else 0): where the next re-plan's first QP
    # starts (TrackingNlp.solve's lam0)
    multipliers: np.ndarray | None = None

    @property
    def success(self) -> bool:
        return self.outcome.success

    @property
    def status(self) -> str:
        return self.outcome.status

    @property
    def iterations(self) -> int:
        return self.outcome.iterations

    @property
    def solve_time_s(self) -> float:
        return self.outcome.solve_time_s

    @property
    def objective(self) -> float:
        return self.outcome.objective

    def after(self, earlier: TrackingSolution, *, iterations: bool = True) -> TrackingSolution:
        """This solve, continued from `earlier` (NlpOutcome.after)."""
        return replace(self, outcome=self.outcome.after(earlier.outcome, iterations=iterations))


def _active(lam: np.ndarray) -> np.ndarray:
    """Ipopt's multipliers of the limits with those of the inactive ones (an interior point
    method's are small, never 0) set to 0: the active set DAQP can start from."""
    lam = np.asarray(lam, float).copy()
    scale = np.abs(lam).max(initial=0.0)
    lam[~(np.abs(lam) > 1e-6 * scale)] = 0.0
    return lam


@dataclass(frozen=True)
class Method:
    """How a TrackingNlp is solved. "ipopt": to `tol`, in at most `max_iter` iterations, warm
    started. "rti": the real-time Gauss-Newton iteration (optimal.realtime), at most
    `max_iter` iterations per call; `options` of realtime.replan_function (qpsol,
    max_catch_up). Where `compiled`, the model (and the re-plan) as C; with `optimized`, the
    model's pieces Ipopt calls built at -O1 (solver.compile: optimized)."""

    name: str = "ipopt"
    compiled: bool = True
    optimized: bool = False
    max_iter: int = 1000
    tol: float = 1e-8
    verbose: bool = False
    options: dict | None = None


class TrackingNlp:
    """The transcription, built once: `solve(x0, targets, guess)` for any start state and
    target directions (parameters), warm-started from `guess`."""

    def __init__(
        self,
        model: Model,
        task,
        limits,
        n: int,
        h: float,
        *,
        method: Method = Method(),
        extra: dict[int, list[float]] | None = None,
    ):
        self.n, self.h = n, h
        self.condensed = method.name == "rti"
        start = time.perf_counter()
        node_fun, point_fun = model_functions(
            model, task.camera_axis, self.condensed, method.compiled, method.optimized
        )
        tr = transcribe(node_fun, point_fun, task, limits, n, h, extra, lift=self.condensed)
        self._sizes = (3 * (n + 1), 3 * (n + 1), 3 * n)
        self._x0 = np.zeros(6)
        self._n_dynamics = tr.n_dynamics
        self.lbg, self.ubg = tr.lbg, tr.ubg
        # the QP rows' kinds and nodes (the dynamics rows are condensed away)
        self._row_keys = (tr.row_kinds[tr.n_dynamics :], tr.row_nodes[tr.n_dynamics :])
        self._shifts: dict[int, np.ndarray] = {}
        self.method = method.name
        self._lam_g = None
        self._lam_x = None
        max_iter, tol, verbose = method.max_iter, method.tol, method.verbose
        if self.condensed:
            self._build_rti(tr, max_iter, dict(method.options or {}), method.compiled)
        else:
            opts = {
                "print_time": False,
                "expand": False,
                "ipopt.print_level": 5 if verbose else 0,
                "ipopt.sb": "yes",
                "ipopt.max_iter": max_iter,
                "ipopt.tol": tol,
                "ipopt.constr_viol_tol": 1e-9,
                "ipopt.warm_start_init_point": "yes",
                "ipopt.warm_start_bound_push": 1e-9,
                "ipopt.warm_start_mult_bound_push": 1e-9,
                "ipopt.mu_init": 1e-4,
            }
            nlp = {"x": tr.w, "p": tr.p, "f": ca.sumsqr(tr.residual), "g": tr.constraints}
            self.solver = ca.nlpsol("tracking", "ipopt", nlp, opts)
        self.build_time_s = time.perf_counter() - start

    def _build_rti(self, tr, max_iter, options, compiled):
        """The re-plan as one graph (optimal.realtime): on the condensed problem, posed in the
        scaled accelerations u alone (3 n variables, no dynamics rows: the double integrator
        is linear, so w = S u + B x0 exactly), at most `max_iter` Gauss-Newton iterations per
        call (up to CATCH_UP more when asked). As C (DAQP and the condensing kernel linked in)
        where `compiled`."""
        self._s_matrix = self._condensing_matrix()
        self._b_matrix = self._start_matrix()
        self._lbq, self._ubq = self.lbg[self._n_dynamics :], self.ubg[self._n_dynamics :]
        self._max_iter = max_iter
        problem = CondensedProblem(
            tr.residual,
            tr.constraints[self._n_dynamics :],  # the dynamics hold by construction
            tr.w,
            tr.p,
            self._s_matrix,
            self._b_matrix,
            self._lbq,
            self._ubq,
            tr.torque_rows[self._n_dynamics :],
            tr.lifted,
            self._layout,
        )

        def graph(kernels: bool) -> ca.Function:
            return replan_function(
                problem,
                iterations=max(max_iter, options.get("max_catch_up", max_iter)),
                qpsol=options.get("qpsol", "daqp"),
                regularisation=options.get("regularisation", 1e-10),
                kernels=kernels,
            )

        def build_c():
            f = graph(kernels=True)
            return f, compile_replan(f)

        # what `codegen --tracker` writes as C; as C (DAQP and the condensing kernel linked
        # in) where compiled, else the plain graph on CasADi's virtual machine
        (self.replan_graph, self.replan), self.compile_error = with_compiler(
            build_c,
            lambda: (graph(kernels=False),) * 2,
            CompileMode.AUTO if compiled else CompileMode.OFF,
            "the tracker's re-plan",
        )
        self.replan_compiled = self.replan is not self.replan_graph
        self._replan = BufferedCall(self.replan)
        self._cold = np.zeros(self._lbq.size)  # no working set: DAQP starts cold

    @property
    def _layout(self) -> DoubleIntegrator:
        return DoubleIntegrator(self.n, self.h, U_SCALE, V_SCALE)

    def _condensing_matrix(self) -> np.ndarray:
        """S with w = S u_scaled + B x0: alpha_k, vel_k of the exact integration per unit
        scaled acceleration."""
        return self._layout.matrix()

    def _start_matrix(self) -> np.ndarray:
        """B with w = S u_scaled + B x0: the states of zero accelerations from x0,
        alpha_k = alpha0 + k h dalpha0, vel_k = dalpha0 / V_SCALE."""
        n, h = self.n, self.h
        na, nv, nu = self._sizes
        b = np.zeros((na + nv + nu, 6))
        for k in range(n + 1):
            for i in range(3):
                b[3 * k + i, i] = 1.0
                b[3 * k + i, 3 + i] = k * h
                b[na + 3 * k + i, 3 + i] = 1.0 / V_SCALE
        return b

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(alpha (n+1, 3), dalpha (n+1, 3), ddalpha (n, 3)) of a solution vector (condensed:
        the states integrated from the last start state)."""
        na, nv, nu = self._sizes
        ddalpha = U_SCALE * np.asarray(w, float)[-nu:].reshape(-1, 3)
        if not self.condensed:
            return w[:na].reshape(-1, 3), V_SCALE * w[na : na + nv].reshape(-1, 3), ddalpha
        # the states as the re-plan's graph forms them, w = S u + B x0 (exact for the double
        # integrator), on the alpha and vel rows: 9 us at 20 intervals inside the re-plan's
        # measured time, against 36 us interval by interval on floats
        s_av, b_av = self._states_matrices
        states = s_av @ np.asarray(w, float) + b_av @ self._x0
        return states[:na].reshape(-1, 3), V_SCALE * states[na:].reshape(-1, 3), ddalpha

    @cached_property
    def _states_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """The alpha and vel rows of S and B (unpack), contiguous."""
        na, nv, _ = self._sizes
        rows = slice(0, na + nv)
        return (
            np.ascontiguousarray(self._s_matrix[rows]),
            np.ascontiguousarray(self._b_matrix[rows]),
        )

    def pack(self, alpha, dalpha, ddalpha) -> np.ndarray:
        if self.condensed:
            return np.ravel(ddalpha) / U_SCALE
        return np.concatenate(
            [np.ravel(alpha), np.ravel(dalpha) / V_SCALE, np.ravel(ddalpha) / U_SCALE]
        )

    @staticmethod
    def parameters(x0, targets, mids) -> np.ndarray:
        """The parameter vector p of a horizon: the start state (6), the target directions at
        the nodes ((n+1, 3), node by node) and at the midpoints ((n, 3))."""
        return np.concatenate(
            [
                np.asarray(x0, float),
                np.ravel(np.asarray(targets, float).T, order="F"),
                np.ravel(np.asarray(mids, float).T, order="F"),
            ]
        )

    def shifted_multipliers(self, lam: np.ndarray, steps: int) -> np.ndarray:
        """A re-plan's QP multipliers `lam` moved to a horizon that starts `steps` nodes
        later: each limit's from the same limit `steps` nodes on, 0 past the horizon's end.
        The next re-plan's DAQP starts from their working set (solve's lam0)."""
        if steps not in self._shifts:
            self._shifts[steps] = row_shift(*self._row_keys, steps)
        source = self._shifts[steps]
        out = np.zeros(source.size)
        found = source >= 0
        out[found] = np.asarray(lam, float)[source[found]]
        return out

    @property
    def n_qp_constraints(self) -> int:
        """The limits of a re-plan's QP (rows of G; the dynamics are condensed away)."""
        return int(self._lbq.size)

    def solve(
        self,
        x0,
        targets,
        mids,
        guess,
        *,
        t0: float = 0.0,
        warm: bool = False,
        max_iter=None,
        lam0=None,
    ):
        """From state x0 (6), the target directions at the nodes (n+1, 3) and at the interval
        midpoints (n, 3), warm-started from the solution vector `guess`; with the real-time
        iteration, its first QP from the multipliers lam0 (None: cold; the working set DAQP
        starts from, not the plan: realtime.replan_function)."""
        start = time.perf_counter()
        self._x0 = np.asarray(x0, float).copy()  # the condensed states start here
        args = {
            "x0": guess,
            "p": self.parameters(x0, targets, mids),
            "lbg": self.lbg,
            "ubg": self.ubg,
        }
        if self.method == "rti":
            if lam0 is None:
                lam0 = self._cold
            w, code, iterations, f, violation, lam = self._replan(
                guess, args["p"], float(max_iter or self._max_iter), lam0
            )
            iterations = int(iterations)
            status = RTI_STATUS[int(code)]
            # at the iteration limit a plan that holds every limit is a plan
            success = code != FAILED and bool(violation < 1e-6) and bool(np.all(np.isfinite(w)))
        else:
            if warm and self._lam_g is not None:
                args["lam_g0"], args["lam_x0"] = self._lam_g, self._lam_x
            sol = self.solver(**args)
            stats = self.solver.stats()
            w = np.asarray(sol["x"], float).ravel()
            self._lam_g = np.asarray(sol["lam_g"], float).ravel()
            self._lam_x = np.asarray(sol["lam_x"], float).ravel()
            success = bool(stats.get("success", False))
            status = str(stats.get("return_status", ""))
            iterations, f = int(stats.get("iter_count", -1)), float(sol["f"])
            lam = _active(self._lam_g[self._n_dynamics :])
        alpha, dalpha, ddalpha = self.unpack(w)
        plan = PiecewiseQuadratic(t0 + self.h * np.arange(self.n + 1), alpha, dalpha, ddalpha)
        elapsed = time.perf_counter() - start  # to the plan, its states included
        outcome = NlpOutcome(success, status, iterations, elapsed, 0.0, float(f))
        return TrackingSolution(plan, w, outcome, lam)
