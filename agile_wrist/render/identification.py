"""The figures of an identification: measured against predicted drive torques (the logs and
the held-out one), their residuals, and the base parameters against the prior."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..model import LEG_NAMES
from .common import COLOURS, plt, save


def plot_identification(result, folder: Path, title: str = "") -> None:
    """drive_fit.png (measured and predicted drive per motor, the prior's prediction on the
    held-out log where there is one), residuals.png, parameters.png."""
    folder = Path(folder)
    val = result.validation
    samples, predicted = result.fits[0]
    t, measured = samples.t, samples.drive
    held_out = bool(val)
    if held_out:
        t, measured, predicted = val["t"], val["measured"], val["identified"]
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True, constrained_layout=True)
    for i, (ax, leg) in enumerate(zip(axes, LEG_NAMES, strict=True)):
        ax.plot(t, measured[:, i], color="0.6", lw=0.8, label="measured")
        ax.plot(t, predicted[:, i], color=COLOURS[leg], lw=1.2, label="identified model")
        if held_out:
            ax.plot(t, val["prior"][:, i], color="tab:red", lw=0.8, ls="--", label="prior model")
            m = val["motors"][leg]
            ax.set_title(
                f"motor {leg}: held-out error {100 * m['error_rms_relative']:.3g} % RMS "
                f"(prior {100 * m['prior_error_rms_relative']:.3g} %)",
                fontsize=9,
            )
        ax.set_ylabel("drive [N m]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper right", ncols=3)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{title}: drive torques ({'held-out log' if held_out else 'the log'})")
    save(fig, folder / "drive_fit.png")

    fig, axes = plt.subplots(3, 1, figsize=(9, 6), sharex=True, constrained_layout=True)
    for i, (ax, leg) in enumerate(zip(axes, LEG_NAMES, strict=True)):
        r = predicted[:, i] - measured[:, i]
        ax.plot(t, r, color=COLOURS[leg], lw=0.6)
        ax.set_ylabel(f"{leg} [N m]")
        ax.set_title(f"residual RMS {np.sqrt(np.mean(r**2)):.3g} N m", fontsize=9)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{title}: residuals, identified minus measured")
    save(fig, folder / "residuals.png")

    beta, std = result.beta_ls, result.beta_std
    est, prior = result.beta(result.estimate), result.beta(result.prior)
    # each parameter against the larger of its estimate and its prior; error bars past the
    # axis (a parameter the log barely sees, near zero) are cut at its edge
    scale = np.maximum(np.abs(est), np.abs(prior))
    scale = np.where(scale > 0, scale, 1.0)
    k = np.arange(beta.size)
    fig, ax = plt.subplots(figsize=(9, max(4, 0.22 * beta.size)), constrained_layout=True)
    ax.errorbar(
        est / scale,
        k,
        xerr=2 * std / scale,
        fmt="o",
        color="tab:blue",
        ms=3,
        label="estimate (+-2 std)",
    )
    ax.plot(prior / scale, k, "x", color="tab:red", ms=5, label="prior (the config)")
    ax.axvline(0.0, color="0.7", lw=0.8)
    ax.set_xlim(-1.6, 1.6)
    ax.set_yticks(k, [n if len(n) < 48 else n[:45] + "..." for n in result.base.names], fontsize=6)
    ax.invert_yaxis()
    ax.set_xlabel("value / max(|estimate|, |prior|)")
    ax.grid(alpha=0.3, axis="x")
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(f"{title}: base parameters (condition number {result.condition_number:.3g})")
    save(fig, folder / "parameters.png")
