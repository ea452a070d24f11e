"""Design sweeps on Dask: one pure case function (case.run_case), a driver that only submits,
collects (distributed.as_completed) and writes, one SQLite writer in the driver. Imports
`config`, `model`, `motion`, `optimal`, `reports`, `tools`, `publish` and `errors`;
`distributed` only here.
"""

from __future__ import annotations

import logging
import math
import os
import sqlite3
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from ..config import parse_config
from ..config.sweep import Plot, SweepSpec, read_sweep
from ..config.yamlio import load_yaml
from ..errors import ConfigError
from ..publish import cannot_create
from .case import run_case, with_values

__all__ = ["SweepResult", "pareto", "plot_file_name", "sweep"]
STATUSES = ("ok", "infeasible", "singular", "bad_input", "error")


class CaseStore:
    """DIR/sweep.db, table `cases`: one row per finished case, committed as it comes (WAL, so
    a reader sees every finished row while the sweep runs)."""

    def __init__(self, path: Path, keys: list[str], metrics: list[str]):
        self.keys, self.metrics = keys, metrics
        self.columns = ["case_id", *keys, "status", "message", *metrics, "wall_s", "worker"]
        self.conn = sqlite3.connect(path)
        self.conn.execute("PRAGMA journal_mode=WAL")
        existing = [r[1] for r in self.conn.execute("PRAGMA table_info(cases)")]
        if existing and existing != self.columns:
            self.conn.close()
            raise ConfigError(
                "--resume",
                "the database of the same sweep",
                str(path),
                message=f"{path} holds another sweep (columns {', '.join(existing)})",
            )
        if not existing:
            cols = ", ".join(
                ["case_id INTEGER PRIMARY KEY"] + [_quote(c) for c in self.columns[1:]]
            )
            self.conn.execute(f"CREATE TABLE cases ({cols})")
            self.conn.commit()

    def done(self) -> set[int]:
        return {r[0] for r in self.conn.execute("SELECT case_id FROM cases")}

    def add(self, row: dict) -> bool:
        """Insert a finished case; False (and nothing written) where it is there already."""
        cols = ", ".join(_quote(c) for c in self.columns)
        marks = ", ".join("?" for _ in self.columns)
        try:
            self.conn.execute(
                f"INSERT INTO cases ({cols}) VALUES ({marks})",
                [row.get(c) for c in self.columns],
            )
        except sqlite3.IntegrityError:
            return False
        self.conn.commit()
        return True

    def rows(self) -> list[dict]:
        cur = self.conn.execute(
            f"SELECT {', '.join(_quote(c) for c in self.columns)} FROM cases ORDER BY case_id"
        )
        return [dict(zip(self.columns, r, strict=True)) for r in cur]

    def close(self):
        self.conn.close()


