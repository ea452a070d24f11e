"""The config of one sweep case: the base config mapping with the varied keys set, through
the same validation as any config."""

from __future__ import annotations

import copy

from ..config import LineDict, merge_over


def with_values(base: dict, values: dict[str, object]) -> LineDict:
    """The base config mapping with each dotted key path set to its value (intermediate
    mappings made where missing; a key k replaces a k_deg given in the base, and the other way
    round)."""
    override = LineDict()
    for path, value in values.items():
        node = override
        parts = path.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, LineDict())
        node[parts[-1]] = value
    return merge_over(copy.deepcopy(base), override)
