"""Horizontal circle at constant altitude."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.base import ReferenceSamples
from quadsim.scenario.trajectories._registry import circular_xy, constant_yaw, register, require


@register("circle")
@dataclass(frozen=True, slots=True, kw_only=True)
class Circle:
    """``p(t) = c + [R cos(w t + phase), R sin(w t + phase), altitude]``."""

    radius_m: float = 2.0
    angular_rate_rad_s: float = 0.5
    altitude_m: float = 1.0
    center_w: tuple[float, float] = (0.0, 0.0)
    phase_rad: float = 0.0
    yaw_rad: float = 0.0

    def __post_init__(self) -> None:
        require(self.radius_m > 0.0, f"radius_m must be > 0, got {self.radius_m}")

    def sample(self, t_s: np.ndarray) -> ReferenceSamples:
        """Analytic position, velocity and acceleration at ``t_s``."""
        t = np.asarray(t_s, dtype=float)
        pos, vel, acc = circular_xy(
            t, self.radius_m, self.angular_rate_rad_s, self.phase_rad, self.center_w
        )
        zero = np.zeros_like(t)
        pos.append(zero + self.altitude_m)
        vel.append(zero)
        acc.append(zero)
        return constant_yaw(t, pos, vel, acc, self.yaw_rad)
