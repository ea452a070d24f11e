"""Prescribed motions: eq. (3) derivatives, CSV tables, the spline against scipy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from agile_wrist import ConfigError
from agile_wrist.config import load_config
from agile_wrist.motion import cosine_law, read_motion_csv, sample_motion
from agile_wrist.motion.spline import cubic_spline


def test_eq3_cosine_law_derivatives_match_finite_differences():
    t = np.linspace(0.1, 2.9, 29)
    amp = np.radians([5, 10, 15])
    m = cosine_law(t, amp, 3.0)
    h = 1e-5
    up, down = cosine_law(t + h, amp, 3.0), cosine_law(t - h, amp, 3.0)
    assert np.abs((up.alpha - down.alpha) / (2 * h) - m.dalpha).max() < 1e-10
    assert np.abs((up.dalpha - down.dalpha) / (2 * h) - m.ddalpha).max() < 1e-9
    assert np.abs(cosine_law(np.array([0.0]), amp, 3.0).alpha).max() == 0


@pytest.mark.parametrize("n", [2, 3, 4, 7, 40])
def test_spline_matches_scipy_not_a_knot(n, rng):
    x = np.concatenate([[0.0], np.sort(rng.uniform(0.05, 3.0, n - 1))])
    y = rng.normal(size=(n, 3))
    xq = np.linspace(x[0], x[-1], 53)
    ref = CubicSpline(x, y)
    value, first, second = cubic_spline(x, y, xq)
    scale = max(1.0, np.abs(ref(xq, 2)).max())
    assert np.abs(value - ref(xq)).max() < 1e-12 * scale
    assert np.abs(first - ref(xq, 1)).max() < 1e-11 * scale
    assert np.abs(second - ref(xq, 2)).max() < 1e-10 * scale


def _table(tmp_path, rows, header="t,alpha1,alpha2,alpha3"):
    path = tmp_path / "motion.csv"
    path.write_text(
        header + "\n" + "\n".join(",".join(repr(float(x)) for x in r) for r in rows) + "\n"
    )
    return path


def test_table_motion_spline_reproduces_smooth_motion(tmp_path):
    t = np.linspace(0, 3, 151)
    m = cosine_law(t, np.radians([5, 10, 15]), 3.0)
    csv = _table(tmp_path, np.column_stack([t, m.alpha]))
    cfg = tmp_path / "c.yaml"
    cfg.write_text("robot: {}\nmotion: {law: table, file: motion.csv}\n")
    s = sample_motion(load_config(cfg).motion)
    assert np.array_equal(s.alpha, m.alpha) and np.array_equal(s.t, t)
    assert np.abs(s.dalpha - m.dalpha).max() < 1e-5
    # cubic-spline error in the second derivative: about h^2 max|alpha''''| / 12 = 1.7e-4
    assert np.abs(s.ddalpha[5:-5] - m.ddalpha[5:-5]).max() < 3e-4
    cfg.write_text("robot: {}\nmotion: {law: table, file: motion.csv, samples: 31}\n")
    s = sample_motion(load_config(cfg).motion)
    assert s.t.size == 31 and s.t[-1] == 3.0
    assert csv.exists()


def test_table_with_derivative_columns_is_used_as_is(tmp_path):
    t = np.linspace(0, 3, 11)
    m = cosine_law(t, np.radians([5, 10, 15]), 3.0)
    header = "t,alpha1,alpha2,alpha3,dalpha1,dalpha2,dalpha3,ddalpha1,ddalpha2,ddalpha3"
    _table(tmp_path, np.column_stack([t, m.alpha, m.dalpha, m.ddalpha]), header)
    table = read_motion_csv(tmp_path / "motion.csv")
    assert np.array_equal(table.dalpha, m.dalpha) and np.array_equal(table.ddalpha, m.ddalpha)


@pytest.mark.parametrize(
    "text, fragments",
    [
        ("t,alpha1,alpha2\n0,0,0\n1,0,0\n", ["missing column", "alpha3", "line 1"]),
        ("t,alpha1,alpha2,alpha3\n0,0,0,0\n1,0,nan,0\n", ["column alpha2", "line 3", "finite"]),
        ("t,alpha1,alpha2,alpha3\n0,0,0,0\n1,0,x,0\n", ["column alpha2", "line 3", "number"]),
        ("t,alpha1,alpha2,alpha3\n0,0,0,0\n1,0,0,0\n1,0,0,0\n", ["column t", "line 4", "increase"]),
        ("t,alpha1,alpha2,alpha3\n0,0,0,0\n", ["at least 2"]),
        ("t,alpha1,alpha2,alpha3\n0,0,0\n", ["line 2", "3 values"]),
        ("t,alpha1,alpha2,alpha3,dalpha1\n0,0,0,0,0\n1,0,0,0,0\n", ["dalpha2", "all of"]),
        ("", ["header"]),
    ],
)
def test_bad_tables_name_column_and_line(tmp_path, text, fragments):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        read_motion_csv(path)
    for fragment in fragments:
        assert fragment in str(info.value), str(info.value)


def test_a_plans_accelerations_alone_are_at_times_own():
    """PiecewiseQuadratic.accelerations_at (the tracker's shifted guess) gives at_times'
    ddalpha bit for bit: inside intervals, at every knot (right-continuous), before the
    start and past the end (held)."""
    from agile_wrist.motion import PiecewiseQuadratic

    rng = np.random.default_rng(2)
    n = 20
    t = 0.37 + 0.01 * np.arange(n + 1)
    plan = PiecewiseQuadratic(
        t, rng.normal(size=(n + 1, 3)), rng.normal(size=(n + 1, 3)), rng.normal(size=(n, 3))
    )
    times = np.concatenate([t, t[0] + rng.uniform(-0.05, 0.3, 200)])
    assert np.array_equal(plan.accelerations_at(times), plan.at_times(times)[3])
