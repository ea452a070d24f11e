"""The figures of a feasibility report, as PNG for the HTML page or as a PDF."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..publish import atomic_file
from .common import COLOURS, plt
from .histories import history_figure


def _png(fig) -> bytes:
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def _shade_violations(ax, violations):
    for v in violations:
        ax.axvspan(v.t_start, v.t_end, color="tab:red", alpha=0.15, lw=0)


def _torque_marks(ax, m) -> None:
    """On a motor's torque history: its RMS (dotted) and, where it is on the scale, its
    continuous rating (dash-dot); an RMS above the rating is said in red in the panel."""
    if m.rms_torque > 0:
        for sign in (1, -1):
            ax.axhline(sign * m.rms_torque, color=COLOURS[m.name], ls=":", lw=1.2)
    rated = m.rated_torque
    if rated is not None and rated <= max(m.peak_torque, m.torque_limit or 0.0):
        for sign in (1, -1):
            ax.axhline(sign * rated, color="tab:orange", ls="-.", lw=1.1)
    if m.rms_exceeded:
        text = f"RMS {m.rms_torque:.4g} N m > continuous rating {rated:.4g} N m"
        colour = "tab:red"
    elif rated is not None:
        text = f"RMS {m.rms_torque:.4g} N m, {100 * m.rms_torque / rated:.3g} % of the rating"
        colour = "0.25"
    else:
        text = f"RMS {m.rms_torque:.4g} N m (no continuous rating)"
        colour = "0.25"
    ax.set_title(text, loc="left", fontsize=8, color=colour)  # above the panel: hides nothing


def _history_figures(data) -> list[tuple[str, object]]:
    figs = []
    for what, attr, limit_attr, unit in (
        ("torque", "torque", "torque_limit", "N m"),
        ("speed", "speed", "speed_limit", "rad/s"),
    ):

        def marks(ax, i, what=what):
            m = data.motors[i]
            _shade_violations(
                ax, [v for v in m.violations if (what == "torque") == (v.limit != "speed")]
            )
            if what == "torque":
                _torque_marks(ax, m)

        title = f"Motor {what} (green band: within the limit; red: where a limit breaks)"
        if what == "torque":
            title = (
                "Motor torque (green: within the peak limit; red: a limit broken; "
                "dotted: RMS; dash-dot: continuous rating)"
            )
        fig = history_figure(
            data.t,
            np.column_stack([getattr(m, attr) for m in data.motors]),
            [getattr(m, limit_attr) for m in data.motors],
            unit,
            "motor",
            title,
            extra=marks,
        )
        figs.append((f"Motor {what} histories", fig))
    return figs


def _plane_limits(m) -> tuple[float, float]:
    """The torque-speed panel's extent: the operating points with room, and a limit or the
    envelope only where it is near them (within 3x); the others are named in the panel."""
    speed = float(np.abs(m.speed).max()) if m.speed.size else 0.0
    torque = float(np.abs(m.torque).max()) if m.torque.size else 0.0
    x_top, y_top = 1.25 * speed or 1.0, 1.25 * torque or 1.0
    for limit in (m.speed_limit, m.no_load_speed):
        if limit is not None and limit <= 3 * speed:
            x_top = max(x_top, 1.05 * limit)
    for limit in (m.torque_limit, m.stall_torque):
        if limit is not None and limit <= 3 * torque:
            y_top = max(y_top, 1.05 * limit)
    return x_top, y_top


def _plane_figure(data):
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.8), constrained_layout=True)
    for ax, m in zip(axes, data.motors, strict=True):
        ax.plot(np.abs(m.speed), np.abs(m.torque), ".", ms=2.5, color=COLOURS[m.name])
        x_top, y_top = _plane_limits(m)
        off = []
        if m.stall_torque is not None:
            ax.plot([0, m.no_load_speed], [m.stall_torque, 0], color="k", lw=1.2)
            if m.no_load_speed > x_top and m.stall_torque > y_top:
                off.append(f"envelope {m.stall_torque:.3g} N m / {m.no_load_speed:.4g} rad/s")
        if m.torque_limit is not None:
            ax.axhline(m.torque_limit, color="tab:red", ls="--", lw=1)
            if m.torque_limit > y_top:
                off.append(f"peak torque {m.torque_limit:.3g} N m")
        if m.speed_limit is not None:
            ax.axvline(m.speed_limit, color="tab:purple", ls="--", lw=1)
            if m.speed_limit > x_top:
                off.append(f"max speed {m.speed_limit:.4g} rad/s")
        if off:
            ax.text(
                0.98,
                0.97,
                "off the plot:\n" + "\n".join(off),
                transform=ax.transAxes,
                ha="right",
                va="top",
                fontsize=7.5,
                color="0.3",
            )
        ax.set_xlim(0, x_top)
        ax.set_ylim(0, y_top)
        ax.set_xlabel("|speed| [rad/s]")
        ax.set_ylabel("|torque| [N m]")
        ax.set_title(f"motor {m.name}")
        ax.grid(alpha=0.3)
    fig.suptitle(
        "Torque-speed plane: operating points; black: envelope; red dashed: peak torque; "
        "purple dashed: max speed",
        fontsize=9,
    )
    return fig


def _margin_figure(data):
    """Every limit's margin over time, and each rated motor's RMS margin over the whole
    motion (a constant, dashed): below 0 the check fails."""
    t = data.t
    fig, ax = plt.subplots(figsize=(9.5, 3.8), constrained_layout=True)
    colours = plt.cm.tab20(np.linspace(0, 1, 20))
    lowest = 0.0
    for i, series in enumerate(data.usage):
        margin = 100 * (1 - series.usage)
        lowest = min(lowest, float(margin.min()))
        ax.plot(t, margin, label=series.label, lw=1.2, color=colours[(2 * i) % 19])
    for m in data.motors:
        if m.rated_torque is not None and t.size:
            margin = 100 * (1 - m.rms_torque / m.rated_torque)
            lowest = min(lowest, margin)
            ax.plot(
                [t[0], t[-1]],
                [margin, margin],
                ls="--",
                lw=1.4,
                color=COLOURS[m.name],
                label=f"motor {m.name} RMS torque (whole motion)",
            )
    ax.axhline(0.0, color="tab:red", ls="--", lw=1)
    bottom = min(-10.0, 1.1 * lowest)
    ax.axhspan(bottom, 0.0, color="tab:red", alpha=0.06, lw=0)
    ax.set_ylim(bottom, 105)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("margin to the limit [%]")
    ax.grid(alpha=0.3)
    if data.usage or data.motors:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title("Margin timeline (below 0, shaded: a limit is broken)")
    return fig


def report_figures(data) -> list[tuple[str, object]]:
    """The report's figures (matplotlib Figures, not yet rendered), with their titles."""
    figs = _history_figures(data)
    figs.append(("Torque-speed plane", _plane_figure(data)))
    figs.append(("Margin timeline", _margin_figure(data)))
    return figs


def render_png(figs) -> list[tuple[str, bytes]]:
    return [(name, _png(fig)) for name, fig in figs]


def write_pdf(figs, path: Path) -> None:
    """All figures into one PDF (through a temporary file and a rename)."""
    from matplotlib.backends.backend_pdf import PdfPages

    with atomic_file(path) as tmp, PdfPages(tmp) as pdf:
        for _, fig in figs:
            pdf.savefig(fig)
