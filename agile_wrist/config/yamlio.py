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


MAX_BYTES = 10_000_000  # a config is a few kB; a table of motion belongs in a CSV file
MAX_DEPTH = 64  # mappings and lists nested deeper than any config needs
MAX_EXPANDED = 1_000_000  # nodes, counting every alias as the copy it stands for


class _LineLoader(yaml.SafeLoader):
    """SafeLoader building LineDict mappings; a key given twice is an error, not 'last one
    wins'; nesting is bounded (MAX_DEPTH) before Python's recursion limit is reached."""

    _depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise ConfigError(
                    "YAML",
                    f"at most {MAX_DEPTH} levels of nesting",
                    None,
                    mark.line + 1,
                    message=f"nested deeper than {MAX_DEPTH} levels",
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _expanded_size(node, memo: dict) -> int:
    """Nodes of the document with every alias counted as a copy (aliases share nodes)."""
    key = id(node)
    if key in memo:
        return memo[key]
    memo[key] = 1  # a cycle counts once
    size = 1
    if isinstance(node, yaml.SequenceNode):
        size += sum(_expanded_size(v, memo) for v in node.value)
    elif isinstance(node, yaml.MappingNode):
        size += sum(_expanded_size(k, memo) + _expanded_size(v, memo) for k, v in node.value)
    memo[key] = size
    return size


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
    data = _parse(_read_text(path), str(path))
    if data is None:
        data = LineDict()
    if not isinstance(data, dict):
        looks = ""
        if isinstance(data, str) and "," in data.splitlines()[0] if data else False:
            looks = ": this looks like a CSV table, not a YAML config"
        raise ConfigError(
            "(top level)",
            "a mapping of sections such as 'robot:'",
            type(data).__name__,
            1,
            source=str(path),
            message=f"expected a mapping of sections such as 'robot:', got a "
            f"{type(data).__name__}{looks}",
        )
    return data


def _read_text(path: Path) -> str:
    """The file's text, at most MAX_BYTES of it."""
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
    if len(text) > MAX_BYTES:
        raise ConfigError(
            str(path),
            f"at most {MAX_BYTES // 1_000_000} MB",
            len(text),
            source=None,
            message=f"{len(text) / 1e6:.3g} MB is more than a config should hold "
            f"(at most {MAX_BYTES // 1_000_000} MB; put long tables in CSV files)",
        )
    return text


def _compose(text: str):
    """The document built from `text`, refused where its aliases expand past MAX_EXPANDED."""
    loader = _LineLoader(text)
    try:
        node = loader.get_single_node()
        if node is not None and _expanded_size(node, {}) > MAX_EXPANDED:
            raise ConfigError(
                "YAML",
                f"at most {MAX_EXPANDED} nodes",
                None,
                node.start_mark.line + 1,
                message=f"the document expands to more than {MAX_EXPANDED} nodes through "
                "its aliases (&anchor / *alias): refused",
            )
        return loader.construct_document(node) if node is not None else None
    finally:
        loader.dispose()


def _parse(text: str, source: str):
    """The YAML document of `text`, every failure a ConfigError naming `source` and a line."""
    try:
        return _compose(text)
    except RecursionError:
        raise ConfigError(
            "YAML",
            "a document nested less deeply",
            None,
            source=source,
            message="nested too deeply to read",
        ) from None
    except ConfigError as exc:
        exc.source = source
        raise ConfigError(
            exc.path,
            exc.expected,
            None,
            exc.line,
            source=source,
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
            source=source,
            message=f"malformed YAML: {problem}",
        ) from None
    except yaml.YAMLError as exc:
        raise ConfigError(
            "YAML", "well-formed YAML", None, source=source, message=f"malformed YAML: {exc}"
        ) from None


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
