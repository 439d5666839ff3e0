"""Output folders checked before anything flies: a sweep or a long run must not die at the end.

``require_writable`` creates the folder, writes and removes a probe file, and refuses a disk
with less than ``MIN_FREE_BYTES`` free, all with one line naming the option and the folder
(exit 2). A disk can still fill during a run; this catches the common cases (a typo'd path, a
read-only or full volume) before hours of flights.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from quadsim.errors import OutputError

# Room for the results of one invocation: a 80 s run's CSV is ~2 MB, a recording ~10 MB.
MIN_FREE_BYTES = 50_000_000


def require_writable(folder: Path, *, option: str) -> None:
    """Make sure ``folder`` exists, takes a file and has ``MIN_FREE_BYTES`` free.

    Args:
        folder: The output folder.
        option: The command-line option that named it, for the message (``--out``).

    Raises:
        OutputError: The folder cannot be created or written, or the disk is (nearly) full.
    """
    probe = folder / f".quadsim-write-check-{os.getpid()}"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe.write_bytes(b"ok")
        probe.unlink()
        free = shutil.disk_usage(folder).free
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise OutputError(f"{option} {folder}: cannot write there ({reason})") from None
    if free < MIN_FREE_BYTES:
        raise OutputError(
            f"{option} {folder}: only {free / 1e6:.1f} MB free on that disk; the results need "
            f"at least {MIN_FREE_BYTES / 1e6:.0f} MB (free some space or choose another folder)"
        )
