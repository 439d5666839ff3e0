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
