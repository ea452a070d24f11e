#!/usr/bin/env python3
"""Benchmarks of agile-wrist; prints a table a reader can rerun: `python scripts/bench.py`.

Inverse dynamics of the whole closed chain (IK of the three legs, rates, accelerations,
torques) per sample, by each evaluation path the package offers; the median of several runs.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from pathlib import Path

import numpy as np

import agile_wrist
from agile_wrist.motion import cosine_law

ROOT = Path(__file__).resolve().parent.parent


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--config", default=str(ROOT / "configs" / "staicu_example.yaml"))
    parser.add_argument("--samples", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()

    start = time.perf_counter()
    model = agile_wrist.load(args.config)
    f = model.inverse_dynamics_function()
    build = time.perf_counter() - start
    n = args.samples
    m = cosine_law(np.linspace(0, 3, n), np.radians([5, 10, 15]), 3.0)
    a, da, dda = m.alpha.T.copy(), m.dalpha.T.copy(), m.ddalpha.T.copy()

    def single(k=200):
        for i in range(k):
            f(a[:, i], da[:, i], dda[:, i])

    batched = f.map(n)
    threaded = f.map(n, "thread", 2)
    full = model.kinematics_function().map(n)
    rows = [
        ("single call (Python loop, SX VM)", median_time(single, args.repeats) / 200),
        (f"Function.map({n}), serial", median_time(lambda: batched(a, da, dda), args.repeats) / n),
        (
            f"Function.map({n}), 2 threads",
            median_time(lambda: threaded(a, da, dda), args.repeats) / n,
        ),
        (
            "Model.evaluate (all outputs + checks)",
            median_time(lambda: model.evaluate(m.t, m.alpha, m.dalpha, m.ddalpha), args.repeats)
            / n,
        ),
        (
            "kinematics Function (all outputs), map",
            median_time(lambda: full(a, da, dda), args.repeats) / n,
        ),
    ]
    cpu = platform.processor() or platform.machine()
    print(
        f"agile-wrist {agile_wrist.__version__} bench - {cpu}, Python "
        f"{platform.python_version()}, {n} samples, median of {args.repeats}"
    )
    print(
        f"graph build + Function creation: {build * 1e3:.1f} ms; "
        f"inverse_dynamics SX graph: {f.n_instructions()} instructions"
    )
    print()
    print(f"| {'inverse dynamics, per sample':<42} | {'time [us]':>10} |")
    print(f"|{'-' * 44}|{'-' * 12}|")
    for name, seconds in rows:
        print(f"| {name:<42} | {seconds * 1e6:>10.3f} |")
    print()
    print("Optimisation solve times: not yet in this version (issue 3).")


if __name__ == "__main__":
    main()
