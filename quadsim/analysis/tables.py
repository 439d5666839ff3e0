"""Numbers and tables as text: one formatter and two table layouts for every report."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any


def format_number(
    value: Any,
    *,
    digits: int = 4,
    missing: str = "-",
    nonfinite: str = "never",
    fixed_from: float | None = None,
) -> str:
    """A metric value as text.

    Args:
        value: A number, or None when there is none.
        digits: Significant digits (``g`` format).
        missing: Text for None.
        nonfinite: Text for NaN or inf (a settling time that never settled is NaN).
        fixed_from: From this magnitude on, one decimal in fixed notation instead of ``g``.
    """
    if value is None:
        return missing
    if not math.isfinite(value):
        return nonfinite
    if fixed_from is not None and abs(value) >= fixed_from:
        return f"{value:.1f}"
    return f"{value:.{digits}g}"


def text_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Columns padded to their widest cell, a dashed rule under the header (terminal output)."""
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    line = "  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))
    out = [line, "  ".join("-" * w for w in widths)]
    out += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join(out)


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub-flavoured Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])
