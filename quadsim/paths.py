"""Locate the shipped ``models/`` and ``scenarios/`` folders, in a checkout or in a wheel."""

from __future__ import annotations

from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent


def data_dir(name: str) -> Path:
    """Return the shipped folder ``name`` (``models`` or ``scenarios``).

    A wheel carries them under ``quadsim/_data``; an editable install or a checkout finds them at
    the repository's top level.
    """
    for candidate in (_PACKAGE_DIR / "_data" / name, _PACKAGE_DIR.parent / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"shipped folder '{name}' not found beside {_PACKAGE_DIR}")


def default_model_path() -> Path:
    """The bench's MJCF quadrotor."""
    return data_dir("models") / "quadrotor.xml"
