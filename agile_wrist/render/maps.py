"""Maps: the workspace over tilt, azimuth and roll; a sweep's heatmaps and scatters."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..tools import MapQuantity, PointKind, WorkspaceMap
from .common import plt, save


def plot_workspace(ws: WorkspaceMap, quantity: MapQuantity, path: Path, name: str = "") -> None:
    """A polar map (radius: tilt of the camera axis [deg], angle: its azimuth) per roll."""
    values = ws.values(quantity)
    label = quantity.label
    title = f"{quantity.title} - {name}" if name else quantity.title
    n = ws.roll.size
    fig, axes = plt.subplots(
        1,
        n,
        subplot_kw={"projection": "polar"},
        figsize=(4.2 * n, 4.4),
        constrained_layout=True,
        squeeze=False,
    )
    az = np.append(ws.azimuth, ws.azimuth[0] + 2 * np.pi)
    tilt = np.degrees(ws.tilt)
    vmax = float(np.nanmax(values)) if np.isfinite(np.nanmax(values)) else 1.0
    mesh = None
    for i, ax in enumerate(axes[0]):
        grid = np.where(ws.reachable[i], values[i], np.nan)
        grid = np.concatenate([grid, grid[:, :1]], axis=1)
        mesh = ax.pcolormesh(az, tilt, grid, shading="gouraud", cmap="viridis", vmin=0, vmax=vmax)
        kind = ws.kind()[i]
        for point, marker in (
            (PointKind.SERIAL, "x"),
            (PointKind.PARALLEL, "+"),
            (PointKind.UNREACHABLE, "."),
        ):
            jj, kk = np.nonzero(kind == point.value)
            if jj.size:
                ax.plot(
                    ws.azimuth[kk],
                    tilt[jj],
                    marker,
                    color="tab:red",
                    ms=4,
                    ls="",
                    label=point.value,
                )
        ax.set_title(f"roll {np.degrees(ws.roll[i]):+.0f} deg", fontsize=10)
        ax.set_rlabel_position(135)
    handles, labels = axes[0][0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="lower left", fontsize=8)
    fig.colorbar(mesh, ax=axes[0].tolist(), shrink=0.8, label=label)
    fig.suptitle(title)
    save(fig, path)


def plot_sweep(rows, plot, front, path: Path) -> None:
    """A heatmap of plot.value over the grid of plot.x and plot.y (the mean over the cases of
    each cell, ok cases only), or a scatter of plot.y over plot.x with its Pareto front."""
    ok = [r for r in rows if r["status"] == "ok"]
    fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
    if plot.value is not None:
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
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
        for j in range(len(ys)):
            for i in range(len(xs)):
                text = "-" if np.isnan(grid[j, i]) else f"{grid[j, i]:.4g}"
                ax.text(i, j, text, ha="center", va="center", fontsize=8, color="w")
        ax.set_xticks(range(len(xs)), [f"{x:g}" if isinstance(x, float) else str(x) for x in xs])
        ax.set_yticks(range(len(ys)), [f"{y:g}" if isinstance(y, float) else str(y) for y in ys])
        fig.colorbar(image, ax=ax, label=plot.value)
        ax.set_title(f"{plot.value} over {plot.x} and {plot.y} (-: no ok case)")
    else:
        points = [
            (r[plot.x], r[plot.y])
            for r in ok
            if r.get(plot.x) is not None and r.get(plot.y) is not None
        ]
        if points:
            px, py = np.array(points, dtype=float).T
            ax.plot(px, py, "o", ms=4, color="tab:blue", alpha=0.6, label="cases")
        if front:
            fx = [r[plot.x] for r in front]
            fy = [r[plot.y] for r in front]
            ax.plot(fx, fy, "s-", ms=6, color="tab:red", lw=1.2, label="Pareto front")
            for r in front:
                ax.annotate(
                    str(r["case_id"]),
                    (r[plot.x], r[plot.y]),
                    fontsize=7,
                    xytext=(3, 3),
                    textcoords="offset points",
                )
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"{plot.y} over {plot.x} (both minimised on the front)")
    ax.set_xlabel(plot.x)
    ax.set_ylabel(plot.y)
    save(fig, path)
