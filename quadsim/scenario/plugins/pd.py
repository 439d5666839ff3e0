"""``pd``: the paper's cascaded PD (eq. 3-11) with gains from a gain file."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from controllers.params import DragParams, QuadParams
from controllers.pd.law import CascadedPD, PDGains, PDOptions
from quadsim.scenario.gains import read_gain_file, resolve_gains
from quadsim.scenario.plugins._registry import register
from quadsim.scenario.schema import build, fail


@dataclass(frozen=True, slots=True, kw_only=True)
class PDEntry:
    """Scenario keys of a ``pd`` entry.

    Attributes:
        gains: A shipped gain file's name (``table1_helical``, see ``quadsim list``) or a gain
            file's path, relative to the scenario file (``gains/pd_table1_helical.yaml``).
        options: Choices the paper leaves open (``controllers.pd.law.PDOptions``).
    """

    gains: str
    options: PDOptions = field(default_factory=PDOptions)


@dataclass(frozen=True, slots=True)
class PDConfig:
    """A validated ``pd`` entry: the gains are already read."""

    gains: PDGains
    gains_file: Path
    options: PDOptions


@register("pd")
class PDPlugin:
    """Cascaded PD of the paper; rotor-speed output (keys: gains, options)."""

    has_solver = False

    @staticmethod
    def validate(body: dict, *, source: str, where: str, base_dir: Path) -> PDConfig:
        """Check the keys and read the gain file now, so a bad file fails at load time."""
        entry = build(PDEntry, body, source=source, where=where)
        try:
            path = resolve_gains(entry.gains, base_dir)
        except KeyError as exc:
            fail(source, f"{where}.gains", exc.args[0])
        gains = read_gain_file(path, context=f"{source}: {where}.gains")
        return PDConfig(gains, path, entry.options)

    @staticmethod
    def make(
        config: PDConfig, *, params: QuadParams, drag: DragParams, control_period_s: float
    ) -> CascadedPD:
        """Build the controller (the PD needs no drag model)."""
        return CascadedPD(config.gains, params, options=config.options)

    @staticmethod
    def describe(config: PDConfig) -> dict[str, Any]:
        """Gains, their file and the options, for reports."""
        options = {
            k: (v.value if hasattr(v, "value") else v) for k, v in asdict(config.options).items()
        }
        return {
            "gains_file": config.gains_file.name,
            "gains": asdict(config.gains),
            "options": options,
        }
