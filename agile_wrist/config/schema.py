"""A small validating reader over YAML mappings.

Every accessor names the full key path and line in its error, and `finish()` rejects keys
that nobody asked for, so a typo is never silently ignored.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError, show
from .yamlio import LineDict

_MISSING = object()


def _is_number(x: object) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


@dataclass(frozen=True)
class _Range:
    """The bounds of a number, in SI units, with the scale and unit the config writes it in
    (degrees for a `_deg` key)."""

    minimum: float | None = None
    maximum: float | None = None
    strict_min: bool = False
    strict_max: bool = False
    scale: float = 1.0
    unit: str = ""

    def violated_by(self, x: float) -> str | None:
        """What was expected, where x (SI) breaks a bound; None where it does not."""
        lo, hi = self.minimum, self.maximum
        lo_bad = lo is not None and (x <= lo if self.strict_min else x < lo)
        hi_bad = hi is not None and (x >= hi if self.strict_max else x > hi)
        if not (lo_bad or hi_bad):
            return None
        parts = []
        if lo is not None:
            parts.append(f"{'>' if self.strict_min else '>='} {lo / self.scale:g}")
        if hi is not None:
            parts.append(f"{'<' if self.strict_max else '<='} {hi / self.scale:g}")
        return f"a number {' and '.join(parts)}{self.unit}"


class Section:
    """A mapping at key path `path`, read key by key."""

    def __init__(
        self, data: object, path: str, *, line: int | None = None, source: str | None = None
    ):
        self.path = path
        self.source = source
        if data is None:
            data = LineDict()
        if not isinstance(data, dict):
            raise ConfigError(path, "a mapping (key: value pairs)", data, line, source=source)
        self.data = data
        self.line = getattr(data, "line", None) or line
        self._used: set[str] = set()

    # -- plumbing ---------------------------------------------------------------------------
    def key_path(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def line_of(self, key: str) -> int | None:
        if isinstance(self.data, LineDict):
            return self.data.line_of(key)
        return self.line

    def error(
        self, key: str, expected: str, got: object, message: str | None = None
    ) -> ConfigError:
        """The error of `key` of this section, naming its path and line."""
        return ConfigError(
            self.key_path(key),
            expected,
            got,
            self.line_of(key),
            source=self.source,
            message=message,
        )

    def missing(
        self, key: str, expected: str = "this key to be given", why: str = ""
    ) -> ConfigError:
        """The error of a required `key` this section lacks (named at the section's line)."""
        return ConfigError(
            self.key_path(key),
            expected,
            None,
            self.line,
            source=self.source,
            message="required key is missing" + (f": {why}" if why else ""),
        )

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default: object = _MISSING) -> object:
        self._used.add(key)
        if key in self.data:
            return self.data[key]
        if default is _MISSING:
            raise self.missing(key)
        return default

    def section(self, key: str, *, required: bool = False) -> Section | None:
        if not self.has(key):
            if required:
                self.raw(key)  # raises "required key is missing"
            self._used.add(key)
            return None
        value = self.raw(key)
        if value is None:
            value = LineDict()
        return Section(value, self.key_path(key), line=self.line_of(key), source=self.source)

    def allow(self, *keys: str) -> None:
        """Declare keys valid here that this reading did not ask for (so that an unknown key's
        message lists them)."""
        self._used.update(keys)

    def finish(self) -> None:
        """Raise on the first key that was not read: unknown keys are errors, so a typo is
        never silently ignored. The message lists the keys valid here and the closest one."""
        for key in self.data:
            if key not in self._used:
                known = sorted(self._used)
                close = difflib.get_close_matches(str(key), known, n=1, cutoff=0.6)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise ConfigError(
                    self.key_path(str(key)),
                    "a known key",
                    key,
                    self.line_of(key),
                    source=self.source,
                    message=f"unknown key {show(str(key))}{hint}; the keys valid here: "
                    f"{', '.join(known) or 'none'}",
                )

    def require_pair(self, key_a: str, has_a: bool, key_b: str, has_b: bool, hint: str) -> None:
        """Raise where exactly one of two keys that only make sense together is given."""
        if has_a == has_b:
            return
        given, other = (key_a, key_b) if has_a else (key_b, key_a)
        raise ConfigError(
            self.key_path(other),
            f"{other} together with {given}",
            None,
            self.line_of(given),
            source=self.source,
            message=f"{given} is given without {other}: {hint}",
        )

    # -- typed accessors --------------------------------------------------------------------
    def number(
        self,
        key: str,
        default: object = _MISSING,
        *,
        minimum: float | None = None,
        maximum: float | None = None,
        strict_min: bool = False,
        strict_max: bool = False,
        scale: float = 1.0,
        unit: str = "",
    ) -> float:
        value = self.raw(key, default)
        return self._check_number(
            key, value, _Range(minimum, maximum, strict_min, strict_max, scale, unit)
        )

    def _check_number(self, key, value, bounds: _Range):
        """`value` as a float in SI units, within `bounds`, or the error naming `key`."""
        if not _is_number(value) or not math.isfinite(value):
            raise self.error(key, f"a finite number{bounds.unit}", value)
        x = float(value) * bounds.scale
        problem = bounds.violated_by(x)
        if problem:
            raise self.error(key, problem, value)
        return x

    def integer(
        self,
        key: str,
        default: object = _MISSING,
        *,
        minimum: int | None = None,
        maximum: int | None = None,
        why: str = "",
    ) -> int:
        """An integer; above `maximum` the message says `why` (what it would cost)."""
        value = self.raw(key, default)
        if isinstance(value, float) and value.is_integer() and abs(value) < 2**53:
            value = int(value)  # 1e6 is how engineers write a million
        if not isinstance(value, int) or isinstance(value, bool):
            raise self.error(key, "an integer", value)
        if minimum is not None and value < minimum:
            raise self.error(key, f"an integer >= {minimum}", value)
        if maximum is not None and value > maximum:
            raise ConfigError(
                self.key_path(key),
                f"an integer <= {maximum:,}",
                value,
                self.line_of(key),
                source=self.source,
                message=f"{value:,} is more than this tool allows here (at most {maximum:,})"
                + (f": {why}" if why else ""),
            )
        return int(value)

    def existing_file(self, key: str, folder: Path, expected: str) -> Path:
        """The file `key` names, relative to `folder` unless absolute; `expected` (e.g. "an
        existing CSV file (relative to the config's folder)") is the error if it is none."""
        name = self.string(key)
        path = Path(name) if Path(name).is_absolute() else Path(folder) / name
        if not path.is_file():
            raise self.error(key, expected, name)
        return path

    def string(
        self, key: str, default: object = _MISSING, *, choices: Sequence[str] | None = None
    ) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str):
            raise self.error(key, "a string", value)
        if choices is not None and value not in choices:
            raise self.error(key, "one of " + " | ".join(choices), value)
        return value

    def vector(
        self, key: str, n: int, default: object = _MISSING, *, scale: float = 1.0, unit: str = ""
    ) -> np.ndarray:
        value = self.raw(key, default)
        return self._check_vector(key, value, n, scale, unit)

    def _check_vector(self, key, value, n, scale, unit):
        if isinstance(value, np.ndarray):
            return value.astype(float) * scale
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise self.error(key, f"a list of {n} numbers{unit}", value)
        if not all(_is_number(v) and math.isfinite(v) for v in value):
            raise self.error(key, f"a list of {n} finite numbers{unit}", value)
        return np.array(value, dtype=float) * scale

    def matrix3(self, key: str) -> np.ndarray:
        value = self.raw(key)
        ok = (
            isinstance(value, (list, tuple))
            and len(value) == 3
            and all(isinstance(row, (list, tuple)) and len(row) == 3 for row in value)
            and all(_is_number(v) and math.isfinite(v) for row in value for v in row)
        )
        if not ok:
            raise self.error(key, "a 3x3 matrix of finite numbers, [[..], [..], [..]]", value)
        return np.array(value, dtype=float)

    def angle(
        self,
        key: str,
        default: object = _MISSING,
        *,
        n: int | None = None,
        minimum: float | None = None,
        maximum: float | None = None,
        strict: bool = False,
    ) -> float | np.ndarray:
        """An angle in radians from `key` (radians) or `key_deg` (degrees); both is an error."""
        key_deg = key + "_deg"
        if self.has(key) and self.has(key_deg):
            self._used.update((key, key_deg))
            raise ConfigError(
                self.key_path(key_deg),
                f"either {key} (rad) or {key_deg} (deg)",
                None,
                self.line_of(key_deg),
                source=self.source,
                message=f"give either {key} (radians) or {key_deg} (degrees), not both",
            )
        if not self.has(key) and not self.has(key_deg):
            self._used.update((key, key_deg))
            if default is _MISSING:
                raise ConfigError(
                    self.key_path(key_deg),
                    "this key to be given",
                    None,
                    self.line,
                    source=self.source,
                    message=f"required key is missing ({key_deg} or {key})",
                )
            return default
        if self.has(key_deg):
            use, scale, unit, value = key_deg, math.pi / 180.0, " (degrees)", self.raw(key_deg)
        else:
            use, scale, unit, value = key, 1.0, " (radians)", self.raw(key)
        if n is None:
            bounds = _Range(minimum, maximum, strict, strict, scale, unit)
            return self._check_number(use, value, bounds)
        vec = self._check_vector(use, value, n, scale, unit)
        for x in vec:
            lo_bad = minimum is not None and (x <= minimum if strict else x < minimum)
            hi_bad = maximum is not None and (x >= maximum if strict else x > maximum)
            if lo_bad or hi_bad:
                raise self.error(
                    use, f"values between {minimum / scale:g} and {maximum / scale:g}{unit}", value
                )
        return vec
