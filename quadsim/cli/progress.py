"""A one-line progress bar on stderr, shown only on a terminal and not with ``--quiet``."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

ProgressFn = Callable[[int, int], None]


def terminal_progress(label: str, *, enabled: bool) -> ProgressFn | None:
    """A progress callback for ``label``, or None when output is not a terminal or disabled."""
    if not enabled or not sys.stderr.isatty():
        return None
    started = time.perf_counter()

    def show(done: int, total: int) -> None:
        frac = done / max(total, 1)
        elapsed = time.perf_counter() - started
        eta = elapsed / frac - elapsed if frac > 0 else 0.0
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\r{label:>10} [{bar:<30}] {100 * frac:5.1f}%  eta {eta:5.1f} s")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return show
