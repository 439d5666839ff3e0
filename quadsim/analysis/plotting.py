"""matplotlib's pyplot on the non-interactive Agg backend: figures are PNG files, no display.

Imported only by the modules that draw (the paper figures, the sweep plots), so commands that
draw nothing do not pay for matplotlib.
"""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["plt"]
