"""The paper's printed values (Tables IV-VI), set beside our runs and labelled as the paper's.

A scenario names the paper's table it reproduces with ``paper: helical`` and, per controller,
which of the paper's controllers it stands for with ``paper: nmpc``. The core scenario carries
both labels without knowing them; this module is the one place that reads them.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import cache
from importlib import resources
from typing import Any

import yaml

from quadsim.errors import ScenarioError

# The paper's controllers, as named in its tables.
PAPER_CONTROLLERS = ("nmpc", "pd")


@cache
def paper_tables() -> dict[str, Any]:
    """The paper's Tables IV-VI (``tables.yaml`` beside this module)."""
    text = resources.files(__package__).joinpath("tables.yaml").read_text()
    return yaml.safe_load(text)


def paper_values(study: str | None) -> dict[str, Any]:
    """Paper values for ``study`` keyed by the paper's controller (``nmpc``, ``pd``), or empty."""
    if not study:
        return {}
    return {k: v for k, v in paper_tables().get(study, {}).items() if k != "source"}


def check_labels(source: str, study: str | None, columns: Mapping[str, str | None]) -> None:
    """Refuse paper labels this study does not know.

    Args:
        source: The scenario file, for the message.
        study: The scenario's ``paper:`` value.
        columns: Controller name -> its ``paper:`` value.

    Raises:
        ScenarioError: An unknown table or paper controller.
    """
    if study is not None and study not in paper_tables():
        known = ", ".join(sorted(paper_tables()))
        raise ScenarioError(f"{source}: paper: unknown paper table {study!r}; known: {known}")
    for name, column in columns.items():
        if column is not None and column not in PAPER_CONTROLLERS:
            raise ScenarioError(
                f"{source}: controllers[{name}].paper must be nmpc or pd (the paper's columns), "
                f"got {column!r}"
            )


def published_columns(
    doc: Mapping[str, Any], study: str | None
) -> tuple[list[tuple[str, Any]], str | None]:
    """Columns of the paper's values for a results document, and the footnote that labels them.

    Args:
        doc: A results document whose controllers carry a ``paper_column``.
        study: The scenario's ``paper:`` table name.

    Returns:
        ``(columns, footnote)`` for ``quadsim.analysis.report.render``; empty and None when the
        scenario names no paper table.
    """
    paper = paper_values(study)
    columns = []
    for entry in doc["controllers"].values():
        column = entry.get("paper_column")
        if column in paper:
            columns.append((f"paper {column.upper()}", paper[column]))
    if not columns:
        return [], None
    footnote = (
        f"'paper' columns: values printed in the paper ({paper_tables()[study]['source']}), "
        "not computed here."
    )
    return columns, footnote
