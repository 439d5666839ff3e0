"""Name -> trajectory class registry, and the sample container they fill."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from controllers.base import ReferenceSamples

TRAJECTORIES: dict[str, type] = {}


def register(name: str) -> Callable[[type], type]:
    """Class decorator: make the trajectory available under ``name`` in scenario files."""

    def wrap(cls: type) -> type:
        if name in TRAJECTORIES:
            raise ValueError(f"trajectory '{name}' registered twice")
        TRAJECTORIES[name] = cls
        cls.kind = name  # type: ignore[attr-defined]  # a class attribute, outside the fields
        return cls

    return wrap


def constant_yaw(
    t_s: np.ndarray,
    pos: Sequence[np.ndarray],
    vel: Sequence[np.ndarray],
    acc: Sequence[np.ndarray],
    yaw_rad: float,
) -> ReferenceSamples:
    """Pack per-axis position/velocity/acceleration columns (3 arrays each) with a constant yaw."""
    t_s = np.asarray(t_s, dtype=float)
    return ReferenceSamples(
        t_s=t_s,
        pos_w=np.asarray(pos).T.reshape(-1, 3),
        vel_w=np.asarray(vel).T.reshape(-1, 3),
        acc_w=np.asarray(acc).T.reshape(-1, 3),
        yaw_rad=np.full(t_s.shape, yaw_rad),
        yaw_rate_rad_s=np.zeros(t_s.shape),
    )


def require(condition: bool, message: str) -> None:
    """Raise ``ValueError(message)`` unless ``condition``; scenario loading adds the key path."""
    if not condition:
        raise ValueError(message)


def circular_xy(
    t_s: np.ndarray, radius: float, rate: float, phase: float, center: tuple[float, float]
) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
    """x, y position, velocity and acceleration of uniform circular motion."""
    angle = rate * t_s + phase
    c, s = np.cos(angle), np.sin(angle)
    pos = [center[0] + radius * c, center[1] + radius * s]
    vel = [-radius * rate * s, radius * rate * c]
    acc = [-radius * rate * rate * c, -radius * rate * rate * s]
    return pos, vel, acc
