"""The PD closed loop of the tuner as one CasADi function: cost, rotor-speed bound, gradients.

The closed loop (``controllers.pd.law.pd_law`` on the analytic model of ``controllers.model``,
RK4 at the control period with the rotor speeds held) is one small SX step function; ``fold``
chains it over the whole reference into an MX graph (never expanded), so one reverse sweep gives
the exact gradient of the cost with respect to the twelve gains. The optimiser is in
``controllers.pd.tuning``; definitions of the cost and the constraint are in its docstring.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from controllers.base import State, Trajectory
from controllers.model import dynamics, rk4_step
from controllers.params import DragParams, QuadParams
from controllers.pd.law import (
    GAIN_ORDER,
    REF_SIZE,
    PDOptions,
    clip_rotor_speeds,
    pd_law,
    reference_vector,
)

NK = len(GAIN_ORDER)
# Rollout state: vehicle state (12), cost sum, KS log-sum-exp, max and min rotor speed, previous
# angle references (2, used by the difference option).
_NAUG = 18
_I_COST, _I_LSE, _I_WMAX, _I_WMIN, _I_PREV = 12, 13, 14, 15, 16


class ClipHandling(enum.StrEnum):
    """How the tuner treats the PD's rotor-speed clip."""

    CONSTRAINT = "constraint"  # smooth unclipped loop + KS constraint, SLSQP (default)
    CLIP = "clip"  # the clipped loop itself, bounds only, L-BFGS-B


@dataclass(frozen=True, slots=True, kw_only=True)
class TuningConfig:
    """Settings of Algorithm 1.

    Attributes:
        duration_s: Horizon, s (the paper's 80 s).
        dt_s: Control period = integration step (RK4, rotor speeds held), s.
        weight: W of eq. (12).
        gain_min: Lower bound of every gain.
        gain_max: Upper bound of every gain.
        ks_rho: Sharpness of the KS aggregate, 1/(rad/s); it overestimates the peak rotor
            speed by at most ln(8 N) / ks_rho.
        max_iter: Optimiser iteration limit.
        clip_handling: See ``ClipHandling``.
        options: PD law options (tilt limit, rate source), the same the flown PD uses.
        x0: Initial state (the paper's: at rest at the origin).
    """

    duration_s: float = 80.0
    dt_s: float = 0.01
    weight: float = 1000.0
    gain_min: float = 0.0
    gain_max: float = 1000.0
    ks_rho: float = 0.5
    max_iter: int = 100
    clip_handling: ClipHandling = ClipHandling.CONSTRAINT
    options: PDOptions = field(default_factory=PDOptions)
    x0: State = field(default_factory=State.zero)

    def __post_init__(self) -> None:
        if not (self.duration_s > 0.0 and self.dt_s > 0.0 and self.ks_rho > 0.0):
            raise ValueError("duration_s, dt_s and ks_rho must be > 0")
        if not 0.0 <= self.gain_min < self.gain_max:
            raise ValueError(f"need 0 <= gain_min < gain_max, got {self.gain_min, self.gain_max}")
        if self.max_iter < 1:
            raise ValueError(f"max_iter must be >= 1, got {self.max_iter}")

    @property
    def n_steps(self) -> int:
        """Number of control periods N."""
        return int(round(self.duration_s / self.dt_s))


@dataclass(frozen=True, slots=True)
class Evaluation:
    """One closed-loop rollout.

    Attributes:
        objective: J of eq. (12).
        ks_excess_rad_s: KS aggregate of rotor-speed limit violation, rad/s (<= 0: feasible).
        max_rotor_speed_rad_s: Largest commanded speed before clipping.
        min_rotor_speed_rad_s: Smallest commanded speed before clipping.
    """

    objective: float
    ks_excess_rad_s: float
    max_rotor_speed_rad_s: float
    min_rotor_speed_rad_s: float


