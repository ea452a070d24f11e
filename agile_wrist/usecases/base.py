"""What every command returns, and the one progress signature of the use cases.

A result is a frozen dataclass built by keyword. Every result answers the same questions:
`status` (ok, infeasible, singular, late, error: the words of a sweep row), `exit_code`, a one-line
`message`, `failure` (the stderr line of an exit 1), `metrics()` (the flat numbers a sweep row
records), `to_json()`, `tables()` (CSV texts by file name). Its figures and its text summary
are drawn by the rendering room, which knows every result type.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum
from typing import ClassVar

from ..errors import MotionError

# progress(done, total, note): `note` is a line worth showing (a solve's message) or ""
Progress = Callable[[int, int, str], None]


class Exit(IntEnum):
    """The command line's exit codes (the same for every command)."""

    OK = 0
    INFEASIBLE = 1  # the robot cannot do it
    BAD_INPUT = 2
    LATE = 3  # a tracker whose re-plans missed their deadlines (tracking.latency counts them)
    INTERRUPTED = 130  # Ctrl-C (a sweep keeps its finished rows; nothing else is written)
    TERMINATED = 143  # SIGTERM: like Ctrl-C


STATUSES = ("ok", "infeasible", "singular", "late", "error")
_EXIT = {
    "ok": Exit.OK,
    "infeasible": Exit.INFEASIBLE,
    "singular": Exit.INFEASIBLE,
    "late": Exit.LATE,
}


@dataclass(frozen=True, kw_only=True)
class CommandResult:
    """The shape every use case returns (see the module docstring)."""

    json_name: ClassVar[str | None] = None  # the JSON file the command writes, if any

    source: str  # the config (or sweep) file, as given
    status: str = "ok"
    message: str = ""
    failure: str = ""  # the one stderr line of an exit 1 (without the program's name)
    warning: str = ""  # a stderr warning of a run that succeeded

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")

    @property
    def exit_code(self) -> Exit:
        return _EXIT.get(self.status, Exit.INFEASIBLE)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def metrics(self) -> dict[str, float | None]:
        """The flat numbers a sweep row records."""
        return {}

    def to_json(self) -> dict | None:
        return None

    def tables(self) -> dict[str, str]:
        """The CSV text of each table, by file name (formats in docs/formats.md)."""
        return {}


def json_text(data: dict) -> str:
    """The JSON of a result; a non-finite number is refused (MotionError), never written."""
    try:
        return json.dumps(data, indent=2, allow_nan=False) + "\n"
    except ValueError:
        raise MotionError(
            "a result holds a non-finite number (the motion overflows the model's numbers: an "
            "extreme value in the config?); nothing was written"
        ) from None
