"""Estimates of the parameters from the base regressor W of the logs.

- `least_squares`: the base parameters beta by linear least squares, with their standard
  deviations sigma^2 (W^T W)^-1 from the residual;
- `consistent`: the full parameters pi, every body physically consistent: the pseudo-inertia
  [[S, h], [h^T, m]] of each body (S its second moment about O, h = m c, m its mass, kept:
  the mass never enters) positive semi-definite, which is the same as an inertia about the
  centre of mass that is positive semi-definite and obeys the triangle inequality (Wensing,
  Kim and Slotine 2017), and every motor term >= 0. The pseudo-inertia is affine in the
  parameters, so the problem is a convex one with linear matrix inequalities, solved here by
  a barrier method. Measured against the alternative the issue named, the log-Cholesky
  factor as an NLP (Ipopt, and Levenberg-Marquardt on its residuals): from the default
  planar bodies both stalled 2e-3 to 1e-2 from the answer on a log without noise
  (the Cholesky factor of a planar body has a zero on its diagonal). A small weight pulls
  every direction the logs leave free towards the prior (the config's values).
"""

from __future__ import annotations

import numpy as np

from ..model import BODIES, Body, body_vector, combine

N_BODY_PARAMS = 9


def least_squares(w: np.ndarray, y: np.ndarray):
    """(beta, standard deviations, residual) of min |W beta - y|."""
    beta, *_ = np.linalg.lstsq(w, y, rcond=None)
    residual = y - w @ beta
    dof = max(w.shape[0] - w.shape[1], 1)
    sigma2 = residual @ residual / dof
    cov = sigma2 * np.linalg.pinv(w.T @ w)
    return beta, np.sqrt(np.clip(np.diag(cov), 0.0, None)), residual


def pseudo_inertia(values: np.ndarray, mass: float) -> np.ndarray:
    """The 4 x 4 pseudo-inertia [[S, h], [h^T, m]] of nine body parameters (m c, J_O)."""
    v = np.asarray(values, float)
    j = np.array([[v[3], v[4], v[5]], [v[4], v[6], v[7]], [v[5], v[7], v[8]]])
    s = 0.5 * np.trace(j) * np.eye(3) - j
    out = np.zeros((4, 4))
    out[:3, :3], out[:3, 3], out[3, :3], out[3, 3] = s, v[:3], v[:3], mass
    return out


def is_physical(pi: np.ndarray, masses, n_motor: int = 9, tol: float = 1e-12) -> bool:
    """Every body's pseudo-inertia positive semi-definite (to `tol` of its scale) and every
    motor term >= 0."""
    for i, mass in enumerate(masses):
        p4 = pseudo_inertia(pi[N_BODY_PARAMS * i : N_BODY_PARAMS * (i + 1)], mass)
        scale = max(np.abs(p4).max(), 1e-300)
        if np.linalg.eigvalsh(p4).min() < -tol * scale:
            return False
    return bool((pi[-n_motor:] >= -tol * max(np.abs(pi[-n_motor:]).max(), 1e-300)).all())


def _basis() -> np.ndarray:
    """A_k = d J4 / d v_k (10, 4, 4): the pseudo-inertia is affine in a body's nine
    parameters and its mass (the tenth)."""
    out = np.zeros((N_BODY_PARAMS + 1, 4, 4))
    for k in range(N_BODY_PARAMS):
        v = np.zeros(N_BODY_PARAMS)
        v[k] = 1.0
        out[k] = pseudo_inertia(v, 0.0)
    out[N_BODY_PARAMS, 3, 3] = 1.0
    return out


_A = _basis()


