"""Controllers of the paper and the analytic model they predict with; no simulator imports."""

import os

# See quadsim/__init__.py: single-threaded BLAS keeps the NMPC's per-step tail short.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
