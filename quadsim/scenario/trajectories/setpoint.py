"""Fixed set-points: ``hover`` (hold a position) and ``step`` (jump to one at a given time)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.base import ReferenceSamples
from quadsim.scenario.trajectories._registry import constant_yaw, register, require


@register("hover")
@dataclass(frozen=True, slots=True, kw_only=True)
class Hover:
    """Hold ``position_w`` from t = 0 (a step response when the vehicle starts elsewhere)."""

    position_w: tuple[float, float, float] = (0.0, 0.0, 1.0)
    yaw_rad: float = 0.0

    def sample(self, t_s: np.ndarray) -> ReferenceSamples:
        """Constant position, zero derivatives."""
        t = np.asarray(t_s, dtype=float)
        zero = np.zeros_like(t)
        pos = [zero + c for c in self.position_w]
        return constant_yaw(t, pos, [zero] * 3, [zero] * 3, self.yaw_rad)


@register("step")
@dataclass(frozen=True, slots=True, kw_only=True)
class Step:
    """Hold ``start_w`` until ``step_time_s``, then ``target_w``."""

    start_w: tuple[float, float, float] = (0.0, 0.0, 1.0)
    target_w: tuple[float, float, float] = (1.0, 0.0, 1.0)
    step_time_s: float = 1.0
    yaw_rad: float = 0.0

    def __post_init__(self) -> None:
        require(self.step_time_s >= 0.0, f"step_time_s must be >= 0, got {self.step_time_s}")

    def sample(self, t_s: np.ndarray) -> ReferenceSamples:
        """Piecewise-constant position, zero derivatives (the step is not differentiable)."""
        t = np.asarray(t_s, dtype=float)
        zero = np.zeros_like(t)
        after = t >= self.step_time_s
        pos = [np.where(after, b, a) for a, b in zip(self.start_w, self.target_w, strict=True)]
        return constant_yaw(t, pos, [zero] * 3, [zero] * 3, self.yaw_rad)
