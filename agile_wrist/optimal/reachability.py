"""Minimum time along a fixed path by reachability (Pham & Pham 2018, TOPP-RA's method), on the
same transcription as the Ipopt path form of geodesic.py.

With b = s_dot^2 and s_ddot = u_k constant on interval k, b at a point (k, theta) of the
interval is (1 - theta) x + theta y in the knot values x = b_k, y = b_k+1, and
u_k = (y - x) / (2 ds_k). Every limit imposed there (the torque box |a u + B b + c| <= tau_max
at both ends of every interval and at refined points, the speed box w_hat^2 b <= w_max^2) is
then a half-plane in (x, y): stage k is a convex polygon

    P_k = {(x, y) : p x + q y <= r},   x, y >= 0.

Backward, the controllable sets K_k = [lo_k, hi_k] (the b_k from which the end, at rest, can
be reached within the limits) are the x-extent of P_k cut to y in K_k+1; forward, the largest
y in K_k+1 reachable from the chosen x is the greedy minimum-time step. Along y, the largest x
in P_k is the concave function X_max(y) = min over rows with p > 0 of (r - q y) / p (X_min
likewise convex), so its maximum over an interval of y is at the clipped maximiser. Each
stage's LP then needs only its polygon's y-extent and the y where X_max peaks and X_min dips:
computed for all stages at once from pairs of rows (numpy, no general LP solver), which
leaves the passes a clip and one envelope evaluation per stage. The result is exact for the
transcription: TOPP-RA with its interpolation discretisation (the same rows) agrees to 1e-9.

The torque-speed envelope is not linear in b (it involves sqrt(b)): those tasks stay with
Ipopt.
"""

from __future__ import annotations

import time

import numpy as np

from ..model import LimitSet
from ..motion import GeodesicPath, PathPlan
from .nlp import NlpOutcome, check_points
from .path_form import knot_times, path_coefficients

BIG = 1e12  # b <= BIG keeps every stage polygon bounded (far beyond any motion)
TOL = 1e-12  # relative slack of the cuts of the passes


def stage_rows(coef, pk, pth, ds, limits, task, n, fixed):
    """(p, q, r), each (n, m): the half-planes p x + q y <= r of every stage (rows 0 <= 1 where
    a stage has fewer), with x, y >= 0, x, y <= BIG, and x = 0 (y = 0) at a knot at rest."""
    motors = LimitSet.from_config(limits, task).motors
    inv = 1.0 / (2 * ds[pk])  # u = (y - x) / (2 ds)
    cx, cy, rhs = [], [], []
    for i, motor in enumerate(motors):
        if motor.torque is not None:
            a, bb, c, lim = coef["a"][:, i], coef["B"][:, i], coef["c"][:, i], motor.torque.limit
            px, py = bb * (1 - pth) - a * inv, bb * pth + a * inv
            cx += [px, -px]
            cy += [py, -py]
            rhs += [lim - c, lim + c]
        if motor.speed is not None:
            w2 = coef["w_hat"][:, i] ** 2
            cx.append(w2 * (1 - pth))
            cy.append(w2 * pth)
            rhs.append(np.full(pk.size, motor.speed.limit**2))
    cx, cy, rhs = (np.array(v).T if v else np.zeros((pk.size, 0)) for v in (cx, cy, rhs))
    width = cx.shape[1]
    order = np.argsort(pk, kind="stable")  # the points of each stage, in order
    per_stage = np.bincount(pk, minlength=n)
    rank = np.arange(pk.size) - np.repeat(np.cumsum(per_stage) - per_stage, per_stage)
    m = int(per_stage.max()) * width + 6
    p, q, r = np.zeros((n, m)), np.zeros((n, m)), np.ones((n, m))
    stage = pk[order][:, None]
    col = rank[:, None] * width + np.arange(width)
    p[stage, col], q[stage, col], r[stage, col] = cx[order], cy[order], rhs[order]
    box = slice(m - 6, m - 2)  # -x <= 0, -y <= 0, x <= BIG, y <= BIG
    p[:, box], q[:, box], r[:, box] = [-1, 0, 1, 0], [0, -1, 0, 1], [0, 0, BIG, BIG]
    p[:, m - 2], r[:, m - 2] = 1.0, np.where(fixed[:-1], 0.0, BIG)  # x <= 0 at rest
    q[:, m - 1], r[:, m - 1] = 1.0, np.where(fixed[1:], 0.0, BIG)  # y <= 0 at rest
    return p, q, r


def _envelope_peak(c, d):
    """argmax over y of min_i (c_i - d_i y), per stage (rows of c, d; absent lines have
    c = inf). The peak of a lower envelope of lines is where an increasing line (d < 0) meets
    a decreasing one (d > 0), at the pair whose crossing is lowest (each such pair bounds the
    envelope from above by its crossing value, and the active pair attains it); -inf or +inf
    where no line rises or none falls (the envelope then peaks at that end)."""
    rise = (d < 0) & np.isfinite(c)
    fall = (d > 0) & np.isfinite(c)
    ci, di = np.where(rise, c, 0.0)[:, :, None], np.where(rise, d, -1.0)[:, :, None]
    cj, dj = np.where(fall, c, 0.0)[:, None, :], np.where(fall, d, 1.0)[:, None, :]
    y = (ci - cj) / (di - dj)  # di - dj < 0 for every real pair
    value = np.where(rise[:, :, None] & fall[:, None, :], ci - di * y, np.inf)
    n = c.shape[0]
    flat = value.reshape(n, -1).argmin(axis=1)
    peak = y.reshape(n, -1)[np.arange(n), flat]
    peak = np.where(rise.any(axis=1), peak, -np.inf)
    return np.where(fall.any(axis=1), peak, np.inf)


