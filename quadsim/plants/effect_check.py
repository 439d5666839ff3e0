"""Deviation from the analytic model that each MuJoCo-only effect causes, alone and together.

``quadsim validate-model`` first checks the rigid plant against the analytic model (round-off
agreement, pass or fail). Then it flies the same open-loop sequences with each physics effect
switched on alone and with all of them, still against the analytic model: these deviations
are what the effects add, reported and not judged. Both plants keep the same
``motor_time_constant_s``, so with rotor bodies the analytic plant lags its rotors the same
way and what remains is the rotor bodies' own dynamics.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from pathlib import Path

from quadsim.plants.analytic import AnalyticPlant
from quadsim.plants.base import PlantOptions
from quadsim.plants.model_check import SequenceResult, Tolerances, build_sequences, compare, fly
from quadsim.plants.mujoco import MujocoPlant

EFFECTS = ("rotors", "rotor_aero", "ground", "payload")
# Used for the breakdown when the options leave the motor instant (rotor bodies need one).
DEFAULT_ROTOR_TIME_CONSTANT_S = 0.02


@dataclass(frozen=True, slots=True)
class EffectDeviation:
    """Per-sequence deviation from the analytic model with ``effects`` on."""

    effects: tuple[str, ...]
    sequences: tuple[SequenceResult, ...]

    def to_json_dict(self) -> dict[str, object]:
        """JSON-ready: the effects, the worst case, and the per-sequence maxima."""
        return {
            "effects": list(self.effects),
            "max_position_error_m": max(s.max_position_error_m for s in self.sequences),
            "max_velocity_error_m_s": max(s.max_velocity_error_m_s for s in self.sequences),
            "max_attitude_error_rad": max(s.max_attitude_error_rad for s in self.sequences),
            "sequences": [
                {k: v for k, v in asdict(s).items() if k not in ("description", "passed")}
                for s in self.sequences
            ],
        }


def rigid(options: PlantOptions) -> PlantOptions:
    """``options`` with every MuJoCo-only physics effect off (the parity configuration)."""
    return replace(
        options,
        rotors=replace(options.rotors, enabled=False),
        rotor_aero=replace(options.rotor_aero, enabled=False),
        ground=replace(options.ground, enabled=False),
        payload=replace(options.payload, enabled=False),
    )


def with_effects(options: PlantOptions, effects: tuple[str, ...]) -> PlantOptions:
    """``options`` with exactly ``effects`` on (their settings kept, defaults otherwise)."""
    base = rigid(options)
    changes: dict[str, object] = {}
    for name in effects:
        changes[name] = replace(getattr(options, name), enabled=True)
    if "rotors" in effects and base.motor_time_constant_s < 2.0 * base.dt_s:
        changes["motor_time_constant_s"] = DEFAULT_ROTOR_TIME_CONSTANT_S
    return replace(base, **changes)


def ladder(options: PlantOptions) -> tuple[tuple[str, ...], ...]:
    """Each effect alone, then all together: the effects on in ``options``, or all four."""
    on = options.physics_effects or EFFECTS
    rows = tuple((e,) for e in on)
    return rows + ((tuple(on),) if len(on) > 1 else ())


def effect_breakdown(
    options: PlantOptions, model_path: Path | None = None
) -> tuple[EffectDeviation, ...]:
    """Fly every validation sequence with each rung of ``ladder(options)`` on MuJoCo.

    Raises:
        ModelError: The model cannot be built with an effect.
    """
    loose = Tolerances(float("inf"), float("inf"), float("inf"))
    rows = []
    for effects in ladder(options):
        opts = with_effects(options, effects)
        analytic = AnalyticPlant(opts)
        with MujocoPlant(opts, model_path) as mj:
            results = tuple(
                compare(s, fly(mj, s, opts.dt_s), fly(analytic, s, opts.dt_s), loose)
                for s in build_sequences(opts.params)
            )
        rows.append(EffectDeviation(effects, results))
    return tuple(rows)
