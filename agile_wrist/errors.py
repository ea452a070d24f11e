"""Exceptions that carry a user-facing message (the CLI prints them without a traceback)."""

from __future__ import annotations

import numbers
import reprlib

SHOWN = 200  # characters of a value echoed in a message


def _plain(value: object, depth: int = 0) -> object:
    """numpy scalars and arrays as the Python numbers and lists a person writes."""
    if depth > 6:
        return value
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        try:
            return _plain(value.tolist(), depth + 1)
        except (TypeError, ValueError):
            return value
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, (list, tuple)):
        return type(value)(_plain(v, depth + 1) for v in value[:20])
    return value


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxdict, _REPR.maxstring, _REPR.maxother = 4, 8, 8, 120, 120


def show(value: object) -> str:
    """A value as a person writes it, at most about SHOWN characters (bounded even for a YAML
    alias bomb: the repr never walks more than a few levels and items)."""
    text = _REPR.repr(_plain(value))
    return text if len(text) <= SHOWN else text[: SHOWN - 3] + "..."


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
        text = message if message is not None else f"expected {expected}, got {show(got)}"
        super().__init__(f"{where}: {text}")


class MotionError(AgileWristError):
    """The robot cannot follow a motion: unreachable or singular pose at a time, for a leg."""

    def __init__(self, message: str, *, t: float | None = None, leg: str | None = None):
        self.t = t
        self.leg = leg
        super().__init__(message)


class NotIdentifiable(AgileWristError):
    """The logs do not excite the parameters asked for: names them and the motion that would
    (exit 1)."""
