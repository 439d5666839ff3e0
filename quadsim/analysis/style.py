"""One colour per controller, shared by the recordings and the figures.

A run then looks the same everywhere (matplotlib's tab10 palette).
"""

from __future__ import annotations

from collections.abc import Sequence

Rgb = tuple[int, int, int]

# The paper's two controllers keep fixed colours; any other run takes the next fallback.
CONTROLLER_COLOURS: dict[str, Rgb] = {"nmpc": (31, 119, 180), "pd": (255, 127, 14)}
FALLBACK_COLOURS: tuple[Rgb, ...] = (
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (23, 190, 207),
)


def controller_colours(names: Sequence[str]) -> dict[str, Rgb]:
    """Fixed colours for known controllers, then distinct fallbacks in order of appearance."""
    colours: dict[str, Rgb] = {}
    fallback = iter(FALLBACK_COLOURS * (1 + len(names) // len(FALLBACK_COLOURS)))
    for name in names:
        colours[name] = CONTROLLER_COLOURS.get(name.lower()) or next(fallback)
    return colours


def hex_colour(rgb: Rgb) -> str:
    """``#rrggbb`` for matplotlib."""
    return "#{:02x}{:02x}{:02x}".format(*rgb)
