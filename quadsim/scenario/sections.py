"""Fixed sections of a scenario file: plant, estimator, initial_state, metrics and divergence.

Each is a frozen dataclass whose fields are the YAML keys; range checks in ``__post_init__`` raise
``ValueError`` starting with the field name, which ``quadsim.scenario.schema.build`` turns into
a message with the full key path. The schema is documented in ``docs/scenarios.md``.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from controllers.base import State
from controllers.estimation.config import EKFConfig
from quadsim.plants.base import PlantEffects
from quadsim.plants.factory import PlantKind


@dataclass(frozen=True, slots=True, kw_only=True)
class PlantSpec(PlantEffects):
    """The ``plant:`` section: which plant, its model file, and every ``PlantEffects`` field."""

    kind: PlantKind = PlantKind.MUJOCO
    model: str | None = None

    def __post_init__(self) -> None:
        PlantEffects.__post_init__(self)  # zero-argument super() fails on slotted dataclasses
        if self.kind is PlantKind.ANALYTIC and (
            self.physics_effects or self.mass_properties.value != "params"
        ):
            on = ", ".join(self.physics_effects) or "mass_properties: file"
            raise ValueError(
                f"kind analytic cannot fly {on} (MuJoCo-only physics); use kind: mujoco"
            )


class EstimatorKind(enum.StrEnum):
    """What every controller of the scenario is handed (``docs/estimation.md``)."""

    TRUTH = "truth"  # the plant's state, plus plant.noise if set (the bench's original loop)
    EKF = "ekf"  # the EKF's estimate from plant.sensors samples


@dataclass(frozen=True, slots=True, kw_only=True)
class EstimatorSpec:
    """The ``estimator:`` section, applied to every controller of the scenario (a fair test).

    Attributes:
        kind: ``truth`` (default) or ``ekf``.
        config: ``EKFConfig`` fields (used with ``kind: ekf``).
    """

    kind: EstimatorKind = EstimatorKind.TRUTH
    config: EKFConfig = field(default_factory=EKFConfig)


@dataclass(frozen=True, slots=True, kw_only=True)
class InitialState:
    """The ``initial_state:`` section; the paper starts at rest at the origin."""

    pos_w: tuple[float, float, float] = (0.0, 0.0, 0.0)
    vel_w: tuple[float, float, float] = (0.0, 0.0, 0.0)
    euler_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    omega_b: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        # Generous physical bounds: beyond them the first physics step overflows or a typo is
        # certain. Pitch stays off +/- pi/2, where the ZYX angles are singular.
        limits = {"pos_w": 1.0e4, "vel_w": 1.0e3, "omega_b": 1.0e3}
        for name, limit in limits.items():
            if max(abs(v) for v in getattr(self, name)) > limit:
                raise ValueError(
                    f"{name} entries must be within +/-{limit:g}, got {getattr(self, name)}"
                )
        roll, pitch, yaw = self.euler_rad
        if abs(roll) > np.pi or abs(pitch) >= np.pi / 2 or abs(yaw) > np.pi:
            raise ValueError(
                f"euler_rad must be roll, yaw in [-pi, pi] and pitch in (-pi/2, pi/2), "
                f"got {self.euler_rad}"
            )

    def to_state(self) -> State:
        """As a ``State``."""
        return State(
            *(
                np.array(v, dtype=float)
                for v in (self.pos_w, self.vel_w, self.euler_rad, self.omega_b)
            )
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class MetricSpec:
    """Choices in the metric definitions (``docs/metrics.md``)."""

    settling_band_fraction: float = 0.02
    settling_band_min_m: float = 0.01
    steady_state_window_s: float = 10.0

    def __post_init__(self) -> None:
        if not 0.0 < self.settling_band_fraction < 1.0:
            raise ValueError(
                f"settling_band_fraction must be in (0, 1), got {self.settling_band_fraction}"
            )
        if self.steady_state_window_s <= 0.0 or self.settling_band_min_m < 0.0:
            raise ValueError("steady_state_window_s must be > 0 and settling_band_min_m >= 0")


@dataclass(frozen=True, slots=True, kw_only=True)
class DivergenceSpec:
    """When a run is stopped and marked diverged (besides a non-finite state)."""

    max_position_error_m: float = 50.0
    max_tilt_rad: float = 1.4

    def __post_init__(self) -> None:
        if self.max_position_error_m <= 0.0 or not 0.0 < self.max_tilt_rad < 1.5708:
            raise ValueError("max_position_error_m must be > 0 and max_tilt_rad in (0, pi/2)")
