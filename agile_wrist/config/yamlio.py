"""YAML loading that remembers the line of every mapping key and rejects duplicate keys.

Validation errors can then point at `line N` of the user's file, not only at a key path.
"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from ..errors import ConfigError


class LineDict(dict):
    """A dict from YAML that knows the (1-based) line of each key and of itself."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.key_lines: dict[str, int] = {}
        self.line: int | None = None

    def line_of(self, key: str) -> int | None:
        return self.key_lines.get(key, self.line)


class _LineLoader(yaml.SafeLoader):
    """SafeLoader building LineDict mappings; a key given twice is an error, not 'last one wins'."""


def _construct_mapping(loader: _LineLoader, node: yaml.MappingNode, deep: bool = False) -> LineDict:
    loader.flatten_mapping(node)
    out = LineDict()
    out.line = node.start_mark.line + 1
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        line = key_node.start_mark.line + 1
        if key in out:
            raise ConfigError(
                str(key),
                "each key once",
                None,
                line,
                message=f"key given twice (first on line {out.key_lines[key]})",
            )
        out[key] = loader.construct_object(value_node, deep=True)
        out.key_lines[key] = line
    return out


_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)

# YAML 1.1 (PyYAML) reads 2e-5 or 1E3 without a decimal point as strings; YAML 1.2 and every
# engineer read them as numbers. Resolve those forms as floats too.
_LineLoader.yaml_implicit_resolvers = {
    key: list(value) for key, value in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_LineLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def load_yaml(path: str | Path) -> LineDict:
    """Read a YAML file into LineDicts. Raises ConfigError naming the file and `line N`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(
            str(path), "an existing config file", None, message="no such file"
        ) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(
            str(path), "a readable UTF-8 text file", None, message=f"cannot read it ({exc})"
        ) from None
    try:
        data = yaml.load(text, Loader=_LineLoader)  # noqa: S506 - SafeLoader subclass
    except ConfigError as exc:
        exc.source = str(path)
        raise ConfigError(
            exc.path,
            exc.expected,
            None,
            exc.line,
            source=str(path),
            message=str(exc).split(": ", 1)[1],
        ) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = exc.problem or exc.context or "malformed YAML"
        raise ConfigError(
            "YAML",
            "well-formed YAML",
            None,
            line,
            source=str(path),
            message=f"malformed YAML: {problem}",
        ) from None
    except yaml.YAMLError as exc:
        raise ConfigError(
            "YAML", "well-formed YAML", None, source=str(path), message=f"malformed YAML: {exc}"
        ) from None
    if data is None:
        data = LineDict()
    if not isinstance(data, dict):
        raise ConfigError(
            "(top level)",
            "a mapping of sections such as 'robot:'",
            type(data).__name__,
            1,
            source=str(path),
        )
    return data


def merge_over(base: dict | None, over: dict) -> LineDict:
    """`over` merged into `base`, recursively for mappings: the keys `over` gives replace
    those of `base` (a key `k` also replaces `k_deg` and the other way round, so a plant
    may give an angle in either unit), and each key keeps the line it was written on."""
    out = LineDict()
    base = base if isinstance(base, dict) else LineDict()
    out.line = getattr(over, "line", None) or getattr(base, "line", None)

    def twin(key):
        key = str(key)
        return key[: -len("_deg")] if key.endswith("_deg") else key + "_deg"

    replaced = {twin(k) for k in over}
    for key, value in base.items():
        if key in replaced and key not in over:
            continue
        out[key] = value
        out.key_lines[key] = base.line_of(key) if isinstance(base, LineDict) else None
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            value = merge_over(out[key], value)
        out[key] = value
        out.key_lines[key] = over.line_of(key) if isinstance(over, LineDict) else None
    return out
