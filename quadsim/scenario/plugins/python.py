"""``python``: a controller class of your own, named in the scenario file, no package edit.

``class: "module:Class"`` is imported from beside the scenario file first (``module.py`` or a
``module/`` package in the scenario's folder; the working directory for a mapping), then from
``sys.path``; ``config:`` is passed to the constructor as keyword arguments. A constructor that
names ``params`` (``QuadParams``), ``drag`` (``DragParams``) or ``control_period_s`` also gets
the scenario's values. The class only has to follow the ``controllers.Controller`` protocol.

The module is imported and the config is checked against the constructor's signature when the
scenario is loaded, so a mistake fails before any flight; an exception in the user's code names
the file and line (``quadsim.scenario.plugins._user_code``).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from controllers.base import Controller
from controllers.params import DragParams, QuadParams
from quadsim.errors import ScenarioError
from quadsim.scenario.plugins._registry import register
from quadsim.scenario.plugins._user_code import import_user_module, raised_at
from quadsim.scenario.schema import fail, reject_unknown_keys

# Constructor arguments the bench fills in when the constructor names them.
INJECTED = ("params", "drag", "control_period_s")


@dataclass(frozen=True, slots=True)
class PythonConfig:
    """A validated user controller: what to construct and with which keyword arguments.

    Attributes:
        target: ``module:Class`` as written (or the entry point's value).
        factory: The class (or any callable returning a controller).
        kwargs: The ``config:`` mapping.
        injected: Which of ``INJECTED`` the constructor takes.
        where: Scenario file and key path, for errors at construction.
    """

    target: str
    factory: Callable[..., Any]
    kwargs: Mapping[str, Any]
    injected: tuple[str, ...]
    where: str


@register("python")
class PythonPlugin:
    """Your own controller class: class "module:Class" (beside the scenario, then sys.path)."""

    @staticmethod
    def validate(body: dict, *, source: str, where: str, base_dir: Path) -> PythonConfig:
        """Import the module, find the class, check ``config`` against its constructor."""
        reject_unknown_keys(body, ("class", "config"), source=source, where=where)
        target = body.get("class")
        if not isinstance(target, str) or not _is_target(target):
            fail(
                source,
                f"{where}.class",
                f"must be 'module:Class' (e.g. 'my_controller:MyController'), got {target!r}",
            )
        module_name, _, attr = target.partition(":")
        module = import_user_module(module_name, base_dir, source=source, where=f"{where}.class")
        factory: Any = module
        for part in attr.split("."):
            factory = getattr(factory, part, None)
            if factory is None:
                fail(
                    source,
                    f"{where}.class",
                    f"module '{module_name}' ({getattr(module, '__file__', '?')}) has no "
                    f"attribute '{attr}'",
                )
        return check_config(factory, target, body.get("config"), source=source, where=where)

    @staticmethod
    def make(
        config: PythonConfig, *, params: QuadParams, drag: DragParams, control_period_s: float
    ) -> Controller:
        """Construct the user's controller."""
        return construct(config, params=params, drag=drag, control_period_s=control_period_s)

    @staticmethod
    def describe(config: PythonConfig) -> dict[str, Any]:
        """The class and its keyword arguments, for reports."""
        return {"class": config.target, "config": dict(config.kwargs)}


def check_config(
    factory: Any, target: str, config: Any, *, source: str, where: str
) -> PythonConfig:
    """Check that ``factory`` makes controllers and that ``config`` fits its signature.

    Raises:
        ScenarioError: Not a controller class, config not a mapping, or arguments that do not
            fit the constructor (unknown or missing ones).
    """
    if not callable(factory):
        fail(source, f"{where}.class", f"{target} is not a class, got {type(factory).__name__}")
    if isinstance(factory, type) and not _follows_protocol(factory):
        fail(
            source,
            f"{where}.class",
            f"{target} is not a Controller: it needs reset(x0) and __call__(t_s, x, ref) "
            "(see controllers.Controller)",
        )
    config = {} if config is None else config
    if not isinstance(config, Mapping) or not all(isinstance(k, str) for k in config):
        fail(source, f"{where}.config", f"must map argument names to values, got {config!r}")
    clash = sorted(set(config) & set(INJECTED))
    if clash:
        fail(source, f"{where}.config.{clash[0]}", "is supplied by the bench; remove it")
    try:
        signature = inspect.signature(factory)
    except (TypeError, ValueError):  # builtins without a signature: accept, fail at make
        signature = None
    injected = tuple(n for n in INJECTED if signature is not None and n in signature.parameters)
    if signature is not None:
        try:
            signature.bind(**config, **dict.fromkeys(injected))
        except TypeError as exc:
            fail(source, f"{where}.config", f"does not fit {target}{signature}: {exc}")
    return PythonConfig(target, factory, dict(config), injected, f"{source}: {where}")


def construct(
    config: PythonConfig, *, params: QuadParams, drag: DragParams, control_period_s: float
) -> Controller:
    """Call the user's constructor; an exception in it becomes a ScenarioError naming the line.

    Raises:
        ScenarioError: The constructor raised.
    """
    supplied = {"params": params, "drag": drag, "control_period_s": control_period_s}
    kwargs = {**config.kwargs, **{n: supplied[n] for n in config.injected}}
    try:
        return config.factory(**kwargs)
    except Exception as exc:
        raise ScenarioError(
            f"{config.where} constructing {config.target} failed: {raised_at(exc)}"
        ) from None


def _is_target(text: str) -> bool:
    module, sep, attr = text.partition(":")
    parts = [*module.split("."), *attr.split(".")]
    return bool(sep) and all(p.isidentifier() for p in parts)


def _follows_protocol(cls: type) -> bool:
    has_call = any("__call__" in vars(k) for k in cls.__mro__ if k is not object)
    return has_call and callable(getattr(cls, "reset", None))
