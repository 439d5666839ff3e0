"""Fast NMPC mode: Gauss-Newton real-time iteration, single shooting over the blocked inputs.

Per controller call (``docs/nmpc.md``, "RTI"):

1. One compiled CasADi function maps (x0, U, reference) to the weighted state residuals ``r``
   (9 per predicted step) and their Jacobian ``J`` with respect to the 20 x 4 input blocks.
   The sensitivities are propagated forward through the horizon, ``S_{k+1} = A_k S_k + B_k E_k``,
   in an MX graph that calls a small SX step function; MX keeps the block-lower-triangular
   sparsity of ``S``. Results land in preallocated numpy arrays through ``Function.buffer()``
   (no DM conversion).
2. numpy condenses ``H = J^T J + diag(R count) + lm I`` and ``g = J^T r + R count (U - u_h)``;
   the input term is exact and diagonal because the input cost is quadratic.
3. One dense 80-variable box QP in the step ``d`` (daqp), bounds ``u_min - U <= d <= u_max - U``;
   ``U <- U + d``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import daqp
import numpy as np

from controllers.base import SolverStatus
from controllers.model import NU, NX
from controllers.nmpc_codegen import compiled
from controllers.nmpc_problem import NREF, SolveResult, TrackingOCP, casadi_step
from controllers.params import DragParams, QuadParams

if TYPE_CHECKING:
    from controllers.nmpc import NMPCConfig


def residual_jacobian_function(
    ocp: TrackingOCP, step: ca.Function, *, with_jacobian: bool = True
) -> ca.Function:
    """MX function ``nmpc_rti(x0, U, ref) -> (r, J)``; J dense, rows = weighted residuals.

    Args:
        ocp: The OCP's numbers.
        step: ``casadi_step`` output, (x, u) -> (x_next, A, B).
        with_jacobian: False gives ``nmpc_rti_r(x0, U, ref) -> r`` alone, for the line search.

    Returns:
        Function with inputs x0 (12), U (4 x Nc), ref (9 x N+1) and outputs r (m), J (m x 4 Nc),
        where m = 9 (N - 1), plus 9 if the terminal weight is positive.
    """
    n, nc = ocp.horizon, ocp.control_horizon
    x0 = ca.MX.sym("x0", NX)
    u = ca.MX.sym("U", NU, nc)
    ref = ca.MX.sym("ref", NREF, n + 1)
    xk, sens = x0, ca.MX(NX, NU * nc)
    res, jac = [], []
    for k in range(n):
        j = ocp.block_of_stage(k)
        if with_jacobian:
            xk, a, b = step(xk, u[:, j])
            placed = ca.horzcat(ca.MX(NX, NU * j), b, ca.MX(NX, NU * (nc - 1 - j)))
            sens = ca.mtimes(a, sens) + placed
        else:
            xk = step(xk, u[:, j])
        w = np.sqrt(ocp.stage_weight(k + 1)) * ocp.sqrt_q
        if w.any():
            w = ca.DM(w)
            res.append(w * (xk[:NREF] - ref[:, k + 1]))
            if with_jacobian:
                jac.append(w * sens[:NREF, :])
    inputs, names = [x0, u, ref], ["x0", "U", "ref"]
    if not with_jacobian:
        return ca.Function("nmpc_rti_r", inputs, [ca.vertcat(*res)], names, ["r"])
    jac_out = ca.densify(ca.vertcat(*jac))
    return ca.Function("nmpc_rti", inputs, [ca.vertcat(*res), jac_out], names, ["r", "J"])


class _Bound:
    """A (compiled) function wired to preallocated numpy arrays through ``Function.buffer()``."""

    def __init__(self, fn: ca.Function, inputs: tuple[np.ndarray, ...], outputs: int) -> None:
        self.fn = fn
        self.out = [np.zeros(fn.nnz_out(i)) for i in range(outputs)]
        if outputs > 1:
            # CasADi stores J column-major: the same memory read row-major is J^T, (nv, m).
            self.out[1] = np.zeros((fn.size2_out(1), fn.size1_out(1)))
        self.buffer, self.trigger = fn.buffer()
        for i, arr in enumerate(inputs):
            self.buffer.set_arg(i, memoryview(arr))
        for i, arr in enumerate(self.out):
            self.buffer.set_res(i, memoryview(arr))


class RTISolver:
    """Gauss-Newton QP steps with a backtracking line search; stateless between calls."""

    def __init__(
        self, ocp: TrackingOCP, params: QuadParams, drag: DragParams, config: NMPCConfig
    ) -> None:
        self._ocp = ocp
        self._config = config
        nv = NU * ocp.control_horizon
        self._x0, self._u = np.zeros(NX), np.zeros(nv)
        self._ref = np.zeros(NREF * (ocp.horizon + 1))
        args = (self._x0, self._u, self._ref)
        origins = []
        fns = [
            residual_jacobian_function(ocp, casadi_step(ocp, params, drag)),
            residual_jacobian_function(
                ocp, casadi_step(ocp, params, drag, with_jacobians=False), with_jacobian=False
            ),
        ]
        bound = []
        for fn in fns:
            if config.compile:
                fn, origin = compiled(fn, directory=config.cache_dir)
            else:
                origin = "interpreted"
            origins.append(origin)
            bound.append(_Bound(fn, args, fn.n_out()))
        self._jac, self._res = bound
        self.origin = "+".join(sorted(set(origins)))
        self._h = np.zeros((nv, nv))
        self._rc = np.tile(ocp.r_diag, ocp.control_horizon) * np.repeat(ocp.block_count, NU)
        self._h_diag = self._rc + config.lm_damping
        self._a_empty = np.zeros((0, nv))
        self._sense = np.zeros(nv, dtype=np.int32)
        self._u_min = np.tile(ocp.u_min, ocp.control_horizon)
        self._u_max = np.tile(ocp.u_max, ocp.control_horizon)
        self._u_hover = np.tile(ocp.u_hover, ocp.control_horizon)

    def reset(self) -> None:
        """Nothing to forget: the warm start is the plan the controller passes in."""

    def solve(
        self,
        x0: np.ndarray,
        ref: np.ndarray,
        guess: np.ndarray,
        *,
        cold: bool = False,
        inject_failure: bool = False,
    ) -> SolveResult:
        """Run the Gauss-Newton iterations from ``guess``.

        Args:
            x0: Measured state, (12,).
            ref: Horizon reference rows, (N+1, 9) (``reference_matrix``).
            guess: Warm start, input blocks (Nc, 4).
            cold: No previous plan (``guess`` is hover): iterate up to
                ``rti_cold_iterations`` instead of ``rti_iterations``.
            inject_failure: Test hook: give the QP crossed bounds so daqp reports it infeasible
                and the real failure path runs.

        Returns:
            The new plan and diagnostics; ``usable`` is False when a QP failed or the model
            produced non-finite numbers.
        """
        self._x0[:] = x0
        self._ref[:] = ref.ravel()
        plan = guess.ravel().copy()
        cost0 = self._ocp.state_cost0(x0, ref)
        stats = {"qp_iterations": 0.0, "qp_exitflag": 0.0, "ls_backtracks": 0.0}
        cost = float("nan")
        cfg = self._config
        for it in range(cfg.rti_cold_iterations if cold else cfg.rti_iterations):
            self._u[:] = plan
            self._jac.trigger()
            r, jt = self._jac.out
            if not (np.isfinite(r).all() and np.isfinite(jt).all()):
                return self._failed(guess, it, stats)
            cost_lin = float(r @ r) + self._input_cost(plan) + cost0
            step, g, flag, qp_iters = self._qp(plan, inject_failure)
            stats["qp_iterations"] += qp_iters
            stats["qp_exitflag"] = float(flag)
            if flag < 0 or not np.isfinite(step).all():
                return self._failed(guess, it + 1, stats)
            plan, cost, backtracks = self._line_search(plan, step, cost_lin, cost0, 2.0 * g @ step)
            stats["ls_backtracks"] += backtracks
            if float(np.max(np.abs(step))) < cfg.rti_step_tol:
                break
        plan = plan.reshape(self._ocp.control_horizon, NU)
        return SolveResult(plan, int(SolverStatus.OK), True, it + 1, cost, stats)

    def _input_cost(self, plan: np.ndarray) -> float:
        du = plan - self._u_hover
        return float(du @ (self._rc * du))

    def _qp(
        self, plan: np.ndarray, inject_failure: bool
    ) -> tuple[np.ndarray, np.ndarray, int, int]:
        r, jt = self._jac.out
        h = self._h
        np.matmul(jt, jt.T, out=h)
        h.flat[:: h.shape[0] + 1] += self._h_diag
        # Half the cost's gradient and Hessian: J^T r + Rc (U - u_h), J^T J + Rc.
        g = jt @ r + self._rc * (plan - self._u_hover)
        lower, upper = self._u_min - plan, self._u_max - plan
        if inject_failure:
            lower, upper = upper + 1.0, lower
        step, _, flag, info = daqp.solve(
            h, g, self._a_empty, upper, lower, self._sense, iter_limit=self._config.qp_iter_limit
        )
        return np.asarray(step), g, int(flag), int(info["iterations"])

    def _line_search(
        self, plan: np.ndarray, step: np.ndarray, cost_lin: float, cost0: float, slope: float
    ) -> tuple[np.ndarray, float, float]:
        """Armijo backtracking on the true cost; the full step is nearly always taken.

        Far from the optimum (the paper's 3 m initial step), a full Gauss-Newton step can
        throw the prediction towards the Euler singularity at pitch pi/2; backtracking keeps
        each iteration a descent step. Returns the plan, its exact cost and the backtracks.
        """
        cfg = self._config
        alpha = 1.0
        best = (plan, cost_lin)
        for backtracks in range(cfg.ls_max_backtracks + 1):
            # daqp meets bounds to its primal tolerance (1e-6); clip so commands are exact.
            trial = np.clip(plan + alpha * step, self._u_min, self._u_max)
            self._u[:] = trial
            self._res.trigger()
            r = self._res.out[0]
            cost = float(r @ r) + self._input_cost(trial) + cost0
            if np.isfinite(cost) and cost <= cost_lin + cfg.ls_armijo * alpha * slope:
                return trial, cost, float(backtracks)
            if np.isfinite(cost) and cost < best[1]:
                best = (trial, cost)
            alpha *= 0.5
        return best[0], best[1], float(cfg.ls_max_backtracks + 1)

    def _failed(self, guess: np.ndarray, iterations: int, stats: dict[str, float]) -> SolveResult:
        return SolveResult(guess, int(SolverStatus.FAILED), False, iterations, float("nan"), stats)
