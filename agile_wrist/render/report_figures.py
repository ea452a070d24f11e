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


def report_figures(data) -> list[tuple[str, object]]:
    """The report's figures (matplotlib Figures, not yet rendered), with their titles."""
    t = data.t
    figs = []
    for what, attr, limit_attr, unit in (
        ("torque", "torque", "torque_limit", "N m"),
        ("speed", "speed", "speed_limit", "rad/s"),
    ):

        def shade(ax, i, what=what):
            m = data.motors[i]
            _shade_violations(
                ax, [v for v in m.violations if (what == "torque") == (v.limit != "speed")]
            )

        fig = history_figure(
            t,
            np.column_stack([getattr(m, attr) for m in data.motors]),
            [getattr(m, limit_attr) for m in data.motors],
            unit,
            "motor",
            f"Motor {what} (green band: within the limit; red: where a limit breaks)",
            extra=shade,
        )
        figs.append((f"Motor {what} histories", fig))

    fig, axes = plt.subplots(1, 3, figsize=(11, 3.8), constrained_layout=True)
    for ax, m in zip(axes, data.motors, strict=True):
        ax.plot(
            np.abs(m.speed),
            np.abs(m.torque),
            ".",
            ms=2.5,
            color=COLOURS[m.name],
            label="operating points",
        )
        if m.stall_torque is not None:
            ax.plot(
                [0, m.no_load_speed],
                [m.stall_torque, 0],
                color="k",
                lw=1.2,
                label="torque-speed envelope",
            )
        if m.torque_limit is not None:
            ax.axhline(m.torque_limit, color="tab:red", ls="--", lw=1, label="peak torque")
        if m.speed_limit is not None:
            ax.axvline(m.speed_limit, color="tab:purple", ls="--", lw=1, label="max speed")
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
        ax.set_xlabel("|speed| [rad/s]")
        ax.set_ylabel("|torque| [N m]")
        ax.set_title(f"motor {m.name}")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    figs.append(("Torque-speed plane", fig))

    fig, ax = plt.subplots(figsize=(9.5, 3.8), constrained_layout=True)
    colours = plt.cm.tab20(np.linspace(0, 1, 20))
    for i, series in enumerate(data.usage):
        ax.plot(
            t, 100 * (1 - series.usage), label=series.label, lw=1.2, color=colours[(2 * i) % 19]
        )
    ax.axhline(0.0, color="tab:red", ls="--", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("margin to the limit [%]")
    ax.grid(alpha=0.3)
    if data.usage:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title("Margin timeline (below 0: a limit is broken)")
    figs.append(("Margin timeline", fig))
    return figs


def render_png(figs) -> list[tuple[str, bytes]]:
    return [(name, _png(fig)) for name, fig in figs]


def write_pdf(figs, path: Path) -> None:
    """All figures into one PDF (through a temporary file and a rename)."""
    from matplotlib.backends.backend_pdf import PdfPages

    with atomic_file(path) as tmp, PdfPages(tmp) as pdf:
        for _, fig in figs:
            pdf.savefig(fig)
