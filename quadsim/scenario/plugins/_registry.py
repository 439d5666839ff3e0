"""Name -> controller plug-in registry, and the protocol every plug-in follows."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

from controllers.base import Controller
from controllers.params import DragParams, QuadParams


class ControllerPlugin(Protocol):
    """How a scenario's ``controllers:`` entry becomes a controller (see the package docstring).

    ``has_solver`` says whether its runs report solver statistics (``solver.*`` metrics), so a
    threshold on them can be checked at load time. A plug-in whose configuration depends on the
    scenario's control period may also define ``check_timing(config, *, control_period_s,
    source, where)``, called at load time (the NMPC's prediction step must equal it).
    """

    has_solver: bool

    @staticmethod
    def validate(body: dict, *, source: str, where: str, base_dir: Path) -> Any:
        """Check the entry at load time; return the validated configuration."""
        ...

    @staticmethod
    def make(
        config: Any, *, params: QuadParams, drag: DragParams, control_period_s: float
    ) -> Controller:
        """Build the controller at run time."""
        ...

    @staticmethod
    def describe(config: Any) -> dict[str, Any]:
        """The configuration as plain data, for reports."""
        ...


# Built-ins register classes; installed packages register lazy-loading instances.
CONTROLLERS: dict[str, type[ControllerPlugin] | ControllerPlugin] = {}


def register(kind: str) -> Callable[[type], type]:
    """Class decorator: make the plug-in available as ``kind:`` in scenario files."""

    def wrap(cls: type) -> type:
        if kind in CONTROLLERS:
            raise ValueError(f"controller kind '{kind}' registered twice")
        CONTROLLERS[kind] = cls
        return cls

    return wrap
