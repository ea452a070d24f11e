"""Maps: the workspace over tilt, azimuth and roll; a sweep's heatmaps and scatters."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..tools import MapQuantity, PointKind, WorkspaceMap
from .common import plt, save


def plot_workspace(
    ws: WorkspaceMap, quantity: MapQuantity, path: Path, name: str = "", level=None
) -> None:
    """A polar map (radius: tilt of the camera axis [deg], angle: its azimuth) per roll.
    `level` (value, what it is): the config's bound on the quantity, drawn as a red contour
    with the side that breaks it hatched (above it for the holding torque, below for the
    conditioning and serial measures). The colour scale ends at the 98th percentile where a
    few spikes would darken the rest (the colour bar then says so)."""
    values = ws.values(quantity)
    title = f"{quantity.title} - {name}" if name else quantity.title
    n = ws.roll.size
    fig, axes = plt.subplots(
        1,
        n,
        subplot_kw={"projection": "polar"},
        figsize=(4.2 * n, 4.6),
        constrained_layout=True,
        squeeze=False,
    )
    az = np.append(ws.azimuth, ws.azimuth[0] + 2 * np.pi)
    tilt = np.degrees(ws.tilt)
    vmax, clipped = _colour_top(values[ws.reachable], level)
    above = quantity is MapQuantity.STATIC_TORQUE  # which side of the level breaks it
    mesh, kinds = None, ws.kind()
    for i, ax in enumerate(axes[0]):
        grid = np.where(ws.reachable[i], values[i], np.nan)
        grid = np.concatenate([grid, grid[:, :1]], axis=1)
        mesh = ax.pcolormesh(az, tilt, grid, shading="gouraud", cmap="viridis", vmin=0, vmax=vmax)
        if level is not None and np.isfinite(grid).any():
            _mark_level(ax, az, tilt, grid, level[0], above)
        _mark_points(ax, ws, kinds[i], tilt)
        ax.set_title(f"roll {np.degrees(ws.roll[i]):+.0f} deg", fontsize=10)
        ax.set_rlabel_position(157.5)  # between the 135 and 180 deg labels
        ax.text(
            np.radians(157.5), 1.32 * tilt[-1], "tilt [deg]", ha="center", fontsize=8, color="0.3"
        )
    handles, labels = axes[0][0].get_legend_handles_labels()
    if level is not None:
        handles.append(plt.Line2D([], [], color="tab:red", lw=1.4))
        side = "above" if above else "below"
        labels.append(f"{level[1]}; hatched: {side}")
    if handles:
        fig.legend(handles, labels, loc="lower left", fontsize=8)
    bar = fig.colorbar(
        mesh,
        ax=axes[0].tolist(),
        shrink=0.8,
        label=quantity.label,
        extend="max" if clipped else "neither",
    )
    if clipped:
        bar.ax.set_title(f"max\n{np.nanmax(values):.3g}", fontsize=7)
    fig.suptitle(title)
    save(fig, path)


def _colour_top(values: np.ndarray, level) -> tuple[float, bool]:
    """The top of the colour scale and whether values lie above it: the largest value, or
    the 98th percentile (and at least 1.5x the level) where the largest is 3x more."""
    finite = values[np.isfinite(values)]
    if not finite.size:
        return 1.0, False
    top, p98 = float(finite.max()), float(np.percentile(finite, 98))
    if top <= 3 * p98 or p98 <= 0:
        return top if top > 0 else 1.0, False
    scale = max(p98, 1.5 * level[0]) if level is not None else p98
    return min(scale, top), scale < top


def _mark_level(ax, az, tilt, grid, value: float, above: bool) -> None:
    """The level as a red contour, the side that breaks it hatched."""
    filled = np.where(np.isfinite(grid), grid, np.nan)
    ax.contour(az, tilt, filled, levels=[value], colors="tab:red", linewidths=1.2)
    bands = [value, np.inf] if above else [-np.inf, value]
    ax.contourf(az, tilt, filled, levels=bands, colors="none", hatches=["////"])


def _mark_points(ax, ws: WorkspaceMap, kind, tilt) -> None:
    """Serial (x), parallel (+) singular and unreachable (.) points of one roll's map."""
    for point, marker in (
        (PointKind.SERIAL, "x"),
        (PointKind.PARALLEL, "+"),
        (PointKind.UNREACHABLE, "."),
    ):
        jj, kk = np.nonzero(kind == point.value)
        if jj.size:
            ax.plot(
                ws.azimuth[kk], tilt[jj], marker, color="tab:red", ms=4, ls="", label=point.value
            )


# the units of the sweep's metrics (config/sweep.py METRICS) and of the keys it varies
_UNITS = {
    "objective": "",
    "duration": "s",
    "solve_time_s": "s",
    "wall_s": "s",
    "iterations": "",
    "min_margin": "inverse condition number",
    "feasible": "1 = feasible",
    "singular_share": "share",
    "reachable_share": "share",
}
TRADE_OFF = 0.005  # a front whose objectives vary by less (relative) is no trade-off


