"""Locate the shipped ``models/`` and ``scenarios/`` folders, in a checkout or in a wheel."""

from __future__ import annotations

from pathlib import Path

from quadsim.errors import ScenarioError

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


def resolve_shipped(name_or_path: str, folder: str, what: str) -> Path:
    """``folder/NAME.yaml`` for a bare shipped name, else the path as given.

    Args:
        name_or_path: A shipped name (``helical``) or a path to a YAML file.
        folder: The shipped folder to look in (``scenarios``, ``sweeps``).
        what: Singular noun for messages (``scenario``, ``sweep``).

    Raises:
        ScenarioError: A bare name that is not shipped; the message lists the shipped ones.
    """
    candidate = Path(name_or_path)
    if candidate.suffix in (".yaml", ".yml") or candidate.exists():
        return candidate
    shipped = data_dir(folder) / f"{name_or_path}.yaml"
    if not shipped.exists():
        names = ", ".join(sorted(p.stem for p in data_dir(folder).glob("*.yaml")))
        raise ScenarioError(
            f"unknown {what} '{name_or_path}'; shipped {what}s: {names} "
            f"(or give a path to a .yaml file)"
        )
    return shipped
