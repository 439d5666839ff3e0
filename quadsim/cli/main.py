"""The ``quadsim`` command line: one sub-command per module in ``quadsim.cli``.

Exit codes: 0 success, 1 a check failed (threshold missed, run diverged, model mismatch), 2 bad
input (usage, scenario, gain or model file). Errors of ours are printed as one line, never as a
traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from quadsim.errors import ModelError, QuadsimError, ScenarioError

# Each module defines ``register(subparsers)``, which adds its parser and sets ``func``.
COMMAND_MODULES = (
    "quadsim.cli.scenario",
    "quadsim.cli.listing",
    "quadsim.cli.validate_model",
    "quadsim.cli.tune_pd",
    "quadsim.cli.bench",
    "quadsim.cli.paper",
    "quadsim.cli.view",
    "quadsim.cli.sweep",
)

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2


def build_parser() -> argparse.ArgumentParser:
    """Assemble the parser from every registered command module."""
    parser = argparse.ArgumentParser(prog="quadsim", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue  # command not built yet in this checkout
            raise
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI and return its exit code (also the console-script entry point)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on usage errors, 0 on --help
        return int(exc.code or 0)
    try:
        return int(args.func(args))
    except (ScenarioError, ModelError) as exc:
        print(f"quadsim: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except QuadsimError as exc:
        print(f"quadsim: error: {exc}", file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