def _quote(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


def pareto(rows: list[dict], x: str, y: str) -> list[dict]:
    """The rows no other row beats in both x and y (both minimised), by x."""
    points = [r for r in rows if _number(r.get(x)) and _number(r.get(y))]
    points.sort(key=lambda r: (r[x], r[y]))
    front, best_y = [], math.inf
    for r in points:
        if r[y] < best_y:
            front.append(r)
            best_y = r[y]
    return front


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


@dataclass
class SweepResult:
    spec: SweepSpec
    rows: list[dict]
    total: int
    ran: int
    interrupted: bool
    wall_s: float
    workers: int
    fronts: dict[int, list[dict]] = field(default_factory=dict)

    def counts(self) -> dict[str, int]:
        out = dict.fromkeys(STATUSES, 0)
        for r in self.rows:
            out[r["status"]] = out.get(r["status"], 0) + 1
        return out

    def best(self) -> dict[str, dict]:
        """Per metric, the ok case with the smallest value (the largest for feasibility,
        margins and conditioning, where more is better)."""
        larger = ("feasible", "margin", "min_margin", "conditioning", "reachable")
        out = {}
        ok = [r for r in self.rows if r["status"] == "ok"]
        for m in self.spec.metrics:
            candidates = [r for r in ok if _number(r.get(m))]
            if candidates:
                pick = max if m.startswith(larger) else min
                out[m] = pick(candidates, key=lambda r, m=m: r[m])
        return out

    def summary(self) -> str:
        counts = self.counts()
        lines = [
            f"sweep {self.spec.source}: {len(self.rows)} of {self.total} cases in the database "
            f"({self.ran} run now on {self.workers} worker(s) in {self.wall_s:.3g} s"
            f"{', interrupted' if self.interrupted else ''})",
            "status: " + ", ".join(f"{k} {v}" for k, v in counts.items()),
        ]
        keys = list(self.spec.vary)
        for metric, row in self.best().items():
            where = ", ".join(f"{k} = {row[k]}" for k in keys)
            lines.append(f"best {metric}: {row[metric]:.6g} (case {row['case_id']}: {where})")
        for i, plot in enumerate(self.spec.plots):
            if plot.value is None:
                ids = ", ".join(str(r["case_id"]) for r in self.fronts.get(i, []))
                lines.append(f"Pareto front of {plot.y} over {plot.x} (both minimised): {ids}")
        return "\n".join(lines)


def check_keys(spec: SweepSpec, base: dict) -> None:
    """Every varied key must be a key of the config schema (exit 2 before anything runs); a
    value of the right key that is invalid only makes its cases bad_input rows."""
    try:
        parse_config(base, source=spec.base)
    except ConfigError as exc:
        raise ConfigError(
            "base",
            "a valid config",
            str(spec.base),
            source=str(spec.source),
            message=f"the base config is not valid: {exc}",
        ) from None
    for key, values in spec.vary.items():
        first = values.start if hasattr(values, "start") else values[0]
        try:
            parse_config(with_values(base, {key: first}), source=spec.base)
        except ConfigError as exc:
            twin = key[:-4] if key.endswith("_deg") else key + "_deg"
            if "unknown key" in str(exc) and exc.path in (key, twin):
                raise ConfigError(
                    f"vary.{key}",
                    "a key of the config schema",
                    key,
                    spec.lines.get(key),
                    source=str(spec.source),
                    message=f"{key} is not a config key: {exc}",
                ) from None


def sweep(
    spec: SweepSpec | str | Path,
    out: str | Path,
    *,
    client=None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: Callable[[int, int, int, float], None] | None = None,
) -> SweepResult:
    """Run every case of `spec` on Dask (the given `client`, the cluster at `scheduler`, or a
    LocalCluster of `workers` single-threaded worker processes, one per core by default),
    writing DIR/sweep.db as cases finish, then DIR/sweep.csv (`plotting.plot_sweep` draws the
    spec's plots from the result). `progress(done,
    failed, total, elapsed)` is told each finished case. Ctrl-C keeps every finished row."""
    from distributed import Client, LocalCluster, as_completed

    spec = spec if isinstance(spec, SweepSpec) else read_sweep(spec)
    base = load_yaml(spec.base)
    check_keys(spec, base)
    out = Path(out)
    db = out / "sweep.db"
    if db.exists() and not resume:
        raise ConfigError(
            "--out",
            "a folder without a sweep.db, or --resume",
            str(out),
            message=f"{db} exists: give --resume to continue that sweep, or another --out",
        )
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise cannot_create(out, exc) from None
    cases = spec.cases()
    store = CaseStore(db, list(spec.vary), spec.metrics)
    done = store.done()
    todo = [(i, c) for i, c in enumerate(cases) if i not in done]
    cluster = None
    own_client = client is None
    quiet = {name: logging.getLogger(name) for name in ("distributed", "tornado", "bokeh")}
    levels = {name: log.level for name, log in quiet.items()}
    for log in quiet.values():
        log.setLevel(logging.WARNING)
    start = time.perf_counter()
    interrupted, ran, failed = False, 0, 0
    try:
        if client is None and todo:
            if scheduler:
                client = Client(scheduler, timeout=30)
            else:
                cluster = LocalCluster(
                    n_workers=workers or os.cpu_count() or 1,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",  # a free port: clusters side by side never clash
                    silence_logs=logging.WARNING,
                )
                client = Client(cluster)
        n_workers = len(client.scheduler_info()["workers"]) if client is not None else 0
        if todo:
            # a key of its own (hash=False): two sweeps of one base on one client must not share
            # the scattered data, or releasing the first one cancels the second one's cases
            base_future = client.scatter(base, broadcast=True, hash=False)
            futures = [
                client.submit(
                    run_case,
                    i,
                    values,
                    base_future,
                    str(spec.base),
                    spec.run.value,
                    key=f"case-{spec.run.value}-{i}-{os.getpid()}-{start}",
                    retries=spec.retries,
                    pure=False,
                )
                for i, values in todo
            ]
            by_key = {f.key: (i, values) for f, (i, values) in zip(futures, todo, strict=True)}
            for future in as_completed(futures):
                i, values = by_key[future.key]
                try:
                    row = future.result()
                except Exception as exc:  # the case's worker died more often than allowed
                    row = {
                        "case_id": i,
                        **values,
                        "status": "error",
                        "message": f"{type(exc).__name__}: {exc}"[:2000],
                    }
                if row["status"] in ("bad_input", "error"):
                    failed += 1
                store.add(row)
                ran += 1
                if progress is not None:
                    progress(len(done) + ran, failed, len(cases), time.perf_counter() - start)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if own_client and client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
        for name, log in quiet.items():
            log.setLevel(levels[name])
    rows = store.rows()
    store.close()
    result = SweepResult(
        spec,
        rows,
        len(cases),
        ran,
        interrupted,
        time.perf_counter() - start,
        n_workers if todo else 0,
    )
    for i, plot in enumerate(spec.plots):
        if plot.value is None:
            result.fronts[i] = pareto([r for r in rows if r["status"] == "ok"], plot.x, plot.y)
    _write_outputs(result, out)
    return result


def _write_outputs(result: SweepResult, out: Path) -> None:
    """DIR/sweep.csv: the table, ordered by case_id; empty cells where a value does not exist;
    written whole."""
    from ..publish import atomic_write_text

    cols = result.rows[0].keys() if result.rows else ["case_id"]
    lines = [",".join(cols)]
    for r in result.rows:
        cells = []
        for c in cols:
            v = r.get(c)
            if v is None:
                cells.append("")
            elif isinstance(v, float):
                cells.append(repr(v))
            else:
                text = str(v).replace('"', '""')
                cells.append(f'"{text}"' if ("," in text or '"' in text or "\n" in text) else text)
        lines.append(",".join(cells))
    atomic_write_text(out / "sweep.csv", "\n".join(lines) + "\n")


def plot_file_name(i: int, plot: Plot) -> str:
    """The file of the sweep's plot i (the command line draws them with plotting.py)."""
    parts = [plot.value or plot.y, "over", plot.x] + ([plot.y] if plot.value else [])
    return f"plot{i + 1}_" + "_".join(p.replace(".", "-") for p in parts) + ".png"
