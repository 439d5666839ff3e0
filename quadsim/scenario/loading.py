"""Scenario files: YAML -> validated, frozen ``Scenario``.

The schema is documented in ``docs/scenarios.md``; YAML keys are the dataclass field names. A
scenario is found by name among the shipped ones (``scenarios/NAME.yaml``) or by path. Command-
line overrides (``--set plant.mass_scale=1.2``) are applied to the parsed YAML before validation,
so they are checked exactly like the file.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from controllers.params import QuadParams
from quadsim.errors import ScenarioError
from quadsim.paths import resolve_shipped
from quadsim.plants.base import PlantOptions
from quadsim.scenario.overrides import apply_override
from quadsim.scenario.plugins import CONTROLLERS
from quadsim.scenario.schema import build, coerce, fail, reject_unknown_keys
from quadsim.scenario.sections import (
    DivergenceSpec,
    EstimatorKind,
    EstimatorSpec,
    InitialState,
    MetricSpec,
    PlantKind,
    PlantSpec,
)
from quadsim.scenario.trajectories import TRAJECTORIES

__all__ = [
    "ControllerSpec", "DivergenceSpec", "EstimatorKind", "EstimatorSpec", "InitialState",
    "MetricSpec", "PlantKind", "PlantSpec", "Scenario", "load_scenario", "resolve_scenario_path",
]  # fmt: skip


@dataclass(frozen=True, slots=True, kw_only=True)
class ControllerSpec:
    """One entry of ``controllers:``: a display name, a plug-in kind and its validated config.

    ``paper_column`` (YAML key ``paper``) is a label a study may read (the paper study sets the
    paper's printed values for that controller beside this run); the core does not interpret it.
    """

    name: str
    kind: str
    config: Any
    paper_column: str | None = None

    def describe(self) -> dict[str, Any]:
        """The controller configuration as plain data, for reports and recordings."""
        return {"kind": self.kind, **CONTROLLERS[self.kind].describe(self.config)}


@dataclass(frozen=True, slots=True, kw_only=True)
class Scenario:
    """A validated scenario, ready to fly."""

    name: str
    source: str
    base_dir: Path
    description: str
    duration_s: float
    control_period_s: float
    initial_state: InitialState
    reference: Any
    plant: PlantSpec
    vehicle: QuadParams
    controllers: tuple[ControllerSpec, ...]
    metrics: MetricSpec
    divergence: DivergenceSpec
    thresholds: Mapping[str, float]
    paper: str | None
    estimator: EstimatorSpec = field(default_factory=EstimatorSpec)
    control_delay_s: float = 0.0
    control_delay: str = "fixed"

    def plant_options(self) -> PlantOptions:
        """The ``PlantOptions`` this scenario's plant is built with."""
        return PlantOptions(params=self.vehicle, **self.plant.effects())

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return int(round(self.control_period_s / self.plant.dt_s))

    @property
    def control_delay_steps(self) -> int:
        """``control_delay_s`` rounded to whole physics steps."""
        return int(round(self.control_delay_s / self.plant.dt_s))


_TOP_KEYS = (
    "name",
    "description",
    "duration_s",
    "control_period_s",
    "control_delay_s",
    "control_delay",
    "initial_state",
    "reference",
    "plant",
    "estimator",
    "vehicle",
    "controllers",
    "metrics",
    "divergence",
    "thresholds",
    "paper",
)


def resolve_scenario_path(name_or_path: str) -> Path:
    """A shipped scenario's file for a bare name, else the path as given."""
    return resolve_shipped(name_or_path, "scenarios", "scenario")


def load_scenario(name_or_path: str | Path, overrides: Sequence[str] = ()) -> Scenario:
    """Read, override and validate a scenario.

    Args:
        name_or_path: Shipped scenario name (``helical``) or a path to a YAML file.
        overrides: ``key.path=value`` strings; values are parsed as YAML.

    Returns:
        The validated scenario.

    Raises:
        ScenarioError: Missing or unreadable file, bad YAML, or any invalid value.
    """
    path = resolve_scenario_path(str(name_or_path))
    source = str(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read scenario file ({exc.strerror})") from None
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        raise ScenarioError(
            f"{source}: not valid YAML{at}: {getattr(exc, 'problem', exc)}"
        ) from None
    if not isinstance(raw, dict):
        fail(source, "(top level)", f"must be a mapping of scenario keys, got {type(raw).__name__}")
    for item in overrides:
        apply_override(raw, item, source=source)
    return _validate(raw, source=source, base_dir=path.parent.resolve())


def _validate(raw: dict, *, source: str, base_dir: Path) -> Scenario:
    reject_unknown_keys(raw, _TOP_KEYS, source=source, where="")
    for key in ("name", "duration_s", "reference", "controllers"):
        if key not in raw:
            fail(source, key, "is required")
    name = _scalar(raw, "name", str, source)
    duration = _scalar(raw, "duration_s", float, source)
    period = _scalar(raw, "control_period_s", float, source, default=0.01)
    if duration <= 0.0:
        fail(source, "duration_s", f"must be > 0, got {duration}")
    plant = build(PlantSpec, raw.get("plant"), source=source, where="plant")
    if period <= 0.0 or abs(period / plant.dt_s - round(period / plant.dt_s)) > 1e-9:
        fail(
            source,
            "control_period_s",
            f"must be a positive multiple of plant.dt_s ({plant.dt_s}), got {period}",
        )
    estimator, delay_s, delay_mode = _loop_options(raw, plant, source)
    thresholds = _flatten(raw.get("thresholds") or {})
    if not isinstance(thresholds, dict) or not all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in thresholds.values()
    ):
        fail(source, "thresholds", "must map 'controller.metric' to a number")
    controllers = _controllers(raw["controllers"], source=source, base_dir=base_dir)
    _check_thresholds(thresholds, controllers, source)
    return Scenario(
        name=name,
        source=source,
        base_dir=base_dir,
        description=str(raw.get("description", "")),
        duration_s=duration,
        control_period_s=period,
        initial_state=build(
            InitialState, raw.get("initial_state"), source=source, where="initial_state"
        ),
        reference=_reference(raw["reference"], source=source),
        plant=plant,
        vehicle=build(QuadParams, raw.get("vehicle"), source=source, where="vehicle"),
        controllers=controllers,
        metrics=build(MetricSpec, raw.get("metrics"), source=source, where="metrics"),
        divergence=build(DivergenceSpec, raw.get("divergence"), source=source, where="divergence"),
        thresholds={str(k): float(v) for k, v in thresholds.items()},
        paper=_scalar(raw, "paper", str, source, default=None),
        estimator=estimator,
        control_delay_s=delay_s,
        control_delay=delay_mode,
    )


def _loop_options(raw: dict, plant: PlantSpec, source: str) -> tuple[EstimatorSpec, float, str]:
    """The ``estimator`` section and the compute-delay keys (docs/estimation.md)."""
    estimator = build(EstimatorSpec, raw.get("estimator"), source=source, where="estimator")
    if estimator.kind is EstimatorKind.EKF and not plant.sensors.enabled:
        fail(
            source,
            "estimator.kind",
            "ekf needs plant.sensors.enabled: true (the filter fuses the IMU and tracker samples)",
        )
    delay_s = _scalar(raw, "control_delay_s", float, source, default=0.0)
    delay_mode = _scalar(raw, "control_delay", str, source, default="fixed")
    if delay_s < 0.0:
        fail(source, "control_delay_s", f"must be >= 0 (s), got {delay_s}")
    if delay_mode not in ("fixed", "measured"):
        fail(source, "control_delay", f"must be 'fixed' or 'measured', got {delay_mode!r}")
    return estimator, delay_s, delay_mode


def _scalar(raw: dict, key: str, tp: type, source: str, default: Any = ...) -> Any:
    if key not in raw:
        if default is ...:
            fail(source, key, "is required")
        return default
    if raw[key] is None and default is None:
        return None
    return coerce(tp, raw[key], source=source, where=key)


def _reference(raw: Any, *, source: str) -> Any:
    if not isinstance(raw, dict) or "kind" not in raw:
        fail(source, "reference", "must be a mapping with a 'kind' key")
    kind = raw["kind"]
    if kind not in TRAJECTORIES:
        fail(
            source,
            "reference.kind",
            f"unknown trajectory {kind!r}; expected one of: {', '.join(sorted(TRAJECTORIES))}",
        )
    params = {k: v for k, v in raw.items() if k != "kind"}
    return build(TRAJECTORIES[kind], params, source=source, where="reference")


def _controllers(raw: Any, *, source: str, base_dir: Path) -> tuple[ControllerSpec, ...]:
    if not isinstance(raw, list) or not raw:
        fail(source, "controllers", "must be a non-empty list of controller entries")
    specs: list[ControllerSpec] = []
    for i, entry in enumerate(raw):
        where = f"controllers[{i}]"
        if not isinstance(entry, dict) or "kind" not in entry:
            fail(source, where, "must be a mapping with 'kind' (and optionally 'name')")
        kind = entry["kind"]
        if kind not in CONTROLLERS:
            fail(
                source,
                f"{where}.kind",
                f"unknown controller {kind!r}; expected one of: {', '.join(sorted(CONTROLLERS))}",
            )
        name = entry.get("name", kind)
        if not isinstance(name, str) or not name.isidentifier():
            fail(source, f"{where}.name", f"must be a simple identifier, got {name!r}")
        if name in (s.name for s in specs):
            fail(source, f"{where}.name", f"duplicates controller name {name!r}")
        paper = entry.get("paper")
        if paper is not None and not isinstance(paper, str):
            fail(source, f"{where}.paper", f"must be a label (a string), got {paper!r}")
        body = {k: v for k, v in entry.items() if k not in ("kind", "name", "paper")}
        config = CONTROLLERS[kind].validate(body, source=source, where=where, base_dir=base_dir)
        specs.append(ControllerSpec(name=name, kind=kind, config=config, paper_column=paper))
    return tuple(specs)


def _flatten(node: Any, prefix: str = "") -> Any:
    """``{nmpc: {ise: 6}}`` and ``{nmpc.ise: 6}`` both become ``{"nmpc.ise": 6}``."""
    if not isinstance(node, dict):
        return node
    flat: dict[str, Any] = {}
    for key, value in node.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(_flatten(value, f"{path}."))
        else:
            flat[path] = value
    return flat


def _check_thresholds(thresholds: dict, controllers: Sequence[ControllerSpec], source: str) -> None:
    names = {c.name for c in controllers}
    for key in thresholds:
        owner = str(key).split(".", 1)[0]
        if owner not in names or "." not in str(key):
            fail(
                source,
                f"thresholds.{key}",
                f"must be 'CONTROLLER.METRIC' with CONTROLLER one of: {', '.join(sorted(names))}",
            )
