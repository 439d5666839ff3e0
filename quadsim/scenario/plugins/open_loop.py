"""``open_loop``: constant rotor speeds (hover trim by default) - a baseline and a test probe."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from controllers.base import Command, CommandKind, State, Trajectory
from controllers.params import DragParams, QuadParams
from quadsim.scenario.plugins._registry import register
from quadsim.scenario.schema import build


@dataclass(frozen=True, slots=True, kw_only=True)
class OpenLoopConfig:
    """Rotor speeds to hold; ``None`` means the nominal hover speed on all four."""

    rotor_speeds_rad_s: tuple[float, float, float, float] | None = None


class OpenLoop:
    """Holds fixed rotor speeds whatever the state: drifts under any disturbance."""

    def __init__(self, speeds_rad_s: np.ndarray, name: str = "open_loop") -> None:
        self.name = name
        self._speeds = speeds_rad_s

    def reset(self, x0: State) -> None:
        """Nothing to forget."""

    def __call__(self, t_s: float, x: State, ref: Trajectory) -> Command:
        """The fixed rotor speeds."""
        return Command(CommandKind.ROTOR_SPEEDS, self._speeds)


@register("open_loop")
class OpenLoopPlugin:
    """Scenario entry ``{kind: open_loop, rotor_speeds_rad_s: [w1, w2, w3, w4]}``."""

    has_solver = False

    @staticmethod
    def validate(body: dict, *, source: str, where: str, base_dir: Path) -> OpenLoopConfig:
        """Check the entry's keys."""
        return build(OpenLoopConfig, body, source=source, where=where)

    @staticmethod
    def make(
        config: OpenLoopConfig, *, params: QuadParams, drag: DragParams, control_period_s: float
    ) -> OpenLoop:
        """Build the controller."""
        speeds = config.rotor_speeds_rad_s or (params.hover_rotor_speed_rad_s,) * 4
        return OpenLoop(np.array(speeds, dtype=float))

    @staticmethod
    def describe(config: OpenLoopConfig) -> dict[str, Any]:
        """Configuration for reports."""
        return {"rotor_speeds_rad_s": config.rotor_speeds_rad_s or "hover"}
