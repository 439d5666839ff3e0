"""PD gain optimisation, paper Algorithm 1 and eq. (12)-(13), with exact CasADi gradients.

The closed loop is one CasADi function (``controllers.pd.rollout``) that returns
the cost, the rotor-speed bound and their exact gradients. scipy's SLSQP plays fmincon: gains in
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

import time
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.optimize import Bounds, NonlinearConstraint, minimize

from controllers.base import Trajectory
from controllers.params import DragParams, QuadParams
from controllers.pd.law import (
    PDGains,
)
from controllers.pd.rollout import (
    ClipHandling,
    Evaluation,
    TuningConfig,
    build_rollout,
)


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


def summary_text(r: TuningResult, handling: ClipHandling = ClipHandling.CONSTRAINT) -> str:
    """Objective before/after (optimised and flown loop), iterations, time, constraint."""
    smooth = handling is ClipHandling.CONSTRAINT
    change = 100.0 * (r.final_flown.objective / r.start_flown.objective - 1.0)
    return "\n".join([
        f"objective J (flown, clipped loop): start {r.start_flown.objective:.6g} -> "
        f"tuned {r.final_flown.objective:.6g} ({change:+.2f} %)",
        f"objective J (optimised loop):      start {r.start.objective:.6g} -> "
        f"tuned {r.final.objective:.6g}",
        f"iterations {r.iterations}, rollouts {r.evaluations}, wall time {r.wall_time_s:.1f} s",
        f"optimiser: {'converged' if r.success else 'stopped'} ({r.message})",
        f"rotor speed ({'unclipped' if smooth else 'clipped'} loop) start "
        f"[{r.start.min_rotor_speed_rad_s:.1f}, {r.start.max_rotor_speed_rad_s:.1f}] -> tuned "
        f"[{r.final.min_rotor_speed_rad_s:.1f}, {r.final.max_rotor_speed_rad_s:.1f}] rad/s; "
        + _constraint_text(r, smooth),
    ])  # fmt: skip


def _constraint_text(r: TuningResult, smooth: bool) -> str:
    if not smooth:
        return "limit enforced by the clip"
    return "constraint satisfied" if r.feasible else "constraint VIOLATED"
