"""What every figure shares: the Agg backend, the legs' colours, saving through a temporary
file, the limit note of a history scaled to its data."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ..publish import atomic_file  # noqa: E402

COLOURS = {"A": "tab:blue", "B": "tab:orange", "C": "tab:green"}


def save(fig, path: Path, dpi: int = 120) -> None:
    """Save through a temporary file and a rename (no half-written image)."""
    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=dpi)
    plt.close(fig)


# A limit far above the data would flatten the curve onto the axis: each history is scaled to
# its data, the limit drawn where it falls within DRAW_REACH x the peak, else stated in the panel.
DRAW_REACH = 1.5


def limit_note(peak: float, limit: float, unit: str) -> str:
    """What a panel says of a limit off its scale, e.g. 'limit 0.09 N m, 8 % used'."""
    return f"limit {limit:.3g} {unit}, {100 * peak / limit:.2g} % used"
