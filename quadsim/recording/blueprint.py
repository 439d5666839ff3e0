"""The default viewer layout of a recording.

The 3D scene takes most of the window; beside it one tab per kind of time series (position,
velocity, attitude, ...), each tab a column of one plot per channel in which every controller
has its own colour and the reference is grey. Scenario text and metrics sit under the scene.
"""

from __future__ import annotations

from collections.abc import Collection

import rerun.blueprint as rrb

from quadsim.recording.series import KINDS, SERIES
from quadsim.recording.world import WORLD

INFO = "/info"
OVERVIEW = f"{INFO}/overview"
METRICS = f"{INFO}/metrics"
ROTOR_LIMIT = f"{SERIES}/rotors/limit"


def build_blueprint(kinds: Collection[str]) -> rrb.Blueprint:
    """Layout for a recording whose time series cover ``kinds`` (keys of ``KINDS``)."""
    scene = rrb.Spatial3DView(origin=WORLD, name="3D: reference (grey) and flown paths")
    text = rrb.Tabs(
        rrb.TextDocumentView(origin=OVERVIEW, name="scenario"),
        rrb.TextDocumentView(origin=METRICS, name="metrics"),
    )
    tabs = [_kind_tab(kind) for kind in KINDS if kind in kinds]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(scene, text, row_shares=[4, 1]),
            rrb.Tabs(*tabs, active_tab=0, name="time series"),
            column_shares=[3, 2],
        ),
        collapse_panels=False,
    )


def _kind_tab(kind: str) -> rrb.Vertical:
    """One column of plots, a plot per channel of ``kind``."""
    title, channels = KINDS[kind]
    views = []
    for ch in channels:
        origin = f"{SERIES}/{kind}/{ch.name}"
        contents = ["$origin/**", ROTOR_LIMIT] if kind == "rotors" else ["$origin/**"]
        views.append(rrb.TimeSeriesView(origin=origin, contents=contents, name=ch.label))
    return rrb.Vertical(*views, name=title)