class _Barrier:
    """The barrier problem over x = (pi, the bodies' masses): f, gradient and Hessian of
    |R B pi - R beta_hat|^2 + prior terms - eps (sum log det J_i + sum log motor terms),
    normalised by |R beta_hat|^2. A mass never enters the drive, but physical consistency
    needs one (m >= h^T S^-1 h): it is pulled to the prior and moves only as far as needed."""

    def __init__(self, base_fit, prior, masses, free, prior_weight, n_motor):
        base, columns, beta_hat, r_mat = base_fit
        n = prior.size
        b_map = np.zeros((base.count, n))
        b_map[np.arange(base.count), columns[base.independent]] = 1.0
        for j, c in enumerate(columns[base.dependent]):
            b_map[:, c] += base.K[:, j]
        self.rb, self.target = r_mat @ b_map, r_mat @ beta_hat
        curvature = np.linalg.norm(self.rb, axis=0)
        self.weight = np.where(curvature > 0, curvature, curvature.max(initial=1.0)) ** 2
        self.norm = max(self.target @ self.target, 1e-300)
        self.prior, self.m0, self.prior_weight, self.n = prior, masses, prior_weight, n
        bodies = range(len(BODIES))
        self.body_free = [free[N_BODY_PARAMS * i : N_BODY_PARAMS * (i + 1)].any() for i in bodies]
        self.motor_free = np.flatnonzero(free[n - n_motor :]) + n - n_motor
        self.free = np.concatenate([np.flatnonzero(free), n + np.flatnonzero(self.body_free)])
        self.pull = self._pull(np.flatnonzero(free))

    def _pull(self, free: np.ndarray) -> np.ndarray:
        """D^1/2 P D^1/2 (n x n): the prior's weight on the directions the logs leave free
        alone, P the projector onto the null space of R B in the scaled free parameters.
        A pull on every direction biased the identified ones by about prior_weight over their
        curvature: 1.4e-6 of the largest base parameter on a log without noise."""
        n, scale = self.n, np.sqrt(self.weight)
        out = np.zeros((n, n))
        if not free.size:
            return out
        rb = self.rb[:, free] / scale[free]
        _, sv, vt = np.linalg.svd(rb, full_matrices=True)
        rank = int((sv > 1e-9 * sv.max(initial=0.0)).sum()) if sv.size else 0
        null = vt[rank:].T  # orthonormal, scaled coordinates
        block = scale[free][:, None] * (null @ null.T) * scale[free][None, :]
        out[np.ix_(free, free)] = block
        return out

    def __call__(self, x, eps):
        """(f, gradient, Hessian) at x, or None outside the physical set."""
        n, pw, m0 = self.n, self.prior_weight, self.m0
        pi, mass = x[:n], x[n:]
        res = self.rb @ pi - self.target
        off = pi - self.prior
        pulled = self.pull @ off
        f = (res @ res + pw * off @ pulled) / self.norm
        f += pw * (((mass - m0) / m0) ** 2).sum()
        g, h = np.zeros(x.size), np.zeros((x.size, x.size))
        g[:n] = (2 * self.rb.T @ res + 2 * pw * pulled) / self.norm
        h[:n, :n] = (2 * self.rb.T @ self.rb + 2 * pw * self.pull) / self.norm
        g[n:] = 2 * pw * (mass - m0) / m0**2
        h[n:, n:] = np.diag(2 * pw / m0**2)
        for i, free in enumerate(self.body_free):
            if not free:
                continue
            sl = list(range(N_BODY_PARAMS * i, N_BODY_PARAMS * (i + 1))) + [n + i]
            j4 = pseudo_inertia(pi[N_BODY_PARAMS * i : N_BODY_PARAMS * (i + 1)], mass[i])
            factor = _cholesky_inverse(j4)
            if factor is None:
                return None
            chol, j4_inv = factor
            f -= eps * 2 * np.log(np.diag(chol)).sum()
            m = np.einsum("ab,kbc->kac", j4_inv, _A)  # J^-1 A_k
            g[sl] -= eps * np.einsum("kaa->k", m)
            h[np.ix_(sl, sl)] += eps * np.einsum("kab,lba->kl", m, m)
        mv = pi[self.motor_free]
        if (mv <= 0).any():
            return None
        f -= eps * np.log(mv).sum()
        g[self.motor_free] -= eps / mv
        h[self.motor_free, self.motor_free] += eps / mv**2
        return f, g, h


