"""Results as stable files: the JSON summary, one CSV per controller, and threshold checks.

The formats are documented in ``docs/outputs.md``; other tools and our CI read them, so keys
and columns only ever get added, never renamed.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from quadsim.analysis.metrics import RunMetrics
from quadsim.analysis.run import RunResult
from quadsim.log import REF_COLUMNS, ROTOR_COLUMNS, STATE_COLUMNS, WRENCH_COLUMNS, Log
from quadsim.scenario.loading import Scenario
from quadsim.scenario.schema import flatten_keys

# Added after the original columns (never in between): the state handed to the controller
# (the estimate under ``estimator: ekf``, truth plus noise otherwise) and the force estimate.
ESTIMATE_COLUMNS = tuple(f"{c}_est" for c in STATE_COLUMNS) + ("fx_est", "fy_est", "fz_est")
CSV_COLUMNS = (
    ("t",)
    + STATE_COLUMNS
    + REF_COLUMNS
    + WRENCH_COLUMNS
    + ROTOR_COLUMNS
    + ("saturated", "solve_ms", "solver_status", "solver_iterations")
    + ESTIMATE_COLUMNS
)


def metrics_entry(m: RunMetrics) -> dict[str, Any]:
    """The ``metrics`` block of a controller's entry in ``results.json`` (NaN kept as NaN)."""
    return {
        "ise": m.ise,
        "itae": m.itae,
        "rmse_m": m.rmse_m,
        "max_error_m": m.max_error_m,
        "final_error_m": m.final_error_m,
        "control_effort": m.control_effort,
        "saturation_time_s": m.saturation_time_s,
        "duration_s": m.duration_s,
        "axes": {axis: asdict(a) for axis, a in m.axes.items()},
    }


def run_entry(result: RunResult) -> dict[str, Any]:
    """One controller's entry of ``results.json``."""
    m = result.metrics
    entry: dict[str, Any] = {
        "kind": result.spec.kind,
        "paper_column": result.spec.paper_column,
        "status": result.status,
        "diverged_at_s": result.log.diverged_at_s,
        "divergence_reason": result.log.divergence_reason or None,
        "config": result.spec.describe(),
        "metrics": metrics_entry(m),
        "controller_ms": m.solve_ms,
        "wall_s": result.wall_s,
    }
    if m.estimation is not None:
        entry["metrics"]["estimation"] = asdict(m.estimation)
    if np.any(result.log.solver_status >= 0):
        entry["solver"] = {
            "solve_ms": m.solve_ms,
            "failures": m.solver_failures,
            "not_converged": m.solver_not_converged,
            "iterations_mean": float(np.mean(result.log.solver_iterations)),
        }
    return entry


def results_document(scenario: Scenario, results: Sequence[RunResult]) -> dict[str, Any]:
    """The whole ``results.json`` document, with the scenario's threshold checks."""
    doc: dict[str, Any] = {
        "scenario": scenario.name,
        "source": scenario.source,
        "plant": scenario.plant.kind.value,
        "duration_s": scenario.duration_s,
        "seed": scenario.plant.seed,
        "controllers": {r.spec.name: run_entry(r) for r in results},
    }
    doc["thresholds"] = {
        "limits": dict(scenario.thresholds),
        "failures": check_thresholds(doc, scenario.thresholds),
    }
    return doc


def json_text(doc: Mapping[str, Any]) -> str:
    """The text ``write_json`` writes: indented JSON with NaN as ``null``."""
    return json.dumps(_nan_to_none(doc), indent=2) + "\n"


def write_json(doc: Mapping[str, Any], path: Path) -> None:
    """Write JSON with NaN as ``null`` (strict JSON readers reject NaN)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json_text(doc))


def csv_table(log: Log) -> np.ndarray:
    """The CSV's numbers: one row per control step, columns ``CSV_COLUMNS`` (36)."""
    return np.column_stack(
        [
            log.t_s,
            log.x,
            log.ref,
            log.wrench,
            log.rotor_speeds_rad_s,
            log.saturated.any(axis=1).astype(float),
            log.solve_ms,
            log.solver_status,
            log.solver_iterations,
            log.x_measured,
            log.force_estimated_w
            if log.force_estimated_w is not None
            else np.full((log.n, 3), np.nan),
        ]
    )


def write_csv(result: RunResult, path: Path) -> None:
    """One row per control step, columns ``CSV_COLUMNS``, SI units, radians."""
    table = csv_table(result.log)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(CSV_COLUMNS)
        writer.writerows([[repr(float(v)) for v in row] for row in table])


def flat_metrics(entry: Mapping[str, Any]) -> dict[str, float]:
    """Dotted-path view of one controller's numbers (``metrics.`` prefix dropped)."""
    return {
        key.removeprefix("metrics."): float(value)
        for key, value in flatten_keys(entry).items()
        if isinstance(value, int | float) and not isinstance(value, bool)
    }


def check_thresholds(doc: Mapping[str, Any], thresholds: Mapping[str, float]) -> list[str]:
    """Return one failure line per missed threshold (``CONTROLLER.METRIC <= LIMIT``)."""
    failures = []
    for key, limit in thresholds.items():
        name, metric = key.split(".", 1)
        entry = doc["controllers"].get(name)
        if entry is None:
            continue  # controller not flown in this invocation (--controller)
        value = flat_metrics(entry).get(metric)
        if value is None:
            failures.append(f"{key}: no such metric (have: {', '.join(flat_metrics(entry))})")
        elif not value <= limit:
            failures.append(f"{key} = {value:.6g} exceeds the limit {limit:.6g}")
    return failures


def _nan_to_none(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {k: _nan_to_none(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_nan_to_none(v) for v in value]
    return value
