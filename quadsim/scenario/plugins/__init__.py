"""Controller plug-ins: how a scenario's ``controllers:`` entry becomes a controller.

A controller of your own needs no file here: ``kind: python`` with ``class: "module:Class"``
(``python.py``) flies any class that follows ``controllers.Controller``, and an installed
package adds kinds through the ``quadsim.controllers`` entry-point group (``_entry_points.py``).

A built-in kind is one new file in this package defining a class decorated with
``@register("kind")`` with three static methods:

- ``validate(body, *, source, where, base_dir) -> config``: check the entry's keys (everything
  but ``kind``, ``name`` and ``paper``) at load time, so mistakes fail before any flight;
- ``make(config, *, params, drag, control_period_s) -> Controller``: build it at run time;
- ``describe(config) -> dict``: the configuration shown in reports.

(``ControllerPlugin`` in ``_registry.py`` is the protocol.)
"""

from __future__ import annotations

import importlib
import pkgutil

from quadsim.scenario.plugins._entry_points import add_installed
from quadsim.scenario.plugins._registry import CONTROLLERS, ControllerPlugin, register

for _module in pkgutil.iter_modules(__path__):
    if not _module.name.startswith("_"):
        importlib.import_module(f"{__name__}.{_module.name}")

add_installed(CONTROLLERS)  # after the built-ins, which an installed package cannot replace

__all__ = ["CONTROLLERS", "ControllerPlugin", "register"]
