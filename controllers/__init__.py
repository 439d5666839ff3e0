"""Controllers of the paper and the analytic model they predict with; no simulator imports."""

import os

# The NMPC's small dense products (a 650 x 80 Jacobian per step) run faster on one thread, and
# on a 2-core machine a multi-threaded BLAS stalls the control loop: measured here, an 80 s
# helical run went from p99 20 ms / 44 s wall to p99 1.4 ms / 11 s. Must be set before numpy
# loads, so it is the first thing importing ``controllers`` (or ``quadsim``, which imports this
# package first) does; an explicit user setting wins. The only side effect of either import.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
