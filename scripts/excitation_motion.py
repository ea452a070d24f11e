"""Write a periodic excitation motion for `agile-wrist identify` examples: per Euler angle a
finite Fourier series (Swevers et al.) of `--harmonics` harmonics of 1 / `--period` with
random coefficients (seeded), its amplitude falling as 1 / k, the motion starting at rest at
home. It is a hand-made stand-in: the optimised excitation (optimize with task.objective:
excitation) is not in this version.

    python scripts/excitation_motion.py --seed 1 --out configs/excitation_held_out.csv
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from agile_wrist.motion import csv_text
from agile_wrist.publish import atomic_write_text


def fourier_motion(
    seed: int,
    duration: float,
    period: float,
    harmonics: int,
    amplitude: float,
    rate: float = 1000.0,
) -> tuple[list[str], np.ndarray]:
    """(columns, rows) of t, alpha1..3, dalpha1..3, ddalpha1..3 [rad]."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration * rate)) + 1) / rate
    a, v, acc = (np.zeros((t.size, 3)) for _ in range(3))
    for j in range(3):
        for k in range(1, harmonics + 1):
            c, s = rng.normal(scale=amplitude / k, size=2) / 3
            w = 2 * np.pi * k / period
            a[:, j] += c * np.sin(w * t) + s * (np.cos(w * t) - 1)
            v[:, j] += c * w * np.cos(w * t) - s * w * np.sin(w * t)
            acc[:, j] += -c * w**2 * np.sin(w * t) - s * w**2 * np.cos(w * t)
    cols = ["t"] + [f"{n}{i}" for n in ("alpha", "dalpha", "ddalpha") for i in (1, 2, 3)]
    return cols, np.column_stack([t, a, v, acc])


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=5.0, help="[s]")
    parser.add_argument("--period", type=float, default=5.0, help="base period [s]")
    parser.add_argument("--harmonics", type=int, default=5)
    parser.add_argument("--amplitude", type=float, default=0.25, help="[rad], first harmonic")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    cols, rows = fourier_motion(
        args.seed, args.duration, args.period, args.harmonics, args.amplitude
    )
    atomic_write_text(args.out, csv_text(cols, rows))
    print(f"wrote {args.out}: {rows.shape[0]} rows")
