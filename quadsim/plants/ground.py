"""The floor: contact under the start position, ground effect on rotor thrust, crash detection.

The vehicle stands on four legs of ``leg_length_m``; the floor is the plane
``z = -leg_length_m``, so with the paper's ``x0 = 0`` it rests on the floor at t = 0 and takes off.
Contact uses MuJoCo's soft constraints with the default ``solref`` time constant of 20 ms, 20
physics steps at 1 ms (MuJoCo asks for at least 2).

Ground effect (Cheeseman and Bennett 1955, as in ``physics-notes.md``): a rotor at height ``h``
above the floor gives ``T / (1 - (R / 4h)^2)``. That law never reaches 1, so the excess is
shifted to vanish exactly at ``h = 4R`` (the notes' "gone by 4R"); below ``h = R / 2`` the gain is
held at its value there (the law diverges at ``h = R / 4``). At ``h = R`` the gain is 1.0628
(1.0667 unshifted).
"""

from __future__ import annotations

import mujoco

from quadsim.plants.base import GroundSpec

FLOOR_GEOM = "floor"
FOOT_RADIUS_M = 0.01
_LEG_XY_M = 0.1


def gain_unshifted(h_m: float, radius_m: float) -> float:
    """Cheeseman-Bennett thrust ratio ``1 / (1 - (R / 4h)^2)`` (for ``h > R / 4``)."""
    return 1.0 / (1.0 - (radius_m / (4.0 * h_m)) ** 2)


def ground_effect_gain(h_m: float, radius_m: float) -> float:
    """Thrust multiplier of a rotor at height ``h_m`` above the floor.

    Args:
        h_m: Rotor hub height above the floor, m.
        radius_m: Rotor radius R, m.
    """
    # Scalar on purpose: called per rotor at every RK4 stage, where numpy's overhead dominates.
    h = min(max(h_m, 0.5 * radius_m), 4.0 * radius_m)
    ratio = (radius_m / (4.0 * h)) ** 2
    return 1.0 + ratio / (1.0 - ratio) - _EXCESS_AT_4R


# The law's excess at h = 4R: (1/16)^2 / (1 - (1/16)^2) = 1/255, subtracted everywhere.
_EXCESS_AT_4R = 1.0 / 255.0


def add_floor(spec: mujoco.MjSpec, frame: mujoco.MjsBody, ground: GroundSpec) -> None:
    """Add the floor plane and four legs; the legs and the frame's first geom (hull) collide."""
    spec.option.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    spec.worldbody.add_geom(
        name=FLOOR_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 0.05],
        pos=[0.0, 0.0, -ground.leg_length_m],
        contype=1,
        conaffinity=1,
        rgba=[0.45, 0.5, 0.45, 1.0],
    )
    # Only the hull and the legs collide: each colliding geom costs a plane test per RK4 stage.
    hull = frame.geoms[0]
    hull.contype, hull.conaffinity = 1, 0
    for i, (sx, sy) in enumerate(((-1, -1), (-1, 1), (1, 1), (1, -1))):
        x, y = sx * _LEG_XY_M, sy * _LEG_XY_M
        frame.add_geom(
            name=f"leg{i + 1}",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            size=[FOOT_RADIUS_M, 0.0, 0.0],
            fromto=[x, y, 0.0, x, y, -ground.leg_length_m + FOOT_RADIUS_M],
            contype=1,
            conaffinity=0,
            density=0.0,
            rgba=[0.3, 0.3, 0.3, 1.0],
        )


class FloorMonitor:
    """Tells take-off from a later touch-down, evaluated inside the passive callback.

    Airborne once the legs are ``takeoff_height_m`` above the floor with no floor contact; any
    contact between the vehicle and the floor after that is a crash (first one kept).
    """

    def __init__(self, model: mujoco.MjModel, ground: GroundSpec, vehicle_geoms: set[int]) -> None:
        self.floor = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR_GEOM))
        self.floor_z_m = -ground.leg_length_m
        self._airborne_z_m = ground.takeoff_height_m
        self._vehicle = vehicle_geoms
        self.reset()

    def reset(self) -> None:
        """Back on the ground, no crash."""
        self.airborne = False
        self.fault = ""

    def observe(self, d: mujoco.MjData) -> None:
        """Update from the current (stage) state and contacts."""
        touching = d.ncon > 0 and self._touching(d)
        if not self.airborne:
            self.airborne = not touching and d.qpos[2] >= self._airborne_z_m
        elif touching and not self.fault:
            self.fault = (
                f"crash: floor contact at t = {d.time:.3f} s after take-off "
                f"(vertical speed {d.qvel[2]:.2f} m/s)"
            )

    def _touching(self, d: mujoco.MjData) -> bool:
        geoms = d.contact.geom[: d.ncon]
        for g1, g2 in geoms:
            other = g2 if g1 == self.floor else g1 if g2 == self.floor else -1
            if other in self._vehicle:
                return True
        return False
