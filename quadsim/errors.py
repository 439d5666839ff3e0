"""Error types of the bench. Each message says where, what, the value and what is valid."""

from __future__ import annotations


class QuadsimError(Exception):
    """Base of every error the bench raises on purpose."""


class ScenarioError(QuadsimError, ValueError):
    """A scenario, gain or sweep file is missing, malformed or out of range (CLI exit 2)."""


class ModelError(QuadsimError):
    """A model file cannot be read or compiled, or does not describe a quadrotor (exit 2)."""


class OutputError(QuadsimError):
    """An output file or folder cannot be written (checked before flying; CLI exit 2)."""


class SolverError(QuadsimError, RuntimeError):
    """An optimiser failed and no fallback was allowed."""


class DivergenceError(QuadsimError, RuntimeError):
    """The simulated state became non-finite or left the allowed envelope."""

    def __init__(self, message: str, *, t_s: float, step: int) -> None:
        super().__init__(message)
        self.t_s = t_s
        self.step = step


class QuadsimWarning(UserWarning):
    """Warnings of our own; the test suite turns them into errors."""
