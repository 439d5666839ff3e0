"""Reading YAML input (scenario, sweep and gain files, ``--set`` values): one guarded path.

``yaml.safe_load`` alone lets whole classes of mistakes through: a file that is not text ends in
a ``UnicodeDecodeError``, deep nesting in a ``RecursionError``, a repeated key silently keeps
the last value, ``.nan`` and ``.inf`` are numbers like any other, and anchors can make a 1 kB
file name a billion values. Every input file goes through ``read_yaml`` (``parse_yaml`` for a
string), which refuses each of these with one line naming the source, the key path, the value
and what is valid (``docs/scenarios.md``, "Input rules"). The limits are module constants so a
caller can see and test them.
"""

from __future__ import annotations

import copy
import math
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import yaml

from quadsim.scenario.schema import fail

# Far above any real input (the shipped files are < 2 kB and < 6 levels deep), far below what
# exhausts memory or Python's recursion limit (~1000 frames; PyYAML's composer recurses per level).
MAX_FILE_BYTES = 1_000_000
MAX_DEPTH = 64
# Values reachable from the root counting every alias expansion: bounds the walks done on the
# parsed tree (validation, flattening, overrides) however the anchors are arranged.
MAX_VALUES = 100_000
# Parsed documents by text: a sweep loads the same scenario and gain files once per work unit,
# and pure-Python YAML parsing was most of that cost. Only text that passed every check is
# kept (a failure is parsed again so its message names its own source); callers get a copy.
_PARSED_CACHE_LIMIT = 256
_PARSED_TEXT_LIMIT = 64_000
_parsed: dict[str, Any] = {}
_parsed_lock = threading.Lock()
_FAST_LOADER = getattr(yaml, "CSafeLoader", None)  # None where PyYAML was built without libyaml


def read_yaml(
    path: str | Path,
    *,
    what: str,
    source: str | None = None,
    nonfinite_ok: Callable[[str], bool] | None = None,
) -> Any:
    """Read and parse one YAML input file, refusing every malformed-input class at once.

    Args:
        path: The file.
        what: Noun for messages (``scenario``, ``sweep``, ``gain``).
        source: Name to show for the file (default: ``str(path)``).
        nonfinite_ok: Key paths (``plant.x``) that document accepting ``.nan``/``.inf``; by
            default none does.

    Returns:
        The parsed document (plain dicts, lists and scalars).

    Raises:
        ScenarioError: Unreadable, too large, not UTF-8, not YAML, too deep, duplicate key, too
            many values, or a non-finite number.
    """
    source = str(path) if source is None else source
    try:
        with Path(path).open("rb") as handle:
            raw = handle.read(MAX_FILE_BYTES + 1)
    except IsADirectoryError:
        fail(source, "", f"cannot read {what} file: it is a folder")
    except OSError as exc:
        fail(source, "", f"cannot read {what} file ({exc.strerror or exc})")
    if len(raw) > MAX_FILE_BYTES:
        fail(source, "", f"too large for a {what} file (more than {MAX_FILE_BYTES} bytes)")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        fail(
            source,
            "",
            f"not UTF-8 text (byte 0x{raw[exc.start]:02x} at line {line}); "
            f"a {what} file must be a UTF-8 YAML text file",
        )
    return parse_yaml(text, source=source, nonfinite_ok=nonfinite_ok)


def parse_yaml(
    text: str,
    *,
    source: str,
    where: str = "",
    nonfinite_ok: Callable[[str], bool] | None = None,
) -> Any:
    """Parse YAML text with the checks of ``read_yaml`` (used directly for ``--set`` values).

    Args:
        text: The YAML text.
        source: Where it came from, for messages.
        where: Key path of the text's root inside the document (for ``--set``).
        nonfinite_ok: See ``read_yaml``.

    Raises:
        ScenarioError: As ``read_yaml``, except the reading and decoding ones.
    """
    with _parsed_lock:
        cached = _parsed.get(text)
        data = None if cached is None else copy.deepcopy(cached)
    if cached is None:
        data = _parse_checked(text, source, where)
        if len(text) <= _PARSED_TEXT_LIMIT and data is not None:
            with _parsed_lock:  # the API may load scenarios from several threads
                if len(_parsed) >= _PARSED_CACHE_LIMIT:
                    _parsed.pop(next(iter(_parsed)))
                _parsed[text] = copy.deepcopy(data)
    _check_finite(data, source, where, nonfinite_ok or (lambda _: False))
    return data


