"""Glue from scenario results to a rerun recording (the recorder: ``quadsim.recording.writer``)."""

from __future__ import annotations

import json
import tempfile
from collections.abc import Sequence
from pathlib import Path

from quadsim.analysis.run import RunResult
from quadsim.scenario.loading import Scenario


def record_results(
    path: Path | None,
    scenario: Scenario,
    results: Sequence[RunResult],
    report: str,
    *,
    spawn: bool = False,
) -> str:
    """Write one recording of every run; return a one-line summary for the terminal.

    Args:
        path: ``.rrd`` file; None (with ``spawn``) writes to a temporary file.
        scenario: The scenario flown.
        results: Its runs.
        report: The text report of the runs, shown beside the 3D view.
        spawn: Also open a viewer when one can start.
    """
    from quadsim.recording.writer import write_recording

    if path is None:
        path = Path(tempfile.mkdtemp(prefix="quadsim-")) / f"{scenario.name}.rrd"
    properties = {
        "scenario": scenario.name,
        "source": scenario.source,
        "plant": scenario.plant.kind.value,
        "duration_s": f"{scenario.duration_s:g}",
        "seed": str(scenario.plant.seed),
    }
    for result in results:
        config = json.dumps(result.spec.describe(), default=str)
        properties[f"controller {result.spec.name}"] = config
    info = write_recording(
        path,
        [r.log for r in results],
        title=scenario.name,
        params=scenario.vehicle,
        properties=properties,
        metrics_markdown=f"```\n{report}\n```",
        spawn=spawn,
    )
    line = (
        f"recording: {info.path} ({info.size_bytes / 1e6:.1f} MB, written in "
        f"{info.log_seconds * 1e3:.0f} ms)"
    )
    if spawn:
        line += f"; viewer: {info.spawn_message or 'opened'}"
    return line