def _step_function(
    params: QuadParams, drag: DragParams, config: TuningConfig, *, clip: bool
) -> ca.Function:
    """SX function ``(aug, K, ref) -> aug_next`` for one control period."""
    aug = ca.SX.sym("aug", _NAUG)
    k = ca.SX.sym("k", NK)
    ref = ca.SX.sym("ref", REF_SIZE)
    x = aug[:12]
    omega, angle_refs = pd_law(
        x, ref, k, params=params, options=config.options,
        prev_angle_refs=[aug[_I_PREV], aug[_I_PREV + 1]], dt_s=config.dt_s,
    )  # fmt: skip
    if clip:
        omega = clip_rotor_speeds(omega, params)
    w = ca.vertcat(*omega)
    e_psi = ca.atan2(ca.sin(ref[6] - x[8]), ca.cos(ref[6] - x[8]))
    e = ca.vertcat(ref[:3] - x[:3], angle_refs[0] - x[6], angle_refs[1] - x[7], e_psi)
    rho, w_max = config.ks_rho, params.rotor_speed_max_rad_s
    lse = aug[_I_LSE]
    for v in ca.vertsplit(ca.vertcat(rho * (w - w_max), -rho * w)):
        # Running log-sum-exp in its stable form: no overflow however far the speeds stray.
        lse = ca.fmax(lse, v) + ca.log1p(ca.exp(-ca.fabs(lse - v)))
    wrench = ca.mtimes(ca.DM(params.mixer), params.kf * w**2)

    def f(xx: ca.SX, uu: ca.SX) -> ca.SX:
        return dynamics(xx, uu, params=params, drag=drag)

    out = ca.vertcat(
        rk4_step(f, x, wrench, config.dt_s),
        aug[_I_COST] + ca.sumsqr(e),
        lse,
        ca.fmax(aug[_I_WMAX], ca.mmax(w)),
        ca.fmin(aug[_I_WMIN], ca.mmin(w)),
        *angle_refs,
    )
    return ca.Function("pd_closed_loop_step", [aug, k, ref], [out])


def _initial_angle_refs(params: QuadParams, config: TuningConfig) -> ca.Function:
    """``(x, K, ref) -> [phi_ref, theta_ref]`` at t = 0, so the difference option starts at 0."""
    x = ca.SX.sym("x", 12)
    k = ca.SX.sym("k", NK)
    ref = ca.SX.sym("ref", REF_SIZE)
    _, refs = pd_law(x, ref, k, params=params, options=config.options)
    return ca.Function("pd_angle_refs", [x, k, ref], [ca.vertcat(*refs)])


def build_rollout(
    trajectory: Trajectory,
    *,
    params: QuadParams,
    drag: DragParams,
    config: TuningConfig,
    clip: bool,
) -> ca.Function:
    """Closed-loop cost of the whole horizon as a function of the gains.

    Args:
        trajectory: Reference, sampled at ``t_k = k dt``.
        params: Vehicle constants of the model (and of the law).
        drag: Drag of the model.
        config: Horizon, weight, law options.
        clip: Clip rotor speeds as the flown PD does (non-smooth) or not.

    Returns:
        MX function ``K (12) -> [J, KS excess rad/s, max speed, min speed, dJ/dK, dKS/dK]``.
    """
    n = config.n_steps
    t_s = np.arange(n) * config.dt_s
    refs = ca.DM(reference_vector(trajectory.sample(t_s)).T)
    k = ca.MX.sym("k", NK)
    x0 = ca.DM(config.x0.to_vector())
    prev0 = _initial_angle_refs(params, config)(x0, k, refs[:, 0])
    big = 1e9
    aug0 = ca.vertcat(x0, 0.0, -big, -big, big, prev0)
    rollout = _step_function(params, drag, config, clip=clip).fold(n)
    final = rollout(aug0, k, refs)
    cost = config.weight * config.dt_s * final[_I_COST]
    ks = final[_I_LSE] / config.ks_rho
    outs = [cost, ks, final[_I_WMAX], final[_I_WMIN]]
    # Reverse mode: one adjoint sweep per output, independent of the number of gains.
    grads = [ca.gradient(cost, k), ca.gradient(ks, k)]
    names = ["J", "ks_excess", "w_max", "w_min", "grad_J", "grad_ks"]
    return ca.Function("pd_rollout", [k], outs + grads, ["k"], names)
