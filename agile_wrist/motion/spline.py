"""Not-a-knot cubic spline interpolation with first and second derivatives (numpy only).

The same end conditions as scipy.interpolate.CubicSpline's default, against which the tests
check it; written here so the runtime needs no scipy.
"""

from __future__ import annotations

import numpy as np


def _slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Knot slopes of the C2 cubic through (x, y) with not-a-knot ends; y has shape (n, m)."""
    n = x.size
    h = np.diff(x)
    d = np.diff(y, axis=0) / h[:, None]
    if n == 2:
        return np.repeat(d, 2, axis=0)
    if n == 3:  # not-a-knot on both ends with 3 points: the parabola through them
        a = np.array([[1.0, 1.0, 0.0], [h[1], 2 * (h[0] + h[1]), h[0]], [0.0, 1.0, 1.0]])
        b = np.vstack([2 * d[0], 3 * (h[1] * d[0] + h[0] * d[1]), 2 * d[1]])
        return np.linalg.solve(a, b)
    # Tridiagonal system for the slopes s_i: interior rows from C2 continuity,
    # end rows from third-derivative continuity at x_1 and x_{n-2} (scipy's formulation).
    lower = np.zeros(n)
    diag = np.zeros(n)
    upper = np.zeros(n)
    rhs = np.zeros_like(y, dtype=float)
    diag[1:-1] = 2 * (h[:-1] + h[1:])
    lower[1:-1] = h[1:]
    upper[1:-1] = h[:-1]
    rhs[1:-1] = 3 * (h[1:, None] * d[:-1] + h[:-1, None] * d[1:])
    diag[0], upper[0] = h[1], h[0] + h[1]
    rhs[0] = ((h[0] + 2 * upper[0]) * h[1] * d[0] + h[0] ** 2 * d[1]) / upper[0]
    diag[-1], lower[-1] = h[-2], h[-1] + h[-2]
    rhs[-1] = (h[-1] ** 2 * d[-2] + (2 * lower[-1] + h[-1]) * h[-2] * d[-1]) / lower[-1]
    # Thomas algorithm; row i reads lower[i] s[i-1] + diag[i] s[i] + upper[i] s[i+1] = rhs[i].
    c = np.zeros(n)
    r = np.zeros_like(rhs)
    c[0] = upper[0] / diag[0]
    r[0] = rhs[0] / diag[0]
    for i in range(1, n):
        m = diag[i] - lower[i] * c[i - 1]
        c[i] = upper[i] / m if i < n - 1 else 0.0
        r[i] = (rhs[i] - lower[i] * r[i - 1]) / m
    s = np.zeros_like(rhs)
    s[-1] = r[-1]
    for i in range(n - 2, -1, -1):
        s[i] = r[i] - c[i] * s[i + 1]
    return s


def cubic_spline(x, y, xq):
    """Value, first and second derivative at xq of the not-a-knot cubic spline through (x, y).

    x: (n,) strictly increasing; y: (n, m); xq: (q,) within [x[0], x[-1]].
    Returns three arrays of shape (q, m).
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    xq = np.asarray(xq, float)
    s = _slopes(x, y)
    i = np.clip(np.searchsorted(x, xq, side="right") - 1, 0, x.size - 2)
    h = (x[i + 1] - x[i])[:, None]
    u = ((xq - x[i]) / (x[i + 1] - x[i]))[:, None]
    return hermite(y[i], y[i + 1], s[i], s[i + 1], h, u)


def hermite(y0, y1, m0, m1, h, u):
    """The cubic with values y0, y1 and slopes m0, m1 at the ends of an interval of length h,
    at fractions u of it: value, first and second derivative."""
    h00, h10, h01, h11 = (
        2 * u**3 - 3 * u**2 + 1,
        u**3 - 2 * u**2 + u,
        -2 * u**3 + 3 * u**2,
        u**3 - u**2,
    )
    d00, d10, d01, d11 = 6 * u**2 - 6 * u, 3 * u**2 - 4 * u + 1, -6 * u**2 + 6 * u, 3 * u**2 - 2 * u
    e00, e10, e01, e11 = 12 * u - 6, 6 * u - 4, -12 * u + 6, 6 * u - 2
    value = h00 * y0 + h10 * h * m0 + h01 * y1 + h11 * h * m1
    first = (d00 * y0 + d10 * h * m0 + d01 * y1 + d11 * h * m1) / h
    second = (e00 * y0 + e10 * h * m0 + e01 * y1 + e11 * h * m1) / h**2
    return value, first, second
