"""Histories read at a glance: each is scaled to its data, the limit drawn where it falls in
range and stated in the panel where it does not, with a usage panel (|value| / limit in %)."""

from __future__ import annotations

import numpy as np
import pytest

from agile_wrist.render import DRAW_REACH, history_figure, limit_note


def panels(fig):
    axes = fig.axes
    return [(axes[2 * i], axes[2 * i + 1]) for i in range(3)]


def texts(ax):
    """What the panel states: its right-hand title and its text boxes."""
    return [x for x in [ax.get_title(loc="right")] if x] + [t.get_text() for t in ax.texts]


def dashed_levels(ax):
    return sorted(
        {round(float(line.get_ydata()[0]), 12) for line in ax.lines if line.get_linestyle() == "--"}
    )


def test_far_limit_is_stated_and_the_curve_fills_its_panel():
    t = np.linspace(0, 1, 201)
    y = np.column_stack([0.0072 * np.sin(2 * np.pi * t), 0.02 * t, -0.08 * t])
    limits = [0.09, 0.03, 0.05]
    fig = history_figure(t, y, limits, "N m", "motor", "test")
    (a, ua), (b, ub), (c, uc) = panels(fig)
    # A: 8 % used, far off the scale: stated, not drawn; the axis fits the data
    assert texts(a) == ["limit 0.09 N m, 8 % used"] and dashed_levels(a) == []
    lo, hi = a.get_ylim()
    assert hi == pytest.approx(1.12 * 0.0072) and lo == pytest.approx(-hi)
    # B: 0.02 against 0.03 is within reach: drawn, and the axis holds it
    assert texts(b) == [] and dashed_levels(b) == [-0.03, 0.03]
    assert b.get_ylim()[1] == pytest.approx(1.12 * 0.03)
    # C: over the limit (160 %): drawn, the axis holds the data
    assert dashed_levels(c) == [-0.05, 0.05] and c.get_ylim()[1] == pytest.approx(1.12 * 0.08)
    # usage panels: |value| / limit in %, with the 100 % line, and the scale holds both
    for i, (_, use) in enumerate(panels(fig)):
        (curve,) = [line for line in use.lines if line.get_linestyle() == "-"]
        assert np.allclose(curve.get_ydata(), 100 * np.abs(y[:, i]) / limits[i], rtol=1e-14)
        assert dashed_levels(use) == [100.0]
        assert use.get_ylim()[1] >= max(100, curve.get_ydata().max())
    assert uc.get_ylim()[1] == pytest.approx(1.05 * 160)


def test_the_reach_boundary_and_missing_limits():
    t = np.linspace(0, 1, 11)
    y = np.ones((11, 3))
    fig = history_figure(t, y, [DRAW_REACH * 0.999, DRAW_REACH * 1.001, None], "rad/s", "w", "x")
    (a, _), (b, _), (c, uc) = panels(fig)
    assert dashed_levels(a) and not texts(a)
    assert texts(b) == [limit_note(1.0, DRAW_REACH * 1.001, "rad/s")] and not dashed_levels(b)
    assert texts(uc) == ["no limit given"] and not texts(c)
    fig = history_figure(t, np.zeros((11, 3)), None, "N m", "m", "zero")
    assert panels(fig)[0][0].get_ylim() == (-1.0, 1.0)  # a flat zero still gets an axis


def test_the_scale_holds_a_command_drawn_beside_and_the_note_is_of_the_value():
    t = np.linspace(0, 1, 11)
    y, command = np.full((11, 3), 0.1), np.full((11, 3), 0.2)
    fig = history_figure(t, y, [10.0] * 3, "N m", "m", "x", extra=lambda ax, i: None, also=command)
    ax = panels(fig)[0][0]
    assert ax.get_ylim()[1] == pytest.approx(1.12 * 0.2)
    assert texts(ax) == ["limit 10 N m, 1 % used"]
