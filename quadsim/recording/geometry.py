"""Pure-numpy helpers for the recording: attitude quaternions, rotor thrusts, colours, names.

Kept apart from ``quadsim.recording.writer`` so they can be tested without rerun and reused by
tools that never write a recording.
"""

from __future__ import annotations

import re

import numpy as np

from controllers.attitude import euler_zyx_to_quat_wxyz
from controllers.params import QuadParams
from quadsim.analysis.style import Rgb

REFERENCE_COLOUR: Rgb = (150, 150, 150)
LIMIT_COLOUR: Rgb = (200, 30, 30)

# Thrust arrow length per newton: a rotor at full thrust (5.2 N) draws about one arm length.
THRUST_ARROW_M_PER_N = 0.05
# Rotor disc radius as a fraction of the arm length (props nearly touch on a real X frame).
ROTOR_RADIUS_PER_ARM = 0.35


def euler_zyx_to_quat_xyzw(euler_rad: np.ndarray) -> np.ndarray:
    """Quaternions of ZYX Euler angles in rerun's scalar-last order, with ``w >= 0``.

    Args:
        euler_rad: Roll, pitch, yaw in rad, shape (N, 3) or (3,).

    Returns:
        Unit quaternions ``[x, y, z, w]``, shape (N, 4) or (4,).
    """
    q = np.atleast_2d(euler_zyx_to_quat_wxyz(euler_rad))[:, [1, 2, 3, 0]]
    # q and -q are the same rotation; a fixed sign keeps interpolation in the viewer short.
    q *= np.where(q[:, 3:4] < 0.0, -1.0, 1.0)
    return q.reshape(4) if np.ndim(euler_rad) == 1 else q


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
