"""Controller plug-ins: how a scenario's ``controllers:`` entry becomes a controller.

A new controller is one new file in this package defining a class decorated with
``@register("kind")`` with two static methods:

- ``validate(body, *, source, where, base_dir) -> config``: check the entry's keys (everything
  but ``kind`` and ``name``) at load time, so mistakes fail before any flight;
- ``make(config, *, params, drag, control_period_s) -> Controller``: build it at run time.

``describe(config) -> dict`` gives the configuration shown in reports (``ControllerPlugin``
in ``_registry.py`` is the protocol).
"""

from __future__ import annotations

import importlib
import pkgutil

from quadsim.scenario.plugins._registry import CONTROLLERS, ControllerPlugin, register

for _module in pkgutil.iter_modules(__path__):
    if not _module.name.startswith("_"):
        importlib.import_module(f"{__name__}.{_module.name}")

__all__ = ["CONTROLLERS", "ControllerPlugin", "register"]
