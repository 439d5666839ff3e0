"""One controller's finished run: its scenario entry, its log, its metrics."""

from __future__ import annotations

from dataclasses import dataclass

from quadsim.analysis.metrics import RunMetrics
from quadsim.log import Log
from quadsim.scenario.loading import ControllerSpec


@dataclass(frozen=True, slots=True)
class RunResult:
    """One controller's run and its metrics."""

    spec: ControllerSpec
    log: Log
    metrics: RunMetrics
    wall_s: float

    @property
    def status(self) -> str:
        """``ok`` or ``diverged``."""
        return "diverged" if self.log.diverged else "ok"
