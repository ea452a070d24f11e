"""Minimum time along a fixed path by reachability (Pham & Pham 2018, TOPP-RA's method), on the
same transcription as the Ipopt path form of geodesic.py.

With b = s_dot^2 and s_ddot = u_k constant on interval k, b at a point (k, theta) of the
interval is b_k + 2 theta ds_k u_k, so every limit imposed there (the torque box
|a u + B b + c| <= tau_max at both ends of every interval and at refined points, the speed
box w_hat^2 b <= w_max^2) is a linear inequality in the stage's (u_k, b_k):

    P_k = {(u, x) : A_k [u, x] <= r_k},   x = b_k >= 0,   b_{k+1} = x + 2 ds_k u.

Backward, the controllable sets K_k = [lo_k, hi_k] (the b_k from which the end, at rest, can
be reached within the limits) come from two 2-variable LPs per stage over P_k and
x + 2 ds_k u in K_{k+1}; forward, the greedy largest u_k that stays in K_{k+1} gives the
minimum-time profile. Each LP is solved exactly by its vertices (the polygon has a few dozen
edges), with numpy; no general solver. The torque-speed envelope is not linear in b (it
involves sqrt(b)): those tasks stay with Ipopt.
"""

from __future__ import annotations

import time

import numpy as np

from ..motion import GeodesicPath, PathPlan
from .limits import LimitSet
from .nlp import NlpOutcome, check_points
from .path_form import path_coefficients

BIG = 1e12  # bounds that make every stage polygon bounded (b and |u| far beyond any motion)


def stage_polygons(coef, pk, pth, ds, limits, task, n):
    """A (n, m, 2) and r (n, m): the half-planes of every stage (rows 0 <= 1 where a stage has
    fewer than m), with boxes that keep every polygon bounded."""
    motors = LimitSet.from_config(limits, task).motors
    du = 2 * pth * ds[pk]  # b at each point = x + du u
    cu, cx, rhs = [], [], []
    for i, motor in enumerate(motors):
        if motor.torque is not None:
            a, bb, c, lim = coef["a"][:, i], coef["B"][:, i], coef["c"][:, i], motor.torque.limit
            cu += [a + bb * du, -(a + bb * du)]
            cx += [bb, -bb]
            rhs += [lim - c, lim + c]
        if motor.speed is not None:
            w2 = coef["w_hat"][:, i] ** 2
            cu.append(w2 * du)
            cx.append(w2)
            rhs.append(np.full(pk.size, motor.speed.limit**2))
    cu, cx, rhs = (np.array(v).T if v else np.zeros((pk.size, 0)) for v in (cu, cx, rhs))
    per_stage = np.bincount(pk, minlength=n)
    width = cu.shape[1]
    m = int(per_stage.max()) * width + 5
    a_mat = np.zeros((n, m, 2))
    r_vec = np.ones((n, m))
    slot = np.zeros(n, int)
    for p, k in enumerate(pk):  # the points of each stage, in order
        j = slot[k]
        a_mat[k, j : j + width, 0], a_mat[k, j : j + width, 1] = cu[p], cx[p]
        r_vec[k, j : j + width] = rhs[p]
        slot[k] += width
    boxes = np.array([[0.0, -1.0], [0.0, 1.0], [1.0, 0.0], [-1.0, 0.0]])
    a_mat[:, m - 5 : m - 1] = boxes  # x >= 0, x, |u| <= BIG
    r_vec[:, m - 5 : m - 1] = [0.0, BIG, BIG, BIG]
    a_mat[:, m - 1] = np.column_stack([2 * ds, np.ones(n)])  # b_{k+1} <= BIG
    r_vec[:, m - 1] = BIG
    return a_mat, r_vec


