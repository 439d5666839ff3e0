"""From a validated scenario to results: one plant and one run per controller.

Every controller flies a freshly built plant with the same options and seed, so runs are
independent and reproducible; a run that diverges does not stop the others.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from controllers.estimation.ekf import EKF
from controllers.estimation.protocol import Estimator
from quadsim.analysis.estimation import missing_force_w
from quadsim.analysis.metrics import RunMetrics, compute_metrics
from quadsim.analysis.run import RunResult
from quadsim.errors import ScenarioError
from quadsim.log import Log
from quadsim.plants.base import Plant
from quadsim.plants.factory import make_plant
from quadsim.scenario.loading import ControllerSpec, EstimatorKind, Scenario
from quadsim.sim.loop import LoopSettings, ProgressFn, simulate


def loop_settings(scenario: Scenario) -> LoopSettings:
    """The closed loop's timing and stop rules for ``scenario``."""
    return LoopSettings(
        duration_s=scenario.duration_s,
        control_period_s=scenario.control_period_s,
        substeps=scenario.substeps,
        max_position_error_m=scenario.divergence.max_position_error_m,
        max_tilt_rad=scenario.divergence.max_tilt_rad,
        control_delay_steps=scenario.control_delay_steps,
        measured_delay=scenario.control_delay == "measured",
        dt_s=scenario.plant.dt_s,
    )


def scenario_plant(scenario: Scenario, *, seed: int | None = None) -> Plant:
    """A fresh plant for one run of ``scenario`` (a model path is relative to the scenario file).

    Args:
        scenario: Kind, model, effects and seed of the plant.
        seed: Replaces the scenario's plant seed (gusts, noise), e.g. per Gymnasium episode.
    """
    options = scenario.plant_options()
    if seed is not None:
        options = dataclasses.replace(options, seed=seed)
    model = scenario.plant.model
    path = None if model is None else scenario.base_dir / model  # an absolute model stays as is
    return make_plant(scenario.plant.kind, options, path)


def make_estimator(scenario: Scenario) -> Estimator | None:
    """A fresh estimator for one run (None for ``estimator.kind: truth``)."""
    if scenario.estimator.kind is EstimatorKind.TRUTH:
        return None
    return EKF(scenario.estimator.config, scenario.vehicle, scenario.plant.drag)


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
    settings = loop_settings(scenario)
    for spec in select_controllers(scenario, controllers):
        controller = scenario.make_controller(spec)
        plant = scenario_plant(scenario)
        progress = progress_factory(spec.name) if progress_factory else None
        started = time.perf_counter()
        try:
            log = simulate(
                controller,
                plant,
                scenario.reference,
                scenario.initial_state.to_state(),
                settings,
                estimator=make_estimator(scenario),
                progress=progress,
                meta=_meta(scenario, spec),
            )
        finally:
            plant.close()
        wall = time.perf_counter() - started
        results.append(RunResult(spec, log, score(scenario, log), wall))
    return results


def score(scenario: Scenario, log: Log) -> RunMetrics:
    """The metrics of one run, with the scenario's settling band and steady-state window."""
    return compute_metrics(
        log,
        hover_wrench=scenario.vehicle.hover_wrench,
        band_fraction=scenario.metrics.settling_band_fraction,
        band_min_m=scenario.metrics.settling_band_min_m,
        steady_state_window_s=scenario.metrics.steady_state_window_s,
        true_force_w=_true_force(scenario, log),
    )


def _true_force(scenario: Scenario, log: Log) -> np.ndarray | None:
    """The true force disturbance when the plant differs from the model by forces alone."""
    plant = scenario.plant
    if scenario.estimator.kind is EstimatorKind.TRUTH:
        return None
    if plant.mass_scale != 1.0 or plant.motor_time_constant_s > 0.0:
        return None
    return missing_force_w(log, scenario.plant_options().plant_drag, plant.drag)


def _meta(scenario: Scenario, spec: ControllerSpec) -> dict[str, Any]:
    return {
        "scenario": scenario.name,
        "source": scenario.source,
        "plant": scenario.plant.kind.value,
        "seed": scenario.plant.seed,
        "controller_kind": spec.kind,
        "estimator": scenario.estimator.kind.value,
        "physics_effects": list(scenario.plant.physics_effects),
    }
