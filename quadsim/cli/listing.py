"""``quadsim list``: shipped scenarios, trajectories and controllers."""

from __future__ import annotations

import argparse

import yaml

from quadsim.paths import data_dir
from quadsim.scenario.plugins import CONTROLLERS
from quadsim.scenario.trajectories import TRAJECTORIES


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``list`` sub-command."""
    p = sub.add_parser("list", help="list scenarios, trajectories and controllers")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the three lists."""
    print("scenarios:")
    for path in sorted(data_dir("scenarios").glob("*.yaml")):
        raw = yaml.safe_load(path.read_text()) or {}
        lines = str(raw.get("description", "")).strip().splitlines()
        print(f"  {path.stem:<22} {lines[0] if lines else ''}")
    print("trajectories:")
    for name, cls in sorted(TRAJECTORIES.items()):
        print(f"  {name:<22} {(cls.__doc__ or '').strip().splitlines()[0]}")
    print("controllers:")
    for name, cls in sorted(CONTROLLERS.items()):
        print(f"  {name:<22} {(cls.__doc__ or '').strip().splitlines()[0]}")
    return 0
