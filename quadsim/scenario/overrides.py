"""``--set KEY.PATH=VALUE`` overrides, applied to parsed YAML before validation."""

from __future__ import annotations

from typing import Any

import yaml

from quadsim.errors import ScenarioError
from quadsim.scenario.schema import fail


def apply_override(raw: dict, item: str, *, source: str) -> None:
    """Set ``key.path=value`` in the parsed YAML; list entries are addressed by index or name."""
    key, sep, text = item.partition("=")
    if not sep or not key:
        raise ScenarioError(f"--set {item!r}: expected KEY.PATH=VALUE, e.g. plant.mass_scale=1.2")
    value = yaml.safe_load(text) if text else None
    parts = key.split(".")
    node: Any = raw
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        here = ".".join(parts[: depth + 1])
        if isinstance(node, list):
            index = _list_index(node, part, where=here, source=source)
            if last:
                node[index] = value
            else:
                node = node[index]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            else:
                node = node.setdefault(part, {})
        else:
            fail(source, here, f"cannot be set: '{'.'.join(parts[:depth])}' is not a section")


def _list_index(node: list, part: str, *, where: str, source: str) -> int:
    if part.isdigit() and int(part) < len(node):
        return int(part)
    for i, entry in enumerate(node):
        if isinstance(entry, dict) and entry.get("name") == part:
            return i
    fail(source, where, f"matches no entry (give an index 0-{len(node) - 1} or a name)")
