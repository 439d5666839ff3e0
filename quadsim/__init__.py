"""quadsim: a MuJoCo physics-validation bench for quadrotor trajectory-tracking controllers."""

__version__ = "0.1.0"
