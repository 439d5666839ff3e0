"""``quadsim list``: shipped scenarios, trajectories, controllers and PD gain files."""

from __future__ import annotations

import argparse
from pathlib import Path

import yaml

from quadsim.paths import data_dir
from quadsim.scenario.gains import shipped_gains
from quadsim.scenario.plugins import CONTROLLERS
from quadsim.scenario.trajectories import TRAJECTORIES


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``list`` sub-command."""
    p = sub.add_parser("list", help="list scenarios, trajectories, controllers and shipped gains")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the four lists."""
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
    print("gains (pd entries: gains: NAME):")
    for name, path in shipped_gains().items():
        print(f"  {name:<22} {_first_comment(path)}")
    return 0


def _first_comment(path: Path) -> str:
    """The gain file's first comment line (its provenance), else the file name."""
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            return line.lstrip("# ").strip()
    return path.name
