"""From a validated scenario to results: one plant and one run per controller.

Every controller flies a freshly built plant with the same options and seed, so runs are
independent and reproducible; a run that diverges does not stop the others.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from quadsim.analysis.metrics import compute_metrics
from quadsim.analysis.run import RunResult
from quadsim.errors import ScenarioError
from quadsim.plants.base import Plant, PlantOptions
from quadsim.scenario.loading import ControllerSpec, PlantKind, Scenario
from quadsim.scenario.plugins import CONTROLLERS
from quadsim.sim.loop import LoopSettings, ProgressFn, simulate


def make_plant(kind: PlantKind, options: PlantOptions, model: str | None, base_dir: Path) -> Plant:
    """Build the plant the scenario asks for (MuJoCo is imported only when used)."""
    if kind is PlantKind.ANALYTIC:
        from quadsim.plants.analytic import AnalyticPlant

        return AnalyticPlant(options)
    from quadsim.plants.mujoco import MujocoPlant

    path = (
        None
        if model is None
        else (base_dir / model if not Path(model).is_absolute() else Path(model))
    )
    return MujocoPlant(options, model_path=path)


def select_controllers(scenario: Scenario, names: Sequence[str]) -> tuple[ControllerSpec, ...]:
    """The scenario's controllers, or those named (in the given order)."""
    if not names:
        return scenario.controllers
    by_name = {c.name: c for c in scenario.controllers}
    for name in names:
        if name not in by_name:
            raise ScenarioError(
                f"{scenario.source}: no controller named '{name}' in this "
                f"scenario; it has: {', '.join(by_name)}"
            )
    return tuple(by_name[n] for n in names)


def run_scenario(
    scenario: Scenario,
    *,
    controllers: Sequence[str] = (),
    progress_factory: Callable[[str], ProgressFn | None] | None = None,
) -> list[RunResult]:
    """Fly every selected controller of ``scenario`` and compute its metrics."""
    results = []
    options = scenario.plant_options()
    settings = LoopSettings(
        duration_s=scenario.duration_s,
        control_period_s=scenario.control_period_s,
        substeps=scenario.substeps,
        max_position_error_m=scenario.divergence.max_position_error_m,
        max_tilt_rad=scenario.divergence.max_tilt_rad,
    )
    for spec in select_controllers(scenario, controllers):
        plugin = CONTROLLERS[spec.kind]
        controller = plugin.make(
            spec.config,
            params=scenario.vehicle,
            drag=scenario.plant.drag,
            control_period_s=scenario.control_period_s,
        )
        controller.name = spec.name
        plant = make_plant(scenario.plant.kind, options, scenario.plant.model, scenario.base_dir)
        progress = progress_factory(spec.name) if progress_factory else None
        started = time.perf_counter()
        try:
            log = simulate(
                controller,
                plant,
                scenario.reference,
                scenario.initial_state.to_state(),
                settings,
                progress=progress,
                meta=_meta(scenario, spec),
            )
        finally:
            plant.close()
        wall = time.perf_counter() - started
        metrics = compute_metrics(
            log,
            hover_wrench=scenario.vehicle.hover_wrench,
            band_fraction=scenario.metrics.settling_band_fraction,
            band_min_m=scenario.metrics.settling_band_min_m,
            steady_state_window_s=scenario.metrics.steady_state_window_s,
        )
        results.append(RunResult(spec, log, metrics, wall))
    return results


def _meta(scenario: Scenario, spec: ControllerSpec) -> dict[str, Any]:
    return {
        "scenario": scenario.name,
        "source": scenario.source,
        "plant": scenario.plant.kind.value,
        "seed": scenario.plant.seed,
        "controller_kind": spec.kind,
        "physics_effects": list(scenario.plant.physics_effects),
    }
