"""Estimation errors of a run flown on an estimator (``metrics.estimation``, docs/metrics.md).

Errors are estimate minus truth at each control step, over the whole run: position and
velocity RMSE are of the error vector's norm; attitude RMSE is of the norm of the wrapped Euler
angle errors. The force-disturbance error needs the true disturbance, which is only defined
when the plant differs from the controllers' model by forces alone: wind and drag errors, no
mass error and no motor lag (a mass error scales every acceleration, a lagging rotor changes
the thrust, neither is one force). Then the force the nominal model misses is
``R C_true R^T w - R (C_true - C_nom) R^T v`` (drag on the air-relative velocity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.base import wrap_angle_rad
from controllers.model import rotation_body_to_world
from controllers.params import DragParams
from quadsim.log import Log


@dataclass(frozen=True, slots=True)
class EstimationMetrics:
    """RMSE of the estimate handed to the controllers, against the true state."""

    pos_rmse_m: float
    vel_rmse_m_s: float
    att_rmse_rad: float
    omega_rmse_rad_s: float
    force_rmse_n: float | None
    estimator_ms: dict[str, float]


def missing_force_w(log: Log, plant_drag: DragParams, nominal_drag: DragParams) -> np.ndarray:
    """The world-frame force the nominal model lacks, per step, shape (N, 3) (see above)."""
    c_true = np.asarray(plant_drag.linear_n_s_m)
    c_diff = c_true - np.asarray(nominal_drag.linear_n_s_m)
    out = np.empty((log.n, 3))
    for k in range(log.n):
        rot = np.array(rotation_body_to_world(*log.x[k, 6:9]))
        wind_b, vel_b = rot.T @ log.wind_w[k], rot.T @ log.x[k, 3:6]
        out[k] = rot @ (c_true * wind_b - c_diff * vel_b)
    return out


def estimation_metrics(
    log: Log, percentiles: dict[str, float], true_force_w: np.ndarray | None
) -> EstimationMetrics:
    """RMSEs of ``log.x_measured`` (the estimate) against ``log.x``."""
    err = log.x_measured - log.x
    err[:, 6:9] = wrap_angle_rad(err[:, 6:9])

    def rms(cols: slice) -> float:
        return float(np.sqrt(np.mean(np.sum(err[:, cols] ** 2, axis=1)))) if log.n else math.nan

    force = None
    if true_force_w is not None and log.force_estimated_w is not None:
        diff = log.force_estimated_w - true_force_w
        force = float(np.sqrt(np.nanmean(np.sum(diff**2, axis=1))))
    return EstimationMetrics(
        pos_rmse_m=rms(slice(0, 3)),
        vel_rmse_m_s=rms(slice(3, 6)),
        att_rmse_rad=rms(slice(6, 9)),
        omega_rmse_rad_s=rms(slice(9, 12)),
        force_rmse_n=force,
        estimator_ms=percentiles,
    )
