"""Planned motions, exact between the optimisation nodes, and their dense sampling.

Both kinds are piecewise: interval k runs from knot k to knot k+1, and a point inside it is
named by (k, theta), theta in [0, 1]. The optimisers constrain such points and the dense
re-check samples them, so a violation found by the check is a point the refinement can add.

- PiecewiseQuadratic (free path): constant ddalpha on each interval, theta a time fraction.
- PathPlan (geodesic path): constant s_ddot on each interval of the path coordinate s,
  theta a fraction of s; the Euler angles follow alpha(s) exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model import axis_angle_matrix, matrix_to_euler, matrix_to_rotvec


def dense_fractions(n_intervals: int, factor: int) -> tuple[np.ndarray, np.ndarray]:
    """(k, theta) of `factor` points per interval (theta = j / factor) and the final knot."""
    k = np.repeat(np.arange(n_intervals), factor)
    theta = np.tile(np.arange(factor) / factor, n_intervals)
    return np.append(k, n_intervals - 1), np.append(theta, 1.0)


@dataclass(frozen=True)
class PiecewiseQuadratic:
    """Euler angles with constant second derivative u[k] on [t[k], t[k+1]] (exact)."""

    t: np.ndarray  # (N+1,)
    alpha: np.ndarray  # (N+1, 3)
    dalpha: np.ndarray  # (N+1, 3)
    u: np.ndarray  # (N, 3)

    @property
    def n_intervals(self) -> int:
        return self.u.shape[0]

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def at(self, k, theta):
        """t, alpha, dalpha, ddalpha at points (k, theta) (theta a fraction of the interval)."""
        k = np.asarray(k, int)
        h = (self.t[k + 1] - self.t[k])[:, None]
        tau = np.asarray(theta, float)[:, None] * h
        u = self.u[k]
        alpha = self.alpha[k] + self.dalpha[k] * tau + 0.5 * u * tau**2
        return self.t[k] + tau[:, 0], alpha, self.dalpha[k] + u * tau, u

    def at_times(self, times):
        """The motion at arbitrary times (right-continuous ddalpha)."""
        times = np.clip(np.asarray(times, float), self.t[0], self.t[-1])
        k = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, self.n_intervals - 1)
        theta = (times - self.t[k]) / (self.t[k + 1] - self.t[k])
        return self.at(k, theta)

    def accelerations_at(self, times) -> np.ndarray:
        """ddalpha at arbitrary times, (n, 3): at_times' last output, alone. The same
        intervals without clipping the times first (a time before the first knot or past the
        last lands in the first or the last interval either way), and np.minimum and
        np.maximum for np.clip, which costs 5 us a call (the tracker's guess, every re-plan)."""
        k = np.searchsorted(self.t, np.asarray(times, float), side="right") - 1
        return self.u[np.minimum(np.maximum(k, 0), self.n_intervals - 1)]


class GeodesicPath:
    """Piecewise geodesic through full orientations: on segment j, with local s in [0, 1],
    Q(s) = Rot(n_j, s angle_j) Q_j (Q = a^T active), the shortest rotation from one
    orientation to the next. The global path coordinate runs from 0 to the number of segments.
    Euler angles and their first two s-derivatives come from CasADi (exact)."""

    def __init__(self, orientations: list[np.ndarray]):
        self.orientations = [np.asarray(a, float) for a in orientations]
        self.segments = []
        s = ca.SX.sym("s")
        self._functions = []
        for a0, a1 in zip(self.orientations[:-1], self.orientations[1:], strict=True):
            q0, q1 = a0.T, a1.T
            rotvec = matrix_to_rotvec(q1 @ q0.T)
            angle = float(np.linalg.norm(rotvec))
            axis = rotvec / angle if angle > 0 else np.array([0.0, 0.0, 1.0])
            self.segments.append((axis, angle))
            q = axis_angle_matrix(axis, s * angle) @ ca.DM(q0)
            alpha = matrix_to_euler(q.T)
            d1 = ca.jacobian(alpha, s)
            d2 = ca.jacobian(d1, s)
            self._functions.append(ca.Function("geodesic_euler", [s], [alpha, d1, d2]))

    @property
    def n_segments(self) -> int:
        return len(self.segments)

    @property
    def angles(self) -> np.ndarray:
        return np.array([angle for _, angle in self.segments])

    def euler(self, s_global):
        """alpha(s), dalpha/ds, d2alpha/ds2 at global path coordinates, each (P, 3)."""
        s_global = np.atleast_1d(np.asarray(s_global, float))
        seg = np.clip(np.floor(s_global).astype(int), 0, self.n_segments - 1)
        out = [np.zeros((s_global.size, 3)) for _ in range(3)]
        for j, f in enumerate(self._functions):
            idx = np.flatnonzero(seg == j)
            if idx.size == 0:
                continue
            vals = f.map(idx.size)(s_global[idx][None, :] - j)
            for o, v in zip(out, vals, strict=True):
                o[idx] = np.asarray(v, float).T
        return out


@dataclass(frozen=True)
class PathPlan:
    """A timing of a GeodesicPath: knots s[k], b[k] = s_dot^2 there, s_ddot = u[k] on
    interval k (so b is linear in s on each interval), knot times t[k]."""

    path: GeodesicPath
    s: np.ndarray  # (N+1,)
    b: np.ndarray  # (N+1,)
    u: np.ndarray  # (N,)
    t: np.ndarray  # (N+1,)

    @property
    def n_intervals(self) -> int:
        return self.u.size

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def at(self, k, theta):
        """t, alpha, dalpha, ddalpha at points (k, theta), theta a fraction of the interval in s."""
        k = np.asarray(k, int)
        theta = np.asarray(theta, float)
        ds = self.s[k + 1] - self.s[k]
        s = self.s[k] + theta * ds
        b = np.maximum(self.b[k] + 2 * self.u[k] * theta * ds, 0.0)
        sd0, sd = np.sqrt(np.maximum(self.b[k], 0.0)), np.sqrt(b)
        # time since the knot: (sd - sd0) / u, or distance / speed where u = 0
        with np.errstate(divide="ignore", invalid="ignore"):
            dt = np.where(
                np.abs(self.u[k]) > 1e-300,
                (sd - sd0) / self.u[k],
                theta * ds / np.maximum(sd0, 1e-300),
            )
        dt = np.where(theta == 0, 0.0, dt)
        alpha, d1, d2 = self.path.euler(s)
        dalpha = d1 * sd[:, None]
        ddalpha = d1 * self.u[k][:, None] + d2 * b[:, None]
        return self.t[k] + dt, alpha, dalpha, ddalpha

    def at_times(self, times):
        """The motion at arbitrary times: on interval k, s = s_k + sqrt(b_k) tau + u_k tau^2 / 2
        with tau the time since knot k, so theta follows exactly."""
        times = np.clip(np.asarray(times, float), self.t[0], self.t[-1])
        k = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, self.n_intervals - 1)
        tau = times - self.t[k]
        ds = self.s[k + 1] - self.s[k]
        theta = (np.sqrt(np.maximum(self.b[k], 0.0)) * tau + 0.5 * self.u[k] * tau**2) / ds
        return self.at(k, np.clip(theta, 0.0, 1.0))
