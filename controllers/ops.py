"""The few math operations the model and the PD law need, for numpy values and CasADi symbols.

The analytic model (``controllers.model``) and the PD law (``controllers.pd.law``) are written
once against this shim, so the same body evaluates on numpy arrays (plant, controller, tests) and
on CasADi symbols (NMPC prediction, the tuner's exact gradients).
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import casadi as ca
import numpy as np

NUMPY_OPS = SimpleNamespace(
    sin=np.sin,
    cos=np.cos,
    tan=np.tan,
    atan2=np.arctan2,
    fmin=np.minimum,
    fmax=np.maximum,
    stack=lambda xs: np.array(xs),
)
CASADI_OPS = SimpleNamespace(
    sin=ca.sin,
    cos=ca.cos,
    tan=ca.tan,
    atan2=ca.atan2,
    fmin=ca.fmin,
    fmax=ca.fmax,
    stack=lambda xs: ca.vertcat(*xs),
)


def ops_for(*args: Any) -> SimpleNamespace:
    """CasADi's operations if any argument is a CasADi value, else numpy's."""
    symbolic = any(isinstance(a, ca.SX | ca.MX | ca.DM) for a in args)
    return CASADI_OPS if symbolic else NUMPY_OPS
