"""The sweep's journal: DIR/sweep.db (SQLite), one row per finished case."""

from __future__ import annotations

import sqlite3
from pathlib import Path

from ..errors import ConfigError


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
