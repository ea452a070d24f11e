"""The sweep's journal: DIR/sweep.db (SQLite), one row per finished case."""

from __future__ import annotations

import sqlite3
from pathlib import Path

from ..errors import ConfigError

SCHEMA_VERSION = "2"  # 2: the journal records which sweep it belongs to


def _refuse(path: Path, message: str) -> ConfigError:
    return ConfigError("--out", "a sweep journal of this sweep", str(path), message=message)


def _meta(conn) -> dict[str, str]:
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    if "meta" not in tables:
        return {}
    return dict(conn.execute("SELECT key, value FROM meta"))


class CaseStore:
    """DIR/sweep.db, table `cases`: one row per finished case, committed as it comes (WAL, so
    a reader sees every finished row while the sweep runs)."""

    def __init__(self, path: Path, keys: list[str], metrics: list[str], identity: str = ""):
        """`identity`: what the sweep is (its spec's hash); a journal of another sweep, or of
        another schema, is refused, and so is a file that is not a journal at all."""
        self.keys, self.metrics = keys, metrics
        self.columns = ["case_id", *keys, "status", "message", *metrics, "wall_s", "worker"]
        if path.is_dir():
            raise _refuse(path, f"{path} is a folder, not a sweep journal")
        try:
            self.conn = sqlite3.connect(path)
            self.conn.execute("PRAGMA journal_mode=WAL")
            existing = [r[1] for r in self.conn.execute("PRAGMA table_info(cases)")]
            meta = _meta(self.conn)
        except sqlite3.DatabaseError as exc:
            raise _refuse(path, f"{path} is not a sweep journal ({exc})") from None
        if existing:
            problem = None
            if meta.get("schema") != SCHEMA_VERSION:
                problem = "was written by another version of agile-wrist (no schema record)"
            elif identity and meta.get("sweep") != identity:
                problem = "holds another sweep (its spec, base config or command differ)"
            elif existing != self.columns:
                problem = f"holds another sweep (columns {', '.join(existing)})"
            if problem:
                self.conn.close()
                raise _refuse(path, f"{path} {problem}; give another --out")
        else:
            cols = ", ".join(
                ["case_id INTEGER PRIMARY KEY"] + [_quote(c) for c in self.columns[1:]]
            )
            self.conn.execute(f"CREATE TABLE cases ({cols})")
            self.conn.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
            self.conn.executemany(
                "INSERT OR REPLACE INTO meta VALUES (?, ?)",
                [("schema", SCHEMA_VERSION), ("sweep", identity)],
            )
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
