"""The sweep driver: submit every case to Dask (distributed.as_completed), journal each row
as it comes, then write DIR/sweep.csv. The case function is given by the caller; the driver
knows nothing of what a case runs."""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from ..config import Plot, SweepSpec, load_yaml, parse_config, read_sweep
from ..errors import ConfigError
from ..publish import cannot_create
from .case import with_values
from .result import SweepResult, pareto
from .store import CaseStore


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


CONNECT_TIMEOUT_S = 5.0


def connect(address: str):
    """A Client of the scheduler at `address`, or ConfigError saying how to start one (a
    refused port fails at once, an unreachable host after CONNECT_TIMEOUT_S)."""
    import socket
    from urllib.parse import urlsplit

    from distributed import Client

    try:
        parts = urlsplit(address if "://" in address else f"tcp://{address}")
        if parts.scheme == "tcp" and parts.hostname and parts.port:
            # a refused port answers at once; Client would retry until its timeout
            socket.create_connection((parts.hostname, parts.port), CONNECT_TIMEOUT_S).close()
        return Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        reason = str(exc).splitlines()[0][:200] if str(exc) else type(exc).__name__
        raise ConfigError(
            "--scheduler",
            "the address of a running Dask scheduler, e.g. tcp://host:8786",
            address,
            message=f"no Dask scheduler answers at {address} ({reason}); start one with "
            "`dask scheduler` (and workers with `dask worker ADDRESS`), or drop --scheduler to "
            "run on a local cluster; nothing was written",
        ) from None


def identity(spec: SweepSpec, base: dict) -> str:
    """What makes two sweeps the same sweep: the command, the varied keys and their values,
    the sampling and the base config's content."""
    import hashlib
    import json

    text = json.dumps(
        {"run": spec.run.value, "cases": _describe(spec), "base": base},
        sort_keys=True,
        default=str,
    )
    return hashlib.sha256(text.encode()).hexdigest()


def _describe(spec: SweepSpec) -> dict:
    return {
        "vary": {k: (vars(v) if hasattr(v, "steps") else list(v)) for k, v in spec.vary.items()},
        "sample": list(spec.sample) if spec.sample is not None else None,
    }


def sweep(
    spec: SweepSpec | str | Path,
    out: str | Path,
    case: Callable[..., dict],
    *,
    client=None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: Callable[[int, int, int, float], None] | None = None,
) -> SweepResult:
    """Run `case(case_id, values, base, base_path, run)` for every case of `spec` on Dask (the
    given `client`, the cluster at `scheduler`, or a LocalCluster of `workers`
    single-threaded worker processes, one per core by default), writing DIR/sweep.db as cases
    finish, then DIR/sweep.csv. `case` must be importable on the workers (a module-level
    function) and return the case's row. `progress(done, failed, total, elapsed)` is told
    each finished case. Ctrl-C keeps every finished row."""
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
    own_client = client is None
    if client is None and scheduler:
        client = connect(scheduler)  # before anything is written
    cases = spec.cases()
    try:
        store = _open_journal(spec, base, out)
    except ConfigError:
        if own_client and client is not None:
            client.close()
        raise
    done = store.done()
    todo = [(i, c) for i, c in enumerate(cases) if i not in done]
    start = time.perf_counter()
    interrupted, ran, n_workers = False, 0, 0
    try:
        with _quiet_logs(), _client(client, own_client, workers, bool(todo)) as client:
            n_workers = len(client.scheduler_info()["workers"]) if client is not None else 0
            if todo:
                journal = _Journal(store, len(done), len(cases), start, progress)
                _run(client, case, spec, base, todo, journal)
                ran = journal.ran
    except KeyboardInterrupt:
        interrupted = True
    rows = store.rows()
    store.close()
    elapsed = time.perf_counter() - start
    result = SweepResult(
        spec, rows, len(cases), ran, interrupted, elapsed, n_workers if todo else 0
    )
    for i, plot in enumerate(spec.plots):
        if plot.value is None:
            result.fronts[i] = pareto([r for r in rows if r["status"] == "ok"], plot.x, plot.y)
    _write_outputs(result, out)
    return result


def _open_journal(spec: SweepSpec, base: dict, out: Path) -> CaseStore:
    """The folder and its journal DIR/sweep.db (new, or the same sweep's to resume)."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise cannot_create(out, exc) from None
    return CaseStore(out / "sweep.db", list(spec.vary), spec.metrics, identity(spec, base))


@contextmanager
def _quiet_logs():
    """Dask's, tornado's and bokeh's loggers at WARNING while the sweep runs. distributed is
    imported first: its import sets its loggers' levels from its own config, over ours."""
    import distributed  # noqa: F401

    quiet = {name: logging.getLogger(name) for name in ("distributed", "tornado", "bokeh")}
    levels = {name: log.level for name, log in quiet.items()}
    for log in quiet.values():
        log.setLevel(logging.WARNING)
    try:
        yield
    finally:
        for name, log in quiet.items():
            log.setLevel(levels[name])


@contextmanager
def _client(client, own_client: bool, workers: int | None, needed: bool):
    """The client to submit to: the given one, or (where cases are left to run) one of a
    LocalCluster of single-threaded worker processes; closed after where it is ours."""
    from distributed import Client, LocalCluster

    cluster = None
    try:
        if client is None and needed:
            cluster = LocalCluster(
                n_workers=workers or os.cpu_count() or 1,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",  # a free port: clusters side by side never clash
                silence_logs=logging.WARNING,
            )
            client = Client(cluster)
        yield client
    finally:
        if own_client and client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


@dataclass
class _Journal:
    """Rows into the journal as cases finish, with the count and the progress callback."""

    store: CaseStore
    done_before: int
    total: int
    start: float
    progress: Callable[[int, int, int, float], None] | None
    ran: int = 0
    failed: int = 0

    def add(self, row: dict) -> None:
        if row["status"] in ("bad_input", "error"):
            self.failed += 1
        self.store.add(row)
        self.ran += 1
        if self.progress is not None:
            elapsed = time.perf_counter() - self.start
            self.progress(self.done_before + self.ran, self.failed, self.total, elapsed)


def _run(client, case, spec: SweepSpec, base: dict, todo, journal: _Journal) -> None:
    """Submit every case left to do, and journal each row as its case finishes."""
    from distributed import as_completed

    # a key of its own (hash=False): two sweeps of one base on one client must not share
    # the scattered data, or releasing the first one cancels the second one's cases
    base_future = client.scatter(base, broadcast=True, hash=False)
    futures = [
        client.submit(
            case,
            i,
            values,
            base_future,
            str(spec.base),
            spec.run.value,
            key=f"case-{spec.run.value}-{i}-{os.getpid()}-{journal.start}",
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
        journal.add(row)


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
