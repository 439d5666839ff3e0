"""PNG figures in the style of the paper's Fig. 4 and 5: x, y, z against time, and a 3D overlay.

Reads finished logs only; matplotlib runs with the non-interactive Agg backend (no display).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from quadsim.analysis.plotting import plt
from quadsim.analysis.style import controller_colours, hex_colour
from quadsim.log import Log


def tracking_figure(logs: Sequence[Log], path: Path, *, title: str) -> Path:
    """Four panels: (a) x, (b) y, (c) z against time, (d) the 3D overlay; saved as PNG."""
    fig = plt.figure(figsize=(12, 8), dpi=110)
    ref_log = max(logs, key=lambda log: log.n)
    colours = {
        n: hex_colour(c) for n, c in controller_colours([g.controller for g in logs]).items()
    }
    for i, axis in enumerate("xyz"):
        ax = fig.add_subplot(2, 2, i + 1)
        ax.plot(ref_log.t_s, ref_log.ref[:, i], "k--", lw=1.2, label="reference")
        for log in logs:
            ax.plot(
                log.t_s,
                log.x[:, i],
                lw=1.2,
                label=log.controller,
                color=colours[log.controller],
            )
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"{axis} (m)")
        ax.set_title(f"({'abc'[i]}) {axis} direction")
        ax.grid(alpha=0.3)
        if i == 0:
            ax.legend(fontsize=8)
    ax3 = fig.add_subplot(2, 2, 4, projection="3d")
    ax3.plot(*ref_log.ref[:, 0:3].T, "k--", lw=1.2, label="reference")
    for log in logs:
        ax3.plot(*log.x[:, 0:3].T, lw=1.2, label=log.controller, color=colours[log.controller])
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("z (m)")
    ax3.set_title("(d) 3D trajectory overlay")
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
