"""Sweep files (`agile-wrist sweep SWEEP.yaml`): a base config, the command to run per case,
the config keys to vary and how, and the plots.

    base: reorient_example.yaml          # relative to this file
    run: optimize                        # torques | optimize | report | workspace
    vary:                                # config key paths: the full grid of their values
      robot.beta_deg: [75, 90, 105]
      robot.payload.mass: {from: 0.0, to: 0.2, steps: 5}
    sample: {count: 500, seed: 1}        # optional: random draws in the ranges instead
    retries: 2                           # a case whose worker dies is run again
    plots:
      - {x: robot.beta_deg, y: robot.payload.mass, value: duration}   # heatmap
      - {x: peak_torque_max, y: duration}                             # scatter, Pareto front
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from .schema import Section
from .yamlio import load_yaml

MAX_CASES = 1_000_000


class RunKind(Enum):
    TORQUES = "torques"
    OPTIMIZE = "optimize"
    REPORT = "report"
    WORKSPACE = "workspace"


METRICS = {
    RunKind.TORQUES: [
        "peak_torque_A",
        "peak_torque_B",
        "peak_torque_C",
        "rms_torque_A",
        "rms_torque_B",
        "rms_torque_C",
        "peak_torque_max",
        "min_margin",
    ],
    RunKind.OPTIMIZE: [
        "objective",
        "duration",
        "solve_time_s",
        "iterations",
        "peak_torque_max",
        "min_margin",
    ],
    RunKind.REPORT: [
        "feasible",
        "margin_A",
        "margin_B",
        "margin_C",
        "margin_min",
        "peak_torque_max",
        "min_margin",
    ],
    RunKind.WORKSPACE: [
        "conditioning_min",
        "conditioning_mean",
        "conditioning_median",
        "singular_share",
        "reachable_share",
    ],
}


@dataclass(frozen=True)
class Range:
    """A range of a varied key: `steps` values from `start` to `stop` (both included) on the
    grid, uniform draws in [start, stop] when sampled."""

    start: float
    stop: float
    steps: int

    def grid(self) -> list[float]:
        return [float(x) for x in np.linspace(self.start, self.stop, self.steps)]


@dataclass(frozen=True)
class Plot:
    x: str
    y: str
    value: str | None = None  # a heatmap of `value` over (x, y); else a scatter of y over x


@dataclass(frozen=True)
class SweepSpec:
    source: Path
    base: Path
    run: RunKind
    vary: dict[str, list | Range]
    sample: tuple[int, int] | None = None  # (count, seed)
    retries: int = 2
    plots: tuple[Plot, ...] = field(default_factory=tuple)
    lines: dict[str, int | None] = field(default_factory=dict)  # where each vary key is written

    @property
    def metrics(self) -> list[str]:
        return METRICS[self.run]

    def cases(self) -> list[dict[str, object]]:
        """The cases in a fixed order (a case is named by its place in it): the full grid of
        the values, or `sample` random draws (seeded) in the ranges and lists."""
        keys = list(self.vary)
        if self.sample is None:
            import itertools

            values = [v.grid() if isinstance(v, Range) else list(v) for v in self.vary.values()]
            return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*values)]
        count, seed = self.sample
        rng = np.random.default_rng(seed)
        out = []
        for _ in range(count):
            case = {}
            for key, v in self.vary.items():
                if isinstance(v, Range):
                    case[key] = float(rng.uniform(v.start, v.stop))
                else:
                    case[key] = v[int(rng.integers(len(v)))]
            out.append(case)
        return out


def _scalar(value) -> bool:
    return isinstance(value, (int, float, str)) and not isinstance(value, bool)


def read_sweep(path: str | Path) -> SweepSpec:
    """Read and check a sweep file; ConfigError names the key and line. The varied keys are
    checked against the config's schema by the caller (agile_wrist.sweep), which knows the
    base config."""
    path = Path(path)
    data = load_yaml(path)
    sec = Section(data, "", source=str(path))
    base = sec.existing_file(
        "base", path.parent, "an existing config file (relative to the sweep file)"
    )
    run = RunKind(sec.string("run", choices=[r.value for r in RunKind]))
    vary_sec = sec.section("vary", required=True)
    vary, lines = {}, {}
    for key in list(vary_sec.data):
        raw = vary_sec.raw(key)
        lines[str(key)] = vary_sec.line_of(key)
        if isinstance(raw, list):
            if not raw or not all(_scalar(v) for v in raw):
                raise vary_sec.error(key, "a non-empty list of numbers or strings", raw)
            vary[str(key)] = list(raw)
        elif isinstance(raw, dict):
            rs = vary_sec.section(key)
            start = rs.number("from")
            stop = rs.number("to")
            steps = rs.integer("steps", minimum=1)
            rs.finish()
            if steps > 1 and stop <= start:
                raise rs.error("to", f"a number > from ({start:g})", stop)
            vary[str(key)] = Range(start, stop, steps)
        else:
            raise vary_sec.error(key, "a list of values or a range {from: a, to: b, steps: n}", raw)
    if not vary:
        raise sec.error("vary", "at least one config key to vary", {})
    vary_sec.finish()
    sample = None
    if sec.has("sample"):
        ss = sec.section("sample")
        sample = (ss.integer("count", minimum=1), ss.integer("seed", 0, minimum=0))
        ss.finish()
    retries = sec.integer("retries", 2, minimum=0)
    plots = []
    raw_plots = sec.raw("plots", [])
    if not isinstance(raw_plots, list):
        raise sec.error("plots", "a list of {x, y[, value]}", raw_plots)
    known = set(vary) | set(METRICS[run])
    for i, item in enumerate(raw_plots):
        ps = Section(item, f"plots[{i}]", line=sec.line_of("plots"), source=str(path))
        x, y = ps.string("x"), ps.string("y")
        value = ps.string("value") if ps.has("value") else None
        ps.finish()
        for key, name in (("x", x), ("y", y), ("value", value)):
            if name is not None and name not in known:
                raise ps.error(
                    key,
                    f"a varied key or a metric of run {run.value} ({', '.join(sorted(known))})",
                    name,
                )
        if value is not None and (x not in vary or y not in vary):
            raise ps.error("x", "two varied keys for a heatmap (x and y)", [x, y])
        plots.append(Plot(x, y, value))
    sec.finish()
    # the case count from the spec's own numbers, before a single case is built
    if sample is not None:
        count, where = sample[0], "sample.count"
    else:
        count, where = 1, "vary"
        for v in vary.values():
            count *= v.steps if isinstance(v, Range) else len(v)
    if count > MAX_CASES:
        raise ConfigError(
            where,
            f"at most {MAX_CASES:,} cases",
            count,
            sec.line_of("sample") if sample is not None else sec.line_of("vary"),
            source=str(path),
            message=f"{count:,} cases: more than a sweep should hold (at most {MAX_CASES:,}); "
            + ("a smaller sample.count" if sample is not None else "use sample: {count: N}"),
        )
    return SweepSpec(path, base, run, vary, sample, retries, tuple(plots), lines)
