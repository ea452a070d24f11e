"""Trajectory tables: the CSV files `torques`, `optimize` and `report` write and read.

A header row, then numbers at full float64 precision (`repr`, so they round-trip), SI units.
Columns: t, alpha1..3, phi10_A, phi21_A, phi32_A, ..., phi32_C, w10_A..C, m10_A..C,
dalpha1..3, ddalpha1..3, conditioning, kinetic_energy, potential_energy. A motion read back
needs only t and alpha1..3 (rates and accelerations where given); other columns are ignored.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError, MotionError
from ..model import LEG_NAMES, Trajectory

MAX_VALUE = 1e6  # [s, rad, rad/s, rad/s^2]: larger numbers in a motion table are input errors
MAX_ROWS = 2_000_000
MIN_STEP = 1e-9  # [s] between rows

EULER = ["alpha1", "alpha2", "alpha3"]
EULER_RATES = ["dalpha1", "dalpha2", "dalpha3"]
EULER_ACCELERATIONS = ["ddalpha1", "ddalpha2", "ddalpha3"]
JOINTS = [f"phi{k}_{leg}" for leg in LEG_NAMES for k in ("10", "21", "32")]
MOTOR_SPEEDS = [f"w10_{leg}" for leg in LEG_NAMES]
TORQUES = [f"m10_{leg}" for leg in LEG_NAMES]
CSV_COLUMNS = (
    ["t"]
    + EULER
    + JOINTS
    + MOTOR_SPEEDS
    + TORQUES
    + EULER_RATES
    + EULER_ACCELERATIONS
    + ["conditioning", "kinetic_energy", "potential_energy"]
)


def _csv_header(path: Path, required: list[str]) -> tuple[str, list[str], list[str], dict]:
    """(source name, lines, header, column index by name) of a CSV file with a header that
    has the `required` columns; ConfigError naming the file otherwise."""
    path = Path(path)
    src = str(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(
            src, "a readable CSV file", None, message=f"cannot read it ({exc})"
        ) from None
    if not lines or not lines[0].strip():
        raise ConfigError(src, "a header row", None, 1, message="empty file, no header row")
    header = [h.strip() for h in lines[0].split(",")]
    col = {name: i for i, name in enumerate(header)}
    missing = [c for c in required if c not in col]
    if missing:
        raise ConfigError(
            src,
            f"columns {', '.join(required)}",
            header,
            1,
            message=f"missing column(s) {', '.join(missing)} in the header {lines[0].strip()!r}",
        )
    return src, lines, header, col


def _csv_rows(
    src: str,
    lines: list[str],
    header: list[str],
    col: dict,
    names: list[str],
    max_abs: float | None = None,
):
    """(line number, the finite floats of columns `names`) for each non-blank data line;
    ConfigError naming the line for a wrong number of cells, and the column and line for a
    non-number, a non-finite value or (if given) one larger than `max_abs` in size."""
    if len(lines) - 1 > MAX_ROWS and sum(1 for line in lines[1:] if line.strip()) > MAX_ROWS:
        raise ConfigError(
            src,
            f"at most {MAX_ROWS:,} rows",
            len(lines) - 1,
            message=f"more than {MAX_ROWS:,} rows: more than a table here needs (resample it)",
        )
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        cells = line.split(",")
        if len(cells) != len(header):
            raise ConfigError(
                src,
                f"{len(header)} comma-separated values",
                len(cells),
                number,
                message=f"{len(cells)} values where the header has {len(header)}",
            )
        row = []
        for name in names:
            text = cells[col[name]].strip()
            try:
                value = float(text)
            except ValueError:
                raise ConfigError(f"{src}: column {name}", "a number", text, number) from None
            if not math.isfinite(value):
                raise ConfigError(f"{src}: column {name}", "a finite number", text, number)
            if max_abs is not None and abs(value) > max_abs:
                raise ConfigError(
                    f"{src}: column {name}",
                    f"a value of at most {max_abs:g} in size",
                    text,
                    number,
                )
            row.append(value)
        yield number, row


def _timed_rows(src: str, rows: list, what: str) -> np.ndarray:
    """The (line number, values) rows of a table as an array, after checking that there are
    at least two and that column t increases in steps of at least MIN_STEP."""
    if len(rows) < 2:
        raise ConfigError(
            src,
            "at least 2 data rows",
            len(rows),
            message=f"{len(rows)} data row(s); {what} needs at least 2",
        )
    data = np.array([r for _, r in rows])
    dt = np.diff(data[:, 0])
    if np.any((dt > 0) & (dt < MIN_STEP)):
        k = int(np.flatnonzero((dt > 0) & (dt < MIN_STEP))[0]) + 1
        raise ConfigError(
            f"{src}: column t",
            f"rows at least {MIN_STEP:g} s apart",
            data[k, 0],
            rows[k][0],
            message=f"time {float(data[k, 0])!r} is {dt[k - 1]:.3g} s after the row before: rows "
            f"closer than {MIN_STEP:g} s make the derivatives meaningless",
        )
    if np.any(dt <= 0):
        k = int(np.flatnonzero(dt <= 0)[0]) + 1
        raise ConfigError(
            f"{src}: column t",
            "strictly increasing times",
            data[k, 0],
            rows[k][0],
            message=f"time {float(data[k, 0])!r} does not increase (previous row has "
            f"{float(data[k - 1, 0])!r})",
        )
    return data


def trajectory_rows(traj: Trajectory) -> np.ndarray:
    """The rows of the CSV file, columns CSV_COLUMNS."""
    return np.column_stack(
        [
            traj.t,
            traj.alpha,
            traj.phi,
            traj.motor_speed,
            traj.tau,
            traj.dalpha,
            traj.ddalpha,
            traj.conditioning,
            traj.kinetic,
            traj.potential,
        ]
    )


def csv_text(columns: list[str], rows: np.ndarray) -> str:
    """A header row, then numbers at full float64 precision (repr round-trips). Refuses
    non-finite numbers: a file never carries a NaN or an infinity; MotionError names the
    quantity and the time (the first column) of the first one."""
    check_finite(columns, rows)
    lines = [",".join(columns)]
    lines += [",".join(repr(float(x)) for x in row) for row in rows]
    return "\n".join(lines) + "\n"


def check_finite(columns: list[str], rows: np.ndarray) -> None:
    """MotionError at the first non-finite number of a table, naming its column and time."""
    bad = np.argwhere(~np.isfinite(rows))
    if bad.size:
        i, j = bad[0]
        t = rows[i, 0]
        raise MotionError(
            f"{columns[j]} is not finite at t = {t:.6g} s (the motion overflows the model's "
            "numbers there: an extreme value in the config?); nothing was written",
            t=float(t) if np.isfinite(t) else None,
        )


def trajectory_csv(traj: Trajectory, extra: dict[str, np.ndarray] | None = None) -> str:
    """The trajectory table, columns CSV_COLUMNS, then any `extra` columns (name -> (N,))."""
    extra = extra or {}
    rows = trajectory_rows(traj)
    if extra:
        rows = np.column_stack([rows, *extra.values()])
    return csv_text(CSV_COLUMNS + list(extra), rows)


@dataclass(frozen=True)
class MotionTable:
    """Platform motion read from a CSV file; dalpha / ddalpha None where the file lacks them."""

    t: np.ndarray
    alpha: np.ndarray
    dalpha: np.ndarray | None
    ddalpha: np.ndarray | None


def read_motion_csv(path: Path) -> MotionTable:
    """Read `t, alpha1..3` (+ optional `dalpha1..3`, `ddalpha1..3`) from a CSV with a header.

    Other columns (such as a whole trajectory file's) are ignored. Raises ConfigError naming
    the file, column and line of a missing column, a non-number, a NaN or non-increasing time.
    """
    src, lines, header, col = _csv_header(path, ["t"] + EULER)
    groups = {}
    for key, names in (("dalpha", EULER_RATES), ("ddalpha", EULER_ACCELERATIONS)):
        present = [c in col for c in names]
        if any(present) and not all(present):
            absent = [c for c, p in zip(names, present, strict=True) if not p]
            raise ConfigError(
                src,
                f"all of {', '.join(names)} or none",
                header,
                1,
                message=f"column(s) {', '.join(absent)} missing: give all of "
                f"{', '.join(names)} or none",
            )
        groups[key] = all(present)
    wanted = (
        ["t"]
        + EULER
        + (EULER_RATES if groups["dalpha"] else [])
        + (EULER_ACCELERATIONS if groups["ddalpha"] else [])
    )
    rows = []
    for number, row in _csv_rows(src, lines, header, col, wanted, max_abs=MAX_VALUE):
        rows.append((number, row))
        if len(rows) > MAX_ROWS:
            raise ConfigError(
                src,
                f"at most {MAX_ROWS:,} rows",
                len(rows),
                number,
                message=f"more than {MAX_ROWS:,} rows: more than a motion needs (resample it)",
            )
    data = _timed_rows(src, rows, "a motion")
    t, alpha = data[:, 0], data[:, 1:4]
    dalpha = data[:, 4:7] if groups["dalpha"] else None
    ddalpha = (
        data[:, 4 + 3 * groups["dalpha"] : 7 + 3 * groups["dalpha"]] if groups["ddalpha"] else None
    )
    return MotionTable(t, alpha, dalpha, ddalpha)


def read_direction_csv(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(t (N,), unit directions (N, 3)) from a CSV with a header and columns t, x, y, z (a
    direction, or a point seen from O). ConfigError names the file, column and line of a
    missing column, a non-number, a zero direction or a time that does not increase."""
    src, lines, header, col = _csv_header(path, ["t", "x", "y", "z"])
    rows = []
    for number, row in _csv_rows(src, lines, header, col, ["t", "x", "y", "z"]):
        if max(abs(v) for v in row) > MAX_VALUE:
            raise ConfigError(f"{src}: row", f"values of at most {MAX_VALUE:g}", row, number)
        if math.hypot(*row[1:]) < 1e-12:
            raise ConfigError(f"{src}: columns x, y, z", "a non-zero direction", row[1:], number)
        rows.append((number, row))
    data = _timed_rows(src, rows, "a target path")
    d = data[:, 1:]
    return data[:, 0], d / np.linalg.norm(d, axis=1, keepdims=True)
