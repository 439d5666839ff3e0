"""Name -> controller plug-in registry."""

from __future__ import annotations

from collections.abc import Callable

CONTROLLERS: dict[str, type] = {}


def register(kind: str) -> Callable[[type], type]:
    """Class decorator: make the plug-in available as ``kind:`` in scenario files."""

    def wrap(cls: type) -> type:
        if kind in CONTROLLERS:
            raise ValueError(f"controller kind '{kind}' registered twice")
        CONTROLLERS[kind] = cls
        return cls

    return wrap
