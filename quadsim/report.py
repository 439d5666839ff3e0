"""Text tables in the shape of the paper's Tables IV/V (per axis) and VI (ISE, ITAE).

Our numbers come from the run; where the scenario names a paper study (``paper: helical``), the
paper's printed values stand beside them in columns labelled ``paper``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import cache
from importlib import resources
from typing import Any

import yaml

AXIS_METRICS = (
    ("settling_time_s", "Settling time (s)"),
    ("overshoot_m", "Overshoot (m)"),
    ("steady_state_error_m", "Steady-state error (m)"),
)


@cache
def paper_tables() -> dict[str, Any]:
    """The paper's Tables IV-VI (``quadsim/data/paper_tables.yaml``)."""
    text = resources.files("quadsim").joinpath("data/paper_tables.yaml").read_text()
    return yaml.safe_load(text)


def paper_values(study: str | None) -> dict[str, Any]:
    """Paper values for ``study`` keyed by controller kind (``nmpc``, ``pd``), or empty."""
    if not study:
        return {}
    return {k: v for k, v in paper_tables().get(study, {}).items() if k != "source"}


def _fmt(value: Any) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "never" if value is not None else "-"
    if abs(value) >= 1000:
        return f"{value:.1f}"
    return f"{value:.4g}"


def _columns(doc: Mapping[str, Any], study: str | None) -> list[tuple[str, Any]]:
    """(header, source) pairs: each controller, then the paper's value for its kind."""
    paper = paper_values(study)
    cols: list[tuple[str, Any]] = [(name, entry) for name, entry in doc["controllers"].items()]
    for entry in doc["controllers"].values():
        column = entry.get("paper_column")
        if column in paper:
            cols.append((f"paper {column.upper()}", {"metrics": paper[column], "paper": True}))
    return cols


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    line = "  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))
    out = [line, "  ".join("-" * w for w in widths)]
    out += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join(out)


def axis_table(doc: Mapping[str, Any], study: str | None = None) -> str:
    """Table IV/V: settling time, overshoot and steady-state error per axis."""
    cols = _columns(doc, study)
    rows = []
    for axis in ("x", "y", "z"):
        for key, label in AXIS_METRICS:
            cells = [_fmt(src["metrics"].get("axes", {}).get(axis, {}).get(key)) for _, src in cols]
            rows.append([axis.upper(), label, *cells])
    return _table(["Axis", "Metric", *[c for c, _ in cols]], rows)


def error_table(doc: Mapping[str, Any], study: str | None = None) -> str:
    """Table VI: ISE and ITAE (plus RMSE and max error for our runs)."""
    cols = _columns(doc, study)
    rows = []
    for key, label in (
        ("ise", "ISE (m^2 s)"),
        ("itae", "ITAE (m s^2)"),
        ("rmse_m", "RMSE (m)"),
        ("max_error_m", "Max error (m)"),
    ):
        rows.append([label, *[_fmt(src["metrics"].get(key)) for _, src in cols]])
    return _table(["Metric", *[c for c, _ in cols]], rows)


def status_lines(doc: Mapping[str, Any]) -> list[str]:
    """One line per controller: status, divergence, solver figures, wall time."""
    lines = []
    for name, entry in doc["controllers"].items():
        parts = [f"{name}: {entry['status']}"]
        if entry["status"] == "diverged":
            parts.append(f"at t = {entry['diverged_at_s']:.2f} s ({entry['divergence_reason']})")
        solver = entry.get("solver")
        if solver:
            ms = solver["solve_ms"]
            parts.append(
                f"solve ms median {ms['median']:.3f} / p99 {ms['p99']:.3f} / max "
                f"{ms['max']:.3f}, failures {solver['failures']}, not converged "
                f"{solver['not_converged']}"
            )
        parts.append(f"saturated {entry['metrics']['saturation_time_s']:.2f} s")
        parts.append(f"wall {entry['wall_s']:.1f} s")
        lines.append("; ".join(parts))
    return lines


def render(doc: Mapping[str, Any], study: str | None = None) -> str:
    """The full text report printed by ``quadsim scenario``."""
    head = (
        f"scenario {doc['scenario']} on the {doc['plant']} plant, {doc['duration_s']:g} s, "
        f"seed {doc['seed']}"
    )
    parts = [
        head,
        "",
        "Per-axis tracking (Tables IV/V style)",
        axis_table(doc, study),
        "",
        "Integral errors (Table VI style)",
        error_table(doc, study),
        "",
        *status_lines(doc),
    ]
    if study and paper_values(study):
        parts += [
            "",
            f"'paper' columns: values printed in the paper "
            f"({paper_tables()[study]['source']}), not computed here.",
        ]
    return "\n".join(parts)
