"""quadsim: a MuJoCo physics-validation bench for quadrotor trajectory-tracking controllers."""

import os

# The NMPC's small dense products (a 650 x 80 Jacobian per step) run faster on one thread, and
# on a 2-core machine a multi-threaded BLAS stalls the control loop: measured here, an 80 s
# helical run went from p99 20 ms / 44 s wall to p99 1.4 ms / 11 s. Must be set before numpy
# loads; an explicit user setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"
