"""Timestamped sensor samples as an estimator receives them, and attitude conversions.

The plant (simulated or real) produces ``SensorSample`` objects; an estimator consumes them in
time order. Values are in the sensor's own frame and SI units:

- ``gyro``: body angular rate, rad/s, (3,);
- ``accel``: specific force (acceleration minus gravity) in the body frame, m/s^2, (3,);
  at rest and level it reads ``[0, 0, +g]``;
- ``tracker_pos``: position of the body origin in the world frame, m, (3,);
- ``tracker_quat``: attitude quaternion (w, x, y, z), body to world, (4,).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np


class SensorKind(enum.StrEnum):
    """Which sensor a sample comes from."""

    GYRO = "gyro"
    ACCEL = "accel"
    TRACKER_POS = "tracker_pos"
    TRACKER_QUAT = "tracker_quat"


@dataclass(frozen=True, slots=True)
class SensorSample:
    """One reading.

    Attributes:
        kind: The sensor.
        t_s: When the quantity was sampled, s (a delivered sample is older by its latency).
        value: The reading, see the module docstring for frames and shapes.
    """

    kind: SensorKind
    t_s: float
    value: np.ndarray


def euler_zyx_to_quat(euler_rad: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of R = Rz(psi) Ry(theta) Rx(phi); euler = (phi, theta, psi)."""
    phi, theta, psi = (0.5 * float(a) for a in euler_rad)
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    return np.array(
        [
            cp * ct * cf + sp * st * sf,
            cp * ct * sf - sp * st * cf,
            cp * st * cf + sp * ct * sf,
            sp * ct * cf - cp * st * sf,
        ]
    )


def quat_to_euler_zyx(quat_wxyz: np.ndarray) -> np.ndarray:
    """ZYX Euler angles (phi, theta, psi) of a quaternion (normalised here)."""
    w, x, y, z = np.asarray(quat_wxyz, dtype=float) / np.linalg.norm(quat_wxyz)
    phi = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    # Clip keeps asin defined when rounding pushes the argument past +/-1 at gimbal lock.
    theta = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    psi = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.array([phi, theta, psi])
