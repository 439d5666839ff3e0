"""quadsim: a MuJoCo physics-validation bench for quadrotor trajectory-tracking controllers."""

# Importing ``controllers`` first sets the single-threaded BLAS default before numpy loads
# (controllers/__init__.py has why; an explicit OPENBLAS_NUM_THREADS setting wins).
import controllers  # noqa: F401

__version__ = "0.1.0"
