"""The robot's own log, as identification reads it: a CSV with `t` [s], the motor angles
`phi10_A..C` [rad, joint side: what the encoders give, divided by the gear] and the drive
torques `drive_A..C` [N m: the gear ratio times the motor's torque, before its own friction
and inertia], or the motor currents `current_A..C` [A] with `motors.X.torque_constant`
[N m/A]. A `phi10_meas_A..C` column (as `agile-wrist simulate` writes it: the angles as the
encoders read them) is taken before `phi10_A..C`. Other columns are ignored. Angles given
as principal values (an absolute encoder's, jumping by 2 pi where a motor passes +-pi) are
unwrapped.

Each row's drive is the torque held from that row to the next, as a controller logs the
command it is about to hold.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import LEG_NAMES
from ..errors import ConfigError

MAX_ROWS = 2_000_000


@dataclass(frozen=True)
class MotorLog:
    """One log: times (N,), motor angles and drive torques (N, 3), where it came from."""

    source: str
    t: np.ndarray
    phi10: np.ndarray
    drive: np.ndarray


def _bad(path: Path, what: str, got, line: int | None = None, message: str | None = None):
    return ConfigError(
        what, "a log of t, phi10_A..C, drive_A..C", got, line, source=str(path), message=message
    )


def _columns(path: Path, reader) -> tuple[list[tuple[str, int]], str]:
    """The columns read, (name, index) in the order t, angles, torques, and whether the
    torques are drives or currents."""
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise _bad(path, "header", None, 1, "the log is empty: no header row") from None
    except (csv.Error, UnicodeDecodeError) as exc:
        raise _bad(path, "header", None, 1, f"not a CSV file ({exc})") from None
    angle = "phi10_meas" if all(f"phi10_meas_{x}" in header for x in LEG_NAMES) else "phi10"
    has_drive = all(f"drive_{x}" in header for x in LEG_NAMES)
    has_current = all(f"current_{x}" in header for x in LEG_NAMES)
    torque = "drive" if has_drive or not has_current else "current"
    needed = ["t"] + [f"{angle}_{x}" for x in LEG_NAMES] + [f"{torque}_{x}" for x in LEG_NAMES]
    missing = [c for c in needed if c not in header]
    if missing:
        raise _bad(
            path,
            missing[0],
            header,
            1,
            f"the log has no column {missing[0]} (it needs t, phi10_A..C and drive_A..C, "
            "or current_A..C with motors.X.torque_constant); its header: " + ", ".join(header[:20]),
        )
    if len(set(header)) != len(header):
        twice = next(c for c in header if header.count(c) > 1)
        raise _bad(path, twice, header, 1, f"the column {twice} appears twice")
    return [(c, header.index(c)) for c in needed], torque


def _number(path: Path, name: str, cell: str, line: int) -> float:
    try:
        value = float(cell)
    except ValueError:
        message = f"column {name}, row {line}: expected a number, got {cell!r}"
        raise _bad(path, name, cell, line, message) from None
    if not math.isfinite(value):
        message = f"column {name}, row {line}: {cell} is not a finite number"
        raise _bad(path, name, cell, line, message)
    return value


def _rows(path: Path, reader, needed) -> list[list[float]]:
    """Every data row's needed cells as numbers, checked while reading (at most MAX_ROWS)."""
    rows = []
    try:
        for row in reader:
            line = reader.line_num
            if not row or all(not c.strip() for c in row):
                continue
            if len(rows) >= MAX_ROWS:
                message = f"more than {MAX_ROWS:,} rows: split the log"
                raise _bad(path, "rows", len(rows), line, message)
            rows.append(
                [_number(path, n, row[i].strip() if i < len(row) else "", line) for n, i in needed]
            )
    except (csv.Error, UnicodeDecodeError) as exc:
        raise _bad(path, "rows", None, reader.line_num, f"not a CSV file ({exc})") from None
    return rows


def read_log(path: str | Path, torque_constant=None, gear=None, minimum_rows: int = 2) -> MotorLog:
    """Read and check a log; ConfigError names the file, the column and the row of a missing
    or unknown column, a non-number, a NaN, time that does not increase."""
    path = Path(path)
    try:
        handle = open(path, newline="", encoding="utf-8")
    except OSError as exc:
        raise ConfigError(
            "--log",
            "a readable CSV file",
            str(path),
            message=f"cannot read {path} ({exc.strerror})",
        ) from None
    with handle:
        reader = csv.reader(handle)
        needed, torque = _columns(path, reader)
        rows = _rows(path, reader, needed)
    data = np.array(rows, float).reshape(-1, len(needed))
    t = data[:, 0]
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        k = int(bad[0])
        raise _bad(
            path,
            "t",
            t[k + 1],
            None,
            f"column t: time does not increase at data row {k + 2} ({t[k]:g} then {t[k + 1]:g} s)",
        )
    if data.shape[0] < minimum_rows:
        raise _bad(
            path,
            "rows",
            data.shape[0],
            None,
            f"{data.shape[0]} rows: fewer samples than the {minimum_rows} that the "
            "estimated parameters need",
        )
    torques = data[:, 4:7]
    if torque == "current":
        if torque_constant is None or any(k is None for k in torque_constant):
            raise _bad(
                path,
                "current_A",
                None,
                1,
                "the log gives currents: motors.A..C need torque_constant [N m/A]",
            )
        torques = torques * np.asarray(torque_constant, float) * np.asarray(gear, float)
    # an absolute encoder gives principal values: a motor passing +-pi jumps by 2 pi, which
    # no motion sampled this fast does (the step between rows is far below pi)
    return MotorLog(str(path), t, np.unwrap(data[:, 1:4], axis=0), torques)
