"""Pure-numpy helpers for the recording: attitude quaternions, rotor thrusts, colours, names.

Kept apart from ``quadsim.recording.writer`` so they can be tested without rerun and reused by
tools that never write a recording.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np

from controllers.params import QuadParams

Rgb = tuple[int, int, int]

# Fixed per-name colours so NMPC and PD look the same in every recording (matplotlib tab10).
CONTROLLER_COLOURS: dict[str, Rgb] = {"nmpc": (31, 119, 180), "pd": (255, 127, 14)}
_FALLBACK_COLOURS: tuple[Rgb, ...] = (
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (23, 190, 207),
)
REFERENCE_COLOUR: Rgb = (150, 150, 150)
LIMIT_COLOUR: Rgb = (200, 30, 30)

# Thrust arrow length per newton: a rotor at full thrust (5.2 N) draws about one arm length.
THRUST_ARROW_M_PER_N = 0.05
# Rotor disc radius as a fraction of the arm length (props nearly touch on a real X frame).
ROTOR_RADIUS_PER_ARM = 0.35


def euler_zyx_to_quat_xyzw(euler_rad: np.ndarray) -> np.ndarray:
    """Quaternions of ZYX Euler angles, in rerun's scalar-last order.

    The rotation is ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (body to world), the same as
    ``controllers.model.rotation_body_to_world``; the quaternion is ``qz * qy * qx``.

    Args:
        euler_rad: Roll, pitch, yaw in rad, shape (N, 3) or (3,).

    Returns:
        Unit quaternions ``[x, y, z, w]`` with ``w >= 0``, shape (N, 4) or (4,).
    """
    e = np.asarray(euler_rad, dtype=float)
    half = 0.5 * np.atleast_2d(e)
    cr, cp, cy = np.cos(half).T
    sr, sp, sy = np.sin(half).T
    q = np.stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ],
        axis=1,
    )
    # q and -q are the same rotation; a fixed sign keeps interpolation in the viewer short.
    q *= np.where(q[:, 3:4] < 0.0, -1.0, 1.0)
    return q.reshape(4) if e.ndim == 1 else q


def rotor_thrusts_n(rotor_speeds_rad_s: np.ndarray, params: QuadParams) -> np.ndarray:
    """Per-rotor thrust ``kf * omega**2`` in N, same shape as the speeds."""
    return params.kf * np.square(np.asarray(rotor_speeds_rad_s, dtype=float))


def airframe_strips_b(params: QuadParams) -> list[np.ndarray]:
    """The two diagonal arms of the X frame in the body frame, each a (2, 3) strip."""
    pos = params.rotor_positions_b
    return [pos[[0, 2]], pos[[1, 3]]]


def rotor_radius_m(params: QuadParams) -> float:
    """Radius of the drawn rotor discs, m."""
    return ROTOR_RADIUS_PER_ARM * params.arm_length_m


def controller_colours(names: Sequence[str]) -> dict[str, Rgb]:
    """Fixed colours for known controllers, then distinct fallbacks in order of appearance."""
    colours: dict[str, Rgb] = {}
    fallback = iter(_FALLBACK_COLOURS * (1 + len(names) // len(_FALLBACK_COLOURS)))
    for name in names:
        colours[name] = CONTROLLER_COLOURS.get(name.lower()) or next(fallback)
    return colours


def darker(colour: Rgb, factor: float = 0.6) -> Rgb:
    """The same hue, darker (rear rotors, so the heading is visible)."""
    r, g, b = (int(round(c * factor)) for c in colour)
    return (r, g, b)


def entity_name(controller: str) -> str:
    """A controller name as one safe entity-path part (``NMPC (rti)`` -> ``nmpc_rti``)."""
    name = re.sub(r"[^a-z0-9_-]+", "_", controller.strip().lower()).strip("_")
    return name or "controller"


def position_error_norm_m(x: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Euclidean position tracking error per row, m, shape (N,)."""
    return np.linalg.norm(np.asarray(x)[:, 0:3] - np.asarray(ref)[:, 0:3], axis=1)
