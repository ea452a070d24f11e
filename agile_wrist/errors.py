"""Exceptions that carry a user-facing message (the CLI prints them without a traceback)."""

from __future__ import annotations


class AgileWristError(Exception):
    """Base class of every error this package raises on purpose."""


class ConfigError(AgileWristError, ValueError):
    """A config or input file is malformed: names the key path (and line), expected and found."""

    def __init__(
        self,
        path: str,
        expected: str,
        got: object = None,
        line: int | None = None,
        *,
        source: str | None = None,
        message: str | None = None,
    ):
        self.path = path
        self.expected = expected
        self.got = got
        self.line = line
        self.source = source
        where = path
        if line is not None:
            where += f" (line {line})"
        if source:
            where = f"{source}: {where}"
        text = message if message is not None else f"expected {expected}, got {got!r}"
        super().__init__(f"{where}: {text}")


class MotionError(AgileWristError):
    """The robot cannot follow a motion: unreachable or singular pose at a time, for a leg."""

    def __init__(self, message: str, *, t: float | None = None, leg: str | None = None):
        self.t = t
        self.leg = leg
        super().__init__(message)
