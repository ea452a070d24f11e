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


# -- the pictures show the failure (issue: what a user sees) ---------------------------------


@pytest.fixture(scope="module")
def paper_report():
    """The committed report config: motor C fails only its RMS rating."""
    from agile_wrist.config import load_config
    from agile_wrist.usecases import report

    return report.run(load_config("configs/staicu_report.yaml")).data


def test_the_report_draws_the_failing_rms_check_where_it_fails(paper_report):
    from agile_wrist.render.report_figures import report_figures

    figs = dict(report_figures(paper_report))
    c = paper_report.motors[2]
    assert c.rms_exceeded and not any(m.rms_exceeded for m in paper_report.motors[:2])
    left_c = panels(figs["Motor torque histories"])[2][0]
    said = left_c.get_title(loc="left")
    assert "> continuous rating" in said and f"{c.rms_torque:.4g}" in said
    dotted = {
        round(abs(float(ln.get_ydata()[0])), 12) for ln in left_c.lines if ln.get_linestyle() == ":"
    }
    assert dotted == {round(c.rms_torque, 12)}
    for left, _ in panels(figs["Motor torque histories"])[:2]:
        said = left.get_title(loc="left")
        assert ">" not in said and "% of the rating" in said
    # the margin timeline goes below 0 for motor C's RMS, and only there
    ax = figs["Margin timeline"].axes[0]
    below = [ln.get_label() for ln in ax.lines if np.min(ln.get_ydata()) < 0]
    assert below == ["motor C RMS torque (whole motion)"]
    assert ax.get_ylim()[0] < 100 * (1 - c.rms_torque / c.rated_torque)


def test_the_torque_speed_plane_is_scaled_to_the_operating_points(paper_report):
    from agile_wrist.render.report_figures import report_figures

    fig = dict(report_figures(paper_report))["Torque-speed plane"]
    for ax, m in zip(fig.axes, paper_report.motors, strict=True):
        top = float(np.abs(m.speed).max())
        assert top < ax.get_xlim()[1] <= 1.3 * top  # 3-6 rad/s, not 0-1200
        assert "max speed" in " ".join(t.get_text() for t in ax.texts)  # off the plot, named


def test_sweep_axes_have_units_and_a_flat_front_is_no_trade_off(tmp_path):
    import matplotlib.pyplot as plt

    from agile_wrist.config import Plot
    from agile_wrist.render.maps import _scatter, axis_label

    assert axis_label("robot.beta_deg") == "robot.beta_deg [deg]"
    assert axis_label("robot.payload.mass") == "robot.payload.mass [kg]"
    assert axis_label("peak_torque_max") == "peak_torque_max [N m]"
    assert axis_label("duration") == "duration [s]"
    rows = [
        {"case_id": 0, "status": "ok", "duration": 0.086, "peak_torque_max": 0.4990},
        {"case_id": 3, "status": "ok", "duration": 0.0822, "peak_torque_max": 0.4994},
        {"case_id": 5, "status": "ok", "duration": 0.089, "peak_torque_max": 0.4990},
    ]
    plot = Plot(x="duration", y="peak_torque_max")
    fig, ax = plt.subplots()
    _scatter(ax, rows, plot, rows[:2])
    assert "no trade-off" in ax.get_title()
    marked = [ln for ln in ax.lines if ln.get_label() == "best case"]
    assert len(marked) == 1 and list(marked[0].get_xdata()) == [0.0822]
    fig, ax = plt.subplots()
    real = [dict(rows[0], peak_torque_max=0.30), rows[1]]  # 25 % apart: a trade-off
    _scatter(ax, real, plot, real)
    assert "no trade-off" not in ax.get_title()
    assert [ln.get_label() for ln in ax.lines if ln.get_label() == "Pareto front"]


def test_a_sweep_heatmap_shows_missing_cells_and_no_scale_for_one_value():
    import matplotlib.pyplot as plt

    from agile_wrist.config import Plot
    from agile_wrist.render.maps import _heatmap

    rows = [
        {"case_id": i, "status": "ok" if i != 4 else "infeasible", "a": a, "b": b, "feasible": 1.0}
        for i, (a, b) in enumerate((a, b) for b in (1.0, 2.0, 3.0) for a in (10.0, 20.0, 30.0))
    ]
    fig, ax = plt.subplots()
    _heatmap(
        ax,
        fig,
        rows,
        [r for r in rows if r["status"] == "ok"],
        Plot(x="a", y="b", value="feasible"),
    )
    assert len(fig.axes) == 1  # no colour bar stretched over one value
    assert "= 1 in every cell" in ax.get_title()
    missing = [t for t in ax.texts if t.get_text() == "-"]
    assert len(missing) == 1 and missing[0].get_position() == (1, 1)
    assert missing[0].get_color() == "k"  # readable on the grey of a missing cell


def test_workspace_colour_scale_ignores_spikes_and_keeps_the_limit_in_view():
    from agile_wrist.render.maps import _colour_top

    rng = np.random.default_rng(1)
    values = np.abs(rng.normal(0.3, 0.2, 1000))
    values[:5] = 28.0  # a few poses near a singularity
    top, clipped = _colour_top(values, (0.5, "torque limit"))
    assert clipped and 0.75 <= top < 3.0
    top, clipped = _colour_top(np.linspace(0, 1, 100), None)
    assert not clipped and top == 1.0


def test_the_narrow_usage_panels_take_few_time_ticks():
    """Shared with the wide history, the usage panel's time labels ran into each other."""
    t = np.linspace(0, 2.0, 401)
    fig = history_figure(t, np.column_stack([np.sin(t)] * 3), [1.0] * 3, "N m", "m", "")
    history, usage = panels(fig)[2]
    shown = [x for x in usage.get_xticks() if 0 <= x <= 2.0]
    assert 2 <= len(shown) <= 5 < len([x for x in history.get_xticks() if 0 <= x <= 2.0])
    assert usage.get_xlim() == history.get_xlim()