def axis_label(name: str) -> str:
    """A sweep column with its unit: from the metric table, or from the key's own name."""
    unit = _UNITS.get(name)
    if unit is None:
        tail = name.rsplit(".", 1)[-1]
        if tail.endswith("_deg"):
            unit = "deg"
        elif tail.startswith(("peak_torque", "rms_torque", "stall_torque", "torque")):
            unit = "N m"
        elif tail.startswith("margin"):
            unit = "% of the limit"
        elif tail.startswith("conditioning"):
            unit = "inverse condition number"
        elif tail in ("mass",):
            unit = "kg"
        elif tail in ("radius", "com"):
            unit = "m"
        elif tail in ("speed", "max_speed", "no_load_speed"):
            unit = "rad/s"
        else:
            unit = ""
    return f"{name} [{unit}]" if unit else name


def _heatmap(ax, fig, rows, ok, plot) -> None:
    """The mean of plot.value per grid cell; a cell without an ok case is grey with "-"; a
    grid of one value says so instead of stretching a colour bar over nothing."""
    xs = sorted({r[plot.x] for r in rows})
    ys = sorted({r[plot.y] for r in rows})
    grid = np.full((len(ys), len(xs)), np.nan)
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            vals = [
                r[plot.value]
                for r in ok
                if r[plot.x] == x and r[plot.y] == y and r.get(plot.value) is not None
            ]
            if vals:
                grid[j, i] = float(np.mean(vals))
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.85")
    finite = grid[np.isfinite(grid)]
    constant = finite.size > 0 and float(finite.min()) == float(finite.max())
    norm = None
    if constant:  # one colour, and no scale pretending to a range
        v = float(finite[0])
        norm = plt.Normalize(v - 1.0, v + 1.0) if v == 0 else plt.Normalize(0.0, 2.0 * v)
    image = ax.imshow(
        np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap=cmap, norm=norm
    )
    for j in range(len(ys)):
        for i in range(len(xs)):
            missing = np.isnan(grid[j, i])
            text = "-" if missing else f"{grid[j, i]:.4g}"
            ax.text(i, j, text, ha="center", va="center", fontsize=8, color="k" if missing else "w")
    ax.set_xticks(range(len(xs)), [f"{x:g}" if isinstance(x, float) else str(x) for x in xs])
    ax.set_yticks(range(len(ys)), [f"{y:g}" if isinstance(y, float) else str(y) for y in ys])
    if constant:
        title = f"{plot.value} = {finite[0]:.4g} in every cell with an ok case (-: none)"
    else:
        fig.colorbar(image, ax=ax, label=axis_label(plot.value))
        title = f"{plot.value} over {plot.x} and {plot.y} (-: no ok case)"
    ax.set_title(title, fontsize=10)


def _spread(values) -> float:
    """max - min relative to the largest magnitude (0 for one value)."""
    values = np.asarray(values, float)
    scale = float(np.max(np.abs(values))) if values.size else 0.0
    return float(np.ptp(values)) / scale if scale > 0 else 0.0


def _scatter(ax, ok, plot, front) -> None:
    """The ok cases of plot.y over plot.x, with their Pareto front where it is a trade-off:
    where one objective varies along it by less than TRADE_OFF (a solver's back-off, not a
    design choice), the best case is marked instead and the title says so."""
    points = [
        (r[plot.x], r[plot.y])
        for r in ok
        if r.get(plot.x) is not None and r.get(plot.y) is not None
    ]
    if points:
        px, py = np.array(points, dtype=float).T
        ax.plot(px, py, "o", ms=4, color="tab:blue", alpha=0.6, label="cases")
    title = f"{plot.y} over {plot.x} (both minimised on the front)"
    if front and len(front) > 1:
        fx = [r[plot.x] for r in front]
        fy = [r[plot.y] for r in front]
        flat = [n for n, v in ((plot.x, fx), (plot.y, fy)) if _spread(v) < TRADE_OFF]
        if flat:
            spread = 100 * max(_spread(fx if flat[0] == plot.x else fy), 0.0)
            title = (
                f"{plot.y} over {plot.x}\nno trade-off: {flat[0]} varies by {spread:.2g} % "
                "along the front"
            )
            front = [min(front, key=lambda r: r[plot.y if flat[0] == plot.x else plot.x])]
    if front:
        fx = [r[plot.x] for r in front]
        fy = [r[plot.y] for r in front]
        label = "Pareto front" if len(front) > 1 else "best case"
        ax.plot(fx, fy, "s-", ms=6, color="tab:red", lw=1.2, label=label)
        for r in front:
            ax.annotate(
                f"case {r['case_id']}",
                (r[plot.x], r[plot.y]),
                fontsize=7,
                xytext=(3, 3),
                textcoords="offset points",
            )
    ax.grid(alpha=0.3)
    if points or front:
        ax.legend(fontsize=8, loc="best")
    ax.set_title(title, fontsize=10)


def plot_sweep(rows, plot, front, path: Path) -> None:
    """A heatmap of plot.value over the grid of plot.x and plot.y (the mean over the cases of
    each cell, ok cases only), or a scatter of plot.y over plot.x with its Pareto front."""
    ok = [r for r in rows if r["status"] == "ok"]
    fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
    if plot.value is not None:
        _heatmap(ax, fig, rows, ok, plot)
    else:
        _scatter(ax, ok, plot, front)
    ax.set_xlabel(axis_label(plot.x))
    ax.set_ylabel(axis_label(plot.y))
    save(fig, path)
