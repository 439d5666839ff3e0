"""Sweep axis values: grid ranges, random distributions, wind axes and ``--set`` formatting.

Kept apart from ``quadsim.sweep.spec`` (the file format and its expansion) because these are the
pieces that decide the exact numbers a run is flown with, and so its ``run_id``.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import yaml

from quadsim.scenario.schema import coerce, fail

WIND_SPEED = "wind_speed_m_s"
WIND_DIRECTION = "wind_direction_deg"
WIND_KEY = "plant.wind.mean_w"
_SIGNIFICANT = 6  # random samples are rounded so replay commands stay short and exact


class Dist(enum.StrEnum):
    """Distributions a random axis can be drawn from."""

    UNIFORM = "uniform"
    NORMAL = "normal"
    LOG_UNIFORM = "log_uniform"


MAX_GRID_VALUES = 10_000


@dataclass(frozen=True, slots=True, kw_only=True)
class RangeSpec:
    """A grid axis ``{start, stop, num}``: ``num`` evenly spaced values, both ends included."""

    start: float
    stop: float
    num: int

    def __post_init__(self) -> None:
        # The sweep's run limit (spec.MAX_SWEEP_RUNS) is checked later, on the product of every
        # axis; this bound keeps one axis from allocating gigabytes before that check.
        if not 1 <= self.num <= MAX_GRID_VALUES:
            raise ValueError(f"num must be >= 1 (and <= {MAX_GRID_VALUES}), got {self.num}")

    def values(self) -> tuple[float, ...]:
        """The grid values, rounded to 12 digits so ``0.1 * 3`` prints as ``0.3``."""
        return tuple(float(f"{v:.12g}") for v in np.linspace(self.start, self.stop, self.num))


@dataclass(frozen=True, slots=True, kw_only=True)
class AxisDist:
    """One random axis of a sweep.

    ``uniform`` and ``log_uniform`` use ``low``/``high``; ``normal`` uses ``mean``/``std`` and an
    optional ``clip: [lo, hi]`` that keeps samples inside the scenario's valid range.
    """

    dist: Dist
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    clip: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.dist is Dist.NORMAL:
            if self.mean is None or self.std is None or self.std <= 0.0:
                raise ValueError(f"std and mean are required for normal, std > 0; got {self.std}")
            if self.clip is not None and not self.clip[0] < self.clip[1]:
                raise ValueError(f"clip must be [lo, hi] with lo < hi, got {list(self.clip)}")
            return
        if self.low is None or self.high is None or not self.low < self.high:
            raise ValueError(f"low and high are required for {self.dist}, with low < high")
        if self.dist is Dist.LOG_UNIFORM and self.low <= 0.0:
            raise ValueError(f"low must be > 0 for log_uniform, got {self.low}")

    def draw(self, rng: np.random.Generator) -> float:
        """One sample, rounded to ``_SIGNIFICANT`` digits."""
        if self.dist is Dist.UNIFORM:
            value = rng.uniform(self.low, self.high)
        elif self.dist is Dist.LOG_UNIFORM:
            value = math.exp(rng.uniform(math.log(self.low), math.log(self.high)))
        else:
            value = rng.normal(self.mean, self.std)
            if self.clip is not None:
                value = min(max(value, self.clip[0]), self.clip[1])
        return float(f"{value:.{_SIGNIFICANT}g}")


def yaml_value(value: Any) -> str:
    """``value`` as YAML text that ``yaml.safe_load`` reads back exactly (for ``--set``)."""
    if value is None or isinstance(value, bool):
        return {None: "null", True: "true", False: "false"}[value]
    if isinstance(value, float):
        if not math.isfinite(value):
            return ".nan" if math.isnan(value) else ("-.inf" if value < 0 else ".inf")
        text = repr(value)
        mantissa, e, exponent = text.partition("e")
        # PyYAML (YAML 1.1) reads "1e-05" as a string; it needs a dot in the mantissa.
        return f"{mantissa}.0e{exponent}" if e and "." not in mantissa else text
    if isinstance(value, list | tuple):
        return "[" + ", ".join(yaml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {yaml_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, str) and not _reads_back(value):
        return yaml.safe_dump(value, default_style='"').strip()
    return str(value)


def _reads_back(text: str) -> bool:
    try:
        return yaml.safe_load(text) == text
    except yaml.YAMLError:
        return False


def with_wind(values: dict[str, Any], source: str) -> list[tuple[str, Any]]:
    """Replace the convenience wind axes by ``plant.wind.mean_w = [s cos d, s sin d, 0]``."""
    if WIND_SPEED not in values:
        if WIND_DIRECTION in values:
            fail(source, WIND_DIRECTION, f"needs {WIND_SPEED} as well")
        return list(values.items())
    items = [(k, v) for k, v in values.items() if k not in (WIND_SPEED, WIND_DIRECTION)]
    speed = coerce(float, values[WIND_SPEED], source=source, where=WIND_SPEED)
    angle = math.radians(
        coerce(float, values.get(WIND_DIRECTION, 0.0), source=source, where=WIND_DIRECTION)
    )
    mean_w = [float(f"{speed * math.cos(angle):.9g}"), float(f"{speed * math.sin(angle):.9g}"), 0.0]
    return [*items, (WIND_KEY, mean_w)]
