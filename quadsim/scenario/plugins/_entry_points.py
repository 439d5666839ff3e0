"""Controller kinds added by installed packages: the ``quadsim.controllers`` entry-point group.

A package declares, in its ``pyproject.toml``::

    [project.entry-points."quadsim.controllers"]
    my_lqr = "my_package.lqr:LQRController"

and ``kind: my_lqr`` then works in any scenario. The object named is either a bare controller
class (the entry's ``config:`` is passed as keyword arguments, as for ``kind: python``) or a full
plug-in with ``validate`` / ``make`` / ``describe`` (``ControllerPlugin``). Nothing is imported
until a scenario uses the kind, so a broken package cannot break the others. A name that a
built-in kind already has is ignored: built-ins cannot be replaced.
"""

from __future__ import annotations

from importlib import metadata
from pathlib import Path
from typing import Any

from controllers.base import Controller
from controllers.params import DragParams, QuadParams
from quadsim.errors import ScenarioError
from quadsim.scenario.plugins._registry import ControllerPlugin
from quadsim.scenario.plugins._user_code import raised_at
from quadsim.scenario.plugins.python import PythonConfig, check_config, construct
from quadsim.scenario.schema import reject_unknown_keys

GROUP = "quadsim.controllers"


def installed_plugins() -> dict[str, EntryPointPlugin]:
    """Kind -> lazy plug-in for every entry point of the group, in name order."""
    found = {ep.name: ep for ep in metadata.entry_points(group=GROUP)}
    return {name: EntryPointPlugin(found[name]) for name in sorted(found)}


def add_installed(registry: dict[str, Any]) -> list[str]:
    """Add every installed kind to ``registry`` unless the name is taken; return those ignored."""
    ignored = []
    for kind, plugin in installed_plugins().items():
        if kind in registry:
            ignored.append(kind)
        else:
            registry[kind] = plugin
    return ignored


class EntryPointPlugin:
    """A controller kind from an installed package, loaded on first use."""

    def __init__(self, entry_point: metadata.EntryPoint) -> None:
        self.entry_point = entry_point
        dist = getattr(entry_point, "dist", None)
        package = f" (package {dist.name})" if dist is not None else ""
        self.__doc__ = f"installed: {entry_point.value}{package}"
        self._plugin: ControllerPlugin | None = None

    def validate(self, body: dict, *, source: str, where: str, base_dir: Path) -> Any:
        """Load the entry point, then validate the entry with it."""
        return self._load(source, where).validate(
            body, source=source, where=where, base_dir=base_dir
        )

    def make(
        self, config: Any, *, params: QuadParams, drag: DragParams, control_period_s: float
    ) -> Controller:
        """Build the controller (``validate`` has loaded the entry point)."""
        return self._load("", "").make(
            config, params=params, drag=drag, control_period_s=control_period_s
        )

    def describe(self, config: Any) -> dict[str, Any]:
        """The plug-in's description of its configuration."""
        return self._load("", "").describe(config)

    def _load(self, source: str, where: str) -> ControllerPlugin:
        if self._plugin is None:
            try:
                target = self.entry_point.load()
            except Exception as exc:
                prefix = f"{source}: {where}" if source else where
                raise ScenarioError(
                    f"{prefix} kind '{self.entry_point.name}' from {self.entry_point.value} "
                    f"cannot be loaded: {raised_at(exc)}"
                ) from None
            full = all(callable(getattr(target, m, None)) for m in ("validate", "make", "describe"))
            self._plugin = target if full else _ClassPlugin(target, self.entry_point.value)
        return self._plugin


class _ClassPlugin:
    """A bare controller class as a plug-in: the entry's only key is ``config:``."""

    def __init__(self, factory: Any, target: str) -> None:
        self._factory = factory
        self._target = target

    def validate(self, body: dict, *, source: str, where: str, base_dir: Path) -> PythonConfig:
        reject_unknown_keys(body, ("config",), source=source, where=where)
        return check_config(
            self._factory, self._target, body.get("config"), source=source, where=where
        )

    def make(
        self, config: PythonConfig, *, params: QuadParams, drag: DragParams, control_period_s: float
    ) -> Controller:
        return construct(config, params=params, drag=drag, control_period_s=control_period_s)

    def describe(self, config: PythonConfig) -> dict[str, Any]:
        return {"class": config.target, "config": dict(config.kwargs)}
