"""The ``quadsim`` command line: one module per sub-command, each with ``register(subparsers)``."""

from quadsim.cli.main import main

__all__ = ["main"]
