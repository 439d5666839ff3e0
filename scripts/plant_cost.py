"""Microseconds per physics step of the MuJoCo plant for each plant effect (docs/plant.md).

Run from the repository root: ``OPENBLAS_NUM_THREADS=1 python scripts/plant_cost.py``. Each
configuration flies 1 s of a climb (``advance(10)`` 100 times, as a 100 Hz controller does)
from rest on the floor for ``ground``, from 5 m up otherwise; the median and p95 over
``--repeats`` runs are printed, for both ``plant.hub_force_update`` modes (the mode does not
matter for the rigid plant and the payload alone, which have no hub forces). Share of the
machine matters: quote the load with the numbers.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from controllers.base import Command, CommandKind, State
from controllers.params import QuadParams
from quadsim.plants.base import (
    GroundSpec,
    HubForceUpdate,
    PayloadSpec,
    PlantOptions,
    RotorAeroSpec,
    RotorSpec,
)
from quadsim.plants.mujoco import MujocoPlant

ROTORS = {"rotors": RotorSpec(enabled=True), "motor_time_constant_s": 0.03}
CASES = {
    "rigid (drag only)": {},
    "rotors": ROTORS,
    "rotor_aero": {"rotor_aero": RotorAeroSpec(enabled=True)},
    "ground": {"ground": GroundSpec(enabled=True)},
    "payload": {"payload": PayloadSpec(enabled=True)},
    "all": {
        **ROTORS,
        "rotor_aero": RotorAeroSpec(enabled=True),
        "ground": GroundSpec(enabled=True),
        "payload": PayloadSpec(enabled=True),
    },
}


def step_cost_us(options: PlantOptions, repeats: int) -> np.ndarray:
    """Per-physics-step wall time of ``repeats`` one-second flights, microseconds."""
    p = QuadParams()
    climb = Command(CommandKind.ROTOR_SPEEDS, np.full(4, 1.05 * p.hover_rotor_speed_rad_s))
    start = State.zero() if options.ground.enabled else State.from_vector(np.r_[0, 0, 5, [0] * 9])
    out = []
    with MujocoPlant(options) as plant:
        for _ in range(repeats):
            plant.reset(start)
            plant.apply(climb)
            began = time.perf_counter()
            for _ in range(100):
                plant.advance(10)
            out.append((time.perf_counter() - began) / 1000 * 1e6)
    return np.array(out)


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    print(f"{'effects':<18} {'update':<6} {'median us/step':>15} {'p95':>8}")
    for name, kw in CASES.items():
        for update in HubForceUpdate:
            cost = step_cost_us(PlantOptions(**kw, hub_force_update=update), args.repeats)
            print(
                f"{name:<18} {update.value:<6} {np.median(cost):15.1f} "
                f"{np.percentile(cost, 95):8.1f}"
            )


if __name__ == "__main__":
    main()