_PAIRS: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _extreme_x(a_mat, r_vec, tol=1e-12):
    """(min x, max x) over the polygon {A [u, x] <= r} (None where empty), by its vertices."""
    m = a_mat.shape[0]
    if m not in _PAIRS:
        _PAIRS[m] = np.triu_indices(m, 1)
    i, j = _PAIRS[m]
    a1, a2 = a_mat[i], a_mat[j]
    det = a1[:, 0] * a2[:, 1] - a1[:, 1] * a2[:, 0]
    ok = np.abs(det) > 1e-14 * (np.abs(a1).sum(1) * np.abs(a2).sum(1) + 1e-300)
    if not ok.any():
        return None
    i, j, det = i[ok], j[ok], det[ok]
    r1, r2 = r_vec[i], r_vec[j]
    a1, a2 = a_mat[i], a_mat[j]
    u = (r1 * a2[:, 1] - r2 * a1[:, 1]) / det
    x = (a1[:, 0] * r2 - a2[:, 0] * r1) / det
    slack = a_mat @ np.vstack([u, x]) - r_vec[:, None]
    scale = np.abs(r_vec)[:, None] + np.abs(a_mat) @ np.abs(np.vstack([u, x])) + 1.0
    feasible = np.all(slack <= tol * scale, axis=0)
    if not feasible.any():
        return None
    return float(x[feasible].min()), float(x[feasible].max())


def _u_range(a_row, r_row, x, tol=1e-12):
    """(lowest u, highest u) with A [u, x] <= r at the given x (None where empty)."""
    cu, cx = a_row[:, 0], a_row[:, 1]
    rhs = r_row - cx * x
    lo, hi = -np.inf, np.inf
    pos, neg = cu > 1e-300, cu < -1e-300
    if pos.any():
        hi = float(np.min(rhs[pos] / cu[pos]))
    if neg.any():
        lo = float(np.max(rhs[neg] / cu[neg]))
    zero = ~(pos | neg)
    if np.any(rhs[zero] < -tol * (np.abs(r_row[zero]) + 1)):
        return None
    if lo > hi + tol * (abs(hi) + 1):
        return None
    return lo, max(lo, hi)


def time_optimal(a_mat, r_vec, ds, fixed):
    """(b (n+1,), u (n,)) of the minimum-time profile, or (None, k): the first stage k from
    which no profile reaches the end. `fixed` marks the knots at rest (b = 0)."""
    n = ds.size
    lo, hi = np.zeros(n + 1), np.zeros(n + 1)  # K_n = {0}: the end at rest
    for k in range(n - 1, -1, -1):
        a_k = np.vstack([a_mat[k], [[2 * ds[k], 1.0], [-2 * ds[k], -1.0]]])
        r_k = np.concatenate([r_vec[k], [hi[k + 1], -lo[k + 1]]])
        if fixed[k]:
            a_k = np.vstack([a_k, [[0.0, 1.0]]])
            r_k = np.append(r_k, 0.0)
        ext = _extreme_x(a_k, r_k)
        if ext is None:
            return None, k
        lo[k], hi[k] = max(ext[0], 0.0), max(ext[1], 0.0)
    b = np.zeros(n + 1)
    u = np.zeros(n)
    for k in range(n):
        a_k = np.vstack([a_mat[k], [[2 * ds[k], 0.0], [-2 * ds[k], 0.0]]])
        r_k = np.concatenate([r_vec[k], [hi[k + 1] - b[k], b[k] - lo[k + 1]]])
        rng = _u_range(a_k, r_k, b[k])
        if rng is None:
            return None, k
        u[k] = rng[1]
        b[k + 1] = min(max(b[k] + 2 * ds[k] * u[k], lo[k + 1]), hi[k + 1])
        if fixed[k + 1]:
            b[k + 1] = 0.0
        u[k] = (b[k + 1] - b[k]) / (2 * ds[k])
    return b, u


def solve_reachability(model, task, limits, path: GeodesicPath, s, fixed, extra=None):
    """Minimum time along `path` on knots `s` (rest where `fixed`); (PathPlan, NlpOutcome)."""
    start = time.perf_counter()
    n = s.size - 1
    ds = np.diff(s)
    pk, pth = check_points(n, extra)
    coef = path_coefficients(model, task.camera_axis, path, s[pk] + pth * ds[pk])
    a_mat, r_vec = stage_polygons(coef, pk, pth, ds, limits, task, n)
    build = time.perf_counter() - start
    b, u = time_optimal(a_mat, r_vec, ds, fixed)
    elapsed = time.perf_counter() - start - build
    if b is None:
        return None, NlpOutcome(False, f"no profile from knot {u} on", 0, elapsed, build, np.nan)
    sq = np.sqrt(b)
    with np.errstate(divide="ignore"):
        dt = 2 * ds / (sq[:-1] + sq[1:])
    t = np.concatenate([[0.0], np.cumsum(dt)])
    plan = PathPlan(path, s, b, u, t)
    return plan, NlpOutcome(True, "reachability", 2 * n, elapsed, build, float(t[-1]))
