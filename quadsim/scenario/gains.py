"""Shipped PD gain files by name: ``gains: table1_helical`` works from any scenario file.

The shipped files are ``scenarios/gains/pd_NAME.yaml``; a name is the file's stem without the
``pd_`` prefix. Anything that looks like a path (a ``.yaml`` suffix or a ``/``) is a path,
relative to the scenario file.
"""

from __future__ import annotations

from pathlib import Path

from controllers.pd.law import PDGains, gains_from_document
from quadsim.paths import data_dir
from quadsim.scenario.reading import read_yaml
from quadsim.scenario.schema import fail

# Table I has one column per paper trajectory: the start of the tuner on each.
TABLE1_GAINS = {"helix": "table1_helical", "lissajous": "table1_lissajous"}

_PREFIX = "pd_"


def shipped_gains() -> dict[str, Path]:
    """Name -> file of every shipped gain file."""
    folder = data_dir("scenarios") / "gains"
    return {p.stem.removeprefix(_PREFIX): p for p in sorted(folder.glob(f"{_PREFIX}*.yaml"))}


def is_gain_name(value: str) -> bool:
    """True when ``value`` is a bare name rather than a path."""
    return not (value.endswith((".yaml", ".yml")) or "/" in value or "\\" in value)


def resolve_gains(value: str, base_dir: Path) -> Path:
    """The gain file a scenario's ``gains:`` value names.

    Args:
        value: A shipped name (``table1_helical``) or a path.
        base_dir: The scenario file's folder, for relative paths.

    Raises:
        KeyError: A bare name that is not shipped; the message lists the shipped names.
    """
    if is_gain_name(value):
        files = shipped_gains()
        if value not in files:
            raise KeyError(f"unknown gain name {value!r}; shipped: {', '.join(files)}")
        return files[value]
    path = Path(value)
    return path if path.is_absolute() else base_dir / path


def read_gain_file(path: Path, *, context: str = "") -> PDGains:
    """Read a gain file with the bench's input checks (decoding, duplicates, non-finite, ...).

    Args:
        path: The gain file.
        context: What names it, for messages (``helical.yaml: controllers[1].gains``,
            ``--start``).

    Raises:
        ScenarioError: One line naming the context, the gain file, its key path and value.
    """
    shown = f"{context}: {path}" if context else str(path)
    if not path.is_file():
        fail(shown, "", "cannot read gain file (no such file; gain files: docs/pd.md)")
    document = read_yaml(path, what="gain", source=shown)
    try:
        return gains_from_document(document)
    except ValueError as exc:
        fail(shown, "", str(exc))
