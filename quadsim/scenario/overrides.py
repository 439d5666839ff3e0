"""``--set KEY.PATH=VALUE`` overrides, applied to parsed YAML before validation."""

from __future__ import annotations

from typing import Any

from quadsim.errors import ScenarioError
from quadsim.scenario.reading import parse_yaml
from quadsim.scenario.schema import fail


def apply_override(raw: dict, item: str, *, source: str) -> None:
    """Set ``key.path=value`` in the parsed YAML; list entries are addressed by index or name."""
    key, sep, text = item.partition("=")
    if not sep or not key:
        raise ScenarioError(f"--set {item!r}: expected KEY.PATH=VALUE, e.g. plant.mass_scale=1.2")
    if not key.isprintable() or any(c.isspace() for c in key):
        raise ScenarioError(f"--set {item!r}: a key path is dot-separated names, no spaces")
    parts = key.split(".")
    if not all(parts):
        raise ScenarioError(f"--set {item!r}: empty part in key path {key!r}")
    value = parse_yaml(text, source=f"{source}: --set", where=key) if text else None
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
            rest = ".".join(parts[depth:])
            if rest in node:  # a dotted key of the file (``thresholds: {pd.ise: 6}``)
                node[rest] = value
                return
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