def _parse_checked(text: str, source: str, where: str) -> Any:
    """Depth, duplicate-key and size checks, then the document (not yet checked for finiteness).

    Text libyaml takes is parsed with it (several times faster than PyYAML's pure-Python
    parser, same nodes, same constructor); text it refuses, or with a character PyYAML's reader
    refuses, goes through PyYAML itself, so every refusal reads exactly as before.
    """
    if _FAST_LOADER is not None and not yaml.reader.Reader.NON_PRINTABLE.search(text):
        try:
            return _compose_checked(_FAST_LOADER, text, source, where)
        except yaml.YAMLError:
            pass
    try:
        return _compose_checked(yaml.SafeLoader, text, source, where)
    except yaml.YAMLError as exc:
        fail(source, where, f"not valid YAML{_at(exc)}: {_problem(exc)}")


def _compose_checked(loader_class: type, text: str, source: str, where: str) -> Any:
    _check_depth(loader_class, text, source)
    loader = loader_class(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_nodes(node, source, where)
        return loader.construct_document(node)
    finally:
        loader.dispose()


def _check_depth(loader_class: type, text: str, source: str) -> None:
    # The event parser is a state machine (no recursion): measure nesting before composing.
    depth = 0
    for event in yaml.parse(text, Loader=loader_class):
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_DEPTH:
                line = event.start_mark.line + 1
                fail(
                    source,
                    "",
                    f"nests too deep at line {line} (more than {MAX_DEPTH} levels of lists or "
                    "mappings)",
                )
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1


def _check_nodes(root: yaml.Node, source: str, where: str) -> None:
    """Refuse duplicate keys (naming the key path) and alias bombs, walking iteratively."""
    stack: list[tuple[yaml.Node, str]] = [(root, where)]
    seen = 0
    while stack:
        node, path = stack.pop()
        seen += 1
        if seen > MAX_VALUES:
            fail(
                source,
                where,
                f"holds more than {MAX_VALUES} values (counting each alias expansion); "
                "a scenario, sweep or gain file needs far fewer",
            )
        if isinstance(node, yaml.MappingNode):
            keys: dict[Any, int] = {}
            for key_node, value_node in node.value:
                key = _key(key_node)
                child = _join(path, key)
                if key in keys and key != "<<":
                    fail(
                        source,
                        child,
                        f"is given twice (lines {keys[key]} and {key_node.start_mark.line + 1}); "
                        "each key may appear once per mapping",
                    )
                keys[key] = key_node.start_mark.line + 1
                stack.append((value_node, child))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((item, f"{path}[{i}]") for i, item in enumerate(node.value))


def _key(node: yaml.Node) -> Any:
    if isinstance(node, yaml.ScalarNode):
        return node.value
    return f"<{node.id} at line {node.start_mark.line + 1}>"


def _check_finite(data: Any, source: str, where: str, ok: Callable[[str], bool]) -> None:
    for path, value in _leaves(data, where):
        if isinstance(value, float) and not math.isfinite(value) and not ok(path):
            fail(
                source,
                path or "(top level)",
                f"is {value!r}: numbers must be finite (no .nan, .inf or overflowing literals)",
            )


def _leaves(data: Any, where: str) -> Iterator[tuple[str, Any]]:
    # Iterative: the tree is already bounded by MAX_DEPTH and MAX_VALUES, but not by recursion.
    stack = [(where, data)]
    while stack:
        path, node = stack.pop()
        if isinstance(node, dict):
            # Reversed onto the stack: the first offender in reading order is reported.
            stack.extend(reversed([(_join(path, str(k)), v) for k, v in node.items()]))
        elif isinstance(node, list):
            stack.extend(reversed([(f"{path}[{i}]", v) for i, v in enumerate(node)]))
        else:
            yield path, node


def _join(path: str, key: Any) -> str:
    return f"{path}.{key}" if path else str(key)


def _at(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    return f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""


def _problem(exc: yaml.YAMLError) -> str:
    if isinstance(exc, yaml.reader.ReaderError):
        return f"character {exc.character!r} is not allowed in YAML text"
    problem = getattr(exc, "problem", None) or str(exc)
    context = getattr(exc, "context", None)
    text = f"{context}: {problem}" if context else problem
    return " ".join(str(text).split())