def _cholesky_inverse(j4: np.ndarray):
    """(L, J^-1) with L L^T = J, J^-1 = L^-T L^-1; None outside the positive definite set.
    From the factor, not by inverting J: near the end of the barrier path a planar body's
    pseudo-inertia has an eigenvalue of 1e-19 of its largest, where Cholesky still succeeds
    and LU calls J singular."""
    try:
        chol = np.linalg.cholesky(j4)
    except np.linalg.LinAlgError:
        return None
    # L^-1 by forward substitution (a general solve pivots, and loses the triangle)
    n = j4.shape[0]
    l_inv = np.zeros((n, n))
    for i in range(n):
        row = -chol[i, :i] @ l_inv[:i, :]
        row[i] = 1.0
        l_inv[i, :] = row / chol[i, i]
    inv = l_inv.T @ l_inv
    return (chol, inv) if np.isfinite(inv).all() else None


def _damped_newton(problem: _Barrier, x: np.ndarray, eps: float, steps: int = 50):
    """Newton steps with backtracking (Armijo, staying inside the set) on the free
    variables; (x, steps taken)."""
    idx = problem.free
    for k in range(steps):
        f, g, h = problem(x, eps)
        gi, hi = g[idx], h[np.ix_(idx, idx)]
        d = 1 / np.sqrt(np.maximum(np.diag(hi), 1e-300))  # Jacobi scaling of the solve
        step = -d * np.linalg.solve(hi * d[:, None] * d[None, :], d * gi)
        decrement = -gi @ step
        if decrement < 1e-3 * eps:  # the barrier problem solved well inside its own gap
            return x, k + 1
        t = 1.0
        while t > 1e-12:
            trial = x.copy()
            trial[idx] += t * step
            out = problem(trial, eps)
            if out is not None and out[0] <= f - 0.25 * t * decrement:
                x = trial
                break
            t *= 0.5
        else:
            return x, k + 1
    return x, steps


def consistent(base_fit, prior, bodies, masses, estimate, prior_weight, n_motor: int = 9):
    """(pi, masses, how) minimising |R (beta(pi) - beta_hat)|^2 + prior_weight |D (pi -
    prior)|^2 over the physically consistent set: every body's pseudo-inertia positive
    semi-definite (a linear matrix inequality: the pseudo-inertia is affine in the body's
    parameters), every motor term >= 0. The problem is convex; it is solved by a barrier
    method (the log-determinant of each pseudo-inertia, the log of each motor term, with a
    weight falling from 1e-4 to 1e-20 of the data term, each barrier problem solved until its
    Newton decrement is below 1e-3 of that weight) with damped Newton steps, from the
    prior thickened by 1 % so that it is strictly inside. `base_fit` = (base, columns,
    beta_hat, R) with R^T R = W^T W; D weights each parameter by the data's curvature."""
    free = np.asarray(estimate, bool)
    m0 = np.maximum(np.asarray(masses, float), 1e-12)
    problem = _Barrier(base_fit, prior, m0, free, prior_weight, n_motor)
    x = np.concatenate([prior, m0])
    for i, body in enumerate(bodies):
        if problem.body_free[i]:
            x[N_BODY_PARAMS * i : N_BODY_PARAMS * (i + 1)] = _thickened(body)
    motors = problem.motor_free
    floor = 1e-3 * max(np.abs(prior[motors]).max(initial=0.0), 1e-9)
    x[motors] = np.maximum(x[motors], floor)
    newton = 0
    for eps in 10.0 ** -np.arange(4, 21):
        x, steps = _damped_newton(problem, x, eps)
        newton += steps
    n = prior.size
    return x[:n], x[n:], f"physically consistent (barrier method, {newton} Newton steps)"


def _thickened(body: Body) -> np.ndarray:
    """A body's nine parameters with its second moment about the centre of mass thickened by
    1 % (a planar body, as the default arcs and plate are, sits on the boundary of the
    physical set; the barrier method starts strictly inside)."""
    extra = 0.01 * np.trace(body.inertia) / 3
    return body_vector(combine([body, Body(0.0, np.zeros(3), extra * np.eye(3))]))
