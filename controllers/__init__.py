"""Controllers of the paper and the analytic model they predict with; no simulator imports.

The types a controller of your own needs are importable from here: ``State``, ``Command``,
``CommandKind``, ``Controller`` (and ``Trajectory``, ``ReferenceSamples``, ``SolverStatus``).
"""

import os

# See quadsim/__init__.py: single-threaded BLAS keeps the NMPC's per-step tail short.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from controllers.base import (  # noqa: E402  (after the BLAS default, which numpy reads)
    Command,
    CommandKind,
    Controller,
    ReferenceSamples,
    SolverStatus,
    State,
    Trajectory,
)

__all__ = [
    "Command", "CommandKind", "Controller", "ReferenceSamples", "SolverStatus", "State",
    "Trajectory",
]  # fmt: skip