def polygon_extents(up, down, p, q, r):
    """Per stage: (y_lo, y_hi) the polygon's extent in y, y_at_xmax and y_at_xmin where its
    largest and its smallest x are reached, and `empty` (the stage is infeasible).

    `up` = (c, d) are the rows x <= c - d y (p > 0), `down` those x >= c - d y (p < 0). The
    extent in y is where every lower bound on x stays below every upper bound, one linear
    condition in y per pair (up, down), with the rows in y alone (p = 0)."""
    (uc, ud), (dc, dd) = up, down
    e = ud[:, :, None] - dd[:, None, :]  # (c_up - c_down) - (d_up - d_down) y >= 0
    f = uc[:, :, None] - dc[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = f / e
        y_hi = np.min(np.where(e > 0, bound, np.inf), axis=(1, 2))
        y_lo = np.max(np.where(e < 0, bound, -np.inf), axis=(1, 2))
        broken = np.any((e == 0) & (f < 0), axis=(1, 2))
        only_y = p == 0
        y_hi = np.minimum(y_hi, np.min(np.where(only_y & (q > 0), r / q, np.inf), axis=1))
        y_lo = np.maximum(y_lo, np.max(np.where(only_y & (q < 0), r / q, -np.inf), axis=1))
        broken |= np.any(only_y & (q == 0) & (r < 0), axis=1)
        y_xmax = _envelope_peak(uc, ud)
        y_xmin = _envelope_peak(-dc, -dd)  # the peak of -max(down) is the dip of max(down)
    empty = broken | (y_lo > y_hi + TOL * (np.abs(y_hi) + 1.0))
    return y_lo, y_hi, y_xmax, y_xmin, empty


def time_optimal(p, q, r, ds):
    """(b (n+1,), u (n,)) of the minimum-time profile over the stage polygons (stage_rows), or
    (None, k): the first stage k from which no profile reaches the end at rest."""
    n = p.shape[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        # x <= c - d y on rows with p > 0 (up), x >= c - d y on rows with p < 0 (down),
        # y <= c - d x on rows with q > 0 (ahead), each (c, d) = (r, q) / p or (r, p) / q
        up = np.where(p > 0, r / p, np.inf), np.where(p > 0, q / p, 0.0)
        down = np.where(p < 0, r / p, -np.inf), np.where(p < 0, q / p, 0.0)
        ahead = np.where(q > 0, r / q, np.inf), np.where(q > 0, p / q, 0.0)
    y_lo, y_hi, y_xmax, y_xmin, empty = polygon_extents(up, down, p, q, r)
    (up_c, up_d), (dn_c, dn_d), (fw_c, fw_d) = up, down, ahead
    lo, hi = np.zeros(n + 1), np.zeros(n + 1)  # K_n = {0}: the end at rest
    for k in range(n - 1, -1, -1):
        a = max(lo[k + 1], y_lo[k])
        b = min(hi[k + 1], y_hi[k])
        if empty[k] or a > b + TOL * (abs(b) + 1.0):
            return None, k
        b = max(a, b)
        y = min(max(y_xmax[k], a), b)
        hi[k] = float(np.min(up_c[k] - up_d[k] * y))
        y = min(max(y_xmin[k], a), b)
        lo[k] = max(float(np.max(dn_c[k] - dn_d[k] * y)), 0.0)
        hi[k] = max(hi[k], lo[k])
    if lo[0] > TOL * (hi[0] + 1.0):
        return None, 0
    b = np.zeros(n + 1)
    for k in range(n):
        y = float(np.min(fw_c[k] - fw_d[k] * b[k]))
        b[k + 1] = min(max(y, lo[k + 1]), hi[k + 1])
    return b, np.diff(b) / (2 * ds)


def solve_reachability(
    model, task, limits, path: GeodesicPath, s, fixed, extra=None, compile_mode=None
):
    """Minimum time along `path` on knots `s` (rest where `fixed`); (PathPlan, NlpOutcome).
    `compile_mode` (config.CompileMode) selects the C build of the path coefficients."""
    start = time.perf_counter()
    n = s.size - 1
    ds = np.diff(s)
    pk, pth = check_points(n, extra)
    coef = path_coefficients(model, task.camera_axis, path, s[pk] + pth * ds[pk], compile_mode)
    p, q, r = stage_rows(coef, pk, pth, ds, limits, task, n, fixed)
    build = time.perf_counter() - start
    b, u = time_optimal(p, q, r, ds)
    elapsed = time.perf_counter() - start - build
    if b is None:
        return None, NlpOutcome(False, f"no profile from knot {u} on", 0, elapsed, build, np.nan)
    t = knot_times(b, ds)
    plan = PathPlan(path, s, b, u, t)
    return plan, NlpOutcome(True, "reachability", 2 * n, elapsed, build, float(t[-1]))
