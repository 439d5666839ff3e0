"""``quadsim view FILE.rrd``: open a saved recording in the rerun viewer.

Runs the ``rerun`` executable installed with rerun-sdk in the foreground (like ``rerun
FILE.rrd``). Without a display it says so and exits 1 at once instead of waiting on a viewer
that cannot start.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from quadsim.recording.viewer import is_recording_file, viewer_executable, viewer_unavailable_reason

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``view`` sub-command."""
    p = sub.add_parser("view", help="open a saved .rrd recording in the rerun viewer")
    p.add_argument("file", type=Path, metavar="FILE.rrd", help="recording written by --record")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Check the file and the display, then hand the file to the viewer.

    Returns:
        0 when the viewer closed normally, 1 when no viewer could run, 2 for a bad file.
    """
    path: Path = args.file
    if not path.is_file():
        print(f"quadsim view: error: {path}: no such file", file=sys.stderr)
        return EXIT_USAGE
    if not is_recording_file(path):
        print(
            f"quadsim view: error: {path}: not a rerun recording (an .rrd file starts with 'RRF');"
            " write one with 'quadsim scenario NAME --record FILE.rrd'",
            file=sys.stderr,
        )
        return EXIT_USAGE
    reason = viewer_unavailable_reason()
    if reason is not None:
        print(f"quadsim view: cannot open a viewer: {reason}", file=sys.stderr)
        print(f"  copy {path} to a machine with a display and run: rerun {path}", file=sys.stderr)
        return EXIT_FAILED
    code = subprocess.run([viewer_executable() or "rerun", str(path)], check=False).returncode
    if code != 0:
        print(f"quadsim view: the rerun viewer exited with code {code}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK
