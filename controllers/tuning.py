"""PD gain optimisation, paper Algorithm 1 and eq. (12)-(13), with exact CasADi gradients.

The closed loop (``controllers.pd.pd_law`` on the analytic model of ``controllers.model``, RK4 at
the control period with the rotor speeds held) is one small SX step function; ``fold`` chains it
over the whole reference into an MX graph (never expanded), so one reverse sweep gives the exact
gradient of the cost with respect to the twelve gains. scipy's SLSQP plays fmincon: gains in
[0, 1000] as bounds and the rotor-speed limit as one smooth inequality. See ``docs/pd.md``.

Cost: ``J = W dt sum_k ||e_k||^2`` with ``e_k = [p_ref - p, phi_ref - phi, theta_ref - theta,
wrap(psi_ref - psi)]`` at ``t_k = k dt``, k = 0..N-1, where phi_ref and theta_ref are the outer
loop's outputs (the only roll/pitch references the PD has).

Rotor limit: the flown PD clips speeds to [0, omega_max], which is not smooth. The default
(``ClipHandling.CONSTRAINT``) optimises the unclipped loop subject to a Kreisselmeier-Steinhauser
aggregate ``KS(omega - omega_max, -omega) <= 0`` over every rotor and step; KS bounds the true
maximum from above, so a feasible result never clips and the flown loop equals the optimised one.
``ClipHandling.CLIP`` instead optimises the clipped loop itself with bounds only (L-BFGS-B).
"""

from __future__ import annotations

import enum
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.optimize import Bounds, NonlinearConstraint, minimize

from controllers.base import State, Trajectory
from controllers.model import dynamics, rk4_step
from controllers.params import DragParams, QuadParams
from controllers.pd import (
    GAIN_ORDER,
    REF_SIZE,
    PDGains,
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


@dataclass(frozen=True, slots=True)
class TuningResult:
    """Outcome of ``tune_gains``.

    Attributes:
        gains: Optimised gains.
        start: Evaluation of the starting gains with the loop the optimiser saw.
        final: Evaluation of the optimised gains with that loop.
        start_flown: Starting gains with the clipped loop the PD really flies.
        final_flown: Optimised gains with the clipped loop.
        iterations: Optimiser iterations.
        evaluations: Rollouts (each gives the cost, the constraint and both gradients).
        wall_time_s: Time spent in the optimiser, s.
        success: The optimiser's own verdict.
        message: The optimiser's message.
        feasible: The rotor-speed limit holds for the optimised gains (unclipped speeds in
            [0, omega_max]; always true for ``ClipHandling.CLIP``, where the clip enforces it).
    """

    gains: PDGains
    start: Evaluation
    final: Evaluation
    start_flown: Evaluation
    final_flown: Evaluation
    iterations: int
    evaluations: int
    wall_time_s: float
    success: bool
    message: str
    feasible: bool


class _CachedRollout:
    """Evaluates the rollout once per gain vector and serves cost, constraint and gradients."""

    def __init__(self, fn: ca.Function, limit_rad_s: float | None = None) -> None:
        self._fn = fn
        self._limit = limit_rad_s
        self._key: bytes | None = None
        self._out: list[np.ndarray] = []
        self.calls = 0
        self.best: tuple[float, np.ndarray] | None = None

    def __call__(self, k: np.ndarray) -> list[np.ndarray]:
        key = np.asarray(k, dtype=float).tobytes()
        if key != self._key:
            self._out = [v.full().ravel() for v in self._fn(k)]
            self._key = key
            self.calls += 1
            self._remember(np.asarray(k, dtype=float))
        return self._out

    def _remember(self, k: np.ndarray) -> None:
        # Keep the best finite, limit-respecting point seen: SLSQP's last iterate can be worse
        # when a line search wanders into gains whose rollout diverges.
        j, w_max, w_min = self._out[0][0], self._out[2][0], self._out[3][0]
        ok = np.isfinite(j)
        if self._limit is not None:
            ok = ok and w_max <= self._limit + 1e-6 and w_min >= -1e-6
        if ok and (self.best is None or j < self.best[0]):
            self.best = (float(j), k.copy())


def _evaluation(out: list[np.ndarray]) -> Evaluation:
    return Evaluation(float(out[0][0]), float(out[1][0]), float(out[2][0]), float(out[3][0]))


def evaluate_gains(
    gains: PDGains,
    trajectory: Trajectory,
    *,
    params: QuadParams | None = None,
    drag: DragParams | None = None,
    config: TuningConfig | None = None,
    clip: bool = True,
) -> Evaluation:
    """Objective of eq. (12) and rotor-speed extremes for ``gains`` (default: the flown loop)."""
    fn = build_rollout(
        trajectory, params=params or QuadParams(), drag=drag or DragParams(),
        config=config or TuningConfig(), clip=clip,
    )  # fmt: skip
    return _evaluation([v.full().ravel() for v in fn(gains.to_vector())])


def tune_gains(
    trajectory: Trajectory,
    start: PDGains,
    *,
    params: QuadParams | None = None,
    drag: DragParams | None = None,
    config: TuningConfig | None = None,
    progress: Callable[[int, float], None] | None = None,
) -> TuningResult:
    """Algorithm 1: minimise eq. (12) over the gains, from ``start``.

    Args:
        trajectory: Reference to track (e.g. the paper's helix or Lissajous).
        start: Initial gains K_0 (Table I or a gain file); clipped into the bounds.
        params: Vehicle constants of the model; default ``QuadParams()``.
        drag: Drag of the model; default ``DragParams()``.
        config: Horizon, weight, bounds, optimiser settings.
        progress: Called after each iteration with (iteration, objective J).

    Returns:
        Optimised gains with the objective before and after, for the optimised loop and for
        the clipped loop that is flown.
    """
    params, drag, config = params or QuadParams(), drag or DragParams(), config or TuningConfig()
    smooth = config.clip_handling is ClipHandling.CONSTRAINT

    def rollout(clip: bool, limit: float | None = None) -> _CachedRollout:
        fn = build_rollout(trajectory, params=params, drag=drag, config=config, clip=clip)
        return _CachedRollout(fn, limit)

    flown = rollout(True)
    seen = rollout(False, params.rotor_speed_max_rad_s) if smooth else flown
    k0 = np.clip(start.to_vector(), config.gain_min, config.gain_max)
    prob = _ScaledProblem(seen, k0, progress)
    t0 = time.perf_counter()
    res = minimize(
        prob.fun, prob.z0, jac=True, callback=prob.on_iter,
        bounds=Bounds(config.gain_min / prob.scale, config.gain_max / prob.scale),
        method="SLSQP" if smooth else "L-BFGS-B",
        constraints=[NonlinearConstraint(prob.con, 0, np.inf, jac=prob.con_jac)] if smooth else (),
        options={"maxiter": config.max_iter},
    )  # fmt: skip
    wall = time.perf_counter() - t0
    k_opt = _pick_final(seen, np.clip(res.x * prob.scale, config.gain_min, config.gain_max),
                        params, smooth)  # fmt: skip
    final = _evaluation(seen(k_opt))
    return TuningResult(
        gains=PDGains.from_vector(k_opt),
        start=_evaluation(seen(k0)),
        final=final,
        start_flown=_evaluation(flown(k0)),
        final_flown=_evaluation(flown(k_opt)),
        iterations=int(getattr(res, "nit", prob.iterations)),
        evaluations=seen.calls,
        wall_time_s=wall,
        success=bool(res.success),
        message=str(res.message),
        feasible=_feasible(final, params, smooth),
    )


def _pick_final(
    seen: _CachedRollout, k_last: np.ndarray, params: QuadParams, smooth: bool
) -> np.ndarray:
    """The optimiser's last iterate, unless a better feasible point was evaluated on the way."""
    last, best = _evaluation(seen(k_last)), seen.best
    if best is None or (last.objective <= best[0] and _feasible(last, params, smooth)):
        return k_last
    return best[1]


class _ScaledProblem:
    """Cost and constraint in scaled variables ``z = K / scale`` for scipy.

    The gains span four decades (0.1 to 400): scaling by the start makes every variable start
    at 1. The cost is divided by its start value and the constraint counted in 10 rad/s.
    """

    _W_SCALE_RAD_S = 10.0

    def __init__(
        self, seen: _CachedRollout, k0: np.ndarray, progress: Callable[[int, float], None] | None
    ) -> None:
        self._seen = seen
        self.scale = np.where(k0 > 0.0, k0, 1.0)
        self.z0 = k0 / self.scale
        self._j0 = seen(k0)[0][0]
        self._progress = progress
        self.iterations = 0

    def fun(self, z: np.ndarray) -> tuple[float, np.ndarray]:
        out = self._seen(z * self.scale)
        if not np.isfinite(out[0][0]):
            return 1e6, np.zeros_like(z)  # diverged rollout: a wall, the line search backs off
        return out[0][0] / self._j0, out[4] * self.scale / self._j0

    def con(self, z: np.ndarray) -> np.ndarray:
        return -self._seen(z * self.scale)[1] / self._W_SCALE_RAD_S

    def con_jac(self, z: np.ndarray) -> np.ndarray:
        return (-self._seen(z * self.scale)[5] * self.scale / self._W_SCALE_RAD_S)[None, :]

    def on_iter(self, z: np.ndarray) -> None:
        self.iterations += 1
        if self._progress is not None:
            self._progress(self.iterations, float(self._seen(z * self.scale)[0][0]))


def _feasible(ev: Evaluation, params: QuadParams, smooth: bool) -> bool:
    """Unclipped speeds inside [0, omega_max] (the clipped loop is feasible by construction)."""
    if not smooth:
        return bool(np.isfinite(ev.objective))
    limit = params.rotor_speed_max_rad_s
    return bool(ev.max_rotor_speed_rad_s <= limit + 1e-6 and ev.min_rotor_speed_rad_s >= -1e-6)
