"""Interfaces shared by controllers, plants and the bench: state, command, reference, protocols.

These live in ``controllers`` (not ``quadsim``) so that controller code depends on nothing of the
simulator and could run against a real vehicle.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True, slots=True)
class State:
    """Vehicle state in the paper's ordering.

    Attributes:
        pos_w: Position in the world frame (Z up), m, shape (3,).
        vel_w: Velocity in the world frame, m/s, shape (3,).
        euler_rad: ZYX Euler angles (roll phi, pitch theta, yaw psi), rad, shape (3,).
        omega_b: Body angular rates (p, q, r), rad/s, shape (3,).
        force_w: Estimated external force on the vehicle (wind, mass and drag errors seen as
            one force), world frame, N, shape (3,); None when nothing estimates it. Set by an
            estimator with a disturbance model; controllers that do not use it ignore it, and
            it is not part of ``to_vector``.
    """

    pos_w: np.ndarray
    vel_w: np.ndarray
    euler_rad: np.ndarray
    omega_b: np.ndarray
    force_w: np.ndarray | None = None

    def to_vector(self) -> np.ndarray:
        """Return ``[x y z vx vy vz phi theta psi p q r]``, shape (12,)."""
        return np.concatenate([self.pos_w, self.vel_w, self.euler_rad, self.omega_b])

    @classmethod
    def from_vector(cls, x: np.ndarray) -> State:
        """Build from a (12,) vector in the paper's ordering."""
        x = np.asarray(x, dtype=float)
        return cls(x[0:3].copy(), x[3:6].copy(), x[6:9].copy(), x[9:12].copy())

    @classmethod
    def zero(cls) -> State:
        """At rest at the origin, level (the paper's x0)."""
        return cls.from_vector(np.zeros(12))


class CommandKind(enum.StrEnum):
    """What a controller hands to the plant."""

    ROTOR_SPEEDS = "rotor_speeds"
    WRENCH = "wrench"


class SolverStatus(enum.IntEnum):
    """Per-step solver outcome, logged for every controller call."""

    NONE = -1  # controller has no solver
    OK = 0
    NOT_CONVERGED = 1  # solution used, but the solver stopped short of its tolerance
    FAILED = 2  # solver failed; the controller fell back (see docs/nmpc.md)


@dataclass(frozen=True, slots=True)
class Command:
    """A controller output, held by the plant for one control period.

    Attributes:
        kind: ``rotor_speeds`` (rad/s of rotors 1-4) or ``wrench`` ([Fz N, Tx, Ty, Tz N m]).
        values: Shape (4,).
        info: Controller diagnostics for the log. Keys the bench reads: ``iterations``,
            ``status`` (a ``SolverStatus`` value), ``cost``; any others are kept as extras.
    """

    kind: CommandKind
    values: np.ndarray
    info: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class ReferenceSamples:
    """Reference trajectory sampled at n times. Every array is time-major.

    Attributes:
        t_s: Sample times, s, shape (n,).
        pos_w: Position, m, shape (n, 3).
        vel_w: Velocity, m/s, shape (n, 3).
        acc_w: Acceleration, m/s^2, shape (n, 3).
        yaw_rad: Yaw, rad, shape (n,).
        yaw_rate_rad_s: Yaw rate, rad/s, shape (n,).
    """

    t_s: np.ndarray
    pos_w: np.ndarray
    vel_w: np.ndarray
    acc_w: np.ndarray
    yaw_rad: np.ndarray
    yaw_rate_rad_s: np.ndarray


@runtime_checkable
class Trajectory(Protocol):
    """A reference with analytic derivatives, evaluated on arrays of times.

    ``sample`` must be a pure function of the times (the same times give the same samples):
    controllers may sample ahead once and reuse the values (the NMPC's horizon does).
    """

    def sample(self, t_s: np.ndarray) -> ReferenceSamples:
        """Evaluate at times ``t_s`` (s, shape (n,))."""
        ...


@runtime_checkable
class Controller(Protocol):
    """A tracking controller.

    ``reset`` clears every memory (warm starts, counters); ``__call__`` is called once per
    control period with the measured state and the full reference (so predictive controllers
    can preview it).
    """

    name: str

    def reset(self, x0: State) -> None:
        """Forget everything from a previous run; the next call starts from ``x0``."""
        ...

    def __call__(self, t_s: float, x: State, ref: Trajectory) -> Command:
        """Return the command to hold from ``t_s`` for one control period."""
        ...


def wrap_angle_rad(a: float | np.ndarray) -> float | np.ndarray:
    """Wrap an angle (or array) to [-pi, pi)."""
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi
