"""The dependency direction of docs/architecture.md, checked on the source."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def imported_modules(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module.split(".")[0]


@pytest.mark.parametrize("path", sorted((ROOT / "controllers").glob("*.py")), ids=lambda p: p.name)
def test_controllers_import_no_simulator_recorder_or_bench(path):
    forbidden = {"mujoco", "rerun", "quadsim"} & set(imported_modules(path))
    assert not forbidden, f"{path.name} imports {sorted(forbidden)}"


def test_only_plant_and_drag_modules_import_mujoco():
    users = {p.name for p in (ROOT / "quadsim").rglob("*.py") if "mujoco" in imported_modules(p)}
    assert users <= {"mujoco_plant.py", "drag.py"}


def test_only_record_modules_import_rerun():
    users = {p.name for p in (ROOT / "quadsim").rglob("*.py") if "rerun" in imported_modules(p)}
    assert all(name.startswith("record") for name in users), users
