"""Build frozen dataclasses from parsed YAML, with one clear message per mistake.

Every scenario section (and every plug-in's configuration) is a dataclass whose field names are
the YAML keys. ``build`` rejects unknown keys (suggesting the nearest valid one), checks and
coerces types from the annotations, and turns range errors raised in ``__post_init__`` into a
``ScenarioError`` that names the file and the key path.
"""

from __future__ import annotations

import dataclasses
import difflib
import enum
import functools
import math
import types
import typing
from collections.abc import Mapping, Sequence
from typing import Any, TypeVar

from quadsim.errors import ScenarioError

T = TypeVar("T")


def fail(source: str, where: str, message: str) -> typing.NoReturn:
    """Raise the bench's standard configuration error: ``source: where message``."""
    prefix = f"{source}: " if source else ""
    key = f"{where} " if where else ""
    raise ScenarioError(f"{prefix}{key}{message}")


def build(cls: type[T], data: Any, *, source: str, where: str) -> T:
    """Construct ``cls`` from ``data`` (a mapping), validating keys, types and ranges.

    Args:
        cls: A dataclass; its fields are the accepted keys, defaults make keys optional.
        data: Parsed YAML (``None`` means "all defaults").
        source: File the data came from, for messages.
        where: Key path of ``data`` inside the file (``plant.wind``), for messages.

    Returns:
        The validated instance.

    Raises:
        ScenarioError: Unknown or missing key, wrong type, or out-of-range value.
    """
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        fail(source, where or "(top level)", f"must be a mapping, got {_describe(data)}")
    hints, fields = _schema_of(cls)
    reject_unknown_keys(data, fields, source=source, where=where)
    values = {}
    for name, field in fields.items():
        path = _join(where, name)
        if name in data:
            values[name] = coerce(hints[name], data[name], source=source, where=path)
        elif _has_default(field):
            continue
        else:
            fail(source, path, "is required")
    try:
        return cls(**values)
    except ScenarioError:
        raise
    except ValueError as exc:
        message = str(exc)
        first = message.split(" ", 1)[0].removeprefix(f"{cls.__name__}.")
        # Range checks start with the offending field's name (or Class.field): report its path.
        if first in fields and " " in message:
            fail(source, _join(where, first), message.split(" ", 1)[1])
        fail(source, f"{where}:" if where else "", message)


@functools.cache
def _schema_of(cls: type) -> tuple[dict[str, Any], dict[str, dataclasses.Field]]:
    """A dataclass's resolved annotations and init fields (resolving them was most of a build)."""
    return typing.get_type_hints(cls), {f.name: f for f in dataclasses.fields(cls) if f.init}


def flatten_keys(node: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested mappings as one level of dotted keys: ``{a: {b: 1}}`` -> ``{"a.b": 1}``.

    Raises:
        KeyError: One dotted key reached twice (``{a.b: 1, a: {b: 2}}``); the argument is the
            key.
    """
    flat: dict[str, Any] = {}
    for key, value in node.items():
        path = f"{prefix}{key}"
        leaves = flatten_keys(value, f"{path}.") if isinstance(value, Mapping) else {path: value}
        for sub, leaf in leaves.items():
            if sub in flat:
                raise KeyError(sub)
            flat[sub] = leaf
    return flat


def reject_unknown_keys(
    data: Mapping[str, Any], valid: Sequence[str], *, source: str, where: str
) -> None:
    """Fail on the first key of ``data`` not in ``valid``, suggesting the closest valid one."""
    for key in data:
        if key not in valid:
            fail(source, _join(where, str(key)), f"is not a valid key; {_suggest(key, valid)}")


def coerce(tp: Any, value: Any, *, source: str, where: str) -> Any:
    """Check ``value`` against the annotation ``tp`` and convert it (lists to tuples, ...)."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(tp)
        if value is None and type(None) in options:
            return None
        errors = []
        for option in options:
            if option is type(None):
                continue
            try:
                return coerce(option, value, source=source, where=where)
            except ScenarioError as exc:
                errors.append(str(exc))
        fail(source, where, f"has the wrong type: {_describe(value)}; expected {_name(tp)}")
    if dataclasses.is_dataclass(tp):
        return build(tp, value, source=source, where=where)
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        valid = [m.value for m in tp]
        if value not in valid:
            fail(source, where, f"must be one of {', '.join(map(str, valid))}; got {value!r}")
        return tp(value)
    if origin is tuple:
        return _coerce_tuple(tp, value, source=source, where=where)
    if origin in (dict, Mapping) or tp in (dict, Mapping):
        if not isinstance(value, Mapping):
            fail(source, where, f"must be a mapping, got {_describe(value)}")
        return dict(value)
    return _coerce_scalar(tp, value, source=source, where=where)


def _coerce_tuple(tp: Any, value: Any, *, source: str, where: str) -> tuple:
    args = typing.get_args(tp)
    if not isinstance(value, list | tuple):
        fail(source, where, f"must be a list, got {_describe(value)}")
    if len(args) == 2 and args[1] is Ellipsis:
        item_types = [args[0]] * len(value)
    else:
        item_types = list(args)
        if len(value) != len(item_types):
            fail(source, where, f"must have {len(item_types)} entries, got {len(value)}")
    return tuple(
        coerce(t, v, source=source, where=f"{where}[{i}]")
        for i, (t, v) in enumerate(zip(item_types, value, strict=True))
    )


def _coerce_scalar(tp: Any, value: Any, *, source: str, where: str) -> Any:
    if tp is Any:
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            fail(source, where, f"must be a number, got {_describe(value)}")
        try:
            number = float(value)
        except OverflowError:
            number = math.inf
        if not math.isfinite(number):
            fail(source, where, f"must be a finite number, got {value!r}")
        return number
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            fail(source, where, f"must be an integer, got {_describe(value)}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            fail(source, where, f"must be true or false, got {_describe(value)}")
        return value
    if tp is str:
        if not isinstance(value, str):
            fail(source, where, f"must be a string, got {_describe(value)}")
        return value
    raise TypeError(f"schema cannot check annotation {tp!r} at {where}")


def _has_default(field: dataclasses.Field) -> bool:
    return (
        field.default is not dataclasses.MISSING or field.default_factory is not dataclasses.MISSING
    )


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def _suggest(key: Any, valid: Sequence[str]) -> str:
    close = difflib.get_close_matches(str(key), list(valid), n=1)
    hint = f"did you mean '{close[0]}'? " if close else ""
    return f"{hint}valid keys: {', '.join(valid)}"


def _describe(value: Any) -> str:
    return f"{value!r} ({type(value).__name__})"


def _name(tp: Any) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")
